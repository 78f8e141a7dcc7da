//! Incremental, validating construction of a [`SparseTensor`].

use super::storage::{check_space, check_value};
use crate::{HypermatchError, Real, SparseTensor};
use rayon::prelude::*;

/// What [`SparseTensorBuilder::build`] does with entries whose candidate
/// tuples are equal up to ordering (they are the same term of the symmetric
/// tensor).
///
/// # Example
///
/// ```
/// use hypermatch_core::{DuplicatePolicy, SparseTensorBuilder};
///
/// let mut b = SparseTensorBuilder::<f64>::new(1, 1, 1)?;
/// b.push(&[(0, 0)], 1.0)?;
/// b.push(&[(0, 0)], 2.0)?;
/// assert_eq!(b.clone().build(DuplicatePolicy::Keep).values(), &[1.0, 2.0]);
/// assert_eq!(b.clone().build(DuplicatePolicy::Sum).values(), &[3.0]);
/// assert_eq!(b.build(DuplicatePolicy::Max).values(), &[2.0]);
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DuplicatePolicy {
    /// Keep every entry as pushed (duplicates add up in the objective).
    Keep,
    /// Merge duplicates into one entry holding the sum of their values.
    Sum,
    /// Merge duplicates into one entry holding the largest value.
    #[default]
    Max,
}

/// Collects tensor entries one at a time, validating each.
///
/// # Example
///
/// ```
/// use hypermatch_core::{DuplicatePolicy, SparseTensorBuilder};
///
/// let mut b = SparseTensorBuilder::<f64>::new(2, 2, 2)?;
/// b.push(&[(0, 0), (1, 1)], 1.0)?;
/// b.push(&[(1, 1), (0, 0)], 3.0)?; // the same symmetric term
/// let t = b.build(DuplicatePolicy::Max);
/// assert_eq!(t.nnz(), 1);
/// assert_eq!(t.entry(0), (&[0u32, 3][..], 3.0));
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
#[derive(Debug, Clone)]
pub struct SparseTensorBuilder<T> {
    order: usize,
    n1: usize,
    n2: usize,
    indices: Vec<u32>,
    values: Vec<T>,
}

impl<T: Real> SparseTensorBuilder<T> {
    /// Starts an empty tensor of the given order over `n1 x n2` candidates.
    ///
    /// # Errors
    /// [`HypermatchError::ZeroOrder`], [`HypermatchError::InvalidAssignmentSpace`].
    ///
    /// ```
    /// let b = hypermatch_core::SparseTensorBuilder::<f32>::new(3, 4, 5)?;
    /// assert!(b.is_empty());
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn new(order: usize, n1: usize, n2: usize) -> Result<Self, HypermatchError> {
        if order == 0 {
            return Err(HypermatchError::ZeroOrder);
        }
        check_space(n1, n2)?;
        Ok(Self {
            order,
            n1,
            n2,
            indices: Vec::new(),
            values: Vec::new(),
        })
    }

