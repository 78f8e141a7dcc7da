//! Sparse higher-order potential tensors from tuple features: sampling,
//! nearest-neighbour retrieval and Gaussian scoring.

use std::collections::HashSet;

use rand::{RngExt, SeedableRng};
use rayon::prelude::*;

use crate::retrieval::k_nearest;
use crate::tensor::check_space;
use crate::{
    DuplicatePolicy, HypermatchError, ItemFeatures, Real, SparseTensor, SparseTensorBuilder,
    TupleFeatures,
};

/// Parameters of [`HigherOrderPotentialBuilder`].
///
/// # Example
///
/// ```
/// let p = hypermatch_core::HigherOrderPotentialParams { n_sampled_tuples: 400, ..Default::default() };
/// assert_eq!(p.k_nearest, 300);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HigherOrderPotentialParams {
    /// Number `m` of set-1 tuples sampled (distinct, sorted item sets);
    /// all of them if there are fewer (default 2000, the paper's `50 n` for `n = 40`).
    pub n_sampled_tuples: usize,
    /// Number `k` of nearest set-2 tuples retrieved per set-1 tuple
    /// (default 300); capped by the number of set-2 tuples.
    pub k_nearest: usize,
    /// Seed of the sampling (default 0).
    pub seed: u64,
    /// Cap on the number of ordered set-2 tuples indexed (default 250,000).
    /// If all `C(n2, d) * d!` ordered tuples of distinct items fit, all are
    /// enumerated; otherwise `cap / d!` item sets are sampled and indexed in
    /// all their `d!` orderings.
    pub max_set2_tuples: usize,
}

impl Default for HigherOrderPotentialParams {
    fn default() -> Self {
        Self {
            n_sampled_tuples: 2000,
            k_nearest: 300,
            seed: 0,
            max_set2_tuples: 250_000,
        }
    }
}

/// The sparse potential tensor built by [`HigherOrderPotentialBuilder::build`]
/// with the data of its construction.
///
/// # Example
///
/// ```
/// use hypermatch_core::{higher_order_potential, FnTupleFeatures, HigherOrderPotentialParams};
///
/// let f = FnTupleFeatures::new(2, 1, 4, |t: &[usize], o: &mut [f64]| o[0] = (t[0] * t[1]) as f64);
/// let params = HigherOrderPotentialParams { k_nearest: 2, ..Default::default() };
/// let p = higher_order_potential::<f32>(&f, &f, &params)?;
/// assert_eq!((p.n_set1_tuples, p.n_set2_tuples), (6, 12));
/// assert!(p.set2_enumerated && p.gammas[0] > 0.0);
/// assert!(p.tensor.nnz() <= 6 * 2);
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct HigherOrderPotential<T> {
    /// The order-`d` tensor over `n1 x n2` candidates.
    pub tensor: SparseTensor<T>,
    /// The `gamma` of every potential: `gammas[0]` for the retrieval
    /// potential, then one per [`with_potential`](HigherOrderPotentialBuilder::with_potential)
    /// or [`with_item_potential`](HigherOrderPotentialBuilder::with_item_potential)
    /// in call order.
    pub gammas: Vec<f64>,
    /// Number of set-1 tuples sampled.
    pub n_set1_tuples: usize,
    /// Number of ordered set-2 tuples indexed.
    pub n_set2_tuples: usize,
    /// Whether all ordered set-2 tuples of distinct items were indexed
    /// (otherwise a sample, see [`HigherOrderPotentialParams::max_set2_tuples`]).
    pub set2_enumerated: bool,
}

struct Term<'a> {
    weight: f64,
    set1: &'a dyn TupleFeatures,
    set2: &'a dyn TupleFeatures,
}

struct ItemTerm<'a> {
    weight: f64,
    set1: &'a dyn ItemFeatures,
    set2: &'a dyn ItemFeatures,
}

