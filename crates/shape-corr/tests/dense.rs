//! Behaviour of the dense-map stage on generated shapes with known truth.

use faer::Mat;
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use shape_corr::{
    Correspondence, DenseConfig, DenseMapError, DenseMapParams, DenseMapper, MapOrigin,
    MatchConfig, MatchTimings, Matcher, Mirror, MirrorRepairParams, PairKind, PreparedShape,
    Reflection, ReflectionParams, SparseMatch, SpectralShape, TearRepairParams, ZoomOutParams,
    ZoomOutSamples, dense_map, fmap_from_p2p, heat_kernel_energy, intrinsic_reflection,
    nearest_rows, orientation_field, orientation_score, p2p_from_fmap, repair_mirroring,
    repair_tears, zoomout,
};
use shape_features::vec3::{cross, dot};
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
fn one_mapper_builds_the_maps_of_separate_calls() {
    // The mapper shares ZoomOut's samples, guidance and clustered target
    // rows between maps (filled on first use, also from two maps built side
    // by side); sharing must not change a map.
    let source = articulated_figure(4, [0.0; ARTICULATED_JOINTS]);
    let target = articulated_figure(4, POSE);
    let (s1, s2) = (spectrum(&source), spectrum(&target));
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let shape2 = SpectralShape::from_spectrum(&target, &s2).unwrap();
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let all = noisy_correspondences(&source, &truth);
    let some: Vec<(usize, usize, f64)> = all.iter().copied().step_by(2).collect();
    let p = DenseMapParams {
        k_final: K,
        samples: ZoomOutSamples::FarthestPoint { count: 800 },
        hks_weight: 1.0,
        ..Default::default()
    };
    let mapper = DenseMapper::new(&shape1, &shape2, &p).unwrap();
    let (first, second) = rayon::join(|| mapper.map(&all).unwrap(), || mapper.map(&some).unwrap());
    let again = mapper.map(&all).unwrap();
    for (shared, correspondences) in [(&first, &all), (&second, &some), (&again, &all)] {
        let alone = dense_map(&shape1, &shape2, correspondences, &p).unwrap();
        assert_eq!(shared.p2p_12, alone.p2p_12);
        assert_eq!(shared.fmap_12, alone.fmap_12);
    }
    assert_ne!(first.p2p_12, second.p2p_12);
    assert!(mean_error(&target, &first.p2p_12, &truth) <= 0.03);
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

/// A limb of [`symmetric_figure`]: direction, length beyond the unit body,
/// angular half-width of the base, bending reference vector.
type Limb = ([f64; 3], f64, f64, [f64; 3]);

/// Six limbs, mirror symmetric under x -> -x: two arms, two legs, and a head
/// and a tail on the symmetry plane.
const SYMMETRIC_LIMBS: [Limb; 6] = [
    ([1.0, 0.35, 0.0], 1.8, 0.3, [0.0, 0.0, 1.0]),
    ([-1.0, 0.35, 0.0], 1.8, 0.3, [0.0, 0.0, 1.0]),
    ([0.45, -1.0, 0.0], 2.2, 0.3, [0.0, 0.0, 1.0]),
    ([-0.45, -1.0, 0.0], 2.2, 0.3, [0.0, 0.0, 1.0]),
    ([0.0, 1.0, 0.3], 0.7, 0.4, [1.0, 0.0, 0.0]),
    ([0.0, -0.2, -1.0], 1.4, 0.25, [1.0, 0.0, 0.0]),
];

fn unit(v: [f64; 3]) -> [f64; 3] {
    let len = dot(v, v).sqrt();
    v.map(|c| c / len)
}

/// A figure like `articulated_figure` whose rest pose is mirror symmetric
/// under x -> -x (an icosphere, which has that symmetry, pushed out radially
/// into six limbs); limb `k` bends by `angles[k]` at its joint. Bending is
/// nearly isometric, so every pose keeps the intrinsic symmetry: descriptors
/// cannot tell left from right, only orientation can.
fn symmetric_figure(angles: [f64; 6]) -> TriMesh {
    let sphere = icosphere(4);
    let limbs: Vec<Limb> = SYMMETRIC_LIMBS
        .iter()
        .map(|&(d, l, w, r)| (unit(d), l, w, r))
        .collect();
    let vertices = sphere
        .vertices()
        .iter()
        .map(|&x| {
            let (mut radius, mut owner) = (1.0, None);
            for (k, &(d, length, half_width, _)) in limbs.iter().enumerate() {
                let u = dot(x, d).clamp(-1.0, 1.0).acos() / half_width;
                if u < 1.0 {
                    let r = 1.0 + length * (1.0 - u * u).sqrt();
                    if r > radius {
                        radius = r;
                        owner = Some(k);
                    }
                }
            }
            let p = x.map(|c| c * radius);
            match owner {
                Some(k) if angles[k] != 0.0 => {
                    let (d, length, _, reference) = limbs[k];
                    let joint = 1.0 + 0.45 * length;
                    let t = ((dot(p, d) - joint) / (0.25 * length)).clamp(0.0, 1.0);
                    let angle = angles[k] * t * t * (3.0 - 2.0 * t);
                    let axis = unit(cross(d, reference));
                    let q = [0, 1, 2].map(|i| p[i] - d[i] * joint);
                    let (s, c) = angle.sin_cos();
                    let kq = cross(axis, q);
                    let kd = dot(axis, q);
                    [0, 1, 2]
                        .map(|i| q[i] * c + kq[i] * s + axis[i] * kd * (1.0 - c) + d[i] * joint)
                }
                _ => p,
            }
        })
        .collect();
    TriMesh::new(vertices, sphere.faces().to_vec()).expect("valid figure")
}

/// Correspondences only at points of the symmetry plane x = 0 (head, tail,
/// belly and back): their descriptors are the same for the true map and for
/// its mirror image.
fn plane_correspondences(rest: &TriMesh) -> Vec<(usize, usize, f64)> {
    let on_plane: Vec<usize> = (0..rest.n_vertices())
        .filter(|&v| rest.vertices()[v][0].abs() < 1e-9)
        .collect();
    // Greedy farthest points (Euclidean) among the plane vertices.
    let p = rest.vertices();
    let mut chosen = vec![on_plane[0]];
    while chosen.len() < 8 {
        let next = *on_plane
            .iter()
            .max_by(|&&a, &&b| {
                let da = chosen
                    .iter()
                    .map(|&c| (0..3).map(|x| (p[a][x] - p[c][x]).powi(2)).sum::<f64>())
                    .fold(f64::INFINITY, f64::min);
                let db = chosen
                    .iter()
                    .map(|&c| (0..3).map(|x| (p[b][x] - p[c][x]).powi(2)).sum::<f64>())
                    .fold(f64::INFINITY, f64::min);
                da.total_cmp(&db)
            })
            .unwrap();
        chosen.push(next);
    }
    chosen.into_iter().map(|v| (v, v, 1.0)).collect()
}

/// The orientation test: on an intrinsically symmetric figure, with
/// correspondences that cannot tell left from right, the map is right with
/// orientation handling and wrong (mirrored or mixed) without it.
#[test]
fn orientation_term_resolves_the_mirror_ambiguity() {
    let source = symmetric_figure([0.0; 6]);
    let target = symmetric_figure([0.7, -0.3, 0.4, -0.6, 0.3, 0.5]);
    let mirror = mirror_permutation(&source);
    assert!(mirror.iter().enumerate().any(|(v, &m)| v != m));
    let (s1, s2) = (spectrum(&source), spectrum(&target));
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let shape2 = SpectralShape::from_spectrum(&target, &s2).unwrap();
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let pairs = plane_correspondences(&source);

    // Plain ZoomOut: the bidirectional one turns the mixed map without the
    // term into a whole map, the truth or its mirror image by chance (here
    // the truth), which would hide what the term does.
    let plain_zoomout = DenseMapParams {
        reverse_samples: 0,
        ..params()
    };
    let on = dense_map(&shape1, &shape2, &pairs, &plain_zoomout).unwrap();
    let off = dense_map(
        &shape1,
        &shape2,
        &pairs,
        &DenseMapParams {
            orientation_weight: 0.0,
            ..plain_zoomout
        },
    )
    .unwrap();
    let default = dense_map(&shape1, &shape2, &pairs, &params()).unwrap();
    assert!(mean_error(&target, &default.p2p_12, &truth) <= 0.03);
    let error_on = mean_error(&target, &on.p2p_12, &truth);
    let error_off = mean_error(&target, &off.p2p_12, &truth);
    let mirror_off = mean_error(&target, &off.p2p_12, &mirror);
    println!(
        "orientation on: error {error_on:.4} score {:.3}; off: error {error_off:.4} (to mirror {mirror_off:.4}) score {:.3}",
        on.orientation_score, off.orientation_score
    );
    assert!(error_on <= 0.03, "with orientation: {error_on}");
    assert!(on.orientation_score > 0.5);
    // Any map within the 0.03 tolerance of the truth would fail this.
    assert!(error_off > 0.06, "without orientation: {error_off}");

    // The orientation score tells the true map from its mirror image.
    let true_score = orientation_score(&source, &target, &truth).unwrap();
    let mirror_score = orientation_score(&source, &target, &mirror).unwrap();
    println!("score of the truth {true_score:.3}, of its mirror {mirror_score:.3}");
    assert!(true_score > 0.5 && mirror_score < -0.5);
}

/// Rotating, translating and uniformly scaling the target changes nothing.
#[test]
fn invariant_under_rigid_motion_and_scaling() {
    let source = articulated_figure(4, [0.0; ARTICULATED_JOINTS]);
    let target = articulated_figure(4, POSE);
    let (c, s) = (0.6f64.cos(), 0.6f64.sin());
    let moved = target
        .map_vertices(|p| {
            let r = [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]];
            [2.5 * r[0] + 1.0, 2.5 * r[1] - 3.0, 2.5 * r[2] + 0.5]
        })
        .unwrap();
    let s1 = spectrum(&source);
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let pairs = noisy_correspondences(&source, &truth);
    let mut maps = Vec::new();
    for mesh in [&target, &moved] {
        let s2 = spectrum(mesh);
        let shape2 = SpectralShape::from_spectrum(mesh, &s2).unwrap();
        maps.push(dense_map(&shape1, &shape2, &pairs, &params()).unwrap());
    }
    let agree = maps[0]
        .p2p_12
        .iter()
        .zip(&maps[1].p2p_12)
        .filter(|(a, b)| a == b)
        .count();
    let (e0, e1) = (
        mean_error(&target, &maps[0].p2p_12, &truth),
        mean_error(&moved, &maps[1].p2p_12, &truth),
    );
    println!(
        "invariance: {agree} of {} agree, errors {e0:.4} {e1:.4}",
        truth.len()
    );
    // The eigensolver sees a different (rounded) matrix: within repeated or
    // close eigenvalues its basis may rotate, which moves a few matches by
    // a vertex or two; the maps must agree almost everywhere.
    assert!(agree as f64 >= 0.98 * truth.len() as f64);
    assert!((e0 - e1).abs() < 1e-3);
    assert!((maps[0].orientation_score - maps[1].orientation_score).abs() < 0.02);
}

