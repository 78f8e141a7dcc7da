//! Statistical behaviour of the surface and ball samplers on generated shapes.
//!
//! Tolerances are five binomial (or sample-mean) standard deviations, so each
//! check fails by chance with probability below 1e-6 for a fresh seed; the
//! seeds are fixed, so the tests are deterministic.

use rand::SeedableRng;
use rand_pcg::Pcg64;
use shape_features::{
    BallSampler, SolverError, SurfaceSampler, TriMesh, ball_samples, grid, icosphere,
    sample_surface, torus,
};

fn five_sigma_binomial(p: f64, n: usize) -> f64 {
    5.0 * (p * (1.0 - p) / n as f64).sqrt()
}

fn length(p: [f64; 3]) -> f64 {
    (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()
}

#[test]
fn sphere_samples_are_centred_on_the_unit_sphere() {
    let sphere = icosphere(4);
    let n = 40_000;
    let points = sample_surface(&sphere, n, 11).unwrap();
    // Each coordinate of a uniform point on the unit sphere has variance 1/3.
    let tolerance = 5.0 * (1.0 / 3.0 / n as f64).sqrt();
    for k in 0..3 {
        let mean = points.iter().map(|p| p.position[k]).sum::<f64>() / n as f64;
        assert!(mean.abs() < tolerance, "mean coordinate {k} = {mean}");
    }
    // Points lie on the flat faces: between the smallest face-plane distance
    // and 1. With edge length h, that distance is about 1 - h^2 / 6.
    let h = shape_features::EdgeGeodesics::new(&sphere).mean_edge_length();
    for p in &points {
        let r = length(p.position);
        assert!(r <= 1.0 + 1e-12 && r > 1.0 - h * h / 2.0, "radius {r}");
        let b = p.barycentric;
        assert!(b.iter().all(|&x| (0.0..=1.0).contains(&x)));
        assert!((b[0] + b[1] + b[2] - 1.0).abs() < 1e-12);
        let [a, bb, c] = sphere.face_corners(p.face);
        for k in 0..3 {
            let q = b[0] * a[k] + b[1] * bb[k] + b[2] * c[k];
            assert!((q - p.position[k]).abs() < 1e-12);
        }
    }
}

#[test]
fn face_frequencies_follow_face_areas() {
    // The torus has small faces on the inside and large ones on the outside.
    let mesh = torus(2.0, 0.8, 30, 12);
    let areas = mesh.face_areas();
    let total: f64 = areas.iter().sum();
    let n = 60_000;
    let points = sample_surface(&mesh, n, 3).unwrap();
    // The inner half of the tube (faces whose first corner is inside r < 2).
    let inner: Vec<bool> = (0..mesh.n_faces())
        .map(|f| {
            let p = mesh.face_corners(f)[0];
            p[0].hypot(p[1]) < 2.0
        })
        .collect();
    let expected = (0..mesh.n_faces())
        .filter(|&f| inner[f])
        .map(|f| areas[f])
        .sum::<f64>()
        / total;
    let observed = points.iter().filter(|p| inner[p.face]).count() as f64 / n as f64;
    assert!(expected < 0.45, "the inner half has less area ({expected})");
    assert!((observed - expected).abs() < five_sigma_binomial(expected, n));
}

#[test]
fn samples_are_uniform_inside_a_triangle() {
    // The medial triangle holds a quarter of the area; the corner triangle at
    // vertex 0 another quarter.
    let triangle = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [1.0, 2.0, 0.0]],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let n = 40_000;
    let points = sample_surface(&triangle, n, 8).unwrap();
    let medial = points
        .iter()
        .filter(|p| p.barycentric.iter().all(|&b| b <= 0.5))
        .count() as f64
        / n as f64;
    let corner = points.iter().filter(|p| p.barycentric[0] >= 0.5).count() as f64 / n as f64;
    let tolerance = five_sigma_binomial(0.25, n);
    assert!((medial - 0.25).abs() < tolerance, "{medial}");
    assert!((corner - 0.25).abs() < tolerance, "{corner}");
}

