//! Geodesic farthest point sampling on the mesh edge graph.

use std::collections::BinaryHeap;

use crate::error::SolverError;
use crate::geodesic::dijkstra::{EdgeGeodesics, MinEntry};

/// Result of [`farthest_point_samples`]: the samples and the distance field
/// they leave behind.
#[derive(Debug, Clone, PartialEq)]
pub struct FarthestPointSamples {
    /// Sampled vertices in the order they were chosen (the seeds first).
    pub samples: Vec<usize>,
    /// `n_vertices` entries: edge-graph distance from every vertex to its
    /// nearest sample ([`f64::INFINITY`] in components without a sample).
    pub distances: Vec<f64>,
    /// `samples.len()` entries: the distance of each sample to the samples
    /// chosen before it at the moment it was chosen ([`f64::INFINITY`] for the
    /// first one and for the first sample of each further component). After
    /// the seeds this sequence does not increase; its last value is the
    /// covering radius of all samples but the last.
    pub insertion_radii: Vec<f64>,
}

/// The points of `points` that keep at least `radius` (edge-graph
/// distance) from every earlier kept point: a greedy non-maximum
/// suppression when `points` are local maxima sorted by decreasing value.
///
/// Local maxima over a fixed number of edge rings depend on the mesh
/// resolution: on a fine mesh a plateau of the heat kernel signature at a
/// hand yields one maximum per finger. Keeping only maxima that are
/// geodesically apart makes the selection independent of the resolution.
///
/// # Errors
/// [`SolverError::VertexOutOfBounds`] if a point is not a vertex;
/// [`SolverError::InvalidArgument`] for a negative or NaN radius.
///
/// Complexity: one Dijkstra search bounded by `radius` per kept point.
///
/// # Example
/// ```
/// use shape_features::{geodesically_separated, grid, EdgeGeodesics};
/// // A 10 x 1 strip with unit spacing: vertices 0..=10 along the bottom row.
/// let geodesics = EdgeGeodesics::new(&grid(10, 1, 10.0, 1.0));
/// assert_eq!(geodesically_separated(&geodesics, &[3, 4, 9, 1], 2.5)?, [3, 9]);
/// # Ok::<(), shape_features::SolverError>(())
/// ```
pub fn geodesically_separated(
    geodesics: &EdgeGeodesics,
    points: &[usize],
    radius: f64,
) -> Result<Vec<usize>, SolverError> {
    geodesics.check_vertices(points)?;
    if radius.is_nan() || radius < 0.0 {
        return Err(SolverError::InvalidArgument(format!(
            "separation radius must be non-negative, got {radius}"
        )));
    }
    let mut suppressed = vec![false; geodesics.n_vertices()];
    let mut kept = Vec::new();
    for &p in points {
        if suppressed[p] {
            continue;
        }
        kept.push(p);
        for (v, d) in geodesics.within(p, radius)? {
            // `within` includes the boundary; a point exactly at `radius` is
            // still far enough.
            if d < radius {
                suppressed[v] = true;
            }
        }
    }
    Ok(kept)
}

/// Geodesic farthest point sampling: starting from `seeds`, repeatedly adds
/// the vertex farthest (in edge-graph distance) from all samples so far.
///
/// Shorthand for [`farthest_point_samples`] that keeps only the samples.
///
/// # Errors
/// [`SolverError::VertexOutOfBounds`] if a seed is not a vertex.
///
/// # Example
/// ```
/// use shape_features::{farthest_point_sampling, icosphere, EdgeGeodesics};
/// let geodesics = EdgeGeodesics::new(&icosphere(3));
/// let samples = farthest_point_sampling(&geodesics, 6, &[0])?;
/// assert_eq!(samples.len(), 6);
/// assert_eq!(samples[0], 0);
/// # Ok::<(), shape_features::SolverError>(())
/// ```
pub fn farthest_point_sampling(
    geodesics: &EdgeGeodesics,
    n: usize,
    seeds: &[usize],
) -> Result<Vec<usize>, SolverError> {
    Ok(farthest_point_samples(geodesics, n, seeds)?.samples)
}

