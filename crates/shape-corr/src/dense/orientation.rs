//! Orientation: the orientation-preserving operators of Ren et al. 2018 and
//! the orientation score of a point-to-point map.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};
use rayon::prelude::*;
use shape_features::TriMesh;

use super::error::DenseMapError;
use super::shape::SpectralShape;
use shape_features::vec3::{cross, dot, sub};

/// Per-face data of the discrete gradient on a unit-area copy of the mesh.
struct FaceGradients {
    /// Gradients of the three hat functions of each face.
    hat: Vec<[[f64; 3]; 3]>,
    /// Unit face normals.
    normal: Vec<[f64; 3]>,
    /// Face areas divided by the surface area.
    area: Vec<f64>,
}

impl FaceGradients {
    fn new(mesh: &TriMesh, surface_area: f64) -> Self {
        let length_scale = surface_area.sqrt();
        let n_faces = mesh.n_faces();
        let mut hat = Vec::with_capacity(n_faces);
        let mut normal = Vec::with_capacity(n_faces);
        let mut area = Vec::with_capacity(n_faces);
        for f in 0..n_faces {
            let p = mesh.face_corners(f);
            let scaled = mesh.face_normal_scaled(f);
            let twice_area = dot(scaled, scaled).sqrt();
            if twice_area == 0.0 {
                hat.push([[0.0; 3]; 3]);
                normal.push([0.0; 3]);
                area.push(0.0);
                continue;
            }
            let n = scaled.map(|c| c / twice_area);
            // grad of the hat function of corner c: n x (opposite edge, ccw) / (2 A),
            // on the copy scaled by 1 / sqrt(area) (lengths shrink, gradients grow).
            let g = [0, 1, 2].map(|c| {
                let e = sub(p[(c + 2) % 3], p[(c + 1) % 3]);
                cross(n, e).map(|x| x * length_scale / twice_area)
            });
            hat.push(g);
            normal.push(n);
            area.push(0.5 * twice_area / surface_area);
        }
        Self { hat, normal, area }
    }
}

/// The reduced orientation operators `O_f = Φᵀ M̃ W_f Φ` (`k x k`) of the
/// descriptor functions `f` (the columns of `descriptors`, `n x d`), with
/// `W_f g = ⟨n × ∇f / |∇f|, ∇g⟩` per face, averaged to the vertices with area
/// weights (Ren et al. 2018, eq. 5). In the basis this is
/// `O_f[i][j] = Σ_t A_t φ̄_i(t) ⟨r_t, ∇φ_j(t)⟩`, `φ̄_i(t)` the mean of `φ_i`
/// over the corners of face `t`. Faces where `∇f` vanishes contribute nothing.
pub(crate) fn orientation_operators(
    shape: &SpectralShape<'_>,
    descriptors: MatRef<'_, f64>,
    k: usize,
) -> Vec<Mat<f64>> {
    let mesh = shape.mesh();
    let faces = mesh.faces();
    let phi = shape.eigenvectors().subcols(0, k);
    let grads = FaceGradients::new(mesh, shape.area());
    let n_faces = faces.len();
    // Rows of the basis, contiguous (the loops below gather three rows per face).
    let rows: Vec<f64> = (0..phi.nrows())
        .flat_map(|v| (0..k).map(move |j| phi[(v, j)]))
        .collect();
    let row = |v: usize| &rows[v * k..(v + 1) * k];
    // Area-weighted corner means of the basis, one column per face: k x n_faces.
    let mut weighted_mean = Mat::<f64>::zeros(k, n_faces);
    for (t, face) in faces.iter().enumerate() {
        let w = grads.area[t] / 3.0;
        let column = weighted_mean
            .col_mut(t)
            .try_as_col_major_mut()
            .expect("contiguous column");
        let (ra, rb, rc) = (row(face[0]), row(face[1]), row(face[2]));
        for (j, x) in column.as_slice_mut().iter_mut().enumerate() {
            *x = w * (ra[j] + rb[j] + rc[j]);
        }
    }
    (0..descriptors.ncols())
        .into_par_iter()
        .map_init(
            || Mat::<f64>::zeros(k, n_faces),
            |derivative, s| {
                let f = descriptors.col(s);
                // Column t: the derivative of the basis along the rotated field on face t.
                for (t, face) in faces.iter().enumerate() {
                    let g = &grads.hat[t];
                    let mut grad_f = [0.0; 3];
                    for c in 0..3 {
                        for x in 0..3 {
                            grad_f[x] += f[face[c]] * g[c][x];
                        }
                    }
                    let rotated = cross(grads.normal[t], grad_f);
                    let len = dot(rotated, rotated).sqrt();
                    let column = derivative
                        .col_mut(t)
                        .try_as_col_major_mut()
                        .expect("contiguous column")
                        .as_slice_mut();
                    if len == 0.0 || !len.is_finite() {
                        column.fill(0.0);
                        continue;
                    }
                    let r = rotated.map(|x| x / len);
                    let w = [0, 1, 2].map(|c| dot(r, g[c]));
                    let (ra, rb, rc) = (row(face[0]), row(face[1]), row(face[2]));
                    for (j, x) in column.iter_mut().enumerate() {
                        *x = w[0] * ra[j] + w[1] * rb[j] + w[2] * rc[j];
                    }
                }
                let mut operator = Mat::<f64>::zeros(k, k);
                matmul(
                    operator.as_mut(),
                    Accum::Replace,
                    weighted_mean.as_ref(),
                    derivative.as_ref().transpose(),
                    1.0,
                    Par::Seq,
                );
                operator
            },
        )
        .collect()
}

