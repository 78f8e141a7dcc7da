//! Mesh hygiene: removing what breaks downstream algorithms (unreferenced
//! vertices, repeated and zero-area faces), and detecting what they must know
//! about (boundaries, non-manifold edges and vertices, components, duplicated
//! vertex positions), always keeping the mapping to the original vertex ids.

use super::TriMesh;
use crate::error::MeshError;

/// Counts describing the state of a mesh, for printing (for example as JSON).
///
/// Returned by [`mesh_report`] (everything counted in the given mesh) and by
/// [`clean_mesh`] (removal counts, plus the other fields measured on the
/// cleaned mesh).
///
/// # Example
/// ```
/// use shape_features::{mesh_report, torus};
/// let report = mesh_report(&torus(2.0, 0.5, 20, 10));
/// // A closed genus-one surface: V - E + F = 0 and no boundary.
/// assert_eq!(report.n_vertices + report.n_faces, report.n_edges);
/// assert_eq!((report.boundary_loops, report.components), (0, 1));
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct MeshReport {
    /// Number of vertices of the described mesh.
    pub n_vertices: usize,
    /// Number of faces of the described mesh.
    pub n_faces: usize,
    /// Number of distinct undirected edges.
    pub n_edges: usize,
    /// Vertices used by no face ([`clean_mesh`]: removed, including those only
    /// used by removed faces).
    pub unreferenced_vertices: usize,
    /// Faces with the same vertex set as an earlier face, whatever their
    /// orientation ([`clean_mesh`]: removed).
    pub duplicate_faces: usize,
    /// Faces whose computed area is exactly zero, collinear corners
    /// ([`clean_mesh`]: removed).
    pub zero_area_faces: usize,
    /// Vertices at exactly the same position as an earlier vertex (`-0.0`
    /// and `0.0` are the same); see [`merge_duplicate_vertices`].
    pub duplicate_position_vertices: usize,
    /// Edges used by exactly one face.
    pub boundary_edges: usize,
    /// Boundary loops ([`boundary_loops`]); 0 for a closed surface.
    pub boundary_loops: usize,
    /// Edges used by more than two faces.
    pub non_manifold_edges: usize,
    /// Vertices whose faces form more than one edge-connected fan (bow ties).
    pub non_manifold_vertices: usize,
    /// Connected components, isolated vertices included
    /// ([`connected_components`]).
    pub components: usize,
    /// Number of vertices of the largest component.
    pub largest_component_vertices: usize,
}

/// Counts everything [`MeshReport`] describes in `mesh` (O(F log F)).
///
/// # Example
/// ```
/// use shape_features::{cylinder, mesh_report};
/// let report = mesh_report(&cylinder(1.0, 1.0, 12, 3));
/// assert_eq!(report.boundary_loops, 2);
/// assert_eq!(report.boundary_edges, 24);
/// assert_eq!(report.components, 1);
/// assert_eq!(report.non_manifold_edges, 0);
/// ```
pub fn mesh_report(mesh: &TriMesh) -> MeshReport {
    let mut referenced = vec![false; mesh.n_vertices()];
    for f in mesh.faces() {
        for &v in f {
            referenced[v] = true;
        }
    }
    let keep = zero_area_and_duplicate_faces(mesh);
    let mut report = topology_report(mesh);
    report.unreferenced_vertices = referenced.iter().filter(|&&r| !r).count();
    report.zero_area_faces = keep.zero_area;
    report.duplicate_faces = keep.duplicates;
    report
}

fn topology_report(mesh: &TriMesh) -> MeshReport {
    let edges = edge_face_counts(mesh);
    let components = connected_components(mesh);
    MeshReport {
        n_vertices: mesh.n_vertices(),
        n_faces: mesh.n_faces(),
        n_edges: edges.len(),
        unreferenced_vertices: 0,
        duplicate_faces: 0,
        zero_area_faces: 0,
        duplicate_position_vertices: mesh.n_vertices() - distinct_positions(mesh).1,
        boundary_edges: edges.iter().filter(|e| e.1 == 1).count(),
        boundary_loops: boundary_loops(mesh).len(),
        non_manifold_edges: edges.iter().filter(|e| e.1 > 2).count(),
        non_manifold_vertices: non_manifold_vertices(mesh).len(),
        components: components.vertex_counts.len(),
        largest_component_vertices: components.vertex_counts.first().copied().unwrap_or(0),
    }
}

