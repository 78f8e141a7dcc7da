//! The potentials of Remil et al. 2018 as [`TupleFeatures`] of a shape's
//! feature points, and the trait that lets users plug in their own.
//!
//! A potential describes every ordered triple `(i, j, k)` of feature points of
//! one shape by a feature vector; the tensor builder of hypermatch-core scores
//! a source triple against a target triple by `exp(-gamma ||f1 - f2||^2)`.
//! The ordering matters: the retrieved target ordering says which point
//! matches which, so features must depend on the order consistently.

use crate::PreparedShape;
use hypermatch_core::{ItemFeatures, TupleFeatures};

/// What a [`ShapePotential`] describes: ordered triples directly, or single
/// feature points whose vectors are concatenated over a triple.
pub enum PotentialFeatures<'a> {
    /// Features of ordered triples.
    Triples(Box<dyn TupleFeatures + 'a>),
    /// Features of single points; a triple's feature is their concatenation.
    Points(Box<dyn ItemFeatures + 'a>),
}

/// A potential over triples of feature points, built from a [`PreparedShape`].
///
/// Object safe, so a configuration-driven pipeline can hold
/// `Box<dyn ShapePotential>`; see `examples/custom_potential.rs` for one
/// written outside the crate.
///
/// # Example
/// ```
/// use hypermatch_core::FnTupleFeatures;
/// use shape_corr::{PotentialFeatures, PreparedShape, ShapePotential};
///
/// /// Compares the heat kernel signature of the three points.
/// struct HksTriples;
///
/// impl ShapePotential for HksTriples {
///     fn name(&self) -> &'static str { "hks" }
///     fn features<'a>(&self, shape: &'a PreparedShape) -> PotentialFeatures<'a> {
///         let n = shape.feature_points.len();
///         PotentialFeatures::Triples(Box::new(FnTupleFeatures::new(3, 3, n, move |t: &[usize], out: &mut [f64]| {
///             for (o, &i) in out.iter_mut().zip(t) {
///                 *o = shape.feature_hks[i];
///             }
///         })))
///     }
/// }
/// let potential: Box<dyn ShapePotential> = Box::new(HksTriples);
/// assert_eq!(potential.name(), "hks");
/// ```
pub trait ShapePotential: Send + Sync {
    /// A short name, used in reports.
    fn name(&self) -> &str;
    /// The features of `shape`'s feature points or of their ordered triples.
    /// A potential that retrieves candidates (see
    /// [`crate::Matcher::with_retrieval_potential`]) must describe triples.
    fn features<'a>(&self, shape: &'a PreparedShape) -> PotentialFeatures<'a>;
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

/// The prior potential's features: one descriptor per feature point (a
/// 640-bin ESF histogram in the paper). A triple is described by the
/// concatenation of its three points' descriptors; as item features the
/// builder compares them point by point, which costs one `n1 x n2` distance
/// table instead of a 1,920-value distance per retrieved pair.
///
/// # Example
/// ```
/// use hypermatch_core::ItemFeatures;
/// use shape_corr::PointDescriptors;
/// let descriptors = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
/// let features = PointDescriptors::new(&descriptors);
/// let mut f = [0.0; 2];
/// features.features(1, &mut f);
/// assert_eq!((f, features.dimension()), ([0.0, 1.0], 2));
/// ```
#[derive(Debug, Clone, Copy)]
pub struct PointDescriptors<'a> {
    descriptors: &'a [Vec<f64>],
    length: usize,
}

impl<'a> PointDescriptors<'a> {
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

impl ItemFeatures for PointDescriptors<'_> {
    fn dimension(&self) -> usize {
        self.length
    }
    fn n_items(&self) -> usize {
        self.descriptors.len()
    }
    fn features(&self, item: usize, out: &mut [f64]) {
        out.copy_from_slice(&self.descriptors[item]);
    }
}

