//! The low end of the Laplace-Beltrami spectrum: the `k` smallest
//! generalised eigenpairs of `L phi = lambda M phi` (cotangent stiffness `L`,
//! lumped mass `M`), by shift-invert block Lanczos.

mod lanczos;
mod shift_invert;

use crate::error::SolverError;
use crate::laplacian::{cotan_laplacian, lumped_mass};
use crate::mesh::TriMesh;
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::sparse::{SparseColMat, SparseColMatRef, Triplet};
use faer::{Accum, Mat, MatMut, Side};
use lanczos::{KrylovSchurParams, block_krylov_schur};
use shift_invert::{ShiftInvert, scale_rows};

/// Settings of [`laplacian_spectrum`] and [`generalized_spectrum`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectrumParams {
    /// Number of eigenpairs wanted (the `k` smallest eigenvalues). Default 100.
    pub k: usize,
    /// Convergence tolerance on the relative residual of the shift-inverted
    /// operator: a Ritz pair `(theta, y)` is converged when
    /// `||A y - theta y|| <= tolerance * theta`, where `A = D (L - sigma
    /// M)^{-1} D`. The eigenvalue error is then of order `tolerance^2`
    /// relative; the residual in the original problem,
    /// `||L phi - lambda M phi||_{M^-1} / (lambda - sigma)` (reported in
    /// [`SpectrumInfo::residual`]), can be larger by up to the ratio of the
    /// largest to the wanted eigenvalues, since the residual direction is
    /// high-frequency. Default `1e-12` (the tests measure original-problem
    /// residuals below 1e-10 with it).
    pub tolerance: f64,
    /// Maximum number of thick restarts. Default 100.
    pub max_restarts: usize,
    /// Block size of the Lanczos iteration: eigenvalues of multiplicity up to
    /// the block size are found reliably (the icosahedral symmetry of an
    /// icosphere gives multiplicities up to 5, a torus of revolution 2). In
    /// exact arithmetic a block Krylov space holds at most `block_size`
    /// independent vectors of one eigenspace, so copies beyond that may be
    /// missed. Default 12.
    pub block_size: usize,
    /// Maximum dimension of the Krylov basis; `None` chooses
    /// `2 k + 4 block_size`. Larger means fewer restarts and more memory
    /// (`n_vertices x subspace` doubles).
    pub subspace: Option<usize>,
    /// Dimensionless shift: the solver factorises `L - sigma M` with
    /// `sigma = -shift / area`, where `area` is the sum of the masses. Must be
    /// positive so that the shifted matrix is positive definite. Default 1.
    pub shift: f64,
    /// Seed of the random start block (results are deterministic for a given
    /// seed and thread count). Default 0.
    pub seed: u64,
}

impl Default for SpectrumParams {
    fn default() -> Self {
        Self {
            k: 100,
            tolerance: 1e-12,
            max_restarts: 100,
            block_size: 12,
            subspace: None,
            shift: 1.0,
            seed: 0,
        }
    }
}

/// How the solve went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectrumInfo {
    /// Number of block applications of the shift-inverted operator (each is
    /// one multi-right-hand-side sparse Cholesky solve); 0 when the problem
    /// was small enough to be solved densely.
    pub iterations: usize,
    /// Number of thick restarts of the Lanczos iteration.
    pub restarts: usize,
    /// Largest relative residual `||L phi - lambda M phi||_{M^-1} / (lambda -
    /// sigma)` of the returned pairs, computed explicitly from the matrices
    /// (`||phi||_M = 1`).
    pub residual: f64,
    /// Whether all `k` pairs met [`SpectrumParams::tolerance`]. If `false` the
    /// pairs are the best approximations found within `max_restarts`.
    pub converged: bool,
    /// The shift `sigma` (negative) that was used.
    pub shift: f64,
}

