//! Exact rectangular linear assignment (shortest augmenting paths).

use crate::{HypermatchError, Real};

/// Whether [`hungarian`] minimises or maximises the total.
///
/// # Example
///
/// ```
/// use hypermatch_core::{hungarian, Objective};
///
/// let m = [1.0, 5.0, 2.0, 3.0];
/// assert_eq!(hungarian(&m, 2, 2, Objective::Minimize)?.total, 4.0);
/// assert_eq!(hungarian(&m, 2, 2, Objective::Maximize)?.total, 7.0);
/// assert_eq!(Objective::default(), Objective::Minimize);
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Objective {
    /// Find the assignment of smallest total cost.
    #[default]
    Minimize,
    /// Find the assignment of largest total score.
    Maximize,
}

/// An optimal assignment returned by [`hungarian`].
///
/// # Example
///
/// ```
/// use hypermatch_core::{hungarian, Objective};
///
/// let a = hungarian(&[1.0, 0.0, 0.0, 1.0], 2, 2, Objective::Maximize)?;
/// assert_eq!(a.row_to_col, vec![Some(0), Some(1)]);
/// assert_eq!(a.total, 2.0);
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment<T> {
    /// For each row its column; `None` for the `rows - cols` rows left
    /// unassigned when there are more rows than columns.
    pub row_to_col: Vec<Option<usize>>,
    /// Sum of the costs of the assigned pairs.
    pub total: T,
}

impl<T> Assignment<T> {
    /// The assigned pairs `(row, column)`, by row.
    ///
    /// # Example
    ///
    /// ```
    /// use hypermatch_core::{hungarian, Objective};
    ///
    /// // Three rows, two columns: the middle row stays unassigned.
    /// let a = hungarian(&[0.0, 5.0, 1.0, 1.0, 4.0, 0.0], 3, 2, Objective::Maximize)?;
    /// assert_eq!(a.pairs(), vec![(0, 1), (2, 0)]);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn pairs(&self) -> Vec<(usize, usize)> {
        self.row_to_col
            .iter()
            .enumerate()
            .filter_map(|(i, j)| j.map(|j| (i, j)))
            .collect()
    }
}

/// Solves the rectangular linear assignment problem exactly.
///
/// Assigns `min(rows, cols)` rows to distinct columns so that the total of
/// `cost[i * cols + j]` over the assigned pairs is minimal or maximal.
///
/// # Arguments
/// * `cost`: `rows x cols`, row-major, finite.
/// * `objective`: minimise or maximise.
///
/// # Errors
/// [`HypermatchError::MatrixShapeMismatch`] if `cost.len() != rows * cols`,
/// [`HypermatchError::NonFiniteCost`] for a NaN or infinite cost.
///
/// # Complexity
/// O(r^2 c) time with r = min(rows, cols), c = max(rows, cols); O(rows * cols)
/// extra memory only when the matrix is transposed or negated.
///
/// # References
/// Shortest augmenting paths of Jonker & Volgenant (1987), in the rectangular
/// form of Crouse, "On implementing 2D rectangular assignment algorithms"
/// (IEEE TAES 2016), the algorithm of scipy's `linear_sum_assignment`.
///
/// # Example
///
/// ```
/// use hypermatch_core::{hungarian, Objective};
///
/// // 3 rows, 2 columns: one row stays unassigned
/// let cost = [4.0, 1.0, 2.0, 5.0, 3.0, 3.0];
/// let a = hungarian(&cost, 3, 2, Objective::Minimize)?;
/// assert_eq!(a.row_to_col, vec![Some(1), Some(0), None]);
/// assert_eq!(a.total, 3.0);
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
pub fn hungarian<T: Real>(
    cost: &[T],
    rows: usize,
    cols: usize,
    objective: Objective,
) -> Result<Assignment<T>, HypermatchError> {
    if cost.len() != rows * cols {
        return Err(HypermatchError::MatrixShapeMismatch {
            rows,
            cols,
            expected: rows * cols,
            found: cost.len(),
        });
    }
    if let Some(k) = cost.iter().position(|c| !c.is_finite()) {
        return Err(HypermatchError::NonFiniteCost {
            row: k / cols,
            col: k % cols,
        });
    }
    let mut row_to_col = vec![None; rows];
    if rows == 0 || cols == 0 {
        return Ok(Assignment {
            row_to_col,
            total: T::zero(),
        });
    }
    let transpose = cols < rows;
    let negate = objective == Objective::Maximize;
    let owned: Vec<T>;
    let (nr, nc, c): (usize, usize, &[T]) = if transpose || negate {
        let sign = if negate { -T::one() } else { T::one() };
        owned = if transpose {
            let mut t = vec![T::zero(); rows * cols];
            for i in 0..rows {
                for j in 0..cols {
                    t[j * rows + i] = sign * cost[i * cols + j];
                }
            }
            t
        } else {
            cost.iter().map(|&x| sign * x).collect()
        };
        if transpose {
            (cols, rows, &owned)
        } else {
            (rows, cols, &owned)
        }
    } else {
        (rows, cols, cost)
    };
    let col4row = shortest_augmenting_path(c, nr, nc);
    if transpose {
        for (r, &cidx) in col4row.iter().enumerate() {
            // r indexes columns of the original, cidx its rows
            row_to_col[cidx] = Some(r);
        }
    } else {
        for (r, &cidx) in col4row.iter().enumerate() {
            row_to_col[r] = Some(cidx);
        }
    }
    let total = row_to_col
        .iter()
        .enumerate()
        .filter_map(|(i, j)| j.map(|j| cost[i * cols + j]))
        .fold(T::zero(), |a, b| a + b);
    Ok(Assignment { row_to_col, total })
}

