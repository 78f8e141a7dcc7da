//! Mesh pathologies: what the pipeline does with several components,
//! boundaries and holes, non-manifold edges, duplicated vertices, degenerate
//! and sliver faces, mixed face orientation, too few vertices, very different
//! sizes and scales, and a mesh of a million faces. `docs/robustness.md` lists every case with its test.

use shape_corr::{MatchConfig, MatchError, Matcher, PreparedShape, SparseMatch};
use shape_features::vec3::{cross, dot, norm, sub};
use shape_features::{
    ARTICULATED_JOINTS, DEGENERATE_AREA_RATIO, EdgeGeodesics, MAX_COTANGENT, SolverError, TriMesh,
    articulated_figure, clean_mesh, cylinder, grid, icosphere, merge_duplicate_vertices,
    mesh_report, torus,
};

const REST: [f64; ARTICULATED_JOINTS] = [0.0; ARTICULATED_JOINTS];
const POSE: [f64; ARTICULATED_JOINTS] = [0.8, -0.7, 0.6, 0.7, -0.5];

/// A configuration small enough for meshes of a few hundred vertices.
fn small_config() -> MatchConfig {
    MatchConfig {
        feature_points: 12,
        eigenpairs: 20,
        prior_samples: 1_000,
        esf_samples: 1_000,
        nearest_triangles: 100,
        ..MatchConfig::default()
    }
}

/// `a` followed by `b`, with `b`'s vertex ids shifted by `a.n_vertices()`.
fn disjoint_union(a: &TriMesh, b: &TriMesh) -> TriMesh {
    let n = a.n_vertices();
    let mut vertices = a.vertices().to_vec();
    vertices.extend_from_slice(b.vertices());
    let mut faces = a.faces().to_vec();
    faces.extend(b.faces().iter().map(|f| f.map(|v| v + n)));
    TriMesh::new(vertices, faces).unwrap()
}

fn rotated(mesh: &TriMesh, angle: f64) -> TriMesh {
    let (c, s) = (angle.cos(), angle.sin());
    mesh.map_vertices(|p| [c * p[0] + s * p[2], p[1], -s * p[0] + c * p[2]])
        .unwrap()
}

/// Everything per-vertex and per-feature of a prepared shape is finite and
/// in range.
fn assert_prepared_is_sane(shape: &PreparedShape, input: &TriMesh) {
    let n = shape.mesh.n_vertices();
    assert!(shape.spectrum.eigenvalues.iter().all(|l| l.is_finite()));
    assert!(shape.spectrum.eigenvalues[0].abs() < 1e-6);
    assert!(shape.hks.len() == n && shape.hks.iter().all(|h| h.is_finite() && *h >= 0.0));
    assert!(shape.feature_points.iter().all(|&v| v < n));
    let mut distinct = shape.feature_points.clone();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(
        distinct.len(),
        shape.feature_points.len(),
        "repeated feature points"
    );
    assert!(
        shape
            .feature_distances
            .iter()
            .all(|d| d.is_finite() && *d >= 0.0)
    );
    assert!(
        shape
            .feature_descriptors
            .iter()
            .flatten()
            .all(|x| x.is_finite())
    );
    assert_eq!(shape.input_vertex_count, input.n_vertices());
    for (v, &input_id) in shape.input_vertices.iter().enumerate() {
        assert_eq!(shape.mesh.vertices()[v], input.vertices()[input_id]);
    }
}

/// The correspondences are one-to-one, in input ids, with confidences in (0, 1].
fn assert_sparse_is_valid(result: &SparseMatch, source: &TriMesh, target: &TriMesh) {
    assert!(!result.correspondences.is_empty());
    let (mut sources, mut targets) = (Vec::new(), Vec::new());
    for c in &result.correspondences {
        assert!(c.source < source.n_vertices() && c.target < target.n_vertices());
        assert!(
            c.confidence > 0.0 && c.confidence <= 1.0,
            "{}",
            c.confidence
        );
        sources.push(c.source);
        targets.push(c.target);
    }
    sources.sort_unstable();
    sources.dedup();
    assert_eq!(sources.len(), result.correspondences.len());
    assert!(result.score.is_finite());
}

