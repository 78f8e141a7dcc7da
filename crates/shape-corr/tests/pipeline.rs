//! End-to-end checks of the sparse matcher on generated shapes whose true
//! correspondence is known.

use shape_corr::{
    MatchConfig, Matcher, PairKind, RestartChoice, SparseMatch, SpectralShape, map_coverage,
};
use shape_features::{ARTICULATED_JOINTS, EdgeGeodesics, TriMesh, articulated_figure};

const REST: [f64; ARTICULATED_JOINTS] = [0.0; ARTICULATED_JOINTS];
const POSE: [f64; ARTICULATED_JOINTS] = [0.8, -0.7, 0.6, 0.7, -0.5];

/// A permutation of `0..n` from a seeded linear congruential shuffle.
fn shuffle(n: usize, seed: u64) -> Vec<usize> {
    let mut perm: Vec<usize> = (0..n).collect();
    let mut state = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
    for i in (1..n).rev() {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let j = (state >> 33) as usize % (i + 1);
        perm.swap(i, j);
    }
    perm
}

/// Normalised geodesic error on the target of every sparse match, given the
/// true image `truth[source_vertex]` of each source vertex.
fn errors(result: &SparseMatch, target: &TriMesh, truth: &[usize]) -> Vec<f64> {
    let geodesics = EdgeGeodesics::new(target);
    let sqrt_area = target.area().sqrt();
    result
        .correspondences
        .iter()
        .map(|c| geodesics.distances(&[truth[c.source]]).unwrap()[c.target] / sqrt_area)
        .collect()
}

fn fraction_within(errors: &[f64], threshold: f64) -> f64 {
    errors.iter().filter(|&&e| e <= threshold).count() as f64 / errors.len() as f64
}

fn config() -> MatchConfig {
    MatchConfig {
        eigenpairs: 40,
        prior_samples: 5_000,
        esf_samples: 5_000,
        ..MatchConfig::default()
    }
}

#[test]
fn recovers_the_pose_change_on_a_shuffled_target() {
    let source = articulated_figure(4, REST);
    let posed = articulated_figure(4, POSE);
    let new_of_old = shuffle(posed.n_vertices(), 7);
    let target = posed.permute_vertices(&new_of_old);
    let result = Matcher::new(config())
        .unwrap()
        .match_meshes(&source, &target)
        .unwrap();
    let e = errors(&result, &target, &new_of_old);
    let within = fraction_within(&e, 0.1);
    eprintln!(
        "sparse matches within 0.1: {within:.3}, mean error {:.4}",
        e.iter().sum::<f64>() / e.len() as f64
    );
    assert!(within >= 0.9, "only {within} of the matches within 0.1");
}

/// Fraction of the sparse matches of the rest figure to its unshuffled
/// pose within 0.05 (the truth is the identity), matched with `config`.
fn pose_change_within_005(config: MatchConfig) -> f64 {
    let source = articulated_figure(4, REST);
    let target = articulated_figure(4, POSE);
    let truth: Vec<usize> = (0..target.n_vertices()).collect();
    let result = Matcher::new(config)
        .unwrap()
        .match_meshes(&source, &target)
        .unwrap();
    fraction_within(&errors(&result, &target, &truth), 0.05)
}

#[test]
fn trilateration_improves_the_raw_assignment() {
    let within = |rounds| {
        pose_change_within_005(MatchConfig {
            refinement_rounds: rounds,
            ..config()
        })
    };
    let (raw, refined) = (within(0), within(3));
    eprintln!("within 0.05: raw {raw:.3}, refined {refined:.3}");
    assert!(refined > raw + 0.1, "raw {raw}, refined {refined}");
}

#[test]
fn invariant_to_rigid_motion_and_scale_and_deterministic() {
    let source = articulated_figure(4, REST);
    let target = articulated_figure(4, POSE);
    let (c, s) = (0.6_f64.cos(), 0.6_f64.sin());
    let moved = target
        .map_vertices(|p| {
            [
                3.0 * (c * p[0] - s * p[1]) + 5.0,
                3.0 * (s * p[0] + c * p[1]) - 2.0,
                3.0 * p[2] + 1.0,
            ]
        })
        .unwrap();
    let matcher = Matcher::new(config()).unwrap();
    let a = matcher.match_meshes(&source, &target).unwrap();
    let b = matcher.match_meshes(&source, &moved).unwrap();
    let again = matcher.match_meshes(&source, &target).unwrap();
    let pairs = |r: &SparseMatch| {
        r.correspondences
            .iter()
            .map(|c| (c.source, c.target))
            .collect::<Vec<_>>()
    };
    assert_eq!(pairs(&a), pairs(&again), "same seed, same output");
    let truth: Vec<usize> = (0..target.n_vertices()).collect();
    let (ea, eb) = (errors(&a, &target, &truth), errors(&b, &moved, &truth));
    let (fa, fb) = (fraction_within(&ea, 0.1), fraction_within(&eb, 0.1));
    eprintln!("within 0.1: original {fa:.3}, moved and scaled {fb:.3}");
    assert!(
        fb >= 0.9 && (fa - fb).abs() <= 0.1,
        "original {fa}, moved {fb}"
    );
}