/// ZoomOut on a third of the vertices (farthest-point or seeded random
/// samples) followed by the full-resolution conversion is as accurate.
#[test]
fn subsampled_zoomout() {
    let source = articulated_figure(4, [0.0; ARTICULATED_JOINTS]);
    let target = articulated_figure(4, POSE);
    let (s1, s2) = (spectrum(&source), spectrum(&target));
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let shape2 = SpectralShape::from_spectrum(&target, &s2).unwrap();
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let pairs = noisy_correspondences(&source, &truth);
    for samples in [
        ZoomOutSamples::FarthestPoint { count: 800 },
        ZoomOutSamples::Random {
            count: 800,
            seed: 5,
        },
    ] {
        let p = DenseMapParams {
            samples,
            ..params()
        };
        let map = dense_map(&shape1, &shape2, &pairs, &p).unwrap();
        let again = dense_map(&shape1, &shape2, &pairs, &p).unwrap();
        assert_eq!(map.p2p_12, again.p2p_12, "deterministic");
        assert_eq!(map.info.zoomout.source_samples, 800);
        let error = mean_error(&target, &map.p2p_12, &truth);
        println!("{samples:?}: mean error {error:.4}");
        assert!(error <= 0.03, "{samples:?}: mean geodesic error {error}");
    }
}

