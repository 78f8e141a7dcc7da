//! The benchmark's evaluation protocol: per-pair geodesic errors of a
//! predicted map, set summaries, and the same summaries of the published
//! methods' stored results.
//!
//! The error of a sample is the distance on the target, along the mesh edge
//! graph ([`EdgeGeodesics`], the benchmark evaluator's own measure), between
//! its predicted and its true image, divided by the square root of the
//! target's area.

use std::fmt::Write as _;
use std::io;

use rayon::prelude::*;
use shape_features::{EdgeGeodesics, SolverError, TriMesh, farthest_point_sampling};

use super::error::BenchmarkError;
use super::scb::{BenchmarkSet, GroundTruth, Method, ModelPair, Scb};

/// Number of source samples of the plain error on shared-numbering pairs
/// (the benchmark's stored results evaluate 1024 samples).
pub const DEFAULT_SAMPLE_COUNT: usize = 1024;

/// Error thresholds of [`SetSummary::fraction_within`].
pub const FRACTION_THRESHOLDS: [f64; 3] = [0.05, 0.1, 0.25];

/// Largest threshold of the cumulative curves (the published figures' x range).
pub const CURVE_MAX_ERROR: f64 = 0.25;

/// Default number of thresholds of a cumulative curve (0 to 0.25 in steps of 0.0025).
pub const DEFAULT_CURVE_POINTS: usize = 101;

/// Up to this many partners, [`distances_to`] runs one early-stopping
/// search per partner; beyond, one full search.
const FEW_PARTNERS: usize = 4;

/// Options of [`PairEvaluator`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EvaluationParams {
    /// Number of geodesic farthest-point samples of the source at which the
    /// plain error of a shared-numbering pair is evaluated (clamped to the
    /// vertex count). Landmark pairs are evaluated at their landmarks.
    pub n_samples: usize,
}

impl Default for EvaluationParams {
    fn default() -> Self {
        Self {
            n_samples: DEFAULT_SAMPLE_COUNT,
        }
    }
}

/// The reflection-allowed error of a pair, evaluated at the landmarks.
#[derive(Debug, Clone, PartialEq)]
pub struct ReflectedEvaluation {
    /// One error per landmark, in the better labelling.
    pub errors: Vec<f64>,
    /// Mean of `errors`.
    pub mean: f64,
    /// Largest of `errors`.
    pub max: f64,
    /// Whether the reflected labelling (landmark i against target landmark
    /// `symmetry.partner(i)`) was the better one.
    pub flipped: bool,
}

/// The errors of a predicted map on one pair.
#[derive(Debug, Clone, PartialEq)]
pub struct PairEvaluation {
    /// The source vertices at which the plain error was evaluated.
    pub samples: Vec<usize>,
    /// The plain error at each of `samples` (a flipped map counts as wrong).
    pub errors: Vec<f64>,
    /// Mean of `errors`.
    pub mean: f64,
    /// Largest of `errors`.
    pub max: f64,
    /// The error allowing the whole map to be reflected.
    pub reflected: ReflectedEvaluation,
}

/// The geodesic farthest-point samples of a source mesh at which the plain
/// error of a shared-numbering pair is evaluated.
///
/// The sampling starts from shape-features' default seed, the vertex
/// farthest (in edge-graph distance) from vertex 0, so the result depends
/// only on the source mesh and `n`.
///
/// # Errors
/// [`BenchmarkError::Geodesics`] if the sampling fails.
///
/// # Example
/// ```
/// use shape_corr::benchmark::evaluation_samples;
/// use shape_features::{icosphere, EdgeGeodesics};
/// let samples = evaluation_samples(&EdgeGeodesics::new(&icosphere(3)), 100)?;
/// assert_eq!(samples.len(), 100);
/// # Ok::<(), shape_corr::benchmark::BenchmarkError>(())
/// ```
pub fn evaluation_samples(
    source_geodesics: &EdgeGeodesics,
    n: usize,
) -> Result<Vec<usize>, BenchmarkError> {
    Ok(farthest_point_sampling(source_geodesics, n, &[])?)
}