enum Extra<'a> {
    Tuple(Term<'a>),
    Item(ItemTerm<'a>),
}

/// Builds a sparse order-`d` affinity tensor from tuple features, following
/// Duchenne et al. (2011) and Remil et al. (2018):
///
/// 1. sample `m` tuples of set 1: distinct item sets, each sorted
///    increasingly (`i < j < k`), seeded;
/// 2. index the ordered tuples of set 2 (all `d!` orderings of every item
///    set, enumerated or sampled, see
///    [`HigherOrderPotentialParams::max_set2_tuples`]) by their retrieval
///    features, in a kd-tree (kiddo) for dimensions 1 to 4 and by an exact
///    blocked scan beyond;
/// 3. for each set-1 tuple `(i_1, ..., i_d)` retrieve the `k` ordered set-2
///    tuples `(j_1, ..., j_d)` of nearest features; each pair gives the
///    entry of candidates `(i_1, j_1), ..., (i_d, j_d)` (the retrieved
///    ordering says which item matches which, so a triangle can match
///    another in all its orderings);
/// 4. value = `w_0 exp(-gamma_0 ||f1 - f2||^2)` plus, for every extra
///    potential added by [`with_potential`](Self::with_potential) or
///    [`with_item_potential`](Self::with_item_potential),
///    `w_p exp(-gamma_p ||g1 - g2||^2)` evaluated on the same retrieved pairs,
///    where each `gamma = 1 / mean squared distance` over the retrieved pairs
///    (1 if that mean is 0);
/// 5. duplicate entries (equal candidate sets) are merged, keeping the
///    largest value.
///
/// Remil et al.'s `H = alpha G + beta P`: `G` the geodesic triangle feature
/// `(d_ij, d_jk, d_ki)` used for retrieval with weight `alpha`, `P` the
/// concatenation of the three ESF descriptors of the ordered tuple, added by
/// `with_item_potential(beta, ..)` from per-point descriptors (or, equivalently
/// but slower, by `with_potential(beta, ..)` with the concatenation as a
/// tuple feature).
///
/// # Example
///
/// ```
/// use hypermatch_core::{FnTupleFeatures, HigherOrderPotentialBuilder, HigherOrderPotentialParams};
///
/// // items on a line; set 2 is set 1 shifted, in reverse order
/// let x1 = [0.0, 1.0, 3.0, 7.0, 8.5];
/// let x2: Vec<f64> = x1.iter().rev().map(|v| v + 10.0).collect();
/// let gaps = |x: Vec<f64>| FnTupleFeatures::new(3, 2, 5, move |t: &[usize], o: &mut [f64]| {
///     o[0] = x[t[1]] - x[t[0]];
///     o[1] = x[t[2]] - x[t[1]];
/// });
/// let (g1, g2) = (gaps(x1.to_vec()), gaps(x2.clone()));
/// let params = HigherOrderPotentialParams { k_nearest: 1, ..Default::default() };
/// let pot = HigherOrderPotentialBuilder::new(&g1, &g2, params)
///     .weight(1.0)
///     .build::<f64>()?;
/// // every one of the C(5,3) = 10 triples retrieves its exact counterpart
/// assert_eq!((pot.n_set1_tuples, pot.tensor.nnz()), (10, 10));
/// assert!(pot.set2_enumerated && pot.n_set2_tuples == 60);
/// let (e, v) = pot.tensor.entry(0); // triple {0, 1, 2} -> {4, 3, 2}
/// assert_eq!(e, &[4, 5 + 3, 10 + 2]);
/// assert_eq!(v, 1.0);
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
pub struct HigherOrderPotentialBuilder<'a> {
    params: HigherOrderPotentialParams,
    retrieval: Term<'a>,
    extra: Vec<Extra<'a>>,
}

