//! Exact nearest neighbours between the rows of two dense matrices, by
//! blocked matrix multiplication.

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
/// Uses `||x - y||² = |x|² + |y|² - 2 x·y`: blocks of 256 queries times 2048
/// database rows are multiplied with faer's GEMM and the running arg-min is
/// kept, so the work is one dense product and the memory a few megabytes;
/// blocks of queries run in parallel on the rayon pool. For spectral
/// embeddings of 30 to 100 dimensions this is much faster than a kd-tree.
/// Rounding in the expansion can swap two database rows whose distances
/// differ by about `1e-16 x (|x|² + |y|²)`.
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
/// Complexity: O(n_queries x n_database x d) time, O(n_database) extra memory
/// plus one 256 x 2048 block per thread.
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
    let n_queries = queries.nrows();
    let n_database = database.nrows();
    if n_queries == 0 {
        return Vec::new();
    }
    assert!(n_database > 0, "nearest neighbour in an empty database");
    let database_norms: Vec<f64> = (0..n_database)
        .map(|j| database.row(j).iter().map(|x| x * x).sum())
        .collect();
    let mut nearest = vec![0usize; n_queries];
    nearest
        .par_chunks_mut(QUERY_BLOCK)
        .enumerate()
        .for_each(|(block, out)| {
            let start = block * QUERY_BLOCK;
            let rows = out.len();
            let q = queries.subrows(start, rows);
            let mut best = vec![f64::INFINITY; rows];
            let mut products = Mat::<f64>::zeros(rows, DATABASE_BLOCK.min(n_database));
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
                    let column = g.rb().col(j);
                    for (i, &dot) in column.iter().enumerate() {
                        let d = norm - 2.0 * dot;
                        if d < best[i] {
                            best[i] = d;
                            out[i] = tile_start + j;
                        }
                    }
                }
                tile_start += cols;
            }
        });
    nearest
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
}
