//! Behaviour of the ESF descriptor on analytic point clouds.
//!
//! Tolerances. An ESF histogram is a sum of counts, so two descriptors of the
//! same surface computed from independent random triangles differ by sampling
//! noise: a bin of weight `w` holding `c` counts out of the weighted total `T`
//! has value `h = w c / T` and (Poisson) variance `w^2 c / T^2 = w h / T`, so
//! the expected squared L2 distance between two independent descriptors is
//! about `sigma^2 = 2 sum_bins w h / T` ([`noise_sigma`]; about 0.0045 for
//! 20,000 triangles). Resampled surfaces and changed seeds are held to
//! `3 sigma`. Translation and uniform scaling leave the scaled cloud, hence
//! every voxel and bin, unchanged up to rounding. A rotation keeps every D2,
//! D3 and A3 value but changes the voxelisation (the dilated surface band is
//! 3 voxels thick along an axis and up to `3 sqrt 3` along a diagonal), which
//! moves lines between the in, mixed and out classes: a systematic effect of
//! ESF (PCL has it too) of a few `sigma`. It is bounded relative to the
//! distance between different shapes: a rotated copy stays nearest to its own
//! shape and at most half way to any other.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use shape_features::{
    ESF_DESCRIPTOR_LEN, ESF_HISTOGRAM_BINS, EsfDescriptor, EsfHistogram, EsfParams, SolverError,
    esf_descriptor,
};
use std::f64::consts::PI;

const N_POINTS: usize = 20_000;

/// `n` points uniform on the square `[-1, 1]^2` in the plane `z = 0`.
fn plane_patch(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                0.0,
            ]
        })
        .collect()
}

/// `n` points uniform on a half cylinder of radius 1 and height 2.
fn cylinder_patch(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let t: f64 = rng.random_range(-PI / 2.0..PI / 2.0);
            [t.sin(), rng.random_range(-1.0..1.0), t.cos()]
        })
        .collect()
}

/// `n` points uniform (in area) on the unit-sphere cap of polar angle below
/// 60 degrees: `z` is uniform on a sphere (Archimedes).
fn sphere_cap(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let z_min = (PI / 3.0).cos();
    (0..n)
        .map(|_| {
            let z: f64 = rng.random_range(z_min..1.0);
            let phi: f64 = rng.random_range(0.0..2.0 * PI);
            let s = (1.0 - z * z).sqrt();
            [s * phi.cos(), s * phi.sin(), z]
        })
        .collect()
}

type Generator = fn(usize, u64) -> Vec<[f64; 3]>;
const SHAPES: [(&str, Generator); 3] = [
    ("plane", plane_patch),
    ("cylinder", cylinder_patch),
    ("sphere cap", sphere_cap),
];

/// `x -> scale R x + t`, `R` the rotation by `angle` about `axis` (Rodrigues).
fn similarity(
    points: &[[f64; 3]],
    axis: [f64; 3],
    angle: f64,
    scale: f64,
    t: [f64; 3],
) -> Vec<[f64; 3]> {
    let len = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    let k = axis.map(|a| a / len);
    let (s, c) = angle.sin_cos();
    points
        .iter()
        .map(|v| {
            let kxv = [
                k[1] * v[2] - k[2] * v[1],
                k[2] * v[0] - k[0] * v[2],
                k[0] * v[1] - k[1] * v[0],
            ];
            let kv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2];
            [0, 1, 2].map(|i| scale * (v[i] * c + kxv[i] * s + k[i] * kv * (1.0 - c)) + t[i])
        })
        .collect()
}

