//! Flat storage of a sparse order-d tensor.

use crate::{HypermatchError, Real};

/// A sparse, non-negative, symmetric order-`d` affinity tensor over the
/// assignment space of `n1 x n2` candidate matches.
///
/// A candidate match pairs item `i` of set 1 with item `j` of set 2; its
/// **flat index** is `a = i * n2 + j` (row-major in the `n1 x n2` assignment
/// matrix). An entry is a `d`-tuple of flat candidate indices with a finite
/// non-negative value `h`; it stands for all `d!` orderings of its tuple (the
/// tensor is symmetric), so the objective is
/// `H(x, ..., x) = sum over entries of h * x[a_1] * ... * x[a_d]`.
///
/// Storage is flat and contiguous, because contraction is the hot loop:
/// `indices` holds `order * nnz` candidate indices (entry `k` is
/// `indices[k * order..(k + 1) * order]`) and `values` its `nnz` values.
/// Indices are `u32`, so `n1 * n2 < 2^32`.
///
/// # Example
///
/// ```
/// use hypermatch_core::SparseTensor;
///
/// // order 2 on a 2 x 2 space: candidates (0,0) = 0 and (1,1) = 3 agree
/// let t = SparseTensor::new(2, 2, 2, vec![0, 3], vec![0.5f64])?;
/// assert_eq!((t.order(), t.nnz(), t.n_candidates()), (2, 1, 4));
/// assert_eq!(t.candidate(1, 1), 3);
/// assert_eq!(t.entry(0), (&[0u32, 3][..], 0.5));
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SparseTensor<T> {
    order: usize,
    n1: usize,
    n2: usize,
    indices: Vec<u32>,
    values: Vec<T>,
}

/// Checks that `n1 x n2` is non-empty and indexable by `u32`.
pub(crate) fn check_space(n1: usize, n2: usize) -> Result<usize, HypermatchError> {
    match n1.checked_mul(n2) {
        Some(n) if n > 0 && u32::try_from(n).is_ok() => Ok(n),
        _ => Err(HypermatchError::InvalidAssignmentSpace { n1, n2 }),
    }
}

pub(crate) fn check_value<T: Real>(entry: usize, value: T) -> Result<(), HypermatchError> {
    if value.is_finite() && value >= T::zero() {
        Ok(())
    } else {
        Err(HypermatchError::InvalidValue {
            entry,
            value: value.to_f64().unwrap_or(f64::NAN),
        })
    }
}

impl<T: Real> SparseTensor<T> {
    /// Creates a tensor from flat storage, validating it.
    ///
    /// # Arguments
    /// * `order`: `d >= 1`.
    /// * `n1`, `n2`: sizes of the two item sets (`n1 * n2` candidates).
    /// * `indices`: `order * values.len()` flat candidate indices `i * n2 + j`.
    /// * `values`: finite, non-negative.
    ///
    /// # Errors
    /// [`HypermatchError::ZeroOrder`], [`HypermatchError::InvalidAssignmentSpace`],
    /// [`HypermatchError::TupleLengthMismatch`] if `indices.len() != order * values.len()`,
    /// [`HypermatchError::CandidateOutOfRange`], [`HypermatchError::InvalidValue`]
    /// for NaN, infinite or negative values.
    ///
    /// # Example
    ///
    /// ```
    /// use hypermatch_core::{HypermatchError, SparseTensor};
    ///
    /// let bad = SparseTensor::new(1, 2, 2, vec![0], vec![-1.0f32]);
    /// assert!(matches!(bad, Err(HypermatchError::InvalidValue { entry: 0, .. })));
    /// let bad = SparseTensor::new(2, 2, 2, vec![0, 1, 2], vec![1.0f32]);
    /// assert!(matches!(bad, Err(HypermatchError::TupleLengthMismatch { expected: 2, found: 3 })));
    /// ```
    pub fn new(
        order: usize,
        n1: usize,
        n2: usize,
        indices: Vec<u32>,
        values: Vec<T>,
    ) -> Result<Self, HypermatchError> {
        if order == 0 {
            return Err(HypermatchError::ZeroOrder);
        }
        let n = check_space(n1, n2)?;
        if indices.len() != order * values.len() {
            return Err(HypermatchError::TupleLengthMismatch {
                expected: order * values.len(),
                found: indices.len(),
            });
        }
        for (k, &a) in indices.iter().enumerate() {
            if a as usize >= n {
                return Err(HypermatchError::CandidateOutOfRange {
                    entry: k / order,
                    candidate: a as usize,
                    n_candidates: n,
                });
            }
        }
        for (k, &v) in values.iter().enumerate() {
            check_value(k, v)?;
        }
        Ok(Self {
            order,
            n1,
            n2,
            indices,
            values,
        })
    }