/// The `k` smallest eigenpairs of the Laplace-Beltrami operator `L phi =
/// lambda M phi`, with the lumped mass they are orthonormal for.
#[derive(Debug, Clone)]
pub struct Spectrum {
    /// Eigenvalues, ascending (`k` values; the first is 0 up to rounding,
    /// once per connected component).
    pub eigenvalues: Vec<f64>,
    /// Eigenvectors, `n_vertices x k`, column `i` belongs to `eigenvalues[i]`;
    /// the columns are M-orthonormal (`Phi^T M Phi = I`). Signs are fixed
    /// deterministically: the entry of largest magnitude of each column is
    /// positive, where magnitudes within a relative 1e-6 of the largest count
    /// as ties and the lowest vertex index wins (symmetric shapes have many
    /// such ties). Within a repeated eigenvalue the basis is one of many valid
    /// ones and depends on the seed.
    pub eigenvectors: Mat<f64>,
    /// Lumped mass (diagonal of `M`), length `n_vertices`.
    pub mass: Vec<f64>,
    /// Convergence information.
    pub info: SpectrumInfo,
}

impl Spectrum {
    /// Number of eigenpairs.
    pub fn len(&self) -> usize {
        self.eigenvalues.len()
    }

    /// Whether there are no eigenpairs (never the case for a solver result).
    pub fn is_empty(&self) -> bool {
        self.eigenvalues.is_empty()
    }

    /// Number of vertices (rows of the eigenvectors).
    pub fn n_vertices(&self) -> usize {
        self.eigenvectors.nrows()
    }
}

/// The `k` smallest eigenpairs of the cotangent Laplace-Beltrami operator of
/// a mesh: [`cotan_laplacian`] and [`lumped_mass`] followed by
/// [`generalized_spectrum`].
///
/// # Arguments
/// - `mesh`: a triangle mesh whose vertices all belong to a face of positive area.
/// - `params`: see [`SpectrumParams`]; `params.k <= n_vertices`.
///
/// # Returns
/// A [`Spectrum`] with `k` eigenvalues (ascending) and `n_vertices x k`
/// M-orthonormal eigenvectors.
///
/// # Errors
/// As [`generalized_spectrum`]; [`SolverError::NonPositiveMass`] for an
/// unreferenced vertex.
///
/// # Complexity
/// One sparse Cholesky factorisation, then per block step a solve with
/// `block_size` right-hand sides and O(n m b) for reorthogonalisation, where m
/// is the basis size; each restart costs O(n m^2 + m^3). On a 12,500-vertex
/// mesh, k = 100 takes about one second on two cores (see `docs/benchmarks.md`).
///
/// # References
/// - B. Lévy, *Laplace-Beltrami eigenfunctions towards an algorithm that
///   "understands" geometry*, SMI 2006 (the shift-invert recipe).
/// - B. Vallet and B. Lévy, *Spectral geometry processing with manifold
///   harmonics*, Computer Graphics Forum 27(2), 2008.
///
/// # Example
/// ```
/// use shape_features::{icosphere, laplacian_spectrum, SpectrumParams};
/// let sphere = icosphere(3);
/// let params = SpectrumParams { k: 9, ..SpectrumParams::default() };
/// let spectrum = laplacian_spectrum(&sphere, &params)?;
/// assert!(spectrum.info.converged);
/// assert!(spectrum.eigenvalues[0].abs() < 1e-8);
/// // l = 1: three eigenvalues near 2, l = 2: five near 6
/// assert!(spectrum.eigenvalues[1..4].iter().all(|&l| (l - 2.0).abs() < 0.02));
/// assert!(spectrum.eigenvalues[4..9].iter().all(|&l| (l - 6.0).abs() < 0.1));
/// # Ok::<(), shape_features::SolverError>(())
/// ```
pub fn laplacian_spectrum(
    mesh: &TriMesh,
    params: &SpectrumParams,
) -> Result<Spectrum, SolverError> {
    let mass = lumped_mass(mesh);
    // The stiffness matrix is assembled once for the factorisation and once
    // more for the residual check rather than kept through the Lanczos
    // iteration: at a million faces it is about 60 MB of the peak memory,
    // and assembling it takes well under 1% of the solve.
    let prepared = prepare(cotan_laplacian(mesh).as_ref(), &mass, params)?;
    let solution = iterate(prepared, &mass, params)?;
    Ok(solution.into_spectrum(cotan_laplacian(mesh).as_ref(), mass))
}