#[test]
fn sampling_is_deterministic_per_seed() {
    let mesh = icosphere(2);
    assert_eq!(
        sample_surface(&mesh, 500, 1).unwrap(),
        sample_surface(&mesh, 500, 1).unwrap()
    );
    assert_ne!(
        sample_surface(&mesh, 500, 1).unwrap(),
        sample_surface(&mesh, 500, 2).unwrap()
    );
    let sampler = SurfaceSampler::new(&mesh).unwrap();
    let mut rng = Pcg64::seed_from_u64(1);
    assert_eq!(
        sampler.sample(500, &mut rng),
        sample_surface(&mesh, 500, 1).unwrap()
    );
    assert_eq!(
        ball_samples(&mesh, [1.0, 0.0, 0.0], 0.5, 300, 9).unwrap(),
        ball_samples(&mesh, [1.0, 0.0, 0.0], 0.5, 300, 9).unwrap()
    );
}

#[test]
fn ball_samples_on_a_plane_are_uniform_in_the_disk() {
    let plane = grid(50, 50, 1.0, 1.0);
    let center = [0.43, 0.52, 0.0];
    let radius = 0.2;
    let n = 20_000;
    let points = ball_samples(&plane, center, radius, n, 4).unwrap();
    assert_eq!(points.len(), n);
    let distance = |p: &[f64; 3]| (p[0] - center[0]).hypot(p[1] - center[1]);
    assert!(points.iter().all(|p| p[2] == 0.0 && distance(p) <= radius));
    // Uniform on the disk: a quarter of the points within half the radius.
    let inner = points
        .iter()
        .filter(|p| distance(p) <= radius / 2.0)
        .count() as f64
        / n as f64;
    assert!(
        (inner - 0.25).abs() < five_sigma_binomial(0.25, n),
        "{inner}"
    );
    // The x > centre half holds half the points.
    let right = points.iter().filter(|p| p[0] > center[0]).count() as f64 / n as f64;
    assert!((right - 0.5).abs() < five_sigma_binomial(0.5, n));
}

#[test]
fn ball_samples_on_a_sphere_lie_in_the_ball_and_on_the_surface() {
    let sphere = icosphere(4);
    let sampler = BallSampler::new(&sphere);
    let mut rng = Pcg64::seed_from_u64(12);
    let h = shape_features::EdgeGeodesics::new(&sphere).mean_edge_length();
    for (center, radius) in [
        ([0.0, 0.0, 1.0], 0.3),
        ([0.6, 0.0, 0.8], 0.15),
        ([0.0, 0.0, 0.0], 2.0),
        ([0.0, 0.0, 0.0], 1.01),
    ] {
        let points = sampler.sample(center, radius, 5_000, &mut rng).unwrap();
        assert_eq!(points.len(), 5_000);
        for p in &points {
            let d = length([p[0] - center[0], p[1] - center[1], p[2] - center[2]]);
            assert!(d <= radius);
            let r = length(*p);
            assert!(r <= 1.0 + 1e-12 && r > 1.0 - h * h / 2.0);
        }
    }
    // A cap of Euclidean radius 0.3 around the north pole: on the unit
    // sphere that is the set z >= 1 - 0.3^2 / 2, uniform in z (Archimedes).
    let points = sampler
        .sample([0.0, 0.0, 1.0], 0.3, 20_000, &mut rng)
        .unwrap();
    let z_min = 1.0 - 0.045;
    let upper = points.iter().filter(|p| p[2] > 1.0 - 0.0225).count() as f64 / 20_000.0;
    // The faceted sphere shifts z by at most h^2 / 2, i.e. a fraction of the
    // cap height of h^2 / (2 * 0.045).
    let faceting = h * h / (2.0 * (1.0 - z_min));
    assert!((upper - 0.5).abs() < five_sigma_binomial(0.5, 20_000) + faceting);
}

#[test]
fn ball_sampler_edge_cases() {
    let plane = grid(4, 4, 1.0, 1.0);
    let sampler = BallSampler::new(&plane);
    let mut rng = Pcg64::seed_from_u64(0);
    // No surface in the ball: nothing to return.
    let empty = sampler.sample([0.5, 0.5, 3.0], 1.0, 100, &mut rng).unwrap();
    assert!(empty.is_empty());
    // Zero radius on the surface: the ball holds a single point of zero area,
    // so the draw budget runs out without any accepted sample.
    let point = sampler.sample([0.5, 0.5, 0.0], 0.0, 3, &mut rng).unwrap();
    assert!(point.is_empty());
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            sampler.sample([0.0; 3], bad, 10, &mut rng),
            Err(SolverError::InvalidArgument(_))
        ));
    }
    assert!(sampler.sample([f64::NAN; 3], 1.0, 10, &mut rng).is_err());
    assert!(
        sampler
            .sample([0.5, 0.5, 0.0], 0.3, 0, &mut rng)
            .unwrap()
            .is_empty()
    );
}