/// Orientation score of a point-to-point map: `+1` for a map that preserves
/// orientation everywhere, `-1` for one that reverses it everywhere (such as a
/// left-right reflection of a symmetric shape).
///
/// Every source face `(a, b, c)` is sent to the target triangle
/// `(p2p_12[a], p2p_12[b], p2p_12[c])`; the face agrees if that triangle's
/// normal (corners in this order) points to the same side as the target's
/// surface normal there (the sum of the target's vertex normals at the three
/// images), and disagrees otherwise. The score is
/// `(area agreeing - area disagreeing) / source area`, in `[-1, 1]`; faces
/// whose image is degenerate (two corners on one vertex) count as neither.
/// A whole-map reflection shows as a score near `-1`; a map that is noisy but
/// correct scores well above `0`.
///
/// # Arguments
/// * `source`, `target` - the two meshes (shape 1 and shape 2).
/// * `p2p_12` - `source.n_vertices()` target vertices, `p2p_12[v1] = v2`.
///
/// # Errors
/// [`DenseMapError::MapLengthMismatch`] or [`DenseMapError::MapOutOfBounds`].
///
/// Complexity: O(F1 + V2) time.
///
/// # Example
/// ```
/// use shape_corr::orientation_score;
/// use shape_features::icosphere;
/// let sphere = icosphere(2);
/// let identity: Vec<usize> = (0..sphere.n_vertices()).collect();
/// assert!(orientation_score(&sphere, &sphere, &identity)? > 0.99);
/// // The reflection x -> -x, with faces flipped so that normals point outwards
/// // again: the same vertex ids now give an orientation-reversing map.
/// let mirrored = sphere.mirrored();
/// assert!(orientation_score(&sphere, &mirrored, &identity)? < -0.99);
/// // Without flipping the faces the reflected copy is inside out, and the
/// // map preserves orientation relative to the faces.
/// let inside_out = sphere.map_vertices(|p| [-p[0], p[1], p[2]])?;
/// assert!(orientation_score(&sphere, &inside_out, &identity)? > 0.99);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn orientation_score(
    source: &TriMesh,
    target: &TriMesh,
    p2p_12: &[usize],
) -> Result<f64, DenseMapError> {
    let signs = face_orientation_signs(source, target, p2p_12)?;
    let (mut signed, mut total) = (0.0, 0.0);
    for (f, sign) in signs.iter().enumerate() {
        let area = source.face_area(f);
        total += area;
        signed += area * sign;
    }
    Ok(if total > 0.0 { signed / total } else { 0.0 })
}

