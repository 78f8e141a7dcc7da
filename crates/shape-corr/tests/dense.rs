//! Behaviour of the dense-map stage on generated shapes with known truth.

use faer::Mat;
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use shape_corr::{
    DenseMapParams, SpectralShape, ZoomOutSamples, dense_map, fmap_from_p2p, nearest_rows,
    orientation_score, p2p_from_fmap,
};
use shape_features::{
    ARTICULATED_JOINTS, EdgeGeodesics, Spectrum, SpectrumParams, TriMesh, articulated_figure,
    farthest_point_sampling, icosphere, laplacian_spectrum,
};

const POSE: [f64; ARTICULATED_JOINTS] = [0.8, -0.6, 0.5, 0.7, -0.4];
const K: usize = 60;

fn spectrum(mesh: &TriMesh) -> Spectrum {
    laplacian_spectrum(
        mesh,
        &SpectrumParams {
            k: K,
            ..Default::default()
        },
    )
    .expect("spectrum")
}

/// Mean over source vertices of the edge-graph geodesic distance on the
/// target between the predicted and the true image, over `sqrt(area)`.
fn mean_error(target: &TriMesh, p2p_12: &[usize], truth_12: &[usize]) -> f64 {
    let wrong: Vec<usize> = (0..p2p_12.len())
        .filter(|&v| p2p_12[v] != truth_12[v])
        .collect();
    if wrong.is_empty() {
        return 0.0;
    }
    let sources: Vec<usize> = wrong.iter().map(|&v| truth_12[v]).collect();
    let fields = EdgeGeodesics::new(target)
        .distances_from_each(&sources)
        .expect("geodesics");
    let total: f64 = wrong
        .iter()
        .zip(&fields)
        .map(|(&v, field)| field[p2p_12[v]])
        .sum();
    total / p2p_12.len() as f64 / target.area().sqrt()
}

/// 20 farthest-point samples of `mesh` (deterministic).
fn fps(mesh: &TriMesh, n: usize) -> Vec<usize> {
    farthest_point_sampling(&EdgeGeodesics::new(mesh), n, &[]).expect("fps")
}

fn params() -> DenseMapParams {
    DenseMapParams {
        k_final: K,
        samples: ZoomOutSamples::All,
        ..Default::default()
    }
}

/// 20 exact correspondences at farthest-point samples plus 2 wrong ones
/// (each sends a sample to a far-away vertex), expressed through `truth_12`.
fn noisy_correspondences(source: &TriMesh, truth_12: &[usize]) -> Vec<(usize, usize, f64)> {
    let points = fps(source, 22);
    let mut pairs: Vec<(usize, usize, f64)> = points[..20]
        .iter()
        .map(|&a| (a, truth_12[a], 1.0))
        .collect();
    pairs.push((points[20], truth_12[points[3]], 1.0));
    pairs.push((points[21], truth_12[points[7]], 1.0));
    pairs
}

#[test]
fn two_poses_with_two_wrong_correspondences() {
    let source = articulated_figure(4, [0.0; ARTICULATED_JOINTS]);
    let target = articulated_figure(4, POSE);
    let (s1, s2) = (spectrum(&source), spectrum(&target));
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let shape2 = SpectralShape::from_spectrum(&target, &s2).unwrap();
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let pairs = noisy_correspondences(&source, &truth);
    let map = dense_map(&shape1, &shape2, &pairs, &params()).unwrap();
    let error = mean_error(&target, &map.p2p_12, &truth);
    println!(
        "two poses: mean error {error:.4}, orientation {:.3}",
        map.orientation_score
    );
    assert!(error <= 0.03, "mean geodesic error {error}");
    assert!(map.orientation_score > 0.5);
    assert_eq!(map.info.correspondences_used, 22);
    assert_eq!((map.fmap_12.nrows(), map.fmap_12.ncols()), (K, K));
}

#[test]
fn shuffled_target_vertices() {
    let source = articulated_figure(4, [0.0; ARTICULATED_JOINTS]);
    let posed = articulated_figure(4, POSE);
    let n = source.n_vertices();
    let mut perm: Vec<usize> = (0..n).collect();
    perm.shuffle(&mut Pcg64::seed_from_u64(7));
    let target = posed.permute_vertices(&perm);
    let (s1, s2) = (spectrum(&source), spectrum(&target));
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let shape2 = SpectralShape::from_spectrum(&target, &s2).unwrap();
    // Old vertex v of the posed figure is vertex perm[v] of the target.
    let truth = perm;
    let pairs = noisy_correspondences(&source, &truth);
    let map = dense_map(&shape1, &shape2, &pairs, &params()).unwrap();
    let error = mean_error(&target, &map.p2p_12, &truth);
    println!("shuffled: mean error {error:.4}");
    assert!(error <= 0.03, "mean geodesic error {error}");
}