    /// Assembles a tensor from parts already validated by the crate.
    pub(crate) fn from_parts_unchecked(
        order: usize,
        n1: usize,
        n2: usize,
        indices: Vec<u32>,
        values: Vec<T>,
    ) -> Self {
        debug_assert_eq!(indices.len(), order * values.len());
        Self {
            order,
            n1,
            n2,
            indices,
            values,
        }
    }

    /// Tensor order `d`.
    ///
    /// ```
    /// let t = hypermatch_core::SparseTensor::new(3, 2, 2, vec![0, 1, 2], vec![1.0])?;
    /// assert_eq!(t.order(), 3);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn order(&self) -> usize {
        self.order
    }

    /// Number of items of set 1 (rows of the assignment matrix).
    ///
    /// ```
    /// let t = hypermatch_core::SparseTensor::<f64>::new(1, 3, 2, vec![], vec![])?;
    /// assert_eq!((t.n1(), t.n2()), (3, 2));
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn n1(&self) -> usize {
        self.n1
    }

    /// Number of items of set 2 (columns of the assignment matrix).
    ///
    /// ```
    /// let t = hypermatch_core::SparseTensor::<f64>::new(1, 3, 2, vec![], vec![])?;
    /// assert_eq!(t.n2(), 2);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn n2(&self) -> usize {
        self.n2
    }

    /// Number of candidate matches `n1 * n2`.
    ///
    /// ```
    /// let t = hypermatch_core::SparseTensor::<f64>::new(1, 3, 2, vec![], vec![])?;
    /// assert_eq!(t.n_candidates(), 6);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn n_candidates(&self) -> usize {
        self.n1 * self.n2
    }

    /// Number of stored entries.
    ///
    /// ```
    /// let t = hypermatch_core::SparseTensor::new(1, 3, 2, vec![4], vec![2.0])?;
    /// assert_eq!(t.nnz(), 1);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn nnz(&self) -> usize {
        self.values.len()
    }

    /// Flat index `i * n2 + j` of the candidate match (i, j).
    ///
    /// # Panics
    /// If `i >= n1` or `j >= n2`.
    ///
    /// ```
    /// let t = hypermatch_core::SparseTensor::<f64>::new(1, 3, 2, vec![], vec![])?;
    /// assert_eq!(t.candidate(2, 1), 5);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn candidate(&self, i: usize, j: usize) -> usize {
        assert!(
            i < self.n1 && j < self.n2,
            "candidate ({i}, {j}) out of range"
        );
        i * self.n2 + j
    }

    /// All candidate indices, `order * nnz`, entry-major.
    ///
    /// ```
    /// let t = hypermatch_core::SparseTensor::new(2, 2, 2, vec![0, 3, 1, 2], vec![1.0, 2.0])?;
    /// assert_eq!(t.indices(), &[0, 3, 1, 2]);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// All values, `nnz`.
    ///
    /// ```
    /// let t = hypermatch_core::SparseTensor::new(2, 2, 2, vec![0, 3, 1, 2], vec![1.0, 2.0])?;
    /// assert_eq!(t.values(), &[1.0, 2.0]);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn values(&self) -> &[T] {
        &self.values
    }

    /// Entry `k`: its candidate tuple and value.
    ///
    /// # Panics
    /// If `k >= nnz`.
    ///
    /// ```
    /// let t = hypermatch_core::SparseTensor::new(2, 2, 2, vec![0, 3, 1, 2], vec![1.0, 2.0])?;
    /// assert_eq!(t.entry(1), (&[1u32, 2][..], 2.0));
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn entry(&self, k: usize) -> (&[u32], T) {
        (
            &self.indices[k * self.order..(k + 1) * self.order],
            self.values[k],
        )
    }

    /// Multiplies every value by `factor`.
    ///
    /// # Errors
    /// [`HypermatchError::InvalidValue`] (entry 0) if `factor` is negative or not finite.
    ///
    /// ```
    /// let mut t = hypermatch_core::SparseTensor::new(1, 1, 2, vec![1], vec![2.0])?;
    /// t.scale(0.25)?;
    /// assert_eq!(t.values(), &[0.5]);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn scale(&mut self, factor: T) -> Result<(), HypermatchError> {
        check_value(0, factor)?;
        for v in &mut self.values {
            *v = *v * factor;
        }
        Ok(())
    }
}
