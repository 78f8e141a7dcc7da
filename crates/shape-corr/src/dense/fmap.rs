//! The functional map fitted to descriptor functions (Ovsjanikov et al.
//! 2012), with the Laplacian commutativity term and the orientation-preserving
//! term of Ren et al. 2018.

use faer::linalg::solvers::Solve;
use faer::reborrow::Reborrow;
use faer::{Mat, MatRef, Side};
use shape_features::EdgeGeodesics;

use super::error::{DenseMapError, DenseShapeSide};
use super::orientation::orientation_operators;
use super::shape::SpectralShape;

/// Functions of the matched points that a functional map is fitted to.
///
/// Times and widths are in the units of the unit-area copy of each shape
/// (see [`SpectralShape`]), so the same value suits shapes of any size.
#[derive(Debug, Clone, PartialEq)]
pub enum CorrespondenceDescriptor {
    /// Heat kernel maps `k_t(x, a) = Σ_l exp(-λ_l t) φ_l(x) φ_l(a)` around
    /// each matched point `a`, at each time `t`, summed over all eigenpairs
    /// available (cheap: one product with the eigenbasis).
    HeatKernelMaps {
        /// Diffusion times (unit-area units; `t` spreads the kernel over a
        /// radius of about `2√t`).
        times: Vec<f64>,
    },
    /// Gaussians of the edge-graph geodesic distance,
    /// `exp(-d(x, a)² / 2σ²)` around each matched point `a`, for each width `σ`.
    GeodesicGaussians {
        /// Widths `σ` in units of `sqrt(area)`.
        widths: Vec<f64>,
    },
}

impl Default for CorrespondenceDescriptor {
    fn default() -> Self {
        Self::HeatKernelMaps {
            times: vec![0.002, 0.005, 0.01, 0.02],
        }
    }
}

impl CorrespondenceDescriptor {
    /// Number of functions per matched point.
    pub fn functions_per_point(&self) -> usize {
        match self {
            Self::HeatKernelMaps { times } => times.len(),
            Self::GeodesicGaussians { widths } => widths.len(),
        }
    }
}

