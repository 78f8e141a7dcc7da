//! ZoomOut refinement of a functional map (Melzi et al. 2019) and the
//! conversions between functional and point-to-point maps.

use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef, Side};
use rand::SeedableRng;
use rand::seq::index::sample;
use rand_pcg::Pcg64;
use shape_features::{EdgeGeodesics, farthest_point_sampling};

use super::error::{DenseMapError, DenseShapeSide};
use std::sync::OnceLock;

use super::nearest::{ClusteredRows, nearest_rows};
use super::orientation::check_p2p;
use super::quality::hks_guidance;
use super::shape::SpectralShape;

/// The point-to-point map `p2p_12` of a functional map `fmap_12`: each source
/// vertex goes to the target vertex whose row of `Φ2` is nearest to its row
/// of `Φ1 fmap_12ᵀ`.
///
/// For an isometry `T` with `Φ2[T(v)] = Φ1[v] Q` (`Q` orthogonal), the map of
/// functions is `fmap_12 = Qᵀ`, so `Φ1[v] fmap_12ᵀ = Φ1[v] Q = Φ2[T(v)]`: the
/// nearest neighbour recovers `T` exactly. This is the adjoint form of pyFM's
/// conversion, giving `p2p_12` from `fmap_12` directly.
///
/// # Arguments
/// * `source`, `target` - the shapes.
/// * `fmap_12` - `k2 x k1` with `k1 <= source.n_eigen()`, `k2 <= target.n_eigen()`.
///
/// # Returns
/// `p2p_12`: `source.n_vertices()` target vertices (`p2p_12[v1] = v2`).
///
/// # Errors
/// [`DenseMapError::BasisTooLarge`] if the map is larger than a basis.
///
/// Complexity: O(n1 k1 k2) for the embedding plus O(n1 n2 k2) for the
/// nearest neighbours ([`nearest_rows`]).
///
/// # Example
/// ```
/// use faer::Mat;
/// use shape_corr::{p2p_from_fmap, SpectralShape};
/// use shape_features::icosphere;
/// let mesh = icosphere(2);
/// let n = mesh.n_vertices();
/// let mass = vec![1.0 / n as f64; n];
/// // Three coordinate functions: an embedding that separates the vertices.
/// let phi = Mat::from_fn(n, 3, |v, j| mesh.vertices()[v][j]);
/// let shape = SpectralShape::new(&mesh, &[1.0; 3], phi.as_ref(), &mass)?;
/// let identity = Mat::<f64>::identity(3, 3);
/// let p2p_12 = p2p_from_fmap(&shape, &shape, identity.as_ref())?;
/// assert!(p2p_12.iter().enumerate().all(|(v, &w)| v == w));
/// # Ok::<(), shape_corr::DenseMapError>(())
/// ```
pub fn p2p_from_fmap(
    source: &SpectralShape<'_>,
    target: &SpectralShape<'_>,
    fmap_12: MatRef<'_, f64>,
) -> Result<Vec<usize>, DenseMapError> {
    let phi1 = source.basis(fmap_12.ncols(), DenseShapeSide::Source)?;
    let phi2 = target.basis(fmap_12.nrows(), DenseShapeSide::Target)?;
    let embedding = phi1 * fmap_12.transpose();
    Ok(nearest_rows(embedding.as_ref(), phi2))
}