impl<'a> HigherOrderPotentialBuilder<'a> {
    /// Starts a builder whose retrieval potential compares `set1` and `set2`
    /// features (weight 1 unless changed by [`weight`](Self::weight)).
    ///
    /// ```
    /// use hypermatch_core::{FnTupleFeatures, HigherOrderPotentialBuilder};
    /// let f = FnTupleFeatures::new(1, 1, 3, |t: &[usize], o: &mut [f64]| o[0] = t[0] as f64);
    /// let b = HigherOrderPotentialBuilder::new(&f, &f, Default::default());
    /// assert_eq!(b.build::<f32>()?.tensor.order(), 1);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    pub fn new(
        set1: &'a impl TupleFeatures,
        set2: &'a impl TupleFeatures,
        params: HigherOrderPotentialParams,
    ) -> Self {
        Self {
            params,
            retrieval: Term {
                weight: 1.0,
                set1,
                set2,
            },
            extra: Vec::new(),
        }
    }

    /// Sets the weight (`alpha`) of the retrieval potential.
    ///
    /// ```
    /// use hypermatch_core::{FnTupleFeatures, HigherOrderPotentialBuilder};
    /// let f = FnTupleFeatures::new(1, 1, 2, |t: &[usize], o: &mut [f64]| o[0] = t[0] as f64);
    /// let p = HigherOrderPotentialBuilder::new(&f, &f, Default::default()).weight(0.5).build::<f64>()?;
    /// assert!(p.tensor.values().iter().all(|&v| v <= 0.5));
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    #[must_use]
    pub fn weight(mut self, weight: f64) -> Self {
        self.retrieval.weight = weight;
        self
    }

    /// Adds a potential scored only on the retrieved pairs, with weight
    /// `weight` (`beta`) and its own `gamma` by the mean rule. Its features
    /// may have any dimension (e.g. 1920 for three 640-bin ESF descriptors).
    ///
    /// ```
    /// use hypermatch_core::{FnTupleFeatures, HigherOrderPotentialBuilder};
    /// let f = FnTupleFeatures::new(1, 1, 2, |t: &[usize], o: &mut [f64]| o[0] = t[0] as f64);
    /// let g = FnTupleFeatures::new(1, 6, 2, |t: &[usize], o: &mut [f64]| o.fill(t[0] as f64));
    /// let p = HigherOrderPotentialBuilder::new(&f, &f, Default::default())
    ///     .weight(0.7)
    ///     .with_potential(0.3, &g, &g)
    ///     .build::<f64>()?;
    /// assert_eq!(p.gammas.len(), 2);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    #[must_use]
    pub fn with_potential(
        mut self,
        weight: f64,
        set1: &'a impl TupleFeatures,
        set2: &'a impl TupleFeatures,
    ) -> Self {
        self.extra.push(Extra::Tuple(Term { weight, set1, set2 }));
        self
    }

    /// Adds a potential whose tuple feature is the concatenation of per-item
    /// features (the paper's prior `P` on ESF descriptors), scored on the
    /// retrieved pairs with weight `weight` and its own `gamma`, exactly as
    /// [`with_potential`](Self::with_potential) with the concatenated
    /// tuple feature would, but from the `n1 x n2` item distances computed
    /// once (O(n1 n2 D) instead of O(m k d D)).
    ///
    /// ```
    /// use hypermatch_core::{DenseItemFeatures, FnTupleFeatures, HigherOrderPotentialBuilder};
    /// let f = FnTupleFeatures::new(2, 1, 3, |t: &[usize], o: &mut [f64]| o[0] = t[1] as f64 - t[0] as f64);
    /// let e = DenseItemFeatures::new(vec![0.0, 1.0, 5.0], 1);
    /// let p = HigherOrderPotentialBuilder::new(&f, &f, Default::default())
    ///     .weight(0.5)
    ///     .with_item_potential(0.5, &e, &e)
    ///     .build::<f64>()?;
    /// assert_eq!(p.gammas.len(), 2);
    /// # Ok::<(), hypermatch_core::HypermatchError>(())
    /// ```
    #[must_use]
    pub fn with_item_potential(
        mut self,
        weight: f64,
        set1: &'a impl ItemFeatures,
        set2: &'a impl ItemFeatures,
    ) -> Self {
        self.extra
            .push(Extra::Item(ItemTerm { weight, set1, set2 }));
        self
    }

    /// Samples, retrieves and scores; see the type's documentation.
    ///
    /// # Errors
    /// [`HypermatchError::OrderMismatch`], [`HypermatchError::ItemCountMismatch`],
    /// [`HypermatchError::DimensionMismatch`] (set-1 and set-2 features of a
    /// potential), [`HypermatchError::ZeroOrder`], [`HypermatchError::ZeroDimension`],
    /// [`HypermatchError::TooFewItems`], [`HypermatchError::InvalidAssignmentSpace`],
    /// [`HypermatchError::InvalidParameter`] (zero `m` or `k`, a cap below
    /// `d!`, a negative or non-finite weight), [`HypermatchError::NonFiniteFeature`].
    ///
    /// # Complexity
    /// Feature evaluation O((m + N2) D + m k D_extra), retrieval
    /// O(N2 log N2 + m k log N2) by kd-tree or O(m N2 D) by scan, with N2 the
    /// number of indexed set-2 tuples.
    ///
    /// ```
    /// use hypermatch_core::{FnTupleFeatures, HigherOrderPotentialBuilder, HypermatchError};
    /// let f2 = FnTupleFeatures::new(2, 1, 3, |_: &[usize], o: &mut [f64]| o[0] = 0.0);
    /// let f3 = FnTupleFeatures::new(3, 1, 3, |_: &[usize], o: &mut [f64]| o[0] = 0.0);
    /// let err = HigherOrderPotentialBuilder::new(&f2, &f3, Default::default()).build::<f64>();
    /// assert!(matches!(err, Err(HypermatchError::OrderMismatch { expected: 2, found: 3 })));
    /// ```
    pub fn build<T: Real>(&self) -> Result<HigherOrderPotential<T>, HypermatchError> {
        build_impl(self)
    }
}

