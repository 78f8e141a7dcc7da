//! How well a point-to-point map preserves local intrinsic geometry.

use super::error::DenseMapError;
use super::orientation::check_p2p;
use super::shape::SpectralShape;
use shape_features::tangent_half_space_area;

/// Heat kernel energy of `p2p_12`: the root mean square (area-weighted over
/// the source) difference between the log heat kernel signature of each
/// source vertex and that of its image, at the smallest time both
/// eigenbases resolve, `t = 4 ln 10 / min(λ_max,1, λ_max,2)` on the
/// unit-area shapes (the smallest time of Sun et al. 2009). Lower is better.
///
/// Why: the signature at small times reflects local curvature (a nose, the
/// toes), so the energy separates a true map from one that swaps front and
/// back, which orientation cannot do; it serves to compare candidate maps of
/// one pair, its absolute value says little. Invariant under uniform scaling
/// (the shapes are unit-area).
///
/// # Errors
/// [`DenseMapError::MapLengthMismatch`] or [`DenseMapError::MapOutOfBounds`];
/// [`DenseMapError::InvalidParameter`] if a shape has no positive eigenvalue.
///
/// Complexity: O((V1 + V2) k) time, O(V1 + V2) memory.
///
/// # Example
/// ```
/// use shape_corr::{SpectralShape, heat_kernel_energy};
/// use shape_features::{icosphere, laplacian_spectrum, SpectrumParams};
/// let sphere = icosphere(3);
/// let spectrum = laplacian_spectrum(&sphere, &SpectrumParams { k: 30, ..Default::default() })?;
/// let shape = SpectralShape::from_spectrum(&sphere, &spectrum)?;
/// let identity: Vec<usize> = (0..sphere.n_vertices()).collect();
/// assert!(heat_kernel_energy(&shape, &shape, &identity)? < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn heat_kernel_energy(
    source: &SpectralShape<'_>,
    target: &SpectralShape<'_>,
    p2p_12: &[usize],
) -> Result<f64, DenseMapError> {
    check_p2p(p2p_12, source.n_vertices(), target.n_vertices())?;
    MapEnergy::heat_kernel(source, target)?.of(p2p_12)
}

/// Vertices from which [`front_back_energy`] estimates the areas in front
/// of the tangent planes (see [`shape_features::tangent_half_space_area`]):
/// all of a mesh of up to 20,000. With at most 3,000 the estimate's noise
/// was enough to turn one SHREC teddy map that all vertices leave alone
/// (docs/benchmarks.md, "Front-back check").
const FRONT_BACK_SAMPLES: usize = 20_000;

/// Front-back energy of `p2p_12`: the root mean square (area-weighted over
/// the source) difference between the share of the area in front of each
/// source vertex's tangent plane and that of its image
/// ([`shape_features::tangent_half_space_area`], from every vertex of a
/// mesh of up to 20,000, else from 10,000-20,000 evenly strided ones).
/// Lower is better.
///
/// Why: the two faces of a thin part (the frame of a pair of glasses) get
/// different values, so the energy tells a map from the same map composed
/// with a half turn that swaps them, where the intrinsic measures and
/// [`orientation_score`](crate::orientation_score) cannot. Invariant under
/// rigid motions, reflections and uniform scaling; not under bending, so
/// only differences well above a few per cent between maps of one pair say
/// something.
///
/// # Errors
/// [`DenseMapError::MapLengthMismatch`] or [`DenseMapError::MapOutOfBounds`].
///
/// Complexity: O((V1 + V2) x min(V, 20,000)) time, O(V1 + V2) memory.
///
/// # Example
/// ```
/// use shape_corr::{SpectralShape, front_back_energy};
/// use shape_features::{laplacian_spectrum, torus, SpectrumParams};
/// let ring = torus(2.0, 0.5, 40, 20);
/// let spectrum = laplacian_spectrum(&ring, &SpectrumParams { k: 10, ..Default::default() })?;
/// let shape = SpectralShape::from_spectrum(&ring, &spectrum)?;
/// let identity: Vec<usize> = (0..ring.n_vertices()).collect();
/// // Turning the tube inside out (vertex (i, j) to (i, j + 10)) takes the
/// // side facing the hole to the outer side.
/// let inside_out: Vec<usize> = identity.iter().map(|&v| v / 20 * 20 + (v % 20 + 10) % 20).collect();
/// assert!(front_back_energy(&shape, &shape, &identity)? < 1e-12);
/// assert!(front_back_energy(&shape, &shape, &inside_out)? > 0.1);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn front_back_energy(
    source: &SpectralShape<'_>,
    target: &SpectralShape<'_>,
    p2p_12: &[usize],
) -> Result<f64, DenseMapError> {
    check_p2p(p2p_12, source.n_vertices(), target.n_vertices())?;
    MapEnergy::front_back(source, target).of(p2p_12)
}