/// Evaluates maps of one pair by the benchmark protocol; build once, then
/// [`evaluate`](Self::evaluate) any number of maps (for example several
/// methods' maps on the same pair).
///
/// Plain error: on [`GroundTruth::SharedNumbering`] pairs at
/// [`EvaluationParams::n_samples`] farthest-point samples v of the source
/// ([`evaluation_samples`]), error = d_target(p2p_12\[v\], v) / sqrt(area(target)),
/// which uses the true correspondence for scoring only; on
/// [`GroundTruth::Landmarks`] pairs at the landmarks, error of landmark i =
/// d_target(p2p_12\[source_i\], target_i) / sqrt(area(target)).
///
/// Reflection-allowed error: at the landmarks, against the target landmarks
/// in their own labelling and in the labelling swapped by the symmetry; the
/// labelling of lower mean error wins (the plain one on ties).
///
/// Distances (exact edge-graph Dijkstra distances): the needed (predicted,
/// true) vertex pairs are grouped by whichever side has fewer distinct
/// vertices; from each of those roots, in parallel, a Dijkstra search runs
/// that stops as soon as the partner is settled (one per partner when a
/// root has at most 4 partners, else one full search). Pairs whose
/// predicted image is the true image cost nothing. So a good map explores
/// only small balls around the samples; the worst case (a random map)
/// costs about one full search, O((V + E) log V), per sample.
///
/// # Example
/// ```
/// use shape_corr::benchmark::{EvaluationParams, GroundTruth, LandmarkSymmetry, PairEvaluator};
/// use shape_features::{icosphere, EdgeGeodesics};
/// let sphere = icosphere(2);
/// let geodesics = EdgeGeodesics::new(&sphere);
/// let truth = GroundTruth::SharedNumbering {
///     landmarks: vec![0, 5, 9],
///     symmetry: LandmarkSymmetry::identity(3),
/// };
/// let params = EvaluationParams { n_samples: 50 };
/// let evaluator = PairEvaluator::new(&sphere, &sphere, &geodesics, &truth, &params)?;
/// let identity: Vec<usize> = (0..sphere.n_vertices()).collect();
/// let eval = evaluator.evaluate(&identity)?;
/// assert_eq!(eval.errors.len(), 50);
/// assert_eq!(eval.max, 0.0);
/// // A map sending everything to vertex 0 has positive error.
/// assert!(evaluator.evaluate(&vec![0; sphere.n_vertices()])?.mean > 0.1);
/// # Ok::<(), shape_corr::benchmark::BenchmarkError>(())
/// ```
#[derive(Debug, Clone)]
pub struct PairEvaluator<'a> {
    target_geodesics: &'a EdgeGeodesics,
    truth: &'a GroundTruth,
    n_source: usize,
    n_target: usize,
    samples: Vec<usize>,
    true_images: Vec<usize>,
    scale: f64,
}