/// Prepares, matches and maps `source` onto `target`, checking every output.
fn match_and_check(source: &TriMesh, target: &TriMesh, config: MatchConfig) -> SparseMatch {
    let matcher = Matcher::new(config).unwrap();
    let s = matcher.prepare_source(source).unwrap();
    let t = matcher.prepare_target(target).unwrap();
    assert_prepared_is_sane(&s, source);
    assert_prepared_is_sane(&t, target);
    let sparse = matcher.match_prepared(&s, &t).unwrap();
    assert_sparse_is_valid(&sparse, source, target);
    let dense = matcher.dense_map(&s, &t, &sparse).unwrap();
    assert_eq!(dense.p2p_12.len(), source.n_vertices());
    assert!(dense.p2p_12.iter().all(|&w| w < target.n_vertices()));
    assert!(dense.orientation_score.is_finite());
    sparse
}

/// Normalised geodesic error on `target` of each predicted vertex against
/// its true vertex.
fn errors(target: &TriMesh, pairs: &[(usize, usize)]) -> Vec<f64> {
    let geodesics = EdgeGeodesics::new(target);
    let truths: Vec<usize> = pairs.iter().map(|p| p.1).collect();
    let fields = geodesics.distances_from_each(&truths).unwrap();
    let sqrt_area = target.area().sqrt();
    pairs
        .iter()
        .zip(&fields)
        .map(|(&(predicted, _), field)| field[predicted] / sqrt_area)
        .collect()
}

fn fraction_within(errors: &[f64], threshold: f64) -> f64 {
    errors.iter().filter(|&&e| e <= threshold).count() as f64 / errors.len() as f64
}

fn squared_distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    (0..3).map(|k| (a[k] - b[k]).powi(2)).sum()
}

/// Brute-force nearest vertex of `mesh` to `p` among `candidates`.
fn nearest(mesh: &TriMesh, candidates: impl Iterator<Item = usize>, p: [f64; 3]) -> usize {
    candidates
        .min_by(|&a, &b| {
            squared_distance(mesh.vertices()[a], p)
                .total_cmp(&squared_distance(mesh.vertices()[b], p))
        })
        .unwrap()
}

#[test]
fn several_components_match_the_largest_and_map_the_rest_to_nearest_vertices() {
    // Source: a small sphere (input ids 0..42) beside the figure; target:
    // the bent figure, then two small spheres (ids after the figure's).
    let figure = articulated_figure(3, REST);
    let n = figure.n_vertices();
    let junk = icosphere(1)
        .map_vertices(|p| [0.3 * p[0] + 6.0, 0.3 * p[1], 0.3 * p[2]])
        .unwrap();
    let m = junk.n_vertices();
    let source = disjoint_union(&junk, &figure);
    let target = disjoint_union(
        &disjoint_union(&articulated_figure(3, POSE), &junk),
        &rotated(&junk, 1.0),
    );
    assert_eq!(mesh_report(&source).components, 2);
    assert_eq!(mesh_report(&target).components, 3);
    let config = MatchConfig {
        feature_points: 15,
        eigenpairs: 30,
        ..small_config()
    };
    let matcher = Matcher::new(config.clone()).unwrap();
    let s = matcher.prepare_source(&source).unwrap();
    let t = matcher.prepare_target(&target).unwrap();
    assert_eq!(s.input_vertices, (m..m + n).collect::<Vec<_>>());
    assert_eq!(t.input_vertices, (0..n).collect::<Vec<_>>());
    // Every vertex outside the largest component is paired with its
    // nearest vertex inside (brute force).
    assert_eq!(s.outside_vertices.len(), m);
    for &(outside, inside) in &s.outside_vertices {
        assert!(outside < m);
        assert_eq!(inside, nearest(&s.mesh, 0..n, source.vertices()[outside]));
    }
    assert_eq!(t.outside_vertices.len(), 2 * m);

    let sparse = match_and_check(&source, &target, config);
    // Correspondences lie on the figures, in input ids.
    assert!(
        sparse
            .correspondences
            .iter()
            .all(|c| c.source >= m && c.target < n)
    );
    let pairs: Vec<(usize, usize)> = sparse
        .correspondences
        .iter()
        .map(|c| (c.target, c.source - m))
        .collect();
    let errors = errors(&articulated_figure(3, POSE), &pairs);
    let within = fraction_within(&errors, 0.1);
    println!("several components: {within:.2} of the sparse matches within 0.1");
    assert!(
        within >= 0.8,
        "{within} of the sparse matches within 0.1: {errors:?}"
    );

    // Dense map: the small source sphere takes the image of its nearest
    // figure vertex.
    let dense = matcher.dense_map(&s, &t, &sparse).unwrap();
    for &(outside, inside) in &s.outside_vertices {
        assert_eq!(
            dense.p2p_12[outside],
            dense.p2p_12[s.input_vertices[inside]]
        );
    }
    assert!(dense.p2p_12[m..].iter().all(|&w| w < n));
}

