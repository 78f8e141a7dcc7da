//! Repair of mirrored dense maps with a shape's intrinsic reflection.
//!
//! The sparse potentials of the paper are blind to reflection, so on a
//! left-right symmetric target some or all correspondences can land on the
//! mirror side. Composing such correspondences with the target's reflection
//! `σ` ([`intrinsic_reflection`](super::intrinsic_reflection)), or the
//! source's, puts them back; the map's orientation
//! ([`orientation_score`](super::orientation_score), [`orientation_field`])
//! tells which to compose.

use super::error::{DenseMapError, DenseShapeSide};
use super::map::{DenseMap, DenseMapper};
use super::orientation::orientation_field;
use super::symmetry::Reflection;

/// The reflection that mirrors correspondences: the target's sends `(a, b)`
/// to `(a, σ(b))`, the source's to `(σ(a), b)`. Composing a map with either
/// reverses its orientation, so either repairs a mirrored map; the source's
/// serves when the target's reflection is not found.
#[derive(Debug, Clone, Copy)]
pub enum Mirror<'a> {
    /// A reflection of the target onto itself.
    Target(&'a Reflection),
    /// A reflection of the source onto itself.
    Source(&'a Reflection),
}

impl<'a> Mirror<'a> {
    /// The reflection `reflection` of the shape on `side`.
    pub fn on(side: DenseShapeSide, reflection: &'a Reflection) -> Self {
        match side {
            DenseShapeSide::Target => Mirror::Target(reflection),
            DenseShapeSide::Source => Mirror::Source(reflection),
        }
    }

    /// The correspondence `(a, b, w)` composed with the reflection.
    ///
    /// # Panics
    /// If the mirrored vertex is not a vertex of the reflection's shape.
    pub fn apply(&self, (a, b, w): (usize, usize, f64)) -> (usize, usize, f64) {
        match self {
            Mirror::Target(r) => (a, r.p2p[b], w),
            Mirror::Source(r) => (r.p2p[a], b, w),
        }
    }

    /// The shape the reflection belongs to.
    pub fn side(&self) -> DenseShapeSide {
        match self {
            Mirror::Target(_) => DenseShapeSide::Target,
            Mirror::Source(_) => DenseShapeSide::Source,
        }
    }

    fn reflection(&self) -> &Reflection {
        match self {
            Mirror::Target(r) | Mirror::Source(r) => r,
        }
    }
}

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
/// First the whole-map repair: every correspondence is composed with
/// `mirror` (the target vertex `b` replaced by its mirror image `σ(b)`, or
/// the source vertex) and the map rebuilt. Then up to `local_rounds` local
/// repairs: the correspondences whose source vertex lies where the current
/// map reverses orientation ([`orientation_field`] below 0, for example one
/// arm sent onto the other) are composed with `σ`, the others kept. A
/// candidate replaces the current map only if its
/// [`orientation_score`](super::orientation_score) is higher; the local
/// rounds stop at the first candidate that is not.
///
/// # Errors
/// Errors of [`DenseMapper::map`] and [`orientation_field`]; the reflection must be
/// a map of its shape (`mapper`'s target or source) to itself (else
/// [`DenseMapError::MapLengthMismatch`]).
///
/// Complexity: up to `1 + local_rounds` calls of [`DenseMapper::map`].
pub fn repair_mirroring(
    mapper: &DenseMapper<'_, '_>,
    correspondences: &[(usize, usize, f64)],
    map: DenseMap,
    mirror: Mirror<'_>,
    params: &MirrorRepairParams,
) -> Result<MirrorRepair, DenseMapError> {
    let (source, target) = (mapper.source(), mapper.target());
    let n_vertices = match mirror {
        Mirror::Target(_) => target.n_vertices(),
        Mirror::Source(_) => source.n_vertices(),
    };
    let len = mirror.reflection().p2p.len();
    if len != n_vertices {
        return Err(DenseMapError::MapLengthMismatch { len, n_vertices });
    }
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
    consider(
        &mut best,
        correspondences.iter().map(|&c| mirror.apply(c)).collect(),
    )?;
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
            .map(|&c| if field[c.0] < 0.0 { mirror.apply(c) } else { c })
            .collect();
        if candidate == best.correspondences || !consider(&mut best, candidate)? {
            break;
        }
    }
    best.reflected = best
        .correspondences
        .iter()
        .zip(correspondences)
        .filter(|(x, y)| (x.0, x.1) != (y.0, y.1))
        .count();
    Ok(best)
}
