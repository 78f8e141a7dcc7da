//! Discrete ascent: improves a one-to-one assignment on the objective of a
//! matching problem by repeated linear assignment on its gradient.

use crate::power_iteration::check_one_to_one;
use crate::{HypermatchError, MatchingProblem, Objective, Parallelism, Real, hungarian};

/// An assignment improved by [`discrete_ascent`].
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteAscent<T> {
    /// Matches `(item of set 1, item of set 2)`, one-to-one, by item of set 1.
    pub pairs: Vec<(usize, usize)>,
    /// The objective [`MatchingProblem::score`] of `pairs` (as a 0/1 matrix).
    pub score: T,
    /// The objective of the starting assignment.
    pub start_score: T,
    /// Rounds that raised the objective (0: the start was kept).
    pub rounds: usize,
}

/// Improves the one-to-one assignment `start` on the objective of
/// `problem` by discrete ascent.
///
/// With the 0/1 matrix `x` of the current matches, the gradient
/// `g = sum over terms of weight * H_t(., x, ..., x)` scores every candidate
/// `(i, j)` by the entries it would complete with the other matches; the
/// maximum-weight assignment of `g` ([`hungarian`]) replaces the matches if
/// its objective is higher, for at most `max_rounds` rounds, and the ascent
/// stops at the first round that does not raise it. The objective never
/// decreases.
///
/// Why: the discretisation of a relaxed solution (the Hungarian assignment
/// of [`crate::power_iteration`]'s iterate) is not a maximum of the
/// discrete objective; a few rounds of this ascent usually raise it. It is
/// the block-coordinate step of Nguyen, Gautier and Hein, "A flexible
/// tensor block coordinate ascent scheme for hypergraph matching" (CVPR
/// 2015), taken with all arguments equal and kept only when it helps.
///
/// # Errors
/// [`HypermatchError::ItemOutOfRange`] for a pair outside the assignment
/// space; [`HypermatchError::ConflictingFixedPairs`] if two pairs of
/// `start` share an item.
///
/// # Complexity
/// O(rounds * (sum of nnz * d + assignment)), the assignment O(n1^2 n2).
///
/// # Example
///
/// ```
/// use hypermatch_core::{discrete_ascent, DuplicatePolicy, MatchingProblem, Parallelism,
///     SparseTensorBuilder};
///
/// // Pairwise agreement of the swap (0 -> 1, 1 -> 0) with item 2 kept, and a
/// // weaker one of the identity: started from the identity, one round
/// // reaches the swap.
/// let mut b = SparseTensorBuilder::<f64>::new(2, 3, 3)?;
/// b.push(&[(0, 1), (2, 2)], 1.0)?;
/// b.push(&[(1, 0), (2, 2)], 1.0)?;
/// b.push(&[(0, 0), (1, 1)], 0.5)?;
/// let problem = MatchingProblem::from_tensor(b.build(DuplicatePolicy::Max));
/// let a = discrete_ascent(&problem, &[(0, 0), (1, 1), (2, 2)], 10, Parallelism::Serial)?;
/// assert_eq!(a.pairs, vec![(0, 1), (1, 0), (2, 2)]);
/// assert!(a.score > a.start_score);
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
pub fn discrete_ascent<T: Real>(
    problem: &MatchingProblem<T>,
    start: &[(usize, usize)],
    max_rounds: usize,
    parallelism: Parallelism,
) -> Result<DiscreteAscent<T>, HypermatchError> {
    let (n1, n2) = (problem.n1(), problem.n2());
    check_one_to_one(start, n1, n2)?;
    let mut pairs = start.to_vec();
    pairs.sort_unstable();
    let mut x = indicator(&pairs, n1, n2);
    let start_score = problem.score(&x);
    let mut score = start_score;
    let mut rounds = 0;
    // Ties of the assignment can alternate; a rise below this is none.
    let rise = T::one() + T::from_f64(1e-12).unwrap_or_else(T::epsilon);
    while rounds < max_rounds {
        let mut gradient = vec![T::zero(); n1 * n2];
        for (weight, tensor) in problem.terms() {
            for (g, v) in gradient.iter_mut().zip(tensor.contract(&x, parallelism)) {
                *g = *g + *weight * v;
            }
        }
        let next = hungarian(&gradient, n1, n2, Objective::Maximize)?.pairs();
        let next_x = indicator(&next, n1, n2);
        let next_score = problem.score(&next_x);
        if next_score <= score * rise {
            break;
        }
        (pairs, x, score) = (next, next_x, next_score);
        rounds += 1;
    }
    Ok(DiscreteAscent {
        pairs,
        score,
        start_score,
        rounds,
    })
}