/// Geodesic farthest point sampling with the final distance field.
///
/// The result is the first `min(n, n_vertices)` entries of the sequence that
/// starts with the distinct `seeds` (in the given order, later duplicates
/// dropped) and continues with the vertex of largest distance to the samples
/// chosen so far (ties to the lowest index; vertices in components without a
/// sample count as infinitely far, so every component gets a sample before
/// any is refined). If `seeds` is empty the sequence starts at the vertex of
/// largest finite distance from vertex 0 (a deterministic, numbering-
/// independent-in-spirit choice: an extreme point of the shape). It never
/// contains a vertex twice, even on meshes with coincident vertices.
///
/// The distance field is updated incrementally: each new sample runs a
/// Dijkstra search that only expands vertices that get strictly closer, i.e.
/// the sample's new Voronoi cell. The next sample is found with a lazy
/// max-heap over the field.
///
/// # Arguments
/// * `geodesics` - the edge graph of the mesh.
/// * `n` - number of samples wanted (clamped to the vertex count).
/// * `seeds` - vertices that must come first.
///
/// # Errors
/// [`SolverError::VertexOutOfBounds`] if a seed is not a vertex.
///
/// Complexity: one full Dijkstra search plus, per further sample, a search
/// over its Voronoi cell: about O(V log V log n) in total on evenly meshed
/// surfaces (measured: `docs/geodesics.md`).
///
/// References: Eldar, Lindenbaum, Porat, Zeevi, "The farthest point strategy
/// for progressive image sampling", IEEE TIP 1997; Moenning & Dodgson 2003.
///
/// # Example
/// ```
/// use shape_features::{farthest_point_samples, grid, EdgeGeodesics};
/// let plane = grid(10, 10, 1.0, 1.0);
/// let fps = farthest_point_samples(&EdgeGeodesics::new(&plane), 4, &[])?;
/// // Starting from the corner farthest from vertex 0, the four corners come first.
/// let mut corners = fps.samples.clone();
/// corners.sort_unstable();
/// assert_eq!(corners, [0, 10, 110, 120]);
/// assert!(fps.insertion_radii.windows(2).all(|w| w[1] <= w[0]));
/// # Ok::<(), shape_features::SolverError>(())
/// ```
pub fn farthest_point_samples(
    geodesics: &EdgeGeodesics,
    n: usize,
    seeds: &[usize],
) -> Result<FarthestPointSamples, SolverError> {
    geodesics.check_vertices(seeds)?;
    let n_vertices = geodesics.n_vertices();
    let n = n.min(n_vertices);
    let mut state = State {
        dist: vec![f64::INFINITY; n_vertices],
        selected: vec![false; n_vertices],
        samples: Vec::with_capacity(n),
        insertion_radii: Vec::with_capacity(n),
        heap: BinaryHeap::new(),
    };
    if seeds.is_empty() && n > 0 {
        let from_zero = geodesics.distances(&[0])?;
        let start = (0..n_vertices)
            .filter(|&v| from_zero[v].is_finite())
            .fold(0, |best, v| {
                if from_zero[v] > from_zero[best] {
                    v
                } else {
                    best
                }
            });
        state.insert(geodesics, start, |_| {});
    }
    for &s in seeds {
        if state.samples.len() == n {
            break;
        }
        if !state.selected[s] {
            state.insert(geodesics, s, |_| {});
        }
    }

    // Max-heap over the field with lazy deletion: an entry is valid while its
    // key equals the current distance of an unselected vertex. Distances only
    // decrease, and every decrease pushes a fresh entry, so the largest valid
    // entry is the farthest vertex.
    let mut farthest: BinaryHeap<MaxEntry> = (0..n_vertices)
        .filter(|&v| !state.selected[v])
        .map(|v| MaxEntry {
            dist: state.dist[v],
            vertex: v,
        })
        .collect();
    let mut changed = Vec::new();
    while state.samples.len() < n {
        let Some(top) = farthest.pop() else {
            break;
        };
        let v = top.vertex;
        if state.selected[v] || top.dist != state.dist[v] {
            continue;
        }
        changed.clear();
        state.insert(geodesics, v, |u| changed.push(u));
        for &u in &changed {
            if !state.selected[u] {
                farthest.push(MaxEntry {
                    dist: state.dist[u],
                    vertex: u,
                });
            }
        }
    }
    Ok(FarthestPointSamples {
        samples: state.samples,
        distances: state.dist,
        insertion_radii: state.insertion_radii,
    })
}

struct State {
    dist: Vec<f64>,
    selected: Vec<bool>,
    samples: Vec<usize>,
    insertion_radii: Vec<f64>,
    heap: BinaryHeap<MinEntry>,
}

impl State {
    /// Adds `v` as a sample and lowers the field around it; `on_update(u)` is
    /// called for every vertex whose distance decreases (possibly repeatedly).
    fn insert(&mut self, geodesics: &EdgeGeodesics, v: usize, mut on_update: impl FnMut(usize)) {
        self.selected[v] = true;
        self.samples.push(v);
        self.insertion_radii.push(self.dist[v]);
        self.dist[v] = 0.0;
        self.heap.clear();
        self.heap.push(MinEntry {
            dist: 0.0,
            vertex: v,
        });
        geodesics.relax_all_with(&mut self.dist, &mut self.heap, |u, _| on_update(u));
    }
}

/// Heap entry ordered by largest distance first, ties to the lowest index.
#[derive(Debug, Clone, Copy)]
struct MaxEntry {
    dist: f64,
    vertex: usize,
}

impl PartialEq for MaxEntry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}

impl Eq for MaxEntry {}

impl PartialOrd for MaxEntry {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for MaxEntry {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.dist
            .total_cmp(&other.dist)
            .then_with(|| other.vertex.cmp(&self.vertex))
    }
}
