//! Generated meshes with known geometry, for tests, examples and benchmarks.

use super::TriMesh;
use std::collections::HashMap;
use std::f64::consts::TAU;

/// Unit sphere as a subdivided icosahedron: `10 * 4^s + 2` vertices for
/// `subdivisions = s`, vertices projected onto the sphere, outward normals.
///
/// # Example
/// ```
/// let sphere = shape_features::icosphere(3);
/// assert_eq!(sphere.n_vertices(), 642);
/// assert!((sphere.area() - 4.0 * std::f64::consts::PI).abs() < 0.1);
/// ```
pub fn icosphere(subdivisions: usize) -> TriMesh {
    let t = f64::midpoint(1.0, 5f64.sqrt());
    let mut vertices: Vec<[f64; 3]> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .into_iter()
    .map(normalized)
    .collect();
    let mut faces: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut midpoint: HashMap<(usize, usize), usize> = HashMap::new();
        let mut split = |a: usize, b: usize, vertices: &mut Vec<[f64; 3]>| {
            let key = (a.min(b), a.max(b));
            *midpoint.entry(key).or_insert_with(|| {
                let (p, q) = (vertices[a], vertices[b]);
                vertices.push(normalized([p[0] + q[0], p[1] + q[1], p[2] + q[2]]));
                vertices.len() - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = split(a, b, &mut vertices);
            let bc = split(b, c, &mut vertices);
            let ca = split(c, a, &mut vertices);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    TriMesh::new(vertices, faces).expect("icosphere is valid")
}

/// Flat rectangle `[0, width] x [0, height]` in the plane z = 0, split into
/// `nx x ny` cells of two triangles each (alternating diagonals); it has a
/// boundary.
///
/// # Panics
/// If `nx` or `ny` is zero.
///
/// # Example
/// ```
/// let plane = shape_features::grid(10, 5, 2.0, 1.0);
/// assert_eq!(plane.n_vertices(), 66);
/// assert!((plane.area() - 2.0).abs() < 1e-12);
/// ```
pub fn grid(nx: usize, ny: usize, width: f64, height: f64) -> TriMesh {
    assert!(nx > 0 && ny > 0, "grid needs at least one cell");
    let index = |i: usize, j: usize| j * (nx + 1) + i;
    let mut vertices = Vec::with_capacity((nx + 1) * (ny + 1));
    for j in 0..=ny {
        for i in 0..=nx {
            vertices.push([
                width * i as f64 / nx as f64,
                height * j as f64 / ny as f64,
                0.0,
            ]);
        }
    }
    let mut faces = Vec::with_capacity(2 * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let (a, b, c, d) = (
                index(i, j),
                index(i + 1, j),
                index(i + 1, j + 1),
                index(i, j + 1),
            );
            if (i + j) % 2 == 0 {
                faces.extend([[a, b, c], [a, c, d]]);
            } else {
                faces.extend([[a, b, d], [b, c, d]]);
            }
        }
    }
    TriMesh::new(vertices, faces).expect("grid is valid")
}

/// Torus with centre-line radius `major` and tube radius `minor`, sampled at
/// `n_major x n_minor` vertices (closed, genus one, outward normals).
///
/// # Panics
/// If `n_major < 3` or `n_minor < 3`.
///
/// # Example
/// ```
/// let torus = shape_features::torus(2.0, 0.5, 60, 30);
/// let exact = 4.0 * std::f64::consts::PI.powi(2) * 2.0 * 0.5;
/// assert!((torus.area() - exact).abs() / exact < 0.01);
/// ```
pub fn torus(major: f64, minor: f64, n_major: usize, n_minor: usize) -> TriMesh {
    assert!(n_major >= 3 && n_minor >= 3, "torus needs at least 3 x 3 vertices");
    let index = |i: usize, j: usize| (i % n_major) * n_minor + (j % n_minor);
    let mut vertices = Vec::with_capacity(n_major * n_minor);
    for i in 0..n_major {
        let u = TAU * i as f64 / n_major as f64;
        for j in 0..n_minor {
            let w = TAU * j as f64 / n_minor as f64;
            let r = major + minor * w.cos();
            vertices.push([r * u.cos(), r * u.sin(), minor * w.sin()]);
        }
    }
    let mut faces = Vec::with_capacity(2 * n_major * n_minor);
    for i in 0..n_major {
        for j in 0..n_minor {
            let (a, b, c, d) = (
                index(i, j),
                index(i + 1, j),
                index(i + 1, j + 1),
                index(i, j + 1),
            );
            faces.extend([[a, b, c], [a, c, d]]);
        }
    }
    TriMesh::new(vertices, faces).expect("torus is valid")
}

/// Open cylinder of `radius` around the z axis, from z = 0 to z = `height`,
/// with `n_around` vertices per ring and `n_height + 1` rings (two boundary
/// loops, outward normals).
///
/// # Panics
/// If `n_around < 3` or `n_height == 0`.
///
/// # Example
/// ```
/// let tube = shape_features::cylinder(1.0, 2.0, 64, 10);
/// let exact = 2.0 * std::f64::consts::PI * 2.0;
/// assert!((tube.area() - exact).abs() / exact < 0.01);
/// ```
pub fn cylinder(radius: f64, height: f64, n_around: usize, n_height: usize) -> TriMesh {
    assert!(n_around >= 3 && n_height > 0, "cylinder needs 3 x 1 cells");
    let index = |i: usize, j: usize| j * n_around + (i % n_around);
    let mut vertices = Vec::with_capacity(n_around * (n_height + 1));
    for j in 0..=n_height {
        let z = height * j as f64 / n_height as f64;
        for i in 0..n_around {
            let u = TAU * i as f64 / n_around as f64;
            vertices.push([radius * u.cos(), radius * u.sin(), z]);
        }
    }
    let mut faces = Vec::with_capacity(2 * n_around * n_height);
    for j in 0..n_height {
        for i in 0..n_around {
            let (a, b, c, d) = (
                index(i, j),
                index(i + 1, j),
                index(i + 1, j + 1),
                index(i, j + 1),
            );
            faces.extend([[a, b, c], [a, c, d]]);
        }
    }
    TriMesh::new(vertices, faces).expect("cylinder is valid")
}

fn normalized(p: [f64; 3]) -> [f64; 3] {
    let len = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    [p[0] / len, p[1] / len, p[2] / len]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn signed_volume(mesh: &TriMesh) -> f64 {
        mesh.faces()
            .iter()
            .map(|&[a, b, c]| {
                let (p, q, r) = (mesh.vertices()[a], mesh.vertices()[b], mesh.vertices()[c]);
                (p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0])
                    + p[2] * (q[0] * r[1] - q[1] * r[0]))
                    / 6.0
            })
            .sum()
    }

    #[test]
    fn closed_primitives_face_outwards() {
        let sphere = icosphere(4);
        assert!((signed_volume(&sphere) - 4.0 / 3.0 * PI).abs() < 0.02);
        let t = torus(2.0, 0.5, 80, 40);
        let exact = 2.0 * PI * PI * 2.0 * 0.25;
        assert!((signed_volume(&t) - exact).abs() / exact < 0.01);
    }

    #[test]
    fn euler_characteristic() {
        for (mesh, chi) in [(icosphere(2), 2), (torus(2.0, 0.5, 20, 10), 0)] {
            let edges = crate::Adjacency::new(&mesh).edges().count();
            let euler = mesh.n_vertices() as i64 - edges as i64 + mesh.n_faces() as i64;
            assert_eq!(euler, chi);
        }
    }
}