impl<'a> PairEvaluator<'a> {
    /// Checks the ground truth against the meshes and, for shared-numbering
    /// pairs, draws the source samples.
    ///
    /// # Arguments
    /// * `source` - shape 1, the map's domain.
    /// * `target` - shape 2.
    /// * `target_geodesics` - `EdgeGeodesics::new(target)`.
    /// * `truth` - the pair's ground truth (for example from [`Scb::ground_truth`]).
    /// * `params` - the number of samples.
    ///
    /// # Errors
    /// [`BenchmarkError::GeodesicsMismatch`] if the geodesics were built on
    /// another mesh; [`BenchmarkError::ZeroArea`] if the target has no area;
    /// [`BenchmarkError::VertexCountMismatch`] for shared numbering on meshes
    /// of different sizes; [`BenchmarkError::NoSamples`] for shared numbering
    /// with `params.n_samples == 0`; [`BenchmarkError::NoLandmarks`],
    /// [`BenchmarkError::LandmarkCountMismatch`],
    /// [`BenchmarkError::SymmetrySizeMismatch`] or
    /// [`BenchmarkError::LandmarkOutOfBounds`] for inconsistent landmarks;
    /// [`BenchmarkError::Geodesics`] if the sampling fails.
    pub fn new(
        source: &TriMesh,
        target: &TriMesh,
        target_geodesics: &'a EdgeGeodesics,
        truth: &'a GroundTruth,
        params: &EvaluationParams,
    ) -> Result<Self, BenchmarkError> {
        let n_source = source.n_vertices();
        let n_target = target.n_vertices();
        if target_geodesics.n_vertices() != n_target {
            return Err(BenchmarkError::GeodesicsMismatch {
                geodesic_vertices: target_geodesics.n_vertices(),
                mesh_vertices: n_target,
            });
        }
        let area = target.area();
        if area.is_nan() || area <= 0.0 {
            return Err(BenchmarkError::ZeroArea);
        }
        let (source_lm, target_lm) = (truth.source_landmarks(), truth.target_landmarks());
        if source_lm.is_empty() {
            return Err(BenchmarkError::NoLandmarks);
        }
        if source_lm.len() != target_lm.len() {
            return Err(BenchmarkError::LandmarkCountMismatch {
                source_count: source_lm.len(),
                target_count: target_lm.len(),
            });
        }
        if truth.symmetry().len() != source_lm.len() {
            return Err(BenchmarkError::SymmetrySizeMismatch {
                symmetry_len: truth.symmetry().len(),
                landmarks: source_lm.len(),
            });
        }
        for (side, landmarks, n_vertices) in [
            ("source", source_lm, n_source),
            ("target", target_lm, n_target),
        ] {
            if let Some((landmark, &vertex)) = landmarks
                .iter()
                .enumerate()
                .find(|&(_, &v)| v >= n_vertices)
            {
                return Err(BenchmarkError::LandmarkOutOfBounds {
                    side,
                    landmark,
                    vertex,
                    n_vertices,
                });
            }
        }
        let (samples, true_images) = match truth {
            GroundTruth::SharedNumbering { .. } => {
                if n_source != n_target {
                    return Err(BenchmarkError::VertexCountMismatch {
                        source_vertices: n_source,
                        target_vertices: n_target,
                    });
                }
                if params.n_samples == 0 {
                    return Err(BenchmarkError::NoSamples);
                }
                let samples = evaluation_samples(&EdgeGeodesics::new(source), params.n_samples)?;
                (samples.clone(), samples)
            }
            GroundTruth::Landmarks { source, target, .. } => (source.clone(), target.clone()),
        };
        Ok(Self {
            target_geodesics,
            truth,
            n_source,
            n_target,
            samples,
            true_images,
            scale: 1.0 / area.sqrt(),
        })
    }

    /// The source vertices at which the plain error is evaluated.
    pub fn samples(&self) -> &[usize] {
        &self.samples
    }

    /// The true image of each of [`samples`](Self::samples) on the target.
    pub fn true_images(&self) -> &[usize] {
        &self.true_images
    }

