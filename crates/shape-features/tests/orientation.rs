//! Consistent face orientation (`faces_to_flip`, `consistently_oriented`)
//! on closed and open surfaces, several components and a Möbius strip.

use shape_features::{TriMesh, consistently_oriented, faces_to_flip, grid, icosphere};

/// `mesh` with the faces in `which` reversed.
fn reversed(mesh: &TriMesh, which: &[usize]) -> TriMesh {
    mesh.with_faces_reversed(which)
}

/// Edges whose two faces traverse them in the same direction.
fn inconsistent_edges(mesh: &TriMesh) -> usize {
    let mut directed: Vec<(usize, usize)> = mesh
        .faces()
        .iter()
        .flat_map(|f| (0..3).map(move |k| (f[k], f[(k + 1) % 3])))
        .collect();
    directed.sort_unstable();
    directed.windows(2).filter(|w| w[0] == w[1]).count()
}

/// The union of two meshes, the second's vertex ids shifted.
fn union(a: &TriMesh, b: &TriMesh) -> TriMesh {
    let n = a.n_vertices();
    let vertices = [a.vertices(), b.vertices()].concat();
    let mut faces = a.faces().to_vec();
    faces.extend(b.faces().iter().map(|f| f.map(|v| v + n)));
    TriMesh::new(vertices, faces).unwrap()
}

#[test]
fn mixed_faces_of_a_closed_surface_are_found_and_fixed() {
    let sphere = icosphere(3);
    assert!(faces_to_flip(&sphere).is_empty());
    let wrong: Vec<usize> = (0..sphere.n_faces()).step_by(3).collect();
    let mixed = reversed(&sphere, &wrong);
    assert!(inconsistent_edges(&mixed) > 0);
    assert_eq!(faces_to_flip(&mixed), wrong);
    let (fixed, flipped) = consistently_oriented(&mixed);
    assert_eq!(flipped, wrong.len());
    assert_eq!(fixed.faces(), sphere.faces());
}

#[test]
fn an_inside_out_closed_surface_is_turned_outward() {
    let sphere = icosphere(2);
    let all: Vec<usize> = (0..sphere.n_faces()).collect();
    let inside_out = reversed(&sphere, &all);
    // Consistent, but the normals point inward: every face is flipped.
    assert_eq!(inconsistent_edges(&inside_out), 0);
    assert_eq!(faces_to_flip(&inside_out), all);
    // Far from the origin too (the volume is measured from the centroid).
    let far = inside_out.map_vertices(|p| p.map(|x| x + 1e6)).unwrap();
    assert_eq!(faces_to_flip(&far), all);
}

#[test]
fn an_open_surface_keeps_the_orientation_of_most_of_its_faces() {
    let plane = grid(10, 10, 1.0, 1.0);
    let minority: Vec<usize> = (0..plane.n_faces()).step_by(4).collect();
    assert_eq!(faces_to_flip(&reversed(&plane, &minority)), minority);
    // With three quarters reversed, the other quarter is the one to flip.
    let majority: Vec<usize> = (0..plane.n_faces()).filter(|f| f % 4 != 0).collect();
    assert_eq!(faces_to_flip(&reversed(&plane, &majority)), minority);
}

#[test]
fn components_are_oriented_independently() {
    let sphere = icosphere(2);
    let plane = grid(4, 4, 1.0, 1.0);
    let all: Vec<usize> = (0..sphere.n_faces()).collect();
    let mesh = union(&reversed(&sphere, &all), &plane);
    assert_eq!(faces_to_flip(&mesh), all);
}

#[test]
fn a_moebius_strip_is_oriented_up_to_one_seam() {
    // A strip of 24 quads whose ends are glued with a half twist.
    let n = 24;
    let vertices: Vec<[f64; 3]> = (0..n)
        .flat_map(|i| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            [-0.2, 0.2].map(|w| {
                let (r, z) = (1.0 + w * (t / 2.0).cos(), w * (t / 2.0).sin());
                [r * t.cos(), r * t.sin(), z]
            })
        })
        .collect();
    let mut faces = Vec::new();
    for i in 0..n {
        let (a, b) = (2 * i, 2 * i + 1);
        // The last quad joins the first with its sides swapped.
        let (c, d) = if i + 1 < n {
            (2 * i + 2, 2 * i + 3)
        } else {
            (1, 0)
        };
        faces.push([a, c, b]);
        faces.push([b, c, d]);
    }
    let strip = TriMesh::new(vertices, faces).unwrap();
    let (oriented, _) = consistently_oriented(&strip);
    // No orientation is consistent everywhere; one seam edge remains.
    assert_eq!(inconsistent_edges(&oriented), 1);
}
