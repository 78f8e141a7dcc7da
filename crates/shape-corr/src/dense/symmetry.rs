//! Intrinsic reflection symmetry of one shape: the self-map that swaps its
//! left and right sides, used to repair whole-map mirror flips; and the
//! orientation-preserving symmetry the same search finds (a half turn).
//!
//! For an intrinsic isometry `σ` of a shape, every eigenfunction of a simple
//! eigenvalue is mapped to itself up to sign, `φ_i ∘ σ = s_i φ_i`
//! (Ovsjanikov, Sun, Guibas, "Global intrinsic symmetries of shapes", SGP
//! 2008). The functional map of `σ` is then `diag(1, s_1, ..., s_m)` in the
//! first eigenfunctions: we try every sign vector except the identity's,
//! keep those whose point-to-point map fits best, refine them by a ZoomOut
//! that enforces `σ² = id`, and choose the one that reverses orientation
//! most clearly. A reflection turns every triangle over, so its orientation
//! score is near -1, while orientation-preserving self-maps score near +1.

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use rayon::prelude::*;

use super::error::DenseMapError;
use super::nearest::{ClusteredRows, nearest_rows};
use super::orientation::{orientation_score, orientation_score_on_faces};
use super::shape::SpectralShape;
use super::zoomout::{ZoomOutSamples, centres, samples_of};

/// Faces (about) on which the reflection candidates are scored.
const PROBE_FACES: usize = 2000;

/// Parameters of [`intrinsic_reflection`].
#[derive(Debug, Clone, PartialEq)]
pub struct ReflectionParams {
    /// Non-constant eigenfunctions whose signs are enumerated: `2^m - 1`
    /// candidate maps (at most 12).
    pub sign_functions: usize,
    /// Candidates with the smallest spectral residual that are refined and
    /// scored.
    pub refined_candidates: usize,
    /// Vertices (farthest-point samples) on which candidates are scored.
    pub candidate_samples: usize,
    /// Basis size at the end of each candidate's refinement.
    pub k_final: usize,
    /// Basis growth per refinement step.
    pub step: usize,
    /// A refined candidate counts as a reflection only if its orientation
    /// score is at most this (in `[-1, 1]`).
    pub max_orientation_score: f64,
    /// A refined candidate counts as a rotation ([`intrinsic_rotation`])
    /// only if its orientation score is at least this.
    pub min_rotation_score: f64,
}

impl Default for ReflectionParams {
    fn default() -> Self {
        Self {
            sign_functions: 7,
            refined_candidates: 4,
            candidate_samples: 1000,
            k_final: 40,
            step: 4,
            max_orientation_score: -0.3,
            min_rotation_score: 0.3,
        }
    }
}

/// A self-map of a shape found by [`intrinsic_reflection`] (orientation
/// reversing) or [`intrinsic_rotation`] (preserving).
#[derive(Debug, Clone)]
pub struct Reflection {
    /// `p2p[v]`: the image of vertex `v` on the same shape (its mirror image
    /// for a reflection).
    pub p2p: Vec<usize>,
    /// [`orientation_score`] of `p2p` as a map of the shape to itself
    /// (near -1 for a clean reflection, near 1 for a rotation).
    pub orientation_score: f64,
    /// Signs `s_1..s_m` of the eigenfunctions the candidate started from.
    pub signs: Vec<f64>,
}