/// The functional map `fmap_12` (`k2 x k1`) of a point-to-point map `p2p_12`.
///
/// `p2p_12` pulls target functions back to the source, `g ↦ g ∘ p2p_12`, and
/// that pull-back in the bases is `fmap_21 = Φ1ᵀ M1 Φ2[p2p_12]` (`k1 x k2`, the
/// mass-weighted least-squares fit, since `Φ1ᵀ M1 Φ1 = I`). The map of
/// functions from source to target is returned as its adjoint,
/// `fmap_12 = fmap_21ᵀ` — exact for isometries, where it is orthogonal, and the
/// matrix that [`p2p_from_fmap`] turns back into `p2p_12`.
///
/// # Arguments
/// * `source`, `target` - the shapes.
/// * `p2p_12` - `source.n_vertices()` target vertices.
/// * `k_source`, `k_target` - basis sizes `k1`, `k2`.
///
/// # Errors
/// [`DenseMapError::BasisTooLarge`], [`DenseMapError::MapLengthMismatch`] or
/// [`DenseMapError::MapOutOfBounds`].
///
/// Complexity: O(n1 k1 k2).
///
/// # Example
/// ```
/// use faer::Mat;
/// use shape_corr::{fmap_from_p2p, SpectralShape};
/// use shape_features::icosphere;
/// let mesh = icosphere(1);
/// let n = mesh.n_vertices();
/// let mass = vec![1.0 / n as f64; n];
/// let phi = Mat::from_fn(n, 1, |_, _| 1.0);
/// let shape = SpectralShape::new(&mesh, &[0.0], phi.as_ref(), &mass)?;
/// let identity: Vec<usize> = (0..n).collect();
/// let c = fmap_from_p2p(&shape, &shape, &identity, 1, 1)?;
/// assert!((c[(0, 0)] - 1.0).abs() < 1e-12);
/// # Ok::<(), shape_corr::DenseMapError>(())
/// ```
pub fn fmap_from_p2p(
    source: &SpectralShape<'_>,
    target: &SpectralShape<'_>,
    p2p_12: &[usize],
    k_source: usize,
    k_target: usize,
) -> Result<Mat<f64>, DenseMapError> {
    let phi1 = source.basis(k_source, DenseShapeSide::Source)?;
    let phi2 = target.basis(k_target, DenseShapeSide::Target)?;
    check_p2p(p2p_12, source.n_vertices(), target.n_vertices())?;
    let mass = source.mass();
    let weighted = Mat::from_fn(phi1.nrows(), k_source, |v, j| mass[v] * phi1[(v, j)]);
    let pulled = Mat::from_fn(phi1.nrows(), k_target, |v, j| phi2[(p2p_12[v], j)]);
    Ok(pulled.transpose() * &weighted)
}

/// Vertices on which ZoomOut iterates; the last conversion is always at full
/// resolution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ZoomOutSamples {
    /// Every vertex (weights: the lumped mass).
    All,
    /// `count` geodesic farthest-point samples of each shape, deterministic
    /// (equal weights: the samples cover about equal areas).
    FarthestPoint {
        /// Samples per shape (all vertices if larger than the mesh).
        count: usize,
    },
    /// `count` vertices of each shape drawn uniformly without replacement
    /// (weights: the lumped mass).
    Random {
        /// Samples per shape (all vertices if larger than the mesh).
        count: usize,
        /// Seed of the generator (`rand_pcg::Pcg64`).
        seed: u64,
    },
}

/// Parameters of [`zoomout`].
#[derive(Debug, Clone, PartialEq)]
pub struct ZoomOutParams {
    /// Weight of the heat kernel guidance: every nearest-neighbour step also
    /// matches each vertex's log heat kernel signature at four small times
    /// (standardised), scaled by this weight, next to the spectral
    /// embedding; 0 is plain ZoomOut. The signature at small times reflects
    /// local curvature, which keeps the map from settling on a front-back
    /// flip that the low frequencies cannot see.
    pub hks_weight: f64,
    /// Final basis size on each shape (clamped to the eigenpairs available).
    pub k_final: usize,
    /// Basis growth per iteration (at least 1).
    pub step: usize,
    /// Vertices the iterations run on.
    pub samples: ZoomOutSamples,
    /// Target samples matched back to the source in every step (0: none,
    /// the plain ZoomOut of Melzi et al.). Each step's functional map is then
    /// fitted to the nearest neighbours of both directions, source samples
    /// to target and these target samples to source, so every part of the
    /// target pulls on the map: two parts of the source (two legs) cannot
    /// settle on one part of the target while the other is left without a
    /// preimage. They are spread evenly among the target's iteration
    /// samples (all of them if fewer), and both directions weigh alike.
    pub reverse_samples: usize,
}