    /// Evaluates one map.
    ///
    /// # Arguments
    /// * `p2p_12` - `n_vertices(source)` entries: `p2p_12[v]` is the target
    ///   vertex that source vertex v maps to.
    ///
    /// # Returns
    /// The plain and reflection-allowed errors. A sample whose true image
    /// lies in another connected component than its predicted image gets an
    /// infinite error.
    ///
    /// # Errors
    /// [`BenchmarkError::MapLength`] or [`BenchmarkError::MapOutOfBounds`]
    /// for a malformed map.
    pub fn evaluate(&self, p2p_12: &[usize]) -> Result<PairEvaluation, BenchmarkError> {
        if p2p_12.len() != self.n_source {
            return Err(BenchmarkError::MapLength {
                len: p2p_12.len(),
                n_vertices: self.n_source,
            });
        }
        if let Some((source_vertex, &target_vertex)) = p2p_12
            .iter()
            .enumerate()
            .find(|&(_, &t)| t >= self.n_target)
        {
            return Err(BenchmarkError::MapOutOfBounds {
                source_vertex,
                target_vertex,
                n_vertices: self.n_target,
            });
        }
        let source_lm = self.truth.source_landmarks();
        let target_lm = self.truth.target_landmarks();
        let symmetry = self.truth.symmetry();
        let n_lm = source_lm.len();
        // Queries: landmarks in their own labelling, landmarks reflected,
        // then (for shared numbering) the samples.
        let mut queries: Vec<(usize, usize)> = Vec::with_capacity(2 * n_lm + self.samples.len());
        queries.extend((0..n_lm).map(|i| (p2p_12[source_lm[i]], target_lm[i])));
        queries.extend((0..n_lm).map(|i| (p2p_12[source_lm[i]], target_lm[symmetry.partner(i)])));
        if matches!(self.truth, GroundTruth::SharedNumbering { .. }) {
            queries.extend(
                self.samples
                    .iter()
                    .zip(&self.true_images)
                    .map(|(&s, &t)| (p2p_12[s], t)),
            );
        }
        let mut errors = pair_distances(self.target_geodesics, &queries)?;
        for e in &mut errors {
            *e *= self.scale;
        }
        let flipped_errors = errors[n_lm..2 * n_lm].to_vec();
        let landmark_errors = errors[..n_lm].to_vec();
        let plain_errors = if errors.len() > 2 * n_lm {
            errors[2 * n_lm..].to_vec()
        } else {
            landmark_errors.clone()
        };
        let (same_mean, flip_mean) = (mean(&landmark_errors), mean(&flipped_errors));
        let flipped = flip_mean < same_mean;
        let reflected_errors = if flipped {
            flipped_errors
        } else {
            landmark_errors
        };
        Ok(PairEvaluation {
            samples: self.samples.clone(),
            mean: mean(&plain_errors),
            max: max(&plain_errors),
            errors: plain_errors,
            reflected: ReflectedEvaluation {
                mean: mean(&reflected_errors),
                max: max(&reflected_errors),
                errors: reflected_errors,
                flipped,
            },
        })
    }
}

/// One-shot form of [`PairEvaluator`]: evaluates a single map.
///
/// # Errors
/// Those of [`PairEvaluator::new`] and [`PairEvaluator::evaluate`].
///
/// # Example
/// ```
/// use shape_corr::benchmark::{evaluate_pair, EvaluationParams, GroundTruth, LandmarkSymmetry};
/// use shape_features::{grid, EdgeGeodesics};
/// // A 4 x 1 strip of unit cells (area 4): landmark 0 at vertex 0 is
/// // mapped to vertex 4, four edges from its true image.
/// let strip = grid(4, 1, 4.0, 1.0);
/// let truth = GroundTruth::Landmarks {
///     source: vec![0],
///     target: vec![0],
///     symmetry: LandmarkSymmetry::identity(1),
/// };
/// let mut p2p: Vec<usize> = (0..strip.n_vertices()).collect();
/// p2p[0] = 4;
/// let geodesics = EdgeGeodesics::new(&strip);
/// let eval = evaluate_pair(&p2p, &strip, &strip, &geodesics, &truth, &EvaluationParams::default())?;
/// assert!((eval.errors[0] - 4.0 / 2.0).abs() < 1e-12);
/// # Ok::<(), shape_corr::benchmark::BenchmarkError>(())
/// ```
pub fn evaluate_pair(
    p2p_12: &[usize],
    source: &TriMesh,
    target: &TriMesh,
    target_geodesics: &EdgeGeodesics,
    truth: &GroundTruth,
    params: &EvaluationParams,
) -> Result<PairEvaluation, BenchmarkError> {
    PairEvaluator::new(source, target, target_geodesics, truth, params)?.evaluate(p2p_12)
}