/// A cleaned mesh with its vertex mapping and report.
#[derive(Debug, Clone, PartialEq)]
pub struct CleanMesh {
    /// The cleaned mesh; vertices keep their original relative order.
    pub mesh: TriMesh,
    /// `kept_vertices[new] = old`: original id of each vertex of `mesh`
    /// (strictly increasing).
    pub kept_vertices: Vec<usize>,
    /// Removal counts and the topology of the cleaned mesh.
    pub report: MeshReport,
}

/// Removes zero-area faces, repeated faces (same vertex set as an earlier
/// face; the first is kept) and then every vertex no remaining face uses.
///
/// Vertices are renumbered consecutively in their original order;
/// `kept_vertices` maps back, so data in original ids (ground truth,
/// landmarks) can be carried over. Duplicated positions are only counted;
/// merge them with [`merge_duplicate_vertices`] first if wanted.
///
/// # Errors
/// [`MeshError::NoFaces`] if every face has zero area.
///
/// # Example
/// ```
/// use shape_features::{clean_mesh, TriMesh};
/// let mesh = TriMesh::new(
///     vec![[9.0, 9.0, 9.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [2.0, 0.0, 0.0]],
///     vec![[1, 2, 3], [3, 2, 1], [1, 2, 4]],
/// )?;
/// let clean = clean_mesh(&mesh)?;
/// assert_eq!(clean.mesh.faces(), &[[0, 1, 2]]);
/// assert_eq!(clean.kept_vertices, vec![1, 2, 3]);
/// assert_eq!(clean.report.duplicate_faces, 1);
/// assert_eq!(clean.report.zero_area_faces, 1);
/// assert_eq!(clean.report.unreferenced_vertices, 2);
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn clean_mesh(mesh: &TriMesh) -> Result<CleanMesh, MeshError> {
    let keep = zero_area_and_duplicate_faces(mesh);
    let sub = submesh(mesh, |f| keep.keep[f]).ok_or(MeshError::NoFaces)?;
    let mut report = topology_report(&sub.mesh);
    report.unreferenced_vertices = mesh.n_vertices() - sub.mesh.n_vertices();
    report.zero_area_faces = keep.zero_area;
    report.duplicate_faces = keep.duplicates;
    Ok(CleanMesh {
        mesh: sub.mesh,
        kept_vertices: sub.kept_vertices,
        report,
    })
}

struct FaceFilter {
    keep: Vec<bool>,
    zero_area: usize,
    duplicates: usize,
}

fn zero_area_and_duplicate_faces(mesh: &TriMesh) -> FaceFilter {
    let mut keep: Vec<bool> = (0..mesh.n_faces())
        .map(|f| mesh.face_normal_scaled(f) != [0.0; 3])
        .collect();
    let zero_area = keep.iter().filter(|&&k| !k).count();
    let mut keys: Vec<([usize; 3], usize)> = mesh
        .faces()
        .iter()
        .enumerate()
        .filter(|&(f, _)| keep[f])
        .map(|(f, face)| {
            let mut key = *face;
            key.sort_unstable();
            (key, f)
        })
        .collect();
    keys.sort_unstable();
    let mut duplicates = 0;
    for pair in keys.windows(2) {
        if pair[0].0 == pair[1].0 {
            keep[pair[1].1] = false;
            duplicates += 1;
        }
    }
    FaceFilter {
        keep,
        zero_area,
        duplicates,
    }
}