impl Default for ZoomOutParams {
    fn default() -> Self {
        Self {
            reverse_samples: 0,
            hks_weight: 0.0,
            k_final: 100,
            step: 5,
            samples: ZoomOutSamples::FarthestPoint { count: 3000 },
        }
    }
}

/// What happened in [`zoomout`].
#[derive(Debug, Clone, PartialEq)]
pub struct ZoomOutInfo {
    /// Basis upsampling steps performed.
    pub iterations: usize,
    /// Final basis size on the source (`fmap_12.ncols()`).
    pub k_source: usize,
    /// Final basis size on the target (`fmap_12.nrows()`).
    pub k_target: usize,
    /// Fraction of the sampled source vertices whose match changed in the last
    /// iteration (0 when no iteration ran).
    pub last_change: f64,
    /// `||fmap_12ᵀ fmap_12 - I||_F / sqrt(k1)`: how far the final map is from
    /// orthogonal (small for near-isometric pairs).
    pub orthogonality_residual: f64,
    /// Number of sampled source vertices.
    pub source_samples: usize,
    /// Number of sampled target vertices.
    pub target_samples: usize,
}

/// Result of [`zoomout`].
#[derive(Debug, Clone)]
pub struct ZoomOut {
    /// The refined functional map, `k2 x k1`.
    pub fmap_12: Mat<f64>,
    /// Its point-to-point map at full resolution, `p2p_12[v1] = v2`.
    pub p2p_12: Vec<usize>,
    /// Diagnostics.
    pub info: ZoomOutInfo,
}

/// ZoomOut (Melzi et al. 2019): refines `fmap_12` by alternating the
/// point-to-point map of the current functional map with the functional map
/// of that point-to-point map, one basis size larger each time.
///
/// Starting at `k1 x k2 = fmap_12.ncols() x fmap_12.nrows()`, each iteration
/// computes `p2p_12` from `C` ([`p2p_from_fmap`] restricted to the samples)
/// and refits `C` at sizes `k + step` by weighted least squares on the
/// samples: `fmap_21 = argmin_X Σ_s w_s ||Φ1[s] X - Φ2[p2p_12(s)]||²`,
/// `C = fmap_21ᵀ` (see [`fmap_from_p2p`]), until both sizes reach
/// `k_final` (or the eigenpairs available). With
/// [`ZoomOutParams::reverse_samples`] each step also matches those target
/// samples `t` to the source sample `r_t` nearest to its row of `Φ2 C` and
/// adds `Σ_t u_t ||Φ1[r_t] X - Φ2[t]||²` to the fit (weights `u` summing to
/// the sum of the `w`). A final nearest-neighbour pass at full resolution gives
/// `p2p_12`.
///
/// # Arguments
/// * `source`, `target` - the shapes.
/// * `fmap_12` - initial map, `k2 x k1`.
/// * `params` - final size, step and samples.
///
/// # Errors
/// [`DenseMapError::BasisTooLarge`] if `fmap_12` is larger than a basis,
/// [`DenseMapError::InvalidParameter`] for `step == 0` or a sample count of
/// 0, [`DenseMapError::SingularSystem`] if the samples cannot fit the basis
/// (fewer samples than `k_final`).
///
/// Complexity: the nearest neighbours are exact but pruned by clusters
/// around `c = 6 sqrt(s2)` (iterations) or `6 sqrt(n2)` (final pass, at most
/// `s2`) target samples: per iteration about O(s1 c k + s1 (s2 / c) k) on
/// `s1`, `s2` samples, plus O(s1 k²) for the fit; O(n1 sqrt(n2) k) for the
/// final pass instead of O(n1 n2 k); farthest-point sampling adds
/// O(V log V) per shape (both shapes in parallel).
///
/// References: Melzi, Ren, Rodolà, Sharma, Wonka, Ovsjanikov, "ZoomOut:
/// spectral upsampling for efficient shape correspondence", SIGGRAPH Asia 2019.
///
/// # Example
/// ```
/// use faer::Mat;
/// use shape_corr::{zoomout, SpectralShape, ZoomOutParams, ZoomOutSamples};
/// use shape_features::icosphere;
/// let mesh = icosphere(2);
/// let n = mesh.n_vertices();
/// let mass = vec![1.0 / n as f64; n];
/// // A made-up basis: the constant and the coordinate functions, mass-normalised.
/// let phi = Mat::from_fn(n, 4, |v, j| if j == 0 { 1.0 } else { mesh.vertices()[v][j - 1] * 3f64.sqrt() });
/// let shape = SpectralShape::new(&mesh, &[0.0, 2.0, 2.0, 2.0], phi.as_ref(), &mass)?;
/// let start = Mat::<f64>::identity(2, 2);
/// let params = ZoomOutParams { k_final: 4, step: 1, samples: ZoomOutSamples::All, ..Default::default() };
/// let refined = zoomout(&shape, &shape, start.as_ref(), &params)?;
/// assert_eq!((refined.fmap_12.nrows(), refined.fmap_12.ncols()), (4, 4));
/// assert_eq!(refined.info.iterations, 2);
/// # Ok::<(), shape_corr::DenseMapError>(())
/// ```
pub fn zoomout(
    source: &SpectralShape<'_>,
    target: &SpectralShape<'_>,
    fmap_12: MatRef<'_, f64>,
    params: &ZoomOutParams,
) -> Result<ZoomOut, DenseMapError> {
    ZoomOutPlan::new(source, target, params)?.refine(fmap_12)
}

