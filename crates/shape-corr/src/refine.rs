//! Geodesic trilateration: moves each matched target point to the vertex
//! whose geodesic distances to the other matches best agree with the source.

use crate::{MatchError, PreparedShape};
use rayon::prelude::*;
use std::borrow::Cow;
use std::collections::HashMap;

/// Parameters of [`refine_by_trilateration`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrilaterationParams {
    /// Rounds of relocation; each recomputes the distance fields of the
    /// current target points.
    pub rounds: usize,
    /// Residuals (in units of `sqrt(area)`) beyond this count as this much:
    /// wrong anchors cannot drag a point away.
    pub robust_threshold: f64,
    /// A match moves at most this far (normalised geodesic distance) per
    /// round; a small radius (0.1) only undoes the spacing of the feature
    /// points and cannot jump to a symmetric twin, the default (2.0) does
    /// not limit the search, so wrong matches can be relocated.
    pub search_radius: f64,
    /// In the first round only this fraction of the matches, the most
    /// confident ones, serve as anchors; later rounds use every match whose
    /// residual is below the robust threshold.
    pub anchor_fraction: f64,
    /// Weight per anchor of `||s_S(a_i) - s_T(v)||^2`, the squared difference
    /// of the two shapes' [`PreparedShape::vertex_signatures`] (0 = off;
    /// both shapes must have them when positive).
    pub signature_weight: f64,
    /// Anchors count with weight `exp(-(d_S(a_i, a_j) / scale)^2)` when
    /// positive (0 = all alike): far anchors' distances change with the
    /// pose (a raised arm shortens the paths across the armpit by more than
    /// 0.2 `sqrt(area)` on SCAPE), near ones hardly.
    pub anchor_scale: f64,
}

impl Default for TrilaterationParams {
    fn default() -> Self {
        Self {
            rounds: 3,
            robust_threshold: 0.1,
            anchor_fraction: 0.5,
            search_radius: 2.0,
            signature_weight: 0.0,
            anchor_scale: 0.0,
        }
    }
}

/// Geodesic distance fields on a prepared target, keyed by the vertex each
/// starts from and computed once (the target's feature-point fields are
/// borrowed): several trilaterations on one target share their Dijkstra
/// searches.
#[derive(Debug)]
pub(crate) struct TargetFields<'a> {
    target: &'a PreparedShape,
    fields: HashMap<usize, Cow<'a, [f64]>>,
}

impl<'a> TargetFields<'a> {
    /// The cache, holding the feature points' fields.
    pub(crate) fn new(target: &'a PreparedShape) -> Self {
        let fields = target
            .feature_points
            .iter()
            .zip(&target.feature_fields)
            .map(|(&v, field)| (v, Cow::Borrowed(field.as_slice())))
            .collect();
        Self { target, fields }
    }

    /// Computes the missing fields of `vertices` (in parallel).
    pub(crate) fn ensure(&mut self, vertices: &[usize]) -> Result<(), MatchError> {
        let mut missing: Vec<usize> = vertices
            .iter()
            .copied()
            .filter(|q| !self.fields.contains_key(q))
            .collect();
        missing.sort_unstable();
        missing.dedup();
        let new_fields = self.target.geodesics.distances_from_each(&missing)?;
        self.fields.extend(
            missing
                .into_iter()
                .zip(new_fields.into_iter().map(Cow::Owned)),
        );
        Ok(())
    }

    /// The shape the fields live on.
    pub(crate) fn target(&self) -> &'a PreparedShape {
        self.target
    }

    /// The field of `vertex`; [`TargetFields::ensure`] must have seen it.
    pub(crate) fn get(&self, vertex: usize) -> &[f64] {
        &self.fields[&vertex]
    }
}

/// The refined matches and how much they moved.
#[derive(Debug, Clone, PartialEq)]
pub struct Trilateration {
    /// Refined target vertex (of `target.mesh`) of each match.
    pub targets: Vec<usize>,
    /// Mean robust residual of each match after the last round.
    pub residuals: Vec<f64>,
    /// Rounds performed (fewer than asked when nothing moved).
    pub rounds: usize,
}

/// Refines sparse matches `(source feature index, target vertex, confidence)`
/// by geodesic trilateration.
///
/// Feature points are a discrete sample: a source point rarely has a target
/// feature point exactly at its image, so a match is off by up to half the
/// sampling spacing, and a few matches are plainly wrong. For match `i` with
/// source feature `a_i`, every target vertex `v` is scored by
/// `sum_j min((d_S(a_i, a_j) - d_T(v, q_j))^2, tau^2)` over the other matches
/// anchors `j` (normalised geodesic distances, `tau` the robust threshold),
/// and `q_i` moves to the best vertex. With a positive
/// [`TrilaterationParams::signature_weight`] `w` the score also adds
/// `w x (anchors) x ||s_S(a_i) - s_T(v)||^2` for the standardised
/// multi-scale heat kernel signatures `s` of the two shapes
/// ([`PreparedShape::vertex_signatures`]): distances to the anchors barely
/// separate a point of the chest from the point of the back behind it,
/// local curvature does. With a positive [`TrilaterationParams::anchor_scale`]
/// `s`, anchor `j` weighs `exp(-(d_S(a_i, a_j) / s)^2)` in both sums (the
/// anchor count becomes the sum of the weights). The residual stays the
/// distance part alone (its weighted mean). The
/// first round anchors on the most
/// confident matches (the confidence of the relaxed assignment predicts
/// correctness well), later rounds on every match that fits. Rounds repeat
/// with the new `q`; all points move at once, so the result does not depend
/// on the order of the matches.
///
/// Cost per round: one Dijkstra per match that moved to a new vertex (fields
/// of feature points and of earlier rounds are reused) plus `O(m^2 V)` for
/// `m` matches on `V` target vertices.
///
/// # Errors
/// [`MatchError::Solver`] if a vertex id is out of range;
/// [`MatchError::InvalidConfig`] if the signature term is on and a shape has
/// no vertex signatures (prepare both with a positive
/// [`crate::MatchConfig::refinement_signature_weight`]), or if the anchor
/// scale is negative or not finite.
pub fn refine_by_trilateration(
    source: &PreparedShape,
    target: &PreparedShape,
    matches: &[(usize, usize, f64)],
    params: &TrilaterationParams,
) -> Result<Trilateration, MatchError> {
    trilaterate(source, matches, params, &mut TargetFields::new(target))
}