/// Edge-graph distance for each (a, b) query.
///
/// Queries are grouped by whichever side has fewer distinct vertices; from
/// each such root one search (in parallel over roots) finds the distances
/// to its partners. Queries with a == b are 0 without a search.
fn pair_distances(
    geodesics: &EdgeGeodesics,
    queries: &[(usize, usize)],
) -> Result<Vec<f64>, BenchmarkError> {
    let mut out = vec![0.0; queries.len()];
    let open: Vec<usize> = (0..queries.len())
        .filter(|&k| queries[k].0 != queries[k].1)
        .collect();
    let distinct = |side: fn(&(usize, usize)) -> usize| {
        let mut v: Vec<usize> = open.iter().map(|&k| side(&queries[k])).collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let (left, right) = (distinct(|q| q.0), distinct(|q| q.1));
    let from_left = left.len() <= right.len();
    let roots = if from_left { left } else { right };
    let mut by_root: Vec<Vec<usize>> = vec![Vec::new(); roots.len()];
    for &k in &open {
        let (a, b) = queries[k];
        let root = if from_left { a } else { b };
        let r = roots
            .binary_search(&root)
            .expect("every root comes from a query");
        by_root[r].push(k);
    }
    let partner = |k: usize| {
        let (a, b) = queries[k];
        if from_left { b } else { a }
    };
    let per_root: Vec<Vec<f64>> = roots
        .par_iter()
        .zip(&by_root)
        .map(|(&root, ks)| {
            let partners: Vec<usize> = ks.iter().map(|&k| partner(k)).collect();
            distances_to(geodesics, root, &partners)
        })
        .collect::<Result<_, _>>()?;
    for (ks, distances) in by_root.iter().zip(per_root) {
        for (&k, d) in ks.iter().zip(distances) {
            out[k] = d;
        }
    }
    Ok(out)
}

/// Distances from `root` to each of `partners`. With few partners, one
/// search per partner that stops as soon as the partner is settled
/// ([`EdgeGeodesics::pairwise`] on the two vertices): it only explores the
/// ball reaching the partner, so good maps are cheap. With many partners,
/// one full search.
fn distances_to(
    geodesics: &EdgeGeodesics,
    root: usize,
    partners: &[usize],
) -> Result<Vec<f64>, SolverError> {
    if partners.len() <= FEW_PARTNERS {
        partners
            .iter()
            .map(|&p| Ok(geodesics.pairwise(&[root, p])?[1]))
            .collect()
    } else {
        let field = geodesics.distances(&[root])?;
        Ok(partners.iter().map(|&p| field[p]).collect())
    }
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

fn max(values: &[f64]) -> f64 {
    values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// The errors of a set of pairs, aggregated as in the published tables and
/// figures.
#[derive(Debug, Clone, PartialEq)]
pub struct SetSummary {
    /// Number of pairs.
    pub pairs: usize,
    /// Number of samples over all pairs.
    pub samples: usize,
    /// Mean of the per-pair mean errors.
    pub average_error: f64,
    /// Mean of the per-pair maximum errors.
    pub average_max_error: f64,
    /// Fraction of all samples (pooled over pairs) with error at most
    /// 0.05, 0.1 and 0.25 ([`FRACTION_THRESHOLDS`]), in `[0, 1]`.
    pub fraction_within: [f64; 3],
    /// (threshold, fraction of all samples with error at most threshold),
    /// thresholds evenly spaced from 0 to [`CURVE_MAX_ERROR`].
    pub cumulative_curve: Vec<(f64, f64)>,
}

impl SetSummary {
    /// Aggregates per-pair error lists.
    ///
    /// # Arguments
    /// * `per_pair` - one non-empty list of sample errors per pair.
    /// * `curve_points` - number of thresholds of the cumulative curve (at least 2).
    ///
    /// # Returns
    /// `None` if there are no pairs.
    ///
    /// # Panics
    /// If a pair has no errors or `curve_points < 2`.
    ///
    /// Complexity: O(S log S) for S samples.
    ///
    /// # Example
    /// ```
    /// use shape_corr::benchmark::SetSummary;
    /// let pairs: [&[f64]; 2] = [&[0.0, 0.2], &[0.1]];
    /// let s = SetSummary::from_pair_errors(pairs, 3).unwrap();
    /// assert!((s.average_error - 0.1).abs() < 1e-12); // (0.1 + 0.1) / 2
    /// assert!((s.average_max_error - 0.15).abs() < 1e-12); // (0.2 + 0.1) / 2
    /// assert_eq!(s.fraction_within, [1.0 / 3.0, 2.0 / 3.0, 1.0]);
    /// assert_eq!(s.cumulative_curve, [(0.0, 1.0 / 3.0), (0.125, 2.0 / 3.0), (0.25, 1.0)]);
    /// ```
    pub fn from_pair_errors<'e>(
        per_pair: impl IntoIterator<Item = &'e [f64]>,
        curve_points: usize,
    ) -> Option<Self> {
        assert!(curve_points >= 2, "a curve needs at least 2 points");
        let mut pairs = 0;
        let (mut sum_mean, mut sum_max) = (0.0, 0.0);
        let mut all = Vec::new();
        for errors in per_pair {
            assert!(!errors.is_empty(), "pair {pairs} has no errors");
            pairs += 1;
            sum_mean += mean(errors);
            sum_max += max(errors);
            all.extend_from_slice(errors);
        }
        if pairs == 0 {
            return None;
        }
        all.sort_unstable_by(f64::total_cmp);
        let n = all.len() as f64;
        let within = |t: f64| all.partition_point(|&e| e <= t) as f64 / n;
        let cumulative_curve = (0..curve_points)
            .map(|k| {
                let t = CURVE_MAX_ERROR * k as f64 / (curve_points - 1) as f64;
                (t, within(t))
            })
            .collect();
        Some(Self {
            pairs,
            samples: all.len(),
            average_error: sum_mean / pairs as f64,
            average_max_error: sum_max / pairs as f64,
            fraction_within: FRACTION_THRESHOLDS.map(within),
            cumulative_curve,
        })
    }
}

/// One row of the comparison table: a method's plain and reflection-allowed
/// summaries over a set.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodSummary {
    /// Name shown in tables and legends.
    pub label: String,
    /// Plain error.
    pub plain: SetSummary,
    /// Reflection-allowed error (`None` if no stored result has a
    /// `StatsWithFlip` block).
    pub reflected: Option<SetSummary>,
    /// Pairs asked for that have no result (0 for our own evaluations).
    pub pairs_without_result: usize,
}

impl MethodSummary {
    /// Summarises our own evaluations of a set.
    ///
    /// # Returns
    /// `None` if `evaluations` is empty.
    ///
    /// # Panics
    /// If `curve_points < 2`.
    ///
    /// # Example
    /// ```
    /// use shape_corr::benchmark::{MethodSummary, PairEvaluation, ReflectedEvaluation};
    /// let eval = PairEvaluation {
    ///     samples: vec![0, 1],
    ///     errors: vec![0.3, 0.1],
    ///     mean: 0.2,
    ///     max: 0.3,
    ///     reflected: ReflectedEvaluation { errors: vec![0.1], mean: 0.1, max: 0.1, flipped: true },
    /// };
    /// let s = MethodSummary::from_evaluations("ours", &[eval], 11).unwrap();
    /// assert!((s.plain.average_error - 0.2).abs() < 1e-12);
    /// assert_eq!(s.reflected.unwrap().samples, 1);
    /// ```
    pub fn from_evaluations(
        label: impl Into<String>,
        evaluations: &[PairEvaluation],
        curve_points: usize,
    ) -> Option<Self> {
        let plain = SetSummary::from_pair_errors(
            evaluations.iter().map(|e| e.errors.as_slice()),
            curve_points,
        )?;
        let reflected = SetSummary::from_pair_errors(
            evaluations.iter().map(|e| e.reflected.errors.as_slice()),
            curve_points,
        );
        Some(Self {
            label: label.into(),
            plain,
            reflected,
            pairs_without_result: 0,
        })
    }
}

/// Summarises a published method's stored results on the given pairs of a
/// set: the plain summary from the `Stats` blocks' `PerSampleErrors`, the
/// reflection-allowed one from the `StatsWithFlip` blocks.
///
/// Per-pair means are recomputed from the per-sample errors (the stored
/// `Average` is the same mean rounded to 6 digits). Pairs without a stored
/// file are counted in [`MethodSummary::pairs_without_result`].
///
/// # Arguments
/// * `scb` - the benchmark.
/// * `set` - the set whose results folder to read.
/// * `method` - the method; its [`Method::display_name`] becomes the label.
/// * `pairs` - the pairs to include (for example those we evaluated).
/// * `curve_points` - see [`SetSummary::from_pair_errors`].
///
/// # Returns
/// `None` if none of the pairs has a stored result.
///
/// # Errors
/// Those of [`Scb::stored_result`].
pub fn summarize_stored(
    scb: &Scb,
    set: BenchmarkSet,
    method: Method,
    pairs: &[ModelPair],
    curve_points: usize,
) -> Result<Option<MethodSummary>, BenchmarkError> {
    let mut results = Vec::with_capacity(pairs.len());
    for pair in pairs {
        if let Some(r) = scb.stored_result(set, method, pair)? {
            results.push(r);
        }
    }
    let Some(plain) = SetSummary::from_pair_errors(
        results.iter().map(|r| r.stats.per_sample.as_slice()),
        curve_points,
    ) else {
        return Ok(None);
    };
    let reflected = SetSummary::from_pair_errors(
        results
            .iter()
            .filter_map(|r| r.stats_with_flip.as_ref())
            .map(|s| s.per_sample.as_slice()),
        curve_points,
    );
    Ok(Some(MethodSummary {
        label: method.display_name().to_string(),
        plain,
        reflected,
        pairs_without_result: pairs.len() - results.len(),
    }))
}

/// [`summarize_stored`] for every method with results in the set's folder
/// ([`Scb::stored_methods`]), in [`Method::ALL`] order, leaving out methods
/// with no result on any of `pairs`.
///
/// # Errors
/// Those of [`Scb::stored_methods`] and [`Scb::stored_result`].
pub fn summarize_stored_methods(
    scb: &Scb,
    set: BenchmarkSet,
    pairs: &[ModelPair],
    curve_points: usize,
) -> Result<Vec<MethodSummary>, BenchmarkError> {
    let mut out = Vec::new();
    for method in scb.stored_methods(set)? {
        if let Some(summary) = summarize_stored(scb, set, method, pairs, curve_points)? {
            out.push(summary);
        }
    }
    Ok(out)
}

/// Formats summaries as a markdown table: per method the number of pairs,
/// average error, average max error and the percentage of samples within
/// 0.05, 0.1 and 0.25, plain and with reflection allowed.
///
/// # Example
/// ```
/// use shape_corr::benchmark::{format_summary_table, MethodSummary, SetSummary};
/// let errors: [&[f64]; 1] = [&[0.02, 0.3]];
/// let plain = SetSummary::from_pair_errors(errors, 2).unwrap();
/// let row = MethodSummary { label: "ours".into(), plain, reflected: None, pairs_without_result: 0 };
/// let table = format_summary_table(&[row]);
/// assert!(table.lines().nth(2).unwrap().starts_with("| ours | 1 | 0.160 | 0.300 | 50.0% |"));
/// ```
pub fn format_summary_table(rows: &[MethodSummary]) -> String {
    let mut out = String::new();
    out.push_str(
        "| method | pairs | avg error | avg max error | <= 0.05 | <= 0.1 | <= 0.25 \
         | avg error (refl.) | avg max error (refl.) | <= 0.05 (refl.) | <= 0.1 (refl.) | <= 0.25 (refl.) |\n",
    );
    out.push_str("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    let cells = |s: &SetSummary| {
        format!(
            "{:.3} | {:.3} | {:.1}% | {:.1}% | {:.1}%",
            s.average_error,
            s.average_max_error,
            100.0 * s.fraction_within[0],
            100.0 * s.fraction_within[1],
            100.0 * s.fraction_within[2]
        )
    };
    for row in rows {
        let reflected = row
            .reflected
            .as_ref()
            .map_or_else(|| "- | - | - | - | -".to_string(), cells);
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            row.label.replace('|', "\\|"),
            row.plain.pairs,
            cells(&row.plain),
            reflected
        );
    }
    out
}

