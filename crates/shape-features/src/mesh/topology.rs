use super::TriMesh;

/// Vertex adjacency of a mesh in compressed (CSR) form: the neighbours of
/// vertex `v` are `neighbors[offsets[v]..offsets[v + 1]]`, sorted and unique.
///
/// # Example
/// ```
/// use shape_features::{icosphere, Adjacency};
/// let sphere = icosphere(0);
/// let adjacency = Adjacency::new(&sphere);
/// assert!((0..12).all(|v| adjacency.neighbors(v).len() == 5));
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Adjacency {
    offsets: Vec<usize>,
    neighbors: Vec<usize>,
}

impl Adjacency {
    /// Builds the vertex adjacency of `mesh` (O(F log F)).
    pub fn new(mesh: &TriMesh) -> Self {
        let n = mesh.n_vertices();
        let mut edges: Vec<(usize, usize)> = Vec::with_capacity(mesh.n_faces() * 6);
        for f in mesh.faces() {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                edges.push((a, b));
                edges.push((b, a));
            }
        }
        edges.sort_unstable();
        edges.dedup();
        let mut offsets = vec![0; n + 1];
        for &(a, _) in &edges {
            offsets[a + 1] += 1;
        }
        for v in 0..n {
            offsets[v + 1] += offsets[v];
        }
        let neighbors = edges.into_iter().map(|(_, b)| b).collect();
        Self { offsets, neighbors }
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Sorted neighbours of vertex `v`.
    pub fn neighbors(&self, v: usize) -> &[usize] {
        &self.neighbors[self.offsets[v]..self.offsets[v + 1]]
    }

    /// Every undirected edge once, as `(a, b)` with `a < b`, sorted.
    pub fn edges(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.n_vertices()).flat_map(move |a| {
            self.neighbors(a)
                .iter()
                .copied()
                .filter(move |&b| a < b)
                .map(move |b| (a, b))
        })
    }
}