/// An icosphere with the faces whose centroid has `z > 0.8` removed: a
/// sphere with a round hole.
fn holed_sphere() -> TriMesh {
    let sphere = icosphere(3);
    let faces: Vec<[usize; 3]> = sphere
        .faces()
        .iter()
        .copied()
        .filter(|f| f.iter().map(|&v| sphere.vertices()[v][2]).sum::<f64>() / 3.0 <= 0.8)
        .collect();
    let mut used = vec![usize::MAX; sphere.n_vertices()];
    let mut vertices = Vec::new();
    for f in &faces {
        for &v in f {
            if used[v] == usize::MAX {
                used[v] = vertices.len();
                vertices.push(sphere.vertices()[v]);
            }
        }
    }
    let faces = faces.iter().map(|f| f.map(|v| used[v])).collect();
    TriMesh::new(vertices, faces).unwrap()
}

#[test]
fn boundaries_and_holes_give_finite_features_and_valid_matches() {
    for (mesh, loops) in [
        (grid(24, 16, 3.0, 2.0), 1),
        (cylinder(1.0, 3.0, 32, 12), 2),
        (holed_sphere(), 1),
    ] {
        assert_eq!(mesh_report(&mesh).boundary_loops, loops);
        match_and_check(&mesh, &rotated(&mesh, 0.7), small_config());
    }
}

#[test]
fn non_manifold_fin_gives_finite_features_and_valid_matches() {
    // Along eight edges of the sphere, a third triangle sticks out: edges
    // shared by three faces.
    let sphere = icosphere(3);
    let mut vertices = sphere.vertices().to_vec();
    let mut faces = sphere.faces().to_vec();
    for f in (0..sphere.n_faces()).step_by(sphere.n_faces() / 8).take(8) {
        let [a, b, _] = sphere.faces()[f];
        let (pa, pb) = (sphere.vertices()[a], sphere.vertices()[b]);
        let tip = [0, 1, 2].map(|k| 0.7 * (pa[k] + pb[k]));
        faces.push([a, b, vertices.len()]);
        vertices.push(tip);
    }
    let fin = TriMesh::new(vertices, faces).unwrap();
    assert_eq!(mesh_report(&fin).non_manifold_edges, 8);
    match_and_check(&fin, &rotated(&fin, 0.4), small_config());
}

#[test]
fn non_manifold_vertex_joining_two_spheres_is_one_component() {
    // A small sphere whose top vertex is the bottom vertex of a big one: a
    // bow tie, one component, matched as a whole.
    let big = icosphere(3);
    let bottom = (0..big.n_vertices())
        .min_by(|&a, &b| big.vertices()[a][2].total_cmp(&big.vertices()[b][2]))
        .unwrap();
    let small = icosphere(2);
    let top = (0..small.n_vertices())
        .max_by(|&a, &b| small.vertices()[a][2].total_cmp(&small.vertices()[b][2]))
        .unwrap();
    let (pb, pt) = (big.vertices()[bottom], small.vertices()[top]);
    let n = big.n_vertices();
    let mut vertices = big.vertices().to_vec();
    let mut new_id = vec![usize::MAX; small.n_vertices()];
    for (v, p) in small.vertices().iter().enumerate() {
        if v == top {
            new_id[v] = bottom;
        } else {
            new_id[v] = vertices.len();
            vertices.push([0, 1, 2].map(|k| 0.5 * (p[k] - pt[k]) + pb[k]));
        }
    }
    let mut faces = big.faces().to_vec();
    faces.extend(small.faces().iter().map(|f| f.map(|v| new_id[v])));
    let bow_tie = TriMesh::new(vertices, faces).unwrap();
    let report = mesh_report(&bow_tie);
    assert_eq!((report.non_manifold_vertices, report.components), (1, 1));
    let sparse = match_and_check(&bow_tie, &rotated(&bow_tie, 0.4), small_config());
    // Both lobes carry feature points.
    assert!(sparse.source_features.iter().any(|&v| v >= n));
    assert!(sparse.source_features.iter().any(|&v| v < n));
}

