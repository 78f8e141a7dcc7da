//! The heat kernel signature (Sun, Ovsjanikov and Guibas 2009) and local
//! maxima of vertex functions over ring neighbourhoods.

use crate::error::SolverError;
use crate::mesh::Adjacency;
use crate::spectrum::Spectrum;
use faer::Mat;
use faer::linalg::matmul::matmul;
use std::cmp::Ordering;
use std::f64::consts::LN_10;

/// The heat kernel signature `k_t(x, x) = sum_i exp(-lambda_i t) phi_i(x)^2`
/// of every vertex at every time, from a truncated spectrum.
///
/// With M-orthonormal eigenvectors this is the diagonal of the heat kernel
/// of the Laplace-Beltrami operator (units 1/area). Truncation to the `k`
/// computed pairs is accurate for `t` well above `1 / lambda_k`, which is why
/// [`hks_default_times`] starts at `4 ln 10 / lambda_k`. The result does not
/// depend on the basis chosen inside a repeated eigenvalue, as long as the
/// spectrum contains every copy of it (not cut at `k`).
///
/// # Arguments
/// - `spectrum`: `k` eigenpairs, eigenvectors `n x k`.
/// - `times`: `T` diffusion times, positive and finite.
///
/// # Returns
/// An `n x T` matrix: column `j` is the signature at `times[j]`.
///
/// # Errors
/// [`SolverError::InvalidArgument`] if a time is negative, zero, NaN or infinite.
///
/// # Complexity
/// O(n k T) (one matrix product).
///
/// # References
/// J. Sun, M. Ovsjanikov and L. Guibas, *A concise and provably informative
/// multi-scale signature based on heat diffusion*, Computer Graphics Forum
/// 28(5), 2009.
///
/// # Example
/// ```
/// use shape_features::{heat_kernel_signature, icosphere, laplacian_spectrum, SpectrumParams};
/// let sphere = icosphere(3);
/// let spectrum = laplacian_spectrum(&sphere, &SpectrumParams { k: 16, ..Default::default() })?;
/// let hks = heat_kernel_signature(&spectrum, &[0.1, 5.0])?;
/// assert_eq!((hks.nrows(), hks.ncols()), (642, 2));
/// // at large t only the constant eigenfunction survives: k_t = 1 / area
/// let area: f64 = spectrum.mass.iter().sum();
/// assert!((hks[(0, 1)] * area - 1.0).abs() < 1e-3);
/// # Ok::<(), shape_features::SolverError>(())
/// ```
pub fn heat_kernel_signature(spectrum: &Spectrum, times: &[f64]) -> Result<Mat<f64>, SolverError> {
    validate_times(times)?;
    let phi = &spectrum.eigenvectors;
    let (n, k) = (phi.nrows(), phi.ncols());
    let squared = Mat::<f64>::from_fn(n, k, |i, c| phi[(i, c)] * phi[(i, c)]);
    let decay = Mat::<f64>::from_fn(k, times.len(), |c, j| {
        (-spectrum.eigenvalues[c] * times[j]).exp()
    });
    let mut hks = Mat::<f64>::zeros(n, times.len());
    matmul(
        hks.as_mut(),
        faer::Accum::Replace,
        squared.as_ref(),
        decay.as_ref(),
        1.0,
        faer::get_global_parallelism(),
    );
    Ok(hks)
}