/// The `k` smallest eigenpairs of `L phi = lambda M phi` for a symmetric
/// positive semidefinite sparse `L` and a positive diagonal `M`.
///
/// With `D = M^{1/2}` and the shift `sigma = -params.shift / sum(mass)`, the
/// solver factorises `L - sigma M` once (sparse Cholesky) and runs block
/// thick-restart Lanczos with full reorthogonalisation on the symmetric
/// operator `y -> D (L - sigma M)^{-1} D y`, whose largest eigenvalues
/// `theta` give `lambda = sigma + 1 / theta` and `phi = D^{-1} y`. Problems
/// too small for a Krylov basis (`n <= subspace + block_size`) are solved
/// densely with `M^{-1/2} L M^{-1/2}`.
///
/// # Arguments
/// - `stiffness`: `n x n` symmetric matrix with both triangles stored (only
///   the lower triangle is read by the factorisation).
/// - `mass`: the `n` diagonal entries of `M`, all positive.
/// - `params`: see [`SpectrumParams`].
///
/// # Returns
/// A [`Spectrum`] with `k` eigenvalues ascending, `n x k` M-orthonormal
/// eigenvectors and a copy of `mass`. Not converging within
/// `params.max_restarts` is reported in `info.converged`, not as an error.
///
/// # Errors
/// - [`SolverError::InvalidArgument`] if `stiffness` is not square, its size
///   differs from `mass.len()`, or a parameter is out of range (`block_size
///   == 0`, `shift <= 0`, `tolerance` not positive, subspace too small), or
///   `n` exceeds `u32::MAX` (the factorisation uses 32-bit indices).
/// - [`SolverError::InvalidEigenpairCount`] if `k == 0` or `k > n`.
/// - [`SolverError::NonPositiveMass`] if a mass is not positive and finite.
/// - [`SolverError::Factorization`] if `L - sigma M` is not numerically
///   positive definite (for example `L` has a negative eigenvalue).
///
/// # Complexity
/// As [`laplacian_spectrum`]; memory `n x (subspace + block_size)` doubles
/// plus the Cholesky factor.
///
/// # Example
/// ```
/// use shape_features::{cotan_laplacian, generalized_spectrum, lumped_mass, torus, SpectrumParams};
/// let ring = torus(2.0, 0.5, 40, 16);
/// let (l, m) = (cotan_laplacian(&ring), lumped_mass(&ring));
/// let params = SpectrumParams { k: 5, ..SpectrumParams::default() };
/// let spectrum = generalized_spectrum(l.as_ref(), &m, &params)?;
/// // rotations about the axis pair up eigenfunctions: lambda_1 = lambda_2
/// let [_, a, b, ..] = spectrum.eigenvalues[..] else { unreachable!() };
/// assert!((a - b).abs() < 1e-8 * a);
/// # Ok::<(), shape_features::SolverError>(())
/// ```
pub fn generalized_spectrum(
    stiffness: SparseColMatRef<'_, usize, f64>,
    mass: &[f64],
    params: &SpectrumParams,
) -> Result<Spectrum, SolverError> {
    let prepared = prepare(stiffness, mass, params)?;
    let solution = iterate(prepared, mass, params)?;
    Ok(solution.into_spectrum(stiffness, mass.to_vec()))
}

/// A problem once its stiffness matrix has been read: small problems are
/// already solved, larger ones have their shift-inverted operator.
enum Prepared {
    /// Eigenpairs of a problem too small for a Krylov basis.
    Dense {
        sigma: f64,
        eigenvalues: Vec<f64>,
        eigenvectors: Mat<f64>,
    },
    /// The factorised operator `D (L - sigma M)^{-1} D`.
    Lanczos {
        sigma: f64,
        operator: Box<ShiftInvert>,
    },
}

/// Eigenpairs before the sign fix and the residual check.
struct Solution {
    eigenvalues: Vec<f64>,
    eigenvectors: Mat<f64>,
    iterations: usize,
    restarts: usize,
    converged: bool,
    sigma: f64,
}

