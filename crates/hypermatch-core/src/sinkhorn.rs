//! Sinkhorn scaling of a non-negative matrix to (rectangular) doubly
//! stochastic form.

use crate::{HypermatchError, Real};

/// How [`sinkhorn`] treats mass that cannot be matched.
///
/// # Example
///
/// ```
/// use hypermatch_core::{sinkhorn, SinkhornParams, SinkhornSlack};
///
/// // 1 x 2 with a dustbin: the row sums to 1 including its slack element
/// let p = SinkhornParams { slack: SinkhornSlack::Dustbin { weight: 1.0 }, ..Default::default() };
/// let r = sinkhorn(&[1.0, 1.0], 1, 2, &p)?;
/// assert_eq!(r.unmatched_cols.len(), 2);
/// let row: f64 = r.matrix.iter().sum::<f64>() + r.unmatched_rows[0];
/// assert!((row - 1.0).abs() < 1e-9);
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SinkhornSlack<T> {
    /// No slack: rows sum to 1 and columns to `rows / cols`, so both sides
    /// carry the total mass `rows`.
    None,
    /// Append a slack ("dustbin") row and column whose elements all start at
    /// `weight`. Every real row and every real column then sums to at most 1
    /// (exactly 1 including its slack element), so items may stay unmatched
    /// when `rows != cols` or when they have no good partner; the slack row
    /// sums to `cols` and the slack column to `rows`.
    Dustbin {
        /// Initial value of the slack elements (> 0). Larger values let more
        /// mass go unmatched.
        weight: T,
    },
}

/// Parameters of [`sinkhorn`].
///
/// # Example
///
/// ```
/// use hypermatch_core::{SinkhornParams, SinkhornSlack};
///
/// let p = SinkhornParams::<f64> { max_iterations: 50, ..Default::default() };
/// assert_eq!(p.slack, SinkhornSlack::None);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SinkhornParams<T> {
    /// Maximum number of row-then-column scaling sweeps (default 1000).
    pub max_iterations: usize,
    /// Stop when the largest absolute deviation of a row sum from its target
    /// (after the column sweep, which makes column sums exact) is at most
    /// this (default `epsilon^(3/4)`: about 1.8e-12 for `f64`, 6.5e-6 for `f32`).
    pub tolerance: T,
    /// Slack row and column (default [`SinkhornSlack::None`]).
    pub slack: SinkhornSlack<T>,
}

impl<T: Real> Default for SinkhornParams<T> {
    fn default() -> Self {
        let e = T::epsilon();
        Self {
            max_iterations: 1000,
            tolerance: e.sqrt() * e.sqrt().sqrt(),
            slack: SinkhornSlack::None,
        }
    }
}

/// The scaled matrix and convergence information returned by [`sinkhorn`].
///
/// # Example
///
/// ```
/// use hypermatch_core::{sinkhorn, SinkhornParams};
///
/// let r = sinkhorn(&[1.0, 1.0], 1, 2, &SinkhornParams::default())?;
/// assert_eq!(r.matrix, vec![0.5, 0.5]);
/// assert!(r.converged && r.unmatched_rows.is_empty());
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SinkhornResult<T> {
    /// The scaled `rows x cols` matrix, row-major (without slack).
    pub matrix: Vec<T>,
    /// With slack: the slack element of every row (its unmatched mass),
    /// length `rows`; empty without slack.
    pub unmatched_rows: Vec<T>,
    /// With slack: the slack element of every column, length `cols`; empty
    /// without slack.
    pub unmatched_cols: Vec<T>,
    /// Number of sweeps performed.
    pub iterations: usize,
    /// Largest absolute deviation of a row sum from its target after the
    /// last sweep (column sums are then exact up to rounding).
    pub residual: T,
    /// Whether `residual <= tolerance` was reached.
    pub converged: bool,
}