    /// Adds an entry given as `order` item pairs `(i, j)`.
    ///
    /// # Errors
    /// [`HypermatchError::TupleLengthMismatch`], [`HypermatchError::ItemOutOfRange`],
    /// [`HypermatchError::InvalidValue`]; nothing is added on error.
    ///
    /// ```
    /// let mut b = hypermatch_core::SparseTensorBuilder::<f64>::new(1, 2, 2)?;
    /// assert!(b.push(&[(2, 0)], 1.0).is_err());
    /// b.push(&[(1, 0)], 1.0)?;
    /// assert_eq!(b.len(), 1);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn push(&mut self, pairs: &[(usize, usize)], value: T) -> Result<(), HypermatchError> {
        if pairs.len() != self.order {
            return Err(HypermatchError::TupleLengthMismatch {
                expected: self.order,
                found: pairs.len(),
            });
        }
        check_value(self.values.len(), value)?;
        for &(i, j) in pairs {
            if i >= self.n1 || j >= self.n2 {
                return Err(HypermatchError::ItemOutOfRange {
                    i,
                    j,
                    n1: self.n1,
                    n2: self.n2,
                });
            }
        }
        self.indices
            .extend(pairs.iter().map(|&(i, j)| (i * self.n2 + j) as u32));
        self.values.push(value);
        Ok(())
    }

    /// Adds an entry given as `order` flat candidate indices `i * n2 + j`.
    ///
    /// # Errors
    /// [`HypermatchError::TupleLengthMismatch`], [`HypermatchError::CandidateOutOfRange`],
    /// [`HypermatchError::InvalidValue`]; nothing is added on error.
    ///
    /// ```
    /// let mut b = hypermatch_core::SparseTensorBuilder::<f64>::new(2, 2, 2)?;
    /// b.push_candidates(&[0, 3], 0.5)?;
    /// assert!(b.push_candidates(&[0, 4], 0.5).is_err());
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn push_candidates(
        &mut self,
        candidates: &[usize],
        value: T,
    ) -> Result<(), HypermatchError> {
        if candidates.len() != self.order {
            return Err(HypermatchError::TupleLengthMismatch {
                expected: self.order,
                found: candidates.len(),
            });
        }
        let entry = self.values.len();
        check_value(entry, value)?;
        let n = self.n1 * self.n2;
        if let Some(&a) = candidates.iter().find(|&&a| a >= n) {
            return Err(HypermatchError::CandidateOutOfRange {
                entry,
                candidate: a,
                n_candidates: n,
            });
        }
        self.indices.extend(candidates.iter().map(|&a| a as u32));
        self.values.push(value);
        Ok(())
    }

    /// Number of entries pushed so far.
    ///
    /// ```
    /// let b = hypermatch_core::SparseTensorBuilder::<f64>::new(2, 2, 2)?;
    /// assert_eq!(b.len(), 0);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether no entry was pushed.
    ///
    /// ```
    /// let b = hypermatch_core::SparseTensorBuilder::<f64>::new(2, 2, 2)?;
    /// assert!(b.is_empty());
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Finishes the tensor. Unless the policy is [`DuplicatePolicy::Keep`],
    /// the candidates of every entry are sorted (harmless: the tensor is
    /// symmetric) and duplicates merged into the position of their first
    /// occurrence; entries otherwise keep the order they were pushed in.
    ///
    /// # Complexity
    /// O(nnz log nnz * order) for merging policies, O(1) for `Keep`.
    ///
    /// ```
    /// use hypermatch_core::{DuplicatePolicy, SparseTensorBuilder};
    ///
    /// let mut b = SparseTensorBuilder::<f64>::new(1, 1, 2)?;
    /// b.push(&[(0, 1)], 1.0)?;
    /// b.push(&[(0, 1)], 2.0)?;
    /// assert_eq!(b.clone().build(DuplicatePolicy::Sum).values(), &[3.0]);
    /// assert_eq!(b.build(DuplicatePolicy::Keep).nnz(), 2);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn build(self, policy: DuplicatePolicy) -> SparseTensor<T> {
        let Self {
            order,
            n1,
            n2,
            mut indices,
            values,
        } = self;
        if policy == DuplicatePolicy::Keep || values.is_empty() {
            return SparseTensor::from_parts_unchecked(order, n1, n2, indices, values);
        }
        for e in indices.chunks_exact_mut(order) {
            e.sort_unstable();
        }
        let key = |k: u32| &indices[k as usize * order..(k as usize + 1) * order];
        let perm = sorted_by_tuple(&indices, order, n1 * n2);
        // one group per distinct tuple: (first position pushed, merged value)
        let mut groups: Vec<(u32, T)> = Vec::with_capacity(values.len());
        let mut previous: Option<u32> = None;
        for &k in &perm {
            let v = values[k as usize];
            match (previous, groups.last_mut()) {
                (Some(p), Some(last)) if key(p) == key(k) => {
                    last.1 = match policy {
                        DuplicatePolicy::Sum => last.1 + v,
                        _ => last.1.max(v),
                    };
                }
                _ => groups.push((k, v)),
            }
            previous = Some(k);
        }
        // back to the order of first insertion: sorted entries would make
        // consecutive entries share a candidate, which serialises the
        // read-modify-write of the contraction (2.5x slower, measured)
        groups.sort_unstable_by_key(|g| g.0);
        let mut out_idx: Vec<u32> = Vec::with_capacity(groups.len() * order);
        let mut out_val: Vec<T> = Vec::with_capacity(groups.len());
        for &(k, v) in &groups {
            out_idx.extend_from_slice(key(k));
            out_val.push(v);
        }
        SparseTensor::from_parts_unchecked(order, n1, n2, out_idx, out_val)
    }
}

