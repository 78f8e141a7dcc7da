//! Contraction `y = H(., x, ..., x)` of a symmetric sparse tensor.

use rayon::prelude::*;

use crate::{Real, SparseTensor};

/// Number of entries one parallel task accumulates into its own buffer. The
/// chunking depends only on `nnz`, never on the thread count, so parallel
/// results are reproducible run to run.
pub(crate) const ENTRIES_PER_CHUNK: usize = 16_384;

/// Whether contraction runs on the calling thread or on rayon's pool.
///
/// # Example
///
/// ```
/// use hypermatch_core::{Parallelism, SparseTensor};
///
/// let t = SparseTensor::new(2, 2, 2, vec![0, 3, 1, 2], vec![1.0f64, 2.0])?;
/// let x = [0.1, 0.2, 0.3, 0.4];
/// assert_eq!(t.contract(&x, Parallelism::Serial), t.contract(&x, Parallelism::Rayon));
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Parallelism {
    /// One thread, accumulating straight into the output.
    Serial,
    /// Entries split into fixed chunks of 16,384, each accumulated into its
    /// own buffer on rayon's pool, then the buffers summed in chunk order.
    /// Agrees with [`Parallelism::Serial`] up to floating-point rounding.
    #[default]
    Rayon,
}

/// Reusable per-chunk buffers of [`SparseTensor::contract_into`], so that
/// repeated contractions (power iteration) do not allocate.
///
/// # Example
///
/// ```
/// use hypermatch_core::{ContractionWorkspace, Parallelism, SparseTensor};
///
/// let t = SparseTensor::new(2, 1, 2, vec![0, 1], vec![2.0f64])?;
/// let mut ws = ContractionWorkspace::new();
/// let mut y = vec![0.0; 2];
/// t.contract_into(&[1.0, 3.0], &mut y, Parallelism::Rayon, &mut ws);
/// assert_eq!(y, vec![6.0, 2.0]);
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ContractionWorkspace<T> {
    buffers: Vec<T>,
}

impl<T> ContractionWorkspace<T> {
    /// An empty workspace; it grows on first use.
    ///
    /// ```
    /// use hypermatch_core::{ContractionWorkspace, Parallelism, SparseTensor};
    /// let mut ws = ContractionWorkspace::<f32>::new();
    /// let t = SparseTensor::new(1, 1, 1, vec![0], vec![2.0f32])?;
    /// let mut y = [0.0];
    /// t.contract_into(&[1.0], &mut y, Parallelism::Rayon, &mut ws);
    /// assert_eq!(y, [2.0]);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn new() -> Self {
        Self {
            buffers: Vec::new(),
        }
    }
}

impl<T> Default for ContractionWorkspace<T> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real> SparseTensor<T> {
    /// Contracts the symmetric tensor with `x` in all but one mode:
    /// `y[a] = sum over entries containing a (once per occurrence) of
    /// h * product of the other d - 1 coordinates`, i.e. the gradient of
    /// `H(x, ..., x)` divided by `d`.
    ///
    /// # Arguments
    /// * `x`: `n1 * n2`, indexed by flat candidate `i * n2 + j`.
    ///
    /// # Returns
    /// `y`, `n1 * n2`.
    ///
    /// # Panics
    /// If `x.len() != n1 * n2`.
    ///
    /// # Complexity
    /// O(nnz * d) for d <= 3, O(nnz * d^2) beyond.
    ///
    /// # Example
    ///
    /// ```
    /// use hypermatch_core::{Parallelism, SparseTensor};
    ///
    /// // one third-order entry over candidates 0, 1, 2 of a 1 x 3 space
    /// let t = SparseTensor::new(3, 1, 3, vec![0, 1, 2], vec![1.0f64])?;
    /// let y = t.contract(&[1.0, 2.0, 3.0], Parallelism::Serial);
    /// assert_eq!(y, vec![6.0, 3.0, 2.0]);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn contract(&self, x: &[T], parallelism: Parallelism) -> Vec<T> {
        let mut y = vec![T::zero(); self.n_candidates()];
        self.contract_into(x, &mut y, parallelism, &mut ContractionWorkspace::new());
        y
    }

    /// [`contract`](Self::contract) into a caller-owned `out` (overwritten),
    /// reusing the buffers of `workspace`; allocation-free once the workspace
    /// has grown.
    ///
    /// # Panics
    /// If `x.len()` or `out.len()` differ from `n1 * n2`.
    ///
    /// # Example
    ///
    /// ```
    /// use hypermatch_core::{ContractionWorkspace, Parallelism, SparseTensor};
    ///
    /// let t = SparseTensor::new(1, 1, 2, vec![1], vec![4.0f32])?;
    /// let mut y = vec![9.0; 2];
    /// t.contract_into(&[1.0, 1.0], &mut y, Parallelism::Serial, &mut ContractionWorkspace::new());
    /// assert_eq!(y, vec![0.0, 4.0]);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn contract_into(
        &self,
        x: &[T],
        out: &mut [T],
        parallelism: Parallelism,
        workspace: &mut ContractionWorkspace<T>,
    ) {
        let n = self.n_candidates();
        assert_eq!(x.len(), n, "x must have n1 * n2 elements");
        assert_eq!(out.len(), n, "out must have n1 * n2 elements");
        let d = self.order();
        let nnz = self.nnz();
        let n_chunks = nnz.div_ceil(ENTRIES_PER_CHUNK);
        if parallelism == Parallelism::Serial || n_chunks <= 1 {
            out.fill(T::zero());
            accumulate(d, self.indices(), self.values(), x, out);
            return;
        }
        sum_over_chunks(out, n_chunks, workspace, |k, buf| {
            let entries = k * ENTRIES_PER_CHUNK..((k + 1) * ENTRIES_PER_CHUNK).min(nnz);
            let idx = &self.indices()[entries.start * d..entries.end * d];
            accumulate(d, idx, &self.values()[entries], x, buf);
        });
    }

    /// The multilinear form `H(x, ..., x) = sum of h * x[a_1] * ... * x[a_d]`
    /// over the entries.
    ///
    /// # Panics
    /// If `x.len() != n1 * n2`.
    ///
    /// # Example
    ///
    /// ```
    /// let t = hypermatch_core::SparseTensor::new(2, 1, 2, vec![0, 1], vec![2.0f64])?;
    /// assert_eq!(t.score(&[3.0, 5.0]), 30.0);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn score(&self, x: &[T]) -> T {
        assert_eq!(x.len(), self.n_candidates(), "x must have n1 * n2 elements");
        self.indices()
            .chunks_exact(self.order())
            .zip(self.values())
            .map(|(e, &h)| e.iter().fold(h, |p, &a| p * x[a as usize]))
            .sum()
    }
}