#[test]
fn duplicated_vertices() {
    // Unreferenced copies of existing vertices are components of their own:
    // each maps to its coincident twin.
    let sphere = icosphere(3);
    let n = sphere.n_vertices();
    let mut vertices = sphere.vertices().to_vec();
    let copies: Vec<usize> = (0..n).step_by(37).collect();
    vertices.extend(copies.iter().map(|&v| sphere.vertices()[v]));
    let with_copies = TriMesh::new(vertices, sphere.faces().to_vec()).unwrap();
    assert_eq!(
        mesh_report(&with_copies).duplicate_position_vertices,
        copies.len()
    );
    let matcher = Matcher::new(small_config()).unwrap();
    let s = matcher.prepare_source(&with_copies).unwrap();
    assert_prepared_is_sane(&s, &with_copies);
    let twins: Vec<(usize, usize)> = copies
        .iter()
        .enumerate()
        .map(|(i, &v)| (n + i, v))
        .collect();
    assert_eq!(s.outside_vertices, twins);
    match_and_check(&with_copies, &rotated(&sphere, 0.3), small_config());

    // A triangle soup (every face with its own three vertices) has no
    // component large enough: a typed error, fixed by merging first.
    let soup_vertices: Vec<[f64; 3]> = sphere
        .faces()
        .iter()
        .flat_map(|f| f.map(|v| sphere.vertices()[v]))
        .collect();
    let soup_faces = (0..sphere.n_faces())
        .map(|f| [3 * f, 3 * f + 1, 3 * f + 2])
        .collect();
    let soup = TriMesh::new(soup_vertices, soup_faces).unwrap();
    assert!(matches!(
        matcher.prepare_source(&soup),
        Err(MatchError::TooFewVertices {
            shape: "source",
            vertices: 3,
            ..
        })
    ));
    let merged = merge_duplicate_vertices(&soup).unwrap();
    assert_eq!(merged.mesh.n_vertices(), n);
    match_and_check(&merged.mesh, &rotated(&sphere, 0.3), small_config());
}

/// An icosphere(3) where 16 faces `(a, b, c)` are split at a new vertex `m`
/// placed exactly on `a` into `(a, m, c)` (zero area) and `(m, b, c)`, plus
/// the face `(a, b, m)` (zero area). With `orphan`, one more vertex used only
/// by a zero-area face.
fn sphere_with_zero_area_faces(orphan: bool) -> TriMesh {
    let sphere = icosphere(3);
    let mut vertices = sphere.vertices().to_vec();
    let mut faces = sphere.faces().to_vec();
    let n_faces = sphere.n_faces();
    for f in (0..n_faces).step_by(n_faces / 16).take(16) {
        let [a, b, c] = faces[f];
        let m = vertices.len();
        vertices.push(vertices[a]);
        faces[f] = [a, m, c];
        faces.push([m, b, c]);
        faces.push([a, b, m]);
    }
    if orphan {
        let [a, b, _] = faces[1];
        faces.push([a, b, vertices.len()]);
        vertices.push(vertices[a]);
    }
    TriMesh::new(vertices, faces).unwrap()
}

#[test]
fn zero_area_faces_produce_no_nan() {
    let dirty = sphere_with_zero_area_faces(false);
    let report = mesh_report(&dirty);
    assert_eq!(report.zero_area_faces, 32, "{report:?}");
    assert_eq!(report.duplicate_position_vertices, 16, "{report:?}");
    match_and_check(&dirty, &rotated(&icosphere(3), 0.5), small_config());
}

#[test]
fn a_vertex_on_zero_area_faces_only_is_a_typed_error_and_clean_mesh_fixes_it() {
    let dirty = sphere_with_zero_area_faces(true);
    let orphan = dirty.n_vertices() - 1;
    let matcher = Matcher::new(small_config()).unwrap();
    let error = matcher.prepare_source(&dirty).unwrap_err();
    assert!(
        matches!(
            error,
            MatchError::Solver(SolverError::NonPositiveMass { vertex, mass }) if vertex == orphan && mass == 0.0
        ),
        "{error}"
    );
    // clean_mesh drops the zero-area faces and the orphan; kept_vertices
    // carries the results back to the input ids.
    let clean = clean_mesh(&dirty).unwrap();
    assert_eq!(clean.kept_vertices.len(), dirty.n_vertices() - 1);
    assert!(!clean.kept_vertices.contains(&orphan));
    let sparse = match_and_check(&clean.mesh, &rotated(&icosphere(3), 0.5), small_config());
    assert!(
        sparse
            .correspondences
            .iter()
            .all(|c| clean.kept_vertices[c.source] < orphan)
    );
}

