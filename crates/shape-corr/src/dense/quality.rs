//! How well a point-to-point map preserves local intrinsic geometry.

use super::error::DenseMapError;
use super::shape::SpectralShape;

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
    if p2p_12.len() != source.n_vertices() {
        return Err(DenseMapError::MapLengthMismatch {
            len: p2p_12.len(),
            n_vertices: source.n_vertices(),
        });
    }
    if let Some((vertex, &image)) = p2p_12
        .iter()
        .enumerate()
        .find(|&(_, &w)| w >= target.n_vertices())
    {
        return Err(DenseMapError::MapOutOfBounds {
            vertex,
            image,
            n_vertices: target.n_vertices(),
        });
    }
    let largest =
        |shape: &SpectralShape<'_>| shape.eigenvalues().iter().copied().fold(0.0, f64::max);
    let lambda_max = largest(source).min(largest(target));
    if lambda_max <= 0.0 {
        return Err(DenseMapError::InvalidParameter {
            name: "spectrum",
            problem: "heat_kernel_energy needs a positive eigenvalue on both shapes".into(),
        });
    }
    let time = 4.0 * std::f64::consts::LN_10 / lambda_max;
    let (h1, h2) = (log_hks(source, time), log_hks(target, time));
    let energy: f64 = source
        .mass()
        .iter()
        .zip(p2p_12)
        .enumerate()
        .map(|(v, (&m, &w))| m * (h1[v] - h2[w]).powi(2))
        .sum();
    Ok(energy.sqrt())
}

/// `ln k_t(v, v)` for every vertex of the unit-area shape.
fn log_hks(shape: &SpectralShape<'_>, time: f64) -> Vec<f64> {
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