/// The intrinsic left-right reflection of `shape`, if it has one.
///
/// Sign vectors of the first eigenfunctions (the identity's excluded) are
/// ranked by how well `Φ diag(1, s)` matches rows of `Φ` on the samples;
/// the best `refined_candidates` are refined as involutions
/// ([`ReflectionParams::k_final`], [`ReflectionParams::step`]) and their
/// [`orientation_score`] is estimated on about 2,000 strided faces; the one
/// that reverses orientation most is converted at full resolution and kept
/// if its exact score is at most
/// [`ReflectionParams::max_orientation_score`].
/// Reflections score near -1, orientation-preserving symmetries (a
/// rotation) near +1, candidates that are no symmetry near 0. Found to
/// 0.02-0.05 mean landmark error (normalised geodesic distance to the
/// mirror landmark) on the SCAPE and TOSCA meshes tried; it degrades when
/// near-equal eigenvalues mix the eigenfunctions (a figure bent on one side
/// only: 0.09 in `tests/dense.rs`).
///
/// # Returns
/// `None` when no candidate reverses orientation with a score of at most
/// [`ReflectionParams::max_orientation_score`] (an asymmetric shape).
///
/// # Errors
/// [`DenseMapError::InvalidParameter`] if `sign_functions` is 0 or above
/// 12, or `refined_candidates`, `candidate_samples` or `step` is 0;
/// [`DenseMapError::BasisTooLarge`] if the shape has fewer than
/// `sign_functions + 1` eigenpairs; [`DenseMapError::SingularSystem`] if the
/// samples cannot fit the basis (fewer samples than `k_final`).
///
/// Complexity: `2^m` nearest-neighbour searches among `candidate_samples`
/// rows of dimension `m`; per candidate about `k_final / step` searches and
/// least-squares fits on the samples and a search for the corners of the
/// probe faces; one full-resolution search (pruned by clusters, O(n sqrt(n)
/// k_final)).
///
/// # Example
/// ```
/// use shape_corr::{intrinsic_reflection, ReflectionParams, SpectralShape};
/// use shape_features::{icosphere, laplacian_spectrum, SpectrumParams};
/// // An ellipsoid with three different axes: three mirror planes, simple low
/// // eigenvalues.
/// let mesh = icosphere(3).map_vertices(|p| [1.6 * p[0], p[1], 0.6 * p[2]])?;
/// let spectrum = laplacian_spectrum(&mesh, &SpectrumParams { k: 40, ..Default::default() })?;
/// let shape = SpectralShape::from_spectrum(&mesh, &spectrum)?;
/// let reflection = intrinsic_reflection(&shape, &ReflectionParams::default())?
///     .expect("an ellipsoid is symmetric");
/// assert!(reflection.orientation_score < -0.9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn intrinsic_reflection(
    shape: &SpectralShape<'_>,
    params: &ReflectionParams,
) -> Result<Option<Reflection>, DenseMapError> {
    InvolutionCandidates::search(shape, params)?.reflection(params)
}

/// The orientation-preserving intrinsic symmetry of `shape` that the
/// reflection search finds, if it has one: the same candidates as
/// [`intrinsic_reflection`], the one that preserves orientation most kept
/// if its exact [`orientation_score`] is at least
/// [`ReflectionParams::min_rotation_score`]. On a left-right symmetric
/// shape with two thin sides (a pair of glasses) it is the half turn that
/// swaps the left and right sides and the front and back; the identity is
/// never a candidate.
///
/// # Returns
/// `None` when no candidate preserves orientation with a score of at least
/// [`ReflectionParams::min_rotation_score`].
///
/// # Errors
/// As [`intrinsic_reflection`].
///
/// # Example
/// ```
/// use shape_corr::{intrinsic_rotation, ReflectionParams, SpectralShape};
/// use shape_features::{icosphere, laplacian_spectrum, SpectrumParams};
/// // An ellipsoid with three different axes: half turns about each axis.
/// let mesh = icosphere(3).map_vertices(|p| [1.6 * p[0], p[1], 0.6 * p[2]])?;
/// let spectrum = laplacian_spectrum(&mesh, &SpectrumParams { k: 40, ..Default::default() })?;
/// let shape = SpectralShape::from_spectrum(&mesh, &spectrum)?;
/// let rotation = intrinsic_rotation(&shape, &ReflectionParams::default())?
///     .expect("an ellipsoid has half-turn symmetries");
/// assert!(rotation.orientation_score > 0.9);
/// // A half turn moves every vertex but those on its axis.
/// let moved = rotation.p2p.iter().enumerate().filter(|&(v, &w)| v != w).count();
/// assert!(moved > mesh.n_vertices() * 9 / 10);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn intrinsic_rotation(
    shape: &SpectralShape<'_>,
    params: &ReflectionParams,
) -> Result<Option<Reflection>, DenseMapError> {
    InvolutionCandidates::search(shape, params)?.rotation(params)
}

/// Which end of the orientation scores [`InvolutionCandidates::extreme`]
/// keeps.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Handedness {
    /// The most orientation-reversing candidate (a reflection).
    Reversing,
    /// The most orientation-preserving candidate (a rotation).
    Preserving,
}

/// The refined candidates of the reflection search on one shape, which
/// [`intrinsic_reflection`] and [`intrinsic_rotation`] choose from: searched
/// once, they serve both (the dense stage asks for the target's reflection
/// and its rotation).
pub(crate) struct InvolutionCandidates<'s, 'm> {
    shape: &'s SpectralShape<'m>,
    /// `(estimated orientation score, functional map, signs)` of each
    /// refined candidate, in rank order.
    candidates: Vec<(f64, Mat<f64>, Vec<f64>)>,
    /// The clustered rows of the candidates' final basis, for their
    /// full-resolution self-maps.
    rows: ClusteredRows,
}

