//! Block thick-restart Lanczos (symmetric block Krylov-Schur) with full
//! reorthogonalisation, for the largest eigenvalues of a symmetric positive
//! definite operator given as a block map `X -> A X`.
//!
//! The basis `V` (orthonormal columns) and the projected matrix `H = V^T A V`
//! satisfy the Krylov decomposition `A V_j = V_j H_j + V_pending E`, where the
//! pending block `V_pending` (b columns, orthonormal to `V_j`) couples to the
//! basis through the `b x j` rows `E = H[j..j+b, 0..j]`. An expansion step
//! applies `A` to the pending block, orthogonalises the result against the
//! whole basis with two passes of block classical Gram-Schmidt (matrix
//! products), and orthonormalises it within the block (modified Gram-Schmidt;
//! rank-deficient columns are replaced by random directions, which also lets
//! the iteration leave an invariant subspace). When the basis is full the
//! Ritz pairs of `H` are computed; a pair `(theta, V s)` has residual
//! `||E s||`. If the wanted pairs are not all converged, the best `p` Ritz
//! vectors are kept (thick restart: `H` becomes diagonal plus the coupling
//! rows `E S`) and the expansion continues from the same pending block.
//!
//! Blocks make the iteration find every copy of an eigenvalue of multiplicity
//! up to the block size (single-vector Lanczos sees only one copy in exact
//! arithmetic), and turn the operator applications into multi-right-hand-side
//! solves and the reorthogonalisation into matrix products.
//!
//! References: K. Wu and H. Simon, *Thick-restart Lanczos method for large
//! symmetric eigenvalue problems*, SIAM J. Matrix Anal. Appl. 22(2), 2000;
//! G. W. Stewart, *A Krylov-Schur algorithm for large eigenproblems*, SIAM J.
//! Matrix Anal. Appl. 23(3), 2001; Y. Zhou and Y. Saad, *Block Krylov-Schur
//! method for large symmetric eigenvalue problems*, Numer. Algorithms 47, 2008.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par, Side};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

/// Settings of [`block_krylov_schur`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct KrylovSchurParams {
    /// Number of wanted (largest) eigenpairs.
    pub nev: usize,
    /// Block size b.
    pub block: usize,
    /// Maximum basis size m (`nev + b <= m`, `m + b <= n`).
    pub max_dim: usize,
    /// Relative residual tolerance: converged if `||A y - theta y|| <= tol * theta`.
    pub tolerance: f64,
    /// Maximum number of restarts.
    pub max_restarts: usize,
    /// Seed of the random start block.
    pub seed: u64,
}

/// Result of [`block_krylov_schur`]: the `nev` largest Ritz pairs, descending.
pub(crate) struct KrylovSchurResult {
    /// Ritz values, descending.
    pub values: Vec<f64>,
    /// Ritz vectors, `n x nev`, orthonormal columns.
    pub vectors: Mat<f64>,
    /// Number of block operator applications.
    pub iterations: usize,
    /// Number of restarts.
    pub restarts: usize,
    /// Whether all `nev` pairs met the tolerance.
    pub converged: bool,
}

/// Errors of the small dense eigensolver are reported as a string.
pub(crate) type DenseEigenError = String;

