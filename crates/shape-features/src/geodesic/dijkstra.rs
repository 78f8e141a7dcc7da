//! Dijkstra's algorithm on the mesh edge graph.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

use rayon::prelude::*;

use crate::error::SolverError;
use crate::mesh::{Adjacency, TriMesh, norm, sub};

/// Shortest-path distances along mesh edges, weighted by Euclidean edge length.
///
/// This is the graph geodesic used by Remil et al. (2018) and by the Princeton
/// Surface Correspondence Benchmark's evaluator: it overestimates the true
/// geodesic distance (paths are restricted to edges; about 5-8% on an
/// icosphere, see `docs/geodesics.md`) but needs no linear solve.
///
/// The graph is built once (CSR, O(F log F)); every query is a Dijkstra search
/// with a binary heap and lazy deletion, O((V + E) log V). Vertices that no
/// source can reach (other connected components) get [`f64::INFINITY`].
///
/// # Example
/// ```
/// use shape_features::{grid, EdgeGeodesics};
/// // 4 x 1 cells of size 1: vertex 4 is four unit edges away from vertex 0.
/// let plane = grid(4, 1, 4.0, 1.0);
/// let geodesics = EdgeGeodesics::new(&plane);
/// let d = geodesics.distances(&[0])?;
/// assert!((d[4] - 4.0).abs() < 1e-12);
/// # Ok::<(), shape_features::SolverError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct EdgeGeodesics {
    offsets: Vec<usize>,
    targets: Vec<usize>,
    weights: Vec<f64>,
}

/// A heap entry ordered so that [`BinaryHeap`] (a max-heap) pops the smallest
/// distance first.
#[derive(Debug, Clone, Copy)]
pub(crate) struct MinEntry {
    pub(crate) dist: f64,
    pub(crate) vertex: usize,
}

impl PartialEq for MinEntry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for MinEntry {}

impl PartialOrd for MinEntry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for MinEntry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .dist
            .total_cmp(&self.dist)
            .then_with(|| other.vertex.cmp(&self.vertex))
    }
}

/// Reusable scratch of one search: tentative distances (kept at infinity
/// between searches), the list of touched vertices and the heap.
struct Workspace {
    dist: Vec<f64>,
    touched: Vec<usize>,
    heap: BinaryHeap<MinEntry>,
}

impl Workspace {
    fn new(n: usize) -> Self {
        Self {
            dist: vec![f64::INFINITY; n],
            touched: Vec::new(),
            heap: BinaryHeap::new(),
        }
    }

    fn reset(&mut self) {
        for &v in &self.touched {
            self.dist[v] = f64::INFINITY;
        }
        self.touched.clear();
        self.heap.clear();
    }
}

impl EdgeGeodesics {
    /// Builds the weighted edge graph of `mesh`.
    ///
    /// Complexity: O(F log F) time, O(E) memory.
    pub fn new(mesh: &TriMesh) -> Self {
        let adjacency = Adjacency::new(mesh);
        let n = adjacency.n_vertices();
        let vertices = mesh.vertices();
        let mut offsets = Vec::with_capacity(n + 1);
        let mut targets = Vec::new();
        let mut weights = Vec::new();
        offsets.push(0);
        for v in 0..n {
            for &u in adjacency.neighbors(v) {
                targets.push(u);
                weights.push(norm(sub(vertices[u], vertices[v])));
            }
            offsets.push(targets.len());
        }
        Self {
            offsets,
            targets,
            weights,
        }
    }

