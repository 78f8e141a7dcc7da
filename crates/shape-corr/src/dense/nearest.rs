//! Nearest neighbours between the rows of two dense matrices, in single
//! precision, by blocked matrix multiplication.
//!
//! Spectral embeddings are compared in `f32`: it halves the memory traffic
//! and doubles the SIMD width of both the products and the distance loops,
//! and the relative rounding (about `1e-7`) is far below the spacing of the
//! rows of a 10,000-vertex embedding.

use faer::linalg::matmul::matmul;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatRef, Par};
use rayon::prelude::*;

/// Queries handled together (rows of one GEMM block).
const QUERY_BLOCK: usize = 256;
/// Database rows handled together (columns of one GEMM block).
const DATABASE_BLOCK: usize = 2048;

/// For every row of `queries`, the index of the nearest row of `database` in
/// Euclidean distance (ties go to the lowest index).
///
/// Both matrices are rounded to `f32` and `||x - y||² = |x|² + |y|² - 2 x·y`
/// is evaluated in blocks of 256 queries times 2048 database rows with faer's
/// GEMM, keeping the running arg-min, so the work is one dense product and
/// the memory a few megabytes; blocks of queries run in parallel on the rayon
/// pool. For spectral embeddings of 30 to 100 dimensions this is much faster
/// than a kd-tree. Rounding can swap two database rows whose squared
/// distances differ by less than about `1e-6 x (|x|² + |y|²)`.
///
/// # Arguments
/// * `queries` - `n_queries x d`.
/// * `database` - `n_database x d`.
///
/// # Returns
/// `n_queries` indices into the rows of `database`.
///
/// # Panics
/// If the column counts differ, or if `database` has no rows while `queries`
/// has some.
///
/// Complexity: O(n_queries x n_database x d) time, O((n_queries +
/// n_database) d) extra memory for the single-precision copies plus one
/// 256 x 2048 block per thread.
///
/// # Example
/// ```
/// use faer::mat;
/// use shape_corr::nearest_rows;
/// let database = mat![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
/// let queries = mat![[0.9, 0.2], [-1.0, -1.0], [0.1, 0.8]];
/// assert_eq!(nearest_rows(queries.as_ref(), database.as_ref()), [1, 0, 2]);
/// ```
pub fn nearest_rows(queries: MatRef<'_, f64>, database: MatRef<'_, f64>) -> Vec<usize> {
    assert_eq!(
        queries.ncols(),
        database.ncols(),
        "queries and database differ in dimension"
    );
    if queries.nrows() == 0 {
        return Vec::new();
    }
    assert!(
        database.nrows() > 0,
        "nearest neighbour in an empty database"
    );
    nearest_rows_f32(single(queries).as_ref(), single(database).as_ref())
}

/// `m` rounded to single precision.
fn single(m: MatRef<'_, f64>) -> Mat<f32> {
    let mut out = Mat::<f32>::zeros(m.nrows(), m.ncols());
    for j in 0..m.ncols() {
        for (y, &x) in out.col_mut(j).iter_mut().zip(m.col(j).iter()) {
            *y = x as f32;
        }
    }
    out
}

/// Squared norms of the rows of `m`.
fn row_norms(m: MatRef<'_, f32>) -> Vec<f32> {
    let mut norms = vec![0.0f32; m.nrows()];
    for j in 0..m.ncols() {
        for (n, &x) in norms.iter_mut().zip(m.col(j).iter()) {
            *n += x * x;
        }
    }
    norms
}

