//! Behaviour of the Laplace-Beltrami eigensolver on shapes with known spectra.

use faer::{Mat, Side};
use shape_features::{
    Adjacency, SolverError, Spectrum, SpectrumParams, TriMesh, cotan_laplacian,
    generalized_spectrum, grid, heat_kernel_signature, hks_default_times, icosphere,
    laplacian_spectrum, local_maxima, lumped_mass, scaled_heat_kernel_signature, torus,
};
use std::f64::consts::{PI, TAU};

fn params(k: usize) -> SpectrumParams {
    SpectrumParams {
        k,
        ..SpectrumParams::default()
    }
}

/// Reference: all eigenvalues of `M^{-1/2} L M^{-1/2}` by faer's dense solver.
fn dense_eigenvalues(mesh: &TriMesh) -> Vec<f64> {
    let l = cotan_laplacian(mesh);
    let d: Vec<f64> = lumped_mass(mesh).iter().map(|m| m.sqrt()).collect();
    let n = d.len();
    let mut a = Mat::<f64>::zeros(n, n);
    for j in 0..n {
        for (&i, &v) in l.row_idx_of_col_raw(j).iter().zip(l.val_of_col(j)) {
            a[(i, j)] += v / (d[i] * d[j]);
        }
    }
    let eigen = a.self_adjoint_eigen(Side::Lower).unwrap();
    let s = eigen.S().column_vector();
    (0..n).map(|i| s[i]).collect()
}

/// Explicit checks of a solver result: `Phi^T M Phi = I` and small residuals
/// `||L phi - lambda M phi||_{M^-1}` relative to `lambda - sigma`.
fn assert_valid_pairs(mesh: &TriMesh, spectrum: &Spectrum) {
    let l = cotan_laplacian(mesh);
    let phi = &spectrum.eigenvectors;
    let (n, k) = (phi.nrows(), phi.ncols());
    let m = &spectrum.mass;
    let mphi = Mat::<f64>::from_fn(n, k, |i, c| m[i] * phi[(i, c)]);
    let gram = phi.transpose() * &mphi;
    for a in 0..k {
        for b in 0..k {
            let expected = if a == b { 1.0 } else { 0.0 };
            assert!(
                (gram[(a, b)] - expected).abs() < 1e-10,
                "gram[{a}, {b}] = {}",
                gram[(a, b)]
            );
        }
    }
    let lphi = &l * phi;
    for c in 0..k {
        let lambda = spectrum.eigenvalues[c];
        let r: f64 = (0..n)
            .map(|i| (lphi[(i, c)] - lambda * mphi[(i, c)]).powi(2) / m[i])
            .sum::<f64>()
            .sqrt();
        assert!(
            r <= 1e-8 * (lambda - spectrum.info.shift),
            "pair {c}: residual {r:e} for lambda {lambda}"
        );
    }
    assert!(spectrum.info.residual < 1e-8);
    assert!(spectrum.eigenvalues.windows(2).all(|w| w[0] <= w[1]));
}

#[test]
fn sphere_eigenvalues_cluster_as_spherical_harmonics() {
    // Unit sphere: lambda = l (l + 1) with multiplicity 2 l + 1. The
    // cotangent Laplacian converges at second order in the edge length
    // (h ~ 0.035 for subdivision 5, so errors of order (l h)^2 / 10); the
    // worst error measured for l <= 5 is 0.3 %, inside the 1 % asked for. The
    // icosahedral symmetry splits each cluster into exact multiplicities 3, 4
    // and 5, which the block Lanczos iteration must all find.
    let sphere = icosphere(5);
    let spectrum = laplacian_spectrum(&sphere, &params(40)).unwrap();
    assert!(spectrum.info.converged);
    let mut start = 0;
    for l in 0..=5_usize {
        let exact = (l * (l + 1)) as f64;
        let count = spectrum
            .eigenvalues
            .iter()
            .filter(|&&x| (x - exact).abs() <= 0.01 * exact.max(1.0))
            .count();
        assert_eq!(
            count,
            2 * l + 1,
            "l = {l}: {:?}",
            &spectrum.eigenvalues[start..]
        );
        start += 2 * l + 1;
    }
    // the next cluster (l = 6, lambda = 42) starts right after
    assert!((spectrum.eigenvalues[36] - 42.0).abs() < 0.42);
    assert_valid_pairs(&sphere, &spectrum);
}

