//! The heat method for geodesic distance (Crane, Weischedel, Wardetzky 2013).

use faer::Mat;
use faer::Side;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use rayon::prelude::*;

use crate::error::SolverError;
use crate::laplacian::{cotan_laplacian, lumped_mass};
use crate::mesh::{TriMesh, cross, dot, norm, sub};

/// Boundary conditions of the heat-flow step of [`HeatGeodesics`] on meshes
/// with boundary (closed meshes are unaffected).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HeatBoundary {
    /// Zero normal derivative (the natural condition of the cotangent
    /// Laplacian): isolines meet the boundary at right angles, which bends
    /// them near the boundary. The default: no extra cost, and the more
    /// accurate choice in some measured cases (see [`HeatBoundary::Averaged`]).
    #[default]
    Neumann,
    /// The mean of the Neumann solution and the solution with `u = 0` on the
    /// boundary, as suggested by Crane et al. (section 3.3); costs one more
    /// factorisation and solve when the mesh has a boundary. Measured in
    /// `docs/geodesics.md`: better on a flat square for most sources, worse on
    /// an open cylinder with the source in the middle ring.
    Averaged,
}

/// Parameters of [`HeatGeodesics`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeatParams {
    /// Diffusion time as a multiple of the squared mean edge length
    /// (`t = time_factor * h^2`). Crane et al. recommend 1; larger values
    /// smooth the distance (less accurate, more robust on noisy meshes).
    pub time_factor: f64,
    /// Boundary conditions of the heat step (default [`HeatBoundary::Neumann`]).
    pub boundary: HeatBoundary,
}

impl Default for HeatParams {
    fn default() -> Self {
        Self {
            time_factor: 1.0,
            boundary: HeatBoundary::default(),
        }
    }
}

/// Geodesic distance by the heat method: a reusable pair of sparse Cholesky
/// factorisations.
///
/// For sources `γ` the method (1) diffuses heat for a short time `t`,
/// `(M + t L) u = δ_γ` (one backward Euler step), (2) normalises the
/// per-face gradient to `X = -∇u / |∇u|`, and (3) solves the Poisson problem
/// `L φ = ∇·X`; `φ` shifted so that its minimum over the sources is 0 is the
/// distance. `L` is [`cotan_laplacian`] (positive semidefinite), `M` is
/// [`lumped_mass`] and `t = time_factor * h²` with `h` the mean edge length.
///
/// Both matrices are factorised once in [`HeatGeodesics::new`]; every query
/// costs two sparse triangular solve pairs plus O(F) work per source, and many
/// sources are solved together as one block of right-hand sides.
///
/// Conventions:
/// - **Boundary** (meshes with boundary edges, i.e. edges of a single face):
///   the heat step uses [`HeatParams::boundary`], by default Neumann (the
///   average of Neumann and Dirichlet solutions is an option); the Poisson
///   step always uses the natural (Neumann) condition. Accuracy on a flat square for both choices:
///   `docs/geodesics.md`.
/// - **Poisson null space**: `L` is singular (constants per connected
///   component). One vertex per component is pinned to 0 (its row and column
///   replaced by the identity); the discrete divergence sums to zero on every
///   component, so this gives the exact solution up to a constant, without
///   the precision loss of a regularisation. Components are those of the
///   sparsity graph of `L` (faces that `cotan_laplacian` drops as degenerate
///   connect nothing).
/// - **Unreachable vertices**: vertices in components without a source get
///   [`f64::INFINITY`].
/// - Near a source, values can be slightly negative (the method is a smooth
///   approximation, not an upper bound like [`crate::EdgeGeodesics`]).
///
/// Reference: K. Crane, C. Weischedel, M. Wardetzky, "Geodesics in heat: a new
/// approach to computing distance based on heat flow", ACM TOG 32(5), 2013.
///
/// # Example
/// ```
/// use shape_features::{icosphere, HeatGeodesics, HeatParams};
/// let sphere = icosphere(3);
/// let heat = HeatGeodesics::new(&sphere, &HeatParams::default())?;
/// let d = heat.distances(&[0])?;
/// // The farthest point is the antipode, at great-circle distance pi.
/// let far = d.iter().copied().fold(0.0, f64::max);
/// assert!((far - std::f64::consts::PI).abs() < 0.05 * std::f64::consts::PI);
/// # Ok::<(), shape_features::SolverError>(())
/// ```
#[derive(Debug)]
pub struct HeatGeodesics {
    n_vertices: usize,
    faces: Vec<[usize; 3]>,
    /// Per face: area and the gradients of the three hat functions.
    areas: Vec<f64>,
    gradients: Vec<[[f64; 3]; 3]>,
    /// Connected component of every vertex and the pinned vertex of each.
    component: Vec<usize>,
    pins: Vec<usize>,
    time: f64,
    heat: Llt<usize, f64>,
    /// Heat matrix with identity rows at the boundary vertices, when the
    /// boundary condition is averaged and the mesh has a boundary.
    dirichlet: Option<(Llt<usize, f64>, Vec<usize>)>,
    poisson: Llt<usize, f64>,
}

