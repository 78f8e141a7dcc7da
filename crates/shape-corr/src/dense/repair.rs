//! Repair of mirrored dense maps with the target's intrinsic reflection.
//!
//! The sparse potentials of the paper are blind to reflection, so on a
//! left-right symmetric target some or all correspondences can land on the
//! mirror side. Composing such correspondences with the target's reflection
//! `σ` ([`intrinsic_reflection`](super::intrinsic_reflection)) puts them back;
//! the map's orientation ([`orientation_score`](super::orientation_score),
//! [`orientation_field`]) tells which to compose.

use super::error::DenseMapError;
use super::map::{DenseMap, DenseMapper};
use super::orientation::orientation_field;
use super::symmetry::Reflection;

/// Parameters of [`repair_mirroring`].
#[derive(Debug, Clone, PartialEq)]
pub struct MirrorRepairParams {
    /// Eigenfunctions of the low-pass filter of [`orientation_field`] (at
    /// most the source's): the coarser the filter, the larger the regions
    /// repaired together.
    pub field_k: usize,
    /// Rounds of local repair after the whole-map one.
    pub local_rounds: usize,
}

impl Default for MirrorRepairParams {
    fn default() -> Self {
        Self {
            field_k: 20,
            local_rounds: 3,
        }
    }
}

/// Result of [`repair_mirroring`].
#[derive(Debug, Clone)]
pub struct MirrorRepair {
    /// The map with the best orientation score among those tried (the input
    /// map if no repair improved it).
    pub map: DenseMap,
    /// The correspondences `map` was built from.
    pub correspondences: Vec<(usize, usize, f64)>,
    /// Correspondences whose target differs from the input's.
    pub reflected: usize,
    /// Maps built (0 to `1 + local_rounds`).
    pub maps_built: usize,
}

/// Repairs whole and partial mirror flips of `map`, the dense map of
/// `correspondences` built by `mapper`.
///
/// First the whole-map repair: every target vertex `b` is replaced by its
/// mirror image `σ(b)` and the map rebuilt. Then up to `local_rounds` local
/// repairs: the correspondences whose source vertex lies where the current
/// map reverses orientation ([`orientation_field`] below 0, for example one
/// arm sent onto the other) are composed with `σ`, the others kept. A
/// candidate replaces the current map only if its
/// [`orientation_score`](super::orientation_score) is higher; the local
/// rounds stop at the first candidate that is not.
///
/// # Errors
/// Errors of [`DenseMapper::map`] and [`orientation_field`]; the reflection must be
/// a map of `target` to itself (else [`DenseMapError::MapLengthMismatch`]).
///
/// Complexity: up to `1 + local_rounds` calls of [`DenseMapper::map`].
pub fn repair_mirroring(
    mapper: &DenseMapper<'_, '_>,
    correspondences: &[(usize, usize, f64)],
    map: DenseMap,
    reflection: &Reflection,
    params: &MirrorRepairParams,
) -> Result<MirrorRepair, DenseMapError> {
    let (source, target) = (mapper.source(), mapper.target());
    if reflection.p2p.len() != target.n_vertices() {
        return Err(DenseMapError::MapLengthMismatch {
            len: reflection.p2p.len(),
            n_vertices: target.n_vertices(),
        });
    }
    let mirror = |&(a, b, w): &(usize, usize, f64)| (a, reflection.p2p[b], w);
    let mut best = MirrorRepair {
        map,
        correspondences: correspondences.to_vec(),
        reflected: 0,
        maps_built: 0,
    };
    let consider = |best: &mut MirrorRepair, candidate: Vec<(usize, usize, f64)>| {
        let built = mapper.map(&candidate)?;
        best.maps_built += 1;
        let better = built.orientation_score > best.map.orientation_score;
        if better {
            best.map = built;
            best.correspondences = candidate;
        }
        Ok::<bool, DenseMapError>(better)
    };
    consider(&mut best, correspondences.iter().map(mirror).collect())?;
    for _ in 0..params.local_rounds {
        let field = orientation_field(
            source,
            target.mesh(),
            &best.map.p2p_12,
            params.field_k.min(source.n_eigen()),
        )?;
        let candidate: Vec<(usize, usize, f64)> = best
            .correspondences
            .iter()
            .map(|c| if field[c.0] < 0.0 { mirror(c) } else { *c })
            .collect();
        if candidate == best.correspondences || !consider(&mut best, candidate)? {
            break;
        }
    }
    best.reflected = best
        .correspondences
        .iter()
        .zip(correspondences)
        .filter(|(x, y)| x.1 != y.1)
        .count();
    Ok(best)
}