/// Validates the problem, then solves it densely if it is small and
/// factorises `L - sigma M` otherwise.
fn prepare(
    stiffness: SparseColMatRef<'_, usize, f64>,
    mass: &[f64],
    params: &SpectrumParams,
) -> Result<Prepared, SolverError> {
    validate(stiffness, mass, params)?;
    let n = mass.len();
    let area: f64 = mass.iter().sum();
    let sigma = -params.shift / area;
    let d: Vec<f64> = mass.iter().map(|x| x.sqrt()).collect();
    if n <= subspace(params) + params.block_size {
        let (eigenvalues, eigenvectors) = dense_spectrum(stiffness, &d, params.k)?;
        return Ok(Prepared::Dense {
            sigma,
            eigenvalues,
            eigenvectors,
        });
    }
    // The shifted matrix is only needed by the factorisation: dropped at the
    // end of this statement, before the Krylov basis is allocated.
    let operator = ShiftInvert::new(shifted_matrix(stiffness, mass, sigma)?.as_ref(), d)?;
    Ok(Prepared::Lanczos {
        sigma,
        operator: Box::new(operator),
    })
}

/// Maximum dimension of the Krylov basis.
fn subspace(params: &SpectrumParams) -> usize {
    params
        .subspace
        .unwrap_or(2 * params.k + 4 * params.block_size)
}

/// Runs the Lanczos iteration on a prepared operator.
fn iterate(
    prepared: Prepared,
    mass: &[f64],
    params: &SpectrumParams,
) -> Result<Solution, SolverError> {
    let (sigma, operator) = match prepared {
        Prepared::Dense {
            sigma,
            eigenvalues,
            eigenvectors,
        } => {
            return Ok(Solution {
                eigenvalues,
                eigenvectors,
                iterations: 0,
                restarts: 0,
                converged: true,
                sigma,
            });
        }
        Prepared::Lanczos { sigma, operator } => (sigma, operator),
    };
    let mut apply = |x: MatMut<'_, f64>| operator.apply(x);
    let krylov = KrylovSchurParams {
        nev: params.k,
        block: params.block_size,
        max_dim: subspace(params),
        tolerance: params.tolerance,
        max_restarts: params.max_restarts,
        seed: params.seed,
    };
    let result = block_krylov_schur(mass.len(), &mut apply, &krylov)
        .map_err(|e| SolverError::Factorization(format!("projected eigenproblem: {e}")))?;
    let mut eigenvectors = result.vectors;
    let inv_d: Vec<f64> = mass.iter().map(|x| 1.0 / x.sqrt()).collect();
    scale_rows(eigenvectors.as_mut(), &inv_d);
    Ok(Solution {
        eigenvalues: result.values.iter().map(|&t| sigma + 1.0 / t).collect(),
        eigenvectors,
        iterations: result.iterations,
        restarts: result.restarts,
        converged: result.converged,
        sigma,
    })
}

impl Solution {
    /// Fixes the signs and measures the residuals against `stiffness`.
    fn into_spectrum(
        mut self,
        stiffness: SparseColMatRef<'_, usize, f64>,
        mass: Vec<f64>,
    ) -> Spectrum {
        fix_signs(self.eigenvectors.as_mut());
        let residual = max_relative_residual(
            stiffness,
            &mass,
            &self.eigenvalues,
            &self.eigenvectors,
            self.sigma,
        );
        Spectrum {
            eigenvalues: self.eigenvalues,
            eigenvectors: self.eigenvectors,
            mass,
            info: SpectrumInfo {
                iterations: self.iterations,
                restarts: self.restarts,
                residual,
                converged: self.converged,
                shift: self.sigma,
            },
        }
    }
}

