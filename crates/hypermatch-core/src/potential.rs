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