/// Writes one tab-separated line per evaluated pair, after a header:
/// `source`, `target`, `samples`, `mean`, `max`, `reflected_mean`,
/// `reflected_max`, `flipped`.
///
/// # Errors
/// Those of `out`.
///
/// # Example
/// ```
/// use shape_corr::benchmark::{write_pair_tsv, Dataset, ModelPair, ModelRef, PairEvaluation, ReflectedEvaluation};
/// let scape = |id| ModelRef { dataset: Dataset::Scape, class: "1".into(), id };
/// let pair = ModelPair { source: scape(0), target: scape(37) };
/// let eval = PairEvaluation {
///     samples: vec![3],
///     errors: vec![0.25],
///     mean: 0.25,
///     max: 0.25,
///     reflected: ReflectedEvaluation { errors: vec![0.5], mean: 0.5, max: 0.5, flipped: false },
/// };
/// let mut out = Vec::new();
/// write_pair_tsv(&mut out, [(&pair, &eval)])?;
/// let text = String::from_utf8(out).unwrap();
/// assert_eq!(text.lines().nth(1), Some("mesh000\tmesh037\t1\t0.250000\t0.250000\t0.500000\t0.500000\tfalse"));
/// # Ok::<(), std::io::Error>(())
/// ```
pub fn write_pair_tsv<'a, W: io::Write>(
    mut out: W,
    rows: impl IntoIterator<Item = (&'a ModelPair, &'a PairEvaluation)>,
) -> io::Result<()> {
    writeln!(
        out,
        "source\ttarget\tsamples\tmean\tmax\treflected_mean\treflected_max\tflipped"
    )?;
    for (pair, e) in rows {
        writeln!(
            out,
            "{}\t{}\t{}\t{:.6}\t{:.6}\t{:.6}\t{:.6}\t{}",
            pair.source,
            pair.target,
            e.errors.len(),
            e.mean,
            e.max,
            e.reflected.mean,
            e.reflected.max,
            e.reflected.flipped
        )?;
    }
    Ok(())
}

