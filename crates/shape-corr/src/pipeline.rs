//! The sparse matcher of Remil et al. 2018: third-order tensor from the
//! potentials, power iteration with Sinkhorn, Hungarian discretisation
//! (then discrete ascent on the tensor objective).

use crate::dense_stage::{DenseCorrespondence, DenseStage, spectral_shapes};
use crate::refine::{TargetFields, trilaterate};
use crate::{
    EsfPriorPotential, GeodesicPotential, MatchConfig, MatchError, OrientationPotential, PairKind,
    PotentialFeatures, PreparedShape, RestartChoice, ShapePotential, ShapeTimings, Trilateration,
    TrilaterationParams,
};
use hypermatch_core::{
    HigherOrderPotentialBuilder, HigherOrderPotentialParams, MatchingProblem, Objective,
    Parallelism, PowerIterationParams, PowerIterationResult, SinkhornParams, SinkhornSlack,
    discrete_ascent, hungarian, power_iteration, power_iteration_with_fixed,
};
use shape_features::TriMesh;
use std::time::Instant;

/// A potential's weight with its source and target features.
type WeightedFeatures<'a> = (f64, PotentialFeatures<'a>, PotentialFeatures<'a>);

/// One sparse correspondence, in the vertex ids of the input meshes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Correspondence {
    /// Vertex of the source mesh.
    pub source: usize,
    /// Vertex of the target mesh.
    pub target: usize,
    /// Value of the relaxed assignment at this match divided by the largest
    /// value of the matrix, times `exp(-(r / 0.1)^2)` with `r` the match's
    /// trilateration residual (normalised geodesic distance), in `[0, 1]`.
    pub confidence: f64,
}

/// Seconds per stage of one match.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct MatchTimings {
    /// Preparation of the source (zero if it was prepared beforehand).
    pub source: ShapeTimings,
    /// Preparation of the target (zero if it was prepared beforehand).
    pub target: ShapeTimings,
    /// Triangle sampling, nearest-neighbour retrieval and scoring.
    pub tensor: f64,
    /// Tensor power iteration with Sinkhorn normalisation, all runs (the
    /// first and the held-match trials).
    pub power_iteration: f64,
    /// Hungarian discretisation, all runs.
    pub assignment: f64,
    /// Geodesic trilateration of the matches and the runs' comparison.
    pub refinement: f64,
}

/// The result of [`Matcher::match_prepared`].
#[derive(Debug, Clone)]
pub struct SparseMatch {
    /// One-to-one correspondences between feature points, sorted by source
    /// vertex, in input vertex ids.
    pub correspondences: Vec<Correspondence>,
    /// Feature points of the source (input vertex ids).
    pub source_features: Vec<usize>,
    /// Feature points of the target (input vertex ids).
    pub target_features: Vec<usize>,
    /// Relaxed assignment, `n1 x n2` row-major over the feature points, of
    /// the kept run (see [`MatchConfig::held_match_trials`]).
    pub assignment: Vec<f64>,
    /// Final value of the tensor objective of the kept run.
    pub score: f64,
    /// Power iterations of the kept run.
    pub iterations: usize,
    /// Whether the kept run met its tolerance.
    pub converged: bool,
    /// Number of non-zero tensor entries.
    pub tensor_entries: usize,
    /// The seed of the run (the configuration's, or a restart's, see
    /// [`MatchConfig::restarts`]).
    pub seed: u64,
    /// Seconds per stage.
    pub timings: MatchTimings,
}

/// Matches two shapes by the method of Remil et al. 2018.
///
/// The tensor's entries are retrieved with one potential (geodesic triangles
/// by default) and scored by it and by every further weighted potential (the
/// ESF prior and, when enabled, triangle orientation). Replace or add
/// potentials with [`Matcher::with_retrieval_potential`] and
/// [`Matcher::with_potential`].
///
/// # Example
/// ```
/// use shape_corr::{MatchConfig, Matcher};
/// use shape_features::{articulated_figure, ARTICULATED_JOINTS};
///
/// let source = articulated_figure(3, [0.0; ARTICULATED_JOINTS]);
/// let target = articulated_figure(3, [0.6, -0.5, 0.4, 0.5, -0.3]);
/// let config = MatchConfig { feature_points: 12, eigenpairs: 30, prior_weight: Some(0.0), ..Default::default() };
/// let matcher = Matcher::new(config)?;
/// let result = matcher.match_meshes(&source, &target)?;
/// assert_eq!(result.correspondences.len(), 12);
/// # Ok::<(), shape_corr::MatchError>(())
/// ```
pub struct Matcher {
    config: MatchConfig,
    retrieval: Box<dyn ShapePotential>,
    potentials: Vec<(f64, Box<dyn ShapePotential>)>,
}