/// Bad input gives typed errors, not panics.
#[test]
fn bad_input_is_reported() {
    use shape_corr::DenseMapError;
    let mesh = articulated_figure(2, [0.0; ARTICULATED_JOINTS]);
    let s = spectrum(&mesh);
    let shape = SpectralShape::from_spectrum(&mesh, &s).unwrap();
    let n = mesh.n_vertices();
    let good: Vec<(usize, usize, f64)> = (0..5).map(|i| (i * 7, i * 7, 1.0)).collect();
    let run =
        |pairs: &[(usize, usize, f64)], p: &DenseMapParams| dense_map(&shape, &shape, pairs, p);

    let mut out_of_bounds = good.clone();
    out_of_bounds[2].1 = n;
    assert!(matches!(
        run(&out_of_bounds, &params()),
        Err(DenseMapError::CorrespondenceOutOfBounds { index: 2, .. })
    ));
    let mut negative = good.clone();
    negative[1].2 = -1.0;
    assert!(matches!(
        run(&negative, &params()),
        Err(DenseMapError::InvalidConfidence { index: 1, .. })
    ));
    assert!(matches!(
        run(&good[..2], &params()),
        Err(DenseMapError::TooFewCorrespondences { given: 2, .. })
    ));
    let too_large = DenseMapParams {
        k_initial: K + 1,
        ..params()
    };
    assert!(matches!(
        run(&good, &too_large),
        Err(DenseMapError::BasisTooLarge { requested, .. }) if requested == K + 1
    ));
    let no_step = DenseMapParams {
        zoomout_step: 0,
        ..params()
    };
    assert!(matches!(
        run(&good, &no_step),
        Err(DenseMapError::InvalidParameter { name: "step", .. })
    ));
    let bad_times = DenseMapParams {
        descriptor: shape_corr::CorrespondenceDescriptor::HeatKernelMaps { times: vec![-1.0] },
        ..params()
    };
    assert!(matches!(
        run(&good, &bad_times),
        Err(DenseMapError::InvalidParameter { name: "times", .. })
    ));
    assert!(matches!(
        orientation_score(&mesh, &mesh, &[0; 3]),
        Err(DenseMapError::MapLengthMismatch { len: 3, .. })
    ));
    let other = icosphere(1);
    assert!(matches!(
        SpectralShape::from_spectrum(&other, &s),
        Err(DenseMapError::SpectrumShapeMismatch { .. })
    ));
}

/// The geodesic-Gaussian descriptors work as well as heat kernel maps.
#[test]
fn geodesic_gaussian_descriptors() {
    let source = articulated_figure(4, [0.0; ARTICULATED_JOINTS]);
    let target = articulated_figure(4, POSE);
    let (s1, s2) = (spectrum(&source), spectrum(&target));
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let shape2 = SpectralShape::from_spectrum(&target, &s2).unwrap();
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let pairs = noisy_correspondences(&source, &truth);
    let p = DenseMapParams {
        descriptor: shape_corr::CorrespondenceDescriptor::GeodesicGaussians {
            widths: vec![0.05, 0.1, 0.2],
        },
        ..params()
    };
    let map = dense_map(&shape1, &shape2, &pairs, &p).unwrap();
    let error = mean_error(&target, &map.p2p_12, &truth);
    println!("geodesic gaussians: mean error {error:.4}");
    assert!(error <= 0.03, "mean geodesic error {error}");
}

/// 10 right and 6 wrong correspondences: robust reweighting rejects the wrong
/// ones; without it the map is wrong after plain ZoomOut (the bidirectional
/// one recovers from this start either way, so it is off here).
#[test]
fn robust_reweighting_rejects_wrong_correspondences() {
    let source = articulated_figure(4, [0.0; ARTICULATED_JOINTS]);
    let target = articulated_figure(4, POSE);
    let (s1, s2) = (spectrum(&source), spectrum(&target));
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let shape2 = SpectralShape::from_spectrum(&target, &s2).unwrap();
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let points = fps(&source, 26);
    let mut pairs: Vec<(usize, usize, f64)> = points[..10].iter().map(|&a| (a, a, 1.0)).collect();
    for w in 0..6 {
        pairs.push((points[20 + w], points[(w * 7 + 3) % 20], 1.0));
    }
    let plain_zoomout = DenseMapParams {
        reverse_samples: 0,
        ..params()
    };
    let robust = dense_map(&shape1, &shape2, &pairs, &plain_zoomout).unwrap();
    let plain = dense_map(
        &shape1,
        &shape2,
        &pairs,
        &DenseMapParams {
            robust_iterations: 0,
            ..plain_zoomout
        },
    )
    .unwrap();
    let default = dense_map(&shape1, &shape2, &pairs, &params()).unwrap();
    assert!(mean_error(&target, &default.p2p_12, &truth) <= 0.03);
    let error_robust = mean_error(&target, &robust.p2p_12, &truth);
    let error_plain = mean_error(&target, &plain.p2p_12, &truth);
    let weights = &robust.info.correspondence_weights;
    let rejected_wrong = weights[10..].iter().filter(|&&w| w == 0.0).count();
    let rejected_right = weights[..10].iter().filter(|&&w| w == 0.0).count();
    println!(
        "robust: error {error_robust:.4}, rejected {rejected_wrong} of 6 wrong, {rejected_right} of 10 right; plain: error {error_plain:.4}"
    );
    assert!(error_robust <= 0.03, "robust: {error_robust}");
    assert!(rejected_wrong >= 4 && rejected_right <= 1);
    assert!(error_plain > 0.03, "plain: {error_plain}");
}

/// The left-right reflection found from the spectrum alone is the mirror
/// map of the symmetric figure, in a bent pose too.
#[test]
fn intrinsic_reflection_of_a_symmetric_figure() {
    let rest = symmetric_figure([0.0; 6]);
    let mirror = mirror_permutation(&rest);
    for angles in [[0.0; 6], [0.5, 0.5, -0.4, -0.4, 0.3, 0.2]] {
        let mesh = symmetric_figure(angles);
        let s = spectrum(&mesh);
        let shape = SpectralShape::from_spectrum(&mesh, &s).unwrap();
        let reflection = intrinsic_reflection(&shape, &ReflectionParams::default())
            .unwrap()
            .expect("the figure is symmetric");
        let error = mean_error(&mesh, &reflection.p2p, &mirror);
        println!(
            "pose {angles:?}: error to the mirror map {error:.4}, score {:.3}",
            reflection.orientation_score
        );
        assert!(error < 0.03, "reflection error {error}");
        assert!(reflection.orientation_score < -0.5);
    }
}