#[test]
fn unit_square_has_neumann_eigenvalues() {
    // Free boundary: lambda = pi^2 (a^2 + b^2), cos(a pi x) cos(b pi y).
    // Second-order convergence: with h = 1/60 the relative error of mode
    // (a, b) is of order (pi a h)^2 / 12 + (pi b h)^2 / 12 <= 0.3 % for
    // a, b <= 3 (measured: at most 0.24 %); we allow 1 %.
    let plane = grid(60, 60, 1.0, 1.0);
    let spectrum = laplacian_spectrum(&plane, &params(12)).unwrap();
    let mut exact: Vec<f64> = (0..4)
        .flat_map(|a| (0..4).map(move |b| PI * PI * (a * a + b * b) as f64))
        .collect();
    exact.sort_by(f64::total_cmp);
    assert!(spectrum.eigenvalues[0].abs() < 1e-9);
    for i in 1..12 {
        let rel = (spectrum.eigenvalues[i] - exact[i]).abs() / exact[i];
        assert!(
            rel < 0.01,
            "{i}: {} vs {}",
            spectrum.eigenvalues[i],
            exact[i]
        );
    }
    assert_valid_pairs(&plane, &spectrum);
}

#[test]
fn small_meshes_agree_with_the_dense_solver() {
    // an irregular shape without symmetry: a bumpy, stretched sphere
    let bumpy = icosphere(2).map_vertices(|p| {
        let s = 1.0 + 0.05 * (7.0 * p[0] + 3.0 * p[1] + 5.0 * p[2]).sin();
        [s * p[0], 1.3 * s * p[1], s * p[2]]
    });
    let cases = [
        (icosphere(2), 30),
        (torus(2.0, 0.6, 30, 24), 100),
        (grid(17, 11, 1.7, 1.0), 40),
        (bumpy.unwrap(), 40),
    ];
    for (mesh, k) in cases {
        let spectrum = laplacian_spectrum(&mesh, &params(k)).unwrap();
        assert!(spectrum.info.iterations > 0, "the Krylov path must be used");
        assert!(spectrum.info.converged);
        let dense = dense_eigenvalues(&mesh);
        let scale = dense[k - 1];
        for i in 0..k {
            let error = (spectrum.eigenvalues[i] - dense[i]).abs();
            assert!(
                error <= 1e-8 * dense[i].max(1e-3 * scale),
                "eigenvalue {i}: {} vs {}",
                spectrum.eigenvalues[i],
                dense[i]
            );
        }
        assert_valid_pairs(&mesh, &spectrum);
    }
}

