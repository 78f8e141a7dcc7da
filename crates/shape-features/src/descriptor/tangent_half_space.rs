//! The share of a surface's area in front of each vertex's tangent plane.

use crate::laplacian::lumped_mass;
use crate::mesh::TriMesh;
use crate::vec3::{dot, sub};
use rayon::prelude::*;

/// For every vertex `v`, the fraction of the surface's area on the outer side
/// of its tangent plane: the area of `{x : <x - p_v, n_v> > 0}` over the
/// whole area, with `n_v` the outward vertex normal.
///
/// It is 0 wherever the surface touches its convex hull and grows where the
/// surface faces other parts of itself: on the inner side of a ring, on the
/// side of a thin plate that other parts stand out from. The two faces of a
/// thin part get different values, so a map that swaps them (a pair of
/// glasses turned half a turn, whose lenses and front and back trade places
/// while the metric barely changes) disagrees with the values where the
/// intrinsic descriptors cannot tell. It is invariant under rigid motions,
/// reflections and uniform scaling, not under bending: a limb that moves
/// changes the values of the parts it faces.
///
/// # Arguments
/// - `mesh`: a consistently oriented mesh (outward normals).
/// - `max_samples`: the area is estimated from at most this many vertices
///   (every `ceil(n / max_samples)`-th one), each weighted by its lumped
///   mass; at least 1.
///
/// # Returns
/// `n_vertices` values in `[0, 1]`.
///
/// # Complexity
/// O(n_vertices x min(n_vertices, max_samples)), in parallel over vertices.
///
/// # Panics
/// If `max_samples` is 0.
///
/// # Example
/// ```
/// use shape_features::{icosphere, tangent_half_space_area};
/// // A sphere lies behind each of its tangent planes.
/// let sphere = icosphere(2);
/// let values = tangent_half_space_area(&sphere, 1000);
/// assert!(values.iter().all(|&a| a == 0.0));
/// ```
pub fn tangent_half_space_area(mesh: &TriMesh, max_samples: usize) -> Vec<f64> {
    assert!(max_samples > 0, "max_samples must be at least 1");
    let n = mesh.n_vertices();
    let points = mesh.vertices();
    let normals = mesh.vertex_normals();
    let mass = lumped_mass(mesh);
    let samples: Vec<usize> = (0..n).step_by(n.div_ceil(max_samples).max(1)).collect();
    let total: f64 = samples.iter().map(|&s| mass[s]).sum();
    (0..n)
        .into_par_iter()
        .map(|v| {
            let in_front: f64 = samples
                .iter()
                .filter(|&&s| dot(sub(points[s], points[v]), normals[v]) > 0.0)
                .map(|&s| mass[s])
                .sum();
            if total > 0.0 { in_front / total } else { 0.0 }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{icosphere, torus};
    use std::f64::consts::TAU;

    /// The torus' area with `x < major - minor` over its whole area, by
    /// quadrature of `dA = minor (major + minor cos w) du dw`.
    fn inner_equator_exact(major: f64, minor: f64) -> f64 {
        let steps = 2000;
        let (mut inside, mut total) = (0.0, 0.0);
        for i in 0..steps {
            let u = TAU * (i as f64 + 0.5) / steps as f64;
            for j in 0..steps {
                let w = TAU * (j as f64 + 0.5) / steps as f64;
                let r = major + minor * w.cos();
                total += r;
                if r * u.cos() < major - minor {
                    inside += r;
                }
            }
        }
        inside / total
    }

    #[test]
    fn a_convex_surface_gives_zero() {
        let ellipsoid = icosphere(3)
            .map_vertices(|p| [1.6 * p[0], p[1], 0.6 * p[2]])
            .unwrap();
        let values = tangent_half_space_area(&ellipsoid, 5000);
        assert!(values.iter().all(|&a| a < 1e-12), "{values:?}");
    }

    #[test]
    fn the_torus_inner_equator_matches_quadrature() {
        let (major, minor) = (2.0, 0.5);
        let (n_major, n_minor) = (120, 60);
        let mesh = torus(major, minor, n_major, n_minor);
        let values = tangent_half_space_area(&mesh, 100_000);
        // Vertex (0, j) sits at angle w = TAU j / n_minor around the tube:
        // j = 0 on the outer equator, j = n_minor / 2 on the inner one.
        assert!(values[0] < 1e-12, "outer equator {}", values[0]);
        let inner = values[n_minor / 2];
        let exact = inner_equator_exact(major, minor);
        // The samples are vertices weighted by their lumped mass: the error
        // is about one ring of the mesh, 1 / n_major of the area.
        assert!(
            (inner - exact).abs() < 2.0 / n_major as f64,
            "inner {inner}, exact {exact}"
        );
    }

    #[test]
    fn rigid_motion_and_scaling_keep_the_values() {
        let mesh = torus(2.0, 0.7, 40, 20);
        let (c, s) = (0.6_f64, 0.8_f64);
        let moved = mesh
            .map_vertices(|p| {
                [
                    3.0 * (c * p[0] - s * p[1]) + 1.0,
                    3.0 * (s * p[0] + c * p[1]) - 2.0,
                    3.0 * p[2] + 0.5,
                ]
            })
            .unwrap();
        let a = tangent_half_space_area(&mesh, 500);
        let b = tangent_half_space_area(&moved, 500);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-9, "{x} against {y}");
        }
        // Some vertices face the hole: the values are not all zero.
        assert!(a.iter().any(|&x| x > 0.1));
    }

    #[test]
    #[should_panic(expected = "max_samples")]
    fn zero_samples_panics() {
        let _ = tangent_half_space_area(&icosphere(1), 0);
    }
}