fn validate(
    stiffness: SparseColMatRef<'_, usize, f64>,
    mass: &[f64],
    params: &SpectrumParams,
) -> Result<(), SolverError> {
    let n = mass.len();
    if stiffness.nrows() != stiffness.ncols() || stiffness.nrows() != n {
        return Err(SolverError::InvalidArgument(format!(
            "stiffness is {} x {} but there are {n} masses",
            stiffness.nrows(),
            stiffness.ncols()
        )));
    }
    if params.k == 0 || params.k > n {
        return Err(SolverError::InvalidEigenpairCount {
            requested: params.k,
            dimension: n,
        });
    }
    if let Some((vertex, &m)) = mass
        .iter()
        .enumerate()
        .find(|(_, m)| !(m.is_finite() && **m > 0.0))
    {
        return Err(SolverError::NonPositiveMass { vertex, mass: m });
    }
    if params.block_size == 0 {
        return Err(SolverError::InvalidArgument(
            "block_size must be positive".into(),
        ));
    }
    if !(params.shift > 0.0 && params.shift.is_finite()) {
        return Err(SolverError::InvalidArgument(format!(
            "shift must be positive and finite, got {}",
            params.shift
        )));
    }
    if params.tolerance.is_nan() || params.tolerance <= 0.0 {
        return Err(SolverError::InvalidArgument(format!(
            "tolerance must be positive, got {}",
            params.tolerance
        )));
    }
    if let Some(m) = params.subspace
        && m < params.k + params.block_size
    {
        return Err(SolverError::InvalidArgument(format!(
            "subspace {m} is smaller than k + block_size = {}",
            params.k + params.block_size
        )));
    }
    Ok(())
}

/// The lower triangle of `L - sigma M` (all the factorisation reads) as a
/// new sparse matrix with 32-bit indices, which make the factor's symbolic
/// structure half as large.
fn shifted_matrix(
    stiffness: SparseColMatRef<'_, usize, f64>,
    mass: &[f64],
    sigma: f64,
) -> Result<SparseColMat<u32, f64>, SolverError> {
    let n = mass.len();
    if u32::try_from(n).is_err() {
        return Err(SolverError::InvalidArgument(format!(
            "{n} vertices are more than 32-bit indices can address"
        )));
    }
    let mut triplets = Vec::with_capacity(stiffness.compute_nnz() / 2 + 2 * n);
    for j in 0..n {
        for (&i, &value) in stiffness
            .row_idx_of_col_raw(j)
            .iter()
            .zip(stiffness.val_of_col(j))
        {
            if i >= j {
                triplets.push(Triplet::new(i as u32, j as u32, value));
            }
        }
        triplets.push(Triplet::new(j as u32, j as u32, -sigma * mass[j]));
    }
    SparseColMat::try_new_from_triplets(n, n, &triplets)
        .map_err(|e| SolverError::Factorization(format!("{e:?}")))
}

/// Dense solve for small problems: eigenpairs of `D^{-1} L D^{-1}`.
fn dense_spectrum(
    stiffness: SparseColMatRef<'_, usize, f64>,
    d: &[f64],
    k: usize,
) -> Result<(Vec<f64>, Mat<f64>), SolverError> {
    let n = d.len();
    let mut a = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        for (&i, &value) in stiffness
            .row_idx_of_col_raw(j)
            .iter()
            .zip(stiffness.val_of_col(j))
        {
            a[(i, j)] += value / (d[i] * d[j]);
        }
    }
    let eigen = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| SolverError::Factorization(format!("dense eigensolver: {e:?}")))?;
    let s = eigen.S().column_vector();
    let values = (0..k).map(|i| s[i]).collect();
    let vectors = Mat::<f64>::from_fn(n, k, |i, c| eigen.U()[(i, c)] / d[i]);
    Ok((values, vectors))
}

/// Makes the first entry (lowest index) whose magnitude is within a relative
/// [`SIGN_TIE_TOLERANCE`] of the column's largest magnitude positive. The
/// tolerance makes the choice robust on symmetric shapes, where several
/// entries have the same magnitude up to rounding.
fn fix_signs(mut x: MatMut<'_, f64>) {
    for c in 0..x.ncols() {
        let mut col = x.as_mut().col_mut(c);
        let largest = (0..col.nrows()).fold(0.0_f64, |m, i| m.max(col[i].abs()));
        let threshold = largest * (1.0 - SIGN_TIE_TOLERANCE);
        if let Some(first) = (0..col.nrows()).find(|&i| col[i].abs() >= threshold)
            && col[first] < 0.0
        {
            col *= -1.0;
        }
    }
}

/// Entries whose magnitudes differ by less than this fraction count as equal
/// when fixing eigenvector signs.
const SIGN_TIE_TOLERANCE: f64 = 1e-6;