/// All eigenvalues of a torus mesh by Fourier decomposition over its
/// rotational symmetry: vertex `(i, j)` is `i * n_minor + j` and the stiffness
/// only couples ring `i` to rings `i - 1, i, i + 1`. Mode `m` of
/// `e^{2 pi i m i / n_major}` gives a Hermitian `n_minor x n_minor` problem,
/// solved as a real `2 n_minor` problem whose eigenvalues come in pairs (the
/// modes `m` and `-m`); mode 0 is solved alone.
fn torus_eigenvalues_by_symmetry(mesh: &TriMesh, n_major: usize, n_minor: usize) -> Vec<f64> {
    let l = cotan_laplacian(mesh);
    let mass = lumped_mass(mesh);
    // block[s][(j, j')] = L[(0, j), (s, j')] for ring offsets s = -1, 0, 1
    let mut blocks = [(); 3].map(|()| Mat::<f64>::zeros(n_minor, n_minor));
    for col in 0..l.ncols() {
        let (ring, jp) = (col / n_minor, col % n_minor);
        let slot = match ring {
            0 => 1,
            1 => 2,
            r if r == n_major - 1 => 0,
            _ => continue,
        };
        for (&row, &v) in l.row_idx_of_col_raw(col).iter().zip(l.val_of_col(col)) {
            if row < n_minor {
                blocks[slot][(row, jp)] += v;
            }
        }
    }
    let d: Vec<f64> = (0..n_minor).map(|j| mass[j].sqrt()).collect();
    let mut values = Vec::new();
    for m in 0..=n_major / 2 {
        let angle = TAU * m as f64 / n_major as f64;
        let (c, s) = (angle.cos(), angle.sin());
        // H = A + i B with A = B0 + (B1 + B-1) cos, B = (B1 - B-1) sin
        let a = Mat::<f64>::from_fn(n_minor, n_minor, |p, q| {
            (blocks[1][(p, q)] + c * (blocks[2][(p, q)] + blocks[0][(p, q)])) / (d[p] * d[q])
        });
        let b = Mat::<f64>::from_fn(n_minor, n_minor, |p, q| {
            s * (blocks[2][(p, q)] - blocks[0][(p, q)]) / (d[p] * d[q])
        });
        if m == 0 || 2 * m == n_major {
            let eigen = a.self_adjoint_eigenvalues(Side::Lower).unwrap();
            values.extend(eigen);
            continue;
        }
        let nn = n_minor;
        let real = Mat::<f64>::from_fn(2 * nn, 2 * nn, |p, q| match (p < nn, q < nn) {
            (true, true) => a[(p, q)],
            (false, false) => a[(p - nn, q - nn)],
            (true, false) => -b[(p, q - nn)],
            (false, true) => b[(p - nn, q)],
        });
        // each eigenvalue of the real form appears once for m and once for -m
        values.extend(real.self_adjoint_eigenvalues(Side::Lower).unwrap());
    }
    values.sort_by(f64::total_cmp);
    values
}

#[test]
fn the_symmetry_reference_matches_the_dense_solver_on_a_small_torus() {
    let (n_major, n_minor) = (25, 20);
    let mesh = torus(2.0, 0.5, n_major, n_minor);
    let by_symmetry = torus_eigenvalues_by_symmetry(&mesh, n_major, n_minor);
    let dense = dense_eigenvalues(&mesh);
    assert_eq!(by_symmetry.len(), dense.len());
    for (a, b) in by_symmetry.iter().zip(&dense) {
        assert!((a - b).abs() <= 1e-9 * dense[dense.len() - 1], "{a} vs {b}");
    }
}

#[test]
fn no_eigenvalue_of_a_large_torus_is_missed() {
    // 125 x 100 = 12,500 vertices, k = 100: every copy of the paired
    // eigenvalues must be found, checked against the exact discrete spectrum
    // obtained through the rotational symmetry.
    let (n_major, n_minor) = (125, 100);
    let mesh = torus(2.0, 0.5, n_major, n_minor);
    let spectrum = laplacian_spectrum(&mesh, &params(100)).unwrap();
    assert!(spectrum.info.converged);
    let exact = torus_eigenvalues_by_symmetry(&mesh, n_major, n_minor);
    for i in 0..100 {
        let error = (spectrum.eigenvalues[i] - exact[i]).abs();
        assert!(
            error <= 1e-8 * exact[i].max(1e-3 * exact[99]),
            "eigenvalue {i}: {} vs exact {}",
            spectrum.eigenvalues[i],
            exact[i]
        );
    }
    // pairs: lambda_1 = lambda_2 (rotation about the axis)
    assert!(
        (spectrum.eigenvalues[1] - spectrum.eigenvalues[2]).abs() < 1e-8 * spectrum.eigenvalues[1]
    );
    assert_valid_pairs(&mesh, &spectrum);
}