/// Correspondences sent to the mirror side, all of them or only those on
/// one arm and one leg, give a wrong map; the repair with the target's
/// reflection gives the right one, and so does the repair with the source's.
#[test]
fn mirror_repair_fixes_whole_and_partial_flips() {
    let source = symmetric_figure([0.0; 6]);
    // Bent symmetrically: the target's intrinsic reflection is exact (with
    // one-sided bends it is only approximate, 0.09 mean error for the pose
    // [0.6, -0.3, 0.4, -0.5, 0.3, 0.5], and so is the repair).
    let target = symmetric_figure([0.5, 0.5, -0.4, -0.4, 0.3, 0.2]);
    let mirror = mirror_permutation(&source);
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let (s1, s2) = (spectrum(&source), spectrum(&target));
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let shape2 = SpectralShape::from_spectrum(&target, &s2).unwrap();
    let reflect = |shape: &SpectralShape<'_>| {
        intrinsic_reflection(shape, &ReflectionParams::default())
            .unwrap()
            .expect("the figure is symmetric")
    };
    let (source_reflection, target_reflection) = (reflect(&shape1), reflect(&shape2));
    let dense_params = DenseMapParams {
        orientation_weight: 0.0,
        ..params()
    };
    let points = fps(&source, 24);
    let p = source.vertices();
    // Mirrored everywhere, and mirrored only on the +x side above the legs
    // and on the -x leg.
    let whole = |_: usize| true;
    let partial =
        |v: usize| (p[v][0] > 0.3 && p[v][1] > -0.5) || (p[v][0] < -0.3 && p[v][1] < -0.5);
    for (label, flipped, side) in [
        (
            "whole, target",
            &whole as &dyn Fn(usize) -> bool,
            Mirror::Target(&target_reflection),
        ),
        (
            "partial, target",
            &partial,
            Mirror::Target(&target_reflection),
        ),
        ("whole, source", &whole, Mirror::Source(&source_reflection)),
        (
            "partial, source",
            &partial,
            Mirror::Source(&source_reflection),
        ),
    ] {
        let pairs: Vec<(usize, usize, f64)> = points
            .iter()
            .map(|&v| (v, if flipped(v) { mirror[v] } else { v }, 1.0))
            .collect();
        let mirrored = pairs.iter().filter(|c| c.0 != c.1).count();
        let mapper = DenseMapper::new(&shape1, &shape2, &dense_params).unwrap();
        let map = mapper.map(&pairs).unwrap();
        let before = mean_error(&target, &map.p2p_12, &truth);
        let repair =
            repair_mirroring(&mapper, &pairs, map, side, &MirrorRepairParams::default()).unwrap();
        let after = mean_error(&target, &repair.map.p2p_12, &truth);
        println!(
            "{label}: {mirrored} of {} correspondences mirrored; error {before:.4} before, {after:.4} after ({} maps built, {} reflected, score {:.3})",
            pairs.len(),
            repair.maps_built,
            repair.reflected,
            repair.map.orientation_score
        );
        assert!(mirrored > 0);
        assert!(before > 0.06, "{label}: the flipped map is already right");
        assert!(after <= 0.03, "{label}: repaired error {after}");
    }
    // A reflection must be a self-map of the shape it belongs to.
    let short = Reflection {
        p2p: vec![0; 3],
        orientation_score: -1.0,
        signs: Vec::new(),
    };
    let pairs: Vec<(usize, usize, f64)> = points.iter().map(|&v| (v, v, 1.0)).collect();
    let mapper = DenseMapper::new(&shape1, &shape2, &dense_params).unwrap();
    for side in [Mirror::Target(&short), Mirror::Source(&short)] {
        let map = mapper.map(&pairs).unwrap();
        assert!(matches!(
            repair_mirroring(&mapper, &pairs, map, side, &MirrorRepairParams::default()),
            Err(shape_corr::DenseMapError::MapLengthMismatch { len: 3, .. })
        ));
    }
}

/// A map that is the identity on one half of a sphere and the mirror map
/// on the other: the orientation field is positive on the first half and
/// negative on the second, away from the fold.
#[test]
fn orientation_field_marks_the_mirrored_half() {
    let sphere = icosphere(3);
    let mirror = mirror_permutation(&sphere);
    let x = |v: usize| sphere.vertices()[v][0];
    let folded: Vec<usize> = (0..sphere.n_vertices())
        .map(|v| if x(v) >= 0.0 { v } else { mirror[v] })
        .collect();
    let s = spectrum(&sphere);
    let shape = SpectralShape::from_spectrum(&sphere, &s).unwrap();
    let field = orientation_field(&shape, &sphere, &folded, 20).unwrap();
    for v in 0..sphere.n_vertices() {
        if x(v) > 0.4 {
            assert!(field[v] > 0.5, "vertex {v} at x = {}: {}", x(v), field[v]);
        } else if x(v) < -0.4 {
            assert!(field[v] < -0.5, "vertex {v} at x = {}: {}", x(v), field[v]);
        }
    }
}

/// The vertex nearest to `motion(x)` for every vertex `x` of `mesh`.
fn nearest_permutation(mesh: &TriMesh, motion: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<usize> {
    let v = mesh.vertices();
    (0..v.len())
        .map(|i| {
            let m = motion(v[i]);
            (0..v.len())
                .map(|j| (j, (0..3).map(|x| (v[j][x] - m[x]).powi(2)).sum::<f64>()))
                .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a })
                .0
        })
        .collect()
}

/// A sparse result holding `correspondences` between the prepared `s` and
/// `t`, as if the sparse stage had found them, for tests of the dense stage.
fn given_matches(
    s: &PreparedShape,
    t: &PreparedShape,
    correspondences: Vec<Correspondence>,
) -> SparseMatch {
    SparseMatch {
        correspondences,
        source_features: s.feature_points.clone(),
        target_features: t.feature_points.clone(),
        assignment: Vec::new(),
        score: 0.0,
        iterations: 0,
        converged: true,
        tensor_entries: 0,
        seed: 0,
        timings: MatchTimings::default(),
    }
}

/// Sparse matches of every feature point of `s`: the extremities (its HKS
/// maxima, the first `s.hks_maxima` points) to `extremity(i, v)` for the
/// `i`-th point `v`, the other points to `other(v)`.
fn feature_point_matches(
    s: &PreparedShape,
    extremity: impl Fn(usize, usize) -> usize,
    other: impl Fn(usize) -> usize,
) -> Vec<Correspondence> {
    s.feature_points
        .iter()
        .enumerate()
        .map(|(i, &v)| Correspondence {
            source: v,
            target: if i < s.hks_maxima {
                extremity(i, v)
            } else {
                other(v)
            },
            confidence: 1.0,
        })
        .collect()
}

/// The failure the extremity map repairs: the extremities matched with left
/// and right swapped and the points in between rotated half a turn about
/// the vertical axis (left to right and front to back, which preserves
/// orientation). The map of all matches is wrong but well oriented; the map
/// of the extremities, composed with the target's reflection, is right, and
/// the matcher picks it only when `extremity_map` is on. (Source and target
/// are the same pose here: in a bent pose the extremity map is right too,
/// 0.054 mean error, but its orientation score, 0.29, falls just short of
/// `reflection_check_below`.)
#[test]
fn extremity_map_repairs_a_rotated_map() {
    let source = symmetric_figure([0.0; 6]);
    let target = symmetric_figure([0.0; 6]);
    let mirror = mirror_permutation(&source);
    let rotation = nearest_permutation(&source, |p| [-p[0], p[1], -p[2]]);
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let config = |extremity_map| MatchConfig {
        feature_points: 20,
        eigenpairs: K,
        prior_weight: Some(0.0),
        dense: DenseConfig {
            k_final: K,
            zoomout_samples: 0,
            extremity_map,
            orientation_fit: false,
            ..DenseConfig::default()
        },
        ..MatchConfig::default()
    };
    let matcher = Matcher::new(config(true)).unwrap();
    let (s, t) = (
        matcher.prepare_source(&source).unwrap(),
        matcher.prepare_target(&target).unwrap(),
    );
    assert!(s.hks_maxima >= 3, "{} HKS maxima", s.hks_maxima);
    let correspondences = feature_point_matches(&s, |_, v| mirror[v], |v| rotation[v]);
    let sparse = given_matches(&s, &t, correspondences);
    let with = matcher.dense_map(&s, &t, &sparse).unwrap();
    let without = Matcher::new(config(false))
        .unwrap()
        .dense_map(&s, &t, &sparse)
        .unwrap();
    let (error_with, error_without) = (
        mean_error(&target, &with.p2p_12, &truth),
        mean_error(&target, &without.p2p_12, &truth),
    );
    println!(
        "{} extremities; with the extremity map: error {error_with:.4}, score {:.3}; without: error {error_without:.4}, score {:.3}",
        s.hks_maxima, with.orientation_score, without.orientation_score
    );
    assert!(with.origin == MapOrigin::Extremities && !without.origin.from_extremities());
    assert!(
        error_with <= 0.03,
        "error with the extremity map {error_with}"
    );
    assert!(error_without > 0.1, "error without {error_without}");
}