/// The descriptor functions of `points` on `shape`: column
/// `s * points.len() + i` is function `s` (time or width `s`) around
/// `points[i]`, scaled to unit norm in the normalised mass (a column that
/// vanishes stays zero).
///
/// # Arguments
/// * `shape` - the shape with its eigenbasis.
/// * `points` - vertices of `shape`.
/// * `descriptor` - which functions.
///
/// # Returns
/// `n_vertices x (functions_per_point x points.len())`.
///
/// # Errors
/// [`DenseMapError::InvalidParameter`] for a time or width that is not
/// positive and finite; [`DenseMapError::Solver`] if a point is not a vertex.
///
/// Complexity: heat kernel maps O(n K m) for `m` columns and `K` eigenpairs;
/// geodesic Gaussians one Dijkstra search per point, O(p (V + E) log V).
///
/// # Example
/// ```
/// use faer::Mat;
/// use shape_corr::{correspondence_descriptors, CorrespondenceDescriptor, SpectralShape};
/// use shape_features::grid;
/// let mesh = grid(4, 4, 1.0, 1.0);
/// let n = mesh.n_vertices();
/// let mass = vec![1.0 / n as f64; n];
/// let phi = Mat::from_fn(n, 1, |_, _| 1.0);
/// let shape = SpectralShape::new(&mesh, &[0.0], phi.as_ref(), &mass)?;
/// let descriptor = CorrespondenceDescriptor::GeodesicGaussians { widths: vec![0.2, 0.5] };
/// let f = correspondence_descriptors(&shape, &[0, 12, 24], &descriptor)?;
/// assert_eq!((f.nrows(), f.ncols()), (n, 6));
/// // The Gaussian around vertex 12 peaks at vertex 12.
/// assert!((0..n).all(|v| f[(v, 1)] <= f[(12, 1)]));
/// # Ok::<(), shape_corr::DenseMapError>(())
/// ```
pub fn correspondence_descriptors(
    shape: &SpectralShape<'_>,
    points: &[usize],
    descriptor: &CorrespondenceDescriptor,
) -> Result<Mat<f64>, DenseMapError> {
    let n = shape.n_vertices();
    let p = points.len();
    if let Some(&vertex) = points.iter().find(|&&v| v >= n) {
        return Err(shape_features::SolverError::VertexOutOfBounds {
            vertex,
            vertex_count: n,
        }
        .into());
    }
    let mut functions = match descriptor {
        CorrespondenceDescriptor::HeatKernelMaps { times } => {
            check_positive("times", times)?;
            let phi = shape.eigenvectors();
            let lambda = shape.eigenvalues();
            let coefficients = Mat::from_fn(lambda.len(), times.len() * p, |l, col| {
                let (s, i) = (col / p, col % p);
                (-lambda[l] * times[s]).exp() * phi[(points[i], l)]
            });
            phi * &coefficients
        }
        CorrespondenceDescriptor::GeodesicGaussians { widths } => {
            check_positive("widths", widths)?;
            let fields = EdgeGeodesics::new(shape.mesh()).distances_from_each(points)?;
            let scale = shape.area().sqrt();
            Mat::from_fn(n, widths.len() * p, |v, col| {
                let (s, i) = (col / p, col % p);
                let d = fields[i][v] / scale;
                if d.is_finite() {
                    (-d * d / (2.0 * widths[s] * widths[s])).exp()
                } else {
                    0.0
                }
            })
        }
    };
    let mass = shape.mass();
    for col in 0..functions.ncols() {
        let column = functions.col_mut(col);
        let norm: f64 = column
            .rb()
            .iter()
            .zip(mass)
            .map(|(x, m)| m * x * x)
            .sum::<f64>()
            .sqrt();
        if norm > 0.0 {
            for x in column.iter_mut() {
                *x /= norm;
            }
        }
    }
    Ok(functions)
}

fn check_positive(name: &'static str, values: &[f64]) -> Result<(), DenseMapError> {
    if values.is_empty() {
        return Err(DenseMapError::InvalidParameter {
            name,
            problem: "is empty".into(),
        });
    }
    if let Some(v) = values.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        return Err(DenseMapError::InvalidParameter {
            name,
            problem: format!("contains {v}, expected positive finite values"),
        });
    }
    Ok(())
}

/// Sizes and weights of a functional-map fit.
#[derive(Debug, Clone, PartialEq)]
pub struct FunctionalMapParams {
    /// Basis size `k1` on the source.
    pub k_source: usize,
    /// Basis size `k2` on the target.
    pub k_target: usize,
    /// Weight `μ_L` of the Laplacian commutativity term, relative to the
    /// descriptor term (see [`functional_map_from_descriptors`]).
    pub laplacian_weight: f64,
    /// Weight `μ_O` of the orientation-preserving term, relative to the
    /// descriptor term; `0` switches it off.
    pub orientation_weight: f64,
}

impl Default for FunctionalMapParams {
    fn default() -> Self {
        Self {
            k_source: 20,
            k_target: 20,
            laplacian_weight: 1e-2,
            orientation_weight: 1e-1,
        }
    }
}

