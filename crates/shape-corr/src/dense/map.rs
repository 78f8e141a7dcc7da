//! The one-shot dense map: descriptors of the sparse correspondences, the
//! initial functional map, ZoomOut and the orientation score.

use faer::{Mat, MatRef};

use super::error::{DenseMapError, DenseShapeSide};
use super::fmap::{
    CorrespondenceDescriptor, FunctionalMapParams, correspondence_descriptors,
    functional_map_from_descriptors, project,
};
use super::orientation::orientation_score;
use super::shape::SpectralShape;
use super::zoomout::{ZoomOutInfo, ZoomOutParams, ZoomOutPlan, ZoomOutSamples, fmap_from_p2p};

/// Fewest correspondences (with positive confidence) [`dense_map`] accepts.
pub const DENSE_MAP_MIN_CORRESPONDENCES: usize = 3;

/// Parameters of [`dense_map`].
#[derive(Debug, Clone, PartialEq)]
pub struct DenseMapParams {
    /// Basis size of the initial functional map on both shapes.
    pub k_initial: usize,
    /// Final basis size of ZoomOut (clamped to the eigenpairs available).
    pub k_final: usize,
    /// Basis growth per ZoomOut iteration.
    pub zoomout_step: usize,
    /// Laplacian commutativity weight of the initial fit (relative, see
    /// [`functional_map_from_descriptors`]).
    pub laplacian_weight: f64,
    /// Orientation-preserving weight of the initial fit (relative); `0`
    /// switches orientation handling off.
    pub orientation_weight: f64,
    /// Functions of the matched points the initial map is fitted to.
    pub descriptor: CorrespondenceDescriptor,
    /// Rounds of robust reweighting of the correspondences before the final
    /// fit (`0`: plain confidences). Each round fits the map without the
    /// orientation term and gives correspondence `i`, with descriptor
    /// residual `r_i = Σ_s ||C a_si - b_si||²`, the weight
    /// `confidence_i x (1 - u²)²` for `u = r_i / (6 median r) < 1`, else 0
    /// (Tukey's biweight), so that wrong pairs stop pulling the map.
    pub robust_iterations: usize,
    /// Vertices ZoomOut iterates on.
    pub samples: ZoomOutSamples,
    /// Weight of ZoomOut's heat kernel guidance
    /// ([`ZoomOutParams::hks_weight`]; 0 = plain ZoomOut).
    pub hks_weight: f64,
    /// Target samples ZoomOut also matches back to the source
    /// ([`ZoomOutParams::reverse_samples`]; 0 = plain ZoomOut).
    pub reverse_samples: usize,
}

impl Default for DenseMapParams {
    fn default() -> Self {
        let fmap = FunctionalMapParams::default();
        let zoom = ZoomOutParams::default();
        Self {
            k_initial: fmap.k_source,
            k_final: zoom.k_final,
            zoomout_step: zoom.step,
            laplacian_weight: fmap.laplacian_weight,
            orientation_weight: fmap.orientation_weight,
            descriptor: CorrespondenceDescriptor::default(),
            robust_iterations: 3,
            samples: zoom.samples,
            // Chosen on the five SCAPE tuning pairs: average error 0.055
            // without, 0.052 with 1, 0.068 with 3 (docs/benchmarks.md).
            hks_weight: 1.0,
            // Chosen on the full SCAPE and TOSCA sets (docs/benchmarks.md,
            // "Bidirectional ZoomOut"): 1,000 of the 3,000 samples were as
            // accurate as all of them, at less cost.
            reverse_samples: 1000,
        }
    }
}

/// Diagnostics of [`dense_map`].
#[derive(Debug, Clone, PartialEq)]
pub struct DenseMapInfo {
    /// Correspondences with positive confidence that fed the fit.
    pub correspondences_used: usize,
    /// One weight per input correspondence in the final fit: its confidence
    /// times the robust factor in `[0, 1]` (`0` marks a pair rejected as an
    /// outlier, or given confidence `0`).
    pub correspondence_weights: Vec<f64>,
    /// Diagnostics of the ZoomOut refinement.
    pub zoomout: ZoomOutInfo,
}

/// A dense map from the source (shape 1) to the target (shape 2).
#[derive(Debug, Clone)]
pub struct DenseMap {
    /// `p2p_12[v1] = v2`: one target vertex per source vertex.
    pub p2p_12: Vec<usize>,
    /// The refined functional map, `k2 x k1` (ZoomOut's final sizes).
    pub fmap_12: Mat<f64>,
    /// The functional map fitted to the correspondences, before ZoomOut,
    /// `k_initial x k_initial`.
    pub initial_fmap_12: Mat<f64>,
    /// [`orientation_score`] of `p2p_12`: near `1` for an
    /// orientation-preserving map, negative for a reflected one.
    pub orientation_score: f64,
    /// Diagnostics.
    pub info: DenseMapInfo,
}