/// `nonisometric_extremities = false` leaves the extremities' matches out
/// of the dense map of a non-isometric pair: with the five extremities
/// matched to one another's places (a cyclic shift) and the five other
/// feature points right, that map is right, while with them (the default,
/// or a near-isometric pair, which always uses them) it follows them off.
#[test]
fn nonisometric_pairs_can_leave_the_extremities_out() {
    let source = articulated_figure(3, [0.0; ARTICULATED_JOINTS]);
    let target = articulated_figure(3, POSE);
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let config = |pair_kind, nonisometric_extremities| MatchConfig {
        feature_points: 10,
        eigenpairs: K,
        prior_weight: Some(0.0),
        pair_kind,
        restarts: 1,
        dense: DenseConfig {
            k_final: K,
            zoomout_samples: 0,
            nonisometric_extremities,
            ..DenseConfig::default()
        },
        ..MatchConfig::default()
    };
    let matcher = Matcher::new(config(PairKind::NonIsometric, false)).unwrap();
    let (s, t) = (
        matcher.prepare_source(&source).unwrap(),
        matcher.prepare_target(&target).unwrap(),
    );
    let n = s.hks_maxima;
    assert!(n >= 3, "{n} HKS maxima");
    let correspondences = feature_point_matches(
        &s,
        |i, _| truth[s.feature_points[(i + 1) % n]],
        |v| truth[v],
    );
    let sparse = given_matches(&s, &t, correspondences);
    let error = |pair_kind, nonisometric_extremities| {
        let map = Matcher::new(config(pair_kind, nonisometric_extremities))
            .unwrap()
            .dense_map(&s, &t, &sparse)
            .unwrap();
        mean_error(&target, &map.p2p_12, &truth)
    };
    let (without, with, near_isometric) = (
        error(PairKind::NonIsometric, false),
        error(PairKind::NonIsometric, true),
        error(PairKind::NearIsometric, false),
    );
    println!(
        "{n} extremities; error without them {without:.4}, with them {with:.4}, near-isometric {near_isometric:.4}"
    );
    assert!(without <= 0.03, "error without the extremities {without}");
    assert!(with > 0.06, "error with the extremities {with}");
    // Its repairs recover part of the map (0.058 when this was written).
    assert!(
        near_isometric > 0.03,
        "error of the near-isometric pair {near_isometric}"
    );
}

/// The matcher and the sparse matches of the rotation and twist check
/// tests: every feature point of the symmetric figure (one pose for both
/// shapes) sent to `image[v]`, and the dense map with `dense` (its
/// sizes set for the small figure).
fn single_pose_case(
    dense: &DenseConfig,
    image: impl Fn(usize) -> usize,
) -> (TriMesh, shape_corr::DenseCorrespondence) {
    let source = symmetric_figure([0.0; 6]);
    let target = symmetric_figure([0.0; 6]);
    let matcher = Matcher::new(MatchConfig {
        feature_points: 20,
        eigenpairs: K,
        prior_weight: Some(0.0),
        dense: DenseConfig {
            k_final: K,
            zoomout_samples: 0,
            ..dense.clone()
        },
        ..MatchConfig::default()
    })
    .unwrap();
    let (s, t) = (
        matcher.prepare_source(&source).unwrap(),
        matcher.prepare_target(&target).unwrap(),
    );
    assert!(s.hks_maxima >= 3, "{} HKS maxima", s.hks_maxima);
    let correspondences = s
        .feature_points
        .iter()
        .map(|&v| Correspondence {
            source: v,
            target: image(v),
            confidence: 1.0,
        })
        .collect();
    let sparse = given_matches(&s, &t, correspondences);
    let dense = matcher.dense_map(&s, &t, &sparse).unwrap();
    (target, dense)
}

/// [`single_pose_case`] with only the rotation check (on or off) among the
/// repairs, so that only it can change the map.
fn rotation_check_case(
    rotation_check: bool,
    check_below: f64,
    image: impl Fn(usize) -> usize,
) -> (TriMesh, shape_corr::DenseCorrespondence) {
    single_pose_case(
        &DenseConfig {
            repair_reflection: false,
            extremity_map: false,
            rotation_check,
            rotation_check_below: check_below,
            twist_check: false,
            orientation_fit: false,
            ..DenseConfig::default()
        },
        image,
    )
}

/// The rotation check replaces a map that is poorly oriented near the
/// extremities (here a whole mirror image, which the other repairs, off
/// here, would handle first) by the map of the extremities' matches
/// composed with the reflection, and only when it is on.
#[test]
fn rotation_check_replaces_a_map_mirrored_at_the_extremities() {
    let mirror = mirror_permutation(&symmetric_figure([0.0; 6]));
    let (target, with) = rotation_check_case(true, 0.4, |v| mirror[v]);
    let (_, without) = rotation_check_case(false, 0.4, |v| mirror[v]);
    let truth: Vec<usize> = (0..target.n_vertices()).collect();
    let (error_with, error_without) = (
        mean_error(&target, &with.p2p_12, &truth),
        mean_error(&target, &without.p2p_12, &truth),
    );
    println!(
        "with the check: error {error_with:.4}, score {:.3}; without: error {error_without:.4}, score {:.3}",
        with.orientation_score, without.orientation_score
    );
    assert!(with.origin == MapOrigin::RotationCheck && with.origin.from_extremities());
    assert_ne!(without.origin, MapOrigin::RotationCheck);
    assert!(with.reflection.is_some() && without.reflection.is_none());
    assert!(error_with <= 0.03, "error with the check {error_with}");
    assert!(error_without > 0.1, "error without {error_without}");
}

