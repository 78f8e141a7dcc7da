//! The cotangent Laplace-Beltrami operator and the lumped (barycentric) mass.
//!
//! Sign convention: the stiffness matrix `L` is symmetric positive
//! semidefinite, `L 1 = 0`, and the Laplace-Beltrami eigenproblem is the
//! generalised problem `L phi = lambda M phi` with `lambda_0 = 0`.
//!
//! # Treatment of bad triangles
//!
//! Sharp & Crane (2020), *A Laplacian for nonmanifold triangle meshes*, obtain
//! a robust Laplacian by building the intrinsic Delaunay triangulation of the
//! *tufted cover* of the mesh: edge flips make every cotangent weight
//! non-negative (a maximum principle holds) and the tufted cover makes
//! nonmanifold input well defined. We do not implement intrinsic edge flips
//! (they need a signpost or integer-coordinate data structure that no other
//! part of this crate requires), so `cotan_laplacian` is the plain cotangent
//! Laplacian of the given triangulation, made numerically safe:
//!
//! - **Cotangents from edge lengths.** For a corner opposite an edge of length
//!   `a`, with adjacent edges `b` and `c`, `cot = (b^2 + c^2 - a^2) / (4 A)`.
//!   This is exact for obtuse triangles (the cotangent is then negative, as it
//!   should be) and uses only intrinsic quantities, like Sharp & Crane.
//! - **Degenerate faces are skipped.** A face whose area is at most
//!   [`DEGENERATE_AREA_RATIO`] times the mean face area contributes nothing to
//!   `L` (its cotangents are undefined) and its (near-zero) area still goes to
//!   the mass, so the mass keeps summing to the surface area.
//! - **Extreme cotangents are scaled down** so that the largest of a face's
//!   three has magnitude [`MAX_COTANGENT`] = 1e5 (an angle of about 1e-5 rad
//!   or within 1e-5 rad of pi). Such slivers would otherwise dominate the
//!   matrix and ruin the conditioning of the shifted factorisation used by the
//!   eigensolver, while carrying no reliable geometric information. The three
//!   are scaled by one common factor rather than clamped one by one: that
//!   keeps the face's block positive semidefinite.
//!
//! Negative weights from obtuse triangles are kept (they are correct for the
//! cotangent discretisation and the matrix stays positive semidefinite, since
//! each face contributes a positive semidefinite 3 x 3 block), so no maximum
//! principle is guaranteed: run mesh hygiene or remesh when that matters.
//! Nonmanifold edges are summed over all their faces, which is what the
//! tufted cover would give before flipping.

use crate::mesh::TriMesh;
use crate::mesh::{cross, norm, sub};
use faer::sparse::{SparseColMat, Triplet};

/// Faces whose area is at most this fraction of the mean face area are
/// treated as degenerate by [`cotan_laplacian`] and contribute no stiffness.
pub const DEGENERATE_AREA_RATIO: f64 = 1e-12;

/// Bound on the magnitude of a single corner cotangent in [`cotan_laplacian`].
pub const MAX_COTANGENT: f64 = 1e5;