impl<'s, 'm> InvolutionCandidates<'s, 'm> {
    /// The candidates of `shape`: sign vectors ranked by spectral residual,
    /// the best `params.refined_candidates` refined as involutions and their
    /// orientation scores estimated on about [`PROBE_FACES`] faces.
    ///
    /// # Errors
    /// As [`intrinsic_reflection`].
    pub(crate) fn search(
        shape: &'s SpectralShape<'m>,
        params: &ReflectionParams,
    ) -> Result<Self, DenseMapError> {
        let m = params.sign_functions;
        let invalid = |name, problem: &str| DenseMapError::InvalidParameter {
            name,
            problem: problem.into(),
        };
        if m == 0 || m > 12 {
            return Err(invalid("sign_functions", "must be between 1 and 12"));
        }
        if params.refined_candidates == 0 {
            return Err(invalid("refined_candidates", "must be at least 1"));
        }
        if params.step == 0 {
            return Err(invalid("step", "must be at least 1"));
        }
        shape.check_k(m + 1, super::error::DenseShapeSide::Target)?;
        let (samples, _) = samples_of(
            shape,
            ZoomOutSamples::FarthestPoint {
                count: params.candidate_samples,
            },
        )?;
        let mesh = shape.mesh();
        let in_sampling_order = samples.len() < mesh.n_vertices();
        let centres: Vec<usize> = centres(samples.len(), mesh.n_vertices(), in_sampling_order)
            .into_iter()
            .map(|i| samples[i])
            .collect();
        // Every candidate ends at the same basis size, so the clustered rows of
        // its full-resolution self-map are built once.
        let final_k = params.k_final.min(shape.n_eigen()).max(m + 1);
        let rows = ClusteredRows::new(shape.eigenvectors().subcols(0, final_k), &centres);
        // The candidates are independent: refine them in parallel and score
        // each on a strided subset of faces (about `PROBE_FACES`, from the images
        // of their corners only); the full-resolution self-map is computed for
        // the chosen candidate alone (see `InvolutionCandidates::extreme`).
        let ranked: Vec<u32> = ranked_sign_vectors(shape, &samples, m)
            .into_iter()
            .take(params.refined_candidates)
            .collect();
        let probe_faces: Vec<usize> = (0..mesh.n_faces())
            .step_by((mesh.n_faces() / PROBE_FACES).max(1))
            .collect();
        let mut probe_vertices: Vec<usize> =
            probe_faces.iter().flat_map(|&f| mesh.faces()[f]).collect();
        probe_vertices.sort_unstable();
        probe_vertices.dedup();
        let normals = mesh.vertex_normals();
        let probe_basis = Mat::from_fn(probe_vertices.len(), final_k, |r, j| {
            shape.eigenvectors()[(probe_vertices[r], j)]
        });
        let candidates = ranked
            .into_par_iter()
            .map(|code| {
                let signs: Vec<f64> = (0..m)
                    .map(|j| if code >> j & 1 == 1 { -1.0 } else { 1.0 })
                    .collect();
                let start = Mat::from_fn(m + 1, m + 1, |i, j| {
                    if i != j {
                        0.0
                    } else if i == 0 {
                        1.0
                    } else {
                        signs[i - 1]
                    }
                });
                let c = refine_involution(shape, &samples, start, final_k, params.step)?;
                let images = rows.nearest((&probe_basis * c.transpose()).as_ref());
                let image =
                    |v: usize| images[probe_vertices.binary_search(&v).expect("probe vertex")];
                let estimate =
                    orientation_score_on_faces(mesh, mesh, &normals, &probe_faces, image);
                Ok((estimate, c, signs))
            })
            .collect::<Result<Vec<_>, DenseMapError>>()?;
        Ok(Self {
            shape,
            candidates,
            rows,
        })
    }

    /// The most reversing candidate, kept if its exact score is at most
    /// [`ReflectionParams::max_orientation_score`] (see
    /// [`intrinsic_reflection`]).
    pub(crate) fn reflection(
        &self,
        params: &ReflectionParams,
    ) -> Result<Option<Reflection>, DenseMapError> {
        Ok(self
            .extreme(Handedness::Reversing)?
            .filter(|r| r.orientation_score <= params.max_orientation_score))
    }

    /// The most preserving candidate, kept if its exact score is at least
    /// [`ReflectionParams::min_rotation_score`] (see [`intrinsic_rotation`]).
    pub(crate) fn rotation(
        &self,
        params: &ReflectionParams,
    ) -> Result<Option<Reflection>, DenseMapError> {
        Ok(self
            .extreme(Handedness::Preserving)?
            .filter(|r| r.orientation_score >= params.min_rotation_score))
    }