/// A right map stays: checked on every pair (`rotation_check_below` above
/// any score), the rotation check must not trade true matches for their
/// reflection.
#[test]
fn rotation_check_keeps_a_right_map() {
    let (target, checked) = rotation_check_case(true, 1.1, |v| v);
    let (_, unchecked) = rotation_check_case(false, 1.1, |v| v);
    let truth: Vec<usize> = (0..target.n_vertices()).collect();
    assert_ne!(checked.origin, MapOrigin::RotationCheck);
    assert!(
        checked.reflection.is_some(),
        "the check searched a reflection"
    );
    assert_eq!(checked.p2p_12, unchecked.p2p_12);
    assert!(mean_error(&target, &checked.p2p_12, &truth) <= 0.03);
}

/// The twist check on a map twisted at the waist: the matches on the arms
/// are turned half a turn about the long axis (left to right), the others
/// right. With only the twist check among the repairs (run on every map),
/// the map of the arms' cells composed with the reflection replaces it;
/// without, it stays wrong; a right map stays.
#[test]
fn twist_check_untwists_a_map_with_the_arms_turned() {
    let rest = symmetric_figure([0.0; 6]);
    let half_turn = nearest_permutation(&rest, |p| [-p[0], p[1], -p[2]]);
    let image = |v: usize| {
        let p = rest.vertices()[v];
        if p[1] > 0.0 && p[0].abs() > 0.5 {
            half_turn[v]
        } else {
            v
        }
    };
    let case = |twist_check, image: &dyn Fn(usize) -> usize| {
        single_pose_case(
            &DenseConfig {
                repair_reflection: false,
                extremity_map: false,
                rotation_check: false,
                twist_check,
                twist_check_below: 1.1,
                orientation_fit: false,
                ..DenseConfig::default()
            },
            image,
        )
    };
    let ((target, with), (_, without)) = (case(true, &image), case(false, &image));
    let truth: Vec<usize> = (0..target.n_vertices()).collect();
    let (error_with, error_without) = (
        mean_error(&target, &with.p2p_12, &truth),
        mean_error(&target, &without.p2p_12, &truth),
    );
    println!(
        "with the check: error {error_with:.4}, score {:.3}; without: error {error_without:.4}, score {:.3}",
        with.orientation_score, without.orientation_score
    );
    assert!(with.origin == MapOrigin::TwistCheck && without.origin != MapOrigin::TwistCheck);
    assert!(with.reflected_correspondences > 0);
    assert!(error_with <= 0.03, "error with the check {error_with}");
    assert!(error_without > 0.05, "error without {error_without}");
    let (_, right) = case(true, &|v| v);
    assert_ne!(right.origin, MapOrigin::TwistCheck);
    assert!(mean_error(&target, &right.p2p_12, &truth) <= 0.03);
}

/// The orientation fit end to end: with sparse matches only on the plane of
/// symmetry of a posed figure, the plain fit (plain ZoomOut, the other
/// repairs off) comes out mirrored or mixed; the same matches fitted with
/// the orientation-preserving term replace it only when the fit is on, and
/// only for a near-isometric pair.
#[test]
fn orientation_fit_replaces_a_map_reversed_by_the_plain_fit() {
    let source = symmetric_figure([0.0; 6]);
    let target = symmetric_figure([0.7, -0.3, 0.4, -0.6, 0.3, 0.5]);
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let pairs = plane_correspondences(&source);
    let case = |orientation_fit, pair_kind| {
        let matcher = Matcher::new(MatchConfig {
            feature_points: 8,
            pair_kind,
            eigenpairs: K,
            prior_weight: Some(0.0),
            dense: DenseConfig {
                k_final: K,
                zoomout_samples: 0,
                zoomout_reverse_samples: 0,
                repair_reflection: false,
                extremity_map: false,
                rotation_check: false,
                twist_check: false,
                twist_check_below: 1.1,
                orientation_fit,
                ..DenseConfig::default()
            },
            ..MatchConfig::default()
        })
        .unwrap();
        let (s, t) = (
            matcher.prepare_source(&source).unwrap(),
            matcher.prepare_target(&target).unwrap(),
        );
        let correspondences = pairs
            .iter()
            .map(|&(a, b, _)| Correspondence {
                source: a,
                target: b,
                confidence: 1.0,
            })
            .collect();
        let sparse = given_matches(&s, &t, correspondences);
        matcher.dense_map(&s, &t, &sparse).unwrap()
    };
    let (with, without) = (
        case(true, PairKind::NearIsometric),
        case(false, PairKind::NearIsometric),
    );
    let (error_with, error_without) = (
        mean_error(&target, &with.p2p_12, &truth),
        mean_error(&target, &without.p2p_12, &truth),
    );
    println!(
        "with the fit: error {error_with:.4}, score {:.3}; without: error {error_without:.4}, score {:.3}",
        with.orientation_score, without.orientation_score
    );
    assert!(
        with.origin == MapOrigin::OrientationFit && without.origin != MapOrigin::OrientationFit
    );
    assert_eq!(with.reflected_correspondences, 0);
    assert!(error_with <= 0.03, "error with the fit {error_with}");
    assert!(error_without > 0.06, "error without {error_without}");
    assert!(with.orientation_score > without.orientation_score);
    // Its distortion test assumes kept geodesic distances: other pairs skip it.
    let other_shapes = case(true, PairKind::NonIsometric);
    assert_ne!(other_shapes.origin, MapOrigin::OrientationFit);
}

/// `map_with_orientation_weight` with the mapper's own weight is `map`;
/// a weight that is not a finite non-negative number is an error.
#[test]
fn mapper_orientation_weight_override() {
    let source = articulated_figure(3, [0.0; ARTICULATED_JOINTS]);
    let target = articulated_figure(3, POSE);
    let (s1, s2) = (spectrum(&source), spectrum(&target));
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let shape2 = SpectralShape::from_spectrum(&target, &s2).unwrap();
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let correspondences = noisy_correspondences(&source, &truth);
    let mapper = DenseMapper::new(&shape1, &shape2, &params()).unwrap();
    let own = mapper
        .map_with_orientation_weight(&correspondences, params().orientation_weight)
        .unwrap();
    assert_eq!(own.p2p_12, mapper.map(&correspondences).unwrap().p2p_12);
    let other_weight = if params().orientation_weight > 0.0 {
        0.0
    } else {
        0.1
    };
    let other = mapper
        .map_with_orientation_weight(&correspondences, other_weight)
        .unwrap();
    assert_ne!(other.initial_fmap_12, own.initial_fmap_12);
    assert!(mean_error(&target, &other.p2p_12, &truth) <= 0.03);
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        assert!(
            mapper
                .map_with_orientation_weight(&correspondences, bad)
                .is_err()
        );
    }
}