/// Part of a mesh with the original id of each of its vertices.
#[derive(Debug, Clone, PartialEq)]
pub struct SubMesh {
    /// The extracted mesh.
    pub mesh: TriMesh,
    /// `kept_vertices[new] = old` (strictly increasing).
    pub kept_vertices: Vec<usize>,
}

/// The faces for which `keep` holds and the vertices they use, renumbered in
/// original order; `None` if no face is kept.
fn submesh(mesh: &TriMesh, keep: impl Fn(usize) -> bool) -> Option<SubMesh> {
    let mut new_of_old = vec![usize::MAX; mesh.n_vertices()];
    let kept_faces: Vec<usize> = (0..mesh.n_faces()).filter(|&f| keep(f)).collect();
    if kept_faces.is_empty() {
        return None;
    }
    for &f in &kept_faces {
        for &v in &mesh.faces()[f] {
            new_of_old[v] = 0;
        }
    }
    let mut kept_vertices = Vec::new();
    for (old, slot) in new_of_old.iter_mut().enumerate() {
        if *slot == 0 {
            *slot = kept_vertices.len();
            kept_vertices.push(old);
        }
    }
    let vertices = kept_vertices.iter().map(|&v| mesh.vertices()[v]).collect();
    let faces = kept_faces
        .iter()
        .map(|&f| mesh.faces()[f].map(|v| new_of_old[v]))
        .collect();
    let mesh = TriMesh::new(vertices, faces).expect("a submesh of a valid mesh is valid");
    Some(SubMesh {
        mesh,
        kept_vertices,
    })
}

/// Every undirected edge `[a, b]` (`a < b`) with the number of faces using it, sorted.
fn edge_face_counts(mesh: &TriMesh) -> Vec<([usize; 2], usize)> {
    let mut edges: Vec<[usize; 2]> = Vec::with_capacity(3 * mesh.n_faces());
    for f in mesh.faces() {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            edges.push([a.min(b), a.max(b)]);
        }
    }
    edges.sort_unstable();
    let mut counted: Vec<([usize; 2], usize)> = Vec::with_capacity(edges.len() / 2 + 1);
    for e in edges {
        match counted.last_mut() {
            Some((last, count)) if *last == e => *count += 1,
            _ => counted.push((e, 1)),
        }
    }
    counted
}

/// Edges used by exactly one face, as `[a, b]` with `a < b`, sorted.
///
/// # Example
/// ```
/// use shape_features::{boundary_edges, grid, icosphere};
/// assert_eq!(boundary_edges(&grid(3, 2, 1.0, 1.0)).len(), 2 * (3 + 2));
/// assert!(boundary_edges(&icosphere(1)).is_empty());
/// ```
pub fn boundary_edges(mesh: &TriMesh) -> Vec<[usize; 2]> {
    edge_face_counts(mesh)
        .into_iter()
        .filter(|e| e.1 == 1)
        .map(|e| e.0)
        .collect()
}

/// Edges used by more than two faces, as `[a, b]` with `a < b`, sorted.
///
/// # Example
/// ```
/// use shape_features::{non_manifold_edges, TriMesh};
/// // Three triangles sharing the edge 0-1.
/// let fin = TriMesh::new(
///     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]],
///     vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
/// )?;
/// assert_eq!(non_manifold_edges(&fin), vec![[0, 1]]);
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn non_manifold_edges(mesh: &TriMesh) -> Vec<[usize; 2]> {
    edge_face_counts(mesh)
        .into_iter()
        .filter(|e| e.1 > 2)
        .map(|e| e.0)
        .collect()
}