/// The orientation potential: triple `(i, j, k)` is described by the mean,
/// over its three corners `a` (with `b`, `c` the next corners in cyclic
/// order), of `n_a . (u_ab x u_ac)`: the sine of the angle at `a` between the
/// geodesic directions towards `b` and towards `c`, signed by the surface
/// normal `n_a`.
///
/// The geodesic and ESF potentials are blind to reflection, so on a
/// left-right symmetric shape a mirrored map scores as well as the true one.
/// Geodesic directions and the sign of their angle are intrinsic (bending
/// keeps them), while mirroring reverses the sign, so comparing this feature
/// breaks the tie.
///
/// # Example
/// ```
/// use hypermatch_core::TupleFeatures;
/// use shape_corr::OrientedTriangles;
/// // three points of the plane z = 0 at the corners of a right triangle:
/// // directions from each corner towards the two others
/// let (e1, e2) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
/// let s = std::f64::consts::FRAC_1_SQRT_2;
/// let directions = [
///     [0.0; 3], e1, e2,
///     [-1.0, 0.0, 0.0], [0.0; 3], [-s, s, 0.0],
///     [0.0, -1.0, 0.0], [s, -s, 0.0], [0.0; 3],
/// ];
/// let normals = [[0.0, 0.0, 1.0]; 3];
/// let features = OrientedTriangles::new(&directions, &normals);
/// let (mut f, mut g) = ([0.0], [0.0]);
/// features.features(&[0, 1, 2], &mut f);
/// features.features(&[0, 2, 1], &mut g);
/// assert!(f[0] > 0.5 && (f[0] + g[0]).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct OrientedTriangles<'a> {
    directions: &'a [[f64; 3]],
    normals: &'a [[f64; 3]],
    distances: Option<(&'a [f64], f64)>,
}

impl<'a> OrientedTriangles<'a> {
    /// Wraps the row-major `n x n` unit directions (entry `a * n + b`: at
    /// point `a` towards point `b`) and the `n` unit normals.
    ///
    /// # Panics
    /// If `directions.len() != normals.len()^2`.
    pub fn new(directions: &'a [[f64; 3]], normals: &'a [[f64; 3]]) -> Self {
        assert_eq!(
            directions.len(),
            normals.len() * normals.len(),
            "one direction per ordered pair of points"
        );
        Self {
            directions,
            normals,
            distances: None,
        }
    }

    /// Counts a corner only when both of its sides are shorter than `radius`
    /// in the row-major `n x n` `distances`: the geodesic direction towards a
    /// far point is ambiguous where two paths are almost equally short (around
    /// a limb or the torso) and may flip between poses.
    ///
    /// # Panics
    /// If `distances` is not `n x n`.
    #[must_use]
    pub fn local(mut self, distances: &'a [f64], radius: f64) -> Self {
        assert_eq!(
            distances.len(),
            self.directions.len(),
            "distances must be n x n"
        );
        self.distances = Some((distances, radius));
        self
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
        self.normals.len()
    }
    fn features(&self, t: &[usize], out: &mut [f64]) {
        let n = self.normals.len();
        let mut sum = 0.0;
        for corner in 0..3 {
            let (a, b, c) = (t[corner], t[(corner + 1) % 3], t[(corner + 2) % 3]);
            if let Some((d, radius)) = self.distances
                && (d[a * n + b] > radius || d[a * n + c] > radius)
            {
                continue;
            }
            let (u, v, m) = (
                self.directions[a * n + b],
                self.directions[a * n + c],
                self.normals[a],
            );
            let cross = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            sum += cross[0] * m[0] + cross[1] * m[1] + cross[2] * m[2];
        }
        out[0] = sum / 3.0;
    }
}

/// [`ShapePotential`] of [`GeodesicTriangles`] (the paper's `G`).
#[derive(Debug, Clone, Copy, Default)]
pub struct GeodesicPotential;

