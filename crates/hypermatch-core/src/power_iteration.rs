//! Tensor power iteration for higher-order graph matching.

use crate::sinkhorn::{SinkhornWorkspace, sinkhorn_in_place};
use crate::tensor::{GroupedTensor, check_space};
use crate::{
    ContractionWorkspace, HypermatchError, Parallelism, Real, SinkhornParams, SparseTensor,
};

/// A matching problem: a weighted sum of symmetric sparse tensors, possibly
/// of different orders (unary + pairwise + third order), over one `n1 x n2`
/// assignment space. Its objective is
/// `S(x) = sum over terms of weight * H_t(x, ..., x)`.
///
/// Adding a term also keeps a copy of its entries grouped by first
/// candidate (O(nnz) time; `(d - 1) * 4 + size_of::<T>()` bytes per entry),
/// the layout [`power_iteration`] contracts fastest.
///
/// # Example
///
/// ```
/// use hypermatch_core::{MatchingProblem, SparseTensor};
///
/// let unary = SparseTensor::new(1, 2, 2, vec![0, 3], vec![1.0, 1.0])?;
/// let pairwise = SparseTensor::new(2, 2, 2, vec![0, 3], vec![1.0])?;
/// let p = MatchingProblem::new(2, 2)?
///     .with_term(0.5, unary)?
///     .with_term(1.0, pairwise)?;
/// assert_eq!(p.terms().len(), 2);
/// assert_eq!(p.score(&[1.0, 0.0, 0.0, 1.0]), 0.5 * 2.0 + 1.0);
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MatchingProblem<T> {
    n1: usize,
    n2: usize,
    terms: Vec<(T, SparseTensor<T>)>,
    /// `terms[t].1` grouped for contraction.
    grouped: Vec<GroupedTensor<T>>,
}

impl<T: Real> MatchingProblem<T> {
    /// An empty problem over `n1 x n2` candidates.
    ///
    /// # Errors
    /// [`HypermatchError::InvalidAssignmentSpace`].
    ///
    /// ```
    /// let p = hypermatch_core::MatchingProblem::<f64>::new(3, 4)?;
    /// assert_eq!((p.n1(), p.n2()), (3, 4));
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn new(n1: usize, n2: usize) -> Result<Self, HypermatchError> {
        check_space(n1, n2)?;
        Ok(Self {
            n1,
            n2,
            terms: Vec::new(),
            grouped: Vec::new(),
        })
    }