/// What [`zoomout`] computes once for two shapes and its parameters and
/// shares between every map refined between them: the samples and their
/// bases, the heat kernel guidance, and the target rows of every basis size
/// grouped for the pruned nearest-neighbour search (built on first use).
/// The mirror repair refines up to seven maps between the same two shapes.
///
/// # Example
/// ```
/// use faer::Mat;
/// use shape_corr::{SpectralShape, ZoomOutParams, ZoomOutPlan, ZoomOutSamples};
/// use shape_features::icosphere;
/// let mesh = icosphere(2);
/// let n = mesh.n_vertices();
/// let mass = vec![1.0 / n as f64; n];
/// let phi = Mat::from_fn(n, 4, |v, j| if j == 0 { 1.0 } else { mesh.vertices()[v][j - 1] * 3f64.sqrt() });
/// let shape = SpectralShape::new(&mesh, &[0.0, 2.0, 2.0, 2.0], phi.as_ref(), &mass)?;
/// let params = ZoomOutParams { k_final: 4, step: 1, samples: ZoomOutSamples::All, ..Default::default() };
/// let plan = ZoomOutPlan::new(&shape, &shape, &params)?;
/// // Two maps refined with the same samples: from 2 x 2 and from 3 x 3 to 4 x 4.
/// for k in [2, 3] {
///     let refined = plan.refine(Mat::<f64>::identity(k, k).as_ref())?;
///     assert_eq!((refined.fmap_12.nrows(), refined.info.iterations), (4, 4 - k));
/// }
/// # Ok::<(), shape_corr::DenseMapError>(())
/// ```
#[derive(Debug)]
pub struct ZoomOutPlan<'s, 'a> {
    source: &'s SpectralShape<'a>,
    target: &'s SpectralShape<'a>,
    params: ZoomOutParams,
    samples1: Vec<usize>,
    samples2: Vec<usize>,
    /// All basis functions at the samples: `s1 x source.n_eigen()`.
    sub1: Mat<f64>,
    /// `s2 x target.n_eigen()`.
    sub2: Mat<f64>,
    /// `sub1` with each row scaled by its least-squares weight.
    weighted1: Mat<f64>,
    /// `weighted1ᵀ sub1`: the normal matrix of every fit (leading blocks).
    gram1: Mat<f64>,
    /// Standardised log heat kernel signatures of every vertex, one column
    /// per time (`None` without guidance).
    guides: Option<(Mat<f64>, Mat<f64>)>,
    /// Cluster centres (indices of target samples) of the iterations.
    sample_centres: Vec<usize>,
    /// Cluster centres (target vertices) of the final conversion.
    vertex_centres: Vec<usize>,
    /// Target sample rows of basis size `k2`, at index `k2`.
    sample_databases: Vec<OnceLock<ClusteredRows>>,
    /// The target samples matched back to the source (none for plain
    /// ZoomOut): their vertices, their rows of every target basis function
    /// (`m x target.n_eigen()`) and their least-squares weights.
    reverse_vertices: Vec<usize>,
    reverse_rows: Mat<f64>,
    reverse_weights: Vec<f64>,
    /// Source sample rows of basis size `k1`, at index `k1`, searched by the
    /// reverse matches.
    source_databases: Vec<OnceLock<ClusteredRows>>,
    /// Cluster centres (indices of source samples) of those searches.
    source_centres: Vec<usize>,
    /// Target vertex rows of basis size `k2`, at index `k2`.
    vertex_databases: Vec<OnceLock<ClusteredRows>>,
}