/// The heat kernel chirality reaches the orientation potential: on a mirror
/// image of the figure (same feature points, by symmetry of every intrinsic
/// quantity) every triple's feature is negated.
#[test]
fn chirality_features_negate_on_the_mirror_image() {
    use hypermatch_core::TupleFeatures;
    use shape_corr::{OrientationPotential, PotentialFeatures, ShapePotential};
    let mesh = articulated_figure(3, POSE);
    let mirrored = mesh.mirrored();
    let matcher = Matcher::new(MatchConfig {
        feature_points: 12,
        orientation_time: 0.02,
        prior_weight: Some(0.0),
        ..config()
    })
    .unwrap();
    let (a, b) = (
        matcher.prepare_source(&mesh).unwrap(),
        matcher.prepare_source(&mirrored).unwrap(),
    );
    assert_eq!(a.feature_points, b.feature_points);
    let potential = OrientationPotential::default();
    let (PotentialFeatures::Triples(fa), PotentialFeatures::Triples(fb)) =
        (potential.features(&a), potential.features(&b))
    else {
        panic!("the orientation potential describes triples");
    };
    let (mut x, mut y) = ([0.0], [0.0]);
    let mut largest = 0.0_f64;
    for t in [[0, 1, 2], [3, 7, 5], [11, 4, 9], [2, 8, 6], [10, 0, 7]] {
        fa.features(&t, &mut x);
        fb.features(&t, &mut y);
        largest = largest.max(x[0].abs());
        assert!(
            (x[0] + y[0]).abs() <= 1e-6 * (1.0 + x[0].abs()),
            "{t:?}: {x:?} {y:?}"
        );
    }
    assert!(largest > 0.0);
}

#[test]
fn recovers_the_pose_change_with_the_chirality_potential() {
    let source = articulated_figure(4, REST);
    let posed = articulated_figure(4, POSE);
    let new_of_old = shuffle(posed.n_vertices(), 11);
    let target = posed.permute_vertices(&new_of_old);
    let config = MatchConfig {
        orientation_time: 0.02,
        ..config()
    };
    let result = Matcher::new(config)
        .unwrap()
        .match_meshes(&source, &target)
        .unwrap();
    let within = fraction_within(&errors(&result, &target, &new_of_old), 0.1);
    assert!(within >= 0.9, "only {within} of the matches within 0.1");
}

/// Trilateration with the heat kernel signature term still recovers the
/// pose change, and is as precise as without it.
#[test]
fn signature_term_in_trilateration_keeps_the_matches_right() {
    let source = articulated_figure(4, REST);
    let posed = articulated_figure(4, POSE);
    let new_of_old = shuffle(posed.n_vertices(), 13);
    let target = posed.permute_vertices(&new_of_old);
    let errors_with = |weight: f64| {
        let config = MatchConfig {
            refinement_signature_weight: weight,
            ..config()
        };
        let result = Matcher::new(config)
            .unwrap()
            .match_meshes(&source, &target)
            .unwrap();
        errors(&result, &target, &new_of_old)
    };
    let (plain, with) = (errors_with(0.0), errors_with(0.003));
    let mean = |e: &[f64]| e.iter().sum::<f64>() / e.len() as f64;
    eprintln!(
        "mean error without {:.4}, with {:.4}",
        mean(&plain),
        mean(&with)
    );
    assert!(fraction_within(&with, 0.1) >= 0.9);
    assert!(mean(&with) <= mean(&plain) + 0.01);
}

/// A light single-run configuration with `seed`, for the restart tests.
fn restart_config(seed: u64) -> MatchConfig {
    MatchConfig {
        eigenpairs: 30,
        prior_samples: 2_000,
        esf_samples: 2_000,
        seed,
        restarts: 1,
        ..MatchConfig::default()
    }
}