/// Turns sparse correspondences into a dense point-to-point map: a
/// functional map fitted to descriptor functions of the matched points
/// (Ovsjanikov et al. 2012) with the orientation-preserving term of Ren et
/// al. 2018, refined by ZoomOut (Melzi et al. 2019).
///
/// Steps: (1) for each correspondence `(a, b, w)` the descriptor functions
/// around `a` on the source and `b` on the target
/// ([`correspondence_descriptors`]), weighted by `w`; (2) robust reweighting
/// ([`DenseMapParams::robust_iterations`]) that gives wrong pairs weight 0;
/// (3) the `k_initial x k_initial` functional map
/// ([`functional_map_from_descriptors`]); (4) [`zoomout`](crate::zoomout) to `k_final` on the
/// samples, then the full-resolution `p2p_12`; (5) its [`orientation_score`].
/// Everything is computed on unit-area copies of the shapes (see
/// [`SpectralShape`]), so the result does not change under rigid motions or
/// uniform scaling of either shape (up to rounding). On two poses of the
/// articulated figure, 20 right correspondences with up to 8 wrong ones, or
/// 10 right with up to 6 wrong, still give a mean error under 0.01
/// (`tests/dense.rs`).
///
/// # Arguments
/// * `source`, `target` - shapes 1 and 2 with at least `k_initial` eigenpairs.
/// * `correspondences` - `(source vertex, target vertex, confidence)`;
///   confidence `0` drops a pair.
/// * `params` - see [`DenseMapParams`].
///
/// # Returns
/// The map, its functional maps, orientation score and diagnostics.
///
/// # Errors
/// [`DenseMapError::CorrespondenceOutOfBounds`],
/// [`DenseMapError::InvalidConfidence`],
/// [`DenseMapError::TooFewCorrespondences`] (fewer than
/// [`DENSE_MAP_MIN_CORRESPONDENCES`] with positive confidence),
/// [`DenseMapError::BasisTooLarge`], [`DenseMapError::InvalidParameter`],
/// [`DenseMapError::SingularSystem`], [`DenseMapError::Solver`].
///
/// Complexity: dominated by ZoomOut's nearest neighbours (exact, pruned by
/// clusters, see [`zoomout`](crate::zoomout)): about O(s^1.5 k) per iteration on `s`
/// samples and O(n1 sqrt(n2) k_final) for the final pass.
///
/// References: Ovsjanikov et al., "Functional maps", SIGGRAPH 2012; Ren et
/// al., "Continuous and orientation-preserving correspondences via functional
/// maps", SIGGRAPH Asia 2018; Melzi et al., "ZoomOut", SIGGRAPH Asia 2019.
///
/// # Example
/// ```
/// use shape_corr::{dense_map, DenseMapParams, SpectralShape, ZoomOutSamples};
/// use shape_features::{icosphere, laplacian_spectrum, SpectrumParams};
/// // An ellipsoid and its first 30 eigenpairs.
/// let mesh = icosphere(2).map_vertices(|p| [p[0], 0.8 * p[1], 1.3 * p[2]])?;
/// let spectrum = laplacian_spectrum(&mesh, &SpectrumParams { k: 30, ..Default::default() })?;
/// let shape = SpectralShape::from_spectrum(&mesh, &spectrum)?;
/// let n = mesh.n_vertices();
/// // Ten exact correspondences of the shape with itself.
/// let pairs: Vec<(usize, usize, f64)> = (0..10).map(|i| (i * 15, i * 15, 1.0)).collect();
/// let params = DenseMapParams { k_initial: 10, k_final: 30, samples: ZoomOutSamples::All, ..Default::default() };
/// let map = dense_map(&shape, &shape, &pairs, &params)?;
/// let correct = map.p2p_12.iter().enumerate().filter(|(v, w)| v == *w).count();
/// assert!(correct as f64 > 0.9 * n as f64);
/// assert!(map.orientation_score > 0.9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn dense_map(
    source: &SpectralShape<'_>,
    target: &SpectralShape<'_>,
    correspondences: &[(usize, usize, f64)],
    params: &DenseMapParams,
) -> Result<DenseMap, DenseMapError> {
    DenseMapper::new(source, target, params)?.map(correspondences)
}