impl<'s, 'a> ZoomOutPlan<'s, 'a> {
    /// Samples both shapes and computes the guidance.
    ///
    /// # Errors
    /// [`DenseMapError::InvalidParameter`] for `step == 0` or a sample count
    /// of 0; errors of the farthest-point sampling.
    pub fn new(
        source: &'s SpectralShape<'a>,
        target: &'s SpectralShape<'a>,
        params: &ZoomOutParams,
    ) -> Result<Self, DenseMapError> {
        if params.step == 0 {
            return Err(DenseMapError::InvalidParameter {
                name: "step",
                problem: "must be at least 1".into(),
            });
        }
        let (sampled1, sampled2) = rayon::join(
            || samples_of(source, params.samples),
            || samples_of(target, params.samples),
        );
        let ((samples1, weights1), (samples2, weights2)) = (sampled1?, sampled2?);
        let phi1 = source.eigenvectors();
        let phi2 = target.eigenvectors();
        let sub1 = Mat::from_fn(samples1.len(), phi1.ncols(), |s, j| phi1[(samples1[s], j)]);
        let sub2 = Mat::from_fn(samples2.len(), phi2.ncols(), |s, j| phi2[(samples2[s], j)]);
        let weighted1 = Mat::from_fn(sub1.nrows(), sub1.ncols(), |s, j| {
            weights1[s] * sub1[(s, j)]
        });
        let gram1 = weighted1.transpose() * &sub1;
        let guides = (params.hks_weight > 0.0).then(|| hks_guidance(source, target));
        // Cluster centres of the exact pruned nearest-neighbour searches:
        // about 6 sqrt(n) rows balance the centre products against the
        // opened clusters. Farthest-point samples come in sampling order, so
        // a prefix is spread evenly; other samples are strided.
        let in_sampling_order = matches!(
            params.samples,
            ZoomOutSamples::FarthestPoint { count } if count < target.n_vertices()
        );
        let sample_centres = centres(samples2.len(), samples2.len(), in_sampling_order);
        let vertex_centres: Vec<usize> =
            centres(samples2.len(), target.n_vertices(), in_sampling_order)
                .into_iter()
                .map(|s| samples2[s])
                .collect();
        let reverse = if params.reverse_samples == 0 {
            Vec::new()
        } else {
            spread(samples2.len(), params.reverse_samples, in_sampling_order)
        };
        let scale =
            weights1.iter().sum::<f64>() / reverse.iter().map(|&t| weights2[t]).sum::<f64>();
        let reverse_weights = reverse.iter().map(|&t| scale * weights2[t]).collect();
        let reverse_vertices = reverse.iter().map(|&t| samples2[t]).collect();
        let reverse_rows = Mat::from_fn(reverse.len(), sub2.ncols(), |r, j| sub2[(reverse[r], j)]);
        let source_in_sampling_order = matches!(
            params.samples,
            ZoomOutSamples::FarthestPoint { count } if count < source.n_vertices()
        );
        let source_centres = centres(samples1.len(), samples1.len(), source_in_sampling_order);
        let slots = |n: usize| (0..=n).map(|_| OnceLock::new()).collect();
        Ok(Self {
            source,
            target,
            params: params.clone(),
            samples1,
            samples2,
            sub1,
            sub2,
            weighted1,
            gram1,
            guides,
            sample_centres,
            vertex_centres,
            sample_databases: slots(target.n_eigen()),
            vertex_databases: slots(target.n_eigen()),
            reverse_vertices,
            reverse_rows,
            reverse_weights,
            source_databases: slots(source.n_eigen()),
            source_centres,
        })
    }