/// `icosphere(3)` with a sliver at each of six far-apart vertices: the
/// vertex moved to a millionth of its distance from the midpoint of the
/// opposite edge of one of its faces, which makes that face's angles about
/// 0, 0 and 180 degrees while its area stays far above the degenerate-face
/// threshold. Returns the mesh and, per sliver, the face and its vertex.
fn sphere_with_slivers() -> (TriMesh, Vec<(usize, usize)>) {
    let sphere = icosphere(3);
    let mut vertices = sphere.vertices().to_vec();
    let mut slivers = Vec::new();
    // Vertices 0-11 are the icosahedron's corners, 8 edges apart.
    for v in (0..12).step_by(2) {
        let f = sphere
            .faces()
            .iter()
            .position(|face| face.contains(&v))
            .unwrap();
        let others: Vec<usize> = sphere.faces()[f]
            .iter()
            .copied()
            .filter(|&u| u != v)
            .collect();
        let (p, q) = (vertices[others[0]], vertices[others[1]]);
        let mid = [0, 1, 2].map(|k| 0.5 * (p[k] + q[k]));
        vertices[v] = [0, 1, 2].map(|k| mid[k] + 1e-6 * (vertices[v][k] - mid[k]));
        slivers.push((f, v));
    }
    let mesh = TriMesh::new(vertices, sphere.faces().to_vec()).unwrap();
    (mesh, slivers)
}

#[test]
fn slivers_keep_the_factorisation_working_and_match() {
    let (slivered, slivers) = sphere_with_slivers();
    let mean_area = slivered.area() / slivered.n_faces() as f64;
    let p = slivered.vertices();
    for &(f, v) in &slivers {
        // Not skipped as degenerate, and the cotangent of the angle at `v`
        // is beyond the cap, so the Laplacian scales the face's three down.
        assert!(slivered.face_area(f) > 1e3 * DEGENERATE_AREA_RATIO * mean_area);
        let others: Vec<[f64; 3]> = slivered.faces()[f]
            .iter()
            .filter(|&&u| u != v)
            .map(|&u| sub(p[u], p[v]))
            .collect();
        let cotangent = dot(others[0], others[1]) / norm(cross(others[0], others[1]));
        assert!(cotangent < -MAX_COTANGENT, "cot {cotangent}");
    }
    match_and_check(&slivered, &rotated(&icosphere(3), 0.5), small_config());
}

/// Inward or mixed face orientation is undone before anything is computed:
/// an inside-out source and a target with every third face reversed give
/// exactly the matches, map and orientation score of the well-oriented
/// meshes (the orientation score would otherwise be meaningless).
#[test]
fn mixed_or_inward_face_orientation_gives_the_same_result() {
    let source = articulated_figure(3, REST);
    let target = articulated_figure(3, POSE);
    let matcher = Matcher::new(small_config()).unwrap();
    let run = |source: &TriMesh, target: &TriMesh| {
        let s = matcher.prepare_source(source).unwrap();
        let t = matcher.prepare_target(target).unwrap();
        let sparse = matcher.match_prepared(&s, &t).unwrap();
        let dense = matcher.dense_map(&s, &t, &sparse).unwrap();
        let matches: Vec<(usize, usize)> = sparse
            .correspondences
            .iter()
            .map(|c| (c.source, c.target))
            .collect();
        (
            (s.reoriented_faces, t.reoriented_faces),
            matches,
            dense.p2p_12,
            dense.orientation_score,
        )
    };
    let reference = run(&source, &target);
    assert_eq!(reference.0, (0, 0));
    assert!(reference.3 > 0.5, "orientation score {}", reference.3);
    let all: Vec<usize> = (0..source.n_faces()).collect();
    let every_third: Vec<usize> = (0..target.n_faces()).step_by(3).collect();
    let messy = run(
        &source.with_faces_reversed(&all),
        &target.with_faces_reversed(&every_third),
    );
    assert_eq!(messy.0, (all.len(), every_third.len()));
    assert_eq!(messy.1, reference.1);
    assert_eq!(messy.2, reference.2);
    assert_eq!(messy.3, reference.3);
}