/// The cotangent stiffness matrix of a triangle mesh (the weak
/// Laplace-Beltrami operator, positive semidefinite).
///
/// Entry `(i, j)` for an edge `ij` is `-(cot a + cot b) / 2`, where `a` and
/// `b` are the angles opposite the edge in its (one or two, or more for a
/// nonmanifold edge) faces; the diagonal is minus the sum of its row's
/// off-diagonal entries, so `L 1 = 0`. For a function `u` sampled at the
/// vertices, `u^T L u` is the Dirichlet energy `∫ |∇u|^2` of its piecewise
/// linear interpolant. See the module documentation for how obtuse and
/// degenerate triangles are treated.
///
/// # Arguments
/// - `mesh`: any valid triangle mesh (boundaries and several components allowed).
///
/// # Returns
/// A symmetric `n_vertices x n_vertices` sparse matrix with both triangles
/// stored; rows and columns of unreferenced vertices are empty.
///
/// # Complexity
/// O(F log F) time for F faces (building the compressed matrix from
/// `12 F` triplets), O(F) memory.
///
/// # References
/// - U. Pinkall and K. Polthier, *Computing discrete minimal surfaces and their
///   conjugates*, Experimental Mathematics 2(1), 1993.
/// - N. Sharp and K. Crane, *A Laplacian for nonmanifold triangle meshes*,
///   Computer Graphics Forum 39(5), 2020 (the robust variant we approximate).
///
/// # Example
/// ```
/// use shape_features::{cotan_laplacian, grid};
/// let plane = grid(8, 8, 1.0, 1.0);
/// let l = cotan_laplacian(&plane);
/// // The Dirichlet energy of u = x on the unit square is its area, 1.
/// let x: Vec<f64> = plane.vertices().iter().map(|p| p[0]).collect();
/// let mut energy = 0.0;
/// for j in 0..l.ncols() {
///     for (&i, &v) in l.row_idx_of_col_raw(j).iter().zip(l.val_of_col(j)) {
///         energy += x[i] * v * x[j];
///     }
/// }
/// assert!((energy - 1.0).abs() < 1e-12);
/// ```
pub fn cotan_laplacian(mesh: &TriMesh) -> SparseColMat<usize, f64> {
    let n = mesh.n_vertices();
    let areas = mesh.face_areas();
    let mean_area = areas.iter().sum::<f64>() / areas.len() as f64;
    let threshold = DEGENERATE_AREA_RATIO * mean_area;

    let mut off_diagonal: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(6 * mesh.n_faces());
    let mut diagonal = vec![0.0; n];
    for (f, face) in mesh.faces().iter().enumerate() {
        let area = areas[f];
        if area <= threshold {
            continue;
        }
        for (corner, weight) in corner_cotangents(mesh, f, area).into_iter().enumerate() {
            // The corner `corner` is opposite the edge between the other two.
            let i = face[(corner + 1) % 3];
            let j = face[(corner + 2) % 3];
            let w = 0.5 * weight;
            off_diagonal.push(Triplet::new(i, j, -w));
            off_diagonal.push(Triplet::new(j, i, -w));
            diagonal[i] += w;
            diagonal[j] += w;
        }
    }
    off_diagonal.extend(
        diagonal
            .iter()
            .enumerate()
            .map(|(i, &d)| Triplet::new(i, i, d)),
    );
    SparseColMat::try_new_from_triplets(n, n, &off_diagonal)
        .expect("indices are in range and the matrix fits in memory")
}

/// Cotangents of the three corner angles of face `f` (of area `area > 0`),
/// computed from edge lengths and scaled together so none exceeds
/// `±MAX_COTANGENT`.
fn corner_cotangents(mesh: &TriMesh, f: usize, area: f64) -> [f64; 3] {
    let p = mesh.face_corners(f);
    // squared length of the edge opposite each corner
    let opposite = [0, 1, 2].map(|c| {
        let e = sub(p[(c + 1) % 3], p[(c + 2) % 3]);
        e[0] * e[0] + e[1] * e[1] + e[2] * e[2]
    });
    let four_area = 4.0 * area;
    let cotangents = [0, 1, 2].map(|c| {
        let a2 = opposite[c];
        let b2 = opposite[(c + 1) % 3];
        let c2 = opposite[(c + 2) % 3];
        (b2 + c2 - a2) / four_area
    });
    // Scale the three together, never clamp one alone: the cotangents of a
    // triangle satisfy cot a cot b + cot b cot c + cot c cot a = 1, which is
    // what makes the face's stiffness positive semidefinite; a common factor
    // keeps that, clamping a single one breaks it (a sliver then makes L
    // indefinite and the Cholesky factorisation fails).
    let largest = cotangents.iter().fold(0.0_f64, |m, c| m.max(c.abs()));
    if largest > MAX_COTANGENT {
        cotangents.map(|c| c * (MAX_COTANGENT / largest))
    } else {
        cotangents
    }
}