/// The boundary split into loops: each a list of vertices in walking order
/// along boundary edges, the last one joined to the first by a boundary edge
/// when the loop is closed (always, for a manifold boundary). Loops are in
/// order of their smallest boundary edge.
///
/// Where the boundary touches itself at a vertex (more than two boundary
/// edges there) the split into loops is one of the valid ones.
///
/// # Example
/// ```
/// use shape_features::{boundary_loops, grid, icosphere};
/// let loops = boundary_loops(&grid(4, 3, 1.0, 1.0));
/// assert_eq!(loops.len(), 1);
/// assert_eq!(loops[0].len(), 2 * (4 + 3));
/// assert!(boundary_loops(&icosphere(2)).is_empty());
/// ```
pub fn boundary_loops(mesh: &TriMesh) -> Vec<Vec<usize>> {
    let edges = boundary_edges(mesh);
    let n = mesh.n_vertices();
    let mut offsets = vec![0usize; n + 1];
    for &[a, b] in &edges {
        offsets[a + 1] += 1;
        offsets[b + 1] += 1;
    }
    for v in 0..n {
        offsets[v + 1] += offsets[v];
    }
    let mut fill = offsets.clone();
    let mut incident = vec![0usize; 2 * edges.len()];
    for (e, &[a, b]) in edges.iter().enumerate() {
        for v in [a, b] {
            incident[fill[v]] = e;
            fill[v] += 1;
        }
    }
    let mut used = vec![false; edges.len()];
    let mut loops = Vec::new();
    for start in 0..edges.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let [first, second] = edges[start];
        let mut walk = vec![first, second];
        let mut current = second;
        while let Some(&e) = incident[offsets[current]..offsets[current + 1]]
            .iter()
            .find(|&&e| !used[e])
        {
            used[e] = true;
            let [a, b] = edges[e];
            let next = if a == current { b } else { a };
            if next == first {
                break;
            }
            walk.push(next);
            current = next;
        }
        loops.push(walk);
    }
    loops
}

/// Vertices whose incident faces do not form a single edge-connected fan,
/// such as the shared tip of two cones (O(F log F)).
///
/// # Example
/// ```
/// use shape_features::{icosphere, non_manifold_vertices, TriMesh};
/// // Two triangles touching only at vertex 0 (a bow tie).
/// let bow_tie = TriMesh::new(
///     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [-1.0, -1.0, 0.0]],
///     vec![[0, 1, 2], [0, 3, 4]],
/// )?;
/// assert_eq!(non_manifold_vertices(&bow_tie), vec![0]);
/// assert!(non_manifold_vertices(&icosphere(1)).is_empty());
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn non_manifold_vertices(mesh: &TriMesh) -> Vec<usize> {
    let n = mesh.n_vertices();
    let mut offsets = vec![0usize; n + 1];
    for f in mesh.faces() {
        for &v in f {
            offsets[v + 1] += 1;
        }
    }
    for v in 0..n {
        offsets[v + 1] += offsets[v];
    }
    let mut fill = offsets.clone();
    let mut faces_of = vec![0usize; 3 * mesh.n_faces()];
    for (f, face) in mesh.faces().iter().enumerate() {
        for &v in face {
            faces_of[fill[v]] = f;
            fill[v] += 1;
        }
    }
    let mut result = Vec::new();
    let mut spokes: Vec<(usize, usize)> = Vec::new();
    let mut parent: Vec<usize> = Vec::new();
    for v in 0..n {
        let local = &faces_of[offsets[v]..offsets[v + 1]];
        if local.len() < 2 {
            continue;
        }
        spokes.clear();
        for (i, &f) in local.iter().enumerate() {
            for &w in &mesh.faces()[f] {
                if w != v {
                    spokes.push((w, i));
                }
            }
        }
        spokes.sort_unstable();
        parent.clear();
        parent.extend(0..local.len());
        let mut fans = local.len();
        for pair in spokes.windows(2) {
            if pair[0].0 == pair[1].0 && union(&mut parent, pair[0].1, pair[1].1) {
                fans -= 1;
            }
        }
        if fans > 1 {
            result.push(v);
        }
    }
    result
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

/// Joins the sets of `a` and `b`; true if they were different.
fn union(parent: &mut [usize], a: usize, b: usize) -> bool {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra == rb {
        return false;
    }
    let (lo, hi) = (ra.min(rb), ra.max(rb));
    parent[hi] = lo;
    true
}

/// Connected components of a mesh (vertices joined by face edges).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MeshComponents {
    /// Component of each vertex (length `n_vertices`). Components are
    /// numbered by decreasing vertex count, ties by smallest vertex id, so
    /// label 0 is the largest.
    pub labels: Vec<usize>,
    /// Number of vertices of each component.
    pub vertex_counts: Vec<usize>,
    /// Number of faces of each component (0 for an isolated vertex).
    pub face_counts: Vec<usize>,
}

