//! The potentials of Remil et al. 2018 as [`TupleFeatures`] of a shape's
//! feature points, and the trait that lets users plug in their own.
//!
//! A potential describes every ordered triple `(i, j, k)` of feature points of
//! one shape by a feature vector; the tensor builder of hypermatch-core scores
//! a source triple against a target triple by `exp(-gamma ||f1 - f2||^2)`.
//! The ordering matters: the retrieved target ordering says which point
//! matches which, so features must depend on the order consistently.

use crate::PreparedShape;
use hypermatch_core::TupleFeatures;

/// A potential over triples of feature points, built from a [`PreparedShape`].
///
/// Object safe, so a configuration-driven pipeline can hold
/// `Box<dyn ShapePotential>`; see `examples/custom_potential.rs` for one
/// written outside the crate.
///
/// # Example
/// ```
/// use hypermatch_core::{FnTupleFeatures, TupleFeatures};
/// use shape_corr::{PreparedShape, ShapePotential};
///
/// /// Compares the heat kernel signature of the three points.
/// struct HksTriples;
///
/// impl ShapePotential for HksTriples {
///     fn name(&self) -> &'static str { "hks" }
///     fn features<'a>(&self, shape: &'a PreparedShape) -> Box<dyn TupleFeatures + 'a> {
///         let n = shape.feature_points.len();
///         Box::new(FnTupleFeatures::new(3, 3, n, move |t: &[usize], out: &mut [f64]| {
///             for (o, &i) in out.iter_mut().zip(t) {
///                 *o = shape.feature_hks[i];
///             }
///         }))
///     }
/// }
/// let potential: Box<dyn ShapePotential> = Box::new(HksTriples);
/// assert_eq!(potential.name(), "hks");
/// ```
pub trait ShapePotential: Send + Sync {
    /// A short name, used in reports.
    fn name(&self) -> &str;
    /// The feature vectors of ordered triples of `shape`'s feature points.
    fn features<'a>(&self, shape: &'a PreparedShape) -> Box<dyn TupleFeatures + 'a>;
}

/// The geodesic potential: triple `(i, j, k)` is described by
/// `(d_ij, d_jk, d_ki)`, geodesic distances normalised by `sqrt(area)`.
///
/// # Example
/// ```
/// use hypermatch_core::TupleFeatures;
/// use shape_corr::GeodesicTriangles;
/// // three points at mutual distances 1, 2, 3 (row-major 3 x 3 matrix)
/// let d = [0.0, 1.0, 3.0, 1.0, 0.0, 2.0, 3.0, 2.0, 0.0];
/// let features = GeodesicTriangles::new(&d, 3);
/// let mut f = [0.0; 3];
/// features.features(&[0, 1, 2], &mut f);
/// assert_eq!(f, [1.0, 2.0, 3.0]);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct GeodesicTriangles<'a> {
    distances: &'a [f64],
    n: usize,
}

impl<'a> GeodesicTriangles<'a> {
    /// Wraps a row-major `n x n` matrix of normalised geodesic distances.
    ///
    /// # Panics
    /// If `distances.len() != n * n`.
    pub fn new(distances: &'a [f64], n: usize) -> Self {
        assert_eq!(distances.len(), n * n, "distance matrix must be n x n");
        Self { distances, n }
    }
}

impl TupleFeatures for GeodesicTriangles<'_> {
    fn order(&self) -> usize {
        3
    }
    fn dimension(&self) -> usize {
        3
    }
    fn n_items(&self) -> usize {
        self.n
    }
    fn features(&self, t: &[usize], out: &mut [f64]) {
        let d = |a: usize, b: usize| self.distances[a * self.n + b];
        out[0] = d(t[0], t[1]);
        out[1] = d(t[1], t[2]);
        out[2] = d(t[2], t[0]);
    }
}

/// The prior potential: triple `(i, j, k)` is described by the concatenation
/// of the three points' descriptors (three 640-bin ESF histograms in the
/// paper, 1,920 values).
///
/// # Example
/// ```
/// use hypermatch_core::TupleFeatures;
/// use shape_corr::DescriptorTriples;
/// let descriptors = vec![vec![1.0, 0.0], vec![0.0, 1.0], vec![0.5, 0.5]];
/// let features = DescriptorTriples::new(&descriptors);
/// let mut f = [0.0; 6];
/// features.features(&[2, 0, 1], &mut f);
/// assert_eq!(f, [0.5, 0.5, 1.0, 0.0, 0.0, 1.0]);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct DescriptorTriples<'a> {
    descriptors: &'a [Vec<f64>],
    length: usize,
}

impl<'a> DescriptorTriples<'a> {
    /// Wraps one descriptor per feature point, all of the same length.
    ///
    /// # Panics
    /// If the descriptors are empty or differ in length.
    pub fn new(descriptors: &'a [Vec<f64>]) -> Self {
        let length = descriptors.first().map_or(0, Vec::len);
        assert!(length > 0, "descriptors must be non-empty");
        assert!(
            descriptors.iter().all(|d| d.len() == length),
            "descriptors must have equal lengths"
        );
        Self {
            descriptors,
            length,
        }
    }
}