    /// A problem with one term of weight 1.
    ///
    /// ```
    /// let t = hypermatch_core::SparseTensor::new(1, 1, 2, vec![0], vec![1.0])?;
    /// let p = hypermatch_core::MatchingProblem::from_tensor(t);
    /// assert_eq!(p.terms()[0].0, 1.0);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn from_tensor(tensor: SparseTensor<T>) -> Self {
        Self {
            n1: tensor.n1(),
            n2: tensor.n2(),
            grouped: vec![GroupedTensor::new(&tensor)],
            terms: vec![(T::one(), tensor)],
        }
    }

    /// Adds a term `weight * H`.
    ///
    /// # Errors
    /// [`HypermatchError::AssignmentSpaceMismatch`] if the tensor's space
    /// differs, [`HypermatchError::InvalidValue`] if `weight` is negative or
    /// not finite.
    ///
    /// ```
    /// let t = hypermatch_core::SparseTensor::new(1, 1, 3, vec![0], vec![1.0])?;
    /// let p = hypermatch_core::MatchingProblem::new(1, 2)?;
    /// assert!(p.with_term(1.0, t).is_err());
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn with_term(
        mut self,
        weight: T,
        tensor: SparseTensor<T>,
    ) -> Result<Self, HypermatchError> {
        self.add_term(weight, tensor)?;
        Ok(self)
    }

    /// Adds a term `weight * H` in place; see [`with_term`](Self::with_term).
    ///
    /// # Errors
    /// As [`with_term`](Self::with_term).
    ///
    /// ```
    /// let mut p = hypermatch_core::MatchingProblem::new(1, 2)?;
    /// p.add_term(2.0, hypermatch_core::SparseTensor::new(1, 1, 2, vec![1], vec![1.0])?)?;
    /// assert_eq!(p.score(&[0.0, 3.0]), 6.0);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn add_term(&mut self, weight: T, tensor: SparseTensor<T>) -> Result<(), HypermatchError> {
        if tensor.n1() != self.n1 || tensor.n2() != self.n2 {
            return Err(HypermatchError::AssignmentSpaceMismatch {
                n1: self.n1,
                n2: self.n2,
                found_n1: tensor.n1(),
                found_n2: tensor.n2(),
            });
        }
        crate::tensor::check_value(0, weight)?;
        self.grouped.push(GroupedTensor::new(&tensor));
        self.terms.push((weight, tensor));
        Ok(())
    }

    /// Number of items of set 1.
    ///
    /// ```
    /// assert_eq!(hypermatch_core::MatchingProblem::<f32>::new(3, 4)?.n1(), 3);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn n1(&self) -> usize {
        self.n1
    }

    /// Number of items of set 2.
    ///
    /// ```
    /// assert_eq!(hypermatch_core::MatchingProblem::<f32>::new(3, 4)?.n2(), 4);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn n2(&self) -> usize {
        self.n2
    }

    /// The `(weight, tensor)` terms.
    ///
    /// ```
    /// assert!(hypermatch_core::MatchingProblem::<f32>::new(3, 4)?.terms().is_empty());
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn terms(&self) -> &[(T, SparseTensor<T>)] {
        &self.terms
    }

    /// The objective `S(x) = sum of weight * H_t(x, ..., x)`.
    ///
    /// # Panics
    /// If `x.len() != n1 * n2`.
    ///
    /// ```
    /// let t = hypermatch_core::SparseTensor::new(2, 1, 2, vec![0, 1], vec![1.0])?;
    /// let p = hypermatch_core::MatchingProblem::from_tensor(t);
    /// assert_eq!(p.score(&[2.0, 3.0]), 6.0);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn score(&self, x: &[T]) -> T {
        self.terms
            .iter()
            .map(|(w, t)| *w * t.score(x))
            .fold(T::zero(), |a, b| a + b)
    }
}

/// Parameters of [`power_iteration`].
///
/// # Example
///
/// ```
/// let p = hypermatch_core::PowerIterationParams::<f64>::default();
/// assert_eq!(p.max_iterations, 100);
/// assert!(p.sinkhorn.is_some());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerIterationParams<T> {
    /// Maximum number of updates (default 100).
    pub max_iterations: usize,
    /// Stop when the relative change of the score between two consecutive
    /// iterates, `|S_k - S_(k-1)| / |S_k|`, is below this (default
    /// `sqrt(epsilon)`: 1.5e-8 for `f64`). Zero runs all iterations.
    pub tolerance: T,
    /// If set, Sinkhorn row/column normalisation of the `n1 x n2` iterate
    /// after the l2 normalisation of every step (Remil et al. 2018,
    /// Algorithm 2). Default: 10 sweeps, no slack. All-zero rows or columns
    /// of an iterate are left at zero.
    pub sinkhorn: Option<SinkhornParams<T>>,
    /// Serial or rayon-parallel contraction (default rayon).
    pub parallelism: Parallelism,
}

impl<T: Real> Default for PowerIterationParams<T> {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            tolerance: T::epsilon().sqrt(),
            sinkhorn: Some(SinkhornParams {
                max_iterations: 10,
                ..SinkhornParams::default()
            }),
            parallelism: Parallelism::Rayon,
        }
    }
}