/// Identity functional map on identical shapes gives the identity map; the
/// functional map of a permutation carries functions the documented way.
#[test]
fn map_conventions() {
    let mesh = articulated_figure(3, POSE);
    let n = mesh.n_vertices();
    let s = spectrum(&mesh);
    let shape = SpectralShape::from_spectrum(&mesh, &s).unwrap();
    let k = 30;
    let identity = Mat::<f64>::identity(k, k);
    let p2p = p2p_from_fmap(&shape, &shape, identity.as_ref()).unwrap();
    assert!(p2p.iter().enumerate().all(|(v, &w)| v == w));

    // Target: the same surface renumbered, so p2p_12 = perm exactly.
    let mut perm: Vec<usize> = (0..n).collect();
    perm.shuffle(&mut Pcg64::seed_from_u64(3));
    let shuffled = mesh.permute_vertices(&perm);
    let s2 = spectrum(&shuffled);
    let shape2 = SpectralShape::from_spectrum(&shuffled, &s2).unwrap();
    let fmap_12 = fmap_from_p2p(&shape, &shape2, &perm, k, k).unwrap();
    // fmap_12 takes the coefficients of f on shape 1 to those of f o p2p_21.
    let phi1 = shape.eigenvectors();
    let phi2 = shape2.eigenvectors();
    let a = Mat::from_fn(k, 1, |i, _| 1.0 / (1.0 + i as f64));
    let f = phi1.subcols(0, k) * &a;
    let mut g = Mat::<f64>::zeros(n, 1);
    for v in 0..n {
        g[(perm[v], 0)] = f[(v, 0)];
    }
    let mass2 = shape2.mass();
    let b = Mat::from_fn(k, 1, |i, _| {
        (0..n)
            .map(|v| phi2[(v, i)] * mass2[v] * g[(v, 0)])
            .sum::<f64>()
    });
    let transported = &fmap_12 * &a;
    let error = (&transported - &b).norm_l2() / b.norm_l2();
    assert!(error < 1e-8, "relative error {error}");
    // And back: the permutation is recovered from its functional map.
    let back = p2p_from_fmap(&shape, &shape2, fmap_12.as_ref()).unwrap();
    let agree = back.iter().zip(&perm).filter(|(a, b)| a == b).count();
    assert_eq!(agree, n);
}

#[test]
fn blocked_nearest_neighbour_matches_brute_force() {
    let mut rng = Pcg64::seed_from_u64(11);
    let (nq, nd, d) = (700, 2300, 13);
    let queries = Mat::from_fn(nq, d, |_, _| rng.random::<f64>() - 0.5);
    let database = Mat::from_fn(nd, d, |_, _| rng.random::<f64>() - 0.5);
    let found = nearest_rows(queries.as_ref(), database.as_ref());
    let dist = |q: usize, y: usize| -> f64 {
        (0..d)
            .map(|j| (queries[(q, j)] - database[(y, j)]).powi(2))
            .sum()
    };
    for q in 0..nq {
        let best = (0..nd).map(|y| dist(q, y)).fold(f64::INFINITY, f64::min);
        // The expansion |x|^2 + |y|^2 - 2 x.y loses about 1e-16 x d in
        // absolute terms; only exact ties within that can differ.
        assert!(dist(q, found[q]) - best <= 1e-13, "query {q}");
    }
}

/// The mirror permutation of a mesh that is symmetric under x -> -x.
fn mirror_permutation(mesh: &TriMesh) -> Vec<usize> {
    let v = mesh.vertices();
    let scale = mesh.bounding_box_diagonal();
    (0..v.len())
        .map(|i| {
            let m = [-v[i][0], v[i][1], v[i][2]];
            let (best, d) = (0..v.len())
                .map(|j| {
                    let d: f64 = (0..3).map(|x| (v[j][x] - m[x]).powi(2)).sum();
                    (j, d)
                })
                .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
            assert!(d.sqrt() < 1e-9 * scale, "mesh is not mirror symmetric");
            best
        })
        .collect()
}

#[test]
fn orientation_score_separates_true_and_mirrored_maps() {
    let sphere = icosphere(3);
    let mirror = mirror_permutation(&sphere);
    let identity: Vec<usize> = (0..sphere.n_vertices()).collect();
    assert!(orientation_score(&sphere, &sphere, &identity).unwrap() > 0.99);
    assert!(orientation_score(&sphere, &sphere, &mirror).unwrap() < -0.99);

    let source = articulated_figure(4, [0.0; ARTICULATED_JOINTS]);
    let target = articulated_figure(4, POSE);
    let identity: Vec<usize> = (0..source.n_vertices()).collect();
    assert!(orientation_score(&source, &target, &identity).unwrap() > 0.5);
}