/// Writes the plain error at every evaluated sample, one tab-separated line
/// per sample after a header: `source`, `target`, `sample` (its position:
/// the landmark's index for pairs evaluated at the landmarks),
/// `source_vertex` and `error`. This is the benchmark's `PerSampleErrors`,
/// and it shows which landmarks a set's maps get wrong.
///
/// # Errors
/// Those of `out`.
///
/// # Example
/// ```
/// use shape_corr::benchmark::{write_sample_tsv, Dataset, ModelPair, ModelRef, PairEvaluation, ReflectedEvaluation};
/// let scape = |id| ModelRef { dataset: Dataset::Scape, class: "1".into(), id };
/// let pair = ModelPair { source: scape(0), target: scape(37) };
/// let eval = PairEvaluation {
///     samples: vec![3, 8],
///     errors: vec![0.25, 0.0],
///     mean: 0.125,
///     max: 0.25,
///     reflected: ReflectedEvaluation { errors: vec![0.5], mean: 0.5, max: 0.5, flipped: false },
/// };
/// let mut out = Vec::new();
/// write_sample_tsv(&mut out, [(&pair, &eval)])?;
/// let text = String::from_utf8(out).unwrap();
/// assert_eq!(text.lines().collect::<Vec<_>>(), [
///     "source\ttarget\tsample\tsource_vertex\terror",
///     "mesh000\tmesh037\t0\t3\t0.250000",
///     "mesh000\tmesh037\t1\t8\t0.000000",
/// ]);
/// # Ok::<(), std::io::Error>(())
/// ```
pub fn write_sample_tsv<'a, W: io::Write>(
    mut out: W,
    rows: impl IntoIterator<Item = (&'a ModelPair, &'a PairEvaluation)>,
) -> io::Result<()> {
    writeln!(out, "source\ttarget\tsample\tsource_vertex\terror")?;
    for (pair, e) in rows {
        for (k, (vertex, error)) in e.samples.iter().zip(&e.errors).enumerate() {
            writeln!(
                out,
                "{}\t{}\t{k}\t{vertex}\t{error:.6}",
                pair.source, pair.target
            )?;
        }
    }
    Ok(())
}
