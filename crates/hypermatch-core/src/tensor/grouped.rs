//! A copy of a tensor's entries grouped by their first candidate, the layout
//! power iteration contracts.

use std::ops::Range;

use super::contraction::{ENTRIES_PER_CHUNK, sum_over_chunks};
use crate::{ContractionWorkspace, Parallelism, Real, SparseTensor};

/// The entries of a [`SparseTensor`] in compressed-row form keyed by their
/// first candidate `a`: row `a` holds, for every entry whose tuple starts
/// with `a`, the other `d - 1` candidates and the value, in tensor order.
///
/// Contraction then adds the `a` terms of a row in a register and writes
/// memory only for the other `d - 1` candidates of each entry: two
/// read-modify-writes per third-order entry instead of three, about 30%
/// faster on the 600,000-entry power-iteration bench. Rows keep tensor
/// order: sorting within a row would make consecutive entries update the
/// same element, which serialises the read-modify-writes.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct GroupedTensor<T> {
    order: usize,
    /// `n1 * n2 + 1` row starts into the entries.
    offsets: Vec<usize>,
    /// `(order - 1) * nnz`: the candidates after the first, entry-major.
    rest: Vec<u32>,
    values: Vec<T>,
    /// Row ranges of the parallel chunks, about [`ENTRIES_PER_CHUNK`]
    /// entries each; they depend only on the tensor, so results do not
    /// depend on the thread count.
    chunks: Vec<Range<usize>>,
}

impl<T: Real> GroupedTensor<T> {
    /// Regroups the entries of `tensor` (a stable counting sort, O(nnz * d + n1 * n2)).
    pub(crate) fn new(tensor: &SparseTensor<T>) -> Self {
        let (d, n) = (tensor.order(), tensor.n_candidates());
        let k = d - 1;
        let mut offsets = vec![0; n + 1];
        for e in tensor.indices().chunks_exact(d) {
            offsets[e[0] as usize + 1] += 1;
        }
        for a in 0..n {
            offsets[a + 1] += offsets[a];
        }
        let mut next = offsets[..n].to_vec();
        let mut rest = vec![0; k * tensor.nnz()];
        let mut values = vec![T::zero(); tensor.nnz()];
        for (e, &h) in tensor.indices().chunks_exact(d).zip(tensor.values()) {
            let p = next[e[0] as usize];
            next[e[0] as usize] += 1;
            rest[k * p..k * (p + 1)].copy_from_slice(&e[1..]);
            values[p] = h;
        }
        let mut chunks = Vec::new();
        let mut start = 0;
        for a in 0..n {
            if offsets[a + 1] - offsets[start] >= ENTRIES_PER_CHUNK || a + 1 == n {
                chunks.push(start..a + 1);
                start = a + 1;
            }
        }
        Self {
            order: d,
            offsets,
            rest,
            values,
            chunks,
        }
    }

    /// [`SparseTensor::contract_into`] of the tensor this was built from:
    /// the same result up to floating-point rounding.
    pub(crate) fn contract_into(
        &self,
        x: &[T],
        out: &mut [T],
        parallelism: Parallelism,
        workspace: &mut ContractionWorkspace<T>,
    ) {
        let n = self.offsets.len() - 1;
        assert_eq!(x.len(), n, "x must have n1 * n2 elements");
        assert_eq!(out.len(), n, "out must have n1 * n2 elements");
        if parallelism == Parallelism::Serial || self.chunks.len() <= 1 {
            out.fill(T::zero());
            self.accumulate(0..n, x, out);
            return;
        }
        sum_over_chunks(out, self.chunks.len(), workspace, |c, buf| {
            self.accumulate(self.chunks[c].clone(), x, buf);
        });
    }

    /// Adds the contraction of the entries in `rows` into `out`.
    fn accumulate(&self, rows: Range<usize>, x: &[T], out: &mut [T]) {
        let k = self.order - 1;
        for a in rows {
            let entries = self.offsets[a]..self.offsets[a + 1];
            let rest = &self.rest[k * entries.start..k * entries.end];
            let values = &self.values[entries];
            let xa = x[a];
            let own = match k {
                0 => values.iter().fold(T::zero(), |s, &h| s + h),
                1 => {
                    let mut own = T::zero();
                    for (&b, &h) in rest.iter().zip(values) {
                        let b = b as usize;
                        own = own + h * x[b];
                        out[b] = out[b] + h * xa;
                    }
                    own
                }
                2 => {
                    let mut own = T::zero();
                    for (e, &h) in rest.chunks_exact(2).zip(values) {
                        let (b, c) = (e[0] as usize, e[1] as usize);
                        let (xb, xc) = (x[b], x[c]);
                        own = own + h * xb * xc;
                        out[b] = out[b] + h * xa * xc;
                        out[c] = out[c] + h * xa * xb;
                    }
                    own
                }
                _ => {
                    let mut own = T::zero();
                    for (e, &h) in rest.chunks_exact(k).zip(values) {
                        own = own + e.iter().fold(h, |p, &b| p * x[b as usize]);
                        for (l, &b) in e.iter().enumerate() {
                            let mut p = h * xa;
                            for (m, &c) in e.iter().enumerate() {
                                if m != l {
                                    p = p * x[c as usize];
                                }
                            }
                            out[b as usize] = out[b as usize] + p;
                        }
                    }
                    own
                }
            };
            out[a] = out[a] + own;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn agrees_with_tensor_contraction() {
        // orders 1 to 5 on a small and a larger candidate space, with
        // repeated candidates inside entries
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        for (n1, n2, nnz) in [(20, 25, 100_000), (300, 300, 50_000)] {
            let n = n1 * n2;
            let x: Vec<f64> = (0..n).map(|_| rng.random::<f64>()).collect();
            for order in 1..=5 {
                let indices = (0..order * nnz)
                    .map(|_| rng.random_range(0..n as u32 / 4))
                    .collect();
                let values = (0..nnz).map(|_| rng.random::<f64>()).collect();
                let t = SparseTensor::new(order, n1, n2, indices, values).unwrap();
                let g = GroupedTensor::new(&t);
                assert!(g.chunks.len() > 1);
                let expected = t.contract(&x, Parallelism::Serial);
                let mut ws = ContractionWorkspace::new();
                for parallelism in [Parallelism::Serial, Parallelism::Rayon] {
                    let mut y = vec![f64::NAN; n];
                    g.contract_into(&x, &mut y, parallelism, &mut ws);
                    for (a, b) in expected.iter().zip(&y) {
                        // sums of at most a few thousand positive terms:
                        // relative rounding well below 1e-12
                        assert!((a - b).abs() <= 1e-12 * a.abs().max(1.0), "{a} vs {b}");
                    }
                }
            }
        }
    }

    #[test]
    fn empty_tensor_contracts_to_zero() {
        let t = SparseTensor::<f64>::new(3, 2, 2, vec![], vec![]).unwrap();
        let mut y = vec![1.0; 4];
        GroupedTensor::new(&t).contract_into(
            &[1.0; 4],
            &mut y,
            Parallelism::Rayon,
            &mut ContractionWorkspace::new(),
        );
        assert_eq!(y, vec![0.0; 4]);
    }
}