/// One-shot form of [`HigherOrderPotentialBuilder`] with a single potential
/// of weight 1.
///
/// # Errors
/// As [`HigherOrderPotentialBuilder::build`].
///
/// # Example
///
/// ```
/// use hypermatch_core::{higher_order_potential, FnTupleFeatures};
/// let f = FnTupleFeatures::new(2, 1, 4, |t: &[usize], o: &mut [f64]| o[0] = t[1] as f64 - t[0] as f64);
/// let p = higher_order_potential::<f64>(&f, &f, &Default::default())?;
/// assert_eq!(p.tensor.order(), 2);
/// assert_eq!(p.n_set1_tuples, 6);
/// # Ok::<(), hypermatch_core::HypermatchError>(())
/// ```
pub fn higher_order_potential<T: Real>(
    set1: &impl TupleFeatures,
    set2: &impl TupleFeatures,
    params: &HigherOrderPotentialParams,
) -> Result<HigherOrderPotential<T>, HypermatchError> {
    HigherOrderPotentialBuilder::new(set1, set2, *params).build()
}

/// The checks every potential shares: item counts equal to `n1` and `n2`,
/// equal feature dimensions on both sides, a finite non-negative weight.
fn check_term(
    items: (usize, usize),
    dimensions: (usize, usize),
    weight: f64,
    (n1, n2): (usize, usize),
) -> Result<(), HypermatchError> {
    if items.0 != n1 {
        return Err(HypermatchError::ItemCountMismatch {
            set: 1,
            expected: n1,
            found: items.0,
        });
    }
    if items.1 != n2 {
        return Err(HypermatchError::ItemCountMismatch {
            set: 2,
            expected: n2,
            found: items.1,
        });
    }
    if dimensions.0 != dimensions.1 {
        return Err(HypermatchError::DimensionMismatch {
            dimension_1: dimensions.0,
            dimension_2: dimensions.1,
        });
    }
    if !(weight.is_finite() && weight >= 0.0) {
        return Err(HypermatchError::InvalidParameter {
            name: "weight",
            reason: "must be finite and non-negative",
        });
    }
    Ok(())
}

fn binomial(n: usize, k: usize) -> u128 {
    let mut c: u128 = 1;
    for i in 0..k as u128 {
        c = c.saturating_mul(n as u128 - i) / (i + 1);
    }
    c
}

/// All sorted `d`-subsets of `0..n`, lexicographic.
fn all_subsets(n: usize, d: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut t: Vec<usize> = (0..d).collect();
    loop {
        out.push(t.clone());
        // advance to the next combination
        let mut l = d;
        loop {
            if l == 0 {
                return out;
            }
            l -= 1;
            if t[l] < n - d + l {
                break;
            }
            if l == 0 {
                return out;
            }
        }
        t[l] += 1;
        for m in l + 1..d {
            t[m] = t[m - 1] + 1;
        }
    }
}