/// Runs `accumulate(k, buffer)` for the chunks `k` in `0..n_chunks` on
/// rayon's pool, each into its own zeroed buffer of `out.len()` from
/// `workspace`, then overwrites `out` with the sum of the buffers taken in
/// chunk order (so the result does not depend on the thread count).
pub(crate) fn sum_over_chunks<T: Real>(
    out: &mut [T],
    n_chunks: usize,
    workspace: &mut ContractionWorkspace<T>,
    accumulate: impl Fn(usize, &mut [T]) + Sync,
) {
    let n = out.len();
    let buffers = &mut workspace.buffers;
    if buffers.len() < n_chunks * n {
        buffers.resize(n_chunks * n, T::zero());
    }
    buffers[..n_chunks * n]
        .par_chunks_mut(n)
        .enumerate()
        .for_each(|(k, buf)| {
            buf.fill(T::zero());
            accumulate(k, buf);
        });
    out.copy_from_slice(&buffers[..n]);
    for buf in buffers[n..n_chunks * n].chunks_exact(n) {
        for (o, &b) in out.iter_mut().zip(buf) {
            *o = *o + b;
        }
    }
}

/// Adds the contraction of the entries `(idx, val)` into `out`.
fn accumulate<T: Real>(d: usize, idx: &[u32], val: &[T], x: &[T], out: &mut [T]) {
    match d {
        1 => {
            for (&a, &h) in idx.iter().zip(val) {
                out[a as usize] = out[a as usize] + h;
            }
        }
        2 => {
            for (e, &h) in idx.chunks_exact(2).zip(val) {
                let (a, b) = (e[0] as usize, e[1] as usize);
                let (xa, xb) = (x[a], x[b]);
                out[a] = out[a] + h * xb;
                out[b] = out[b] + h * xa;
            }
        }
        3 => {
            for (e, &h) in idx.chunks_exact(3).zip(val) {
                let (a, b, c) = (e[0] as usize, e[1] as usize, e[2] as usize);
                let (xa, xb, xc) = (x[a], x[b], x[c]);
                out[a] = out[a] + h * xb * xc;
                out[b] = out[b] + h * xa * xc;
                out[c] = out[c] + h * xa * xb;
            }
        }
        _ => {
            for (e, &h) in idx.chunks_exact(d).zip(val) {
                for (l, &a) in e.iter().enumerate() {
                    let mut p = h;
                    for (m, &b) in e.iter().enumerate() {
                        if m != l {
                            p = p * x[b as usize];
                        }
                    }
                    out[a as usize] = out[a as usize] + p;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn random_tensor(
        order: usize,
        n1: usize,
        n2: usize,
        nnz: usize,
        seed: u64,
    ) -> SparseTensor<f64> {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let n = (n1 * n2) as u32;
        let indices = (0..order * nnz).map(|_| rng.random_range(0..n)).collect();
        let values = (0..nnz).map(|_| rng.random::<f64>()).collect();
        SparseTensor::new(order, n1, n2, indices, values).unwrap()
    }

    #[test]
    fn parallel_agrees_with_serial() {
        for order in 1..=5 {
            let t = random_tensor(order, 20, 25, 100_000, order as u64);
            let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
            let x: Vec<f64> = (0..500).map(|_| rng.random::<f64>()).collect();
            let ys = t.contract(&x, Parallelism::Serial);
            let yp = t.contract(&x, Parallelism::Rayon);
            for (a, b) in ys.iter().zip(&yp) {
                // sums of ~600 positive terms: relative rounding well below 1e-12
                assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} vs {b}");
            }
        }
    }

    #[test]
    fn score_is_inner_product_over_order() {
        let t = random_tensor(4, 5, 6, 300, 3);
        let x: Vec<f64> = (0..30).map(|k| 0.1 + k as f64 / 30.0).collect();
        let y = t.contract(&x, Parallelism::Serial);
        let ip: f64 = x.iter().zip(&y).map(|(a, b)| a * b).sum();
        assert!((ip / 4.0 - t.score(&x)).abs() < 1e-12 * ip);
    }
}
