//! Behaviour of the geodesic distances (edge-graph Dijkstra, heat method) and
//! of geodesic farthest point sampling, on generated shapes with known
//! geometry.

use std::f64::consts::PI;

use proptest::prelude::*;
use shape_features::{
    EdgeGeodesics, HeatBoundary, HeatGeodesics, HeatParams, SolverError, TriMesh, cylinder,
    dijkstra_distances, farthest_point_samples, farthest_point_sampling, grid, heat_distances,
    icosphere, torus,
};

fn length(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// All-pairs shortest paths by Floyd-Warshall on the edge graph (O(V^3)).
fn floyd_warshall(mesh: &TriMesh) -> Vec<Vec<f64>> {
    let n = mesh.n_vertices();
    let mut d = vec![vec![f64::INFINITY; n]; n];
    for (v, row) in d.iter_mut().enumerate() {
        row[v] = 0.0;
    }
    for f in mesh.faces() {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            let w = length(mesh.vertices()[a], mesh.vertices()[b]);
            d[a][b] = d[a][b].min(w);
            d[b][a] = d[b][a].min(w);
        }
    }
    for k in 0..n {
        for i in 0..n {
            for j in 0..n {
                let via = d[i][k] + d[k][j];
                if via < d[i][j] {
                    d[i][j] = via;
                }
            }
        }
    }
    d
}

/// Path sums in a different order differ by rounding only.
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(1.0)
}

fn small_meshes() -> Vec<TriMesh> {
    vec![
        icosphere(1),
        grid(5, 3, 2.0, 1.0),
        torus(2.0, 0.7, 9, 6),
        cylinder(1.0, 3.0, 7, 4),
    ]
}

#[test]
fn dijkstra_matches_floyd_warshall() {
    for mesh in small_meshes() {
        let exact = floyd_warshall(&mesh);
        let geodesics = EdgeGeodesics::new(&mesh);
        let n = mesh.n_vertices();
        let all: Vec<usize> = (0..n).collect();
        let fields = geodesics.distances_from_each(&all).unwrap();
        let pairwise = geodesics.pairwise(&all).unwrap();
        for i in 0..n {
            let single = geodesics.distances(&[i]).unwrap();
            for j in 0..n {
                assert!(close(single[j], exact[i][j]), "{i}->{j}");
                assert!(close(fields[i][j], exact[i][j]));
                assert!(close(pairwise[i * n + j], exact[i][j]));
            }
        }
    }
}

#[test]
fn one_shot_and_multi_source_agree_with_single_sources() {
    let mesh = torus(2.0, 0.5, 30, 12);
    let geodesics = EdgeGeodesics::new(&mesh);
    let sources = [3, 77, 200, 201, 359];
    let fields = geodesics.distances_from_each(&sources).unwrap();
    let multi = dijkstra_distances(&mesh, &sources).unwrap();
    for v in 0..mesh.n_vertices() {
        let min = fields.iter().map(|f| f[v]).fold(f64::INFINITY, f64::min);
        assert_eq!(multi[v], min);
    }
    assert!(multi.iter().all(|d| d.is_finite()));
}

#[test]
fn nearest_sources_are_the_brute_force_voronoi_cells() {
    let mesh = torus(2.0, 0.5, 30, 12);
    let geodesics = EdgeGeodesics::new(&mesh);
    // 77 twice: the first occurrence owns its cell.
    let sources = [3, 77, 200, 77, 359];
    let fields = geodesics.distances_from_each(&sources).unwrap();
    let (distance, nearest) = geodesics.nearest_sources(&sources).unwrap();
    for v in 0..mesh.n_vertices() {
        let min = fields.iter().map(|f| f[v]).fold(f64::INFINITY, f64::min);
        assert_eq!(distance[v], min, "vertex {v}");
        let owner = nearest[v].expect("the torus is connected");
        assert_ne!(owner, 3, "the duplicate of 77 owns nothing");
        assert!(fields[owner][v] <= min * (1.0 + 1e-12), "vertex {v}");
    }
    for (index, &s) in sources.iter().enumerate().filter(|&(i, _)| i != 3) {
        assert_eq!(nearest[s], Some(index));
    }
}