/// Right-hand sides solved together in [`HeatGeodesics::distances_from_each`].
const BLOCK: usize = 32;

impl HeatGeodesics {
    /// Builds and factorises the heat and Poisson matrices of `mesh`.
    ///
    /// # Errors
    /// [`SolverError::InvalidArgument`] if `params.time_factor` is not
    /// positive and finite; [`SolverError::Factorization`] if a matrix is not
    /// numerically positive definite (for example a component made only of
    /// degenerate faces).
    ///
    /// Complexity: two sparse Cholesky factorisations (AMD ordering), roughly
    /// O(V^1.5) on surface meshes.
    pub fn new(mesh: &TriMesh, params: &HeatParams) -> Result<Self, SolverError> {
        if !(params.time_factor.is_finite() && params.time_factor > 0.0) {
            return Err(SolverError::InvalidArgument(format!(
                "time_factor must be positive and finite, got {}",
                params.time_factor
            )));
        }
        let n = mesh.n_vertices();
        let laplacian = cotan_laplacian(mesh);
        let mass = lumped_mass(mesh);
        let h = mean_edge_length(mesh);
        let time = params.time_factor * h * h;

        let mut heat_triplets = Vec::with_capacity(laplacian.compute_nnz() + n);
        let mut structure: Vec<Vec<usize>> = vec![Vec::new(); n];
        for j in 0..n {
            for (&i, &v) in laplacian
                .row_idx_of_col_raw(j)
                .iter()
                .zip(laplacian.val_of_col(j))
            {
                heat_triplets.push(Triplet::new(i, j, time * v));
                if i != j {
                    structure[j].push(i);
                }
            }
        }
        // A vertex with no mass and no stiffness (in no face) gets the
        // identity, so that it is its own, source-free component.
        let mut diagonal = mass.clone();
        for j in 0..n {
            if mass[j] <= 0.0 && structure[j].is_empty() {
                diagonal[j] = 1.0;
            }
        }
        heat_triplets.extend((0..n).map(|i| Triplet::new(i, i, diagonal[i])));
        let heat = factorize(&heat_triplets, n)?;
        let boundary = boundary_vertices(mesh);
        let dirichlet = if params.boundary == HeatBoundary::Averaged && !boundary.is_empty() {
            let mut on_boundary = vec![false; n];
            for &b in &boundary {
                on_boundary[b] = true;
            }
            heat_triplets.retain(|t| !on_boundary[t.row] && !on_boundary[t.col]);
            heat_triplets.extend(boundary.iter().map(|&b| Triplet::new(b, b, 1.0)));
            Some((factorize(&heat_triplets, n)?, boundary))
        } else {
            None
        };

        let (component, pins) = components(&structure);
        let mut pinned = vec![false; n];
        for &p in &pins {
            pinned[p] = true;
        }
        let mut poisson_triplets = Vec::with_capacity(laplacian.compute_nnz());
        for j in 0..n {
            if pinned[j] {
                continue;
            }
            for (&i, &v) in laplacian
                .row_idx_of_col_raw(j)
                .iter()
                .zip(laplacian.val_of_col(j))
            {
                if !pinned[i] {
                    poisson_triplets.push(Triplet::new(i, j, v));
                }
            }
        }
        poisson_triplets.extend(pins.iter().map(|&p| Triplet::new(p, p, 1.0)));
        let poisson = factorize(&poisson_triplets, n)?;

        let mut areas = Vec::with_capacity(mesh.n_faces());
        let mut gradients = Vec::with_capacity(mesh.n_faces());
        for f in 0..mesh.n_faces() {
            let [a, b, c] = mesh.face_corners(f);
            let normal = cross(sub(b, a), sub(c, a));
            let twice_area = norm(normal);
            if twice_area > 0.0 {
                let unit = normal.map(|x| x / twice_area);
                let g = |e: [f64; 3]| cross(unit, e).map(|x| x / twice_area);
                areas.push(0.5 * twice_area);
                gradients.push([g(sub(c, b)), g(sub(a, c)), g(sub(b, a))]);
            } else {
                areas.push(0.0);
                gradients.push([[0.0; 3]; 3]);
            }
        }
        Ok(Self {
            n_vertices: n,
            faces: mesh.faces().to_vec(),
            areas,
            gradients,
            component,
            pins,
            time,
            heat,
            dirichlet,
            poisson,
        })
    }

    /// Number of vertices of the mesh.
    pub fn n_vertices(&self) -> usize {
        self.n_vertices
    }