/// Connected components through face edges; a vertex used by no face is a
/// component of its own (O(F α(V) + V log V)).
///
/// # Example
/// ```
/// use shape_features::{connected_components, icosphere, TriMesh};
/// let a = icosphere(1);
/// let b = a.map_vertices(|p| [p[0] + 3.0, p[1], p[2]])?;
/// let n = a.n_vertices();
/// let mut vertices = a.vertices().to_vec();
/// vertices.extend_from_slice(b.vertices());
/// let mut faces = a.faces().to_vec();
/// faces.extend(b.faces().iter().map(|f| f.map(|v| v + n)));
/// let two = TriMesh::new(vertices, faces)?;
/// let components = connected_components(&two);
/// assert_eq!(components.vertex_counts, vec![n, n]);
/// assert_eq!(components.labels[n], 1);
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn connected_components(mesh: &TriMesh) -> MeshComponents {
    let n = mesh.n_vertices();
    let mut parent: Vec<usize> = (0..n).collect();
    for f in mesh.faces() {
        union(&mut parent, f[0], f[1]);
        union(&mut parent, f[0], f[2]);
    }
    // Roots are the smallest vertex of each set (union keeps the smaller root).
    let mut root_size = vec![0usize; n];
    for v in 0..n {
        let r = find(&mut parent, v);
        root_size[r] += 1;
    }
    let mut roots: Vec<usize> = (0..n).filter(|&v| parent[v] == v).collect();
    roots.sort_by_key(|&r| (std::cmp::Reverse(root_size[r]), r));
    let mut label_of_root = vec![usize::MAX; n];
    for (label, &r) in roots.iter().enumerate() {
        label_of_root[r] = label;
    }
    let labels: Vec<usize> = (0..n).map(|v| label_of_root[parent[v]]).collect();
    let vertex_counts = roots.iter().map(|&r| root_size[r]).collect();
    let mut face_counts = vec![0usize; roots.len()];
    for f in mesh.faces() {
        face_counts[labels[f[0]]] += 1;
    }
    MeshComponents {
        labels,
        vertex_counts,
        face_counts,
    }
}

/// The component with the most vertices (ties: the one with the smallest
/// vertex id), with the original id of each kept vertex.
///
/// # Example
/// ```
/// use shape_features::{grid, largest_component, TriMesh};
/// let plane = grid(2, 2, 1.0, 1.0);
/// let n = plane.n_vertices();
/// let mut vertices = vec![[5.0, 0.0, 0.0], [6.0, 0.0, 0.0], [5.0, 1.0, 0.0]];
/// vertices.extend_from_slice(plane.vertices());
/// let mut faces = vec![[0, 1, 2]];
/// faces.extend(plane.faces().iter().map(|f| f.map(|v| v + 3)));
/// let both = TriMesh::new(vertices, faces)?;
/// let largest = largest_component(&both);
/// assert_eq!(largest.mesh, plane);
/// assert_eq!(largest.kept_vertices, (3..3 + n).collect::<Vec<_>>());
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn largest_component(mesh: &TriMesh) -> SubMesh {
    let components = connected_components(mesh);
    submesh(mesh, |f| components.labels[mesh.faces()[f][0]] == 0)
        .expect("the largest component of a valid mesh has a face")
}