/// Fits the functional map `fmap_12` (`k2 x k1`) to corresponding descriptor
/// functions (Ovsjanikov et al. 2012), with Laplacian commutativity and,
/// optionally, the orientation-preserving term of Ren et al. 2018.
///
/// With `A = Φ1ᵀ M1 F1` (`k1 x d`) and `B = Φ2ᵀ M2 F2` (`k2 x d`) the
/// projected descriptors, `W` the diagonal of `weights`, and `Λ1`, `Λ2` the
/// eigenvalues, `C` minimises
///
/// `||(C A - B) W^½||² + μ_L' ||C Λ1 - Λ2 C||² + μ_O' Σ_s w_s ||C O1_s - O2_s C||²`
///
/// where `O_s` is the reduced orientation operator of descriptor `s`,
/// `g ↦ ⟨n × ∇f_s / |∇f_s|, ∇g⟩` averaged to vertices with area weights and
/// projected on the basis. A reflection turns `C O1 = O2 C` into
/// `C O1 = -O2 C`, so the term favours orientation-preserving maps. The
/// weights are relative: `μ_L' = μ_L tr(H_data) / tr(H_L)`, likewise for
/// `μ_O'`, with `H` the Hessian of each term, which makes the result invariant
/// to the scale of the descriptors and the number of eigenpairs. A ridge of
/// `1e-10 tr(H_data) / (k1 k2)` keeps the normal equations definite.
///
/// Without the orientation term the problem separates into one `k1 x k1`
/// system per row of `C`; with it, the `k1 k2` normal equations are solved
/// at once with a dense Cholesky factorisation.
///
/// # Arguments
/// * `source`, `target` - the shapes with their eigenbases.
/// * `descriptors_source` - `n1 x d`, function `s` on the source.
/// * `descriptors_target` - `n2 x d`, the corresponding function on the target.
/// * `weights` - `d` non-negative weights (for example correspondence confidences).
/// * `params` - basis sizes and term weights.
///
/// # Returns
/// `fmap_12`, `k2 x k1` (see `docs/conventions.md`).
///
/// # Errors
/// [`DenseMapError::BasisTooLarge`], [`DenseMapError::DescriptorShapeMismatch`],
/// [`DenseMapError::InvalidParameter`] (negative weights),
/// [`DenseMapError::SingularSystem`] if the descriptors carry no information.
///
/// Complexity: O((n1 k1 + n2 k2) d) for the projections; without orientation
/// O(k2 k1³); with it O(F d k²) for the operators plus O(d k1² k2² + (k1 k2)³).
///
/// References: Ovsjanikov, Ben-Chen, Solomon, Butscher, Guibas, "Functional
/// maps: a flexible representation of maps between shapes", SIGGRAPH 2012;
/// Ren, Poulenard, Wonka, Ovsjanikov, "Continuous and orientation-preserving
/// correspondences via functional maps", SIGGRAPH Asia 2018.
///
/// # Example
/// ```
/// use faer::Mat;
/// use shape_corr::{functional_map_from_descriptors, FunctionalMapParams, SpectralShape};
/// use shape_features::grid;
/// // A toy "spectrum" on a grid: the three linear functions 1, x, y (mass-orthonormal).
/// let mesh = grid(6, 6, 1.0, 1.0);
/// let n = mesh.n_vertices();
/// let mass = vec![1.0 / n as f64; n];
/// let mut phi = Mat::from_fn(n, 3, |v, j| if j == 0 { 1.0 } else { mesh.vertices()[v][j - 1] - 0.5 });
/// for j in 1..3 {
///     let norm = (0..n).map(|v| phi[(v, j)] * phi[(v, j)] / n as f64).sum::<f64>().sqrt();
///     for v in 0..n { phi[(v, j)] /= norm; }
/// }
/// let shape = SpectralShape::new(&mesh, &[0.0, 1.0, 1.0], phi.as_ref(), &mass)?;
/// // Descriptors that are the basis functions themselves give the identity map.
/// let params = FunctionalMapParams { k_source: 3, k_target: 3, orientation_weight: 0.0, ..Default::default() };
/// let weights = [1.0; 3];
/// let c = functional_map_from_descriptors(&shape, &shape, phi.as_ref(), phi.as_ref(), &weights, &params)?;
/// for i in 0..3 {
///     for j in 0..3 {
///         assert!((c[(i, j)] - f64::from(u8::from(i == j))).abs() < 1e-6);
///     }
/// }
/// # Ok::<(), shape_corr::DenseMapError>(())
/// ```
pub fn functional_map_from_descriptors(
    source: &SpectralShape<'_>,
    target: &SpectralShape<'_>,
    descriptors_source: MatRef<'_, f64>,
    descriptors_target: MatRef<'_, f64>,
    weights: &[f64],
    params: &FunctionalMapParams,
) -> Result<Mat<f64>, DenseMapError> {
    let (k1, k2) = (params.k_source, params.k_target);
    let phi1 = source.basis(k1, DenseShapeSide::Source)?;
    let phi2 = target.basis(k2, DenseShapeSide::Target)?;
    let d = weights.len();
    if descriptors_source.nrows() != source.n_vertices()
        || descriptors_target.nrows() != target.n_vertices()
        || descriptors_source.ncols() != d
        || descriptors_target.ncols() != d
    {
        return Err(DenseMapError::DescriptorShapeMismatch {
            source_rows: descriptors_source.nrows(),
            source_cols: descriptors_source.ncols(),
            target_rows: descriptors_target.nrows(),
            target_cols: descriptors_target.ncols(),
            weights: d,
        });
    }
    if let Some(w) = weights.iter().find(|w| !(w.is_finite() && **w >= 0.0)) {
        return Err(DenseMapError::InvalidParameter {
            name: "weights",
            problem: format!("contains {w}, expected finite values >= 0"),
        });
    }
    for (name, value) in [
        ("laplacian_weight", params.laplacian_weight),
        ("orientation_weight", params.orientation_weight),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(DenseMapError::InvalidParameter {
                name,
                problem: format!("is {value}, expected a finite value >= 0"),
            });
        }
    }

    let a = project(phi1, source.mass(), descriptors_source);
    let b = project(phi2, target.mass(), descriptors_target);
    let aw = Mat::from_fn(k1, d, |i, s| a[(i, s)] * weights[s]);
    let p = &aw * a.transpose(); // k1 x k1
    let r = &b * aw.transpose(); // k2 x k1
    let data_trace = k2 as f64 * (0..k1).map(|i| p[(i, i)]).sum::<f64>();
    if !(data_trace > 0.0 && data_trace.is_finite()) {
        return Err(DenseMapError::SingularSystem);
    }
    let (l1, l2) = (source.eigenvalues(), target.eigenvalues());
    let mut lap = Mat::from_fn(k2, k1, |i, j| (l1[j] - l2[i]).powi(2));
    let lap_trace: f64 = (0..k1)
        .flat_map(|j| (0..k2).map(move |i| (i, j)))
        .map(|(i, j)| lap[(i, j)])
        .sum();
    let lap_scale = if lap_trace > 0.0 {
        params.laplacian_weight * data_trace / lap_trace
    } else {
        0.0
    };
    let ridge = 1e-10 * data_trace / (k1 * k2) as f64;
    for j in 0..k1 {
        for i in 0..k2 {
            lap[(i, j)] = lap_scale * lap[(i, j)] + ridge;
        }
    }

    if params.orientation_weight == 0.0 {
        return solve_by_rows(&p, &r, &lap);
    }
    let o1 = orientation_operators(source, descriptors_source, k1);
    let o2 = orientation_operators(target, descriptors_target, k2);
    solve_full(
        &p,
        &r,
        &lap,
        &o1,
        &o2,
        weights,
        params.orientation_weight,
        data_trace,
    )
}