    /// The diffusion time `t` used.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Approximate geodesic distance from every vertex to the nearest of
    /// `sources`.
    ///
    /// # Returns
    /// `n_vertices()` values, minimum 0 over the sources of each component,
    /// [`f64::INFINITY`] in components without a source.
    ///
    /// # Errors
    /// [`SolverError::InvalidArgument`] if `sources` is empty;
    /// [`SolverError::VertexOutOfBounds`] if a source is not a vertex.
    ///
    /// Complexity: two pairs of sparse triangular solves plus O(F).
    ///
    /// # Example
    /// ```
    /// use shape_features::{icosphere, HeatGeodesics, HeatParams};
    /// let heat = HeatGeodesics::new(&icosphere(3), &HeatParams::default())?;
    /// let north_and_south = heat.distances(&[0, 3])?; // vertices 0 and 3 are antipodal
    /// let far = north_and_south.iter().copied().fold(0.0, f64::max);
    /// assert!((far - std::f64::consts::FRAC_PI_2).abs() < 0.05);
    /// # Ok::<(), shape_features::SolverError>(())
    /// ```
    pub fn distances(&self, sources: &[usize]) -> Result<Vec<f64>, SolverError> {
        self.check_sources(sources)?;
        if sources.is_empty() {
            return Err(SolverError::InvalidArgument(
                "the heat method needs at least one source".into(),
            ));
        }
        let mut fields = self.solve_block(&[sources]);
        Ok(fields.pop().expect("one field per block column"))
    }

    /// One approximate distance field per source, solved in blocks of
    /// right-hand sides.
    ///
    /// # Returns
    /// `sources.len()` vectors of length `n_vertices()`; `[i][v]` is the
    /// distance from `sources[i]` to `v`.
    ///
    /// # Errors
    /// [`SolverError::VertexOutOfBounds`] if a source is not a vertex.
    ///
    /// Complexity: per block of 32 sources, two blocked pairs of sparse
    /// triangular solves plus O(32 F) parallel work.
    ///
    /// # Example
    /// ```
    /// use shape_features::{icosphere, HeatGeodesics, HeatParams};
    /// let heat = HeatGeodesics::new(&icosphere(3), &HeatParams::default())?;
    /// let fields = heat.distances_from_each(&[0, 3])?;
    /// // Approximately symmetric: d(0, 3) ~ d(3, 0) ~ pi.
    /// assert!((fields[0][3] - fields[1][0]).abs() < 0.02);
    /// # Ok::<(), shape_features::SolverError>(())
    /// ```
    pub fn distances_from_each(&self, sources: &[usize]) -> Result<Vec<Vec<f64>>, SolverError> {
        self.check_sources(sources)?;
        let mut out = Vec::with_capacity(sources.len());
        for chunk in sources.chunks(BLOCK) {
            let groups: Vec<&[usize]> = chunk.iter().map(std::slice::from_ref).collect();
            out.extend(self.solve_block(&groups));
        }
        Ok(out)
    }

    fn check_sources(&self, sources: &[usize]) -> Result<(), SolverError> {
        match sources.iter().find(|&&s| s >= self.n_vertices) {
            Some(&vertex) => Err(SolverError::VertexOutOfBounds {
                vertex,
                vertex_count: self.n_vertices,
            }),
            None => Ok(()),
        }
    }