/// The scale-normalised heat kernel signature: [`heat_kernel_signature`]
/// divided by its area-weighted mean over the surface,
/// `A k_t(x, x) / sum_y M_y k_t(y, y)`, with `A = sum_y M_y`.
///
/// Because the eigenvectors are M-orthonormal, `sum_y M_y k_t(y, y)` is
/// exactly the (truncated) heat trace `sum_i exp(-lambda_i t)`, so this is
/// also `A k_t(x, x) / sum_i exp(-lambda_i t)`. The values are dimensionless
/// with area-weighted mean 1 at every time. Scaling the shape by `s` maps
/// `lambda -> lambda / s^2`, so the normalised signature at time `s^2 t` of
/// the scaled shape equals the signature at time `t` of the original: use
/// times proportional to the area (as [`hks_default_times`] does, since its
/// times scale as `1 / lambda`) for scale invariance.
///
/// # Arguments
/// As [`heat_kernel_signature`].
///
/// # Returns
/// An `n x T` matrix.
///
/// # Errors
/// [`SolverError::InvalidArgument`] for invalid times.
///
/// # Complexity
/// O(n k T).
///
/// # References
/// Sun et al. 2009 (as [`heat_kernel_signature`]); the heat-trace
/// normalisation follows M. Bronstein and I. Kokkinos, *Scale-invariant heat
/// kernel signatures for non-rigid shape recognition*, CVPR 2010 (who use a
/// Fourier transform in log-time instead).
///
/// # Example
/// ```
/// use shape_features::{hks_default_times, icosphere, laplacian_spectrum, scaled_heat_kernel_signature, SpectrumParams};
/// let sphere = icosphere(3);
/// let spectrum = laplacian_spectrum(&sphere, &SpectrumParams { k: 16, ..Default::default() })?;
/// let times = hks_default_times(&spectrum, 5)?;
/// let hks = scaled_heat_kernel_signature(&spectrum, &times)?;
/// // on a sphere the signature is constant, so it equals its mean, 1
/// assert!((0..642).all(|v| (hks[(v, 4)] - 1.0).abs() < 0.01));
/// # Ok::<(), shape_features::SolverError>(())
/// ```
pub fn scaled_heat_kernel_signature(
    spectrum: &Spectrum,
    times: &[f64],
) -> Result<Mat<f64>, SolverError> {
    let mut hks = heat_kernel_signature(spectrum, times)?;
    let area: f64 = spectrum.mass.iter().sum();
    for (j, &t) in times.iter().enumerate() {
        let trace: f64 = spectrum.eigenvalues.iter().map(|&l| (-l * t).exp()).sum();
        let mut col = hks.as_mut().col_mut(j);
        col *= area / trace;
    }
    Ok(hks)
}

/// `count` log-spaced diffusion times from `4 ln 10 / lambda_max` to
/// `4 ln 10 / lambda_1` (Sun et al. 2009), where `lambda_max` is the largest
/// computed eigenvalue and `lambda_1` the smallest positive one.
///
/// At `t = 4 ln 10 / lambda` the term `exp(-lambda t)` is `1e-4`: at the first
/// time the truncated eigenvalues contribute at most that much relative to
/// the kept ones, and at the last time every non-constant eigenfunction is
/// damped by at least `1e-4`. Eigenvalues at most `1e-8 lambda_max` count as
/// zero (one per connected component).
///
/// # Arguments
/// - `spectrum`: at least one positive eigenvalue.
/// - `count`: number of times, at least 1 (`1` gives the largest time only).
///
/// # Returns
/// `count` ascending times.
///
/// # Errors
/// [`SolverError::InvalidArgument`] if `count == 0` or the spectrum has no
/// positive eigenvalue.
///
/// # Example
/// ```
/// use shape_features::{hks_default_times, icosphere, laplacian_spectrum, SpectrumParams};
/// let spectrum = laplacian_spectrum(&icosphere(2), &SpectrumParams { k: 10, ..Default::default() })?;
/// let times = hks_default_times(&spectrum, 100)?;
/// // lambda_1 = 2 on the unit sphere (up to discretisation)
/// assert!((times[99] - 2.0 * std::f64::consts::LN_10).abs() < 0.1);
/// assert!(times.windows(2).all(|w| w[0] < w[1]));
/// # Ok::<(), shape_features::SolverError>(())
/// ```
pub fn hks_default_times(spectrum: &Spectrum, count: usize) -> Result<Vec<f64>, SolverError> {
    if count == 0 {
        return Err(SolverError::InvalidArgument(
            "hks_default_times needs count >= 1".into(),
        ));
    }
    let largest = spectrum.eigenvalues.iter().copied().fold(0.0_f64, f64::max);
    let first = spectrum
        .eigenvalues
        .iter()
        .copied()
        .filter(|&l| l > 1e-8 * largest)
        .fold(f64::INFINITY, f64::min);
    if !first.is_finite() || largest <= 0.0 {
        return Err(SolverError::InvalidArgument(
            "hks_default_times needs a positive eigenvalue".into(),
        ));
    }
    let (t_min, t_max) = (4.0 * LN_10 / largest, 4.0 * LN_10 / first);
    if count == 1 {
        return Ok(vec![t_max]);
    }
    let ratio = (t_max / t_min).ln();
    Ok((0..count)
        .map(|i| t_min * (ratio * i as f64 / (count - 1) as f64).exp())
        .collect())
}

fn validate_times(times: &[f64]) -> Result<(), SolverError> {
    match times.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
        Some(t) => Err(SolverError::InvalidArgument(format!(
            "diffusion times must be positive and finite, got {t}"
        ))),
        None => Ok(()),
    }
}