    /// `rows` with the weighted guidance of `vertices` appended (`None`: row
    /// `r` is vertex `r`); `rows` itself without guidance.
    fn guided<'m>(
        &self,
        rows: MatRef<'m, f64>,
        vertices: Option<&[usize]>,
        source_side: bool,
    ) -> Cow<'m, f64> {
        let Some((g1, g2)) = &self.guides else {
            return Cow::View(rows);
        };
        let g = if source_side { g1 } else { g2 };
        let w = self.params.hks_weight;
        Cow::Owned(Mat::from_fn(
            rows.nrows(),
            rows.ncols() + g.ncols(),
            |r, j| {
                if j < rows.ncols() {
                    rows[(r, j)]
                } else {
                    w * g[(vertices.map_or(r, |v| v[r]), j - rows.ncols())]
                }
            },
        ))
    }

    /// The source sample nearest to each reverse target sample under
    /// `fmap_12` (`k2 x k1`): the row of `Φ1` nearest to the target's row of
    /// `Φ2 fmap_12`, both with the guidance; empty for plain ZoomOut.
    fn reverse_matches(&self, fmap_12: MatRef<'_, f64>) -> Vec<usize> {
        if self.reverse_vertices.is_empty() {
            return Vec::new();
        }
        let (k2, k1) = (fmap_12.nrows(), fmap_12.ncols());
        let pulled = self.reverse_rows.as_ref().subcols(0, k2) * fmap_12;
        let database = self.source_databases[k1].get_or_init(|| {
            let rows = self.sub1.as_ref().subcols(0, k1);
            let rows = self.guided(rows, Some(&self.samples1), true);
            ClusteredRows::new(rows.as_ref(), &self.source_centres)
        });
        database.nearest(
            self.guided(pulled.as_ref(), Some(&self.reverse_vertices), false)
                .as_ref(),
        )
    }

    /// Refines `fmap_12` (`k2 x k1`) as [`zoomout`] does.
    ///
    /// # Errors
    /// [`DenseMapError::BasisTooLarge`] if `fmap_12` is larger than a basis,
    /// [`DenseMapError::SingularSystem`] if the samples cannot fit the basis.
    pub fn refine(&self, fmap_12: MatRef<'_, f64>) -> Result<ZoomOut, DenseMapError> {
        let (source, target) = (self.source, self.target);
        let (mut k1, mut k2) = (fmap_12.ncols(), fmap_12.nrows());
        source.check_k(k1, DenseShapeSide::Source)?;
        target.check_k(k2, DenseShapeSide::Target)?;
        let final1 = self.params.k_final.min(source.n_eigen()).max(k1);
        let final2 = self.params.k_final.min(target.n_eigen()).max(k2);
        let mut c = fmap_12.to_owned();
        let mut iterations = 0;
        let mut last_change = 0.0;
        let mut previous: Option<Vec<usize>> = None;
        while k1 < final1 || k2 < final2 {
            let embedding = self.sub1.as_ref().subcols(0, k1) * c.transpose();
            let database = self.sample_databases[k2].get_or_init(|| {
                let rows = self.sub2.as_ref().subcols(0, k2);
                let rows = self.guided(rows, Some(&self.samples2), false);
                ClusteredRows::new(rows.as_ref(), &self.sample_centres)
            });
            let matches = database.nearest(
                self.guided(embedding.as_ref(), Some(&self.samples1), true)
                    .as_ref(),
            );
            if let Some(prev) = &previous {
                let changed = prev.iter().zip(&matches).filter(|(a, b)| a != b).count();
                last_change = changed as f64 / matches.len() as f64;
            }
            let reverse_matches = self.reverse_matches(c.as_ref());
            k1 = (k1 + self.params.step).min(final1);
            k2 = (k2 + self.params.step).min(final2);
            let backward = Backward {
                phi1: self.sub1.as_ref(),
                targets: self.reverse_rows.as_ref(),
                sources: &reverse_matches,
                weights: &self.reverse_weights,
            };
            c = fit_on_samples(
                self.weighted1.as_ref(),
                self.gram1.as_ref(),
                k1,
                self.sub2.as_ref().subcols(0, k2),
                &matches,
                &backward,
            )?;
            previous = Some(matches);
            iterations += 1;
        }
        // The final map at full resolution (p2p_from_fmap's nearest
        // neighbours, pruned by clusters around the target samples: O(n s k)
        // instead of O(n1 n2 k)).
        let embedding = source.basis(k1, DenseShapeSide::Source)? * c.transpose();
        let database = self.vertex_databases[k2].get_or_init(|| {
            let rows = self.guided(target.eigenvectors().subcols(0, k2), None, false);
            ClusteredRows::new(rows.as_ref(), &self.vertex_centres)
        });
        let p2p_12 = database.nearest(self.guided(embedding.as_ref(), None, true).as_ref());
        let gram = c.transpose() * &c;
        let defect: f64 = (0..k1)
            .flat_map(|i| (0..k1).map(move |j| (i, j)))
            .map(|(i, j)| (gram[(i, j)] - f64::from(u8::from(i == j))).powi(2))
            .sum();
        Ok(ZoomOut {
            fmap_12: c,
            p2p_12,
            info: ZoomOutInfo {
                iterations,
                k_source: k1,
                k_target: k2,
                last_change,
                orthogonality_residual: (defect / k1 as f64).sqrt(),
                source_samples: self.samples1.len(),
                target_samples: self.samples2.len(),
            },
        })
    }
}