    /// Distance fields for each group of (valid, non-empty) sources.
    fn solve_block(&self, groups: &[&[usize]]) -> Vec<Vec<f64>> {
        let n = self.n_vertices;
        let k = groups.len();
        let mut heat = Mat::<f64>::zeros(n, k);
        for (j, group) in groups.iter().enumerate() {
            for &s in *group {
                heat[(s, j)] = 1.0;
            }
        }
        if let Some((dirichlet, boundary)) = &self.dirichlet {
            let mut clamped = heat.clone();
            for j in 0..k {
                let column = clamped.col_as_slice_mut(j);
                for &b in boundary {
                    column[b] = 0.0;
                }
            }
            self.heat.solve_in_place(heat.as_mut());
            dirichlet.solve_in_place(clamped.as_mut());
            for j in 0..k {
                let average = heat.col_as_slice_mut(j);
                for (u, &w) in average.iter_mut().zip(clamped.col_as_slice(j)) {
                    *u = 0.5 * (*u + w);
                }
            }
        } else {
            self.heat.solve_in_place(heat.as_mut());
        }

        let divergences: Vec<Vec<f64>> = (0..k)
            .into_par_iter()
            .map(|j| self.divergence(heat.col_as_slice(j)))
            .collect();
        drop(heat);
        let mut potential = Mat::<f64>::from_fn(n, k, |i, j| divergences[j][i]);
        drop(divergences);
        self.poisson.solve_in_place(potential.as_mut());

        groups
            .iter()
            .enumerate()
            .map(|(j, group)| {
                let phi = potential.col_as_slice(j);
                let mut shift = vec![f64::INFINITY; self.pins.len()];
                for &s in *group {
                    let c = self.component[s];
                    shift[c] = shift[c].min(phi[s]);
                }
                (0..n)
                    .map(|v| {
                        let base = shift[self.component[v]];
                        if base.is_finite() {
                            phi[v] - base
                        } else {
                            f64::INFINITY
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// Integrated divergence of the normalised negative gradient of `u`,
    /// `b_i = Σ_f A_f ∇φ_i · X_f` (the right-hand side of `L φ = b` with the
    /// positive semidefinite `L`), zero at the pinned vertices.
    fn divergence(&self, u: &[f64]) -> Vec<f64> {
        let mut b = vec![0.0; self.n_vertices];
        for (f, face) in self.faces.iter().enumerate() {
            let area = self.areas[f];
            if area == 0.0 {
                continue;
            }
            let g = &self.gradients[f];
            let mut grad = [0.0; 3];
            for k in 0..3 {
                for c in 0..3 {
                    grad[c] += u[face[k]] * g[k][c];
                }
            }
            let len = norm(grad);
            if len == 0.0 || !len.is_finite() {
                continue;
            }
            let x = grad.map(|c| -c / len);
            for k in 0..3 {
                b[face[k]] += area * dot(g[k], x);
            }
        }
        for &p in &self.pins {
            b[p] = 0.0;
        }
        b
    }
}

/// Heat-method geodesic distance from every vertex of `mesh` to the nearest of
/// `sources` with default parameters: one-shot form of
/// [`HeatGeodesics::distances`] (factorises and discards; keep a
/// [`HeatGeodesics`] for repeated queries).
///
/// # Errors
/// As [`HeatGeodesics::new`] and [`HeatGeodesics::distances`].
///
/// # Example
/// ```
/// let plane = shape_features::grid(20, 20, 1.0, 1.0);
/// let d = shape_features::heat_distances(&plane, &[0])?;
/// // The far corner is sqrt(2) away; the boundary bends the field a little.
/// assert!((d[440] - 2f64.sqrt()).abs() < 0.1);
/// # Ok::<(), shape_features::SolverError>(())
/// ```
pub fn heat_distances(mesh: &TriMesh, sources: &[usize]) -> Result<Vec<f64>, SolverError> {
    HeatGeodesics::new(mesh, &HeatParams::default())?.distances(sources)
}

/// Vertices on a boundary edge (an edge of exactly one face), sorted.
fn boundary_vertices(mesh: &TriMesh) -> Vec<usize> {
    let mut edges: Vec<(usize, usize)> = mesh
        .faces()
        .iter()
        .flat_map(|f| (0..3).map(move |k| (f[k].min(f[(k + 1) % 3]), f[k].max(f[(k + 1) % 3]))))
        .collect();
    edges.sort_unstable();
    let mut boundary = Vec::new();
    let mut i = 0;
    while i < edges.len() {
        let mut j = i + 1;
        while j < edges.len() && edges[j] == edges[i] {
            j += 1;
        }
        if j - i == 1 {
            boundary.extend([edges[i].0, edges[i].1]);
        }
        i = j;
    }
    boundary.sort_unstable();
    boundary.dedup();
    boundary
}

fn mean_edge_length(mesh: &TriMesh) -> f64 {
    crate::EdgeGeodesics::new(mesh).mean_edge_length()
}

fn factorize(
    triplets: &[Triplet<usize, usize, f64>],
    n: usize,
) -> Result<Llt<usize, f64>, SolverError> {
    let matrix = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, triplets)
        .map_err(|e| SolverError::Factorization(format!("{e:?}")))?;
    let symbolic = SymbolicLlt::try_new(matrix.symbolic(), Side::Lower)
        .map_err(|e| SolverError::Factorization(format!("{e:?}")))?;
    Llt::try_new_with_symbolic(symbolic, matrix.as_ref(), Side::Lower)
        .map_err(|e| SolverError::Factorization(e.to_string()))
}

/// Connected components of the graph given by adjacency lists; returns the
/// component of every vertex and the smallest vertex of each component.
fn components(adjacency: &[Vec<usize>]) -> (Vec<usize>, Vec<usize>) {
    let n = adjacency.len();
    let mut component = vec![usize::MAX; n];
    let mut representatives = Vec::new();
    let mut stack = Vec::new();
    for start in 0..n {
        if component[start] != usize::MAX {
            continue;
        }
        let c = representatives.len();
        representatives.push(start);
        component[start] = c;
        stack.push(start);
        while let Some(v) = stack.pop() {
            for &u in &adjacency[v] {
                if component[u] == usize::MAX {
                    component[u] = c;
                    stack.push(u);
                }
            }
        }
    }
    (component, representatives)
}