/// The relaxed assignment and convergence information returned by
/// [`power_iteration`].
///
/// # Example
///
/// ```
/// use hypermatch_core::{power_iteration, MatchingProblem, PowerIterationParams, SparseTensor};
///
/// let t = SparseTensor::new(1, 1, 2, vec![1], vec![1.0f64])?;
/// let r = power_iteration(&MatchingProblem::from_tensor(t), &PowerIterationParams::default());
/// assert_eq!((r.n1, r.n2), (1, 2));
/// assert!(r.assignment[1] > r.assignment[0]);
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct PowerIterationResult<T> {
    /// Final iterate: the relaxed assignment matrix, `n1 x n2`, row-major
    /// (element `i * n2 + j` scores matching item `i` of set 1 with item `j`
    /// of set 2), non-negative.
    pub assignment: Vec<T>,
    /// Number of items of set 1.
    pub n1: usize,
    /// Number of items of set 2.
    pub n2: usize,
    /// `scores[k]` is the objective `S` of the k-th iterate; `scores[0]` is
    /// that of the uniform start.
    pub scores: Vec<T>,
    /// Number of updates performed.
    pub iterations: usize,
    /// Relative score change of the last two scored iterates (infinity if
    /// fewer than two).
    pub residual: T,
    /// Whether the score change fell to the tolerance.
    pub converged: bool,
}

/// Maximises the multilinear objective of a matching problem by tensor
/// power iteration.
///
/// Starts from the uniform iterate `x = 1 / n2` (every row sums to 1; the
/// paper's `A = 1/n` when `n1 = n2 = n`), then repeats
/// `y = sum over terms of weight * H_t(., x, ..., x)`, `x = y / ||y||_2`,
/// optionally Sinkhorn-normalised, until the score changes by less than the
/// tolerance or `max_iterations` updates were made. An iterate that
/// contracts to zero (no entries touch it) stops the iteration unconverged.
///
/// # Returns
/// The last iterate as an `n1 x n2` relaxed assignment; discretise it with
/// [`hungarian`](crate::hungarian) (maximise).
///
/// # Complexity
/// O(iterations * (sum of nnz * d + n1 * n2 * sinkhorn sweeps)); the loop
/// allocates nothing after the first iteration.
///
/// # References
/// O. Duchenne, F. Bach, I. Kweon, J. Ponce, "A tensor-based algorithm for
/// high-order graph matching", IEEE TPAMI 33(12), 2011; W. Remil et al.,
/// "Intrinsic shape matching via tensor-based optimization", CAD 2018
/// (Algorithm 2).
///
/// # Example
///
/// ```
/// use hypermatch_core::{hungarian, power_iteration, MatchingProblem, Objective,
///     PowerIterationParams, SparseTensorBuilder, DuplicatePolicy};
///
/// // 3 x 3: pairwise agreement only between (0,2), (1,0), (2,1)
/// let mut b = SparseTensorBuilder::<f64>::new(2, 3, 3)?;
/// b.push(&[(0, 2), (1, 0)], 1.0)?;
/// b.push(&[(1, 0), (2, 1)], 1.0)?;
/// b.push(&[(0, 2), (2, 1)], 1.0)?;
/// b.push(&[(0, 0), (1, 1)], 0.2)?;
/// let p = MatchingProblem::from_tensor(b.build(DuplicatePolicy::Max));
/// let r = power_iteration(&p, &PowerIterationParams::default());
/// let a = hungarian(&r.assignment, 3, 3, Objective::Maximize)?;
/// assert_eq!(a.row_to_col, vec![Some(2), Some(0), Some(1)]);
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
pub fn power_iteration<T: Real>(
    problem: &MatchingProblem<T>,
    params: &PowerIterationParams<T>,
) -> PowerIterationResult<T> {
    iterate(problem, params, &[])
}