/// Computes the `nev` largest eigenpairs of the symmetric operator applied in
/// place by `apply` to `n x b` blocks.
pub(crate) fn block_krylov_schur(
    n: usize,
    apply: &mut dyn FnMut(MatMut<'_, f64>),
    params: &KrylovSchurParams,
) -> Result<KrylovSchurResult, DenseEigenError> {
    let KrylovSchurParams {
        nev,
        block: b,
        max_dim: m,
        tolerance,
        max_restarts,
        seed,
    } = *params;
    assert!(
        b >= 1 && nev >= 1 && nev + b <= m && m + b <= n,
        "bad Krylov-Schur sizes"
    );
    // The reorthogonalisation products are thin (n x j times j x b) and
    // memory-bound; faer's parallel kernels gained nothing on two cores and
    // lost up to 5x when other processes competed for them, so they run
    // sequentially. The restart product (n x m times m x p) uses the global
    // parallelism setting.
    let par = Par::Seq;
    let restart_par = faer::get_global_parallelism();
    let mut rng = Pcg64::seed_from_u64(seed);

    // The basis lives in a plain column-major vector (stride n) rather than
    // a `Mat`, so that once the Ritz vectors have been formed in place in its
    // first `nev` columns the rest can be released (`Vec::shrink_to_fit`)
    // before they are copied out. Restarts work in place too: no other
    // n-row array wider than one block is ever alive beside the basis.
    let mut storage = vec![0.0_f64; n * (m + b)];
    let mut v = MatMut::from_column_major_slice_mut(&mut storage, n, m + b);
    let mut h = Mat::<f64>::zeros(m + b, m + b);
    {
        // random start block, drawn column by column
        let (empty, mut start) = v.as_mut().split_at_col_mut(0);
        for c in 0..b {
            for i in 0..n {
                start[(i, c)] = rng.random::<f64>() - 0.5;
            }
        }
        orthonormalize_block(empty.as_ref(), start.subcols_mut(0, b), &mut rng, par);
    }

    let mut j = 0; // number of basis vectors whose images are in H
    let mut iterations = 0;
    let mut restarts = 0;
    loop {
        while j + b <= m {
            // The new block is built in its final place, columns j + b..j + 2b
            // (the basis has m + b columns), from a copy of the pending block.
            let (basis, rest) = v.as_mut().split_at_col_mut(j + b);
            let basis = basis.as_ref();
            let mut w = rest.subcols_mut(0, b);
            w.copy_from(basis.subcols(j, b));
            apply(w.as_mut());
            iterations += 1;
            let mut c = Mat::<f64>::zeros(j + b, b);
            for _pass in 0..2 {
                // The projection as (W^T V)^T: with the thin block as the
                // left factor faer's GEMM packs less (1.6 ms against 2-4 ms for
                // V^T W at n = 12,500, j = 248, b = 12, measured).
                let mut c_pass_t = Mat::<f64>::zeros(b, j + b);
                matmul(
                    c_pass_t.as_mut(),
                    Accum::Replace,
                    w.as_ref().transpose(),
                    basis,
                    1.0,
                    par,
                );
                let c_pass = c_pass_t.transpose();
                matmul(w.as_mut(), Accum::Add, basis, c_pass, -1.0, par);
                c += c_pass;
            }
            for r in 0..b {
                for s in 0..b {
                    h[(j + r, j + s)] = 0.5 * (c[(j + r, s)] + c[(j + s, r)]);
                }
            }
            let r = orthonormalize_block(basis, w.as_mut(), &mut rng, par);
            for row in 0..b {
                for col in 0..b {
                    h[(j + b + row, j + col)] = r[(row, col)];
                    h[(j + col, j + b + row)] = r[(row, col)];
                }
            }
            j += b;
        }

        // Rayleigh-Ritz on the projected matrix.
        let eigen = h
            .as_ref()
            .submatrix(0, 0, j, j)
            .self_adjoint_eigen(Side::Lower)
            .map_err(|e| format!("{e:?}"))?;
        let s = eigen.U();
        let theta = eigen.S().column_vector();
        // coupling of each Ritz vector to the pending block
        let coupling = h.as_ref().submatrix(j, 0, b, j) * s;
        let residual = |i: usize| coupling.col(i).norm_l2();
        // wanted pairs: the nev largest, ascending order puts them last
        let wanted = (j - nev..j).rev();
        let n_converged = wanted
            .clone()
            .take_while(|&i| residual(i) <= tolerance * theta[i].abs())
            .count();
        let converged = n_converged == nev;
        if converged || restarts >= max_restarts {
            let selection = Mat::<f64>::from_fn(j, nev, |r, c| s[(r, j - 1 - c)]);
            multiply_in_place(v.subcols_mut(0, j), selection.as_ref(), restart_par);
            storage.truncate(n * nev);
            storage.shrink_to_fit();
            let vectors = MatRef::from_column_major_slice(&storage, n, nev).to_owned();
            return Ok(KrylovSchurResult {
                values: wanted.map(|i| theta[i]).collect(),
                vectors,
                iterations,
                restarts,
                converged,
            });
        }

        // Thick restart: keep the p best Ritz vectors (ARPACK's rule for the
        // number kept: the wanted ones plus some of the converged ones).
        let p = (nev + n_converged.min((m - nev) / 2)).min(m - b);
        // p <= m - b < j, so the kept vectors overwrite columns the product
        // reads only row by row, and the pending block moves left.
        let selection = Mat::<f64>::from_fn(j, p, |r, c| s[(r, j - 1 - c)]);
        multiply_in_place(
            v.as_mut().subcols_mut(0, j),
            selection.as_ref(),
            restart_par,
        );
        for c in 0..b {
            let (kept, pending) = v.as_mut().split_at_col_mut(j + c);
            kept.col_mut(p + c).copy_from(pending.col(0));
        }
        let kept_coupling = Mat::<f64>::from_fn(b, p, |r, c| coupling[(r, j - 1 - c)]);
        let kept_theta: Vec<f64> = (0..p).map(|c| theta[j - 1 - c]).collect();
        h.fill(0.0);
        for (c, &t) in kept_theta.iter().enumerate() {
            h[(c, c)] = t;
            for r in 0..b {
                h[(p + r, c)] = kept_coupling[(r, c)];
                h[(c, p + r)] = kept_coupling[(r, c)];
            }
        }
        j = p;
        restarts += 1;
    }
}

/// Rows per block in [`multiply_in_place`]: a 2048 x p temporary (p <= 248
/// columns, at most 4 MB).
const ROW_BLOCK: usize = 2048;

/// Replaces the first `y.ncols()` columns of `x` (n x j) by `x y` (`y` is
/// j x p, p <= j), one block of rows at a time: row i of the product depends
/// only on row i of `x`, so a block-sized temporary replaces an n x p one.
fn multiply_in_place(mut x: MatMut<'_, f64>, y: MatRef<'_, f64>, par: Par) {
    let (n, p) = (x.nrows(), y.ncols());
    assert!(y.nrows() == x.ncols() && p <= x.ncols());
    let mut block = Mat::<f64>::zeros(ROW_BLOCK.min(n), p);
    let mut start = 0;
    while start < n {
        let rows = ROW_BLOCK.min(n - start);
        let x_rows = x.as_mut().subrows_mut(start, rows);
        let mut product = block.as_mut().subrows_mut(0, rows);
        matmul(
            product.as_mut(),
            Accum::Replace,
            x_rows.as_ref(),
            y,
            1.0,
            par,
        );
        x_rows.subcols_mut(0, p).copy_from(product.as_ref());
        start += rows;
    }
}

/// Orthonormalises the columns of `w` against each other (modified
/// Gram-Schmidt, twice); `w` is assumed already orthogonal to `basis`.
/// Returns the `b x b` upper triangular `R` with `w_old = w_new R`. A column
/// that is numerically dependent on the previous ones (and the basis) gets
/// `R[c, c] = 0` and is replaced by a random unit vector orthogonal to
/// everything before it.
fn orthonormalize_block(
    basis: MatRef<'_, f64>,
    mut w: MatMut<'_, f64>,
    rng: &mut Pcg64,
    par: Par,
) -> Mat<f64> {
    let b = w.ncols();
    let n = w.nrows();
    let mut r = Mat::<f64>::zeros(b, b);
    for c in 0..b {
        let original = w.as_ref().col(c).norm_l2();
        for _pass in 0..2 {
            for q in 0..c {
                let coef = w.as_ref().col(q).transpose() * w.as_ref().col(c);
                r[(q, c)] += coef;
                let (left, mut right) = w.as_mut().split_at_col_mut(c);
                let qcol = left.as_ref().col(q);
                let mut target = right.as_mut().col_mut(0);
                target -= coef * qcol;
            }
        }
        let norm = w.as_ref().col(c).norm_l2();
        if norm > 1e-12 * original && norm > 0.0 {
            r[(c, c)] = norm;
            let mut col = w.as_mut().col_mut(c);
            col *= 1.0 / norm;
            continue;
        }
        // Dependent column: replace by a random direction orthogonal to the
        // basis and the previous columns of the block.
        let mut fresh = Mat::<f64>::from_fn(n, 1, |_, _| rng.random::<f64>() - 0.5);
        for _pass in 0..2 {
            if basis.ncols() > 0 {
                let coef = basis.transpose() * fresh.as_ref();
                matmul(fresh.as_mut(), Accum::Add, basis, coef.as_ref(), -1.0, par);
            }
            for q in 0..c {
                let coef = w.as_ref().col(q).transpose() * fresh.as_ref().col(0);
                let mut target = fresh.as_mut().col_mut(0);
                target -= coef * w.as_ref().col(q);
            }
        }
        let norm = fresh.as_ref().col(0).norm_l2();
        let mut col = w.as_mut().col_mut(c);
        col.copy_from(fresh.as_ref().col(0));
        col *= 1.0 / norm;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Diagonal operator with a known spectrum, including repeated values.
    #[test]
    fn finds_repeated_eigenvalues_of_a_diagonal_operator() {
        let n = 400;
        // eigenvalues 1/(1 + floor(i / 4)): each value four times
        let diag: Vec<f64> = (0..n).map(|i| 1.0 / (1.0 + (i / 4) as f64)).collect();
        // rotate with a fixed orthogonal map? A permutation is enough to hide the order.
        let perm: Vec<usize> = (0..n).map(|i| (i * 37 + 11) % n).collect();
        let mut apply = |mut x: MatMut<'_, f64>| {
            for c in 0..x.ncols() {
                for i in 0..n {
                    x[(i, c)] *= diag[perm[i]];
                }
            }
        };
        let params = KrylovSchurParams {
            nev: 20,
            block: 6,
            max_dim: 60,
            tolerance: 1e-10,
            max_restarts: 500,
            seed: 1,
        };
        let result = block_krylov_schur(n, &mut apply, &params).unwrap();
        assert!(result.converged);
        for (i, &value) in result.values.iter().enumerate() {
            let exact = 1.0 / (1.0 + (i / 4) as f64);
            assert!(
                (value - exact).abs() < 1e-9 * exact,
                "{i}: {value} vs {exact}"
            );
        }
        let gram = result.vectors.transpose() * &result.vectors;
        for a in 0..20 {
            for c in 0..20 {
                let expected = if a == c { 1.0 } else { 0.0 };
                assert!((gram[(a, c)] - expected).abs() < 1e-12);
            }
        }
    }
}
