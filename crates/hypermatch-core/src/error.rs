//! The error type of hypermatch-core.

use thiserror::Error;

/// Everything that can go wrong in hypermatch-core, with the data needed to
/// find the offending input.
///
/// # Example
///
/// ```
/// use hypermatch_core::{HypermatchError, SparseTensor};
///
/// // order 2, a 2 x 2 assignment space (4 candidates), candidate 7 does not exist
/// let err = SparseTensor::<f64>::new(2, 2, 2, vec![0, 7], vec![1.0]).unwrap_err();
/// assert!(matches!(
///     err,
///     HypermatchError::CandidateOutOfRange { entry: 0, candidate: 7, n_candidates: 4 }
/// ));
/// assert_eq!(err.to_string(), "entry 0 refers to candidate 7, but there are only 4 candidates");
/// ```
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, Error)]
pub enum HypermatchError {
    /// A tensor of order 0 was requested.
    #[error("tensor order must be at least 1")]
    ZeroOrder,
    /// The assignment space n1 x n2 is empty or does not fit the `u32` index type.
    #[error("assignment space {n1} x {n2} must be non-empty and have at most 2^32 - 1 candidates")]
    InvalidAssignmentSpace {
        /// Number of items of set 1.
        n1: usize,
        /// Number of items of set 2.
        n2: usize,
    },
    /// The flat index array is not `order * values.len()` long, or a tuple
    /// passed to a builder does not have `order` elements.
    #[error("expected {expected} indices, found {found}")]
    TupleLengthMismatch {
        /// Expected length.
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// A candidate index of an entry is not below `n1 * n2`.
    #[error(
        "entry {entry} refers to candidate {candidate}, but there are only {n_candidates} candidates"
    )]
    CandidateOutOfRange {
        /// Entry number.
        entry: usize,
        /// The offending flat candidate index.
        candidate: usize,
        /// `n1 * n2`.
        n_candidates: usize,
    },
    /// An item index `(i, j)` is outside `n1 x n2`.
    #[error("item pair ({i}, {j}) is outside the assignment space {n1} x {n2}")]
    ItemOutOfRange {
        /// Item of set 1.
        i: usize,
        /// Item of set 2.
        j: usize,
        /// Number of items of set 1.
        n1: usize,
        /// Number of items of set 2.
        n2: usize,
    },
    /// Two held matches of a power iteration, or two matches of the start of
    /// a discrete ascent, share an item.
    #[error("matches ({i1}, {j1}) and ({i2}, {j2}) share an item")]
    ConflictingFixedPairs {
        /// Item of set 1 of the first match.
        i1: usize,
        /// Item of set 2 of the first match.
        j1: usize,
        /// Item of set 1 of the second match.
        i2: usize,
        /// Item of set 2 of the second match.
        j2: usize,
    },
    /// A tensor value is NaN, infinite or negative.
    #[error("entry {entry} has value {value}, values must be finite and non-negative")]
    InvalidValue {
        /// Entry number.
        entry: usize,
        /// The offending value, converted to `f64`.
        value: f64,
    },
    /// A dense matrix does not have `rows * cols` elements.
    #[error("matrix of shape {rows} x {cols} needs {expected} elements, found {found}")]
    MatrixShapeMismatch {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// `rows * cols`.
        expected: usize,
        /// Elements given.
        found: usize,
    },
    /// A cost is NaN or infinite.
    #[error("cost at row {row}, column {col} is not finite")]
    NonFiniteCost {
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
    /// A matrix to be scaled has a negative or non-finite element.
    #[error(
        "matrix element at row {row}, column {col} is {value}, it must be finite and non-negative"
    )]
    InvalidMatrixElement {
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// The offending value, converted to `f64`.
        value: f64,
    },
    /// A row or column of a matrix to be scaled is all zero, so no scaling can
    /// reach the target sums.
    #[error("{axis} {index} is all zero and cannot be scaled")]
    ZeroLine {
        /// `"row"` or `"column"`.
        axis: &'static str,
        /// Its index.
        index: usize,
    },
    /// Terms of a problem or potentials of a builder disagree on the
    /// assignment space.
    #[error("term has assignment space {found_n1} x {found_n2}, expected {n1} x {n2}")]
    AssignmentSpaceMismatch {
        /// Expected n1.
        n1: usize,
        /// Expected n2.
        n2: usize,
        /// n1 found.
        found_n1: usize,
        /// n2 found.
        found_n2: usize,
    },
    /// Two feature providers that must agree on tuple order do not.
    #[error("feature providers disagree on tuple order: {expected} and {found}")]
    OrderMismatch {
        /// First order.
        expected: usize,
        /// Second order.
        found: usize,
    },
    /// Set-1 and set-2 features of one potential have different dimensions.
    #[error("feature dimension mismatch: set 1 has {dimension_1}, set 2 has {dimension_2}")]
    DimensionMismatch {
        /// Dimension of set-1 features.
        dimension_1: usize,
        /// Dimension of set-2 features.
        dimension_2: usize,
    },
    /// Two feature providers of one set disagree on its number of items.
    #[error(
        "feature providers of set {set} disagree on the number of items: {expected} and {found}"
    )]
    ItemCountMismatch {
        /// 1 or 2.
        set: usize,
        /// First count.
        expected: usize,
        /// Second count.
        found: usize,
    },
    /// A set has fewer items than the tuple order, or a feature has dimension 0.
    #[error(
        "set {set} has {n_items} items, tuples of order {order} need at least that many distinct items"
    )]
    TooFewItems {
        /// 1 or 2.
        set: usize,
        /// Number of items.
        n_items: usize,
        /// Tuple order.
        order: usize,
    },
    /// A feature provider reported dimension 0.
    #[error("feature dimension must be at least 1")]
    ZeroDimension,
    /// A feature provider wrote a NaN or infinite value.
    #[error("feature {component} of set-{set} tuple {tuple:?} is not finite")]
    NonFiniteFeature {
        /// 1 or 2.
        set: usize,
        /// The tuple of item indices.
        tuple: Vec<usize>,
        /// Offending component.
        component: usize,
    },
    /// A parameter is outside its allowed range.
    #[error("parameter {name} is invalid: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Why.
        reason: &'static str,
    },
}