/// [`nearest_rows`] on single-precision matrices (non-empty database).
fn nearest_rows_f32(queries: MatRef<'_, f32>, database: MatRef<'_, f32>) -> Vec<usize> {
    let n_database = database.nrows();
    let database_norms = row_norms(database);
    let mut nearest = vec![0usize; queries.nrows()];
    nearest
        .par_chunks_mut(QUERY_BLOCK)
        .enumerate()
        .for_each(|(block, out)| {
            let start = block * QUERY_BLOCK;
            let rows = out.len();
            let q = queries.subrows(start, rows);
            let mut best = vec![f32::INFINITY; rows];
            let mut best_index = vec![0u32; rows];
            let mut products = Mat::<f32>::zeros(rows, DATABASE_BLOCK.min(n_database));
            let mut tile_start = 0;
            while tile_start < n_database {
                let cols = DATABASE_BLOCK.min(n_database - tile_start);
                let mut g = products.as_mut().subcols_mut(0, cols);
                matmul(
                    g.rb_mut(),
                    Accum::Replace,
                    q,
                    database.subrows(tile_start, cols).transpose(),
                    1.0,
                    Par::Seq,
                );
                for j in 0..cols {
                    let norm = database_norms[tile_start + j];
                    let index = (tile_start + j) as u32;
                    let column = g
                        .rb()
                        .col(j)
                        .try_as_col_major()
                        .expect("contiguous column")
                        .as_slice();
                    // Branch-free so that the loop vectorises.
                    for ((b, i), &dot) in best.iter_mut().zip(best_index.iter_mut()).zip(column) {
                        let d = norm - 2.0 * dot;
                        let closer = d < *b;
                        *b = if closer { d } else { *b };
                        *i = if closer { index } else { *i };
                    }
                }
                tile_start += cols;
            }
            for (o, &i) in out.iter_mut().zip(&best_index) {
                *o = i as usize;
            }
        });
    nearest
}

/// Rows of a column-major matrix, copied row-major (`n x d`, row `i` at
/// `[i * d, (i + 1) * d)`).
fn row_major(m: MatRef<'_, f32>) -> Vec<f32> {
    let (n, d) = (m.nrows(), m.ncols());
    let mut out = vec![0.0; n * d];
    for j in 0..d {
        for (i, &x) in m.col(j).iter().enumerate() {
            out[i * d + j] = x;
        }
    }
    out
}

/// Index of the first smallest element of a non-empty slice (a vectorised
/// minimum, then its first position).
fn first_minimum(values: &[f32]) -> usize {
    let mut lanes = [f32::INFINITY; 8];
    let (chunks, rest) = values.as_chunks::<8>();
    for chunk in chunks {
        for l in 0..8 {
            lanes[l] = lanes[l].min(chunk[l]);
        }
    }
    let minimum = rest.iter().fold(
        lanes.iter().copied().fold(f32::INFINITY, f32::min),
        |m, &x| m.min(x),
    );
    values.iter().position(|&x| x == minimum).unwrap_or(0)
}

/// Squared Euclidean distance of two equally long slices.
fn squared_distance(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; 8];
    let (a8, a_rest) = a.as_chunks::<8>();
    let (b8, b_rest) = b.as_chunks::<8>();
    for (x, y) in a8.iter().zip(b8) {
        for l in 0..8 {
            let t = x[l] - y[l];
            acc[l] += t * t;
        }
    }
    acc.iter().sum::<f32>()
        + a_rest
            .iter()
            .zip(b_rest)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f32>()
}

/// The nearest neighbours of [`nearest_rows`], found by pruning: the rows of
/// a database grouped into clusters for exact nearest-neighbour
/// queries: every database row joins its nearest row among `centers`
/// (themselves rows of the database), and a query skips a cluster `c`
/// whenever `|q - z_c| - r_c` (the triangle-inequality lower bound, `r_c` the
/// cluster's radius) exceeds the best distance found so far. Queries start
/// from the cluster of their nearest centre, so with well-spread centres
/// (farthest-point samples) only a few clusters are opened. Built once, it
/// answers any number of query sets (ZoomOut searches the same target rows
/// for every map of a pair).
///
/// Exact in single precision, up to the rounding of the `|x|² + |y|² - 2 x·y`
/// expansion in the centre distances (a safety margin of
/// `1e-5 (|x|² + |y|²)` keeps that rounding from pruning the true
/// neighbour); distances to cluster members are computed directly, and ties
/// go to the lowest database index.
///
/// Complexity: O(n_database s d) to build for `s` centres, O(n_queries s d)
/// per query set plus O(d) per opened cluster member; O(n_database d)
/// memory.
#[derive(Debug, Clone)]
pub(crate) struct ClusteredRows {
    /// Columns of every row.
    dim: usize,
    /// Centre rows, `s x d`.
    centres: Mat<f32>,
    /// Squared norms of the centres.
    centre_norms: Vec<f32>,
    /// Cluster `c` holds `order[start[c]..start[c + 1]]`.
    start: Vec<usize>,
    /// Database indices, grouped by cluster.
    order: Vec<usize>,
    /// Database rows in the order of `order`, row-major.
    packed: Vec<f32>,
    /// Largest distance of a member to its centre, per cluster.
    radius: Vec<f32>,
}