/// Coverage of `p2p_12`: the share of the target's area (its lumped mass)
/// at the vertices that are the image of a source vertex or share a face
/// with one. Higher is better.
///
/// Why: a map that folds a part of the source over another (a half turn of
/// the upper body over the legs, feet sent to the hands) leaves part of the
/// target without preimages, which the heat kernel energy, an average over
/// the source, does not count. The ring around each image lets a coarser
/// source cover a finer target; the value still depends on the two
/// resolutions, so it compares candidate maps of one pair only.
///
/// # Errors
/// [`DenseMapError::MapLengthMismatch`] or [`DenseMapError::MapOutOfBounds`].
///
/// Complexity: O(V1 + F2).
///
/// # Example
/// ```
/// use shape_corr::{SpectralShape, map_coverage};
/// use shape_features::{icosphere, laplacian_spectrum, SpectrumParams};
/// let sphere = icosphere(2);
/// let spectrum = laplacian_spectrum(&sphere, &SpectrumParams { k: 10, ..Default::default() })?;
/// let shape = SpectralShape::from_spectrum(&sphere, &spectrum)?;
/// let identity: Vec<usize> = (0..sphere.n_vertices()).collect();
/// assert!((map_coverage(&shape, &shape, &identity)? - 1.0).abs() < 1e-12);
/// // Every vertex to vertex 0: only vertex 0 and its neighbours are covered.
/// let collapsed = vec![0; sphere.n_vertices()];
/// assert!(map_coverage(&shape, &shape, &collapsed)? < 0.05);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn map_coverage(
    source: &SpectralShape<'_>,
    target: &SpectralShape<'_>,
    p2p_12: &[usize],
) -> Result<f64, DenseMapError> {
    check_p2p(p2p_12, source.n_vertices(), target.n_vertices())?;
    let mass = target.mass();
    let mut image = vec![false; mass.len()];
    for &w in p2p_12 {
        image[w] = true;
    }
    let mut covered = image.clone();
    for face in target.mesh().faces() {
        if face.iter().any(|&w| image[w]) {
            for &w in face {
                covered[w] = true;
            }
        }
    }
    let area: f64 = mass
        .iter()
        .zip(&covered)
        .filter(|(_, c)| **c)
        .map(|(m, _)| m)
        .sum();
    Ok(area / mass.iter().sum::<f64>())
}

/// A function on each of two shapes, computed once to compare several maps
/// of a pair by the root mean square difference they make between them.
pub(crate) struct MapEnergy<'s> {
    /// The unit-area source's lumped mass.
    source_mass: &'s [f64],
    h1: Vec<f64>,
    h2: Vec<f64>,
}

impl<'s> MapEnergy<'s> {
    /// The functions of [`front_back_energy`].
    pub(crate) fn front_back(source: &'s SpectralShape<'_>, target: &SpectralShape<'_>) -> Self {
        Self {
            source_mass: source.mass(),
            h1: tangent_half_space_area(source.mesh(), FRONT_BACK_SAMPLES),
            h2: tangent_half_space_area(target.mesh(), FRONT_BACK_SAMPLES),
        }
    }

    /// The functions of [`heat_kernel_energy`]: the log heat kernel
    /// signatures of `source` and `target`.
    pub(crate) fn heat_kernel(
        source: &'s SpectralShape<'_>,
        target: &SpectralShape<'_>,
    ) -> Result<Self, DenseMapError> {
        let time =
            smallest_heat_time(source, target).ok_or_else(|| DenseMapError::InvalidParameter {
                name: "spectrum",
                problem: "heat_kernel_energy needs a positive eigenvalue on both shapes".into(),
            })?;
        Ok(Self {
            source_mass: source.mass(),
            h1: log_hks(source, time),
            h2: log_hks(target, time),
        })
    }