/// The heat kernel energy is lower for the true map than for the same map
/// followed by a half turn about the vertical axis (front and back swapped
/// along with left and right, which preserves orientation), and it does not
/// change when the target is scaled.
#[test]
fn heat_kernel_energy_prefers_the_true_map_and_ignores_scale() {
    let source = symmetric_figure([0.0; 6]);
    let target = symmetric_figure([0.5, 0.5, -0.4, -0.4, 0.3, 0.2]);
    let scaled = target.map_vertices(|p| p.map(|c| 3.0 * c)).unwrap();
    let rotation = nearest_permutation(&source, |p| [-p[0], p[1], -p[2]]);
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let (s1, s2, s3) = (spectrum(&source), spectrum(&target), spectrum(&scaled));
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let shape2 = SpectralShape::from_spectrum(&target, &s2).unwrap();
    let shape3 = SpectralShape::from_spectrum(&scaled, &s3).unwrap();
    let true_energy = heat_kernel_energy(&shape1, &shape2, &truth).unwrap();
    let rotated_energy = heat_kernel_energy(&shape1, &shape2, &rotation).unwrap();
    let scaled_energy = heat_kernel_energy(&shape1, &shape3, &truth).unwrap();
    println!(
        "true {true_energy:.4}, rotated {rotated_energy:.4}, scaled target {scaled_energy:.4}"
    );
    assert!(2.0 * true_energy < rotated_energy);
    assert!((scaled_energy - true_energy).abs() < 1e-6 * true_energy.max(1e-12) + 1e-9);
    assert!(matches!(
        heat_kernel_energy(&shape1, &shape2, &truth[1..]),
        Err(shape_corr::DenseMapError::MapLengthMismatch { .. })
    ));
}

/// ZoomOut's heat kernel guidance keeps an exact map exact (from the
/// identity functional map of a shape to itself the map stays the identity,
/// at every step and at full resolution), and on two poses of the
/// articulated figure the guided map is as accurate as the plain one.
#[test]
fn heat_kernel_guidance_keeps_exact_maps_and_accuracy() {
    let mesh = articulated_figure(4, POSE);
    let s = spectrum(&mesh);
    let shape = SpectralShape::from_spectrum(&mesh, &s).unwrap();
    let identity_fmap = Mat::<f64>::identity(20, 20);
    let guided = ZoomOutParams {
        k_final: K,
        samples: ZoomOutSamples::All,
        hks_weight: 1.0,
        ..ZoomOutParams::default()
    };
    let result = zoomout(&shape, &shape, identity_fmap.as_ref(), &guided).unwrap();
    assert!(result.p2p_12.iter().enumerate().all(|(v, &w)| v == w));

    let source = articulated_figure(4, [0.0; ARTICULATED_JOINTS]);
    let s1 = spectrum(&source);
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let pairs = noisy_correspondences(&source, &truth);
    let error = |hks_weight: f64| {
        let map = dense_map(
            &shape1,
            &shape,
            &pairs,
            &DenseMapParams {
                hks_weight,
                ..params()
            },
        )
        .unwrap();
        mean_error(&mesh, &map.p2p_12, &truth)
    };
    let (plain, with_guidance) = (error(0.0), error(1.0));
    println!("plain {plain:.4}, guided {with_guidance:.4}");
    assert!(with_guidance <= 0.03 && with_guidance <= plain + 0.005);
}

/// Bidirectional ZoomOut unfolds a map that sends both arms of a symmetric
/// figure onto one (as maps of the cats of TOSCA sent both hind legs onto
/// one): started from the functional map of that fold, plain ZoomOut keeps
/// the arm folded, while the fit to both directions' nearest neighbours
/// recovers the true map, which covers the target.
#[test]
fn bidirectional_zoomout_unfolds_a_folded_map() {
    let source = symmetric_figure([0.0; 6]);
    let target = symmetric_figure([0.5, -0.3, 0.4, 0.2, 0.3, -0.5]);
    let mirror = mirror_permutation(&source);
    let (s1, s2) = (spectrum(&source), spectrum(&target));
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let shape2 = SpectralShape::from_spectrum(&target, &s2).unwrap();
    let fold: Vec<usize> = (0..source.n_vertices())
        .map(|v| {
            let [x, y, z] = source.vertices()[v];
            let on_left_arm = x < 0.0 && y > 0.0 && (x * x + y * y + z * z).sqrt() > 1.3;
            if on_left_arm { mirror[v] } else { v }
        })
        .collect();
    let start = fmap_from_p2p(&shape1, &shape2, &fold, 20, 20).unwrap();
    let refine = |reverse_samples: usize| {
        let params = ZoomOutParams {
            k_final: K,
            samples: ZoomOutSamples::All,
            reverse_samples,
            ..ZoomOutParams::default()
        };
        let p2p = zoomout(&shape1, &shape2, start.as_ref(), &params)
            .unwrap()
            .p2p_12;
        let mut images = p2p.clone();
        images.sort_unstable();
        images.dedup();
        let coverage = images.len() as f64 / target.n_vertices() as f64;
        let identity: Vec<usize> = (0..source.n_vertices()).collect();
        let error = mean_error(&target, &p2p, &identity).min(mean_error(&target, &p2p, &mirror));
        (coverage, error)
    };
    let (plain, both) = (refine(0), refine(1000));
    println!(
        "plain: coverage {:.3}, error {:.4}; bidirectional: coverage {:.3}, error {:.4}",
        plain.0, plain.1, both.0, both.1
    );
    assert!(
        plain.1 > 0.01,
        "the test needs a start that plain ZoomOut keeps"
    );
    assert!(both.0 > 0.98 && both.1 < 0.003);
}

/// Bidirectional ZoomOut keeps an exact map exact with every kind of
/// samples and any number of reverse samples (fewer than the samples, or
/// more, which means all of them): from the identity functional map of a
/// shape to itself both directions match every sample to itself.
#[test]
fn bidirectional_zoomout_keeps_exact_maps() {
    let mesh = articulated_figure(3, POSE);
    let s = spectrum(&mesh);
    let shape = SpectralShape::from_spectrum(&mesh, &s).unwrap();
    let start = Mat::<f64>::identity(10, 10);
    for samples in [
        ZoomOutSamples::All,
        ZoomOutSamples::FarthestPoint { count: 300 },
        ZoomOutSamples::Random {
            count: 300,
            seed: 3,
        },
    ] {
        for reverse_samples in [1, 50, 1_000_000] {
            let params = ZoomOutParams {
                k_final: 30,
                samples,
                reverse_samples,
                hks_weight: 1.0,
                ..ZoomOutParams::default()
            };
            let refined = zoomout(&shape, &shape, start.as_ref(), &params).unwrap();
            assert!(
                refined.p2p_12.iter().enumerate().all(|(v, &w)| v == w),
                "{samples:?}, {reverse_samples} reverse samples"
            );
            assert!(refined.info.orthogonality_residual < 1e-6);
        }
    }
}