fn l2(a: &EsfDescriptor, b: &EsfDescriptor) -> f64 {
    a.as_slice()
        .iter()
        .zip(b.as_slice())
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn chi_squared(a: &EsfDescriptor, b: &EsfDescriptor) -> f64 {
    a.as_slice()
        .iter()
        .zip(b.as_slice())
        .filter(|(x, y)| **x + **y > 0.0)
        .map(|(x, y)| (x - y).powi(2) / (x + y))
        .sum()
}

fn mass(e: &EsfDescriptor, h: EsfHistogram) -> f64 {
    e.histogram(h).iter().sum()
}

/// PCL's weighted total `T` before normalisation, recovered from the D3
/// histograms, which hold exactly one count per triangle.
fn weighted_total(e: &EsfDescriptor, samples: usize) -> f64 {
    let d3: f64 = [
        EsfHistogram::D3In,
        EsfHistogram::D3Out,
        EsfHistogram::D3Mixed,
    ]
    .iter()
    .map(|&h| mass(e, h) / h.weight())
    .sum();
    samples as f64 / d3
}

/// Expected L2 distance between two independent descriptors of the same
/// surface (see the module documentation).
fn noise_sigma(e: &EsfDescriptor, samples: usize) -> f64 {
    let weighted: f64 = EsfHistogram::ALL
        .iter()
        .map(|&h| h.weight() * mass(e, h))
        .sum();
    (2.0 * weighted / weighted_total(e, samples)).sqrt()
}

#[test]
fn bins_are_pcl_counts_normalised_to_one() {
    let params = EsfParams::default();
    for (name, shape) in SHAPES {
        let e = esf_descriptor(&shape(N_POINTS, 1), &params).unwrap();
        assert_eq!(e.as_slice().len(), ESF_DESCRIPTOR_LEN);
        assert!(e.as_slice().iter().all(|&h| h >= 0.0), "{name}");
        assert!(
            (e.as_slice().iter().sum::<f64>() - 1.0).abs() < 1e-12,
            "{name}"
        );
        assert!(e.draws() >= params.samples);

        // Undo the normalisation: D2, D3 and ratio bins hold whole counts, A3
        // bins multiples of 1/32 (voxel counts of the opposite sides / 32).
        let total = weighted_total(&e, params.samples);
        let count = |h: EsfHistogram| e.histogram(h).iter().map(move |x| x / h.weight() * total);
        for h in EsfHistogram::ALL {
            let unit = if matches!(
                h,
                EsfHistogram::A3In | EsfHistogram::A3Out | EsfHistogram::A3Mixed
            ) {
                32.0
            } else {
                1.0
            };
            for c in count(h) {
                assert!(
                    (c * unit - (c * unit).round()).abs() < 1e-6,
                    "{name} {h:?}: {c}"
                );
            }
        }
        // Three sides per triangle; every mixed side also enters the ratio
        // histogram once.
        let sum = |hs: &[EsfHistogram]| hs.iter().flat_map(|&h| count(h)).sum::<f64>();
        let d2 = sum(&[
            EsfHistogram::D2In,
            EsfHistogram::D2Out,
            EsfHistogram::D2Mixed,
        ]);
        assert!(
            (d2 - 3.0 * params.samples as f64).abs() < 1e-6,
            "{name}: {d2}"
        );
        let mixed = sum(&[EsfHistogram::D2Mixed]);
        let ratio = sum(&[EsfHistogram::D2Ratio]);
        assert!((mixed - ratio).abs() < 1e-6, "{name}: {mixed} vs {ratio}");
        // The longest side and the largest triangle fall in the last bins.
        let last = |h: &[EsfHistogram]| {
            h.iter()
                .any(|&h| e.histogram(h)[ESF_HISTOGRAM_BINS - 1] > 0.0)
        };
        assert!(last(&[
            EsfHistogram::D2In,
            EsfHistogram::D2Out,
            EsfHistogram::D2Mixed
        ]));
        assert!(last(&[
            EsfHistogram::D3In,
            EsfHistogram::D3Out,
            EsfHistogram::D3Mixed
        ]));
    }
}

#[test]
fn deterministic_for_a_fixed_seed() {
    let points = sphere_cap(N_POINTS, 1);
    let params = EsfParams::default();
    let a = esf_descriptor(&points, &params).unwrap();
    let b = esf_descriptor(&points, &params).unwrap();
    assert_eq!(a, b);
    let c = esf_descriptor(&points, &EsfParams { seed: 1, ..params }).unwrap();
    assert_ne!(a, c);
}

#[test]
fn resampled_surfaces_and_new_seeds_agree_within_sampling_noise() {
    let params = EsfParams::default();
    for (name, shape) in SHAPES {
        let e = esf_descriptor(&shape(N_POINTS, 1), &params).unwrap();
        let sigma = noise_sigma(&e, params.samples);
        let resampled = esf_descriptor(&shape(N_POINTS, 2), &params).unwrap();
        let reseeded = esf_descriptor(
            &shape(N_POINTS, 1),
            &EsfParams {
                seed: 7,
                ..params.clone()
            },
        )
        .unwrap();
        eprintln!(
            "{name}: noise sigma {sigma:.4}, resampled L2 {:.4}, reseeded L2 {:.4}",
            l2(&e, &resampled),
            l2(&e, &reseeded)
        );
        assert!(
            l2(&e, &resampled) < 3.0 * sigma,
            "{name}: {} vs sigma {sigma}",
            l2(&e, &resampled)
        );
        assert!(
            l2(&e, &reseeded) < 3.0 * sigma,
            "{name}: {} vs sigma {sigma}",
            l2(&e, &reseeded)
        );
    }
}

#[test]
fn plane_cylinder_and_sphere_cap_are_told_apart() {
    let params = EsfParams::default();
    let descriptors: Vec<_> = SHAPES
        .iter()
        .map(|(_, shape)| {
            [1, 2].map(|seed| esf_descriptor(&shape(N_POINTS, seed), &params).unwrap())
        })
        .collect();
    let intra_l2 = descriptors
        .iter()
        .map(|d| l2(&d[0], &d[1]))
        .fold(0.0, f64::max);
    let intra_chi = descriptors
        .iter()
        .map(|d| chi_squared(&d[0], &d[1]))
        .fold(0.0, f64::max);
    for i in 0..SHAPES.len() {
        for j in i + 1..SHAPES.len() {
            let (a, b) = (&descriptors[i][0], &descriptors[j][0]);
            let pair = format!("{} / {}", SHAPES[i].0, SHAPES[j].0);
            eprintln!(
                "{pair}: L2 {:.4} (intra max {intra_l2:.4}), chi2 {:.4} (intra max {intra_chi:.4})",
                l2(a, b),
                chi_squared(a, b)
            );
            assert!(
                l2(a, b) > 5.0 * intra_l2,
                "{pair}: {} vs {intra_l2}",
                l2(a, b)
            );
            assert!(
                chi_squared(a, b) > 5.0 * intra_chi,
                "{pair}: {} vs {intra_chi}",
                chi_squared(a, b)
            );
        }
    }
    // What the classes mean: plane lines lie in the surface, chords of the
    // curved patches leave it.
    let d2 = |e: &EsfDescriptor| [mass(e, EsfHistogram::D2In), mass(e, EsfHistogram::D2Out)];
    let [plane_in, plane_out] = d2(&descriptors[0][0]);
    assert!(plane_in > 10.0 * plane_out);
    for curved in &descriptors[1..] {
        let [d2_in, d2_out] = d2(&curved[0]);
        assert!(d2_out > d2_in);
    }
}

#[test]
fn invariant_to_translation_and_uniform_scaling() {
    let params = EsfParams::default();
    for (name, shape) in SHAPES {
        let points = shape(N_POINTS, 1);
        let e = esf_descriptor(&points, &params).unwrap();
        let sigma = noise_sigma(&e, params.samples);
        for (scale, t) in [
            (7.3, [3.0, -100.0, 2.5]),
            (1e-3, [0.5, 0.5, 0.5]),
            (250.0, [0.0; 3]),
        ] {
            let moved = esf_descriptor(
                &similarity(&points, [0.0, 0.0, 1.0], 0.0, scale, t),
                &params,
            )
            .unwrap();
            // Same triples, same scaled cloud up to rounding: at most a few
            // counts can cross a voxel or bin boundary.
            assert!(
                l2(&e, &moved) < 0.1 * sigma,
                "{name} scale {scale}: {}",
                l2(&e, &moved)
            );
        }
    }
}

#[test]
fn rotations_change_only_the_voxel_classification() {
    let params = EsfParams::default();
    let reference: Vec<_> = SHAPES
        .iter()
        .map(|(_, shape)| esf_descriptor(&shape(N_POINTS, 1), &params).unwrap())
        .collect();
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    for (i, (name, shape)) in SHAPES.iter().enumerate() {
        let points = shape(N_POINTS, 1);
        let nearest_other = (0..SHAPES.len())
            .filter(|&j| j != i)
            .map(|j| l2(&reference[i], &reference[j]))
            .fold(f64::INFINITY, f64::min);
        for _ in 0..4 {
            let axis = [0; 3].map(|_| rng.random_range(-1.0..1.0));
            let angle = rng.random_range(0.0..PI);
            let scale = rng.random_range(0.1..10.0);
            let t = [0; 3].map(|_| rng.random_range(-5.0..5.0));
            let moved =
                esf_descriptor(&similarity(&points, axis, angle, scale, t), &params).unwrap();
            let d = l2(&reference[i], &moved);
            eprintln!("{name}: rotated L2 {d:.4}, nearest other shape {nearest_other:.4}");
            assert!(
                d < 0.5 * nearest_other,
                "{name}: rotated by {angle} about {axis:?}: {d} vs {nearest_other}"
            );
            let closest = (0..SHAPES.len())
                .min_by(|&a, &b| l2(&reference[a], &moved).total_cmp(&l2(&reference[b], &moved)))
                .unwrap();
            assert_eq!(closest, i, "{name}");
        }
    }
}

#[test]
fn minimal_and_duplicated_clouds() {
    let params = EsfParams {
        samples: 2_000,
        ..EsfParams::default()
    };
    // Three points: every accepted triple is the same right triangle with
    // legs 1 and 2 (in some order), so whatever the in/out/mixed classes,
    // the bins used are fixed: D2 at round(63 |side| / sqrt 5), D3 in the
    // last bin, A3 at round(63 angle / 90 degrees).
    let e = esf_descriptor(
        &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]],
        &params,
    )
    .unwrap();
    let e = &e;
    let used = |hs: [EsfHistogram; 3]| {
        let mut bins: Vec<usize> = hs
            .iter()
            .flat_map(|&h| (0..ESF_HISTOGRAM_BINS).filter(move |&k| e.histogram(h)[k] > 0.0))
            .collect();
        bins.sort_unstable();
        bins.dedup();
        bins
    };
    let bin = |t: f64| (63.0 * t).round() as usize;
    let sqrt5 = 5f64.sqrt();
    assert_eq!(
        used([
            EsfHistogram::D2In,
            EsfHistogram::D2Out,
            EsfHistogram::D2Mixed
        ]),
        vec![bin(1.0 / sqrt5), bin(2.0 / sqrt5), 63]
    );
    assert_eq!(
        used([
            EsfHistogram::D3In,
            EsfHistogram::D3Out,
            EsfHistogram::D3Mixed
        ]),
        vec![63]
    );
    let small = 0.5f64.atan() / (PI / 2.0);
    assert_eq!(
        used([
            EsfHistogram::A3In,
            EsfHistogram::A3Out,
            EsfHistogram::A3Mixed
        ]),
        vec![bin(small), bin(1.0 - small), 63]
    );
    // Repeated points are allowed: duplicates of a cloud still describe it.
    let points = sphere_cap(5_000, 3);
    let doubled: Vec<_> = points.iter().chain(&points).copied().collect();
    assert!(esf_descriptor(&doubled, &params).is_ok());
}