/// A mesh whose duplicated vertices were merged, with the vertex mapping.
#[derive(Debug, Clone, PartialEq)]
pub struct MergedMesh {
    /// The merged mesh.
    pub mesh: TriMesh,
    /// `new_of_old[old] = new` for every original vertex (length: original
    /// `n_vertices`).
    pub new_of_old: Vec<usize>,
    /// `kept_vertices[new] = old`: the first (smallest) original vertex of
    /// each group of coincident vertices (strictly increasing).
    pub kept_vertices: Vec<usize>,
    /// Faces removed because two of their corners were merged.
    pub collapsed_faces: usize,
}

/// Sorts positions, mapping `-0.0` to `0.0`; returns the representative of
/// each vertex (the smallest id at that position) and the number of distinct
/// positions.
fn distinct_positions(mesh: &TriMesh) -> (Vec<usize>, usize) {
    let key = |v: usize| mesh.vertices()[v].map(|c| (c + 0.0).to_bits());
    let mut order: Vec<usize> = (0..mesh.n_vertices()).collect();
    order.sort_unstable_by_key(|&v| (key(v), v));
    let mut representative: Vec<usize> = (0..mesh.n_vertices()).collect();
    let mut distinct = 0;
    let mut i = 0;
    while i < order.len() {
        let mut j = i + 1;
        while j < order.len() && key(order[j]) == key(order[i]) {
            representative[order[j]] = order[i];
            j += 1;
        }
        distinct += 1;
        i = j;
    }
    (representative, distinct)
}