impl std::fmt::Debug for Matcher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Matcher")
            .field("config", &self.config)
            .field("retrieval", &self.retrieval.name())
            .field(
                "potentials",
                &self
                    .potentials
                    .iter()
                    .map(|(w, p)| (w, p.name()))
                    .collect::<Vec<_>>(),
            )
            .finish()
    }
}

impl Matcher {
    /// A matcher with the paper's potentials: geodesic triangles for
    /// retrieval (weight `alpha`), the ESF prior (weight `beta`, if positive)
    /// and triangle orientation (if its weight is positive).
    ///
    /// # Errors
    /// [`MatchError::InvalidConfig`] if a parameter is out of range.
    pub fn new(config: MatchConfig) -> Result<Self, MatchError> {
        config.validate()?;
        let (_, beta) = config.weights();
        let mut potentials: Vec<(f64, Box<dyn ShapePotential>)> = Vec::new();
        if beta > 0.0 {
            potentials.push((beta, Box::new(EsfPriorPotential)));
        }
        if config.orientation_weight > 0.0 {
            potentials.push((
                config.orientation_weight,
                Box::new(OrientationPotential {
                    radius: config.orientation_radius,
                }),
            ));
        }
        Ok(Self {
            config,
            retrieval: Box::new(GeodesicPotential),
            potentials,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &MatchConfig {
        &self.config
    }

    /// Replaces the potential whose features retrieve the nearest target
    /// triangles (its weight stays the configuration's `alpha`).
    #[must_use]
    pub fn with_retrieval_potential(mut self, potential: impl ShapePotential + 'static) -> Self {
        self.retrieval = Box::new(potential);
        self
    }

    /// Adds a potential scored on the retrieved candidates with `weight`.
    #[must_use]
    pub fn with_potential(mut self, weight: f64, potential: impl ShapePotential + 'static) -> Self {
        self.potentials.push((weight, Box::new(potential)));
        self
    }

    /// Removes every potential but the retrieval one.
    #[must_use]
    pub fn without_extra_potentials(mut self) -> Self {
        self.potentials.clear();
        self
    }

    /// Precomputes the features of a source shape.
    ///
    /// # Errors
    /// See [`PreparedShape::new`].
    pub fn prepare_source(&self, mesh: &TriMesh) -> Result<PreparedShape, MatchError> {
        PreparedShape::new(mesh, &self.config, self.config.feature_points, "source")
    }

    /// Precomputes the features of a target shape: it gets
    /// `target_oversampling` times as many feature points as a source, so
    /// that every source point has a close candidate.
    ///
    /// # Errors
    /// See [`PreparedShape::new`].
    pub fn prepare_target(&self, mesh: &TriMesh) -> Result<PreparedShape, MatchError> {
        let n =
            (self.config.feature_points as f64 * self.config.target_oversampling).round() as usize;
        PreparedShape::new(
            mesh,
            &self.config,
            n.max(self.config.feature_points),
            "target",
        )
    }

    /// Prepares both shapes (in parallel) and matches them.
    ///
    /// # Errors
    /// See [`Matcher::prepare_source`], [`Matcher::prepare_target`] and
    /// [`Matcher::match_prepared`].
    pub fn match_meshes(
        &self,
        source: &TriMesh,
        target: &TriMesh,
    ) -> Result<SparseMatch, MatchError> {
        let (s, t) = rayon::join(
            || self.prepare_source(source),
            || self.prepare_target(target),
        );
        let (s, t) = (s?, t?);
        let mut result = self.match_prepared(&s, &t)?;
        result.timings.source = s.timings;
        result.timings.target = t.timings;
        Ok(result)
    }

    /// The dense map from `sparse` (a result of [`Matcher::match_prepared`]
    /// on the same two shapes): functional map and ZoomOut, with the checks
    /// of [`DenseConfig`](crate::DenseConfig), the front-back check, the
    /// tear repair and the extremity swap included; [`Matcher::match_and_map`] with one run builds
    /// the same map.
    ///
    /// # Errors
    /// [`MatchError::Dense`] if the map cannot be computed.
    pub fn dense_map(
        &self,
        source: &PreparedShape,
        target: &PreparedShape,
        sparse: &SparseMatch,
    ) -> Result<DenseCorrespondence, MatchError> {
        let spectral = spectral_shapes(source, target)?;
        let stage = DenseStage::new(&self.config, source, target, &spectral)?;
        let mut dense = stage.map(sparse)?;
        stage.finish(&mut dense)?;
        Ok(dense)
    }

    /// Matches two prepared shapes: the tensor of the potentials, power
    /// iteration, Hungarian discretisation and trilateration, repeated with
    /// each of the [`MatchConfig::held_match_trials`] most confident matches
    /// of the first run held; the run whose matches keep geodesic distances
    /// best is returned.
    ///
    /// # Errors
    /// [`MatchError::Matching`] if the tensor cannot be built (for example
    /// fewer than three feature points).
    pub fn match_prepared(
        &self,
        source: &PreparedShape,
        target: &PreparedShape,
    ) -> Result<SparseMatch, MatchError> {
        self.match_prepared_with_seed(source, target, self.config.seed)
    }

    /// Matches two prepared shapes and builds the dense map,
    /// [`MatchConfig::restarts`] times with the seeds `seed, seed + 1, ...`
    /// (the priors prepared again with each, see
    /// [`PreparedShape::reseeded`]): the sparse stage's outcome varies with
    /// the seed on symmetric shapes. For near-isometric pairs the other runs
    /// are made only when the first map's orientation score is below
    /// [`MatchConfig::restart_below`], and the run whose dense map has the
    /// lowest heat kernel energy is kept (docs/benchmarks.md, "Restarts").
    /// For non-isometric pairs each run's map goes through the front-back
    /// check and the tear repair, and the one with the largest
    /// [`crate::map_coverage`] is kept ([`MatchConfig::restart_choice`];
    /// with `HeatKernelEnergy` the lowest energy is kept and only its map
    /// checked and repaired). `source` and `target` must have
    /// been prepared with this matcher's configuration.
    ///
    /// # Errors
    /// As [`Matcher::match_prepared`] and [`Matcher::dense_map`].
    pub fn match_and_map(
        &self,
        source: &PreparedShape,
        target: &PreparedShape,
    ) -> Result<(SparseMatch, DenseCorrespondence), MatchError> {
        let spectral = spectral_shapes(source, target)?;
        let stage = DenseStage::new(&self.config, source, target, &spectral)?;
        let run = |restart: usize| -> Result<(SparseMatch, DenseCorrespondence), MatchError> {
            let seed = self.config.seed.wrapping_add(restart as u64);
            let reseeded;
            let (s, t) = if restart == 0 {
                (source, target)
            } else {
                reseeded = (
                    source.reseeded(&self.config, seed)?,
                    target.reseeded(&self.config, seed)?,
                );
                (&reseeded.0, &reseeded.1)
            };
            let sparse = self.match_prepared_with_seed(s, t, seed)?;
            // The dense stage reads only what the seed leaves alone.
            let dense = stage.map(&sparse)?;
            Ok((sparse, dense))
        };
        let mut best = run(0)?;
        // The orientation score tells a good map only between poses of one
        // shape: different shapes always restart.
        if self.config.pair_kind == PairKind::NearIsometric
            && best.1.orientation_score >= self.config.restart_below
        {
            return Ok(best);
        }
        // One after the other: each run's stages already use both cores
        // (running two runs at once measured no faster).
        let runs = self.config.restarts.max(1);
        if self.config.pair_kind == PairKind::NonIsometric
            && self.config.restart_choice == RestartChoice::Coverage
        {
            // Each run's finished map competes (docs/benchmarks.md,
            // "Coverage chooses the restart").
            stage.finish(&mut best.1)?;
            let mut coverage = stage.coverage(&best.1)?;
            for restart in 1..runs {
                let mut other = run(restart)?;
                stage.finish(&mut other.1)?;
                let other_coverage = stage.coverage(&other.1)?;
                if other_coverage > coverage {
                    (best, coverage) = (other, other_coverage);
                }
            }
        } else {
            for restart in 1..runs {
                let other = run(restart)?;
                if other.1.heat_kernel_energy < best.1.heat_kernel_energy {
                    best = other;
                }
            }
            stage.finish(&mut best.1)?;
        }
        best.1.runs = runs;
        Ok(best)
    }

    /// [`Matcher::match_prepared`] with `seed` in place of the
    /// configuration's.
    fn match_prepared_with_seed(
        &self,
        source: &PreparedShape,
        target: &PreparedShape,
        seed: u64,
    ) -> Result<SparseMatch, MatchError> {
        let config = &self.config;
        let (n1, n2) = (source.feature_points.len(), target.feature_points.len());
        let (alpha, _) = config.weights();

        let clock = Instant::now();
        let (PotentialFeatures::Triples(retrieval_1), PotentialFeatures::Triples(retrieval_2)) = (
            self.retrieval.features(source),
            self.retrieval.features(target),
        ) else {
            return Err(MatchError::InvalidConfig {
                field: "retrieval potential",
                problem: format!("{} must describe triples", self.retrieval.name()),
            });
        };
        let extra: Vec<WeightedFeatures<'_>> = self
            .potentials
            .iter()
            .map(|(w, p)| (*w, p.features(source), p.features(target)))
            .collect();
        let params = HigherOrderPotentialParams {
            n_sampled_tuples: config.triangles_per_point * n1,
            k_nearest: config.nearest_triangles,
            seed,
            ..HigherOrderPotentialParams::default()
        };
        let mut builder =
            HigherOrderPotentialBuilder::new(&retrieval_1, &retrieval_2, params).weight(alpha);
        for (weight, f1, f2) in &extra {
            builder = match (f1, f2) {
                (PotentialFeatures::Triples(f1), PotentialFeatures::Triples(f2)) => {
                    builder.with_potential(*weight, f1, f2)
                }
                (PotentialFeatures::Points(f1), PotentialFeatures::Points(f2)) => {
                    builder.with_item_potential(*weight, f1, f2)
                }
                _ => {
                    return Err(MatchError::InvalidConfig {
                        field: "potentials",
                        problem: "a potential described the two shapes differently".into(),
                    });
                }
            };
        }
        let potential = builder.build::<f64>()?;
        let tensor_entries = potential.tensor.nnz();
        let problem = MatchingProblem::from_tensor(potential.tensor);
        let tensor_seconds = clock.elapsed().as_secs_f64();

        let clock = Instant::now();
        let slack = if n1 == n2 {
            SinkhornSlack::None
        } else {
            SinkhornSlack::Dustbin { weight: 1e-3 }
        };
        let power_params = PowerIterationParams {
            max_iterations: config.iterations,
            tolerance: config.tolerance,
            sinkhorn: Some(SinkhornParams {
                max_iterations: 10,
                slack,
                ..SinkhornParams::default()
            }),
            ..PowerIterationParams::default()
        };
        let first = power_iteration(&problem, &power_params);
        let held = most_confident_rows(&first.assignment, n2, config.held_match_trials);
        let mut timings = MatchTimings {
            tensor: tensor_seconds,
            power_iteration: clock.elapsed().as_secs_f64(),
            ..MatchTimings::default()
        };
        // The first run, then one run per held match; the one whose matches
        // keep geodesic distances best after trilateration is kept.
        let mut fields = TargetFields::new(target);
        let first_matches =
            discretise(source, config, &first, &problem, &mut fields, &mut timings)?;
        let (mut iteration, mut best) = (first, first_matches);
        if !held.is_empty() {
            let mut best_distortion = distortion(source, &best, &mut fields, &mut timings)?;
            for pair in held {
                let clock = Instant::now();
                let candidate = power_iteration_with_fixed(&problem, &power_params, &[pair])?;
                timings.power_iteration += clock.elapsed().as_secs_f64();
                let matches = discretise(
                    source,
                    config,
                    &candidate,
                    &problem,
                    &mut fields,
                    &mut timings,
                )?;
                let candidate_distortion = distortion(source, &matches, &mut fields, &mut timings)?;
                if candidate_distortion < best_distortion {
                    (iteration, best, best_distortion) = (candidate, matches, candidate_distortion);
                }
            }
        }
        let Discretised { pairs, refined } = best;
        let largest = iteration
            .assignment
            .iter()
            .copied()
            .fold(f64::MIN_POSITIVE, f64::max);

        let clock = Instant::now();
        // Confidence: the relaxed assignment's, lowered for matches whose
        // distances disagree with the other matches after trilateration.
        let tau = TrilaterationParams::default().robust_threshold;
        let mut correspondences: Vec<Correspondence> = pairs
            .iter()
            .zip(refined.targets.iter().zip(&refined.residuals))
            .map(|(&(i, j), (&q, &residual))| Correspondence {
                source: source.input_vertices[source.feature_points[i]],
                target: target.input_vertices[q],
                confidence: iteration.assignment[i * n2 + j] / largest
                    * (-(residual / tau).powi(2)).exp(),
            })
            .collect();
        correspondences.sort_by_key(|c| c.source);
        timings.refinement += clock.elapsed().as_secs_f64();

        let to_input = |shape: &PreparedShape| -> Vec<usize> {
            shape
                .feature_points
                .iter()
                .map(|&v| shape.input_vertices[v])
                .collect()
        };
        Ok(SparseMatch {
            correspondences,
            source_features: to_input(source),
            target_features: to_input(target),
            score: iteration.scores.last().copied().unwrap_or(0.0),
            assignment: iteration.assignment,
            iterations: iteration.iterations,
            converged: iteration.converged,
            tensor_entries,
            seed,
            timings,
        })
    }
}

/// Matches of one power iteration: the Hungarian pairs `(source feature,
/// target feature)` and their trilateration.
struct Discretised {
    pairs: Vec<(usize, usize)>,
    refined: Trilateration,
}

/// Hungarian discretisation of `iteration`, its discrete ascent on
/// `problem` ([`MatchConfig::ascent_rounds`]) and its trilateration, on the
/// target of `fields`.
fn discretise(
    source: &PreparedShape,
    config: &MatchConfig,
    iteration: &PowerIterationResult<f64>,
    problem: &MatchingProblem<f64>,
    fields: &mut TargetFields<'_>,
    timings: &mut MatchTimings,
) -> Result<Discretised, MatchError> {
    let target = fields.target();
    let clock = Instant::now();
    let (n1, n2) = (iteration.n1, iteration.n2);
    let pairs = hungarian(&iteration.assignment, n1, n2, Objective::Maximize)?.pairs();
    // Off by default; skipped then, as the ascent would still score the start.
    let pairs = if config.ascent_rounds > 0 {
        discrete_ascent(problem, &pairs, config.ascent_rounds, Parallelism::Rayon)?.pairs
    } else {
        pairs
    };
    timings.assignment += clock.elapsed().as_secs_f64();
    let clock = Instant::now();
    let matches: Vec<(usize, usize, f64)> = pairs
        .iter()
        .map(|&(i, j)| {
            (
                i,
                target.feature_points[j],
                iteration.assignment[i * n2 + j],
            )
        })
        .collect();
    let refined = trilaterate(
        source,
        &matches,
        &TrilaterationParams {
            rounds: config.refinement_rounds,
            search_radius: config.refinement_radius,
            signature_weight: config.refinement_signature_weight,
            anchor_scale: config.refinement_anchor_scale,
            ..TrilaterationParams::default()
        },
        fields,
    )?;
    timings.refinement += clock.elapsed().as_secs_f64();
    Ok(Discretised { pairs, refined })
}

/// Mean change of normalised geodesic distance between two matches, source
/// against target, over all pairs of the trilaterated `matches`.
fn distortion(
    source: &PreparedShape,
    matches: &Discretised,
    fields: &mut TargetFields<'_>,
    timings: &mut MatchTimings,
) -> Result<f64, MatchError> {
    let clock = Instant::now();
    let target = fields.target();
    let (pairs, targets) = (&matches.pairs, &matches.refined.targets);
    let n1 = source.feature_points.len();
    fields.ensure(targets)?;
    let m = pairs.len();
    let (mut total, mut count) = (0.0, 0usize);
    for x in 0..m {
        let field = fields.get(targets[x]);
        for y in x + 1..m {
            let d1 = source.feature_distances[pairs[x].0 * n1 + pairs[y].0];
            let d2 = field[targets[y]] / target.sqrt_area;
            total += (d1 - d2).abs();
            count += 1;
        }
    }
    timings.refinement += clock.elapsed().as_secs_f64();
    Ok(if count == 0 {
        0.0
    } else {
        total / count as f64
    })
}

/// The `count` most confident matches of a relaxed `n1 x n2` assignment,
/// at most one per row, most confident first.
fn most_confident_rows(assignment: &[f64], n2: usize, count: usize) -> Vec<(usize, usize)> {
    if count == 0 {
        return Vec::new();
    }
    let mut order: Vec<usize> = (0..assignment.len()).collect();
    order.sort_by(|&a, &b| assignment[b].total_cmp(&assignment[a]));
    let mut rows = Vec::with_capacity(count);
    for e in order {
        if rows.len() == count {
            break;
        }
        if !rows.iter().any(|&(i, _)| i == e / n2) {
            rows.push((e / n2, e % n2));
        }
    }
    rows
}