impl ShapePotential for GeodesicPotential {
    fn name(&self) -> &'static str {
        "geodesic"
    }
    fn features<'a>(&self, shape: &'a PreparedShape) -> PotentialFeatures<'a> {
        PotentialFeatures::Triples(Box::new(GeodesicTriangles::new(
            &shape.feature_distances,
            shape.feature_points.len(),
        )))
    }
}

/// [`ShapePotential`] of [`PointDescriptors`] over the ESF descriptors of the
/// feature points (the paper's prior `P`).
#[derive(Debug, Clone, Copy, Default)]
pub struct EsfPriorPotential;

impl ShapePotential for EsfPriorPotential {
    fn name(&self) -> &'static str {
        "esf-prior"
    }
    fn features<'a>(&self, shape: &'a PreparedShape) -> PotentialFeatures<'a> {
        PotentialFeatures::Points(Box::new(PointDescriptors::new(&shape.feature_descriptors)))
    }
}

/// [`ShapePotential`] of [`OrientedTriangles`], counting corners whose sides
/// are shorter than `radius` (normalised geodesic distance).
#[derive(Debug, Clone, Copy)]
pub struct OrientationPotential {
    /// Longest side (in units of `sqrt(area)`) of a corner that counts.
    pub radius: f64,
}

impl Default for OrientationPotential {
    fn default() -> Self {
        Self { radius: 1.0 }
    }
}

impl ShapePotential for OrientationPotential {
    fn name(&self) -> &'static str {
        "orientation"
    }
    fn features<'a>(&self, shape: &'a PreparedShape) -> PotentialFeatures<'a> {
        if shape.feature_chirality.is_empty() {
            PotentialFeatures::Triples(Box::new(self.triangles(shape)))
        } else {
            PotentialFeatures::Triples(Box::new(ChiralTriangles::new(
                &shape.feature_chirality,
                shape.feature_points.len(),
            )))
        }
    }
}

/// Ordered triples described by their heat kernel chirality
/// ([`shape_features::heat_kernel_chirality`]): positive for a
/// counter-clockwise triple, negative for a clockwise one, so a mirrored
/// triple scores against the true one.
///
/// # Example
/// ```
/// use hypermatch_core::TupleFeatures;
/// use shape_corr::ChiralTriangles;
/// // two points and a third: chirality 1 for (0, 1, 2), antisymmetric
/// let mut chi = vec![0.0; 27];
/// for (t, sign) in [([0, 1, 2], 1.0), ([1, 2, 0], 1.0), ([2, 0, 1], 1.0), ([1, 0, 2], -1.0), ([0, 2, 1], -1.0), ([2, 1, 0], -1.0)] {
///     chi[(t[0] * 3 + t[1]) * 3 + t[2]] = sign;
/// }
/// let features = ChiralTriangles::new(&chi, 3);
/// let mut f = [0.0];
/// features.features(&[2, 1, 0], &mut f);
/// assert_eq!(f, [-1.0]);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct ChiralTriangles<'a> {
    chirality: &'a [f64],
    n: usize,
}

impl<'a> ChiralTriangles<'a> {
    /// Wraps `n^3` chirality values, entry `(a * n + b) * n + c`.
    ///
    /// # Panics
    /// If `chirality.len() != n^3`.
    pub fn new(chirality: &'a [f64], n: usize) -> Self {
        assert_eq!(chirality.len(), n * n * n, "chirality must be n x n x n");
        Self { chirality, n }
    }
}

impl TupleFeatures for ChiralTriangles<'_> {
    fn order(&self) -> usize {
        3
    }
    fn dimension(&self) -> usize {
        1
    }
    fn n_items(&self) -> usize {
        self.n
    }
    fn features(&self, t: &[usize], out: &mut [f64]) {
        out[0] = self.chirality[(t[0] * self.n + t[1]) * self.n + t[2]];
    }
}

impl OrientationPotential {
    fn triangles(self, shape: &PreparedShape) -> OrientedTriangles<'_> {
        OrientedTriangles::new(&shape.feature_directions, &shape.feature_normals)
            .local(&shape.feature_distances, self.radius)
    }
}