/// The `n1 x n2` row-major 0/1 matrix of `pairs`.
fn indicator<T: Real>(pairs: &[(usize, usize)], n1: usize, n2: usize) -> Vec<T> {
    let mut x = vec![T::zero(); n1 * n2];
    for &(i, j) in pairs {
        x[i * n2 + j] = T::one();
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DuplicatePolicy, SparseTensorBuilder};

    /// The third-order problem of a planted permutation of `n` items: every
    /// triple of items supports its planted image with weight 1 and, with
    /// weight 0.4, the image under the planted permutation composed with a
    /// cyclic shift (a decoy).
    fn planted(n: usize, planted: &[usize]) -> MatchingProblem<f64> {
        let mut b = SparseTensorBuilder::new(3, n, n).unwrap();
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    let t = [i, j, k];
                    let truth: Vec<_> = t.iter().map(|&a| (a, planted[a])).collect();
                    b.push(&truth, 1.0).unwrap();
                    let decoy: Vec<_> = t.iter().map(|&a| (a, planted[(a + 1) % n])).collect();
                    b.push(&decoy, 0.4).unwrap();
                }
            }
        }
        MatchingProblem::from_tensor(b.build(DuplicatePolicy::Max))
    }

    fn score_of(problem: &MatchingProblem<f64>, pairs: &[(usize, usize)]) -> f64 {
        problem.score(&indicator(pairs, problem.n1(), problem.n2()))
    }

    /// Every permutation of `0..n`, by Heap's algorithm.
    fn permutations(n: usize) -> Vec<Vec<usize>> {
        fn heap(k: usize, p: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
            if k <= 1 {
                out.push(p.clone());
                return;
            }
            for i in 0..k {
                heap(k - 1, p, out);
                let swap = if k.is_multiple_of(2) { i } else { 0 };
                p.swap(swap, k - 1);
            }
        }
        let mut out = Vec::new();
        heap(n, &mut (0..n).collect(), &mut out);
        out
    }

    #[test]
    fn recovers_a_planted_permutation_from_half_wrong_matches() {
        let truth = [3, 0, 5, 1, 4, 2, 6];
        let n = truth.len();
        let problem = planted(n, &truth);
        // Three items right, four sent to one another's images.
        let start = [(0, 3), (1, 0), (2, 5), (3, 4), (4, 1), (5, 6), (6, 2)];
        let a = discrete_ascent(&problem, &start, 10, Parallelism::Serial).unwrap();
        let expected: Vec<_> = truth.iter().copied().enumerate().collect();
        assert_eq!(a.pairs, expected);
        assert!(a.rounds >= 1);
        assert_eq!(a.start_score, score_of(&problem, &start));
        assert_eq!(a.score, score_of(&problem, &expected));
    }

    #[test]
    fn never_lowers_the_objective_and_keeps_the_brute_force_optimum() {
        // A problem whose entries mix a planted permutation and noise: from
        // every start (all 120 permutations) the ascent ends at least as
        // high as it began, and the brute-force optimum is kept as it is.
        let n = 5;
        let truth = [2, 4, 1, 0, 3];
        let mut b = SparseTensorBuilder::new(3, n, n).unwrap();
        let mut state = 7u64;
        let mut noise = || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 33) as f64 / (1u64 << 31) as f64
        };
        for i in 0..n {
            for j in i + 1..n {
                for k in j + 1..n {
                    let t = [i, j, k];
                    b.push(&t.map(|a| (a, truth[a])), 1.0).unwrap();
                    for _ in 0..3 {
                        let images = [noise(), noise(), noise()].map(|u| (u * n as f64) as usize);
                        if images[0] != images[1]
                            && images[1] != images[2]
                            && images[0] != images[2]
                        {
                            let c = [(i, images[0]), (j, images[1]), (k, images[2])];
                            b.push(&c, 0.6 * noise()).unwrap();
                        }
                    }
                }
            }
        }
        let problem = MatchingProblem::from_tensor(b.build(DuplicatePolicy::Max));
        let all = permutations(n);
        let as_pairs =
            |p: &Vec<usize>| -> Vec<(usize, usize)> { p.iter().copied().enumerate().collect() };
        let best = all
            .iter()
            .map(as_pairs)
            .max_by(|a, b| score_of(&problem, a).total_cmp(&score_of(&problem, b)))
            .unwrap();
        let kept = discrete_ascent(&problem, &best, 10, Parallelism::Serial).unwrap();
        assert_eq!(kept.pairs, best);
        assert_eq!(kept.rounds, 0);
        for p in &all {
            let start = as_pairs(p);
            let a = discrete_ascent(&problem, &start, 10, Parallelism::Serial).unwrap();
            assert!(a.score >= a.start_score);
            assert_eq!(a.score, score_of(&problem, &a.pairs));
            // One transposition away from the optimum, the other matches
            // lead back to it.
            let wrong = start.iter().zip(&best).filter(|(a, b)| a != b).count();
            if wrong == 2 {
                assert_eq!(a.pairs, best, "from {start:?}");
            }
        }
    }

    #[test]
    fn serial_and_parallel_contractions_agree() {
        let truth = [1, 2, 3, 4, 5, 6, 7, 0];
        let problem = planted(truth.len(), &truth);
        let start: Vec<_> = (0..truth.len()).map(|i| (i, i)).collect();
        let serial = discrete_ascent(&problem, &start, 10, Parallelism::Serial).unwrap();
        let parallel = discrete_ascent(&problem, &start, 10, Parallelism::Rayon).unwrap();
        assert_eq!(serial.pairs, parallel.pairs);
    }

    #[test]
    fn rejects_pairs_out_of_range_or_sharing_an_item() {
        let problem = planted(4, &[0, 1, 2, 3]);
        let out = discrete_ascent(&problem, &[(0, 4)], 1, Parallelism::Serial);
        assert!(matches!(
            out,
            Err(HypermatchError::ItemOutOfRange { i: 0, j: 4, .. })
        ));
        let shared = discrete_ascent(&problem, &[(0, 1), (2, 1)], 1, Parallelism::Serial);
        assert!(matches!(
            shared,
            Err(HypermatchError::ConflictingFixedPairs {
                i1: 0,
                j1: 1,
                i2: 2,
                j2: 1
            })
        ));
    }

    #[test]
    fn zero_rounds_keep_the_start() {
        let problem = planted(4, &[1, 0, 3, 2]);
        let start = [(0, 0), (1, 1), (2, 2), (3, 3)];
        let a = discrete_ascent(&problem, &start, 0, Parallelism::Serial).unwrap();
        assert_eq!(a.pairs, start.to_vec());
        assert_eq!((a.rounds, a.score), (0, a.start_score));
    }
}
