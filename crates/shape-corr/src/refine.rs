//! Geodesic trilateration: moves each matched target point to the vertex
//! whose geodesic distances to the other matches best agree with the source.

use crate::{MatchError, PreparedShape};
use rayon::prelude::*;

/// Parameters of [`refine_by_trilateration`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrilaterationParams {
    /// Rounds of relocation; each recomputes the distance fields of the
    /// current target points.
    pub rounds: usize,
    /// Residuals (in units of `sqrt(area)`) beyond this count as this much:
    /// wrong anchors cannot drag a point away.
    pub robust_threshold: f64,
}

impl Default for TrilaterationParams {
    fn default() -> Self {
        Self {
            rounds: 3,
            robust_threshold: 0.1,
        }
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

/// Refines sparse matches `(source feature index, target vertex)` by
/// geodesic trilateration.
///
/// Feature points are a discrete sample: a source point rarely has a target
/// feature point exactly at its image, so a match is off by up to half the
/// sampling spacing, and a few matches are plainly wrong. For match `i` with
/// source feature `a_i`, every target vertex `v` is scored by
/// `sum_j min((d_S(a_i, a_j) - d_T(v, q_j))^2, tau^2)` over the other matches
/// `j` (normalised geodesic distances, `tau` the robust threshold), and
/// `q_i` moves to the best vertex. Rounds repeat with the new `q`; all points
/// move at once, so the result does not depend on the order of the matches.
///
/// Cost per round: one Dijkstra per match plus `O(m^2 V)` for `m` matches on
/// `V` target vertices.
///
/// # Errors
/// [`MatchError::Solver`] if a vertex id is out of range.
pub fn refine_by_trilateration(
    source: &PreparedShape,
    target: &PreparedShape,
    matches: &[(usize, usize)],
    params: &TrilaterationParams,
) -> Result<Trilateration, MatchError> {
    let n_source = source.feature_points.len();
    let m = matches.len();
    let mut targets: Vec<usize> = matches.iter().map(|&(_, q)| q).collect();
    let mut residuals = vec![0.0; m];
    let tau2 = params.robust_threshold * params.robust_threshold;
    let mut rounds = 0;
    while rounds < params.rounds && m >= 3 {
        rounds += 1;
        let fields = target.geodesics.distances_from_each(&targets)?;
        let inv = 1.0 / target.sqrt_area;
        let n_vertices = target.mesh.n_vertices();
        let best: Vec<(usize, f64)> = (0..m)
            .into_par_iter()
            .map(|i| {
                let a_i = matches[i].0;
                let mut cost = vec![0.0; n_vertices];
                for (j, field) in fields.iter().enumerate() {
                    if j == i {
                        continue;
                    }
                    let expected = source.feature_distances[a_i * n_source + matches[j].0];
                    for (c, &d) in cost.iter_mut().zip(field) {
                        let r = d * inv - expected;
                        *c += (r * r).min(tau2);
                    }
                }
                let (v, c) = cost.iter().enumerate().fold(
                    (targets[i], cost[targets[i]]),
                    |best, (v, &c)| {
                        if c < best.1 { (v, c) } else { best }
                    },
                );
                (v, c / (m - 1) as f64)
            })
            .collect();
        let moved = best.iter().zip(&targets).any(|(b, &t)| b.0 != t);
        for (i, (v, c)) in best.into_iter().enumerate() {
            targets[i] = v;
            residuals[i] = c.sqrt();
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
