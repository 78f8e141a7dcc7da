//! The handedness of triples of surface points, from heat kernel maps.

use crate::error::SolverError;
use crate::mesh::TriMesh;
use crate::spectrum::Spectrum;
use crate::vec3::{cross, dot, norm, sub};
use faer::Mat;
use rayon::prelude::*;

/// Heat kernel map values below this fraction of their peak are treated as
/// zero, so each weight only touches the faces near its point.
const SUPPORT: f64 = 1e-3;

/// The heat kernel chirality of every ordered triple of `points`: an
/// intrinsic, smooth measure of whether `(a, b, c)` turn counter-clockwise
/// (positive) or clockwise (negative) around the surface normal.
///
/// With `h_a = k_t(., a) / max k_t(., a)` the heat kernel map of point `a`
/// scaled to peak 1, the value for `(a, b, c)` is
///
/// ```text
/// chi(a, b, c) = ∫ h_c <n, ∇h_a × ∇h_b> + h_a <n, ∇h_b × ∇h_c> + h_b <n, ∇h_c × ∇h_a> dA
/// ```
///
/// (per face, gradients of the piecewise-linear maps, face means of the
/// weights). It is invariant under cyclic shifts of the triple, changes sign
/// under a swap of two points and under a reflection of the surface, and
/// only depends on the metric and the orientation, so bending keeps it. It is
/// also invariant under scaling: `time` is in units of the surface area (a
/// map spreads over a geodesic radius of about `2 sqrt(time x area)`).
/// Unlike the angle between geodesic directions at a point, it does not flip
/// where two shortest paths around a limb are almost equally long.
///
/// # Arguments
/// - `mesh`, `spectrum`: the surface and its Laplace-Beltrami eigenpairs.
/// - `points`: `n` vertices.
/// - `time`: diffusion time in units of the area, positive.
///
/// # Returns
/// `n^3` values, entry `(a * n + b) * n + c` for the triple
/// `(points[a], points[b], points[c])` (zero when two of them coincide).
///
/// # Errors
/// [`SolverError::InvalidArgument`] if `time` is not positive and finite or
/// the spectrum does not belong to `mesh`;
/// [`SolverError::VertexOutOfBounds`] for a point that is not a vertex.
///
/// # Complexity
/// O(n V K) for the maps plus O(n^3 F') for the integrals, `F'` the faces
/// where a map is non-negligible.
///
/// # Example
/// ```
/// use shape_features::{heat_kernel_chirality, icosphere, laplacian_spectrum, SpectrumParams};
/// let sphere = icosphere(3);
/// let spectrum = laplacian_spectrum(&sphere, &SpectrumParams { k: 30, ..Default::default() })?;
/// // three vertices around the +z pole
/// let points = [0, 1, 2];
/// let chi = heat_kernel_chirality(&sphere, &spectrum, &points, 0.02)?;
/// let at = |a: usize, b: usize, c: usize| chi[(a * 3 + b) * 3 + c];
/// assert!(at(0, 1, 2).abs() > 0.0);
/// assert!((at(0, 1, 2) + at(1, 0, 2)).abs() < 1e-12);
/// assert!((at(0, 1, 2) - at(1, 2, 0)).abs() < 1e-12);
/// # Ok::<(), shape_features::SolverError>(())
/// ```
pub fn heat_kernel_chirality(
    mesh: &TriMesh,
    spectrum: &Spectrum,
    points: &[usize],
    time: f64,
) -> Result<Vec<f64>, SolverError> {
    if !(time.is_finite() && time > 0.0) {
        return Err(SolverError::InvalidArgument(format!(
            "chirality time must be positive and finite, got {time}"
        )));
    }
    let nv = mesh.n_vertices();
    if spectrum.eigenvectors.nrows() != nv {
        return Err(SolverError::InvalidArgument(format!(
            "spectrum has {} rows for a mesh of {nv} vertices",
            spectrum.eigenvectors.nrows()
        )));
    }
    if let Some(&vertex) = points.iter().find(|&&v| v >= nv) {
        return Err(SolverError::VertexOutOfBounds {
            vertex,
            vertex_count: nv,
        });
    }
    let maps = heat_kernel_maps(spectrum, points, time * mesh.area());
    let faces = FaceFields::new(mesh, &maps);
    let n = points.len();
    // p[(c * n + a) * n + b] = ∫ h_c (∂x h_a ∂y h_b) dA in each face's frame.
    let p: Vec<Vec<f64>> = (0..n)
        .into_par_iter()
        .map(|c| faces.weighted_products(c))
        .collect();
    let det = |c: usize, a: usize, b: usize| p[c][a * n + b] - p[c][b * n + a];
    let mut chi = vec![0.0; n * n * n];
    for a in 0..n {
        for b in 0..n {
            for c in 0..n {
                if a != b && b != c && c != a {
                    chi[(a * n + b) * n + c] = det(c, a, b) + det(a, b, c) + det(b, c, a);
                }
            }
        }
    }
    Ok(chi)
}