/// Scales the rows and columns of a non-negative matrix until it has the
/// prescribed row and column sums (Sinkhorn-Knopp).
///
/// Convention: without slack, every row sums to 1 and every column to
/// `rows / cols` (square case: doubly stochastic). With
/// [`SinkhornSlack::Dustbin`], a slack row and column are appended and every
/// real row and column sums to 1 including its slack element.
///
/// # Arguments
/// * `matrix`: `rows x cols`, row-major, finite, non-negative, with no
///   all-zero row or column.
///
/// # Errors
/// [`HypermatchError::MatrixShapeMismatch`],
/// [`HypermatchError::InvalidMatrixElement`] for negative or non-finite
/// elements, [`HypermatchError::ZeroLine`] for an all-zero row or column
/// (without slack), [`HypermatchError::InvalidParameter`] for a slack weight
/// that is not positive and finite.
///
/// # Complexity
/// O(rows * cols) per sweep. Converges linearly for matrices with total
/// support (e.g. strictly positive ones).
///
/// # References
/// R. Sinkhorn, "A relationship between arbitrary positive matrices and
/// doubly stochastic matrices", Ann. Math. Statist. 35 (1964).
///
/// # Example
///
/// ```
/// use hypermatch_core::{sinkhorn, SinkhornParams};
///
/// let m = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]; // 2 x 3
/// let r = sinkhorn(&m, 2, 3, &SinkhornParams::default())?;
/// assert!(r.converged);
/// for i in 0..2 {
///     let s: f64 = r.matrix[3 * i..3 * i + 3].iter().sum();
///     assert!((s - 1.0).abs() < 1e-9);
/// }
/// for j in 0..3 {
///     let s = r.matrix[j] + r.matrix[3 + j];
///     assert!((s - 2.0 / 3.0).abs() < 1e-9);
/// }
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
pub fn sinkhorn<T: Real>(
    matrix: &[T],
    rows: usize,
    cols: usize,
    params: &SinkhornParams<T>,
) -> Result<SinkhornResult<T>, HypermatchError> {
    if matrix.len() != rows * cols {
        return Err(HypermatchError::MatrixShapeMismatch {
            rows,
            cols,
            expected: rows * cols,
            found: matrix.len(),
        });
    }
    for (k, &x) in matrix.iter().enumerate() {
        if !x.is_finite() || x < T::zero() {
            return Err(HypermatchError::InvalidMatrixElement {
                row: k / cols,
                col: k % cols,
                value: x.to_f64().unwrap_or(f64::NAN),
            });
        }
    }
    if let SinkhornSlack::Dustbin { weight } = params.slack {
        if !(weight.is_finite() && weight > T::zero()) {
            return Err(HypermatchError::InvalidParameter {
                name: "slack weight",
                reason: "must be positive and finite",
            });
        }
    } else {
        for i in 0..rows {
            if matrix[i * cols..(i + 1) * cols]
                .iter()
                .all(|&x| x == T::zero())
            {
                return Err(HypermatchError::ZeroLine {
                    axis: "row",
                    index: i,
                });
            }
        }
        for j in 0..cols {
            if (0..rows).all(|i| matrix[i * cols + j] == T::zero()) {
                return Err(HypermatchError::ZeroLine {
                    axis: "column",
                    index: j,
                });
            }
        }
    }
    let mut out = matrix.to_vec();
    let mut ws = SinkhornWorkspace::default();
    let info = sinkhorn_in_place(&mut out, rows, cols, params, &mut ws);
    let (unmatched_rows, unmatched_cols) = match params.slack {
        SinkhornSlack::None => (Vec::new(), Vec::new()),
        SinkhornSlack::Dustbin { .. } => {
            let c1 = cols + 1;
            (
                (0..rows).map(|i| ws.augmented[i * c1 + cols]).collect(),
                (0..cols).map(|j| ws.augmented[rows * c1 + j]).collect(),
            )
        }
    };
    Ok(SinkhornResult {
        matrix: out,
        unmatched_rows,
        unmatched_cols,
        iterations: info.0,
        residual: info.1,
        converged: info.2,
    })
}

/// Reusable buffers of [`sinkhorn_in_place`].
#[derive(Debug, Clone)]
pub(crate) struct SinkhornWorkspace<T> {
    augmented: Vec<T>,
    col_factors: Vec<T>,
}

impl<T> Default for SinkhornWorkspace<T> {
    fn default() -> Self {
        Self {
            augmented: Vec::new(),
            col_factors: Vec::new(),
        }
    }
}

