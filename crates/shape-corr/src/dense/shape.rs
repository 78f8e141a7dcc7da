//! A mesh with its Laplace-Beltrami eigenbasis, normalised to unit area.

use faer::{Mat, MatRef};
use shape_features::TriMesh;

use super::error::{DenseMapError, DenseShapeSide};

/// A mesh together with its Laplace-Beltrami eigenpairs, rescaled to unit
/// surface area: the reusable precomputation of the dense-map stage.
///
/// With `A` the area of the mesh, the stored data are `λ̃ = A λ`, `Φ̃ = √A Φ`
/// and `M̃ = M / A`, so that `Φ̃ᵀ M̃ Φ̃ = I` still holds and everything built
/// from them (functional maps, heat kernels at a given time, spectral
/// embeddings) is invariant under uniform scaling of the mesh. Conventions
/// (`L φ = λ M φ`, `λ_0 = 0`) are those of `docs/conventions.md`.
///
/// # Example
/// ```
/// use faer::Mat;
/// use shape_corr::SpectralShape;
/// use shape_features::icosphere;
/// let mesh = icosphere(1);
/// let n = mesh.n_vertices();
/// // The constant eigenfunction 1/sqrt(area) of a lumped mass that sums to the area.
/// let area = mesh.area();
/// let mass = vec![area / n as f64; n];
/// let phi = Mat::from_fn(n, 1, |_, _| 1.0 / area.sqrt());
/// let shape = SpectralShape::new(&mesh, &[0.0], phi.as_ref(), &mass)?;
/// assert_eq!(shape.n_eigen(), 1);
/// // After normalisation to unit area the constant function is 1.
/// assert!((shape.eigenvectors()[(0, 0)] - 1.0).abs() < 1e-12);
/// # Ok::<(), shape_corr::DenseMapError>(())
/// ```
#[derive(Debug, Clone)]
pub struct SpectralShape<'a> {
    mesh: &'a TriMesh,
    eigenvalues: Vec<f64>,
    eigenvectors: Mat<f64>,
    mass: Vec<f64>,
    area: f64,
}

impl<'a> SpectralShape<'a> {
    /// Checks and normalises a spectrum of `mesh`.
    ///
    /// # Arguments
    /// * `mesh` - the surface.
    /// * `eigenvalues` - `k` eigenvalues, ascending, of `L φ = λ M φ`.
    /// * `eigenvectors` - `n_vertices x k`, M-orthonormal columns.
    /// * `mass` - `n_vertices` lumped mass entries (their sum is the area used
    ///   for normalisation).
    ///
    /// # Errors
    /// [`DenseMapError::SpectrumShapeMismatch`], [`DenseMapError::EmptySpectrum`],
    /// [`DenseMapError::NonFiniteSpectrum`] or [`DenseMapError::NonPositiveMass`].
    ///
    /// Complexity: O(n k) time and memory (the eigenvectors are copied).
    pub fn new(
        mesh: &'a TriMesh,
        eigenvalues: &[f64],
        eigenvectors: MatRef<'_, f64>,
        mass: &[f64],
    ) -> Result<Self, DenseMapError> {
        let n = mesh.n_vertices();
        let k = eigenvalues.len();
        if eigenvectors.nrows() != n || eigenvectors.ncols() != k || mass.len() != n {
            return Err(DenseMapError::SpectrumShapeMismatch {
                n_vertices: n,
                eigenvector_rows: eigenvectors.nrows(),
                eigenvector_cols: eigenvectors.ncols(),
                eigenvalues: k,
                mass: mass.len(),
            });
        }
        if k == 0 {
            return Err(DenseMapError::EmptySpectrum);
        }
        if let Some(vertex) = mass.iter().position(|&m| !(m.is_finite() && m > 0.0)) {
            return Err(DenseMapError::NonPositiveMass {
                vertex,
                mass: mass[vertex],
            });
        }
        let finite = eigenvalues.iter().all(|l| l.is_finite())
            && (0..k).all(|j| eigenvectors.col(j).iter().all(|x| x.is_finite()));
        if !finite {
            return Err(DenseMapError::NonFiniteSpectrum);
        }
        let area: f64 = mass.iter().sum();
        let scale = area.sqrt();
        Ok(Self {
            mesh,
            eigenvalues: eigenvalues.iter().map(|l| l * area).collect(),
            eigenvectors: Mat::from_fn(n, k, |i, j| eigenvectors[(i, j)] * scale),
            mass: mass.iter().map(|m| m / area).collect(),
            area,
        })
    }

    /// Wraps a [`shape_features::Spectrum`] computed for `mesh`.
    ///
    /// # Errors
    /// As [`SpectralShape::new`].
    pub fn from_spectrum(
        mesh: &'a TriMesh,
        spectrum: &shape_features::Spectrum,
    ) -> Result<Self, DenseMapError> {
        Self::new(
            mesh,
            &spectrum.eigenvalues,
            spectrum.eigenvectors.as_ref(),
            &spectrum.mass,
        )
    }

    /// The mesh.
    pub fn mesh(&self) -> &'a TriMesh {
        self.mesh
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.mass.len()
    }

    /// Number of eigenpairs available.
    pub fn n_eigen(&self) -> usize {
        self.eigenvalues.len()
    }

    /// Eigenvalues scaled to unit area (`area x λ`), ascending.
    pub fn eigenvalues(&self) -> &[f64] {
        &self.eigenvalues
    }

    /// Eigenvectors scaled to unit area, `n_vertices x n_eigen`, orthonormal
    /// in the normalised mass [`SpectralShape::mass`].
    pub fn eigenvectors(&self) -> MatRef<'_, f64> {
        self.eigenvectors.as_ref()
    }

    /// Lumped mass divided by the area (sums to 1).
    pub fn mass(&self) -> &[f64] {
        &self.mass
    }

    /// Surface area (the sum of the mass given to [`SpectralShape::new`]).
    pub fn area(&self) -> f64 {
        self.area
    }

    /// The first `k` columns of the eigenbasis, or an error naming `side`.
    pub(crate) fn basis(
        &self,
        k: usize,
        side: DenseShapeSide,
    ) -> Result<MatRef<'_, f64>, DenseMapError> {
        self.check_k(k, side)?;
        Ok(self.eigenvectors.as_ref().subcols(0, k))
    }

    pub(crate) fn check_k(&self, k: usize, side: DenseShapeSide) -> Result<(), DenseMapError> {
        if k == 0 || k > self.n_eigen() {
            return Err(DenseMapError::BasisTooLarge {
                side,
                requested: k,
                available: self.n_eigen(),
            });
        }
        Ok(())
    }
}
