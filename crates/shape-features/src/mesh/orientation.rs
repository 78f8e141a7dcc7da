//! Consistent face orientation: which faces to flip so that neighbouring
//! faces agree and closed surfaces face outward.
//!
//! Scanned and converted meshes often mix clockwise and counter-clockwise
//! faces. Intrinsic quantities (the Laplacian, geodesics) do not care, but
//! everything that compares handedness does: face normals, the orientation
//! score of a map, and the repair of mirrored maps.

use super::{TriMesh, cross, dot, sub};

/// An empty neighbour slot.
const NONE: u64 = u64::MAX;

/// Faces of `mesh` whose corner order must be reversed so that the two faces
/// of every manifold edge traverse it in opposite directions, and every
/// closed component encloses a positive volume (normals pointing outward).
/// A component with a boundary keeps the orientation most of its faces
/// already have. Faces are grouped across manifold edges only (edges of
/// exactly two faces); a non-orientable component (a Möbius strip) keeps the
/// orientation its breadth-first traversal gives, with one seam left
/// inconsistent. Sorted ascending; empty for a consistently oriented,
/// outward-facing mesh.
///
/// Complexity: O(F log F) time, O(F) memory (about 72 bytes per face).
///
/// # Example
/// ```
/// use shape_features::{faces_to_flip, icosphere, TriMesh};
/// let sphere = icosphere(2);
/// assert!(faces_to_flip(&sphere).is_empty());
/// // Reverse faces 3 and 10: exactly they are reported.
/// let mut faces = sphere.faces().to_vec();
/// for f in [3, 10] {
///     faces[f].swap(1, 2);
/// }
/// let mixed = TriMesh::new(sphere.vertices().to_vec(), faces)?;
/// assert_eq!(faces_to_flip(&mixed), vec![3, 10]);
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn faces_to_flip(mesh: &TriMesh) -> Vec<usize> {
    let faces = mesh.faces();
    let n = faces.len();
    // Half-edges as (undirected edge, face << 1 | traversed from the lower
    // vertex), packed into integers to keep a million faces cheap.
    let mut half_edges: Vec<(u64, u64)> = Vec::with_capacity(3 * n);
    for (f, face) in faces.iter().enumerate() {
        for k in 0..3 {
            let (u, v) = (face[k] as u64, face[(k + 1) % 3] as u64);
            half_edges.push((
                u.min(v) << 32 | u.max(v),
                (f as u64) << 1 | u64::from(u < v),
            ));
        }
    }
    half_edges.sort_unstable();
    // Up to three neighbours per face across manifold edges, packed as
    // `face << 1 | (the two must differ in flip state)`.
    let mut neighbours = vec![[NONE; 3]; n];
    let mut link = |f: usize, entry: u64| {
        if let Some(slot) = neighbours[f].iter_mut().find(|s| **s == NONE) {
            *slot = entry;
        }
    };
    let mut on_open_edge = vec![false; n];
    for group in half_edges.chunk_by(|a, b| a.0 == b.0) {
        if let [(_, a), (_, b)] = group {
            let (f, g) = ((a >> 1) as usize, (b >> 1) as usize);
            // Same direction: one of the two must be flipped.
            let differ = u64::from(a & 1 == b & 1);
            link(f, (g as u64) << 1 | differ);
            link(g, (f as u64) << 1 | differ);
        } else {
            for &(_, a) in group {
                on_open_edge[(a >> 1) as usize] = true;
            }
        }
    }
    let mut flip = vec![false; n];
    let mut seen = vec![false; n];
    let mut queue = std::collections::VecDeque::new();
    for seed in 0..n {
        if seen[seed] {
            continue;
        }
        seen[seed] = true;
        queue.push_back(seed);
        let mut component = Vec::new();
        while let Some(f) = queue.pop_front() {
            component.push(f);
            for &entry in neighbours[f].iter().filter(|&&e| e != NONE) {
                let (g, differ) = ((entry >> 1) as usize, entry & 1 == 1);
                if !seen[g] {
                    seen[g] = true;
                    flip[g] = flip[f] ^ differ;
                    queue.push_back(g);
                }
            }
        }
        let invert = if component.iter().any(|&f| on_open_edge[f]) {
            2 * component.iter().filter(|&&f| flip[f]).count() > component.len()
        } else {
            signed_volume(mesh, &component, &flip) < 0.0
        };
        if invert {
            for &f in &component {
                flip[f] = !flip[f];
            }
        }
    }
    (0..n).filter(|&f| flip[f]).collect()
}

/// A copy of `mesh` with the faces of [`faces_to_flip`] reversed, and how
/// many there were.
///
/// # Example
/// ```
/// use shape_features::{consistently_oriented, icosphere};
/// let inside_out = icosphere(1).mirrored().map_vertices(|p| [-p[0], p[1], p[2]])?;
/// // Every face points inward: all are flipped back.
/// let (oriented, flipped) = consistently_oriented(&inside_out);
/// assert_eq!(flipped, inside_out.n_faces());
/// assert_eq!(oriented.faces(), icosphere(1).faces());
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn consistently_oriented(mesh: &TriMesh) -> (TriMesh, usize) {
    let flips = faces_to_flip(mesh);
    (mesh.with_faces_reversed(&flips), flips.len())
}

/// Volume enclosed by `faces` of `mesh`, each reversed where `flip` says,
/// measured from the faces' mean corner (which keeps the sum accurate far
/// from the origin).
fn signed_volume(mesh: &TriMesh, faces: &[usize], flip: &[bool]) -> f64 {
    let p = mesh.vertices();
    let mut origin = [0.0; 3];
    for &f in faces {
        for &v in &mesh.faces()[f] {
            for k in 0..3 {
                origin[k] += p[v][k];
            }
        }
    }
    let count = 3.0 * faces.len() as f64;
    let origin = origin.map(|x| x / count);
    faces
        .iter()
        .map(|&f| {
            let [a, b, c] = mesh.faces()[f].map(|v| sub(p[v], origin));
            let volume = dot(a, cross(b, c)) / 6.0;
            if flip[f] { -volume } else { volume }
        })
        .sum()
}