/// The lumped (barycentric) mass of each vertex: a third of the area of every
/// incident face.
///
/// This is the diagonal mass matrix `M` of the eigenproblem `L phi = lambda M
/// phi`. Degenerate faces are not treated specially (their area is tiny), so
/// the masses always sum to [`TriMesh::area`] up to rounding.
///
/// # Arguments
/// - `mesh`: any valid triangle mesh.
///
/// # Returns
/// A vector of length `n_vertices`; the mass of an unreferenced vertex (or of
/// one whose faces all have zero area) is zero.
///
/// # Complexity
/// O(F).
///
/// # References
/// M. Meyer, M. Desbrun, P. Schröder and A. H. Barr, *Discrete
/// differential-geometry operators for triangulated 2-manifolds*, VisMath
/// 2002 (barycentric cells).
///
/// # Example
/// ```
/// let sphere = shape_features::icosphere(2);
/// let mass = shape_features::lumped_mass(&sphere);
/// let total: f64 = mass.iter().sum();
/// assert!((total - sphere.area()).abs() < 1e-12);
/// assert!(mass.iter().all(|&m| m > 0.0));
/// ```
pub fn lumped_mass(mesh: &TriMesh) -> Vec<f64> {
    let mut mass = vec![0.0; mesh.n_vertices()];
    for (f, face) in mesh.faces().iter().enumerate() {
        let [a, b, c] = mesh.face_corners(f);
        let third = norm(cross(sub(b, a), sub(c, a))) / 6.0;
        for &v in face {
            mass[v] += third;
        }
    }
    mass
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{cylinder, grid, icosphere, torus};

    /// Dense copy of a sparse matrix, `dense[i][j]`.
    fn to_dense(l: &SparseColMat<usize, f64>) -> Vec<Vec<f64>> {
        let mut dense = vec![vec![0.0; l.ncols()]; l.nrows()];
        for j in 0..l.ncols() {
            for (&i, &v) in l.row_idx_of_col_raw(j).iter().zip(l.val_of_col(j)) {
                dense[i][j] += v;
            }
        }
        dense
    }

    fn apply(l: &SparseColMat<usize, f64>, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; l.nrows()];
        for j in 0..l.ncols() {
            for (&i, &v) in l.row_idx_of_col_raw(j).iter().zip(l.val_of_col(j)) {
                y[i] += v * x[j];
            }
        }
        y
    }

    fn max_abs_entry(l: &SparseColMat<usize, f64>) -> f64 {
        l.val().iter().fold(0.0_f64, |m, v| m.max(v.abs()))
    }

    #[test]
    fn symmetric_with_zero_row_sums() {
        for mesh in [
            icosphere(2),
            torus(2.0, 0.5, 20, 10),
            grid(7, 5, 2.0, 1.0),
            cylinder(1.0, 2.0, 12, 4),
        ] {
            let l = cotan_laplacian(&mesh);
            let dense = to_dense(&l);
            let scale = max_abs_entry(&l);
            for i in 0..dense.len() {
                for j in 0..dense.len() {
                    assert!((dense[i][j] - dense[j][i]).abs() <= 1e-14 * scale);
                }
            }
            let row_sums = apply(&l, &vec![1.0; mesh.n_vertices()]);
            assert!(row_sums.iter().all(|s| s.abs() <= 1e-13 * scale));
            // every vertex of these meshes has a positive diagonal entry
            assert!((0..dense.len()).all(|i| dense[i][i] > 0.0));
        }
    }

    #[test]
    fn mass_sums_to_area() {
        for mesh in [icosphere(3), torus(2.0, 0.5, 30, 12), grid(4, 9, 1.0, 3.0)] {
            let total: f64 = lumped_mass(&mesh).iter().sum();
            assert!((total - mesh.area()).abs() <= 1e-12 * mesh.area());
        }
        // one right triangle: each vertex gets a third of 1/2
        let tri = TriMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            vec![[0, 1, 2]],
        )
        .unwrap();
        assert!(
            lumped_mass(&tri)
                .iter()
                .all(|&m| (m - 1.0 / 6.0).abs() < 1e-15)
        );
    }

    #[test]
    fn single_triangle_by_hand() {
        // Right angle at vertex 0: cot 90° = 0, cot 45° = 1 at vertices 1, 2.
        let tri = TriMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            vec![[0, 1, 2]],
        )
        .unwrap();
        let d = to_dense(&cotan_laplacian(&tri));
        let expected = [[1.0, -0.5, -0.5], [-0.5, 0.5, 0.0], [-0.5, 0.0, 0.5]];
        for i in 0..3 {
            for j in 0..3 {
                assert!((d[i][j] - expected[i][j]).abs() < 1e-15, "{i} {j}");
            }
        }
    }

    #[test]
    fn obtuse_triangle_has_negative_weight() {
        // Angle at vertex 2 is obtuse, so the weight of edge 01 is negative
        // (the off-diagonal entry positive), exactly -cot(angle)/2.
        let tri = TriMesh::new(
            vec![[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 0.2, 0.0]],
            vec![[0, 1, 2]],
        )
        .unwrap();
        let d = to_dense(&cotan_laplacian(&tri));
        let angle = 2.0 * (1.0_f64 / 0.2).atan();
        let expected = -0.5 / angle.tan();
        assert!((d[0][1] - expected).abs() < 1e-13);
        assert!(d[0][1] > 0.0);
    }

    #[test]
    fn linear_functions_are_harmonic_inside_a_plane() {
        let (nx, ny) = (9, 6);
        let plane = grid(nx, ny, 2.0, 1.5)
            .map_vertices(|p| {
                // a rotated, shifted copy in 3D keeps the property
                [0.6 * p[0] - 0.8 * p[1], 0.8 * p[0] + 0.6 * p[1], 0.3]
            })
            .unwrap();
        let l = cotan_laplacian(&plane);
        let u: Vec<f64> = plane
            .vertices()
            .iter()
            .map(|p| 3.0 * p[0] - 2.0 * p[1] + 1.0)
            .collect();
        let lu = apply(&l, &u);
        let scale = max_abs_entry(&l) * 10.0;
        for j in 1..ny {
            for i in 1..nx {
                assert!(lu[j * (nx + 1) + i].abs() < 1e-13 * scale);
            }
        }
    }

    #[test]
    fn dirichlet_energy_of_a_coordinate_is_the_area() {
        let plane = grid(13, 7, 3.0, 2.0);
        let l = cotan_laplacian(&plane);
        for axis in 0..2 {
            let u: Vec<f64> = plane.vertices().iter().map(|p| p[axis]).collect();
            let energy: f64 = u.iter().zip(apply(&l, &u)).map(|(a, b)| a * b).sum();
            assert!((energy - 6.0).abs() < 1e-12, "{energy}");
        }
    }

    #[test]
    fn degenerate_faces_are_skipped_and_slivers_clamped() {
        // A unit square split into two triangles plus a zero-area face on the
        // diagonal's midpoint, and a sliver.
        let vertices = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.5, 0.5, 0.0],
        ];
        let faces = vec![[0, 1, 2], [0, 2, 3], [0, 4, 2]];
        let mesh = TriMesh::new(vertices, faces).unwrap();
        let l = cotan_laplacian(&mesh);
        assert!(l.val().iter().all(|v| v.is_finite()));
        let d = to_dense(&l);
        assert!(d[4].iter().all(|&v| v == 0.0));
        let mass = lumped_mass(&mesh);
        assert_eq!(mass[4], 0.0);

        let sliver = TriMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1e-9, 0.0]],
            vec![[0, 1, 2]],
        )
        .unwrap();
        let l = cotan_laplacian(&sliver);
        assert!(max_abs_entry(&l) <= MAX_COTANGENT + 1.0);
        let row_sums = apply(&l, &[1.0; 3]);
        assert!(row_sums.iter().all(|s| s.abs() < 1e-9));
    }

    #[test]
    fn sliver_keeps_the_laplacian_positive_semidefinite() {
        let mesh = TriMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1e-8, 0.0]],
            vec![[0, 1, 2]],
        )
        .unwrap();
        let l = to_dense(&cotan_laplacian(&mesh));
        let u = [0.0, 1.0, 0.5];
        let energy: f64 = (0..3)
            .flat_map(|i| (0..3).map(move |j| (i, j)))
            .map(|(i, j)| u[i] * l[i][j] * u[j])
            .sum();
        assert!(energy >= -1e-9, "u^T L u = {energy}");
    }
}
