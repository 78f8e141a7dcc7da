//! The shift-inverted operator `y -> D (L - sigma M)^{-1} D y` with one
//! sparse Cholesky factorisation, applied to blocks of vectors.

use crate::error::SolverError;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::perm::PermRef;
use faer::sparse::SparseColMatRef;
use faer::sparse::linalg::cholesky::simplicial::SimplicialLltRef;
use faer::sparse::linalg::cholesky::supernodal::SupernodalLltRef;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::{ColMut, Conj, MatMut, Par, Side, Spec};

/// `D K^{-1} D` for `K = L - sigma M` (factorised once) and `D = M^{1/2}`.
pub(crate) struct ShiftInvert {
    symbolic: SymbolicCholesky<u32>,
    values: Vec<f64>,
    d: Vec<f64>,
}

impl ShiftInvert {
    /// Factorises `shifted` (lower triangle read, AMD ordering).
    pub(crate) fn new(
        shifted: SparseColMatRef<'_, u32, f64>,
        d: Vec<f64>,
    ) -> Result<Self, SolverError> {
        let failed = |e: &dyn std::fmt::Debug| SolverError::Factorization(format!("{e:?}"));
        let symbolic = factorize_symbolic_cholesky(
            shifted.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| failed(&e))?;
        let mut values = vec![0.0; symbolic.len_val()];
        let par = faer::get_global_parallelism();
        let mut memory =
            MemBuffer::try_new(symbolic.factorize_numeric_llt_scratch::<f64>(par, Spec::default()))
                .map_err(|e| failed(&e))?;
        symbolic
            .factorize_numeric_llt::<f64>(
                &mut values,
                shifted,
                Side::Lower,
                LltRegularization::default(),
                par,
                MemStack::new(&mut memory),
                Spec::default(),
            )
            .map_err(|e| failed(&e))?;
        Ok(Self {
            symbolic,
            values,
            d,
        })
    }

    /// Replaces the `n x b` block `x` by `D K^{-1} D x`.
    ///
    /// The triangular solves run sequentially inside faer (its parallel
    /// multi-right-hand-side solve was 10x slower than the sequential one on
    /// 12,500-vertex meshes here) and in parallel across column chunks, one
    /// per rayon thread.
    pub(crate) fn apply(&self, x: MatMut<'_, f64>) {
        let chunks = rayon::current_num_threads().clamp(1, x.ncols().max(1));
        self.solve_chunks(x, chunks);
    }

    fn solve_chunks(&self, x: MatMut<'_, f64>, chunks: usize) {
        if chunks <= 1 || x.ncols() < 2 {
            self.solve_chunk(x);
            return;
        }
        let left_chunks = chunks / 2;
        let split = x.ncols() * left_chunks / chunks;
        let (left, right) = x.split_at_col_mut(split);
        rayon::join(
            || self.solve_chunks(left, left_chunks),
            || self.solve_chunks(right, chunks - left_chunks),
        );
    }

    /// `x <- D K^{-1} D x` for one chunk of columns. faer's `LltRef` solve
    /// would copy the whole chunk into an n-row temporary in the factor's
    /// (fill-reducing) row order; here the columns are scaled by `D` and
    /// permuted in place one at a time through a single n-vector.
    fn solve_chunk(&self, mut x: MatMut<'_, f64>) {
        let perm = self.symbolic.perm().map(PermRef::arrays);
        let mut moved = vec![0.0; x.nrows()];
        for c in 0..x.ncols() {
            let col = x.as_mut().col_mut(c);
            match perm {
                // row i of the factor's order is row fwd[i] of ours
                Some((fwd, _)) => {
                    for (m, &i) in moved.iter_mut().zip(fwd) {
                        *m = self.d[i as usize] * col[i as usize];
                    }
                    copy_into(col, &moved);
                }
                None => scale(col, &self.d),
            }
        }
        let scratch = match self.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => s.solve_in_place_scratch::<f64>(x.ncols()),
            SymbolicCholeskyRaw::Supernodal(s) => {
                s.solve_in_place_scratch::<f64>(x.ncols(), Par::Seq)
            }
        };
        let mut memory = MemBuffer::new(scratch);
        let stack = MemStack::new(&mut memory);
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => SimplicialLltRef::new(s, &self.values)
                .solve_in_place_with_conj(Conj::No, x.as_mut(), Par::Seq, stack),
            SymbolicCholeskyRaw::Supernodal(s) => SupernodalLltRef::new(s, &self.values)
                .solve_in_place_with_conj(Conj::No, x.as_mut(), Par::Seq, stack),
        }
        for c in 0..x.ncols() {
            let col = x.as_mut().col_mut(c);
            match perm {
                // row i of ours is row inv[i] of the factor's order
                Some((_, inv)) => {
                    for ((m, &j), &s) in moved.iter_mut().zip(inv).zip(&self.d) {
                        *m = s * col[j as usize];
                    }
                    copy_into(col, &moved);
                }
                None => scale(col, &self.d),
            }
        }
    }
}

fn copy_into(mut col: ColMut<'_, f64>, values: &[f64]) {
    for (i, &v) in values.iter().enumerate() {
        col[i] = v;
    }
}

fn scale(mut col: ColMut<'_, f64>, d: &[f64]) {
    for (i, &s) in d.iter().enumerate() {
        col[i] *= s;
    }
}

pub(crate) fn scale_rows(mut x: MatMut<'_, f64>, d: &[f64]) {
    for c in 0..x.ncols() {
        scale(x.as_mut().col_mut(c), d);
    }
}