/// `V x n` heat kernel maps `k_t(., a)`, each scaled to peak 1.
fn heat_kernel_maps(spectrum: &Spectrum, points: &[usize], t: f64) -> Mat<f64> {
    let phi = &spectrum.eigenvectors;
    let coefficients = Mat::from_fn(spectrum.eigenvalues.len(), points.len(), |l, i| {
        (-spectrum.eigenvalues[l].max(0.0) * t).exp() * phi[(points[i], l)]
    });
    let mut maps = phi * &coefficients;
    for i in 0..points.len() {
        let peak = maps.col(i).iter().copied().fold(0.0_f64, f64::max);
        if peak > 0.0 {
            for x in maps.col_mut(i).iter_mut() {
                *x /= peak;
            }
        }
    }
    maps
}

/// Per face: area, the gradients of every map in the face's own 2D frame, and
/// every map's mean over the corners.
struct FaceFields {
    area: Vec<f64>,
    /// `F x n` gradient components along the face's first and second axes.
    dx: Mat<f64>,
    dy: Mat<f64>,
    /// `F x n` corner means.
    mean: Mat<f64>,
}

impl FaceFields {
    fn new(mesh: &TriMesh, maps: &Mat<f64>) -> Self {
        let (nf, n) = (mesh.n_faces(), maps.ncols());
        let mut area = vec![0.0; nf];
        let mut dx = Mat::zeros(nf, n);
        let mut dy = Mat::zeros(nf, n);
        let mut mean = Mat::zeros(nf, n);
        for (f, face) in mesh.faces().iter().enumerate() {
            let [p0, p1, p2] = mesh.face_corners(f);
            let edge = sub(p1, p0);
            let scaled = cross(edge, sub(p2, p0));
            let (twice, length) = (norm(scaled), norm(edge));
            if twice <= 0.0 || length <= 0.0 {
                continue;
            }
            let normal = scaled.map(|x| x / twice);
            let e1 = edge.map(|x| x / length);
            let e2 = cross(normal, e1);
            area[f] = twice / 2.0;
            // grad h = sum_k h_k (n x e_k) / (2A), e_k the edge opposite corner k.
            let edges = [sub(p2, p1), sub(p0, p2), sub(p1, p0)];
            let q = edges.map(|e| {
                let c = cross(normal, e);
                [dot(c, e1) / twice, dot(c, e2) / twice]
            });
            for i in 0..n {
                let h = face.map(|v| maps[(v, i)]);
                dx[(f, i)] = q[0][0] * h[0] + q[1][0] * h[1] + q[2][0] * h[2];
                dy[(f, i)] = q[0][1] * h[0] + q[1][1] * h[1] + q[2][1] * h[2];
                mean[(f, i)] = (h[0] + h[1] + h[2]) / 3.0;
            }
        }
        Self { area, dx, dy, mean }
    }

    /// Row-major `n x n`: entry `a * n + b` is `∫ h_c dx_a dy_b dA` over the
    /// faces where `h_c` is non-negligible.
    fn weighted_products(&self, c: usize) -> Vec<f64> {
        let n = self.dx.ncols();
        let support: Vec<usize> = (0..self.area.len())
            .filter(|&f| self.mean[(f, c)].abs() > SUPPORT && self.area[f] > 0.0)
            .collect();
        let weights: Vec<f64> = support
            .iter()
            .map(|&f| self.area[f] * self.mean[(f, c)])
            .collect();
        let x = Mat::from_fn(support.len(), n, |r, a| self.dx[(support[r], a)]);
        let y = Mat::from_fn(support.len(), n, |r, b| {
            weights[r] * self.dy[(support[r], b)]
        });
        let product = x.transpose() * &y;
        let mut out = vec![0.0; n * n];
        for a in 0..n {
            for b in 0..n {
                out[a * n + b] = product[(a, b)];
            }
        }
        out
    }
}