/// Merges vertices at exactly the same position (`-0.0` equals `0.0`) into
/// the one with the smallest id, and drops faces that thereby use a vertex
/// twice. Vertices keep their relative order; faces that become repeats of
/// other faces are kept (remove them with [`clean_mesh`]).
///
/// # Errors
/// [`MeshError::NoFaces`] if every face collapses.
///
/// # Example
/// ```
/// use shape_features::{boundary_loops, merge_duplicate_vertices, TriMesh};
/// // Two triangles of a square, stored without shared vertices.
/// let split = TriMesh::new(
///     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0],
///          [0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
///     vec![[0, 1, 2], [3, 4, 5]],
/// )?;
/// assert_eq!(boundary_loops(&split).len(), 2);
/// let merged = merge_duplicate_vertices(&split)?;
/// assert_eq!(merged.mesh.n_vertices(), 4);
/// assert_eq!(merged.new_of_old, vec![0, 1, 2, 0, 2, 3]);
/// assert_eq!(boundary_loops(&merged.mesh).len(), 1);
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn merge_duplicate_vertices(mesh: &TriMesh) -> Result<MergedMesh, MeshError> {
    let (representative, _) = distinct_positions(mesh);
    let mut new_of_old = vec![usize::MAX; mesh.n_vertices()];
    let mut kept_vertices = Vec::new();
    for v in 0..mesh.n_vertices() {
        if representative[v] == v {
            new_of_old[v] = kept_vertices.len();
            kept_vertices.push(v);
        }
    }
    for v in 0..mesh.n_vertices() {
        new_of_old[v] = new_of_old[representative[v]];
    }
    let mut faces = Vec::with_capacity(mesh.n_faces());
    for f in mesh.faces() {
        let [a, b, c] = f.map(|v| new_of_old[v]);
        if a != b && b != c && a != c {
            faces.push([a, b, c]);
        }
    }
    let collapsed_faces = mesh.n_faces() - faces.len();
    let vertices = kept_vertices.iter().map(|&v| mesh.vertices()[v]).collect();
    let merged = TriMesh::new(vertices, faces)?;
    Ok(MergedMesh {
        mesh: merged,
        new_of_old,
        kept_vertices,
        collapsed_faces,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{cylinder, grid, icosphere, torus};

    fn disjoint_union(a: &TriMesh, b: &TriMesh) -> TriMesh {
        let n = a.n_vertices();
        let mut vertices = a.vertices().to_vec();
        vertices.extend_from_slice(b.vertices());
        let mut faces = a.faces().to_vec();
        faces.extend(b.faces().iter().map(|f| f.map(|v| v + n)));
        TriMesh::new(vertices, faces).unwrap()
    }

    #[test]
    fn single_triangle() {
        let tri = TriMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            vec![[0, 1, 2]],
        )
        .unwrap();
        let report = mesh_report(&tri);
        assert_eq!(report.n_edges, 3);
        assert_eq!(report.boundary_edges, 3);
        assert_eq!(report.boundary_loops, 1);
        assert_eq!(report.components, 1);
        assert_eq!(report.non_manifold_vertices, 0);
        let loops = boundary_loops(&tri);
        assert_eq!(loops, vec![vec![0, 1, 2]]);
    }

    #[test]
    fn grid_has_one_loop_of_the_perimeter_length() {
        for (nx, ny) in [(1, 1), (3, 2), (7, 5)] {
            let plane = grid(nx, ny, 2.0, 1.0);
            let loops = boundary_loops(&plane);
            assert_eq!(loops.len(), 1);
            assert_eq!(loops[0].len(), 2 * (nx + ny));
            assert_eq!(boundary_edges(&plane).len(), 2 * (nx + ny));
            // Consecutive loop vertices are joined by boundary edges.
            let edges = boundary_edges(&plane);
            let l = &loops[0];
            for k in 0..l.len() {
                let (a, b) = (l[k], l[(k + 1) % l.len()]);
                assert!(edges.binary_search(&[a.min(b), a.max(b)]).is_ok());
            }
        }
    }

    #[test]
    fn closed_and_open_primitives() {
        let tube = mesh_report(&cylinder(1.0, 2.0, 10, 4));
        assert_eq!(tube.boundary_loops, 2);
        assert_eq!(tube.boundary_edges, 20);
        for closed in [icosphere(0), icosphere(3), torus(2.0, 0.5, 10, 6)] {
            let report = mesh_report(&closed);
            assert_eq!(report.boundary_edges, 0);
            assert_eq!(report.boundary_loops, 0);
            assert_eq!(report.non_manifold_edges, 0);
            assert_eq!(report.non_manifold_vertices, 0);
            assert_eq!(report.duplicate_position_vertices, 0);
            assert_eq!(report.components, 1);
            // Euler characteristic: 2 for the sphere, 0 for the torus.
            let chi = report.n_vertices as i64 - report.n_edges as i64 + report.n_faces as i64;
            assert!(chi == 2 || chi == 0);
        }
    }

    #[test]
    fn two_spheres_two_components_and_largest() {
        let small = icosphere(1);
        let big = icosphere(2)
            .map_vertices(|p| [p[0] + 5.0, p[1], p[2]])
            .unwrap();
        let both = disjoint_union(&small, &big);
        let components = connected_components(&both);
        assert_eq!(
            components.vertex_counts,
            vec![big.n_vertices(), small.n_vertices()]
        );
        assert_eq!(components.face_counts, vec![big.n_faces(), small.n_faces()]);
        assert_eq!(components.labels[0], 1);
        assert_eq!(mesh_report(&both).components, 2);
        let largest = largest_component(&both);
        assert_eq!(largest.mesh, big);
        assert_eq!(largest.kept_vertices[0], small.n_vertices());
    }

    #[test]
    fn clean_keeps_the_mapping_to_original_ids() {
        let plane = grid(3, 3, 1.0, 1.0);
        let n = plane.n_vertices();
        // An isolated vertex first, then the grid shifted by one, plus a
        // repeated face (reversed) and a zero-area face.
        let mut vertices = vec![[7.0, 7.0, 7.0]];
        vertices.extend_from_slice(plane.vertices());
        vertices.push([0.5, 0.0, 0.0]);
        let mut faces: Vec<[usize; 3]> = plane.faces().iter().map(|f| f.map(|v| v + 1)).collect();
        let [a, b, c] = faces[4];
        faces.push([c, b, a]);
        faces.push([1, 2, n + 1]);
        let dirty = TriMesh::new(vertices, faces).unwrap();
        let before = mesh_report(&dirty);
        assert_eq!(before.unreferenced_vertices, 1);
        assert_eq!(before.duplicate_faces, 1);
        assert_eq!(before.zero_area_faces, 1);
        let clean = clean_mesh(&dirty).unwrap();
        assert_eq!(clean.mesh, plane);
        assert_eq!(clean.kept_vertices, (1..=n).collect::<Vec<_>>());
        assert_eq!(clean.report.unreferenced_vertices, 2);
        assert_eq!(clean.report.duplicate_faces, 1);
        assert_eq!(clean.report.zero_area_faces, 1);
        assert_eq!(clean.report.boundary_loops, 1);
        for (new, &old) in clean.kept_vertices.iter().enumerate() {
            assert_eq!(clean.mesh.vertices()[new], dirty.vertices()[old]);
        }
        let flat = TriMesh::new(
            vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
            vec![[0, 1, 2]],
        )
        .unwrap();
        assert!(matches!(clean_mesh(&flat), Err(MeshError::NoFaces)));
    }

    #[test]
    fn merging_a_triangle_soup_restores_the_sphere() {
        let sphere = icosphere(2);
        let soup_vertices: Vec<[f64; 3]> = sphere
            .faces()
            .iter()
            .flat_map(|f| f.map(|v| sphere.vertices()[v]))
            .collect();
        let soup_faces: Vec<[usize; 3]> = (0..sphere.n_faces())
            .map(|f| [3 * f, 3 * f + 1, 3 * f + 2])
            .collect();
        let soup = TriMesh::new(soup_vertices, soup_faces).unwrap();
        let report = mesh_report(&soup);
        assert_eq!(
            report.duplicate_position_vertices,
            3 * sphere.n_faces() - sphere.n_vertices()
        );
        assert_eq!(report.components, sphere.n_faces());
        let merged = merge_duplicate_vertices(&soup).unwrap();
        assert_eq!(merged.mesh.n_vertices(), sphere.n_vertices());
        assert_eq!(merged.collapsed_faces, 0);
        let after = mesh_report(&merged.mesh);
        assert_eq!(after.boundary_edges, 0);
        assert_eq!(after.components, 1);
        for (old, &new) in merged.new_of_old.iter().enumerate() {
            assert_eq!(merged.mesh.vertices()[new], soup.vertices()[old]);
        }
        let signed_zero = TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [-0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
            vec![[0, 2, 3], [1, 3, 2]],
        )
        .unwrap();
        let merged = merge_duplicate_vertices(&signed_zero).unwrap();
        assert_eq!(merged.new_of_old, vec![0, 0, 1, 2]);
        assert_eq!(merged.mesh.n_faces(), 2);
    }

    #[test]
    fn non_manifold_fin_and_bow_tie() {
        let fin = TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, -1.0, 0.0],
                [0.0, 0.0, 1.0],
            ],
            vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
        )
        .unwrap();
        let report = mesh_report(&fin);
        assert_eq!(report.non_manifold_edges, 1);
        assert_eq!(report.boundary_edges, 6);
        assert_eq!(report.non_manifold_vertices, 0);
        // Two cones glued at their apex: a non-manifold vertex.
        let cone = cylinder(1.0, 1.0, 6, 1);
        let mut vertices = vec![[0.0, 0.0, 0.0]];
        vertices.extend_from_slice(cone.vertices());
        let ring = |j: usize| (0..6).map(move |i| 1 + j * 6 + i);
        let mut faces = Vec::new();
        for (a, b) in ring(0).zip(ring(0).cycle().skip(1)) {
            faces.push([0, b, a]);
        }
        for (a, b) in ring(1).zip(ring(1).cycle().skip(1)) {
            faces.push([0, a, b]);
        }
        let glued = TriMesh::new(vertices, faces).unwrap();
        assert_eq!(non_manifold_vertices(&glued), vec![0]);
        assert_eq!(connected_components(&glued).vertex_counts, vec![13]);
    }
}