/// [`orientation_score`] restricted to the source faces `faces`, with
/// `image(v)` the target vertex of source vertex `v` (asked for the corners
/// of those faces only) and `normals` the target's vertex normals: an
/// estimate of the score from the images of a few vertices.
pub(crate) fn orientation_score_on_faces(
    source: &TriMesh,
    target: &TriMesh,
    normals: &[[f64; 3]],
    faces: &[usize],
    image: impl Fn(usize) -> usize,
) -> f64 {
    let (mut signed, mut total) = (0.0, 0.0);
    for &f in faces {
        let area = source.face_area(f);
        total += area;
        signed += area * image_orientation(target, normals, source.faces()[f].map(&image));
    }
    if total > 0.0 { signed / total } else { 0.0 }
}

/// Per source face: `1` if its image under `p2p_12` keeps its orientation
/// relative to the target's vertex normals, `-1` if it is turned over, `0`
/// if it collapses (two corners on one target vertex) or lies edge-on.
fn face_orientation_signs(
    source: &TriMesh,
    target: &TriMesh,
    p2p_12: &[usize],
) -> Result<Vec<f64>, DenseMapError> {
    check_p2p(p2p_12, source.n_vertices(), target.n_vertices())?;
    let normals = target.vertex_normals();
    Ok(source
        .faces()
        .iter()
        .map(|face| image_orientation(target, &normals, face.map(|v| p2p_12[v])))
        .collect())
}