/// `max_i ||L x_i - lambda_i M x_i||_{M^-1} / (lambda_i - sigma)`.
fn max_relative_residual(
    stiffness: SparseColMatRef<'_, usize, f64>,
    mass: &[f64],
    eigenvalues: &[f64],
    eigenvectors: &Mat<f64>,
    sigma: f64,
) -> f64 {
    let (n, k) = (eigenvectors.nrows(), eigenvectors.ncols());
    let mut lx = Mat::<f64>::zeros(n, k);
    sparse_dense_matmul(
        lx.as_mut(),
        Accum::Replace,
        stiffness,
        eigenvectors.as_ref(),
        1.0,
        faer::get_global_parallelism(),
    );
    (0..k)
        .map(|c| {
            let lambda = eigenvalues[c];
            let squared: f64 = (0..n)
                .map(|i| {
                    let r = lx[(i, c)] - lambda * mass[i] * eigenvectors[(i, c)];
                    r * r / mass[i]
                })
                .sum();
            squared.sqrt() / (lambda - sigma)
        })
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{grid, icosphere, torus};

    fn small(k: usize) -> SpectrumParams {
        SpectrumParams {
            k,
            ..SpectrumParams::default()
        }
    }

    #[test]
    fn lanczos_agrees_with_the_dense_path() {
        let mesh = torus(2.0, 0.7, 24, 12);
        let l = cotan_laplacian(&mesh);
        let mass = lumped_mass(&mesh);
        let lanczos = generalized_spectrum(l.as_ref(), &mass, &small(30)).unwrap();
        assert!(lanczos.info.iterations > 0);
        let d: Vec<f64> = mass.iter().map(|x| x.sqrt()).collect();
        let (dense, _) = dense_spectrum(l.as_ref(), &d, 30).unwrap();
        let scale = dense[29];
        for (a, b) in lanczos.eigenvalues.iter().zip(&dense) {
            assert!((a - b).abs() <= 1e-10 * scale, "{a} vs {b}");
        }
        assert!(lanczos.info.converged);
        assert!(lanczos.info.residual < 1e-8, "{}", lanczos.info.residual);
    }

    #[test]
    fn rejects_bad_arguments() {
        let mesh = icosphere(1);
        let l = cotan_laplacian(&mesh);
        let mass = lumped_mass(&mesh);
        assert!(matches!(
            generalized_spectrum(l.as_ref(), &mass, &small(0)),
            Err(SolverError::InvalidEigenpairCount { requested: 0, .. })
        ));
        assert!(matches!(
            generalized_spectrum(l.as_ref(), &mass, &small(43)),
            Err(SolverError::InvalidEigenpairCount {
                requested: 43,
                dimension: 42
            })
        ));
        let mut bad = mass.clone();
        bad[7] = 0.0;
        assert!(matches!(
            generalized_spectrum(l.as_ref(), &bad, &small(5)),
            Err(SolverError::NonPositiveMass { vertex: 7, .. })
        ));
        assert!(matches!(
            generalized_spectrum(l.as_ref(), &mass[1..], &small(5)),
            Err(SolverError::InvalidArgument(_))
        ));
        let params = SpectrumParams {
            shift: -1.0,
            ..small(5)
        };
        assert!(generalized_spectrum(l.as_ref(), &mass, &params).is_err());
        // all 42 eigenpairs of a 42-vertex mesh via the dense path
        let all = generalized_spectrum(l.as_ref(), &mass, &small(42)).unwrap();
        assert_eq!(all.len(), 42);
    }

    #[test]
    fn signs_are_deterministic() {
        let mesh = grid(20, 13, 2.0, 1.3);
        let a = laplacian_spectrum(&mesh, &small(6)).unwrap();
        let b = laplacian_spectrum(
            &mesh,
            &SpectrumParams {
                seed: 99,
                ..small(6)
            },
        )
        .unwrap();
        // simple eigenvalues on a 2 x 1.3 rectangle: same vectors whatever the seed
        for c in 0..6 {
            let diff: f64 = (0..mesh.n_vertices())
                .map(|i| (a.eigenvectors[(i, c)] - b.eigenvectors[(i, c)]).abs())
                .fold(0.0, f64::max);
            assert!(diff < 1e-6, "column {c}: {diff}");
        }
    }
}