/// [`power_iteration`] with some matches held: every iterate, the start
/// included, sends item `i` of set 1 to item `j` of set 2 for each `(i, j)`
/// of `fixed` and nowhere else (row `i` and column `j` are zero except at
/// `(i, j)`, which takes the iterate's largest value before Sinkhorn).
///
/// Why: on a symmetric problem (a left-right symmetric shape) the relaxed
/// assignment can mix two equally good solutions, and its discretisation
/// takes some rows from each. Holding one match, a known landmark or a
/// confident guess, breaks the tie.
///
/// # Errors
/// [`HypermatchError::ItemOutOfRange`] for a pair outside `n1 x n2`;
/// [`HypermatchError::ConflictingFixedPairs`] if two pairs share an item.
///
/// # Example
///
/// ```
/// use hypermatch_core::{hungarian, power_iteration_with_fixed, MatchingProblem, Objective,
///     PowerIterationParams, SparseTensorBuilder, DuplicatePolicy};
///
/// // Three items that match as the identity or as the swap of 0 and 2,
/// // equally well: holding (0, 2) decides for the swap.
/// let mut b = SparseTensorBuilder::<f64>::new(2, 3, 3)?;
/// b.push(&[(0, 0), (1, 1)], 1.0)?;
/// b.push(&[(1, 1), (2, 2)], 1.0)?;
/// b.push(&[(0, 2), (1, 1)], 1.0)?;
/// b.push(&[(1, 1), (2, 0)], 1.0)?;
/// let p = MatchingProblem::from_tensor(b.build(DuplicatePolicy::Max));
/// let r = power_iteration_with_fixed(&p, &PowerIterationParams::default(), &[(0, 2)])?;
/// let a = hungarian(&r.assignment, 3, 3, Objective::Maximize)?;
/// assert_eq!(a.row_to_col, vec![Some(2), Some(1), Some(0)]);
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
pub fn power_iteration_with_fixed<T: Real>(
    problem: &MatchingProblem<T>,
    params: &PowerIterationParams<T>,
    fixed: &[(usize, usize)],
) -> Result<PowerIterationResult<T>, HypermatchError> {
    check_one_to_one(fixed, problem.n1, problem.n2)?;
    Ok(iterate(problem, params, fixed))
}

/// Checks that `pairs` lie in the `n1 x n2` space and share no item.
///
/// # Errors
/// [`HypermatchError::ItemOutOfRange`], [`HypermatchError::ConflictingFixedPairs`].
pub(crate) fn check_one_to_one(
    pairs: &[(usize, usize)],
    n1: usize,
    n2: usize,
) -> Result<(), HypermatchError> {
    for (a, &(i, j)) in pairs.iter().enumerate() {
        if i >= n1 || j >= n2 {
            return Err(HypermatchError::ItemOutOfRange { i, j, n1, n2 });
        }
        if let Some(&(i2, j2)) = pairs[..a].iter().find(|&&(i2, j2)| i2 == i || j2 == j) {
            return Err(HypermatchError::ConflictingFixedPairs {
                i1: i2,
                j1: j2,
                i2: i,
                j2: j,
            });
        }
    }
    Ok(())
}

/// Zeroes row `i` and column `j` of the `n1 x n2` iterate except entry
/// `(i, j)`, set to the iterate's largest value, for each held pair.
fn hold_fixed<T: Real>(x: &mut [T], n2: usize, fixed: &[(usize, usize)]) {
    if fixed.is_empty() {
        return;
    }
    let largest = x
        .iter()
        .copied()
        .fold(T::zero(), |a, b| if b > a { b } else { a });
    for &(i, j) in fixed {
        x[i * n2..(i + 1) * n2].fill(T::zero());
        for v in x.iter_mut().skip(j).step_by(n2) {
            *v = T::zero();
        }
        x[i * n2 + j] = largest;
    }
}

