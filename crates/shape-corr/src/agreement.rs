//! Whether sparse correspondences keep or reverse orientation.

use crate::{Correspondence, MatchError, PreparedShape};
use shape_features::heat_kernel_chirality;

/// Diffusion time (units of the area) of the chirality that
/// [`orientation_agreement`] compares: at 0.01-0.02 the chirality of true
/// correspondences agrees in sign on SCAPE poses (docs/algorithm.md,
/// step 4).
pub const AGREEMENT_TIME: f64 = 0.015;

/// How well `correspondences` (input vertex ids, as in
/// [`crate::SparseMatch::correspondences`]) keep orientation: the
/// correlation, over every ordered triple of them, of the heat kernel
/// chirality ([`shape_features::heat_kernel_chirality`] at
/// [`AGREEMENT_TIME`]) of the source points with that of their targets.
///
/// Near `1` when the matches keep orientation, near `-1` when they reverse
/// it (a map mirrored left to right, or one that swaps the front and back
/// of a body), near `0` when they mix both. The paper's potentials cannot
/// tell a match from its mirror image, so this is a check on the sparse
/// matches that needs no ground truth. On two SCAPE pairs the true
/// correspondences of 30 points score 0.925 and 0.946, and about half of
/// the matcher's runs give matches scoring below 0 (docs/benchmarks.md,
/// "The orientation of the sparse matches"). Invariant under rigid motions and uniform scaling of
/// either shape.
///
/// `None` with fewer than three correspondences inside both prepared
/// shapes, or when every chirality is zero (points too close together or
/// too far apart for the diffusion time).
///
/// # Errors
/// [`MatchError::Solver`] for a vertex outside the input meshes.
///
/// Complexity: O(m V K + m³ F') per shape for `m` correspondences (see
/// [`shape_features::heat_kernel_chirality`]); about 0.15 s per shape for
/// 30 matches on 12,500 vertices.
///
/// # Example
/// ```
/// use shape_corr::{orientation_agreement, Correspondence, MatchConfig, Matcher};
/// use shape_features::{articulated_figure, ARTICULATED_JOINTS};
/// let mesh = articulated_figure(3, [0.0; ARTICULATED_JOINTS]);
/// let matcher = Matcher::new(MatchConfig::default())?;
/// let (source, target) = (matcher.prepare_source(&mesh)?, matcher.prepare_target(&mesh.mirrored())?);
/// // The same vertex on the mirror image: every match reverses orientation.
/// let matches: Vec<Correspondence> = source
///     .feature_points
///     .iter()
///     .map(|&v| source.input_vertices[v])
///     .map(|v| Correspondence { source: v, target: v, confidence: 1.0 })
///     .collect();
/// assert!(orientation_agreement(&source, &target, &matches)?.unwrap() < -0.9);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn orientation_agreement(
    source: &PreparedShape,
    target: &PreparedShape,
    correspondences: &[Correspondence],
) -> Result<Option<f64>, MatchError> {
    let (source_local, target_local) = (source.local_ids(), target.local_ids());
    let local = |ids: &[Option<usize>], v: usize| {
        ids.get(v).copied().ok_or(MatchError::Solver(
            shape_features::SolverError::VertexOutOfBounds {
                vertex: v,
                vertex_count: ids.len(),
            },
        ))
    };
    let mut points = (Vec::new(), Vec::new());
    for c in correspondences {
        if let (Some(a), Some(b)) = (
            local(&source_local, c.source)?,
            local(&target_local, c.target)?,
        ) {
            points.0.push(a);
            points.1.push(b);
        }
    }
    if points.0.len() < 3 {
        return Ok(None);
    }
    let (chi_1, chi_2) = rayon::join(
        || heat_kernel_chirality(&source.mesh, &source.spectrum, &points.0, AGREEMENT_TIME),
        || heat_kernel_chirality(&target.mesh, &target.spectrum, &points.1, AGREEMENT_TIME),
    );
    let (chi_1, chi_2) = (chi_1?, chi_2?);
    let (mut cross, mut norm_1, mut norm_2) = (0.0, 0.0, 0.0);
    for (x, y) in chi_1.iter().zip(&chi_2) {
        cross += x * y;
        norm_1 += x * x;
        norm_2 += y * y;
    }
    Ok((norm_1 > 0.0 && norm_2 > 0.0).then(|| cross / (norm_1 * norm_2).sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{MatchConfig, Matcher};
    use shape_features::{ARTICULATED_JOINTS, articulated_figure};

    fn identity_matches(shape: &PreparedShape) -> Vec<Correspondence> {
        shape
            .feature_points
            .iter()
            .map(|&v| Correspondence {
                source: shape.input_vertices[v],
                target: shape.input_vertices[v],
                confidence: 1.0,
            })
            .collect()
    }

    #[test]
    fn agreement_is_one_for_a_bent_copy_and_minus_one_for_its_mirror_image()
    -> Result<(), Box<dyn std::error::Error>> {
        let rest = articulated_figure(3, [0.0; ARTICULATED_JOINTS]);
        let bent = articulated_figure(3, [0.6, -0.5, 0.4, 0.5, -0.3]);
        let matcher = Matcher::new(MatchConfig::default())?;
        let source = matcher.prepare_source(&rest)?;
        let matches = identity_matches(&source);
        let same = orientation_agreement(&source, &matcher.prepare_target(&bent)?, &matches)?
            .expect("30 matches");
        let mirrored = orientation_agreement(
            &source,
            &matcher.prepare_target(&bent.mirrored())?,
            &matches,
        )?
        .expect("30 matches");
        assert!(same > 0.9, "bent copy: {same}");
        assert!(mirrored < -0.9, "mirror image: {mirrored}");
        Ok(())
    }

    #[test]
    fn agreement_ignores_rigid_motion_and_scale() -> Result<(), Box<dyn std::error::Error>> {
        let rest = articulated_figure(3, [0.0; ARTICULATED_JOINTS]);
        let (c, s) = (0.6f64.cos(), 0.6f64.sin());
        let moved = rest.map_vertices(|p| {
            [
                2.5 * (c * p[0] - s * p[1]) + 1.0,
                2.5 * (s * p[0] + c * p[1]) - 2.0,
                2.5 * p[2] + 0.5,
            ]
        })?;
        let matcher = Matcher::new(MatchConfig::default())?;
        let source = matcher.prepare_source(&rest)?;
        let matches = identity_matches(&source);
        let to_itself = orientation_agreement(&source, &matcher.prepare_target(&rest)?, &matches)?
            .expect("30 matches");
        let to_moved = orientation_agreement(&source, &matcher.prepare_target(&moved)?, &matches)?
            .expect("30 matches");
        assert!((to_itself - 1.0).abs() < 1e-9, "to itself: {to_itself}");
        assert!(
            (to_moved - 1.0).abs() < 1e-3,
            "to the moved copy: {to_moved}"
        );
        Ok(())
    }

    #[test]
    fn fewer_than_three_matches_give_none_and_bad_ids_an_error()
    -> Result<(), Box<dyn std::error::Error>> {
        let rest = articulated_figure(3, [0.0; ARTICULATED_JOINTS]);
        let matcher = Matcher::new(MatchConfig::default())?;
        let (source, target) = (
            matcher.prepare_source(&rest)?,
            matcher.prepare_target(&rest)?,
        );
        let matches = identity_matches(&source);
        assert_eq!(
            orientation_agreement(&source, &target, &matches[..2])?,
            None
        );
        let outside = Correspondence {
            source: rest.n_vertices(),
            target: 0,
            confidence: 1.0,
        };
        assert!(orientation_agreement(&source, &target, &[outside]).is_err());
        Ok(())
    }
}