    /// Number of vertices of the graph.
    pub fn n_vertices(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Mean length of the mesh edges (each undirected edge counted once), 0
    /// for a mesh without edges.
    pub fn mean_edge_length(&self) -> f64 {
        if self.weights.is_empty() {
            0.0
        } else {
            self.weights.iter().sum::<f64>() / self.weights.len() as f64
        }
    }

    /// Neighbours of `v` with the lengths of the connecting edges.
    pub(crate) fn edges_of(&self, v: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let range = self.offsets[v]..self.offsets[v + 1];
        self.targets[range.clone()]
            .iter()
            .copied()
            .zip(self.weights[range].iter().copied())
    }

    pub(crate) fn check_vertices(&self, vertices: &[usize]) -> Result<(), SolverError> {
        let vertex_count = self.n_vertices();
        match vertices.iter().find(|&&v| v >= vertex_count) {
            Some(&vertex) => Err(SolverError::VertexOutOfBounds {
                vertex,
                vertex_count,
            }),
            None => Ok(()),
        }
    }

    /// Distance from every vertex to the nearest of `sources` (multi-source
    /// Dijkstra).
    ///
    /// # Arguments
    /// * `sources` - vertex indices; duplicates are allowed.
    ///
    /// # Returns
    /// A vector of length `n_vertices()`: 0 at the sources, [`f64::INFINITY`]
    /// where no source is reachable (all of it if `sources` is empty).
    ///
    /// # Errors
    /// [`SolverError::VertexOutOfBounds`] if a source is not a vertex.
    ///
    /// Complexity: O((V + E) log V).
    ///
    /// # Example
    /// ```
    /// use shape_features::{icosphere, EdgeGeodesics};
    /// let geodesics = EdgeGeodesics::new(&icosphere(2));
    /// let (a, b) = (geodesics.distances(&[0])?, geodesics.distances(&[7])?);
    /// let both = geodesics.distances(&[0, 7])?;
    /// assert!((0..both.len()).all(|v| both[v] == a[v].min(b[v])));
    /// # Ok::<(), shape_features::SolverError>(())
    /// ```
    pub fn distances(&self, sources: &[usize]) -> Result<Vec<f64>, SolverError> {
        self.check_vertices(sources)?;
        let mut dist = vec![f64::INFINITY; self.n_vertices()];
        let mut heap = BinaryHeap::new();
        for &s in sources {
            dist[s] = 0.0;
            heap.push(MinEntry {
                dist: 0.0,
                vertex: s,
            });
        }
        self.relax_all(&mut dist, &mut heap);
        Ok(dist)
    }

    /// The nearest of `sources` to every vertex (the geodesic Voronoi cells
    /// of the sources) and its distance, from one multi-source Dijkstra.
    ///
    /// # Returns
    /// `(distance, nearest)`, both of length `n_vertices()`: `distance` as
    /// in [`Self::distances`], `nearest[v]` the position in `sources` of the
    /// source that `distance[v]` is measured from, `None` where no source is
    /// reachable. Ties go to the source whose search arrives first.
    ///
    /// # Errors
    /// [`SolverError::VertexOutOfBounds`] if a source is not a vertex.
    ///
    /// Complexity: O((V + E) log V).
    ///
    /// # Example
    /// ```
    /// use shape_features::{grid, EdgeGeodesics};
    /// // A row of 5 vertices 0..=4 (and the row above): sources at both ends.
    /// let plane = grid(4, 1, 4.0, 1.0);
    /// let (distance, nearest) = EdgeGeodesics::new(&plane).nearest_sources(&[0, 4])?;
    /// assert_eq!((nearest[1], nearest[3]), (Some(0), Some(1)));
    /// assert!((distance[3] - 1.0).abs() < 1e-12);
    /// # Ok::<(), shape_features::SolverError>(())
    /// ```
    pub fn nearest_sources(
        &self,
        sources: &[usize],
    ) -> Result<(Vec<f64>, Vec<Option<usize>>), SolverError> {
        self.check_vertices(sources)?;
        let n = self.n_vertices();
        let mut dist = vec![f64::INFINITY; n];
        let mut nearest = vec![None; n];
        let mut heap = BinaryHeap::new();
        for (index, &s) in sources.iter().enumerate() {
            if dist[s] == 0.0 {
                continue;
            }
            dist[s] = 0.0;
            nearest[s] = Some(index);
            heap.push(MinEntry {
                dist: 0.0,
                vertex: s,
            });
        }
        self.relax_all_with(&mut dist, &mut heap, |u, v| nearest[u] = nearest[v]);
        Ok((dist, nearest))
    }

    /// One distance field per source, computed in parallel (rayon).
    ///
    /// Each worker thread reuses one heap; only the returned fields are
    /// allocated.
    ///
    /// # Returns
    /// `sources.len()` vectors of length `n_vertices()`; entry `[i][v]` is the
    /// distance from `sources[i]` to `v` ([`f64::INFINITY`] if unreachable).
    ///
    /// # Errors
    /// [`SolverError::VertexOutOfBounds`] if a source is not a vertex.
    ///
    /// Complexity: O(S (V + E) log V) work, spread over the rayon pool.
    ///
    /// # Example
    /// ```
    /// use shape_features::{icosphere, EdgeGeodesics};
    /// let geodesics = EdgeGeodesics::new(&icosphere(2));
    /// let fields = geodesics.distances_from_each(&[3, 40])?;
    /// assert_eq!(fields.len(), 2);
    /// assert_eq!(fields[0][40], fields[1][3]);
    /// # Ok::<(), shape_features::SolverError>(())
    /// ```
    pub fn distances_from_each(&self, sources: &[usize]) -> Result<Vec<Vec<f64>>, SolverError> {
        self.check_vertices(sources)?;
        let n = self.n_vertices();
        Ok(sources
            .par_iter()
            .map_init(BinaryHeap::new, |heap, &s| {
                heap.clear();
                let mut dist = vec![f64::INFINITY; n];
                dist[s] = 0.0;
                heap.push(MinEntry {
                    dist: 0.0,
                    vertex: s,
                });
                self.relax_all(&mut dist, heap);
                dist
            })
            .collect())
    }

    /// All pairwise distances among a small set of vertices.
    ///
    /// The search from `points[i]` stops as soon as every `points[j]` with
    /// `j > i` is settled, and the lower triangle is copied from the upper one,
    /// so the result is exactly symmetric. Searches run in parallel with one
    /// reusable workspace per thread.
    ///
    /// # Returns
    /// Row-major `|P| x |P|` matrix: entry `i * points.len() + j` is the
    /// distance between `points[i]` and `points[j]` (0 on the diagonal,
    /// [`f64::INFINITY`] across components).
    ///
    /// # Errors
    /// [`SolverError::VertexOutOfBounds`] if a point is not a vertex.
    ///
    /// Complexity: at most O(P (V + E) log V), usually much less.
    ///
    /// # Example
    /// ```
    /// use shape_features::{grid, EdgeGeodesics};
    /// let plane = grid(2, 2, 2.0, 2.0);
    /// let d = EdgeGeodesics::new(&plane).pairwise(&[0, 2, 8])?;
    /// assert_eq!(d.len(), 9);
    /// assert!((d[1] - 2.0).abs() < 1e-12 && d[1] == d[3]);
    /// # Ok::<(), shape_features::SolverError>(())
    /// ```
    pub fn pairwise(&self, points: &[usize]) -> Result<Vec<f64>, SolverError> {
        self.check_vertices(points)?;
        let p = points.len();
        let n = self.n_vertices();
        let rows: Vec<Vec<f64>> = (0..p)
            .into_par_iter()
            .map_init(
                || Workspace::new(n),
                |work, i| {
                    let mut targets: Vec<usize> = points[i + 1..].to_vec();
                    targets.sort_unstable();
                    targets.dedup();
                    self.search_until_settled(points[i], &targets, work);
                    let row = points[i + 1..].iter().map(|&v| work.dist[v]).collect();
                    work.reset();
                    row
                },
            )
            .collect();
        let mut out = vec![0.0; p * p];
        for (i, row) in rows.iter().enumerate() {
            for (k, &d) in row.iter().enumerate() {
                let j = i + 1 + k;
                out[i * p + j] = d;
                out[j * p + i] = d;
            }
        }
        Ok(out)
    }

    /// The vertices within geodesic distance `radius` of `source`, with their
    /// distances, in order of increasing distance (the source first).
    ///
    /// The search touches only the ball, so it costs O(k log k) for k vertices
    /// found, independent of the mesh size.
    ///
    /// # Errors
    /// [`SolverError::VertexOutOfBounds`] if `source` is not a vertex;
    /// [`SolverError::InvalidArgument`] if `radius` is negative or NaN.
    ///
    /// # Example
    /// ```
    /// use shape_features::{icosphere, EdgeGeodesics};
    /// let geodesics = EdgeGeodesics::new(&icosphere(0));
    /// let ring = geodesics.within(0, 1.1)?; // edge length is about 1.05
    /// assert_eq!(ring.len(), 6); // the vertex and its five neighbours
    /// assert_eq!(ring[0], (0, 0.0));
    /// # Ok::<(), shape_features::SolverError>(())
    /// ```
    pub fn within(&self, source: usize, radius: f64) -> Result<Vec<(usize, f64)>, SolverError> {
        self.check_vertices(&[source])?;
        if radius.is_nan() || radius < 0.0 {
            return Err(SolverError::InvalidArgument(format!(
                "search radius must be non-negative, got {radius}"
            )));
        }
        let mut tentative: HashMap<usize, f64> = HashMap::new();
        let mut heap = BinaryHeap::new();
        let mut found = Vec::new();
        tentative.insert(source, 0.0);
        heap.push(MinEntry {
            dist: 0.0,
            vertex: source,
        });
        while let Some(MinEntry { dist: d, vertex: v }) = heap.pop() {
            if d > tentative[&v] {
                continue;
            }
            found.push((v, d));
            for (u, w) in self.edges_of(v) {
                let nd = d + w;
                if nd <= radius && tentative.get(&u).is_none_or(|&old| nd < old) {
                    tentative.insert(u, nd);
                    heap.push(MinEntry {
                        dist: nd,
                        vertex: u,
                    });
                }
            }
        }
        Ok(found)
    }

    /// Runs Dijkstra to completion from the entries already in `heap`, where
    /// `dist` holds the current upper bounds. Only vertices that get strictly
    /// closer are pushed, so a `dist` that already holds distances to other
    /// sources makes this the incremental (bounded) update.
    pub(crate) fn relax_all(&self, dist: &mut [f64], heap: &mut BinaryHeap<MinEntry>) {
        self.relax_all_with(dist, heap, |_, _| {});
    }

    /// [`Self::relax_all`] calling `on_update(u, v)` whenever `dist[u]`
    /// decreases through the edge from `v`.
    pub(crate) fn relax_all_with(
        &self,
        dist: &mut [f64],
        heap: &mut BinaryHeap<MinEntry>,
        mut on_update: impl FnMut(usize, usize),
    ) {
        while let Some(MinEntry { dist: d, vertex: v }) = heap.pop() {
            if d > dist[v] {
                continue;
            }
            for (u, w) in self.edges_of(v) {
                let nd = d + w;
                if nd < dist[u] {
                    dist[u] = nd;
                    on_update(u, v);
                    heap.push(MinEntry {
                        dist: nd,
                        vertex: u,
                    });
                }
            }
        }
    }

    /// Dijkstra from `source` until all `targets` (sorted, unique) are settled.
    fn search_until_settled(&self, source: usize, targets: &[usize], work: &mut Workspace) {
        let mut remaining = targets.len();
        work.dist[source] = 0.0;
        work.touched.push(source);
        work.heap.push(MinEntry {
            dist: 0.0,
            vertex: source,
        });
        while remaining > 0 {
            let Some(MinEntry { dist: d, vertex: v }) = work.heap.pop() else {
                break;
            };
            if d > work.dist[v] {
                continue;
            }
            if targets.binary_search(&v).is_ok() {
                remaining -= 1;
            }
            for (u, w) in self.edges_of(v) {
                let nd = d + w;
                if nd < work.dist[u] {
                    if work.dist[u] == f64::INFINITY {
                        work.touched.push(u);
                    }
                    work.dist[u] = nd;
                    work.heap.push(MinEntry {
                        dist: nd,
                        vertex: u,
                    });
                }
            }
        }
    }
}

/// Edge-graph geodesic distance from every vertex of `mesh` to the nearest of
/// `sources`: one-shot form of [`EdgeGeodesics::distances`] (builds the graph
/// and discards it; keep an [`EdgeGeodesics`] for repeated queries).
///
/// # Errors
/// [`SolverError::VertexOutOfBounds`] if a source is not a vertex.
///
/// # Example
/// ```
/// let sphere = shape_features::icosphere(3);
/// let d = shape_features::dijkstra_distances(&sphere, &[0])?;
/// let far = d.iter().copied().fold(0.0, f64::max);
/// // The antipode is pi away on the sphere; edge paths are a little longer.
/// assert!(far > std::f64::consts::PI && far < 1.1 * std::f64::consts::PI);
/// # Ok::<(), shape_features::SolverError>(())
/// ```
pub fn dijkstra_distances(mesh: &TriMesh, sources: &[usize]) -> Result<Vec<f64>, SolverError> {
    EdgeGeodesics::new(mesh).distances(sources)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_entry_pops_smallest_first() {
        let mut heap = BinaryHeap::new();
        for (dist, vertex) in [(3.0, 0), (1.0, 1), (2.0, 2), (1.0, 0)] {
            heap.push(MinEntry { dist, vertex });
        }
        let order: Vec<usize> = std::iter::from_fn(|| heap.pop().map(|e| e.vertex)).collect();
        assert_eq!(order, [0, 1, 2, 0]);
    }

    #[test]
    fn out_of_bounds_source_is_an_error() {
        let geodesics = EdgeGeodesics::new(&crate::icosphere(0));
        assert!(matches!(
            geodesics.distances(&[12]),
            Err(SolverError::VertexOutOfBounds {
                vertex: 12,
                vertex_count: 12
            })
        ));
        assert!(geodesics.within(0, -1.0).is_err());
    }

    #[test]
    fn disconnected_components_are_infinite() {
        let mesh = TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [5.0, 0.0, 0.0],
                [6.0, 0.0, 0.0],
                [5.0, 1.0, 0.0],
            ],
            vec![[0, 1, 2], [3, 4, 5]],
        )
        .unwrap();
        let geodesics = EdgeGeodesics::new(&mesh);
        let d = geodesics.distances(&[0]).unwrap();
        assert_eq!(&d[..3], &[0.0, 1.0, 1.0]);
        assert!(d[3..].iter().all(|x| x.is_infinite()));
        let p = geodesics.pairwise(&[0, 3]).unwrap();
        assert!(p[1].is_infinite() && p[2].is_infinite());
    }
}