/// `count` distinct sorted `d`-subsets of `0..n` (all of them, lexicographic,
/// if `count >= C(n, d)`), in lexicographic order.
fn sample_subsets(n: usize, d: usize, count: usize, rng: &mut rand_pcg::Pcg64) -> Vec<Vec<usize>> {
    let total = binomial(n, d);
    if count as u128 >= total {
        return all_subsets(n, d);
    }
    let mut chosen: Vec<Vec<usize>> = if total <= 4 * count as u128 {
        // dense: partial Fisher-Yates over the enumeration
        let mut all = all_subsets(n, d);
        for s in 0..count {
            let r = rng.random_range(s..all.len());
            all.swap(s, r);
        }
        all.truncate(count);
        all
    } else {
        // sparse: rejection of repeated sets
        let mut seen = HashSet::with_capacity(count);
        let mut out = Vec::with_capacity(count);
        let mut t = Vec::with_capacity(d);
        while out.len() < count {
            t.clear();
            while t.len() < d {
                let v = rng.random_range(0..n);
                if !t.contains(&v) {
                    t.push(v);
                }
            }
            t.sort_unstable();
            if seen.insert(t.clone()) {
                out.push(t.clone());
            }
        }
        out
    };
    chosen.sort_unstable();
    chosen
}

/// All permutations of `0..d`, lexicographic.
fn permutations(d: usize) -> Vec<Vec<usize>> {
    let mut p: Vec<usize> = (0..d).collect();
    let mut out = vec![p.clone()];
    loop {
        let Some(i) = (1..d).rev().find(|&i| p[i - 1] < p[i]) else {
            return out;
        };
        let j = (i..d)
            .rev()
            .find(|&j| p[j] > p[i - 1])
            .expect("successor exists");
        p.swap(i - 1, j);
        p[i..].reverse();
        out.push(p.clone());
    }
}

/// Evaluates `f` on every tuple (rows of `tuples`, `d` wide) into an
/// `n_tuples x dimension` matrix, checking finiteness.
fn evaluate(
    f: &dyn TupleFeatures,
    tuples: &[usize],
    d: usize,
    set: usize,
) -> Result<Vec<f64>, HypermatchError> {
    let dim = f.dimension();
    let mut out = vec![0.0; tuples.len() / d * dim];
    out.par_chunks_mut(dim)
        .zip(tuples.par_chunks(d))
        .for_each(|(o, t)| f.features(t, o));
    if let Some(k) = out.iter().position(|v| !v.is_finite()) {
        let t = k / dim;
        return Err(HypermatchError::NonFiniteFeature {
            set,
            tuple: tuples[t * d..(t + 1) * d].to_vec(),
            component: k % dim,
        });
    }
    Ok(out)
}

fn gamma_of(sq: &[f64]) -> f64 {
    let mean = sq.iter().sum::<f64>() / sq.len().max(1) as f64;
    if mean > 0.0 && mean.is_finite() {
        1.0 / mean
    } else {
        1.0
    }
}