impl ClusteredRows {
    /// Groups the rows of `database` around its rows `centers`.
    ///
    /// # Panics
    /// If `centers` is empty or has an index out of range.
    pub(crate) fn new(database: MatRef<'_, f64>, centers: &[usize]) -> Self {
        assert!(!centers.is_empty(), "clustered search needs a centre");
        let database = single(database);
        let d = database.ncols();
        let n_centers = centers.len();
        let centres = Mat::from_fn(n_centers, d, |c, j| database[(centers[c], j)]);
        // Clusters as contiguous runs of `order` (counting sort by owner).
        let owner = nearest_rows_f32(database.as_ref(), centres.as_ref());
        let mut start = vec![0usize; n_centers + 1];
        for &c in &owner {
            start[c + 1] += 1;
        }
        for c in 0..n_centers {
            start[c + 1] += start[c];
        }
        let mut next = start.clone();
        let mut order = vec![0usize; owner.len()];
        for (y, &c) in owner.iter().enumerate() {
            order[next[c]] = y;
            next[c] += 1;
        }
        let rows = row_major(database.as_ref());
        let mut packed = vec![0.0; rows.len()];
        for (p, &y) in order.iter().enumerate() {
            packed[p * d..(p + 1) * d].copy_from_slice(&rows[y * d..(y + 1) * d]);
        }
        let centre_rows = row_major(centres.as_ref());
        let centre_norms = row_norms(centres.as_ref());
        let radius: Vec<f32> = (0..n_centers)
            .map(|c| {
                (start[c]..start[c + 1])
                    .map(|p| {
                        squared_distance(
                            &packed[p * d..(p + 1) * d],
                            &centre_rows[c * d..(c + 1) * d],
                        )
                    })
                    .fold(0.0, f32::max)
                    .sqrt()
            })
            .collect();
        Self {
            dim: d,
            centres,
            centre_norms,
            start,
            order,
            packed,
            radius,
        }
    }