#[test]
fn nearest_sources_leave_unreachable_vertices_without_a_source() {
    // Two disjoint triangles; the only source is in the first.
    let mesh = TriMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [5.0, 0.0, 0.0],
            [6.0, 0.0, 0.0],
            [5.0, 1.0, 0.0],
        ],
        vec![[0, 1, 2], [3, 4, 5]],
    )
    .unwrap();
    let (distance, nearest) = EdgeGeodesics::new(&mesh).nearest_sources(&[1]).unwrap();
    assert_eq!(&nearest[..3], &[Some(0); 3]);
    assert_eq!(&nearest[3..], &[None; 3]);
    assert!(distance[3..].iter().all(|d| d.is_infinite()));
    assert!(matches!(
        EdgeGeodesics::new(&mesh).nearest_sources(&[6]),
        Err(SolverError::VertexOutOfBounds {
            vertex: 6,
            vertex_count: 6
        })
    ));
}

#[test]
fn bounded_search_returns_exactly_the_ball() {
    let mesh = icosphere(3);
    let geodesics = EdgeGeodesics::new(&mesh);
    let full = geodesics.distances(&[10]).unwrap();
    let radius = 0.4;
    let ball = geodesics.within(10, radius).unwrap();
    let mut found: Vec<usize> = ball.iter().map(|&(v, _)| v).collect();
    found.sort_unstable();
    let expected: Vec<usize> = (0..full.len()).filter(|&v| full[v] <= radius).collect();
    assert_eq!(found, expected);
    assert!(ball.iter().all(|&(v, d)| d == full[v]));
    assert!(ball.windows(2).all(|w| w[0].1 <= w[1].1));
}

