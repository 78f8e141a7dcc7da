//! Geodesic and sampling timings on a 50,000-vertex, 100,000-face torus (the
//! size of the largest TOSCA shapes):
//! `cargo bench -p shape-features --bench geodesic`.
//!
//! The pipeline's workloads: geodesic farthest point sampling of 1024 points
//! (the SCB evaluation protocol), distances among 40 feature points, and
//! 20,000 surface samples in a ball of radius 0.05 x bounding-box diagonal
//! around each of 40 feature points.

use std::sync::LazyLock;

use rand::SeedableRng;
use rand_pcg::Pcg64;
use shape_features::{
    BallSampler, EdgeGeodesics, HeatGeodesics, HeatParams, SurfaceSampler, TriMesh,
    farthest_point_samples, torus,
};

fn main() {
    divan::main();
}

static MESH: LazyLock<TriMesh> = LazyLock::new(|| torus(2.0, 0.6, 250, 200));
static GRAPH: LazyLock<EdgeGeodesics> = LazyLock::new(|| EdgeGeodesics::new(&MESH));
static HEAT: LazyLock<HeatGeodesics> =
    LazyLock::new(|| HeatGeodesics::new(&MESH, &HeatParams::default()).unwrap());

/// 40 spread-out feature vertices.
fn feature_points() -> Vec<usize> {
    (0..40).map(|i| i * 1249 + 17).collect()
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn edge_graph_build_50k_vertices(bencher: divan::Bencher) {
    bencher.bench(|| EdgeGeodesics::new(divan::black_box(&MESH)));
}

#[divan::bench(sample_count = 20)]
fn dijkstra_one_source_50k_vertices(bencher: divan::Bencher) {
    let graph = &*GRAPH;
    bencher.bench(|| graph.distances(divan::black_box(&[123])).unwrap());
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn dijkstra_40_fields_50k_vertices(bencher: divan::Bencher) {
    let graph = &*GRAPH;
    let sources = feature_points();
    bencher.bench(|| {
        graph
            .distances_from_each(divan::black_box(&sources))
            .unwrap()
    });
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn dijkstra_pairwise_40_points_50k_vertices(bencher: divan::Bencher) {
    let graph = &*GRAPH;
    let points = feature_points();
    bencher.bench(|| graph.pairwise(divan::black_box(&points)).unwrap());
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn farthest_point_sampling_1024_of_50k_vertices(bencher: divan::Bencher) {
    let graph = &*GRAPH;
    bencher.bench(|| farthest_point_samples(graph, divan::black_box(1024), &[]).unwrap());
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn heat_factorise_50k_vertices(bencher: divan::Bencher) {
    bencher.bench(|| HeatGeodesics::new(divan::black_box(&MESH), &HeatParams::default()).unwrap());
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn heat_one_source_50k_vertices(bencher: divan::Bencher) {
    let heat = &*HEAT;
    bencher.bench(|| heat.distances(divan::black_box(&[123])).unwrap());
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn heat_40_fields_50k_vertices(bencher: divan::Bencher) {
    let heat = &*HEAT;
    let sources = feature_points();
    bencher.bench(|| {
        heat.distances_from_each(divan::black_box(&sources))
            .unwrap()
    });
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn surface_samples_20k_of_100k_faces(bencher: divan::Bencher) {
    let sampler = SurfaceSampler::new(&MESH).unwrap();
    let mut rng = Pcg64::seed_from_u64(1);
    bencher.bench_local(|| sampler.sample(divan::black_box(20_000), &mut rng));
}

#[divan::bench(sample_count = 10, sample_size = 1)]
fn ball_samples_40_balls_x_20k_of_100k_faces(bencher: divan::Bencher) {
    let mesh = &*MESH;
    let sampler = BallSampler::new(mesh);
    let radius = 0.05 * mesh.bounding_box_diagonal();
    let centers: Vec<[f64; 3]> = feature_points()
        .into_iter()
        .map(|v| mesh.vertices()[v])
        .collect();
    let mut rng = Pcg64::seed_from_u64(2);
    bencher.bench_local(|| {
        centers
            .iter()
            .map(|&c| sampler.sample(c, radius, 20_000, &mut rng).unwrap().len())
            .sum::<usize>()
    });
}