fn validate(b: &HigherOrderPotentialBuilder<'_>) -> Result<(usize, usize, usize), HypermatchError> {
    let r = &b.retrieval;
    let d = r.set1.order();
    if d == 0 {
        return Err(HypermatchError::ZeroOrder);
    }
    let (n1, n2) = (r.set1.n_items(), r.set2.n_items());
    let tuple_terms = b.extra.iter().filter_map(|e| match e {
        Extra::Tuple(t) => Some(t),
        Extra::Item(_) => None,
    });
    for t in b.extra.iter().filter_map(|e| match e {
        Extra::Item(t) => Some(t),
        Extra::Tuple(_) => None,
    }) {
        if t.set1.dimension() == 0 || t.set2.dimension() == 0 {
            return Err(HypermatchError::ZeroDimension);
        }
        check_term(
            (t.set1.n_items(), t.set2.n_items()),
            (t.set1.dimension(), t.set2.dimension()),
            t.weight,
            (n1, n2),
        )?;
    }
    for t in std::iter::once(r).chain(tuple_terms) {
        for s in [t.set1, t.set2] {
            if s.order() != d {
                return Err(HypermatchError::OrderMismatch {
                    expected: d,
                    found: s.order(),
                });
            }
            if s.dimension() == 0 {
                return Err(HypermatchError::ZeroDimension);
            }
        }
        check_term(
            (t.set1.n_items(), t.set2.n_items()),
            (t.set1.dimension(), t.set2.dimension()),
            t.weight,
            (n1, n2),
        )?;
    }
    if n1 < d {
        return Err(HypermatchError::TooFewItems {
            set: 1,
            n_items: n1,
            order: d,
        });
    }
    if n2 < d {
        return Err(HypermatchError::TooFewItems {
            set: 2,
            n_items: n2,
            order: d,
        });
    }
    check_space(n1, n2)?;
    let p = &b.params;
    if p.n_sampled_tuples == 0 {
        return Err(HypermatchError::InvalidParameter {
            name: "n_sampled_tuples",
            reason: "must be at least 1",
        });
    }
    if p.k_nearest == 0 {
        return Err(HypermatchError::InvalidParameter {
            name: "k_nearest",
            reason: "must be at least 1",
        });
    }
    let fact = (1..=d as u128)
        .try_fold(1u128, u128::checked_mul)
        .unwrap_or(u128::MAX);
    if fact > p.max_set2_tuples as u128 || p.max_set2_tuples > u32::MAX as usize {
        return Err(HypermatchError::InvalidParameter {
            name: "max_set2_tuples",
            reason: "must be at least d! and below 2^32",
        });
    }
    Ok((d, n1, n2))
}

fn build_impl<T: Real>(
    b: &HigherOrderPotentialBuilder<'_>,
) -> Result<HigherOrderPotential<T>, HypermatchError> {
    let (d, n1, n2) = validate(b)?;
    let p = &b.params;
    let mut rng = rand_pcg::Pcg64::seed_from_u64(p.seed);

    // set-1 tuples: sorted item sets
    let set1: Vec<usize> = sample_subsets(n1, d, p.n_sampled_tuples, &mut rng).concat();
    let m = set1.len() / d;

    // set-2 tuples: every ordering of enumerated or sampled item sets
    let perms = permutations(d);
    let n_perm = perms.len() as u128;
    let enumerated = binomial(n2, d).saturating_mul(n_perm) <= p.max_set2_tuples as u128;
    let subsets2 = if enumerated {
        all_subsets(n2, d)
    } else {
        sample_subsets(n2, d, p.max_set2_tuples / perms.len(), &mut rng)
    };
    let mut set2 = Vec::with_capacity(subsets2.len() * perms.len() * d);
    for s in &subsets2 {
        for q in &perms {
            set2.extend(q.iter().map(|&l| s[l]));
        }
    }
    let n_set2 = set2.len() / d;

    // retrieval
    let r = &b.retrieval;
    let dim = r.set1.dimension();
    let f1 = evaluate(r.set1, &set1, d, 1)?;
    let f2 = evaluate(r.set2, &set2, d, 2)?;
    let k = p.k_nearest.min(n_set2);
    let nn = k_nearest(&f2, &f1, dim, k);
    let sq0: Vec<f64> = nn.iter().map(|&(_, s)| s).collect();
    let mut gammas = vec![gamma_of(&sq0)];
    let mut values: Vec<f64> = sq0
        .iter()
        .map(|&s| r.weight * (-gammas[0] * s).exp())
        .collect();

    // extra potentials on the retrieved pairs
    for extra in &b.extra {
        let t = match extra {
            Extra::Tuple(t) => t,
            Extra::Item(t) => {
                let sq = item_potential_distances(t, &set1, &set2, &nn, d, k, n1, n2)?;
                let g = gamma_of(&sq);
                gammas.push(g);
                for (v, &s) in values.iter_mut().zip(&sq) {
                    *v += t.weight * (-g * s).exp();
                }
                continue;
            }
        };
        let dim_e = t.set1.dimension();
        let g1 = evaluate(t.set1, &set1, d, 1)?;
        let mut sq = vec![0.0f64; m * k];
        let failure = sq
            .par_chunks_mut(k)
            .zip(nn.par_chunks(k))
            .zip(g1.par_chunks(dim_e))
            .map(|((sq, hits), g1)| {
                let mut g2 = vec![0.0; dim_e];
                for (s, &(idx, _)) in sq.iter_mut().zip(hits) {
                    let tuple = &set2[idx as usize * d..(idx as usize + 1) * d];
                    t.set2.features(tuple, &mut g2);
                    if let Some(c) = g2.iter().position(|v| !v.is_finite()) {
                        return Some((tuple.to_vec(), c));
                    }
                    *s = g1.iter().zip(&g2).map(|(a, b)| (a - b) * (a - b)).sum();
                }
                None
            })
            .find_first(Option::is_some)
            .flatten();
        if let Some((tuple, component)) = failure {
            return Err(HypermatchError::NonFiniteFeature {
                set: 2,
                tuple,
                component,
            });
        }
        let g = gamma_of(&sq);
        gammas.push(g);
        for (v, &s) in values.iter_mut().zip(&sq) {
            *v += t.weight * (-g * s).exp();
        }
    }

    // entries: candidate (t1[l], t2[l]) for every position l
    let mut builder = SparseTensorBuilder::<T>::new(d, n1, n2)?;
    let mut cand = vec![0usize; d];
    for q in 0..m {
        let t1 = &set1[q * d..(q + 1) * d];
        for h in 0..k {
            let (idx, _) = nn[q * k + h];
            let t2 = &set2[idx as usize * d..(idx as usize + 1) * d];
            for l in 0..d {
                cand[l] = t1[l] * n2 + t2[l];
            }
            let v = T::from_f64(values[q * k + h]).unwrap_or_else(T::zero);
            builder.push_candidates(&cand, v)?;
        }
    }
    Ok(HigherOrderPotential {
        tensor: builder.build(DuplicatePolicy::Max),
        gammas,
        n_set1_tuples: m,
        n_set2_tuples: n_set2,
        set2_enumerated: enumerated,
    })
}