/// `Φᵀ M F`: `k x d`.
pub(crate) fn project(phi: MatRef<'_, f64>, mass: &[f64], f: MatRef<'_, f64>) -> Mat<f64> {
    let weighted = Mat::from_fn(phi.nrows(), phi.ncols(), |v, j| mass[v] * phi[(v, j)]);
    weighted.transpose() * f
}

/// Row `i` of `C` solves `(P + diag(lap[i, :])) cᵢᵀ = R[i, :]ᵀ`.
fn solve_by_rows(p: &Mat<f64>, r: &Mat<f64>, lap: &Mat<f64>) -> Result<Mat<f64>, DenseMapError> {
    let (k2, k1) = (r.nrows(), r.ncols());
    let mut c = Mat::<f64>::zeros(k2, k1);
    let mut h = p.clone();
    for i in 0..k2 {
        for j in 0..k1 {
            h[(j, j)] = p[(j, j)] + lap[(i, j)];
        }
        let llt = h
            .llt(Side::Lower)
            .map_err(|_| DenseMapError::SingularSystem)?;
        let rhs = Mat::from_fn(k1, 1, |j, _| r[(i, j)]);
        let row = llt.solve(&rhs);
        for j in 0..k1 {
            c[(i, j)] = row[(j, 0)];
        }
    }
    Ok(c)
}