/// [`dense_map`] for many sets of correspondences between the same two
/// shapes: ZoomOut's samples, guidance and clustered target rows
/// ([`ZoomOutPlan`]) are computed once and shared by every map (the mirror
/// repair builds up to seven).
///
/// # Example
/// ```
/// use shape_corr::{DenseMapParams, DenseMapper, SpectralShape, ZoomOutSamples};
/// use shape_features::{icosphere, laplacian_spectrum, SpectrumParams};
/// let mesh = icosphere(2).map_vertices(|p| [p[0], 0.8 * p[1], 1.3 * p[2]])?;
/// let spectrum = laplacian_spectrum(&mesh, &SpectrumParams { k: 30, ..Default::default() })?;
/// let shape = SpectralShape::from_spectrum(&mesh, &spectrum)?;
/// let params = DenseMapParams { k_initial: 10, k_final: 30, samples: ZoomOutSamples::All, ..Default::default() };
/// let mapper = DenseMapper::new(&shape, &shape, &params)?;
/// for stride in [15, 16] {
///     let pairs: Vec<(usize, usize, f64)> = (0..10).map(|i| (i * stride, i * stride, 1.0)).collect();
///     let map = mapper.map(&pairs)?;
///     assert!(map.orientation_score > 0.9);
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct DenseMapper<'s, 'a> {
    source: &'s SpectralShape<'a>,
    target: &'s SpectralShape<'a>,
    params: DenseMapParams,
    zoomout: ZoomOutPlan<'s, 'a>,
}

impl<'s, 'a> DenseMapper<'s, 'a> {
    /// Prepares the maps from `source` to `target` with `params`.
    ///
    /// # Errors
    /// [`DenseMapError::InvalidParameter`] for a ZoomOut step or sample count
    /// of 0; errors of the farthest-point sampling.
    pub fn new(
        source: &'s SpectralShape<'a>,
        target: &'s SpectralShape<'a>,
        params: &DenseMapParams,
    ) -> Result<Self, DenseMapError> {
        let zoomout = ZoomOutPlan::new(
            source,
            target,
            &ZoomOutParams {
                k_final: params.k_final,
                step: params.zoomout_step,
                samples: params.samples,
                hks_weight: params.hks_weight,
                reverse_samples: params.reverse_samples,
            },
        )?;
        Ok(Self {
            source,
            target,
            params: params.clone(),
            zoomout,
        })
    }

    /// The source shape.
    pub fn source(&self) -> &'s SpectralShape<'a> {
        self.source
    }

    /// The target shape.
    pub fn target(&self) -> &'s SpectralShape<'a> {
        self.target
    }

    /// The parameters.
    pub fn params(&self) -> &DenseMapParams {
        &self.params
    }

    /// The dense map of `correspondences`, as [`dense_map`].
    ///
    /// # Errors
    /// As [`dense_map`].
    pub fn map(&self, correspondences: &[(usize, usize, f64)]) -> Result<DenseMap, DenseMapError> {
        self.map_with_orientation_weight(correspondences, self.params.orientation_weight)
    }

    /// ZoomOut again from `p2p_12`: the `k_initial x k_initial` functional
    /// map of the point-to-point map ([`fmap_from_p2p`]) refined to
    /// `k_final`. Smooths a map changed point by point (the tear repair's
    /// parts, mapped by a low basis) without leaving its low frequencies.
    /// No correspondences feed it: its `info` has none used and no weights.
    ///
    /// # Errors
    /// As [`fmap_from_p2p`] and ZoomOut.
    pub fn refine_p2p(&self, p2p_12: &[usize]) -> Result<DenseMap, DenseMapError> {
        let (source, target) = (self.source, self.target);
        let k = self.params.k_initial;
        let initial = fmap_from_p2p(
            source,
            target,
            p2p_12,
            k.min(source.n_eigen()),
            k.min(target.n_eigen()),
        )?;
        self.zoom_out_from(initial, 0, Vec::new())
    }

    /// ZoomOut from `initial` (`k2 x k1`), with the fit's diagnostics.
    fn zoom_out_from(
        &self,
        initial: Mat<f64>,
        correspondences_used: usize,
        correspondence_weights: Vec<f64>,
    ) -> Result<DenseMap, DenseMapError> {
        let refined = self.zoomout.refine(initial.as_ref())?;
        let score = orientation_score(self.source.mesh(), self.target.mesh(), &refined.p2p_12)?;
        Ok(DenseMap {
            p2p_12: refined.p2p_12,
            fmap_12: refined.fmap_12,
            initial_fmap_12: initial,
            orientation_score: score,
            info: DenseMapInfo {
                correspondences_used,
                correspondence_weights,
                zoomout: refined.info,
            },
        })
    }