/// [`refine_by_trilateration`] on the target of `known`, whose fields it
/// uses and extends.
pub(crate) fn trilaterate(
    source: &PreparedShape,
    matches: &[(usize, usize, f64)],
    params: &TrilaterationParams,
    known: &mut TargetFields<'_>,
) -> Result<Trilateration, MatchError> {
    let target = known.target();
    if params.signature_weight > 0.0
        && (source.vertex_signatures.is_empty() || target.vertex_signatures.is_empty())
    {
        return Err(MatchError::InvalidConfig {
            field: "refinement_signature_weight",
            problem: "is positive but the shapes were prepared without vertex signatures".into(),
        });
    }
    if !(params.anchor_scale.is_finite() && params.anchor_scale >= 0.0) {
        return Err(MatchError::InvalidConfig {
            field: "refinement_anchor_scale",
            problem: "must be non-negative".into(),
        });
    }
    let n_source = source.feature_points.len();
    let m = matches.len();
    let mut targets: Vec<usize> = matches.iter().map(|&(_, q, _)| q).collect();
    let mut residuals = vec![0.0; m];
    // First-round anchors: the most confident matches (ties by index).
    let mut by_confidence: Vec<usize> = (0..m).collect();
    by_confidence.sort_by(|&a, &b| matches[b].2.total_cmp(&matches[a].2).then(a.cmp(&b)));
    let n_anchors = ((params.anchor_fraction * m as f64).ceil() as usize).clamp(3.min(m), m);
    let mut anchor = vec![false; m];
    for &i in &by_confidence[..n_anchors] {
        anchor[i] = true;
    }
    let tau2 = params.robust_threshold * params.robust_threshold;
    let mut rounds = 0;
    // A match that sits on a feature point or did not move needs no new
    // distance field.
    while rounds < params.rounds && m >= 3 {
        rounds += 1;
        known.ensure(&targets)?;
        let fields: Vec<&[f64]> = targets.iter().map(|&q| known.get(q)).collect();
        let inv = 1.0 / target.sqrt_area;
        let n_vertices = target.mesh.n_vertices();
        let best: Vec<(usize, f64)> = (0..m)
            .into_par_iter()
            .map(|i| {
                let a_i = matches[i].0;
                let mut cost = vec![0.0; n_vertices];
                let mut used = 0.0;
                for (j, &field) in fields.iter().enumerate() {
                    if j == i || !anchor[j] {
                        continue;
                    }
                    let expected = source.feature_distances[a_i * n_source + matches[j].0];
                    let w = if params.anchor_scale > 0.0 {
                        (-(expected / params.anchor_scale).powi(2)).exp()
                    } else {
                        1.0
                    };
                    used += w;
                    for (c, &d) in cost.iter_mut().zip(field) {
                        let r = d * inv - expected;
                        let r2 = r * r;
                        // Not f64::min: without its NaN handling the loop vectorises.
                        *c += w * if r2 < tau2 { r2 } else { tau2 };
                    }
                }
                let used = if used > 0.0 { used } else { 1.0 };
                // The score adds the signature term; the residual is the
                // distance part alone.
                let nt = crate::SIGNATURE_TIMES.len();
                let weight = params.signature_weight * used;
                let v_i = source.feature_points[a_i];
                let own = (params.signature_weight > 0.0)
                    .then(|| &source.vertex_signatures[v_i * nt..(v_i + 1) * nt]);
                let score = |v: usize| match own {
                    Some(own) => {
                        let other = &target.vertex_signatures[v * nt..(v + 1) * nt];
                        let d: f64 = own.iter().zip(other).map(|(x, y)| (x - y) * (x - y)).sum();
                        cost[v] + weight * d
                    }
                    None => cost[v],
                };
                let reach = params.search_radius * target.sqrt_area;
                let (v, _) = fields[i]
                    .iter()
                    .enumerate()
                    .filter(|(_, d)| **d <= reach)
                    .fold((targets[i], score(targets[i])), |best, (v, _)| {
                        let c = score(v);
                        if c < best.1 { (v, c) } else { best }
                    });
                let c = cost[v];
                (v, c / used)
            })
            .collect();
        let moved = best.iter().zip(&targets).any(|(b, &t)| b.0 != t);
        for (i, (v, c)) in best.into_iter().enumerate() {
            targets[i] = v;
            residuals[i] = c.sqrt();
        }
        // Later rounds anchor on every match that fits the others.
        for (a, &r) in anchor.iter_mut().zip(&residuals) {
            *a = r < params.robust_threshold;
        }
        if anchor.iter().filter(|&&a| a).count() < 3 {
            break;
        }
        if !moved {
            break;
        }
    }
    Ok(Trilateration {
        targets,
        residuals,
        rounds,
    })
}