#[test]
fn fewer_vertices_than_feature_points_is_a_typed_error() {
    // icosphere(1) has 42 vertices: too few for 50 feature points, and for
    // the default 100 eigenpairs.
    let small = icosphere(1);
    let config = MatchConfig {
        feature_points: 50,
        eigenpairs: 10,
        ..small_config()
    };
    let matcher = Matcher::new(config).unwrap();
    assert!(matches!(
        matcher.prepare_source(&small),
        Err(MatchError::TooFewVertices {
            shape: "source",
            vertices: 42,
            ..
        })
    ));
    let error = Matcher::new(MatchConfig::default())
        .unwrap()
        .match_meshes(&icosphere(3), &small)
        .unwrap_err();
    assert!(
        matches!(error, MatchError::TooFewVertices { shape: "target", vertices: 42, needed } if needed > 42),
        "{error}"
    );
    assert!(error.to_string().contains("42 vertices"), "{error}");
}

#[test]
fn very_different_sizes_and_scales_still_match_mostly_right() {
    // 2,562 vertices against 10,242 vertices scaled by 100, bent. The true
    // image of source vertex v: the nearest vertex of the finer figure in the
    // same (rest) pose; poses of one subdivision share vertex ids.
    let source = articulated_figure(4, REST);
    let fine_rest = articulated_figure(5, REST);
    let target = articulated_figure(5, POSE)
        .map_vertices(|p| p.map(|x| 100.0 * x))
        .unwrap();
    let tree_truth =
        |v: usize| nearest(&fine_rest, 0..fine_rest.n_vertices(), source.vertices()[v]);
    let config = MatchConfig {
        eigenpairs: 40,
        prior_samples: 5_000,
        esf_samples: 5_000,
        ..MatchConfig::default()
    };
    let matcher = Matcher::new(config).unwrap();
    let sparse = matcher.match_meshes(&source, &target).unwrap();
    assert_sparse_is_valid(&sparse, &source, &target);
    let pairs: Vec<(usize, usize)> = sparse
        .correspondences
        .iter()
        .map(|c| (c.target, tree_truth(c.source)))
        .collect();
    let errors = errors(&target, &pairs);
    let (within_005, within_01) = (
        fraction_within(&errors, 0.05),
        fraction_within(&errors, 0.1),
    );
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    eprintln!(
        "different size and scale: {within_005:.2} within 0.05, {within_01:.2} within 0.1, mean {mean:.3}"
    );
    // Measured (seed 0): 90% within 0.05, all within 0.1, mean 0.012.
    assert!(
        within_01 >= 0.8 && mean < 0.05,
        "{within_01}, {mean}: {errors:?}"
    );
}

/// Peak resident set size of this process in bytes (`VmHWM`).
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// The goal is 1.5 GiB for a million faces: the peak was 1.49 GiB on
/// 2026-12-13 (docs/robustness.md says where the memory goes).
#[test]
#[ignore = "slow: ~90 s in release, run with --release -- --ignored --nocapture"]
fn a_million_faces_prepare() {
    // A torus of 1000 x 500 quads: 500,000 vertices, 1,000,000 faces.
    let mesh = torus(2.0, 0.6, 1000, 500);
    assert_eq!((mesh.n_vertices(), mesh.n_faces()), (500_000, 1_000_000));
    let clock = std::time::Instant::now();
    let shape = Matcher::new(MatchConfig::default())
        .unwrap()
        .prepare_source(&mesh)
        .unwrap();
    let seconds = clock.elapsed().as_secs_f64();
    assert_prepared_is_sane(&shape, &mesh);
    assert_eq!(shape.spectrum.len(), 100);
    assert_eq!(shape.feature_points.len(), 30);
    let peak = peak_rss_bytes().expect("/proc/self/status has VmHWM");
    println!(
        "1M faces: prepared in {seconds:.1} s ({:?}), peak RSS {:.2} GiB",
        shape.timings,
        peak as f64 / f64::from(1u32 << 30)
    );
    assert!(
        peak <= 3 << 29,
        "peak RSS {peak} bytes is above the 1.5 GiB goal"
    );
}