    /// For every row of `queries`, the index of the nearest database row.
    ///
    /// # Panics
    /// If `queries` has another column count than the database.
    pub(crate) fn nearest(&self, queries: MatRef<'_, f64>) -> Vec<usize> {
        assert_eq!(
            queries.ncols(),
            self.dim,
            "queries and database differ in dimension"
        );
        if queries.nrows() == 0 {
            return Vec::new();
        }
        let queries = single(queries);
        let d = self.dim;
        let n_centers = self.start.len() - 1;
        let (start, order, packed) = (&self.start, &self.order, &self.packed);
        let query_rows = row_major(queries.as_ref());
        let mut nearest = vec![0usize; queries.nrows()];
        nearest
            .par_chunks_mut(QUERY_BLOCK)
            .enumerate()
            .for_each(|(block, out)| {
                let first = block * QUERY_BLOCK;
                // Column i: the dot products of query first + i with every centre.
                let mut dots = Mat::<f32>::zeros(n_centers, out.len());
                matmul(
                    dots.as_mut(),
                    Accum::Replace,
                    self.centres.as_ref(),
                    queries.subrows(first, out.len()).transpose(),
                    1.0,
                    Par::Seq,
                );
                // Per query, in branch-free passes over the centres (they
                // vectorise): `excess[c] = |z_c|² - 2 q·z_c`, its minimum
                // (the nearest centre), then the clusters the bound of the
                // nearest centre's cluster cannot prune. The bound only
                // tightens as clusters are opened, so it is checked again.
                let mut excess = vec![0.0f32; n_centers];
                let mut candidate = vec![false; n_centers];
                for (i, slot) in out.iter_mut().enumerate() {
                    let q = &query_rows[(first + i) * d..(first + i + 1) * d];
                    let q_norm: f32 = q.iter().map(|x| x * x).sum();
                    let column = dots
                        .col(i)
                        .try_as_col_major()
                        .expect("contiguous column")
                        .as_slice();
                    for ((x, &dot), &norm) in excess.iter_mut().zip(column).zip(&self.centre_norms)
                    {
                        *x = norm - 2.0 * dot;
                    }
                    let nearest_centre = first_minimum(&excess);
                    let (mut best, mut arg) = (f32::INFINITY, usize::MAX);
                    let open = |c: usize, best: &mut f32, arg: &mut usize| {
                        for p in start[c]..start[c + 1] {
                            let e = squared_distance(q, &packed[p * d..(p + 1) * d]);
                            let y = order[p];
                            if e < *best || (e == *best && y < *arg) {
                                *best = e;
                                *arg = y;
                            }
                        }
                    };
                    open(nearest_centre, &mut best, &mut arg);
                    let mut best_distance = best.sqrt();
                    let pruned = |c: usize, best_distance: f32| {
                        let norm = self.centre_norms[c];
                        let reach = self.radius[c] + best_distance;
                        q_norm + excess[c] - 1e-5 * (q_norm + norm) > reach * reach
                    };
                    let bounds = self.centre_norms.iter().zip(&self.radius);
                    for ((open_it, &x), (&norm, &r)) in
                        candidate.iter_mut().zip(&excess).zip(bounds)
                    {
                        let reach = r + best_distance;
                        *open_it = q_norm + x - 1e-5 * (q_norm + norm) <= reach * reach;
                    }
                    candidate[nearest_centre] = false;
                    for c in 0..n_centers {
                        if !candidate[c] || pruned(c, best_distance) {
                            continue;
                        }
                        let before = best;
                        open(c, &mut best, &mut arg);
                        if best < before {
                            best_distance = best.sqrt();
                        }
                    }
                    *slot = arg;
                }
            });
        nearest
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_go_to_the_lowest_index() {
        let database = Mat::from_fn(5, 2, |i, _| if i < 2 { 1.0 } else { 5.0 });
        let queries = Mat::from_fn(3, 2, |_, _| 1.0);
        assert_eq!(nearest_rows(queries.as_ref(), database.as_ref()), [0, 0, 0]);
    }

    #[test]
    fn spans_several_blocks() {
        // A database larger than one tile and more queries than one block:
        // the query q_i = row (i * 7) % n of the database must find itself.
        let n = DATABASE_BLOCK + 77;
        let database = Mat::from_fn(n, 3, |i, j| {
            ((i * (j + 3)) as f64 * 0.618).sin() + i as f64 * 1e-3
        });
        let m = QUERY_BLOCK * 2 + 5;
        let queries = Mat::from_fn(m, 3, |i, j| database[((i * 7) % n, j)]);
        let found = nearest_rows(queries.as_ref(), database.as_ref());
        for (i, &f) in found.iter().enumerate() {
            assert_eq!(f, (i * 7) % n);
        }
    }

    #[test]
    fn clustered_search_equals_brute_force() {
        // Smooth rows (a curve wound in 12 dimensions) with every 25th row as
        // a centre, as for farthest-point samples; and a single centre.
        let n = 3000;
        let database = Mat::from_fn(n, 12, |i, j| ((i as f64) * 0.01 * (j + 1) as f64).sin());
        let queries = Mat::from_fn(700, 12, |i, j| {
            ((i as f64 * 4.3 + 0.37) * 0.01 * (j + 1) as f64).sin() + 1e-3 * ((i * j) % 7) as f64
        });
        let expected = nearest_rows(queries.as_ref(), database.as_ref());
        let centres: Vec<usize> = (0..n).step_by(25).collect();
        assert_eq!(
            ClusteredRows::new(database.as_ref(), &centres).nearest(queries.as_ref()),
            expected
        );
        assert_eq!(
            ClusteredRows::new(database.as_ref(), &[17]).nearest(queries.as_ref()),
            expected
        );
    }
}