/// A matrix or a view of one.
enum Cow<'m, T> {
    View(MatRef<'m, T>),
    Owned(Mat<T>),
}

impl<T> Cow<'_, T> {
    fn as_ref(&self) -> MatRef<'_, T> {
        match self {
            Cow::View(m) => *m,
            Cow::Owned(m) => m.as_ref(),
        }
    }
}

/// Indices into `n` samples used as cluster centres of a search among
/// `n_database` rows: about `6 sqrt(n_database)` of them, as [`spread`].
pub(crate) fn centres(n: usize, n_database: usize, in_sampling_order: bool) -> Vec<usize> {
    spread(
        n,
        (6.0 * (n_database as f64).sqrt()).ceil() as usize,
        in_sampling_order,
    )
}

/// `count` indices (at least 1, at most `n`) into `n` samples, spread evenly
/// over the shape: a prefix of farthest-point samples in sampling order,
/// strided otherwise.
fn spread(n: usize, count: usize, in_sampling_order: bool) -> Vec<usize> {
    let count = count.clamp(1, n.max(1));
    if in_sampling_order {
        (0..count.min(n)).collect()
    } else {
        (0..n).step_by((n / count).max(1)).take(count).collect()
    }
}

/// The reverse matches of a ZoomOut step: the target samples' basis rows
/// `targets`, the source samples `sources` (rows of `phi1`) they match, and
/// their weights; all empty for plain ZoomOut.
struct Backward<'m> {
    /// Every source basis function at the samples (the leading `k1` used).
    phi1: MatRef<'m, f64>,
    /// Every target basis function at the reverse samples (the leading
    /// `k2` used).
    targets: MatRef<'m, f64>,
    sources: &'m [usize],
    weights: &'m [f64],
}

