//! A synthetic articulated figure: a body with five limbs of different
//! lengths that bend at joints. Poses share connectivity, so the ground-truth
//! correspondence between two poses is the identity on vertex ids.

use super::TriMesh;
use super::primitives::icosphere;
use crate::vec3::{cross, dot, norm};

/// One limb: direction from the body centre, length beyond the unit body,
/// angular half-width of its base (radians) and a reference vector that fixes
/// the bending axis.
struct Limb {
    direction: [f64; 3],
    length: f64,
    half_width: f64,
    bend_reference: [f64; 3],
}

/// The five limbs; directions and lengths are irregular so that the figure has
/// no reflective symmetry (a left-right flip cannot fool a matcher).
const LIMBS: [Limb; 5] = [
    Limb {
        direction: [1.0, 0.2, 0.1],
        length: 2.2,
        half_width: 0.35,
        bend_reference: [0.0, 0.0, 1.0],
    },
    Limb {
        direction: [-0.8, 0.5, 0.2],
        length: 1.6,
        half_width: 0.3,
        bend_reference: [0.0, 0.0, 1.0],
    },
    Limb {
        direction: [0.1, -1.0, 0.3],
        length: 1.2,
        half_width: 0.3,
        bend_reference: [1.0, 0.0, 0.0],
    },
    Limb {
        direction: [-0.2, 0.1, -1.0],
        length: 2.6,
        half_width: 0.3,
        bend_reference: [1.0, 0.0, 0.0],
    },
    Limb {
        direction: [0.3, 0.9, 0.6],
        length: 0.8,
        half_width: 0.4,
        bend_reference: [1.0, 0.0, 0.0],
    },
];

/// Number of joints of [`articulated_figure`].
pub const ARTICULATED_JOINTS: usize = LIMBS.len();

/// A closed articulated figure: a unit sphere ("body") from which five limbs
/// of lengths 0.8 to 2.6 grow; limb `k` bends by `joint_angles[k]` radians at
/// a joint a little below its middle.
///
/// The mesh is an icosphere with `subdivisions` levels whose vertices are
/// pushed out radially, so every pose has the same connectivity and vertex
/// order: vertex `v` of one pose corresponds to vertex `v` of any other. The
/// bend is a rigid rotation of the limb beyond the joint blended smoothly over
/// a short zone, so poses are close to isometric. The limbs' directions and
/// lengths are irregular: the figure has no bilateral symmetry.
///
/// # Example
/// ```
/// use shape_features::{articulated_figure, ARTICULATED_JOINTS};
/// let rest = articulated_figure(3, [0.0; ARTICULATED_JOINTS]);
/// let bent = articulated_figure(3, [0.8, -0.6, 0.5, 0.7, -0.4]);
/// assert_eq!(rest.faces(), bent.faces());
/// // bending is nearly isometric: the area changes by under 3%
/// assert!((rest.area() - bent.area()).abs() / rest.area() < 0.03);
/// ```
pub fn articulated_figure(subdivisions: usize, joint_angles: [f64; ARTICULATED_JOINTS]) -> TriMesh {
    articulated_figure_from(&icosphere(subdivisions), joint_angles)
}

/// [`articulated_figure`] built on any mesh of the unit sphere instead of an
/// icosphere, for example a [`geodesic_sphere`](crate::geodesic_sphere) of
/// the frequency that gives the wanted vertex count: the figure has the
/// sphere's connectivity and vertex order.
///
/// Each vertex is pushed out along its own direction, so `sphere`'s vertices
/// need not lie exactly on the unit sphere (they are normalised first), but
/// none may be at the origin.
///
/// # Panics
/// If a vertex of `sphere` is at the origin.
///
/// # Example
/// ```
/// use shape_features::{articulated_figure_from, geodesic_sphere, ARTICULATED_JOINTS};
/// let sphere = geodesic_sphere(20);
/// let rest = articulated_figure_from(&sphere, [0.0; ARTICULATED_JOINTS]);
/// let bent = articulated_figure_from(&sphere, [0.8, -0.6, 0.5, 0.7, -0.4]);
/// assert_eq!((rest.n_vertices(), rest.faces()), (4002, bent.faces()));
/// assert!((rest.area() - bent.area()).abs() / rest.area() < 0.03);
/// ```
pub fn articulated_figure_from(
    sphere: &TriMesh,
    joint_angles: [f64; ARTICULATED_JOINTS],
) -> TriMesh {
    let limbs: Vec<([f64; 3], &Limb)> = LIMBS.iter().map(|l| (unit(l.direction), l)).collect();
    let vertices = sphere
        .vertices()
        .iter()
        .map(|&x| {
            let length = norm(x);
            assert!(length > 0.0, "sphere vertex at the origin");
            let x = x.map(|c| c / length);
            // Radial profile: an elongated half-ellipsoid per limb.
            let (mut radius, mut owner) = (1.0, None);
            for (k, (d, limb)) in limbs.iter().enumerate() {
                let u = dot(x, *d).clamp(-1.0, 1.0).acos() / limb.half_width;
                if u < 1.0 {
                    let r = 1.0 + limb.length * (1.0 - u * u).sqrt();
                    if r > radius {
                        radius = r;
                        owner = Some(k);
                    }
                }
            }
            let mut p = x.map(|c| c * radius);
            if let Some(k) = owner {
                let (d, limb) = limbs[k];
                p = bend(p, d, limb, joint_angles[k]);
            }
            p
        })
        .collect();
    TriMesh::new(vertices, sphere.faces().to_vec()).expect("articulated figure is valid")
}