/// Minimises over a finite `nr x nc` matrix with `nr <= nc`; returns the
/// column of every row.
fn shortest_augmenting_path<T: Real>(cost: &[T], nr: usize, nc: usize) -> Vec<usize> {
    const NONE: usize = usize::MAX;
    let inf = T::infinity();
    let mut u = vec![T::zero(); nr];
    let mut v = vec![T::zero(); nc];
    let mut shortest = vec![inf; nc];
    let mut path = vec![NONE; nc];
    let mut col4row = vec![NONE; nr];
    let mut row4col = vec![NONE; nc];
    let mut sr = vec![false; nr];
    let mut sc = vec![false; nc];
    let mut remaining = vec![0usize; nc];

    for cur_row in 0..nr {
        // Dijkstra-like search for the shortest augmenting path from cur_row.
        let mut min_val = T::zero();
        let mut num_remaining = nc;
        for (it, r) in remaining.iter_mut().enumerate() {
            *r = nc - it - 1;
        }
        sr.fill(false);
        sc.fill(false);
        shortest.fill(inf);
        let mut sink = NONE;
        let mut i = cur_row;
        while sink == NONE {
            let mut index = NONE;
            let mut lowest = inf;
            sr[i] = true;
            let row = &cost[i * nc..(i + 1) * nc];
            let base = min_val - u[i];
            for (it, &j) in remaining[..num_remaining].iter().enumerate() {
                let r = base + row[j] - v[j];
                if r < shortest[j] {
                    path[j] = i;
                    shortest[j] = r;
                }
                if shortest[j] < lowest || (shortest[j] == lowest && row4col[j] == NONE) {
                    lowest = shortest[j];
                    index = it;
                }
            }
            min_val = lowest;
            // costs are finite and nr <= nc, so a path always exists
            assert!(index != NONE, "no augmenting path on a finite matrix");
            let j = remaining[index];
            if row4col[j] == NONE {
                sink = j;
            } else {
                i = row4col[j];
            }
            sc[j] = true;
            num_remaining -= 1;
            remaining[index] = remaining[num_remaining];
        }
        // dual update
        u[cur_row] = u[cur_row] + min_val;
        for i in 0..nr {
            if sr[i] && i != cur_row {
                u[i] = u[i] + min_val - shortest[col4row[i]];
            }
        }
        for j in 0..nc {
            if sc[j] {
                v[j] = v[j] - (min_val - shortest[j]);
            }
        }
        // augment
        let mut j = sink;
        loop {
            let i = path[j];
            row4col[j] = i;
            std::mem::swap(&mut col4row[i], &mut j);
            if i == cur_row {
                break;
            }
        }
    }
    col4row
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_minimum() {
        let cost = [4.0, 1.0, 3.0, 2.0, 0.0, 5.0, 3.0, 2.0, 2.0];
        let a = hungarian(&cost, 3, 3, Objective::Minimize).unwrap();
        assert_eq!(a.row_to_col, vec![Some(1), Some(0), Some(2)]);
        assert_eq!(a.total, 5.0);
    }

    #[test]
    fn wide_maximum_f32() {
        let cost = [1.0f32, 9.0, 2.0, 8.0, 7.0, 3.0];
        let a = hungarian(&cost, 2, 3, Objective::Maximize).unwrap();
        assert_eq!(a.row_to_col, vec![Some(1), Some(0)]);
        assert_eq!(a.total, 17.0);
    }

    #[test]
    fn rejects_bad_input() {
        assert!(matches!(
            hungarian(&[1.0, f64::NAN], 1, 2, Objective::Minimize),
            Err(HypermatchError::NonFiniteCost { row: 0, col: 1 })
        ));
        assert!(matches!(
            hungarian(&[1.0], 1, 2, Objective::Minimize),
            Err(HypermatchError::MatrixShapeMismatch { .. })
        ));
    }

    #[test]
    fn empty() {
        let a = hungarian::<f64>(&[], 3, 0, Objective::Minimize).unwrap();
        assert_eq!(a.row_to_col, vec![None; 3]);
    }
}