#[test]
fn disconnected_meshes_have_one_zero_eigenvalue_per_component() {
    let a = icosphere(2);
    let b = icosphere(2)
        .map_vertices(|p| [p[0] + 5.0, p[1], p[2]])
        .unwrap();
    let offset = a.n_vertices();
    let vertices = [a.vertices(), b.vertices()].concat();
    let faces: Vec<[usize; 3]> = a
        .faces()
        .iter()
        .copied()
        .chain(b.faces().iter().map(|f| f.map(|v| v + offset)))
        .collect();
    let both = TriMesh::new(vertices, faces).unwrap();
    let spectrum = laplacian_spectrum(&both, &params(8)).unwrap();
    assert!(spectrum.eigenvalues[..2].iter().all(|x| x.abs() < 1e-9));
    // then the l = 1 triple of each sphere: six values near 2
    assert!(
        spectrum.eigenvalues[2..8]
            .iter()
            .all(|x| (x - 2.0).abs() < 0.1)
    );
    assert_valid_pairs(&both, &spectrum);
}

#[test]
fn eigenvalues_scale_with_inverse_area() {
    let sphere = icosphere(3);
    let big = sphere.map_vertices(|p| p.map(|c| 3.0 * c)).unwrap();
    let a = laplacian_spectrum(&sphere, &params(10)).unwrap();
    let b = laplacian_spectrum(&big, &params(10)).unwrap();
    for i in 1..10 {
        assert!((a.eigenvalues[i] - 9.0 * b.eigenvalues[i]).abs() < 1e-8 * a.eigenvalues[i]);
    }
}

#[test]
fn invalid_input_is_an_error() {
    let sphere = icosphere(1);
    assert!(matches!(
        laplacian_spectrum(&sphere, &params(100)),
        Err(SolverError::InvalidEigenpairCount {
            requested: 100,
            dimension: 42
        })
    ));
    // an unreferenced vertex has no mass
    let mut vertices = sphere.vertices().to_vec();
    vertices.push([3.0, 0.0, 0.0]);
    let lonely = TriMesh::new(vertices, sphere.faces().to_vec()).unwrap();
    assert!(matches!(
        laplacian_spectrum(&lonely, &params(5)),
        Err(SolverError::NonPositiveMass { vertex: 42, .. })
    ));
    let l = cotan_laplacian(&sphere);
    let wrong = vec![1.0; 41];
    assert!(matches!(
        generalized_spectrum(l.as_ref(), &wrong, &params(5)),
        Err(SolverError::InvalidArgument(_))
    ));
}

/// A prolate ellipsoid, 3 x 1 x 1, with tip vertices at (+-3, 0, 0).
fn ellipsoid() -> TriMesh {
    icosphere(4)
        .map_vertices(|p| [3.0 * p[0], p[1], p[2]])
        .unwrap()
}

#[test]
fn hks_is_constant_on_the_sphere() {
    // k = 36 holds the complete clusters l <= 5, so by the addition theorem
    // the exact truncated signature is sum_l (2l + 1) / (4 pi) e^{-l(l+1) t},
    // the same at every point. On the mesh, vertex masses vary by about 20 %
    // between valence-5 and valence-6 vertices, yet the discrete signature
    // must stay constant up to the discretisation error of the eigenvectors
    // (second order in h; measured below 0.5 % here, allowed 2 %).
    let sphere = icosphere(4);
    let spectrum = laplacian_spectrum(&sphere, &params(36)).unwrap();
    let times = hks_default_times(&spectrum, 8).unwrap();
    let hks = heat_kernel_signature(&spectrum, &times).unwrap();
    for (j, &t) in times.iter().enumerate() {
        let exact: f64 = (0..=5)
            .map(|l| (2 * l + 1) as f64 / (4.0 * PI) * (-((l * (l + 1)) as f64) * t).exp())
            .sum();
        for v in 0..sphere.n_vertices() {
            let rel = (hks[(v, j)] - exact).abs() / exact;
            assert!(
                rel < 0.02,
                "t = {t}, vertex {v}: {} vs {exact}",
                hks[(v, j)]
            );
        }
    }
}

