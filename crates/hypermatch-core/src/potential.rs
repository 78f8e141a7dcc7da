//! Pluggable tuple potentials: feature vectors of d-tuples of items.

/// Describes ordered `d`-tuples of the items of one set by feature vectors.
///
/// Implement it once per set (set 1 and set 2 usually share a type built
/// from each set's data). Two tuples, one from each set, are similar when
/// their features are close in Euclidean distance; the builder
/// [`HigherOrderPotentialBuilder`](crate::HigherOrderPotentialBuilder)
/// scores them `exp(-gamma ||f1 - f2||^2)`. The feature of an ordered tuple
/// must depend on the order of its items consistently on both sides (e.g.
/// the triangle of distances `(d_ij, d_jk, d_ki)` of `(i, j, k)`), because
/// the retrieved ordering of a set-2 tuple defines which item matches which.
///
/// The trait is object safe: `Box<dyn TupleFeatures>` and
/// `&dyn TupleFeatures` implement it too. It requires `Sync` because
/// features are evaluated on rayon's pool.
///
/// # Example
///
/// ```
/// use hypermatch_core::TupleFeatures;
///
/// /// Pairwise feature of points on a line: the signed difference.
/// struct Gaps(Vec<f64>);
///
/// impl TupleFeatures for Gaps {
///     fn order(&self) -> usize { 2 }
///     fn dimension(&self) -> usize { 1 }
///     fn n_items(&self) -> usize { self.0.len() }
///     fn features(&self, tuple: &[usize], out: &mut [f64]) {
///         out[0] = self.0[tuple[1]] - self.0[tuple[0]];
///     }
/// }
///
/// let boxed: Box<dyn TupleFeatures> = Box::new(Gaps(vec![0.0, 2.5, 4.0]));
/// let mut f = [0.0];
/// boxed.features(&[2, 1], &mut f);
/// assert_eq!(f, [-1.5]);
/// ```
pub trait TupleFeatures: Sync {
    /// Tuple order `d >= 1`.
    fn order(&self) -> usize;
    /// Length of a feature vector (>= 1).
    fn dimension(&self) -> usize;
    /// Number of items of the set; tuples hold distinct indices below it.
    fn n_items(&self) -> usize;
    /// Writes the feature vector of the ordered `tuple` (`order()` distinct
    /// item indices) into `out` (`dimension()` long). Values must be finite.
    fn features(&self, tuple: &[usize], out: &mut [f64]);
}

impl<F: TupleFeatures + ?Sized> TupleFeatures for &F {
    fn order(&self) -> usize {
        (**self).order()
    }
    fn dimension(&self) -> usize {
        (**self).dimension()
    }
    fn n_items(&self) -> usize {
        (**self).n_items()
    }
    fn features(&self, tuple: &[usize], out: &mut [f64]) {
        (**self).features(tuple, out);
    }
}

impl<F: TupleFeatures + ?Sized> TupleFeatures for Box<F> {
    fn order(&self) -> usize {
        (**self).order()
    }
    fn dimension(&self) -> usize {
        (**self).dimension()
    }
    fn n_items(&self) -> usize {
        (**self).n_items()
    }
    fn features(&self, tuple: &[usize], out: &mut [f64]) {
        (**self).features(tuple, out);
    }
}

/// [`TupleFeatures`] from a closure `Fn(&[usize], &mut [f64])`.
///
/// # Example
///
/// ```
/// use hypermatch_core::{FnTupleFeatures, TupleFeatures};
///
/// let x = [0.0f64, 1.0, 3.0];
/// // order 2, 1-D feature: |x_i - x_j|
/// let f = FnTupleFeatures::new(2, 1, x.len(), |t: &[usize], out: &mut [f64]| {
///     out[0] = (x[t[0]] - x[t[1]]).abs();
/// });
/// let mut out = [0.0];
/// f.features(&[0, 2], &mut out);
/// assert_eq!(out, [3.0]);
/// assert_eq!((f.order(), f.dimension(), f.n_items()), (2, 1, 3));
/// ```
#[derive(Debug, Clone, Copy)]
pub struct FnTupleFeatures<F> {
    order: usize,
    dimension: usize,
    n_items: usize,
    f: F,
}

impl<F: Fn(&[usize], &mut [f64])> FnTupleFeatures<F> {
    /// Wraps `f` as features of `order`-tuples of `n_items` items, each
    /// `dimension` long.
    ///
    /// ```
    /// let f = hypermatch_core::FnTupleFeatures::new(1, 1, 4, |t: &[usize], o: &mut [f64]| o[0] = t[0] as f64);
    /// # use hypermatch_core::TupleFeatures;
    /// assert_eq!(f.n_items(), 4);
    /// ```
    pub fn new(order: usize, dimension: usize, n_items: usize, f: F) -> Self {
        Self {
            order,
            dimension,
            n_items,
            f,
        }
    }
}