    /// The energy of `p2p_12`: `sqrt(sum_v m_v (h1[v] - h2[p2p_12[v]])^2)`.
    pub(crate) fn of(&self, p2p_12: &[usize]) -> Result<f64, DenseMapError> {
        self.of_weighted(p2p_12, self.source_mass)
    }

    /// The energy of `p2p_12` with the source vertices weighted by `mass`
    /// (one weight per source vertex) instead of the lumped mass: zero
    /// weights leave vertices out.
    pub(crate) fn of_weighted(&self, p2p_12: &[usize], mass: &[f64]) -> Result<f64, DenseMapError> {
        check_p2p(p2p_12, self.h1.len(), self.h2.len())?;
        debug_assert_eq!(mass.len(), self.h1.len(), "one weight per source vertex");
        let energy: f64 = mass
            .iter()
            .zip(p2p_12)
            .enumerate()
            .map(|(v, (&m, &w))| m * (self.h1[v] - self.h2[w]).powi(2))
            .sum();
        Ok(energy.sqrt())
    }
}

/// The smallest heat kernel time both unit-area eigenbases resolve,
/// `4 ln 10 / min(λ_max,1, λ_max,2)` (Sun et al. 2009); `None` without a
/// positive eigenvalue.
pub(crate) fn smallest_heat_time(
    source: &SpectralShape<'_>,
    target: &SpectralShape<'_>,
) -> Option<f64> {
    let largest =
        |shape: &SpectralShape<'_>| shape.eigenvalues().iter().copied().fold(0.0, f64::max);
    let lambda_max = largest(source).min(largest(target));
    (lambda_max > 0.0).then(|| 4.0 * std::f64::consts::LN_10 / lambda_max)
}

/// `ln k_t(v, v)` for every vertex of the unit-area shape.
pub(crate) fn log_hks(shape: &SpectralShape<'_>, time: f64) -> Vec<f64> {
    let phi = shape.eigenvectors();
    let mut k = vec![0.0; shape.n_vertices()];
    for (i, &lambda) in shape.eigenvalues().iter().enumerate() {
        let decay = (-lambda.max(0.0) * time).exp();
        for (kv, &p) in k.iter_mut().zip(phi.col(i).iter()) {
            *kv += decay * p * p;
        }
    }
    k.into_iter()
        .map(|x| x.max(f64::MIN_POSITIVE).ln())
        .collect()
}

/// Per-vertex log heat kernel signatures of both shapes at the four times
/// `t0, 2 t0, 4 t0, 8 t0` from the smallest resolved time `t0`, each column
/// standardised with the source's mean and deviation (the same affine map on
/// both shapes): the functions ZoomOut's guidance matches (see
/// [`crate::ZoomOutParams::hks_weight`]). Empty matrices without a positive
/// eigenvalue.
pub(crate) fn hks_guidance(
    source: &SpectralShape<'_>,
    target: &SpectralShape<'_>,
) -> (faer::Mat<f64>, faer::Mat<f64>) {
    let Some(t0) = smallest_heat_time(source, target) else {
        return (faer::Mat::new(), faer::Mat::new());
    };
    let times = [t0, 2.0 * t0, 4.0 * t0, 8.0 * t0];
    let columns = |shape: &SpectralShape<'_>| -> Vec<Vec<f64>> {
        times.iter().map(|&t| log_hks(shape, t)).collect()
    };
    let (c1, c2) = (columns(source), columns(target));
    let stats: Vec<(f64, f64)> = c1
        .iter()
        .map(|column| {
            let count = column.len() as f64;
            let mean = column.iter().sum::<f64>() / count;
            let deviation = (column.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / count)
                .sqrt()
                .max(1e-12);
            (mean, deviation)
        })
        .collect();
    let standardised = |columns: &[Vec<f64>], n: usize| {
        faer::Mat::from_fn(n, times.len(), |v, j| {
            (columns[j][v] - stats[j].0) / stats[j].1
        })
    };
    (
        standardised(&c1, source.n_vertices()),
        standardised(&c2, target.n_vertices()),
    )
}