#[test]
fn hks_maxima_at_large_time_are_the_tips() {
    let shape = ellipsoid();
    let spectrum = laplacian_spectrum(&shape, &params(30)).unwrap();
    let times = hks_default_times(&spectrum, 10).unwrap();
    let hks = heat_kernel_signature(&spectrum, &times).unwrap();
    let column: Vec<f64> = (0..shape.n_vertices()).map(|v| hks[(v, 9)]).collect();
    let maxima = local_maxima(&Adjacency::new(&shape), &column, 2);
    let tip = |sign: f64| {
        (0..shape.n_vertices())
            .find(|&v| (shape.vertices()[v][0] - sign * 3.0).abs() < 1e-12)
            .unwrap()
    };
    let mut top_two = maxima[..2].to_vec();
    top_two.sort_unstable();
    let mut tips = vec![tip(1.0), tip(-1.0)];
    tips.sort_unstable();
    assert_eq!(top_two, tips);
}

fn rotate(p: [f64; 3]) -> [f64; 3] {
    // rotation by 0.7 rad about the unit axis (2, -1, 2) / 3, then a shift
    let axis = [2.0 / 3.0, -1.0 / 3.0, 2.0 / 3.0];
    let (s, c) = 0.7_f64.sin_cos();
    let d = axis[0] * p[0] + axis[1] * p[1] + axis[2] * p[2];
    let cross = [
        axis[1] * p[2] - axis[2] * p[1],
        axis[2] * p[0] - axis[0] * p[2],
        axis[0] * p[1] - axis[1] * p[0],
    ];
    [0, 1, 2].map(|i| p[i] * c + cross[i] * s + axis[i] * d * (1.0 - c) + [1.0, -2.0, 0.5][i])
}

/// A shape with simple (non-repeated) eigenvalues: a bumpy ellipsoid.
fn bumpy_ellipsoid() -> TriMesh {
    icosphere(3)
        .map_vertices(|p| {
            let s = 1.0 + 0.1 * (3.0 * p[0] + 2.0 * p[1] - p[2]).sin();
            [2.0 * s * p[0], 1.2 * s * p[1], s * p[2]]
        })
        .unwrap()
}

#[test]
fn hks_is_invariant_under_rigid_motion() {
    let shape = bumpy_ellipsoid();
    let moved = shape.map_vertices(rotate).unwrap();
    let a = laplacian_spectrum(&shape, &params(40)).unwrap();
    let b = laplacian_spectrum(&moved, &params(40)).unwrap();
    let times = hks_default_times(&a, 6).unwrap();
    let ha = heat_kernel_signature(&a, &times).unwrap();
    let hb = heat_kernel_signature(&b, &times).unwrap();
    for j in 0..times.len() {
        for v in 0..shape.n_vertices() {
            // rounding in the rotated coordinates perturbs the cotangents at
            // 1e-15; the solver tolerance bounds eigenvector errors near 1e-9
            assert!((ha[(v, j)] - hb[(v, j)]).abs() < 1e-7 * ha[(v, j)]);
        }
    }
}

#[test]
fn scaled_hks_is_invariant_under_scaling() {
    let shape = bumpy_ellipsoid();
    let s = 2.5;
    let big = shape.map_vertices(|p| p.map(|c| s * c)).unwrap();
    let a = laplacian_spectrum(&shape, &params(40)).unwrap();
    let b = laplacian_spectrum(&big, &params(40)).unwrap();
    let times_a = hks_default_times(&a, 6).unwrap();
    let times_b = hks_default_times(&b, 6).unwrap();
    // the default times scale with 1 / lambda, i.e. with s^2
    for (ta, tb) in times_a.iter().zip(&times_b) {
        assert!((tb - s * s * ta).abs() < 1e-8 * tb);
    }
    let ha = scaled_heat_kernel_signature(&a, &times_a).unwrap();
    let hb = scaled_heat_kernel_signature(&b, &times_b).unwrap();
    for j in 0..times_a.len() {
        for v in 0..shape.n_vertices() {
            assert!((ha[(v, j)] - hb[(v, j)]).abs() < 1e-7 * ha[(v, j)]);
        }
    }
    // the plain signature scales as 1 / s^2 instead
    let pa = heat_kernel_signature(&a, &times_a).unwrap();
    let pb = heat_kernel_signature(&b, &times_b).unwrap();
    assert!((pa[(0, 0)] - s * s * pb[(0, 0)]).abs() < 1e-7 * pa[(0, 0)]);
}