#[test]
fn invalid_sources_are_typed_errors() {
    let mesh = icosphere(1);
    let geodesics = EdgeGeodesics::new(&mesh);
    let bad = mesh.n_vertices();
    for result in [
        geodesics.distances(&[0, bad]).map(|_| ()),
        geodesics.distances_from_each(&[bad]).map(|_| ()),
        geodesics.pairwise(&[bad, 0]).map(|_| ()),
        farthest_point_sampling(&geodesics, 3, &[bad]).map(|_| ()),
    ] {
        assert!(matches!(
            result,
            Err(SolverError::VertexOutOfBounds { vertex, vertex_count }) if vertex == bad && vertex_count == bad
        ));
    }
    let heat = HeatGeodesics::new(&mesh, &HeatParams::default()).unwrap();
    assert!(matches!(
        heat.distances(&[bad]),
        Err(SolverError::VertexOutOfBounds { .. })
    ));
    assert!(matches!(
        heat.distances(&[]),
        Err(SolverError::InvalidArgument(_))
    ));
    let bad_params = HeatParams {
        time_factor: 0.0,
        ..HeatParams::default()
    };
    assert!(HeatGeodesics::new(&mesh, &bad_params).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn pairwise_is_a_metric(a in 0usize..642, b in 0usize..642, c in 0usize..642) {
        let mesh = icosphere(3);
        let geodesics = EdgeGeodesics::new(&mesh);
        let d = geodesics.pairwise(&[a, b, c]).unwrap();
        let slack = 1e-12;
        for i in 0..3 {
            prop_assert_eq!(d[i * 3 + i], 0.0);
            for j in 0..3 {
                prop_assert_eq!(d[i * 3 + j], d[j * 3 + i]);
                for k in 0..3 {
                    prop_assert!(d[i * 3 + k] <= d[i * 3 + j] + d[j * 3 + k] + slack);
                }
            }
        }
    }

    #[test]
    fn multi_source_is_min_over_sources(a in 0usize..642, b in 0usize..642, c in 0usize..642) {
        let mesh = icosphere(3);
        let geodesics = EdgeGeodesics::new(&mesh);
        let multi = geodesics.distances(&[a, b, c]).unwrap();
        let each = geodesics.distances_from_each(&[a, b, c]).unwrap();
        for v in 0..mesh.n_vertices() {
            prop_assert_eq!(multi[v], each[0][v].min(each[1][v]).min(each[2][v]));
        }
    }
}

/// Great-circle distance between two points of the unit sphere.
fn great_circle(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
        .clamp(-1.0, 1.0)
        .acos()
}

/// Relative errors of `fields` (one per source) against `exact` over all
/// vertices except the sources themselves: (mean, max, max over vertices at
/// least `far` from their source).
fn relative_errors(
    fields: &[Vec<f64>],
    sources: &[usize],
    far: f64,
    exact: impl Fn(usize, usize) -> f64,
) -> (f64, f64, f64) {
    let (mut sum, mut max, mut max_far, mut count) = (0.0, 0.0f64, 0.0f64, 0usize);
    for (field, &s) in fields.iter().zip(sources) {
        for (v, &d) in field.iter().enumerate() {
            let g = exact(s, v);
            if v == s || g == 0.0 {
                continue;
            }
            let e = (d - g).abs() / g;
            sum += e;
            max = max.max(e);
            if g >= far {
                max_far = max_far.max(e);
            }
            count += 1;
        }
    }
    (sum / count as f64, max, max_far)
}

fn sphere_errors(subdivisions: usize) -> [(f64, f64, f64); 2] {
    let sphere = icosphere(subdivisions);
    let n = sphere.n_vertices();
    let sources = [0, n / 3, 2 * n / 3, n - 1];
    let p = sphere.vertices();
    let exact = |s: usize, v: usize| great_circle(p[s], p[v]);
    let graph = EdgeGeodesics::new(&sphere);
    let far = 5.0 * graph.mean_edge_length();
    let edge = graph.distances_from_each(&sources).unwrap();
    let heat = HeatGeodesics::new(&sphere, &HeatParams::default())
        .unwrap()
        .distances_from_each(&sources)
        .unwrap();
    [
        relative_errors(&edge, &sources, far, exact),
        relative_errors(&heat, &sources, far, exact),
    ]
}

fn percent(x: f64) -> String {
    format!("{:.2}%", 100.0 * x)
}

/// Prints the accuracy table of `docs/geodesics.md`:
/// `cargo test -p shape-features --test geodesic -- --nocapture sphere_accuracy`.
///
/// Relative errors over all (source, vertex) pairs for four sources; "far"
/// is the maximum over vertices at least five mean edge lengths from the
/// source.
#[test]
fn sphere_accuracy() {
    println!(
        "| mesh | vertices | Dijkstra mean | Dijkstra max | Dijkstra max far | heat mean | heat max | heat max far |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for s in [3, 4, 5] {
        let [(dm, dx, df), (hm, hx, hf)] = sphere_errors(s);
        println!(
            "| icosphere({s}) | {} | {} | {} | {} | {} | {} | {} |",
            10 * 4usize.pow(s as u32) + 2,
            percent(dm),
            percent(dx),
            percent(df),
            percent(hm),
            percent(hx),
            percent(hf)
        );
        // The heat method converges: under 3% mean error from icosphere(4) on.
        if s >= 4 {
            assert!(hm < 0.03, "heat mean relative error {hm} on icosphere({s})");
        }
        // Edge paths in a regular triangular lattice are at most 2/sqrt(3)
        // times longer than straight lines (worst direction); the icosphere
        // is nearly regular, so the mean error stays below that stretch
        // (single pairs near the icosahedron's seams exceed it, and the
        // maximum does not shrink under refinement: see the printed table).
        assert!(dm < 2.0 / 3f64.sqrt() - 1.0, "Dijkstra mean error {dm}");
    }
    let grid_n = 40;
    let plane = grid(grid_n, grid_n, 1.0, 1.0);
    let p = plane.vertices();
    // A corner and the centre.
    let sources = [0, grid_n / 2 * (grid_n + 2)];
    let exact = |s: usize, v: usize| length(p[s], p[v]);
    let graph = EdgeGeodesics::new(&plane);
    let far = 5.0 * graph.mean_edge_length();
    let edge = graph.distances_from_each(&sources).unwrap();
    let (dm, dx, df) = relative_errors(&edge, &sources, far, exact);
    for boundary in [HeatBoundary::Neumann, HeatBoundary::Averaged] {
        let params = HeatParams {
            boundary,
            ..HeatParams::default()
        };
        let heat = HeatGeodesics::new(&plane, &params)
            .unwrap()
            .distances_from_each(&sources)
            .unwrap();
        let (hm, hx, hf) = relative_errors(&heat, &sources, far, exact);
        println!(
            "| grid({grid_n}, {grid_n}) vs Euclidean, heat {boundary:?} | {} | {} | {} | {} | {} | {} | {} |",
            plane.n_vertices(),
            percent(dm),
            percent(dx),
            percent(df),
            percent(hm),
            percent(hx),
            percent(hf)
        );
        assert!(hm < 0.05, "heat mean relative error {hm} on the grid");
    }
}

#[test]
fn averaged_boundary_condition_helps_on_a_plane() {
    // Crane et al.: the Neumann/Dirichlet average keeps isolines from bending
    // towards the boundary; on a square it beats Neumann alone for sources in
    // the interior.
    let plane = grid(30, 30, 1.0, 1.0);
    let p = plane.vertices();
    let error = |boundary, source: usize| {
        let params = HeatParams {
            boundary,
            ..HeatParams::default()
        };
        let d = HeatGeodesics::new(&plane, &params)
            .unwrap()
            .distances(&[source])
            .unwrap();
        (0..plane.n_vertices())
            .filter(|&v| v != source)
            .map(|v| (d[v] - length(p[v], p[source])).abs())
            .sum::<f64>()
    };
    // Measured summed absolute errors (Neumann / averaged): centre 6.94 /
    // 3.77, (20, 10) 6.38 / 4.67, (1, 15) 10.7 / 4.44, but (4, 15) 7.82 /
    // 9.18: the average is not better for every source near the boundary.
    for source in [15 * 31 + 15, 10 * 31 + 20, 15 * 31 + 1] {
        assert!(error(HeatBoundary::Averaged, source) < error(HeatBoundary::Neumann, source));
    }
    // Closed meshes have no boundary: both choices give the same field.
    let sphere = icosphere(2);
    let field = |boundary| {
        let params = HeatParams {
            boundary,
            ..HeatParams::default()
        };
        HeatGeodesics::new(&sphere, &params)
            .unwrap()
            .distances(&[0])
            .unwrap()
    };
    assert_eq!(field(HeatBoundary::Neumann), field(HeatBoundary::Averaged));
}

#[test]
fn dijkstra_is_bounded_by_chord_and_lattice_stretch_on_the_sphere() {
    let sphere = icosphere(3);
    let p = sphere.vertices();
    let d = dijkstra_distances(&sphere, &[5]).unwrap();
    let h = EdgeGeodesics::new(&sphere).mean_edge_length();
    for v in 0..sphere.n_vertices() {
        let g = great_circle(p[5], p[v]);
        // Every edge path is at least as long as the straight chord ...
        assert!(d[v] >= 2.0 * (g / 2.0).sin() - 1e-12);
        // ... and at most the worst-direction stretch of a triangular lattice
        // (2/sqrt(3)) plus a couple of edges for the irregular icosphere.
        assert!(d[v] <= 2.0 / 3f64.sqrt() * g + 2.0 * h, "vertex {v}");
    }
}

#[test]
fn dijkstra_on_a_grid_lies_between_euclidean_and_manhattan() {
    let plane = grid(12, 8, 3.0, 2.0);
    let p = plane.vertices();
    let d = dijkstra_distances(&plane, &[17]).unwrap();
    for v in 0..plane.n_vertices() {
        let (dx, dy) = ((p[v][0] - p[17][0]).abs(), (p[v][1] - p[17][1]).abs());
        assert!(d[v] >= dx.hypot(dy) - 1e-12);
        assert!(d[v] <= dx + dy + 1e-12);
    }
}

fn rotate(p: [f64; 3]) -> [f64; 3] {
    // Rotation by 0.7 rad about the unit axis (1, 2, 2) / 3 (Rodrigues).
    let k = [1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0];
    let (s, c) = 0.7f64.sin_cos();
    let kxp = [
        k[1] * p[2] - k[2] * p[1],
        k[2] * p[0] - k[0] * p[2],
        k[0] * p[1] - k[1] * p[0],
    ];
    let kp = k[0] * p[0] + k[1] * p[1] + k[2] * p[2];
    [0, 1, 2].map(|i| p[i] * c + kxp[i] * s + k[i] * kp * (1.0 - c))
}

#[test]
fn distances_scale_linearly_and_ignore_rotation() {
    let mesh = torus(2.0, 0.6, 40, 16);
    let scale = 2.5;
    let scaled = mesh.map_vertices(|p| p.map(|x| scale * x)).unwrap();
    let rotated = mesh.map_vertices(rotate).unwrap();
    let sources = [0, 333];

    let edge = dijkstra_distances(&mesh, &sources).unwrap();
    let edge_scaled = dijkstra_distances(&scaled, &sources).unwrap();
    let edge_rotated = dijkstra_distances(&rotated, &sources).unwrap();
    for v in 0..mesh.n_vertices() {
        assert!(close(edge_scaled[v], scale * edge[v]));
        assert!(close(edge_rotated[v], edge[v]));
    }

    // The heat method goes through two sparse solves; rounding is amplified
    // by their condition numbers, still far below the discretisation error.
    let heat = heat_distances(&mesh, &sources).unwrap();
    let heat_scaled = heat_distances(&scaled, &sources).unwrap();
    let heat_rotated = heat_distances(&rotated, &sources).unwrap();
    let diameter = heat.iter().copied().fold(0.0, f64::max);
    for v in 0..mesh.n_vertices() {
        assert!((heat_scaled[v] - scale * heat[v]).abs() < 1e-8 * scale * diameter);
        assert!((heat_rotated[v] - heat[v]).abs() < 1e-8 * diameter);
    }
}

#[test]
fn heat_method_handles_components_and_blocks() {
    // Two spheres far apart: each its own component.
    let a = icosphere(2);
    let n = a.n_vertices();
    let mut vertices = a.vertices().to_vec();
    vertices.extend(a.vertices().iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
    let mut faces = a.faces().to_vec();
    faces.extend(a.faces().iter().map(|f| f.map(|v| v + n)));
    let pair = TriMesh::new(vertices, faces).unwrap();
    let heat = HeatGeodesics::new(&pair, &HeatParams::default()).unwrap();
    let single = heat.distances(&[0]).unwrap();
    assert!(single[n..].iter().all(|d| d.is_infinite()));
    let on_a = heat.distances(&[0]).unwrap();
    let both = heat.distances(&[0, n + 7]).unwrap();
    // The components do not interact: each is shifted by its own source.
    for v in 0..n {
        assert!((both[v] - on_a[v]).abs() < 1e-9);
    }
    assert!(both[n + 7].abs() < 1e-12);
    // Blocks of right-hand sides give the same fields as single solves
    // (more than one block of 32).
    let sources: Vec<usize> = (0..40).map(|i| i * 7).collect();
    let fields = heat.distances_from_each(&sources).unwrap();
    for (field, &s) in fields.iter().zip(&sources) {
        let alone = heat.distances(&[s]).unwrap();
        for v in 0..pair.n_vertices() {
            assert!(
                (field[v] == alone[v]) || (field[v] - alone[v]).abs() < 1e-9,
                "source {s}, vertex {v}"
            );
        }
    }
}

#[test]
fn farthest_point_sampling_follows_its_definition() {
    let mesh = torus(2.0, 0.7, 24, 10);
    let geodesics = EdgeGeodesics::new(&mesh);
    let seeds = [5, 5, 100];
    let fps = farthest_point_samples(&geodesics, 30, &seeds).unwrap();
    assert_eq!(fps.samples.len(), 30);
    assert_eq!(&fps.samples[..2], &[5, 100]);
    let mut unique = fps.samples.clone();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(unique.len(), 30);
    // Brute force: each sample after the seeds is a farthest vertex from the
    // samples before it, and the radii are those distances.
    for k in 2..fps.samples.len() {
        let d = geodesics.distances(&fps.samples[..k]).unwrap();
        let max = d.iter().copied().fold(0.0, f64::max);
        let v = fps.samples[k];
        assert!(close(d[v], max), "sample {k}");
        assert!(close(fps.insertion_radii[k], d[v]));
    }
    assert!(fps.insertion_radii[2..].windows(2).all(|w| w[1] <= w[0]));
    let field = geodesics.distances(&fps.samples).unwrap();
    for v in 0..mesh.n_vertices() {
        assert!(close(fps.distances[v], field[v]));
    }
    assert_eq!(
        farthest_point_sampling(&geodesics, 30, &seeds).unwrap(),
        fps.samples
    );
}

#[test]
fn farthest_point_sampling_clamps_and_starts_deterministically() {
    let mesh = icosphere(1);
    let geodesics = EdgeGeodesics::new(&mesh);
    let n = mesh.n_vertices();
    let all = farthest_point_sampling(&geodesics, n + 10, &[]).unwrap();
    assert_eq!(all.len(), n);
    let mut sorted = all.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, (0..n).collect::<Vec<_>>());
    // Without seeds the first sample is the vertex farthest from vertex 0
    // (here its antipode, vertex 3).
    let from_zero = geodesics.distances(&[0]).unwrap();
    let far = from_zero.iter().copied().fold(0.0, f64::max);
    assert_eq!(from_zero[all[0]], far);
    assert_eq!(all[0], 3);
    assert!(
        farthest_point_sampling(&geodesics, 0, &[])
            .unwrap()
            .is_empty()
    );
    assert_eq!(
        farthest_point_sampling(&geodesics, 1, &[4, 9]).unwrap(),
        [4]
    );
}

#[test]
fn farthest_point_sampling_covers_every_component_first() {
    let a = icosphere(1);
    let n = a.n_vertices();
    let mut vertices = a.vertices().to_vec();
    vertices.extend(a.vertices().iter().map(|p| [p[0] + 5.0, p[1], p[2]]));
    let mut faces = a.faces().to_vec();
    faces.extend(a.faces().iter().map(|f| f.map(|v| v + n)));
    let pair = TriMesh::new(vertices, faces).unwrap();
    let fps = farthest_point_samples(&EdgeGeodesics::new(&pair), 3, &[0]).unwrap();
    assert!(
        fps.samples[1] >= n,
        "second sample must open the other sphere"
    );
    assert!(fps.insertion_radii[1].is_infinite());
    assert!(fps.distances.iter().all(|d| d.is_finite()));
}

#[test]
fn farthest_points_on_a_sphere_spread_evenly() {
    // Six samples on the sphere: the first two are antipodal (distance pi up
    // to the edge-path stretch) and the covering radius shrinks.
    let sphere = icosphere(3);
    let fps = farthest_point_samples(&EdgeGeodesics::new(&sphere), 6, &[0]).unwrap();
    let p = sphere.vertices();
    assert!(great_circle(p[fps.samples[0]], p[fps.samples[1]]) > PI - 0.1);
    let last = *fps.insertion_radii.last().unwrap();
    assert!(last < fps.insertion_radii[1]);
}

#[test]
fn heat_method_on_a_cylinder_matches_the_unrolled_plane() {
    // A cylinder is developable: geodesic distance is the Euclidean distance
    // in the unrolled strip, taking the shorter way around.
    let (radius, height) = (1.0, 2.0);
    let tube = cylinder(radius, height, 96, 60);
    let p = tube.vertices();
    let source = 30 * 96 + 5; // middle ring
    let exact = |v: usize| {
        let angle = (p[v][1].atan2(p[v][0]) - p[source][1].atan2(p[source][0])).abs();
        let angle = angle.min(2.0 * PI - angle);
        (radius * angle).hypot(p[v][2] - p[source][2])
    };
    let heat = HeatGeodesics::new(&tube, &HeatParams::default())
        .unwrap()
        .distances(&[source])
        .unwrap();
    let averaged = HeatParams {
        boundary: HeatBoundary::Averaged,
        ..HeatParams::default()
    };
    let heat_averaged = HeatGeodesics::new(&tube, &averaged)
        .unwrap()
        .distances(&[source])
        .unwrap();
    let edge = dijkstra_distances(&tube, &[source]).unwrap();
    let fields = [heat, edge, heat_averaged];
    let errors: Vec<f64> = fields
        .iter()
        .map(|d| {
            let (sum, count) = (0..tube.n_vertices())
                .filter(|&v| v != source)
                .fold((0.0, 0), |(s, c), v| {
                    (s + (d[v] - exact(v)).abs() / exact(v), c + 1)
                });
            sum / f64::from(count)
        })
        .collect();
    println!(
        "cylinder(1, 2, 96, 60): heat mean {:.2}% (Neumann), {:.2}% (averaged), Dijkstra mean {:.2}%",
        100.0 * errors[0],
        100.0 * errors[2],
        100.0 * errors[1]
    );
    // Same budget as on the sphere for the heat method, both boundary choices.
    assert!(errors[0] < 0.03, "heat mean relative error {}", errors[0]);
    assert!(
        errors[2] < 0.03,
        "averaged heat mean relative error {}",
        errors[2]
    );
    // Edge paths are at least the straight 3D distance and at most the path
    // around the ring and then along the axis (ring edges are chords, shorter
    // than their arcs).
    let d = &fields[1];
    for v in 0..tube.n_vertices() {
        let angle = (p[v][1].atan2(p[v][0]) - p[source][1].atan2(p[source][0])).abs();
        let angle = angle.min(2.0 * PI - angle);
        assert!(d[v] >= length(p[v], p[source]) - 1e-12);
        assert!(d[v] <= radius * angle + (p[v][2] - p[source][2]).abs() + 1e-12);
    }
}

#[test]
fn unreferenced_vertices_are_their_own_component() {
    let sphere = icosphere(1);
    let n = sphere.n_vertices();
    let mut vertices = sphere.vertices().to_vec();
    vertices.push([3.0, 0.0, 0.0]);
    let mesh = TriMesh::new(vertices, sphere.faces().to_vec()).unwrap();
    let heat = HeatGeodesics::new(&mesh, &HeatParams::default()).unwrap();
    let from_sphere = heat.distances(&[0]).unwrap();
    assert!(from_sphere[n].is_infinite());
    assert!(from_sphere[..n].iter().all(|d| d.is_finite()));
    let from_lonely = heat.distances(&[n]).unwrap();
    assert_eq!(from_lonely[n], 0.0);
    assert!(from_lonely[..n].iter().all(|d| d.is_infinite()));
    let edge = dijkstra_distances(&mesh, &[0]).unwrap();
    assert!(edge[n].is_infinite());
    let fps = farthest_point_sampling(&EdgeGeodesics::new(&mesh), 2, &[0]).unwrap();
    assert_eq!(fps, [0, n]);
}

#[test]
fn geodesically_separated_matches_brute_force() {
    use shape_features::geodesically_separated;
    let sphere = icosphere(3);
    let geodesics = EdgeGeodesics::new(&sphere);
    // Points in an arbitrary order, as if sorted by some value.
    let points: Vec<usize> = (0..sphere.n_vertices()).step_by(7).collect();
    let radius = 0.5;
    let kept = geodesically_separated(&geodesics, &points, radius).unwrap();
    let fields = geodesics.distances_from_each(&points).unwrap();
    let position = |p: usize| points.iter().position(|&q| q == p).unwrap();
    // Greedy by hand: a point is kept iff no earlier kept point is closer
    // than the radius.
    let mut expected = Vec::new();
    for &p in &points {
        if expected
            .iter()
            .all(|&k: &usize| fields[position(k)][p] >= radius)
        {
            expected.push(p);
        }
    }
    assert_eq!(kept, expected);
    assert!(kept.len() > 1 && kept.len() < points.len());
    assert!(geodesically_separated(&geodesics, &points, -1.0).is_err());
    assert!(geodesically_separated(&geodesics, &[sphere.n_vertices()], 0.5).is_err());
}