/// Restarts: each run is the run of its seed (reseeded priors equal priors
/// prepared with that seed), the kept one has the lowest heat kernel energy
/// of them, and a well-oriented first map of a near-isometric pair is kept
/// alone.
#[test]
fn restarts_keep_the_lowest_energy_run_of_the_seeds() {
    let source = articulated_figure(3, REST);
    let target = articulated_figure(3, POSE);
    let base = restart_config(7);
    // Every seed on its own, prepared from scratch.
    let single: Vec<_> = (7..10)
        .map(|seed| {
            let matcher = Matcher::new(MatchConfig {
                seed,
                ..base.clone()
            })
            .unwrap();
            let s = matcher.prepare_source(&source).unwrap();
            let t = matcher.prepare_target(&target).unwrap();
            let reseeded = Matcher::new(base.clone())
                .unwrap()
                .prepare_source(&source)
                .unwrap()
                .reseeded(&base, seed)
                .unwrap();
            assert_eq!(reseeded.feature_descriptors, s.feature_descriptors);
            matcher.match_and_map(&s, &t).unwrap()
        })
        .collect();
    let matcher = Matcher::new(MatchConfig {
        restarts: 3,
        restart_below: 2.0,
        ..base.clone()
    })
    .unwrap();
    let s = matcher.prepare_source(&source).unwrap();
    let t = matcher.prepare_target(&target).unwrap();
    let (sparse, dense) = matcher.match_and_map(&s, &t).unwrap();
    let energies: Vec<f64> = single.iter().map(|(_, d)| d.heat_kernel_energy).collect();
    let lowest = (0..3)
        .min_by(|&a, &b| energies[a].total_cmp(&energies[b]))
        .unwrap();
    eprintln!("energies {energies:?}, kept seed {}", sparse.seed);
    // Seeds 7-9 were picked so that the first run is not the best one (seed
    // 8 is), which keeping the first run would not pass.
    assert_ne!(lowest, 0, "energies {energies:?}");
    assert_eq!(sparse.seed, 7 + lowest as u64);
    assert_eq!(dense.p2p_12, single[lowest].1.p2p_12);
    assert_eq!(dense.heat_kernel_energy, energies[lowest]);
    assert_eq!(dense.runs, 3);
    // A first map oriented at least `restart_below` is kept without restarts.
    let gated = Matcher::new(MatchConfig {
        restarts: 3,
        restart_below: single[0].1.orientation_score,
        ..base.clone()
    })
    .unwrap();
    let (gs, gd) = gated.match_and_map(&s, &t).unwrap();
    assert_eq!(gd.p2p_12, single[0].1.p2p_12);
    assert_eq!((gs.seed, gd.runs), (7, 1));
    // Different shapes restart whatever the score.
    let different = Matcher::new(MatchConfig {
        restarts: 3,
        restart_below: -2.0,
        pair_kind: PairKind::NonIsometric,
        ..base.clone()
    })
    .unwrap();
    let (s2, t2) = (
        different.prepare_source(&source).unwrap(),
        different.prepare_target(&target).unwrap(),
    );
    assert_eq!(different.match_and_map(&s2, &t2).unwrap().1.runs, 3);
    // One restart is the plain pipeline.
    let plain = Matcher::new(base.clone()).unwrap();
    let (ps, pd) = plain.match_and_map(&s, &t).unwrap();
    let direct = plain.match_prepared(&s, &t).unwrap();
    assert_eq!(ps.correspondences, direct.correspondences);
    assert_eq!(pd.p2p_12, plain.dense_map(&s, &t, &direct).unwrap().p2p_12);
    assert!(
        Matcher::new(MatchConfig {
            restarts: 0,
            ..base
        })
        .is_err()
    );
}

/// Restarts of a non-isometric pair: the kept run is the seeds' run (each
/// checked and repaired) whose map covers the most of the target, or with
/// `RestartChoice::HeatKernelEnergy` the one of lowest energy.
#[test]
fn nonisometric_restarts_keep_the_run_of_largest_coverage() {
    let source = articulated_figure(3, REST);
    // A finer target, which the source's images cannot cover whole.
    let target = articulated_figure(4, POSE);
    let base = MatchConfig {
        pair_kind: PairKind::NonIsometric,
        ..restart_config(10)
    };
    let single: Vec<_> = (10..13)
        .map(|seed| {
            let matcher = Matcher::new(MatchConfig {
                seed,
                ..base.clone()
            })
            .unwrap();
            let s = matcher.prepare_source(&source).unwrap();
            let t = matcher.prepare_target(&target).unwrap();
            let spectral = (
                SpectralShape::from_spectrum(&s.mesh, &s.spectrum).unwrap(),
                SpectralShape::from_spectrum(&t.mesh, &t.spectrum).unwrap(),
            );
            let (_, dense) = matcher.match_and_map(&s, &t).unwrap();
            let coverage = map_coverage(&spectral.0, &spectral.1, &dense.p2p_12).unwrap();
            (dense, coverage)
        })
        .collect();
    let coverages: Vec<f64> = single.iter().map(|(_, c)| *c).collect();
    let energies: Vec<f64> = single.iter().map(|(d, _)| d.heat_kernel_energy).collect();
    eprintln!("coverages {coverages:?}, energies {energies:?}");
    let largest = (0..3)
        .max_by(|&a, &b| coverages[a].total_cmp(&coverages[b]).then(b.cmp(&a)))
        .unwrap();
    let lowest = (0..3)
        .min_by(|&a, &b| energies[a].total_cmp(&energies[b]))
        .unwrap();
    // Seeds 10-12 were picked so that the largest coverage is neither the
    // first run (seed 12 against 10) nor the lowest energy (seed 10).
    assert!(
        largest != 0 && largest != lowest,
        "{coverages:?} {energies:?}"
    );
    for (choice, kept) in [
        (RestartChoice::Coverage, largest),
        (RestartChoice::HeatKernelEnergy, lowest),
    ] {
        let matcher = Matcher::new(MatchConfig {
            restarts: 3,
            restart_choice: choice,
            ..base.clone()
        })
        .unwrap();
        let s = matcher.prepare_source(&source).unwrap();
        let t = matcher.prepare_target(&target).unwrap();
        let (sparse, dense) = matcher.match_and_map(&s, &t).unwrap();
        assert_eq!(sparse.seed, 10 + kept as u64, "{choice:?}");
        assert_eq!(dense.p2p_12, single[kept].0.p2p_12, "{choice:?}");
        assert_eq!(dense.runs, 3);
    }
}