/// Vertices whose value is a strict maximum over their `rings`-ring
/// neighbourhood, sorted by decreasing value.
///
/// Vertex `v` is a maximum if it beats every other vertex within `rings`
/// edges, where `v` beats `u` if `values[v] > values[u]`, or the values are
/// equal and `v < u` (so a plateau yields one maximum, its lowest vertex
/// index, and the result is deterministic). Values are compared with
/// [`f64::total_cmp`]. Ties in the output order are broken by vertex index.
///
/// # Arguments
/// - `adjacency`: vertex adjacency of the mesh.
/// - `values`: one value per vertex (for example an HKS column).
/// - `rings`: neighbourhood radius in edges; the method of Remil et al. and
///   Sun et al. uses 2. With 0 every vertex is a maximum.
///
/// # Returns
/// Vertex indices, by decreasing value.
///
/// # Complexity
/// O(n d^rings) for mean valence d (each vertex explores its neighbourhood
/// until a larger value is found).
///
/// # Panics
/// If `values.len() != adjacency.n_vertices()`.
///
/// # Example
/// ```
/// use shape_features::{icosphere, local_maxima, Adjacency};
/// let sphere = icosphere(3);
/// let adjacency = Adjacency::new(&sphere);
/// // height: one maximum at the top vertex
/// let z: Vec<f64> = sphere.vertices().iter().map(|p| p[2]).collect();
/// let maxima = local_maxima(&adjacency, &z, 2);
/// assert_eq!(maxima.len(), 1);
/// assert!(z[maxima[0]] > 0.999);
/// ```
pub fn local_maxima(adjacency: &Adjacency, values: &[f64], rings: usize) -> Vec<usize> {
    let n = adjacency.n_vertices();
    assert_eq!(values.len(), n, "one value per vertex");
    let beats = |v: usize, u: usize| match values[v].total_cmp(&values[u]) {
        Ordering::Greater => true,
        Ordering::Equal => v < u,
        Ordering::Less => false,
    };
    // visited[u] == v + 1 marks u as seen during the search from v
    let mut visited = vec![0_usize; n];
    let mut frontier = Vec::new();
    let mut next = Vec::new();
    let mut maxima = Vec::new();
    'vertices: for v in 0..n {
        visited[v] = v + 1;
        frontier.clear();
        frontier.push(v);
        for _ in 0..rings {
            next.clear();
            for &a in &frontier {
                for &u in adjacency.neighbors(a) {
                    if visited[u] != v + 1 {
                        visited[u] = v + 1;
                        if !beats(v, u) {
                            continue 'vertices;
                        }
                        next.push(u);
                    }
                }
            }
            std::mem::swap(&mut frontier, &mut next);
        }
        maxima.push(v);
    }
    maxima.sort_by(|&a, &b| values[b].total_cmp(&values[a]).then(a.cmp(&b)));
    maxima
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{TriMesh, grid};

    #[test]
    fn maxima_on_a_path_by_hand() {
        // a strip of triangles: vertices 0..=10 along x (bottom row) and
        // 11..=21 (top row); values only on the bottom row matter
        let plane = grid(10, 1, 10.0, 1.0);
        let adjacency = Adjacency::new(&plane);
        let mut values = vec![0.0; 22];
        values[2] = 5.0;
        values[8] = 7.0;
        values[9] = 7.0; // tie with 8: the lower index wins
        let maxima = local_maxima(&adjacency, &values, 1);
        assert_eq!(&maxima[..2], &[8, 2]);
        // 9 ties with 8 and loses; the zero plateau contributes only
        // vertices with no lower-indexed zero neighbour, all after 8 and 2
        assert!(!maxima.contains(&9));
        assert!(maxima[2..].iter().all(|&v| values[v] == 0.0));
        // ring 0: everything
        assert_eq!(local_maxima(&adjacency, &values, 0).len(), 22);
    }

    #[test]
    fn plateaus_give_one_maximum() {
        let mesh = TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
            ],
            vec![[0, 1, 2], [1, 3, 2]],
        )
        .unwrap();
        let adjacency = Adjacency::new(&mesh);
        assert_eq!(local_maxima(&adjacency, &[1.0; 4], 2), vec![0]);
        assert_eq!(local_maxima(&adjacency, &[1.0, 2.0, 0.0, 2.0], 1), vec![1]);
    }

    #[test]
    fn bad_times_are_rejected() {
        let spectrum = crate::laplacian_spectrum(
            &crate::icosphere(1),
            &crate::SpectrumParams {
                k: 4,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(heat_kernel_signature(&spectrum, &[1.0, -1.0]).is_err());
        assert!(heat_kernel_signature(&spectrum, &[f64::NAN]).is_err());
        assert!(hks_default_times(&spectrum, 0).is_err());
        assert_eq!(hks_default_times(&spectrum, 1).unwrap().len(), 1);
    }
}