impl<F: Fn(&[usize], &mut [f64]) + Sync> TupleFeatures for FnTupleFeatures<F> {
    fn order(&self) -> usize {
        self.order
    }
    fn dimension(&self) -> usize {
        self.dimension
    }
    fn n_items(&self) -> usize {
        self.n_items
    }
    fn features(&self, tuple: &[usize], out: &mut [f64]) {
        (self.f)(tuple, out);
    }
}

/// Describes every item of one set by a feature vector; the feature of an
/// ordered tuple `(i_1, ..., i_d)` is the concatenation of its items'
/// vectors (e.g. three 640-bin ESF descriptors, Remil et al. 2018).
///
/// Equivalent to a [`TupleFeatures`] returning that concatenation, but
/// [`HigherOrderPotentialBuilder::with_item_potential`](crate::HigherOrderPotentialBuilder::with_item_potential)
/// exploits `||g1 - g2||^2 = sum over l of ||e1(i_l) - e2(j_l)||^2`: it
/// computes the `n1 x n2` item distances once instead of one long distance
/// per retrieved tuple pair. Object safe; `Box<dyn ItemFeatures>` and
/// `&dyn ItemFeatures` implement it too.
///
/// # Example
///
/// ```
/// use hypermatch_core::ItemFeatures;
///
/// struct Heights(Vec<f64>);
/// impl ItemFeatures for Heights {
///     fn dimension(&self) -> usize { 1 }
///     fn n_items(&self) -> usize { self.0.len() }
///     fn features(&self, item: usize, out: &mut [f64]) { out[0] = self.0[item]; }
/// }
///
/// let h: Box<dyn ItemFeatures> = Box::new(Heights(vec![1.0, 2.0]));
/// let mut out = [0.0];
/// h.features(1, &mut out);
/// assert_eq!((out[0], h.n_items()), (2.0, 2));
/// ```
pub trait ItemFeatures: Sync {
    /// Length of an item's feature vector (>= 1).
    fn dimension(&self) -> usize;
    /// Number of items of the set.
    fn n_items(&self) -> usize;
    /// Writes the feature vector of `item` into `out` (`dimension()` long).
    /// Values must be finite.
    fn features(&self, item: usize, out: &mut [f64]);
}

impl<F: ItemFeatures + ?Sized> ItemFeatures for &F {
    fn dimension(&self) -> usize {
        (**self).dimension()
    }
    fn n_items(&self) -> usize {
        (**self).n_items()
    }
    fn features(&self, item: usize, out: &mut [f64]) {
        (**self).features(item, out);
    }
}

impl<F: ItemFeatures + ?Sized> ItemFeatures for Box<F> {
    fn dimension(&self) -> usize {
        (**self).dimension()
    }
    fn n_items(&self) -> usize {
        (**self).n_items()
    }
    fn features(&self, item: usize, out: &mut [f64]) {
        (**self).features(item, out);
    }
}

/// [`ItemFeatures`] from a row-major `n_items x dimension` matrix.
///
/// # Example
///
/// ```
/// use hypermatch_core::{DenseItemFeatures, ItemFeatures};
///
/// let f = DenseItemFeatures::new(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 3);
/// let mut out = [0.0; 3];
/// f.features(1, &mut out);
/// assert_eq!(out, [4.0, 5.0, 6.0]);
/// assert_eq!(f.n_items(), 2);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct DenseItemFeatures {
    data: Vec<f64>,
    dimension: usize,
}

impl DenseItemFeatures {
    /// Wraps `data` (`n_items * dimension`, row-major).
    ///
    /// # Panics
    /// If `dimension == 0` or `data.len()` is not a multiple of it.
    ///
    /// ```
    /// let f = hypermatch_core::DenseItemFeatures::new(vec![0.5; 8], 4);
    /// # use hypermatch_core::ItemFeatures;
    /// assert_eq!(f.dimension(), 4);
    /// ```
    pub fn new(data: Vec<f64>, dimension: usize) -> Self {
        assert!(
            dimension > 0 && data.len().is_multiple_of(dimension),
            "data must hold n_items rows of dimension > 0"
        );
        Self { data, dimension }
    }
}

impl ItemFeatures for DenseItemFeatures {
    fn dimension(&self) -> usize {
        self.dimension
    }
    fn n_items(&self) -> usize {
        self.data.len() / self.dimension
    }
    fn features(&self, item: usize, out: &mut [f64]) {
        out.copy_from_slice(&self.data[item * self.dimension..(item + 1) * self.dimension]);
    }
}