/// The full normal equations in `vec(C)` (column-major, entry `(i, j)` at
/// `i + j k2`), using `vec(Y C X) = (Xᵀ ⊗ Y) vec(C)`.
#[allow(clippy::too_many_arguments)]
fn solve_full(
    p: &Mat<f64>,
    r: &Mat<f64>,
    lap: &Mat<f64>,
    o1: &[Mat<f64>],
    o2: &[Mat<f64>],
    weights: &[f64],
    orientation_weight: f64,
    data_trace: f64,
) -> Result<Mat<f64>, DenseMapError> {
    let (k2, k1) = (r.nrows(), r.ncols());
    let n = k1 * k2;
    // Orientation Hessian: Σ w [(X Xᵀ) ⊗ I + I ⊗ (Yᵀ Y) - X ⊗ Y - Xᵀ ⊗ Yᵀ].
    let mut xx = Mat::<f64>::zeros(k1, k1);
    let mut yy = Mat::<f64>::zeros(k2, k2);
    let mut cross = Mat::<f64>::zeros(n, n);
    let mut orientation_trace = 0.0;
    for ((x, y), &w) in o1.iter().zip(o2).zip(weights) {
        if w == 0.0 {
            continue;
        }
        xx += (x * x.transpose()) * w;
        yy += (y.transpose() * y) * w;
        let (tx, ty): (f64, f64) = (
            (0..k1).map(|i| x[(i, i)]).sum(),
            (0..k2).map(|i| y[(i, i)]).sum(),
        );
        orientation_trace +=
            w * (k2 as f64 * x.squared_norm_l2() + k1 as f64 * y.squared_norm_l2() - 2.0 * tx * ty);
        for jp in 0..k1 {
            for j in 0..k1 {
                let (xa, xb) = (x[(j, jp)], x[(jp, j)]);
                for ip in 0..k2 {
                    let col = ip + jp * k2;
                    for i in 0..k2 {
                        cross[(i + j * k2, col)] += w * (xa * y[(i, ip)] + xb * y[(ip, i)]);
                    }
                }
            }
        }
    }
    let scale = if orientation_trace > 0.0 {
        orientation_weight * data_trace / orientation_trace
    } else {
        0.0
    };
    let mut h = Mat::<f64>::zeros(n, n);
    for jp in 0..k1 {
        for j in 0..k1 {
            let block = p[(j, jp)] + scale * xx[(j, jp)];
            for ip in 0..k2 {
                let col = ip + jp * k2;
                for i in 0..k2 {
                    let mut v = -scale * cross[(i + j * k2, col)];
                    if i == ip {
                        v += block;
                    }
                    if j == jp {
                        v += scale * yy[(i, ip)];
                    }
                    h[(i + j * k2, col)] = v;
                }
            }
        }
    }
    for j in 0..k1 {
        for i in 0..k2 {
            h[(i + j * k2, i + j * k2)] += lap[(i, j)];
        }
    }
    let rhs = Mat::from_fn(n, 1, |idx, _| r[(idx % k2, idx / k2)]);
    let llt = h
        .llt(Side::Lower)
        .map_err(|_| DenseMapError::SingularSystem)?;
    let solution = llt.solve(&rhs);
    Ok(Mat::from_fn(k2, k1, |i, j| solution[(i + j * k2, 0)]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Σ w (C X Xᵀ - Y C Xᵀ - Yᵀ C X + Yᵀ Y C)`, the gradient of the
    /// orientation term in matrix form.
    fn orientation_gradient(c: &Mat<f64>, o1: &[Mat<f64>], o2: &[Mat<f64>], w: &[f64]) -> Mat<f64> {
        let mut g = Mat::<f64>::zeros(c.nrows(), c.ncols());
        for ((x, y), &w) in o1.iter().zip(o2).zip(w) {
            let residual = c * x - y * c;
            g += (&residual * x.transpose() - y.transpose() * &residual) * w;
        }
        g
    }

    #[test]
    fn full_solve_satisfies_the_matrix_normal_equations() {
        let (k1, k2) = (4, 3);
        let entry = |i: usize, j: usize, s: f64| ((i * 7 + j * 3) as f64 * s).sin();
        let a = Mat::from_fn(k1, 9, |i, j| entry(i, j, 0.37));
        let p = &a * a.transpose();
        let r = Mat::from_fn(k2, k1, |i, j| entry(i, j, 0.91));
        let lap = Mat::from_fn(k2, k1, |i, j| 0.1 * (i as f64 - j as f64).powi(2) + 1e-3);
        let o1: Vec<Mat<f64>> = (0..3)
            .map(|s| Mat::from_fn(k1, k1, |i, j| entry(i + s, j, 1.3) - entry(j, i + s, 1.3)))
            .collect();
        let o2: Vec<Mat<f64>> = (0..3)
            .map(|s| Mat::from_fn(k2, k2, |i, j| entry(i, j + s, 0.7) - entry(j + s, i, 0.7)))
            .collect();
        let weights = [1.0, 0.5, 2.0];
        let data_trace = k2 as f64 * (0..k1).map(|i| p[(i, i)]).sum::<f64>();
        let c = solve_full(&p, &r, &lap, &o1, &o2, &weights, 0.8, data_trace).unwrap();
        // The trace of the orientation Hessian, by applying it to unit matrices.
        let mut trace = 0.0;
        for i in 0..k2 {
            for j in 0..k1 {
                let unit = Mat::from_fn(k2, k1, |a, b| f64::from(u8::from(a == i && b == j)));
                trace += orientation_gradient(&unit, &o1, &o2, &weights)[(i, j)];
            }
        }
        let scale = 0.8 * data_trace / trace;
        let lap_c = Mat::from_fn(k2, k1, |i, j| lap[(i, j)] * c[(i, j)]);
        let residual = &c * &p - &r + lap_c + orientation_gradient(&c, &o1, &o2, &weights) * scale;
        assert!(
            residual.norm_l2() < 1e-10 * r.norm_l2(),
            "{}",
            residual.norm_l2()
        );
    }

    #[test]
    fn full_solve_without_operators_equals_the_row_solve() {
        let (k1, k2) = (5, 4);
        let a = Mat::from_fn(k1, 12, |i, j| ((i * 5 + j) as f64 * 0.77).cos());
        let p = &a * a.transpose();
        let r = Mat::from_fn(k2, k1, |i, j| ((i + 2 * j) as f64).sin());
        let lap = Mat::from_fn(k2, k1, |i, j| 0.05 * (i as f64 - j as f64).powi(2));
        let by_rows = solve_by_rows(&p, &r, &lap).unwrap();
        let full = solve_full(&p, &r, &lap, &[], &[], &[], 1.0, 1.0).unwrap();
        assert!((&by_rows - &full).norm_l2() < 1e-12 * by_rows.norm_l2());
    }
}