    /// [`DenseMapper::map`] with the initial fit's orientation-preserving
    /// weight set to `orientation_weight` instead of
    /// [`DenseMapParams::orientation_weight`] (the ZoomOut plan is shared).
    ///
    /// # Errors
    /// As [`dense_map`]; [`DenseMapError::InvalidParameter`] for a negative
    /// or non-finite weight.
    pub fn map_with_orientation_weight(
        &self,
        correspondences: &[(usize, usize, f64)],
        orientation_weight: f64,
    ) -> Result<DenseMap, DenseMapError> {
        let (source, target, params) = (self.source, self.target, &self.params);
        let (n1, n2) = (source.n_vertices(), target.n_vertices());
        for (index, &(a, b, w)) in correspondences.iter().enumerate() {
            for (side, vertex, n_vertices) in [
                (DenseShapeSide::Source, a, n1),
                (DenseShapeSide::Target, b, n2),
            ] {
                if vertex >= n_vertices {
                    return Err(DenseMapError::CorrespondenceOutOfBounds {
                        index,
                        side,
                        vertex,
                        n_vertices,
                    });
                }
            }
            if !(w.is_finite() && w >= 0.0) {
                return Err(DenseMapError::InvalidConfidence {
                    index,
                    confidence: w,
                });
            }
        }
        let used: Vec<(usize, usize, f64)> = correspondences
            .iter()
            .copied()
            .filter(|c| c.2 > 0.0)
            .collect();
        if used.len() < DENSE_MAP_MIN_CORRESPONDENCES {
            return Err(DenseMapError::TooFewCorrespondences {
                given: used.len(),
                needed: DENSE_MAP_MIN_CORRESPONDENCES,
            });
        }
        let points1: Vec<usize> = used.iter().map(|c| c.0).collect();
        let points2: Vec<usize> = used.iter().map(|c| c.1).collect();
        let f1 = correspondence_descriptors(source, &points1, &params.descriptor)?;
        let f2 = correspondence_descriptors(target, &points2, &params.descriptor)?;
        let per_point = params.descriptor.functions_per_point();
        let confidences: Vec<f64> = used.iter().map(|c| c.2).collect();
        let fit = FunctionalMapParams {
            k_source: params.k_initial,
            k_target: params.k_initial,
            laplacian_weight: params.laplacian_weight,
            orientation_weight,
        };
        let point_weights = robust_weights(
            source,
            target,
            (f1.as_ref(), f2.as_ref()),
            &confidences,
            &fit,
            params.robust_iterations,
        )?;
        let weights: Vec<f64> = (0..per_point)
            .flat_map(|_| point_weights.iter().copied())
            .collect();
        let initial = functional_map_from_descriptors(
            source,
            target,
            f1.as_ref(),
            f2.as_ref(),
            &weights,
            &fit,
        )?;
        let mut all_weights = vec![0.0; correspondences.len()];
        let kept = (0..correspondences.len()).filter(|&i| correspondences[i].2 > 0.0);
        for (i, w) in kept.zip(&point_weights) {
            all_weights[i] = *w;
        }
        self.zoom_out_from(initial, used.len(), all_weights)
    }
}

/// Per-correspondence weights after `rounds` of Tukey reweighting of the
/// descriptor residuals (see [`DenseMapParams::robust_iterations`]); the
/// fits inside run without the orientation term, which does not change which
/// pairs fit the descriptors.
fn robust_weights(
    source: &SpectralShape<'_>,
    target: &SpectralShape<'_>,
    (f1, f2): (MatRef<'_, f64>, MatRef<'_, f64>),
    confidences: &[f64],
    fit: &FunctionalMapParams,
    rounds: usize,
) -> Result<Vec<f64>, DenseMapError> {
    let m = confidences.len();
    let mut point_weights = confidences.to_vec();
    if rounds == 0 {
        return Ok(point_weights);
    }
    let per_point = f1.ncols() / m;
    let plain = FunctionalMapParams {
        orientation_weight: 0.0,
        ..fit.clone()
    };
    let a = project(
        source.basis(fit.k_source, DenseShapeSide::Source)?,
        source.mass(),
        f1,
    );
    let b = project(
        target.basis(fit.k_target, DenseShapeSide::Target)?,
        target.mass(),
        f2,
    );
    for _ in 0..rounds {
        let weights: Vec<f64> = (0..per_point)
            .flat_map(|_| point_weights.iter().copied())
            .collect();
        let c = functional_map_from_descriptors(source, target, f1, f2, &weights, &plain)?;
        let residual = &c * &a - &b;
        let per_pair: Vec<f64> = (0..m)
            .map(|i| {
                (0..per_point)
                    .map(|s| residual.col(s * m + i).squared_norm_l2())
                    .sum()
            })
            .collect();
        let mut sorted = per_pair.clone();
        sorted.sort_by(f64::total_cmp);
        let cutoff = 6.0 * sorted[m / 2];
        if cutoff.is_nan() || cutoff <= 0.0 {
            break;
        }
        for i in 0..m {
            let u = per_pair[i] / cutoff;
            point_weights[i] = if u < 1.0 {
                confidences[i] * (1.0 - u * u).powi(2)
            } else {
                0.0
            };
        }
    }
    Ok(point_weights)
}
