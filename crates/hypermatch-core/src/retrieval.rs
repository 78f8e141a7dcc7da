//! Exact k-nearest-neighbour retrieval in feature space.

use std::num::NonZeroUsize;

use kiddo::{ImmutableKdTree, SquaredEuclidean};
use rayon::prelude::*;

/// Queries processed together by the brute-force path, so that each point
/// row is loaded once per block.
const QUERY_BLOCK: usize = 16;

/// For every query (rows of `queries`, `dim` wide) the `k` nearest rows of
/// `points` by squared Euclidean distance, as `(point index, squared
/// distance)`, nearest first, `k` per query, flattened query-major.
/// Uses a kd-tree for `dim <= 4`, a blocked exact scan otherwise.
///
/// Requires `1 <= k <= n_points`, `n_points < 2^32`.
pub(crate) fn k_nearest(points: &[f64], queries: &[f64], dim: usize, k: usize) -> Vec<(u32, f64)> {
    debug_assert!(dim > 0 && k > 0 && k <= points.len() / dim);
    match dim {
        1 => kd_tree::<1>(points, queries, k),
        2 => kd_tree::<2>(points, queries, k),
        3 => kd_tree::<3>(points, queries, k),
        4 => kd_tree::<4>(points, queries, k),
        _ => brute_force(points, queries, dim, k),
    }
}

fn to_arrays<const K: usize>(flat: &[f64]) -> Vec<[f64; K]> {
    flat.chunks_exact(K)
        .map(|c| {
            let mut a = [0.0; K];
            a.copy_from_slice(c);
            a
        })
        .collect()
}

fn kd_tree<const K: usize>(points: &[f64], queries: &[f64], k: usize) -> Vec<(u32, f64)> {
    let pts = to_arrays::<K>(points);
    let qs = to_arrays::<K>(queries);
    let tree: ImmutableKdTree<f64, K> =
        ImmutableKdTree::new_from_slice(&pts).expect("finite points build a kd-tree");
    let kk = NonZeroUsize::new(k).expect("k >= 1");
    let mut out = vec![(0u32, 0.0f64); qs.len() * k];
    out.par_chunks_mut(k).zip(qs.par_iter()).for_each(|(o, q)| {
        let res = tree
            .query(q)
            .nearest_n::<SquaredEuclidean<f64>>(kk)
            .execute();
        for (slot, r) in o.iter_mut().zip(res) {
            *slot = (r.item, r.distance);
        }
    });
    out
}

fn brute_force(points: &[f64], queries: &[f64], dim: usize, k: usize) -> Vec<(u32, f64)> {
    let n_points = points.len() / dim;
    let n_queries = queries.len() / dim;
    let mut out = vec![(0u32, 0.0f64); n_queries * k];
    out.par_chunks_mut(QUERY_BLOCK * k)
        .zip(queries.par_chunks(QUERY_BLOCK * dim))
        .for_each(|(o, qblock)| {
            let nq = qblock.len() / dim;
            let mut dist = vec![0.0f64; nq * n_points];
            for (p, row) in points.chunks_exact(dim).enumerate() {
                for (q, query) in qblock.chunks_exact(dim).enumerate() {
                    dist[q * n_points + p] =
                        row.iter().zip(query).map(|(a, b)| (a - b) * (a - b)).sum();
                }
            }
            let mut cand: Vec<(u32, f64)> = Vec::with_capacity(n_points);
            for q in 0..nq {
                cand.clear();
                cand.extend(
                    dist[q * n_points..(q + 1) * n_points]
                        .iter()
                        .enumerate()
                        .map(|(p, &d)| (p as u32, d)),
                );
                let cmp = |a: &(u32, f64), b: &(u32, f64)| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0));
                if k < cand.len() {
                    cand.select_nth_unstable_by(k - 1, cmp);
                    cand.truncate(k);
                }
                cand.sort_unstable_by(cmp);
                o[q * k..(q + 1) * k].copy_from_slice(&cand);
            }
        });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn kd_tree_and_brute_force_agree() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        for dim in 1..=4 {
            let pts: Vec<f64> = (0..500 * dim).map(|_| rng.random::<f64>()).collect();
            let qs: Vec<f64> = (0..40 * dim).map(|_| rng.random::<f64>()).collect();
            let a = k_nearest(&pts, &qs, dim, 7);
            let b = brute_force(&pts, &qs, dim, 7);
            for (x, y) in a.iter().zip(&b) {
                // random reals: no ties, identical neighbours and distances up to rounding
                assert_eq!(x.0, y.0);
                assert!((x.1 - y.1).abs() < 1e-12);
            }
        }
    }
}