/// Rotates the part of a limb beyond its joint about the joint, blending the
/// angle smoothly from 0 to `angle` over a zone of a quarter limb length.
fn bend(p: [f64; 3], d: [f64; 3], limb: &Limb, angle: f64) -> [f64; 3] {
    let joint = 1.0 + 0.45 * limb.length;
    let zone = 0.25 * limb.length;
    let t = ((dot(p, d) - joint) / zone).clamp(0.0, 1.0);
    let weight = t * t * (3.0 - 2.0 * t);
    if weight == 0.0 || angle == 0.0 {
        return p;
    }
    let axis = unit(cross(d, limb.bend_reference));
    let centre = d.map(|c| c * joint);
    let q = [p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]];
    let r = rotate(q, axis, angle * weight);
    [r[0] + centre[0], r[1] + centre[1], r[2] + centre[2]]
}

/// Rodrigues' rotation of `v` about the unit `axis` by `angle`.
fn rotate(v: [f64; 3], axis: [f64; 3], angle: f64) -> [f64; 3] {
    let (s, c) = angle.sin_cos();
    let k_cross_v = cross(axis, v);
    let k_dot_v = dot(axis, v);
    [0, 1, 2].map(|i| v[i] * c + k_cross_v[i] * s + axis[i] * k_dot_v * (1.0 - c))
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let len = norm(v);
    v.map(|c| c / len)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rest_pose_limb_tips_reach_their_lengths() {
        let mesh = articulated_figure(4, [0.0; ARTICULATED_JOINTS]);
        for limb in &LIMBS {
            let d = unit(limb.direction);
            let reach = mesh
                .vertices()
                .iter()
                .map(|&p| dot(p, d))
                .fold(f64::NEG_INFINITY, f64::max);
            assert!((reach - (1.0 + limb.length)).abs() < 0.05, "{reach}");
        }
    }

    #[test]
    fn bending_keeps_edge_lengths_nearly() {
        let rest = articulated_figure(3, [0.0; ARTICULATED_JOINTS]);
        let bent = articulated_figure(3, [0.9, -0.9, 0.9, -0.9, 0.9]);
        let adjacency = crate::Adjacency::new(&rest);
        let mut strains: Vec<f64> = adjacency
            .edges()
            .map(|(a, b)| {
                let l0 = norm(crate::vec3::sub(rest.vertices()[a], rest.vertices()[b]));
                let l1 = norm(crate::vec3::sub(bent.vertices()[a], bent.vertices()[b]));
                (l1 - l0).abs() / l0
            })
            .collect();
        strains.sort_by(f64::total_cmp);
        let mean = strains.iter().sum::<f64>() / strains.len() as f64;
        let p95 = strains[strains.len() * 95 / 100];
        // Strain is confined to the blend zones (the inner side of a joint is
        // compressed, the outer side stretched): 2% on average, under 16% for
        // 95% of the edges at these sharp (0.9 rad) bends.
        assert!(mean < 0.03, "mean strain {mean}");
        assert!(p95 < 0.2, "95th percentile strain {p95}");
    }

    #[test]
    fn any_sphere_mesh_gives_the_same_figure() {
        let angles = [0.7, -0.5, 0.4, 0.6, -0.3];
        // On the icosphere it is articulated_figure itself.
        let ico = articulated_figure(3, angles);
        let from = articulated_figure_from(&icosphere(3), angles);
        assert_eq!(ico.vertices(), from.vertices());
        assert_eq!(ico.faces(), from.faces());
        // On a geodesic sphere of similar resolution the limbs reach as far
        // and the area agrees to the discretisation (about 1% at ~600 vertices).
        let geo = articulated_figure_from(&crate::geodesic_sphere(8), [0.0; ARTICULATED_JOINTS]);
        let rest = articulated_figure(3, [0.0; ARTICULATED_JOINTS]);
        assert_eq!(geo.n_vertices(), 642);
        assert!(
            (geo.area() - rest.area()).abs() / rest.area() < 0.05,
            "{} vs {}",
            geo.area(),
            rest.area()
        );
    }
}