#[test]
fn discrete_ascent_raises_the_accuracy_of_the_raw_assignment() {
    // The raw assignment between feature points (no trilateration), so that
    // the matches are the discretisation's own.
    let within = |ascent_rounds| {
        pose_change_within_005(MatchConfig {
            ascent_rounds,
            refinement_rounds: 0,
            ..config()
        })
    };
    let (plain, ascended) = (within(0), within(20));
    eprintln!("raw matches within 0.05: {plain:.3} without ascent, {ascended:.3} with");
    // Measured: 0.367 without, 0.433 with.
    assert!(ascended > plain, "without {plain}, with {ascended}");
}

/// Trilateration's anchor weighting against brute force: one round with
/// every match an anchor moves match `i` to the vertex minimising
/// `sum_j w_ij min(r_ij(v)^2, tau^2)`, `w_ij = exp(-(d_S(a_i, a_j) / s)^2)`;
/// a huge scale weighs all anchors alike, as scale 0 does.
#[test]
fn trilateration_weighs_anchors_by_their_source_distance() {
    use shape_corr::{TrilaterationParams, refine_by_trilateration};
    let source = articulated_figure(3, REST);
    let target = articulated_figure(3, POSE);
    let matcher = Matcher::new(MatchConfig {
        feature_points: 12,
        ..config()
    })
    .unwrap();
    let (s, t) = (
        matcher.prepare_source(&source).unwrap(),
        matcher.prepare_target(&target).unwrap(),
    );
    let n = s.feature_points.len();
    // Deliberately wrong matches (a rotation of the feature order) so that
    // the weighting decides where they go.
    let matches: Vec<(usize, usize, f64)> = (0..n)
        .map(|i| (i, t.feature_points[(i + 3) % n], 1.0))
        .collect();
    let params = |scale: f64| TrilaterationParams {
        rounds: 1,
        anchor_fraction: 1.0,
        anchor_scale: scale,
        ..TrilaterationParams::default()
    };
    let run = |scale: f64| {
        refine_by_trilateration(&s, &t, &matches, &params(scale))
            .unwrap()
            .targets
    };
    let tau2 = params(0.0).robust_threshold.powi(2);
    let fields = t
        .geodesics
        .distances_from_each(&matches.iter().map(|m| m.1).collect::<Vec<_>>())
        .unwrap();
    for scale in [0.2, 0.5] {
        let brute: Vec<usize> = (0..n)
            .map(|i| {
                let cost = |v: usize| -> f64 {
                    (0..n)
                        .filter(|&j| j != i)
                        .map(|j| {
                            let d = s.feature_distances[i * n + j];
                            let r = fields[j][v] / t.sqrt_area - d;
                            (-(d / scale).powi(2)).exp() * (r * r).min(tau2)
                        })
                        .sum()
                };
                // The current vertex wins ties, as in the implementation.
                (0..t.mesh.n_vertices()).fold(matches[i].1, |best, v| {
                    if cost(v) < cost(best) { v } else { best }
                })
            })
            .collect();
        assert_eq!(run(scale), brute, "scale {scale}");
    }
    assert_eq!(run(1e9), run(0.0));
    assert_ne!(run(0.2), run(0.0), "the weighting changes nothing here");
    for bad in [-0.1, f64::NAN] {
        assert!(refine_by_trilateration(&s, &t, &matches, &params(bad)).is_err());
        let config = MatchConfig {
            refinement_anchor_scale: bad,
            ..config()
        };
        assert!(Matcher::new(config).is_err(), "scale {bad}");
    }
}