impl TupleFeatures for DescriptorTriples<'_> {
    fn order(&self) -> usize {
        3
    }
    fn dimension(&self) -> usize {
        3 * self.length
    }
    fn n_items(&self) -> usize {
        self.descriptors.len()
    }
    fn features(&self, t: &[usize], out: &mut [f64]) {
        for (chunk, &i) in out.chunks_exact_mut(self.length).zip(t) {
            chunk.copy_from_slice(&self.descriptors[i]);
        }
    }
}

/// The orientation potential: triple `(i, j, k)` is described by the sine of
/// its signed angle at `i` about the mean surface normal,
/// `((p_j - p_i) x (p_k - p_i)) . n / (|p_j - p_i| |p_k - p_i|)` with `n` the
/// normalised sum of the three vertex normals.
///
/// The geodesic and ESF potentials are blind to reflection, so on a
/// left-right symmetric shape a mirrored map scores as well as the true one.
/// Mirroring reverses the sign of this feature, so comparing it breaks the
/// tie. It is extrinsic, hence reliable on the triangles that bending does
/// not fold, and is meant as a weak term beside the geodesic one.
///
/// # Example
/// ```
/// use hypermatch_core::TupleFeatures;
/// use shape_corr::OrientedTriangles;
/// let positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
/// let normals = [[0.0, 0.0, 1.0]; 3];
/// let features = OrientedTriangles::new(&positions, &normals);
/// let (mut f, mut g) = ([0.0], [0.0]);
/// features.features(&[0, 1, 2], &mut f);
/// features.features(&[0, 2, 1], &mut g);
/// assert!((f[0] - 1.0).abs() < 1e-12 && (g[0] + 1.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct OrientedTriangles<'a> {
    positions: &'a [[f64; 3]],
    normals: &'a [[f64; 3]],
}

impl<'a> OrientedTriangles<'a> {
    /// Wraps the positions and unit normals of the feature points.
    ///
    /// # Panics
    /// If the two slices differ in length.
    pub fn new(positions: &'a [[f64; 3]], normals: &'a [[f64; 3]]) -> Self {
        assert_eq!(positions.len(), normals.len(), "one normal per point");
        Self { positions, normals }
    }
}

impl TupleFeatures for OrientedTriangles<'_> {
    fn order(&self) -> usize {
        3
    }
    fn dimension(&self) -> usize {
        1
    }
    fn n_items(&self) -> usize {
        self.positions.len()
    }
    fn features(&self, t: &[usize], out: &mut [f64]) {
        let p = |a: usize| self.positions[t[a]];
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let (u, v) = (sub(p(1), p(0)), sub(p(2), p(0)));
        let c = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let mut n = [0.0; 3];
        for &i in t {
            for (nk, ck) in n.iter_mut().zip(self.normals[i]) {
                *nk += ck;
            }
        }
        let len = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        let denominator = len(u) * len(v) * len(n);
        out[0] = if denominator > 0.0 {
            (c[0] * n[0] + c[1] * n[1] + c[2] * n[2]) / denominator
        } else {
            0.0
        };
    }
}

/// [`ShapePotential`] of [`GeodesicTriangles`] (the paper's `G`).
#[derive(Debug, Clone, Copy, Default)]
pub struct GeodesicPotential;

impl ShapePotential for GeodesicPotential {
    fn name(&self) -> &'static str {
        "geodesic"
    }
    fn features<'a>(&self, shape: &'a PreparedShape) -> Box<dyn TupleFeatures + 'a> {
        Box::new(GeodesicTriangles::new(
            &shape.feature_distances,
            shape.feature_points.len(),
        ))
    }
}

/// [`ShapePotential`] of [`DescriptorTriples`] over the ESF descriptors of the
/// feature points (the paper's prior `P`).
#[derive(Debug, Clone, Copy, Default)]
pub struct EsfPriorPotential;

impl ShapePotential for EsfPriorPotential {
    fn name(&self) -> &'static str {
        "esf-prior"
    }
    fn features<'a>(&self, shape: &'a PreparedShape) -> Box<dyn TupleFeatures + 'a> {
        Box::new(DescriptorTriples::new(&shape.feature_descriptors))
    }
}

/// [`ShapePotential`] of [`OrientedTriangles`].
#[derive(Debug, Clone, Copy, Default)]
pub struct OrientationPotential;

impl ShapePotential for OrientationPotential {
    fn name(&self) -> &'static str {
        "orientation"
    }
    fn features<'a>(&self, shape: &'a PreparedShape) -> Box<dyn TupleFeatures + 'a> {
        Box::new(OrientedTriangles::new(
            &shape.feature_positions,
            &shape.feature_normals,
        ))
    }
}