/// `1` if the target triangle `[p, q, r]` turns the same way as the
/// target's vertex normals there, `-1` if it is turned over, `0` if it is
/// degenerate (a repeated corner) or edge-on.
fn image_orientation(target: &TriMesh, normals: &[[f64; 3]], [p, q, r]: [usize; 3]) -> f64 {
    if p == q || q == r || r == p {
        return 0.0;
    }
    let positions = target.vertices();
    let image = cross(
        sub(positions[q], positions[p]),
        sub(positions[r], positions[p]),
    );
    let surface = [0, 1, 2].map(|x| normals[p][x] + normals[q][x] + normals[r][x]);
    let d = dot(image, surface);
    if d > 0.0 {
        1.0
    } else if d < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Where a map preserves orientation: per source vertex, the area-weighted
/// share of incident faces whose images keep their orientation, mapped to
/// `[-1, 1]` like [`orientation_score`] and smoothed by projection onto the
/// first `k` eigenfunctions of the source (a low-pass filter). Negative
/// values mark regions the map mirrors, for example one arm sent onto the
/// other while the rest of the body is matched properly.
///
/// # Errors
/// [`DenseMapError::MapLengthMismatch`], [`DenseMapError::MapOutOfBounds`],
/// or [`DenseMapError::BasisTooLarge`] if `k` exceeds the source's basis.
///
/// Complexity: O(F + n k).
pub fn orientation_field(
    source: &SpectralShape<'_>,
    target: &TriMesh,
    p2p_12: &[usize],
    k: usize,
) -> Result<Vec<f64>, DenseMapError> {
    let mesh = source.mesh();
    let signs = face_orientation_signs(mesh, target, p2p_12)?;
    let phi = source.basis(k, super::error::DenseShapeSide::Source)?;
    let (mut signed, mut area) = (vec![0.0; mesh.n_vertices()], vec![0.0; mesh.n_vertices()]);
    for (f, face) in mesh.faces().iter().enumerate() {
        let a = mesh.face_area(f);
        for &v in face {
            signed[v] += a * signs[f];
            area[v] += a;
        }
    }
    let field = Mat::from_fn(mesh.n_vertices(), 1, |v, _| {
        if area[v] > 0.0 {
            signed[v] / area[v]
        } else {
            0.0
        }
    });
    let smooth = phi * super::fmap::project(phi, source.mass(), field.as_ref());
    Ok((0..mesh.n_vertices()).map(|v| smooth[(v, 0)]).collect())
}

/// Checks that `p2p_12` has one entry per source vertex, all target vertices.
pub(crate) fn check_p2p(p2p_12: &[usize], n1: usize, n2: usize) -> Result<(), DenseMapError> {
    if p2p_12.len() != n1 {
        return Err(DenseMapError::MapLengthMismatch {
            len: p2p_12.len(),
            n_vertices: n1,
        });
    }
    if let Some(vertex) = p2p_12.iter().position(|&v| v >= n2) {
        return Err(DenseMapError::MapOutOfBounds {
            vertex,
            image: p2p_12[vertex],
            n_vertices: n2,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hat_gradients_sum_to_zero_and_reproduce_linear_functions() {
        let mesh = shape_features::grid(3, 2, 1.5, 1.0);
        let area = mesh.area();
        let grads = FaceGradients::new(&mesh, area);
        let s = area.sqrt();
        for (t, face) in mesh.faces().iter().enumerate() {
            let g = grads.hat[t];
            for x in 0..3 {
                assert!((g[0][x] + g[1][x] + g[2][x]).abs() < 1e-12);
            }
            // f(p) = 2 x - y has gradient (2, -1, 0); on the unit-area copy
            // the coordinates are p / s, so the gradient there is s (2, -1, 0).
            let mut grad = [0.0; 3];
            for c in 0..3 {
                let p = mesh.vertices()[face[c]];
                let value = 2.0 * p[0] - p[1];
                for x in 0..3 {
                    grad[x] += value * g[c][x] / s;
                }
            }
            assert!((grad[0] - 2.0).abs() < 1e-12 && (grad[1] + 1.0).abs() < 1e-12);
            assert!(grad[2].abs() < 1e-12);
        }
    }

    #[test]
    fn reflection_negates_the_operators() {
        // A mesh and its mirror image (x -> -x, faces flipped to keep normals
        // outward) share vertex ids, basis and descriptor values; the
        // rotated gradient field reverses, so O' = -O.
        let mesh = shape_features::articulated_figure(2, [0.3, -0.2, 0.4, 0.1, 0.0]);
        let mirror = mesh.mirrored();
        let n = mesh.n_vertices();
        let mass = shape_features::lumped_mass(&mesh);
        let p = mesh.vertices();
        let basis = Mat::from_fn(n, 4, |v, j| if j == 0 { 1.0 } else { p[v][j - 1] });
        let values = [0.0, 1.0, 2.0, 3.0];
        let shape = SpectralShape::new(&mesh, &values, basis.as_ref(), &mass).unwrap();
        let mirrored = SpectralShape::new(&mirror, &values, basis.as_ref(), &mass).unwrap();
        let f = Mat::from_fn(n, 2, |v, s| {
            if s == 0 {
                p[v][0] + 2.0 * p[v][1]
            } else {
                p[v][2] * p[v][2] - p[v][1]
            }
        });
        let o = orientation_operators(&shape, f.as_ref(), 4);
        let om = orientation_operators(&mirrored, f.as_ref(), 4);
        for (a, b) in o.iter().zip(&om) {
            assert!(a.norm_l2() > 1e-3);
            assert!((a + b).norm_l2() < 1e-10 * a.norm_l2());
        }
    }

    #[test]
    fn degenerate_images_count_as_neither() {
        let sphere = shape_features::icosphere(1);
        let collapsed = vec![0; sphere.n_vertices()];
        assert_eq!(
            orientation_score(&sphere, &sphere, &collapsed).unwrap(),
            0.0
        );
        assert!(matches!(
            orientation_score(&sphere, &sphere, &[0, 1]),
            Err(DenseMapError::MapLengthMismatch { .. })
        ));
    }
}