/// Scales `matrix` in place; all-zero lines are left alone (their deviation
/// is not counted). Returns `(iterations, residual, converged)`. Allocates
/// only the first time a workspace sees a given shape.
pub(crate) fn sinkhorn_in_place<T: Real>(
    matrix: &mut [T],
    rows: usize,
    cols: usize,
    params: &SinkhornParams<T>,
    ws: &mut SinkhornWorkspace<T>,
) -> (usize, T, bool) {
    let rows_t = T::from_usize(rows).unwrap_or_else(T::one);
    let cols_t = T::from_usize(cols).unwrap_or_else(T::one);
    match params.slack {
        SinkhornSlack::None => {
            let col_target = rows_t / cols_t;
            scale(
                matrix,
                rows,
                cols,
                |_| T::one(),
                |_| col_target,
                params,
                &mut ws.col_factors,
            )
        }
        SinkhornSlack::Dustbin { weight } => {
            let (r1, c1) = (rows + 1, cols + 1);
            ws.augmented.clear();
            ws.augmented.resize(r1 * c1, weight);
            for i in 0..rows {
                ws.augmented[i * c1..i * c1 + cols]
                    .copy_from_slice(&matrix[i * cols..(i + 1) * cols]);
            }
            let info = scale(
                &mut ws.augmented,
                r1,
                c1,
                |i| if i == rows { cols_t } else { T::one() },
                |j| if j == cols { rows_t } else { T::one() },
                params,
                &mut ws.col_factors,
            );
            for i in 0..rows {
                matrix[i * cols..(i + 1) * cols]
                    .copy_from_slice(&ws.augmented[i * c1..i * c1 + cols]);
            }
            info
        }
    }
}

fn scale<T: Real>(
    m: &mut [T],
    rows: usize,
    cols: usize,
    row_target: impl Fn(usize) -> T,
    col_target: impl Fn(usize) -> T,
    params: &SinkhornParams<T>,
    col_factors: &mut Vec<T>,
) -> (usize, T, bool) {
    col_factors.clear();
    col_factors.resize(cols, T::zero());
    let mut residual = T::infinity();
    for it in 1..=params.max_iterations {
        // row sweep, accumulating column sums
        col_factors.fill(T::zero());
        for i in 0..rows {
            let row = &mut m[i * cols..(i + 1) * cols];
            let s: T = row.iter().copied().sum();
            if s > T::zero() {
                let f = row_target(i) / s;
                for (x, c) in row.iter_mut().zip(col_factors.iter_mut()) {
                    *x = *x * f;
                    *c = *c + *x;
                }
            }
        }
        for (j, c) in col_factors.iter_mut().enumerate() {
            *c = if *c > T::zero() {
                col_target(j) / *c
            } else {
                T::one()
            };
        }
        // column sweep, measuring row sums
        residual = T::zero();
        for i in 0..rows {
            let row = &mut m[i * cols..(i + 1) * cols];
            let mut s = T::zero();
            for (x, &f) in row.iter_mut().zip(col_factors.iter()) {
                *x = *x * f;
                s = s + *x;
            }
            if s > T::zero() {
                residual = residual.max((s - row_target(i)).abs());
            }
        }
        if residual <= params.tolerance {
            return (it, residual, true);
        }
    }
    (params.max_iterations, residual, false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_positive_is_doubly_stochastic() {
        let m = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0];
        let r = sinkhorn(&m, 3, 3, &SinkhornParams::default()).unwrap();
        assert!(r.converged);
        for k in 0..3 {
            let rs: f64 = (0..3).map(|j| r.matrix[3 * k + j]).sum();
            let cs: f64 = (0..3).map(|i| r.matrix[3 * i + k]).sum();
            assert!((rs - 1.0).abs() < 1e-11 && (cs - 1.0).abs() < 1e-11);
        }
    }

    #[test]
    fn dustbin_lets_extra_column_go_unmatched() {
        // 2 x 3: column 2 has tiny affinity, it should end mostly in the slack row
        let m = [1.0, 0.0, 1e-6, 0.0, 1.0, 1e-6];
        let p = SinkhornParams {
            slack: SinkhornSlack::Dustbin { weight: 1e-5 },
            max_iterations: 100_000,
            tolerance: 1e-10,
        };
        let r = sinkhorn(&m, 2, 3, &p).unwrap();
        assert!(r.converged, "{r:?}");
        assert!(r.unmatched_cols[2] > 0.99);
        assert!(r.matrix[0] > 0.99 && r.matrix[4] > 0.99);
        for i in 0..2 {
            let s: f64 = r.matrix[3 * i..3 * i + 3].iter().sum::<f64>() + r.unmatched_rows[i];
            assert!((s - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn errors() {
        let p = SinkhornParams::default();
        assert!(matches!(
            sinkhorn(&[1.0, -1.0], 1, 2, &p),
            Err(HypermatchError::InvalidMatrixElement { row: 0, col: 1, .. })
        ));
        assert!(matches!(
            sinkhorn(&[1.0, 0.0, 1.0, 0.0], 2, 2, &p),
            Err(HypermatchError::ZeroLine {
                axis: "column",
                index: 1
            })
        ));
    }
}