/// The power iteration of [`power_iteration_with_fixed`], pairs checked.
fn iterate<T: Real>(
    problem: &MatchingProblem<T>,
    params: &PowerIterationParams<T>,
    fixed: &[(usize, usize)],
) -> PowerIterationResult<T> {
    let (n1, n2) = (problem.n1, problem.n2);
    let n = n1 * n2;
    let mut x = vec![T::one() / T::from_usize(n2).unwrap_or_else(T::one); n];
    hold_fixed(&mut x, n2, fixed);
    let mut y = vec![T::zero(); n];
    let mut tmp = vec![T::zero(); n];
    let mut cws = ContractionWorkspace::new();
    let mut sws = SinkhornWorkspace::default();
    let mut scores = Vec::with_capacity(params.max_iterations + 1);
    let mut residual = T::infinity();
    let mut converged = false;
    let mut iterations = 0;
    loop {
        // contraction and score of the current iterate
        y.fill(T::zero());
        let mut score = T::zero();
        for ((w, t), g) in problem.terms.iter().zip(&problem.grouped) {
            g.contract_into(&x, &mut tmp, params.parallelism, &mut cws);
            let ip: T = x.iter().zip(&tmp).map(|(&a, &b)| a * b).sum();
            score = score + *w * ip / T::from_usize(t.order()).unwrap_or_else(T::one);
            for (o, &v) in y.iter_mut().zip(&tmp) {
                *o = *o + *w * v;
            }
        }
        if let Some(&prev) = scores.last() {
            residual = (score - prev).abs() / score.abs().max(T::min_positive_value());
        }
        scores.push(score);
        if residual < params.tolerance {
            converged = true;
            break;
        }
        if iterations == params.max_iterations {
            break;
        }
        let norm = y.iter().map(|&v| v * v).sum::<T>().sqrt();
        if norm <= T::zero() || !norm.is_finite() {
            break;
        }
        for v in &mut y {
            *v = *v / norm;
        }
        hold_fixed(&mut y, n2, fixed);
        if let Some(sp) = &params.sinkhorn {
            sinkhorn_in_place(&mut y, n1, n2, sp, &mut sws);
        }
        std::mem::swap(&mut x, &mut y);
        iterations += 1;
    }
    PowerIterationResult {
        assignment: x,
        n1,
        n2,
        scores,
        iterations,
        residual,
        converged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DuplicatePolicy, SparseTensorBuilder};

    #[test]
    fn scores_increase_on_consistent_third_order_tensor() {
        // identity matching of 6 items supported by all triangles
        let n = 6;
        let mut b = SparseTensorBuilder::<f64>::new(3, n, n).unwrap();
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    b.push(&[(i, i), (j, j), (k, k)], 1.0).unwrap();
                    b.push(&[(i, j), (j, k), (k, i)], 0.3).unwrap();
                }
            }
        }
        let p = MatchingProblem::from_tensor(b.build(DuplicatePolicy::Max));
        let params = PowerIterationParams {
            sinkhorn: None,
            ..Default::default()
        };
        let r = power_iteration(&p, &params);
        assert!(r.converged);
        assert!(
            r.scores
                .windows(2)
                .skip(1)
                .all(|w| w[1] >= w[0] * (1.0 - 1e-12))
        );
        for i in 0..n {
            let row = &r.assignment[i * n..(i + 1) * n];
            let best = (0..n).max_by(|&a, &b| row[a].total_cmp(&row[b])).unwrap();
            assert_eq!(best, i);
        }
    }

    /// Items on a ring of 6, matched by preserved ring distances: every
    /// rotation and reflection scores the same. Holding 0 -> 2 and 1 -> 3
    /// leaves only the rotation by 2.
    #[test]
    fn held_matches_pick_one_of_the_symmetric_solutions() {
        let n = 6;
        let ring = |a: usize, b: usize| {
            let d = a.abs_diff(b);
            d.min(n - d)
        };
        let mut b = SparseTensorBuilder::<f64>::new(2, n, n).unwrap();
        for i in 0..n {
            for k in i + 1..n {
                for j in 0..n {
                    for l in 0..n {
                        if j != l && ring(i, k) == ring(j, l) {
                            b.push(&[(i, j), (k, l)], 1.0).unwrap();
                        }
                    }
                }
            }
        }
        let p = MatchingProblem::from_tensor(b.build(DuplicatePolicy::Max));
        let params = PowerIterationParams::default();
        let free = power_iteration(&p, &params);
        let spread = free.assignment.iter().copied().fold(0.0, f64::max)
            - free.assignment.iter().copied().fold(1.0, f64::min);
        assert!(spread < 1e-9, "the free iteration cannot choose: {spread}");
        let held = power_iteration_with_fixed(&p, &params, &[(0, 2), (1, 3)]).unwrap();
        let a = crate::hungarian(&held.assignment, n, n, crate::Objective::Maximize).unwrap();
        let expected: Vec<Option<usize>> = (0..n).map(|i| Some((i + 2) % n)).collect();
        assert_eq!(a.row_to_col, expected);
        for i in 0..2 {
            let row = &held.assignment[i * n..(i + 1) * n];
            assert!(
                row.iter()
                    .enumerate()
                    .all(|(j, &v)| (j == i + 2) == (v > 0.0))
            );
        }
    }

    /// A 3 x 4 problem with dustbin slack (items may stay unmatched): the
    /// held pair stays the only entry of its row and column, and the rest
    /// follows the tensor.
    #[test]
    fn held_matches_hold_in_rectangular_problems_with_slack() {
        let mut b = SparseTensorBuilder::<f64>::new(2, 3, 4).unwrap();
        // Two equally good solutions: i -> i and i -> i + 1.
        for shift in 0..2 {
            for i in 0..3 {
                for k in i + 1..3 {
                    b.push(&[(i, i + shift), (k, k + shift)], 1.0).unwrap();
                }
            }
        }
        let p = MatchingProblem::from_tensor(b.build(DuplicatePolicy::Max));
        let params = PowerIterationParams {
            sinkhorn: Some(crate::SinkhornParams {
                max_iterations: 10,
                slack: crate::SinkhornSlack::Dustbin { weight: 1e-3 },
                ..crate::SinkhornParams::default()
            }),
            ..PowerIterationParams::default()
        };
        let held = power_iteration_with_fixed(&p, &params, &[(1, 2)]).unwrap();
        let x = &held.assignment;
        for j in 0..4 {
            assert_eq!(x[4 + j] > 0.0, j == 2, "row 1, column {j}: {}", x[4 + j]);
        }
        for i in [0, 2] {
            assert_eq!(x[i * 4 + 2], 0.0, "column 2 must be empty outside row 1");
        }
        let a = crate::hungarian(x, 3, 4, crate::Objective::Maximize).unwrap();
        assert_eq!(a.row_to_col, vec![Some(1), Some(2), Some(3)]);
    }

    #[test]
    fn held_matches_are_checked() {
        let t = SparseTensor::new(2, 2, 2, vec![0, 3], vec![1.0f64]).unwrap();
        let p = MatchingProblem::from_tensor(t);
        let params = PowerIterationParams::default();
        assert_eq!(
            power_iteration_with_fixed(&p, &params, &[(2, 0)]).unwrap_err(),
            HypermatchError::ItemOutOfRange {
                i: 2,
                j: 0,
                n1: 2,
                n2: 2
            }
        );
        assert_eq!(
            power_iteration_with_fixed(&p, &params, &[(0, 1), (1, 1)]).unwrap_err(),
            HypermatchError::ConflictingFixedPairs {
                i1: 0,
                j1: 1,
                i2: 1,
                j2: 1
            }
        );
        let r = power_iteration_with_fixed(&p, &params, &[]).unwrap();
        assert_eq!(r, power_iteration(&p, &params));
    }

    #[test]
    fn tolerance_zero_runs_all_iterations() {
        let t = SparseTensor::new(2, 2, 2, vec![0, 3, 1, 2], vec![1.0, 0.5]).unwrap();
        let params = PowerIterationParams {
            tolerance: 0.0,
            max_iterations: 7,
            ..Default::default()
        };
        let r = power_iteration(&MatchingProblem::from_tensor(t), &params);
        assert_eq!(r.iterations, 7);
        assert_eq!(r.scores.len(), 8);
        assert!(!r.converged);
    }
}