#[test]
fn bad_input_gives_typed_errors() {
    let params = EsfParams {
        samples: 100,
        ..EsfParams::default()
    };
    assert!(matches!(
        esf_descriptor(&[[0.0; 3], [1.0, 0.0, 0.0]], &params),
        Err(SolverError::EsfTooFewPoints { n_points: 2 })
    ));
    assert!(matches!(
        esf_descriptor(&[], &params),
        Err(SolverError::EsfTooFewPoints { n_points: 0 })
    ));
    let mut points = plane_patch(10, 1);
    points[4][1] = f64::NAN;
    assert!(matches!(
        esf_descriptor(&points, &params),
        Err(SolverError::EsfNonFinitePoint { point: 4 })
    ));
    assert!(matches!(
        esf_descriptor(&[[2.0, 3.0, 4.0]; 50], &params),
        Err(SolverError::EsfDegenerateCloud {
            accepted: 0,
            draws: 0,
            ..
        })
    ));
    // Collinear: every triangle is degenerate; the draws are capped.
    let line: Vec<_> = (0..50)
        .map(|i| [f64::from(i), 2.0 * f64::from(i), -f64::from(i)])
        .collect();
    match esf_descriptor(&line, &params) {
        Err(SolverError::EsfDegenerateCloud {
            n_points,
            samples,
            accepted,
            draws,
        }) => {
            assert_eq!((n_points, samples, accepted), (50, 100, 0));
            assert_eq!(draws, 100 * samples);
        }
        other => panic!("expected a degenerate-cloud error, got {other:?}"),
    }
    for bad in [
        EsfParams {
            samples: 0,
            ..params.clone()
        },
        EsfParams {
            grid_size: 63,
            ..params.clone()
        },
        EsfParams {
            grid_size: 2,
            ..params.clone()
        },
        EsfParams {
            grid_size: 512,
            ..params.clone()
        },
    ] {
        assert!(matches!(
            esf_descriptor(&plane_patch(10, 1), &bad),
            Err(SolverError::InvalidArgument(_))
        ));
    }
}

#[test]
fn other_grid_sizes_work() {
    for grid_size in [16, 100, 128] {
        let params = EsfParams {
            samples: 5_000,
            grid_size,
            ..EsfParams::default()
        };
        let e = esf_descriptor(&cylinder_patch(N_POINTS, 1), &params).unwrap();
        assert!((e.as_slice().iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}