/// `C = Xᵀ` with `X = argmin Σ_s w_s ||phi1[s] X - phi2[m_s]||² + Σ_t u_t
/// ||phi1[r_t] X - phi2[t]||²`: `k2 x k1` (`phi1` the first `k1` basis
/// functions at the samples; the second sum over the reverse matches
/// `backward`, none for plain ZoomOut).
///
/// `weighted` holds the rows `w_s phi1[s]` and `gram` is `Σ_s w_s phi1[s]ᵀ
/// phi1[s]`, both at least as wide as `phi1` (their leading columns are
/// used): they do not depend on the matches, so ZoomOut computes them once.
fn fit_on_samples(
    weighted: MatRef<'_, f64>,
    gram: MatRef<'_, f64>,
    k1: usize,
    phi2: MatRef<'_, f64>,
    matches: &[usize],
    backward: &Backward<'_>,
) -> Result<Mat<f64>, DenseMapError> {
    let Backward {
        phi1,
        targets,
        sources,
        weights,
    } = *backward;
    let weighted = weighted.subcols(0, k1);
    let pulled = Mat::from_fn(weighted.nrows(), phi2.ncols(), |s, j| phi2[(matches[s], j)]);
    let from = Mat::from_fn(sources.len(), k1, |r, j| phi1[(sources[r], j)]);
    let from_weighted = Mat::from_fn(sources.len(), k1, |r, j| weights[r] * from[(r, j)]);
    let to = targets.subcols(0, phi2.ncols());
    let normal = gram.submatrix(0, 0, k1, k1) + from_weighted.transpose() * &from;
    let rhs = weighted.transpose() * &pulled + from_weighted.transpose() * to;
    let llt = normal
        .llt(Side::Lower)
        .map_err(|_| DenseMapError::SingularSystem)?;
    Ok(llt.solve(&rhs).transpose().to_owned())
}

/// The sampled vertices of a shape and their least-squares weights.
pub(crate) fn samples_of(
    shape: &SpectralShape<'_>,
    samples: ZoomOutSamples,
) -> Result<(Vec<usize>, Vec<f64>), DenseMapError> {
    let n = shape.n_vertices();
    let mass = shape.mass();
    let all = || ((0..n).collect(), mass.to_vec());
    let empty = || DenseMapError::InvalidParameter {
        name: "samples",
        problem: "sample count must be at least 1".into(),
    };
    Ok(match samples {
        ZoomOutSamples::All => all(),
        ZoomOutSamples::FarthestPoint { count: 0 } | ZoomOutSamples::Random { count: 0, .. } => {
            return Err(empty());
        }
        ZoomOutSamples::FarthestPoint { count } | ZoomOutSamples::Random { count, .. }
            if count >= n =>
        {
            all()
        }
        ZoomOutSamples::FarthestPoint { count } => {
            let geodesics = EdgeGeodesics::new(shape.mesh());
            let vertices = farthest_point_sampling(&geodesics, count, &[])?;
            let weights = vec![1.0 / vertices.len() as f64; vertices.len()];
            (vertices, weights)
        }
        ZoomOutSamples::Random { count, seed } => {
            let mut rng = Pcg64::seed_from_u64(seed);
            let mut vertices = sample(&mut rng, n, count).into_vec();
            vertices.sort_unstable();
            let weights = vertices.iter().map(|&v| mass[v]).collect();
            (vertices, weights)
        }
    })
}