/// Entry positions `0..nnz` sorted by their (sorted) candidate tuple, ties by
/// position. When a tuple and its position fit in 128 bits (order 3 with up
/// to 2^32 candidates) they are packed into one integer key and sorted in
/// parallel, about 5x faster than comparing slices; otherwise the slices are
/// compared. Both give the same order.
fn sorted_by_tuple(indices: &[u32], order: usize, n_candidates: usize) -> Vec<u32> {
    let n = indices.len() / order.max(1);
    let bits = (usize::BITS - n_candidates.saturating_sub(1).leading_zeros()).max(1) as usize;
    if order * bits + 32 <= 128 {
        let mut keys: Vec<u128> = indices
            .par_chunks_exact(order)
            .enumerate()
            .map(|(k, tuple)| {
                let packed = tuple
                    .iter()
                    .fold(0u128, |acc, &c| (acc << bits) | u128::from(c));
                (packed << 32) | k as u128
            })
            .collect();
        keys.par_sort_unstable();
        return keys.iter().map(|&key| key as u32).collect();
    }
    let key = |k: u32| &indices[k as usize * order..(k as usize + 1) * order];
    let mut perm: Vec<u32> = (0..n as u32).collect();
    perm.sort_unstable_by(|&a, &b| key(a).cmp(key(b)).then(a.cmp(&b)));
    perm
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merging_keeps_first_insertion_order() {
        let mut b = SparseTensorBuilder::<f64>::new(2, 3, 3).unwrap();
        b.push_candidates(&[8, 1], 1.0).unwrap();
        b.push_candidates(&[0, 4], 2.0).unwrap();
        b.push_candidates(&[1, 8], 5.0).unwrap();
        b.push_candidates(&[2, 3], 0.5).unwrap();
        let t = b.clone().build(DuplicatePolicy::Max);
        assert_eq!(t.indices(), &[1, 8, 0, 4, 2, 3]);
        assert_eq!(t.values(), &[5.0, 2.0, 0.5]);
        let t = b.build(DuplicatePolicy::Sum);
        assert_eq!(t.values(), &[6.0, 2.0, 0.5]);
    }

    #[test]
    fn packed_and_slice_sorts_agree() {
        // Order 3 over 50 candidates packs; order 5 over 2^26 candidates
        // (5 x 26 + 32 bits) does not; both must give (tuple, position) order.
        let mut state = 7u64;
        let mut next = |n: usize| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            ((state >> 33) % n as u64) as u32
        };
        for (order, n_candidates) in [(3, 50), (5, 1 << 26)] {
            let mut indices: Vec<u32> = (0..order * 2000)
                .map(|_| next(n_candidates.min(7)))
                .collect();
            for e in indices.chunks_exact_mut(order) {
                e.sort_unstable();
            }
            let key = |k: u32| &indices[k as usize * order..(k as usize + 1) * order];
            let mut expected: Vec<u32> = (0..2000).collect();
            expected.sort_by(|&a, &b| key(a).cmp(key(b)).then(a.cmp(&b)));
            assert_eq!(sorted_by_tuple(&indices, order, n_candidates), expected);
        }
    }
}
