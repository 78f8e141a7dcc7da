//! The heat kernel chirality: antisymmetry, reflection, rigid motions,
//! scaling and bending.

use shape_features::{
    ARTICULATED_JOINTS, EdgeGeodesics, SolverError, SpectrumParams, TriMesh, articulated_figure,
    farthest_point_sampling, heat_kernel_chirality, laplacian_spectrum,
};

const TIME: f64 = 0.02;

fn chirality(mesh: &TriMesh, points: &[usize]) -> Vec<f64> {
    let spectrum = laplacian_spectrum(
        mesh,
        &SpectrumParams {
            k: 60,
            ..SpectrumParams::default()
        },
    )
    .unwrap();
    heat_kernel_chirality(mesh, &spectrum, points, TIME).unwrap()
}

fn rest() -> TriMesh {
    articulated_figure(3, [0.0; ARTICULATED_JOINTS])
}

fn points(mesh: &TriMesh) -> Vec<usize> {
    farthest_point_sampling(&EdgeGeodesics::new(mesh), 16, &[]).unwrap()
}

/// The largest absolute value, to make tolerances relative.
fn scale(chi: &[f64]) -> f64 {
    chi.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

#[test]
fn swapping_two_points_negates_and_cyclic_shifts_keep_it() {
    let mesh = rest();
    let p = points(&mesh);
    let n = p.len();
    let chi = chirality(&mesh, &p);
    let at = |a: usize, b: usize, c: usize| chi[(a * n + b) * n + c];
    let tol = 1e-9 * scale(&chi);
    assert!(scale(&chi) > 0.0);
    for a in 0..n {
        for b in 0..n {
            for c in 0..n {
                assert!((at(a, b, c) + at(b, a, c)).abs() <= tol);
                assert!((at(a, b, c) - at(b, c, a)).abs() <= tol);
                if a == b || b == c || a == c {
                    assert_eq!(at(a, b, c), 0.0);
                }
            }
        }
    }
}

#[test]
fn a_mirror_image_negates_every_triple() {
    let mesh = rest();
    // Mirrored through x = 0, faces rewound so that normals point outwards.
    let mirrored = mesh.mirrored();
    let p = points(&mesh);
    let (chi, mirror) = (chirality(&mesh, &p), chirality(&mirrored, &p));
    let tol = 1e-6 * scale(&chi);
    for (x, y) in chi.iter().zip(&mirror) {
        assert!((x + y).abs() <= tol, "{x} against {y}");
    }
}

#[test]
fn rigid_motion_and_scaling_change_nothing() {
    let mesh = rest();
    let (c, s) = (0.6_f64.cos(), 0.6_f64.sin());
    let moved = TriMesh::new(
        mesh.vertices()
            .iter()
            .map(|p| {
                let q = [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]];
                q.map(|x| 3.5 * x + 1.0)
            })
            .collect(),
        mesh.faces().to_vec(),
    )
    .unwrap();
    let p = points(&mesh);
    let (chi, other) = (chirality(&mesh, &p), chirality(&moved, &p));
    let tol = 1e-6 * scale(&chi);
    for (x, y) in chi.iter().zip(&other) {
        assert!((x - y).abs() <= tol, "{x} against {y}");
    }
}

#[test]
fn bending_keeps_the_sign_of_every_clear_triple() {
    let (a, b) = (rest(), articulated_figure(3, [0.6, -0.5, 0.4, 0.5, -0.3]));
    let p = points(&a);
    let (chi, bent) = (chirality(&a, &p), chirality(&b, &p));
    let clear = 0.05 * scale(&chi);
    let (mut kept, mut total) = (0, 0);
    for (x, y) in chi.iter().zip(&bent) {
        if x.abs() > clear {
            total += 1;
            kept += usize::from(x.signum() == y.signum());
        }
    }
    assert!(total > 100, "only {total} clear triples");
    assert_eq!(kept, total, "{kept} of {total} signs kept");
}

#[test]
fn bad_arguments_are_errors() {
    let mesh = rest();
    let spectrum = laplacian_spectrum(
        &mesh,
        &SpectrumParams {
            k: 10,
            ..SpectrumParams::default()
        },
    )
    .unwrap();
    for time in [0.0, -1.0, f64::NAN] {
        assert!(matches!(
            heat_kernel_chirality(&mesh, &spectrum, &[0, 1, 2], time),
            Err(SolverError::InvalidArgument(_))
        ));
    }
    assert!(matches!(
        heat_kernel_chirality(&mesh, &spectrum, &[0, mesh.n_vertices()], TIME),
        Err(SolverError::VertexOutOfBounds { .. })
    ));
    let other = articulated_figure(2, [0.0; ARTICULATED_JOINTS]);
    assert!(matches!(
        heat_kernel_chirality(&other, &spectrum, &[0, 1, 2], TIME),
        Err(SolverError::InvalidArgument(_))
    ));
}
