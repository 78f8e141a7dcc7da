//! A potential written on the user's side of shape-corr's `ShapePotential`
//! trait, added to the default potentials (the paper's geodesic and ESF
//! potentials and the orientation potential).
//!
//! The potential compares the heat kernel signature (HKS) at the three
//! corners of an ordered triangle of feature points. The HKS at time `t`,
//! `k_t(x, x) = sum_i exp(-lambda_i t) phi_i(x)^2`, is intrinsic (bending
//! keeps it), and `PreparedShape` already holds it at the configured time
//! `hks_time / lambda_1`. Under a scaling of the shape by `s` the HKS scales
//! by `1 / s^2` and the area by `s^2`, so `area * k_t(x, x)` is a
//! dimensionless value that two poses of one shape share. The feature of
//! the ordered triangle `(i, j, k)` is the vector of those three values in
//! that order, so a retrieved target triangle is only rewarded when its
//! corners match in the same order.
//!
//! The two shapes are two poses of `shape_features::articulated_figure`; the
//! target's vertices are shuffled, so the matcher cannot use vertex ids, and
//! the true correspondence is used only to check the result at the end.
//!
//! Run with `cargo run --example custom_potential` (a few seconds).

use hypermatch_core::FnTupleFeatures;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_pcg::Pcg64;
use shape_corr::{MatchConfig, Matcher, PotentialFeatures, PreparedShape, ShapePotential};
use shape_features::{ARTICULATED_JOINTS, EdgeGeodesics, articulated_figure};

/// The heat kernel signature of a triangle's corners, times the area.
struct HksTriangles;

impl HksTriangles {
    /// `area * k_t(x, x)` at every feature point of `shape`.
    fn corner_values(shape: &PreparedShape) -> Vec<f64> {
        let area = shape.sqrt_area * shape.sqrt_area;
        shape.feature_hks.iter().map(|&h| h * area).collect()
    }
}

impl ShapePotential for HksTriangles {
    fn name(&self) -> &'static str {
        "hks-triangles"
    }

    fn features<'a>(&self, shape: &'a PreparedShape) -> PotentialFeatures<'a> {
        let values = Self::corner_values(shape);
        let n = values.len();
        // order 3 (triangles), dimension 3 (one value per corner)
        let features = FnTupleFeatures::new(3, 3, n, move |t: &[usize], out: &mut [f64]| {
            for (o, &corner) in out.iter_mut().zip(t) {
                *o = values[corner];
            }
        });
        PotentialFeatures::Triples(Box::new(features))
    }
}

fn main() -> Result<(), shape_corr::MatchError> {
    let source = articulated_figure(4, [0.0; ARTICULATED_JOINTS]);
    let posed = articulated_figure(4, [0.8, -0.7, 0.6, 0.7, -0.5]);
    // Source vertex v is the same point of the figure as target vertex new_of_old[v].
    let mut new_of_old: Vec<usize> = (0..posed.n_vertices()).collect();
    new_of_old.shuffle(&mut Pcg64::seed_from_u64(11));
    let target = posed.permute_vertices(&new_of_old);

    // Small settings so that the example runs in seconds in the dev profile.
    let config = MatchConfig {
        feature_points: 20,
        eigenpairs: 40,
        prior_samples: 5_000,
        esf_samples: 5_000,
        ..MatchConfig::default()
    };
    let ((alpha, beta), omega) = (config.weights(), config.orientation_weight);
    let hks_weight = 0.3;
    let matcher = Matcher::new(config)?.with_potential(hks_weight, HksTriangles);
    println!(
        "potentials: geodesic {alpha}, ESF prior {beta}, orientation {omega}, {} {hks_weight}",
        HksTriangles.name()
    );

    let (s, t) = (
        matcher.prepare_source(&source)?,
        matcher.prepare_target(&target)?,
    );
    let sparse = matcher.match_prepared(&s, &t)?;
    println!(
        "{} vertices per shape: {} sparse matches, {} tensor entries, {} power iterations",
        source.n_vertices(),
        sparse.correspondences.len(),
        sparse.tensor_entries,
        sparse.iterations
    );

    // Check against the truth: normalised geodesic error on the target.
    let geodesics = EdgeGeodesics::new(&target);
    let truths: Vec<usize> = sparse
        .correspondences
        .iter()
        .map(|c| new_of_old[c.source])
        .collect();
    let fields = geodesics.distances_from_each(&truths)?;
    let errors: Vec<f64> = sparse
        .correspondences
        .iter()
        .zip(&fields)
        .map(|(c, field)| field[c.target] / t.sqrt_area)
        .collect();
    let within = errors.iter().filter(|&&e| e <= 0.1).count();
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    println!(
        "{within} of {} matches within 0.1 of the true image (mean error {mean:.4})",
        errors.len()
    );

    // The potential's premise: matched points have nearly equal values,
    // unlike two feature points taken at random.
    let (h1, h2) = (
        HksTriangles::corner_values(&s),
        HksTriangles::corner_values(&t),
    );
    let target_area = t.sqrt_area * t.sqrt_area;
    let target_local = t.local_ids();
    let matched_gap = mean_gap(sparse.correspondences.iter().map(|c| {
        let i = sparse.source_features.iter().position(|&v| v == c.source);
        // trilateration may move a match off the target's feature points
        let v = target_local[c.target].expect("matches lie on the target's mesh");
        (
            h1[i.expect("sources are feature points")],
            t.hks[v] * target_area,
        )
    }));
    let random_gap = mean_gap(h1.iter().flat_map(|&a| h2.iter().map(move |&b| (a, b))));
    println!("|area * HKS| gap: matched {matched_gap:.4}, any two points {random_gap:.4}");

    assert_eq!(sparse.correspondences.len(), 20);
    assert!(
        within * 10 >= errors.len() * 9,
        "only {within} of {} matches within 0.1",
        errors.len()
    );
    assert!(matched_gap < 0.5 * random_gap);
    Ok(())
}

/// Mean absolute difference over the pairs.
fn mean_gap(pairs: impl Iterator<Item = (f64, f64)>) -> f64 {
    let (sum, count) = pairs.fold((0.0, 0usize), |(s, n), (a, b)| (s + (a - b).abs(), n + 1));
    sum / count.max(1) as f64
}