/// Vertices of `mesh` within `radius` (over `sqrt(area)`) of `centre`.
fn geodesic_ball(mesh: &TriMesh, centre: usize, radius: f64) -> Vec<usize> {
    let field = EdgeGeodesics::new(mesh).distances(&[centre]).unwrap();
    let unit = mesh.area().sqrt();
    (0..mesh.n_vertices())
        .filter(|&v| field[v] <= radius * unit)
        .collect()
}

/// Two poses of the articulated figure with the true map, except that the
/// vertices near one limb's tip go to another limb's tip: the tear repair
/// maps them back near their true images and leaves every other vertex.
#[test]
fn tear_repair_maps_a_limb_tip_sent_to_another_limb_back() {
    let source = articulated_figure(4, [0.0; ARTICULATED_JOINTS]);
    let target = articulated_figure(4, POSE);
    let (s1, s2) = (spectrum(&source), spectrum(&target));
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let shape2 = SpectralShape::from_spectrum(&target, &s2).unwrap();
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    // The first two farthest-point samples are the tips of two limbs.
    let tips = fps(&source, 2);
    let cap = geodesic_ball(&source, tips[0], 0.15);
    let mut torn = truth.clone();
    for &v in &cap {
        torn[v] = truth[tips[1]];
    }
    let cap_error = |p2p: &[usize]| {
        let fields = EdgeGeodesics::new(&target)
            .distances_from_each(&cap.iter().map(|&v| truth[v]).collect::<Vec<_>>())
            .unwrap();
        let total: f64 = cap.iter().zip(&fields).map(|(&v, f)| f[p2p[v]]).sum();
        total / cap.len() as f64 / target.area().sqrt()
    };
    let before = cap_error(&torn);
    let repair = repair_tears(&shape1, &shape2, &torn, &TearRepairParams::default()).unwrap();
    let after = cap_error(&repair.p2p_12);
    // For docs/algorithm.md, step 11: the same without the bound on the
    // candidates, and with a larger basis.
    let unbounded = TearRepairParams {
        reach_factor: 1e9,
        ..TearRepairParams::default()
    };
    let unbounded = cap_error(
        &repair_tears(&shape1, &shape2, &torn, &unbounded)
            .unwrap()
            .p2p_12,
    );
    let larger = TearRepairParams {
        basis: 60,
        ..TearRepairParams::default()
    };
    let larger = cap_error(
        &repair_tears(&shape1, &shape2, &torn, &larger)
            .unwrap()
            .p2p_12,
    );
    // ZoomOut again from the repaired map (`[dense] tear_refine`).
    let refined = DenseMapper::new(&shape1, &shape2, &params())
        .unwrap()
        .refine_p2p(&repair.p2p_12)
        .unwrap();
    let refined_cap = cap_error(&refined.p2p_12);
    let refined_mean = mean_error(&target, &refined.p2p_12, &truth);
    println!(
        "tear repair: {} vertices in the cap, error {before:.3} -> {after:.3} \
         (without the bound {unbounded:.3}, with 60 eigenfunctions {larger:.3}; \
         ZoomOut again {refined_cap:.3}, mean over the shape {refined_mean:.4})",
        cap.len()
    );
    assert!(before > 0.5, "the cap is not torn off: {before}");
    assert!(after < 0.06, "cap error after the repair {after}");
    assert!(
        refined_cap < after && refined_mean < 0.03,
        "ZoomOut after the repair: cap {refined_cap}, mean {refined_mean}"
    );
    assert_eq!((repair.patches, repair.vertices), (1, cap.len()));
    let outside_kept = (0..source.n_vertices())
        .filter(|v| !cap.contains(v))
        .all(|v| repair.p2p_12[v] == torn[v]);
    assert!(outside_kept, "the repair moved vertices outside the cap");
}

/// A map without torn edges, and a torn part larger than the largest
/// repaired share, are left as they are; bad input is reported.
#[test]
fn tear_repair_leaves_whole_maps_and_large_parts_alone() {
    let source = articulated_figure(4, [0.0; ARTICULATED_JOINTS]);
    let target = articulated_figure(4, POSE);
    let (s1, s2) = (spectrum(&source), spectrum(&target));
    let shape1 = SpectralShape::from_spectrum(&source, &s1).unwrap();
    let shape2 = SpectralShape::from_spectrum(&target, &s2).unwrap();
    let truth: Vec<usize> = (0..source.n_vertices()).collect();
    let defaults = TearRepairParams::default();
    let whole = repair_tears(&shape1, &shape2, &truth, &defaults).unwrap();
    assert_eq!((whole.patches, whole.vertices), (0, 0));
    assert_eq!(whole.p2p_12, truth);

    let tips = fps(&source, 2);
    let mut torn = truth.clone();
    for v in geodesic_ball(&source, tips[0], 0.08) {
        torn[v] = truth[tips[1]];
    }
    let small_only = TearRepairParams {
        max_patch_area: 1e-4,
        ..defaults.clone()
    };
    let kept = repair_tears(&shape1, &shape2, &torn, &small_only).unwrap();
    assert_eq!(kept.patches, 0);
    assert_eq!(kept.p2p_12, torn);

    // Two limb tips, each sent to the target vertex farthest from its true
    // image: a map broken in more parts than `max_parts` is left alone,
    // and repaired with the default limit (2).
    let points = target.vertices();
    let farthest_from = |w: usize| {
        let apart = |u: usize| {
            (0..3)
                .map(|i| (points[u][i] - points[w][i]).powi(2))
                .sum::<f64>()
        };
        (0..points.len())
            .max_by(|&a, &b| apart(a).total_cmp(&apart(b)))
            .unwrap()
    };
    let mut torn = truth.clone();
    for tip in fps(&source, 2) {
        let away = farthest_from(truth[tip]);
        for v in geodesic_ball(&source, tip, 0.08) {
            torn[v] = away;
        }
    }
    let one = TearRepairParams {
        max_parts: 1,
        ..defaults.clone()
    };
    let kept = repair_tears(&shape1, &shape2, &torn, &one).unwrap();
    assert_eq!(kept.patches, 0);
    assert!(kept.p2p_12 == torn, "a map in three parts was changed");
    assert_eq!(
        repair_tears(&shape1, &shape2, &torn, &defaults)
            .unwrap()
            .patches,
        2
    );

    for bad in [
        TearRepairParams {
            jump: -0.1,
            ..defaults.clone()
        },
        TearRepairParams {
            reach_margin: f64::NAN,
            ..defaults.clone()
        },
        TearRepairParams {
            basis: 0,
            ..defaults.clone()
        },
    ] {
        assert!(matches!(
            repair_tears(&shape1, &shape2, &truth, &bad),
            Err(DenseMapError::InvalidParameter { .. })
        ));
    }
    assert!(matches!(
        repair_tears(&shape1, &shape2, &truth[1..], &defaults),
        Err(DenseMapError::MapLengthMismatch { .. })
    ));
}