    /// The candidate whose estimated orientation score is lowest
    /// (`Reversing`) or highest (`Preserving`), the first on ties as in rank
    /// order, at full resolution with its exact score, before any
    /// threshold.
    fn extreme(&self, handedness: Handedness) -> Result<Option<Reflection>, DenseMapError> {
        let better = |next: f64, best: f64| match handedness {
            Handedness::Reversing => next < best,
            Handedness::Preserving => next > best,
        };
        let Some((_, c, signs)) = self
            .candidates
            .iter()
            .reduce(|best, next| if better(next.0, best.0) { next } else { best })
        else {
            return Ok(None);
        };
        let mesh = self.shape.mesh();
        let p2p = self_map(self.shape, c, &self.rows);
        let orientation_score = orientation_score(mesh, mesh, &p2p)?;
        Ok(Some(Reflection {
            p2p,
            orientation_score,
            signs: signs.clone(),
        }))
    }
}

/// Codes of the sign vectors of eigenfunctions `1..=m` (bit `j` set:
/// eigenfunction `j + 1` changes sign), the identity's excluded, in order of
/// the residual `Σ_s min_t ||Φ_s diag(s) - Φ_t||² / Σ_s ||Φ_s||²` over the
/// samples.
fn ranked_sign_vectors(shape: &SpectralShape<'_>, samples: &[usize], m: usize) -> Vec<u32> {
    let phi = shape.eigenvectors();
    let embedded = Mat::from_fn(samples.len(), m, |s, j| phi[(samples[s], j + 1)]);
    let scale: f64 = embedded.squared_norm_l2();
    let mut ranked: Vec<(f64, u32)> = (1..1u32 << m)
        .map(|code| {
            let sign = |j: usize| if code >> j & 1 == 1 { -1.0 } else { 1.0 };
            let flipped = Mat::from_fn(samples.len(), m, |s, j| sign(j) * embedded[(s, j)]);
            let nearest = nearest_rows(flipped.as_ref(), embedded.as_ref());
            let residual: f64 = nearest
                .iter()
                .enumerate()
                .map(|(s, &t)| {
                    (0..m)
                        .map(|j| (flipped[(s, j)] - embedded[(t, j)]).powi(2))
                        .sum::<f64>()
                })
                .sum();
            (residual / scale, code)
        })
        .collect();
    ranked.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    ranked.into_iter().map(|(_, code)| code).collect()
}

/// The self-map of functional map `c` (`k x k`) at full resolution: the
/// nearest rows of `Φ Cᵀ` among the rows of `Φ` (`rows`, the first `k`
/// eigenfunctions grouped in clusters).
fn self_map(shape: &SpectralShape<'_>, c: &Mat<f64>, rows: &ClusteredRows) -> Vec<usize> {
    let basis = shape.eigenvectors().subcols(0, c.nrows());
    rows.nearest((basis * c.transpose()).as_ref())
}

/// ZoomOut for an involution: from the functional map `start` of a self-map
/// `σ` with `σ = σ⁻¹`, alternately matches every sample `s` to its nearest
/// image `σ(s)` in the spectral embedding and refits the map, one `step`
/// larger, to the pairs `(s, σ(s))` and `(σ(s), s)` together; the second set
/// enforces `σ² = id` and averages out the errors of the first. Returns the
/// final functional map, `final_k x final_k` (`final_k` at least the size
/// of `start` and at most the basis).
fn refine_involution(
    shape: &SpectralShape<'_>,
    samples: &[usize],
    start: Mat<f64>,
    final_k: usize,
    step: usize,
) -> Result<Mat<f64>, DenseMapError> {
    let phi = shape.eigenvectors();
    let sub = Mat::from_fn(samples.len(), final_k, |s, j| phi[(samples[s], j)]);
    let mut c = start;
    loop {
        let k = c.nrows();
        if k == final_k {
            return Ok(c);
        }
        let basis = sub.as_ref().subcols(0, k);
        let images = nearest_rows((basis * c.transpose()).as_ref(), basis);
        let next = (k + step).min(final_k);
        let basis = sub.as_ref().subcols(0, next);
        let m = samples.len();
        let from = Mat::from_fn(2 * m, next, |r, j| {
            if r < m {
                basis[(r, j)]
            } else {
                basis[(images[r - m], j)]
            }
        });
        let to = Mat::from_fn(2 * m, next, |r, j| {
            if r < m {
                basis[(images[r], j)]
            } else {
                basis[(r - m, j)]
            }
        });
        let gram = from.transpose() * &from;
        let rhs = from.transpose() * &to;
        let llt = gram
            .llt(Side::Lower)
            .map_err(|_| DenseMapError::SingularSystem)?;
        c = llt.solve(&rhs).transpose().to_owned();
    }
}
