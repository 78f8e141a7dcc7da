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
    let (mut vertices, mut faces) = icosahedron();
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

/// Unit sphere as a geodesic polyhedron of the given frequency: every face of
/// the icosahedron is cut into `frequency^2` triangles by a flat triangular
/// grid whose points are then projected onto the sphere. It has
/// `10 * frequency^2 + 2` vertices, so unlike [`icosphere`] (whose vertex
/// count quadruples per level) any size is within reach: frequency 35 gives
/// 12,252 vertices, 71 gives 50,412.
///
/// # Panics
/// If `frequency` is zero.
///
/// # Example
/// ```
/// let sphere = shape_features::geodesic_sphere(5);
/// assert_eq!(sphere.n_vertices(), 252);
/// assert_eq!(sphere.n_faces(), 500);
/// assert!((sphere.area() - 4.0 * std::f64::consts::PI).abs() < 0.2);
/// ```
pub fn geodesic_sphere(frequency: usize) -> TriMesh {
    assert!(frequency > 0, "geodesic sphere needs frequency >= 1");
    let f = frequency;
    let (corners, big_faces) = icosahedron();
    // A grid point is a combination of icosahedron corners with integer
    // weights summing to f; the sorted non-zero (corner, weight) pairs name
    // it independently of the face it is reached from.
    let mut index: HashMap<[(usize, usize); 3], usize> = HashMap::new();
    let mut vertices: Vec<[f64; 3]> = Vec::with_capacity(10 * f * f + 2);
    let mut vertex = |weights: [(usize, usize); 3], vertices: &mut Vec<[f64; 3]>| {
        let mut key = weights.map(|(c, w)| if w == 0 { (usize::MAX, 0) } else { (c, w) });
        key.sort_unstable();
        *index.entry(key).or_insert_with(|| {
            let mut p = [0.0; 3];
            for &(c, w) in key.iter().filter(|(_, w)| *w > 0) {
                for (pk, ck) in p.iter_mut().zip(corners[c]) {
                    *pk += w as f64 * ck;
                }
            }
            vertices.push(normalized(p));
            vertices.len() - 1
        })
    };
    let mut faces = Vec::with_capacity(20 * f * f);
    for [a, b, c] in big_faces {
        // point (i, j): weight f - i - j on a, i on b, j on c
        let mut row: Vec<Vec<usize>> = Vec::with_capacity(f + 1);
        for i in 0..=f {
            row.push(
                (0..=f - i)
                    .map(|j| vertex([(a, f - i - j), (b, i), (c, j)], &mut vertices))
                    .collect(),
            );
        }
        for i in 0..f {
            for j in 0..f - i {
                faces.push([row[i][j], row[i + 1][j], row[i][j + 1]]);
                if j + 1 < f - i {
                    faces.push([row[i + 1][j], row[i + 1][j + 1], row[i][j + 1]]);
                }
            }
        }
    }
    TriMesh::new(vertices, faces).expect("geodesic sphere is valid")
}

/// The regular icosahedron inscribed in the unit sphere: 12 vertices, 20
/// outward-facing triangles.
fn icosahedron() -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let t = f64::midpoint(1.0, 5f64.sqrt());
    let vertices: Vec<[f64; 3]> = [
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
    let faces: Vec<[usize; 3]> = vec![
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
    (vertices, faces)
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
    assert!(
        n_major >= 3 && n_minor >= 3,
        "torus needs at least 3 x 3 vertices"
    );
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
        for (mesh, chi) in [
            (icosphere(2), 2),
            (torus(2.0, 0.5, 20, 10), 0),
            (geodesic_sphere(7), 2),
        ] {
            let edges = crate::Adjacency::new(&mesh).edges().count();
            let euler = mesh.n_vertices() as i64 - edges as i64 + mesh.n_faces() as i64;
            assert_eq!(euler, chi);
        }
    }

    #[test]
    fn geodesic_sphere_sizes_orientation_and_regularity() {
        for f in [1, 2, 6, 13] {
            let sphere = geodesic_sphere(f);
            assert_eq!(sphere.n_vertices(), 10 * f * f + 2);
            assert_eq!(sphere.n_faces(), 20 * f * f);
            assert!(
                sphere
                    .vertices()
                    .iter()
                    .all(|p| (crate::mesh::norm(*p) - 1.0).abs() < 1e-12)
            );
        }
        // Frequency 1 is the icosahedron itself (same area, up to vertex order).
        assert!((geodesic_sphere(1).area() - icosphere(0).area()).abs() < 1e-12);
        // Outward faces: the signed volume approaches the ball's from below.
        let sphere = geodesic_sphere(16);
        let volume = signed_volume(&sphere);
        assert!(
            volume > 0.0 && (volume - 4.0 / 3.0 * PI).abs() < 0.02,
            "{volume}"
        );
        // No sliver triangles: the projection keeps edge lengths within a
        // factor of about 1.5 of each other (about 1.17 for the flat grid's
        // worst stretch times the corner distortion).
        let lengths: Vec<f64> = crate::Adjacency::new(&sphere)
            .edges()
            .map(|(a, b)| {
                crate::mesh::norm(crate::mesh::sub(sphere.vertices()[a], sphere.vertices()[b]))
            })
            .collect();
        let (lo, hi) = lengths
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), &l| {
                (lo.min(l), hi.max(l))
            });
        assert!(hi / lo < 1.5, "edge length ratio {}", hi / lo);
    }
}