/// Squared distances of the concatenated item features of every retrieved
/// pair, from the `n1 x n2` item distance matrix.
fn item_potential_distances(
    t: &ItemTerm<'_>,
    set1: &[usize],
    set2: &[usize],
    nn: &[(u32, f64)],
    d: usize,
    k: usize,
    n1: usize,
    n2: usize,
) -> Result<Vec<f64>, HypermatchError> {
    let dim = t.set1.dimension();
    let items = |f: &dyn ItemFeatures, n: usize, set: usize| -> Result<Vec<f64>, HypermatchError> {
        let mut e = vec![0.0; n * dim];
        e.par_chunks_mut(dim)
            .enumerate()
            .for_each(|(i, o)| f.features(i, o));
        match e.iter().position(|v| !v.is_finite()) {
            Some(p) => Err(HypermatchError::NonFiniteFeature {
                set,
                tuple: vec![p / dim],
                component: p % dim,
            }),
            None => Ok(e),
        }
    };
    let e1 = items(t.set1, n1, 1)?;
    let e2 = items(t.set2, n2, 2)?;
    let mut item_sq = vec![0.0; n1 * n2];
    item_sq
        .par_chunks_mut(n2)
        .zip(e1.par_chunks(dim))
        .for_each(|(row, a)| {
            for (o, b) in row.iter_mut().zip(e2.chunks_exact(dim)) {
                *o = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
            }
        });
    let m = set1.len() / d;
    let mut sq = vec![0.0; m * k];
    sq.par_chunks_mut(k)
        .zip(nn.par_chunks(k))
        .zip(set1.par_chunks(d))
        .for_each(|((sq, hits), t1)| {
            for (s, &(idx, _)) in sq.iter_mut().zip(hits) {
                let t2 = &set2[idx as usize * d..(idx as usize + 1) * d];
                *s = t1.iter().zip(t2).map(|(&i, &j)| item_sq[i * n2 + j]).sum();
            }
        });
    Ok(sq)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsets_and_permutations() {
        assert_eq!(all_subsets(5, 3).len(), 10);
        assert_eq!(all_subsets(4, 4), vec![vec![0, 1, 2, 3]]);
        assert_eq!(permutations(3).len(), 6);
        assert_eq!(permutations(1), vec![vec![0]]);
        assert_eq!(binomial(40, 3), 9880);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
        for (n, count) in [(40, 2000), (40, 9000), (200, 500)] {
            let s = sample_subsets(n, 3, count, &mut rng);
            assert_eq!(s.len(), count);
            let set: HashSet<_> = s.iter().collect();
            assert_eq!(set.len(), count);
            assert!(s.iter().all(|t| t[0] < t[1] && t[1] < t[2] && t[2] < n));
        }
    }

    #[test]
    fn item_potential_equals_concatenated_tuple_potential() {
        let pos1: Vec<f64> = (0..9).map(|i| (i * i) as f64 * 0.1).collect();
        let pos2: Vec<f64> = (0..11).map(|i| (i * 7 % 11) as f64 * 0.8).collect();
        let desc =
            |n: usize, s: f64| -> Vec<f64> { (0..n * 4).map(|k| ((k as f64) * s).sin()).collect() };
        let (e1, e2) = (desc(9, 0.37), desc(11, 0.53));
        let geo = |p: &[f64]| {
            let p = p.to_vec();
            crate::FnTupleFeatures::new(3, 2, p.len(), move |t: &[usize], o: &mut [f64]| {
                o[0] = p[t[1]] - p[t[0]];
                o[1] = p[t[2]] - p[t[1]];
            })
        };
        let concat = |e: &[f64]| {
            let e = e.to_vec();
            crate::FnTupleFeatures::new(3, 12, e.len() / 4, move |t: &[usize], o: &mut [f64]| {
                for (c, &i) in o.chunks_exact_mut(4).zip(t) {
                    c.copy_from_slice(&e[i * 4..i * 4 + 4]);
                }
            })
        };
        let (g1, g2) = (geo(&pos1), geo(&pos2));
        let (c1, c2) = (concat(&e1), concat(&e2));
        let (i1, i2) = (
            crate::DenseItemFeatures::new(e1.clone(), 4),
            crate::DenseItemFeatures::new(e2.clone(), 4),
        );
        let params = HigherOrderPotentialParams {
            n_sampled_tuples: 40,
            k_nearest: 20,
            ..Default::default()
        };
        let a = HigherOrderPotentialBuilder::new(&g1, &g2, params)
            .weight(0.6)
            .with_potential(0.4, &c1, &c2)
            .build::<f64>()
            .unwrap();
        let b = HigherOrderPotentialBuilder::new(&g1, &g2, params)
            .weight(0.6)
            .with_item_potential(0.4, &i1, &i2)
            .build::<f64>()
            .unwrap();
        assert_eq!(a.tensor.indices(), b.tensor.indices());
        assert!((a.gammas[1] - b.gammas[1]).abs() < 1e-12 * a.gammas[1]);
        for (x, y) in a.tensor.values().iter().zip(b.tensor.values()) {
            // same sums of 12 squares, grouped differently
            assert!((x - y).abs() < 1e-12);
        }
    }

    #[test]
    fn sampled_set2_when_over_cap() {
        let f = crate::FnTupleFeatures::new(3, 3, 30, |t: &[usize], o: &mut [f64]| {
            for (o, &v) in o.iter_mut().zip(t) {
                *o = v as f64;
            }
        });
        let params = HigherOrderPotentialParams {
            n_sampled_tuples: 50,
            k_nearest: 1,
            max_set2_tuples: 600,
            seed: 3,
        };
        let p = HigherOrderPotentialBuilder::new(&f, &f, params)
            .build::<f64>()
            .unwrap();
        assert!(!p.set2_enumerated);
        assert_eq!(p.n_set2_tuples, 600);
        assert_eq!(p.n_set1_tuples, 50);
    }
}
