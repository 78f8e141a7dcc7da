//! Benchmarks of the benchmark evaluator on an icosphere at subdivision 5
//! (10,242 vertices, about the size of a SCAPE mesh) with shared numbering
//! and 1024 farthest-point samples: a good map (every vertex sent to a
//! random vertex within 0.05 sqrt(area), mean error about 0.03), a fair one
//! (within 0.15 sqrt(area)) and a random map (the worst case).
//!
//! Run with `cargo bench -p shape-corr --bench evaluate`.

use std::sync::OnceLock;

use divan::Bencher;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use shape_corr::benchmark::{EvaluationParams, GroundTruth, LandmarkSymmetry, PairEvaluator};
use shape_features::{EdgeGeodesics, TriMesh, icosphere};

fn main() {
    divan::main();
}

struct Fixture {
    mesh: TriMesh,
    geodesics: EdgeGeodesics,
    truth: GroundTruth,
    good: Vec<usize>,
    fair: Vec<usize>,
    random: Vec<usize>,
}

/// Sends every vertex to a random vertex within `radius` of it.
fn perturbed(geodesics: &EdgeGeodesics, n: usize, radius: f64, rng: &mut Pcg64) -> Vec<usize> {
    (0..n)
        .map(|v| {
            let ball = geodesics.within(v, radius).expect("valid vertex");
            ball[rng.random_range(0..ball.len())].0
        })
        .collect()
}

fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let mesh = icosphere(5);
        let n = mesh.n_vertices();
        let geodesics = EdgeGeodesics::new(&mesh);
        let scale = mesh.area().sqrt();
        let mut rng = Pcg64::seed_from_u64(11);
        let good = perturbed(&geodesics, n, 0.05 * scale, &mut rng);
        let fair = perturbed(&geodesics, n, 0.15 * scale, &mut rng);
        let random = (0..n).map(|_| rng.random_range(0..n)).collect();
        let truth = GroundTruth::SharedNumbering {
            landmarks: (0..36).map(|i| i * 97).collect(),
            symmetry: LandmarkSymmetry::identity(36),
        };
        Fixture {
            mesh,
            geodesics,
            truth,
            good,
            fair,
            random,
        }
    })
}

/// Building the evaluator: the source's edge graph and 1024 samples.
#[divan::bench]
fn evaluator_new(bencher: Bencher) {
    let f = fixture();
    let params = EvaluationParams::default();
    bencher.bench(|| {
        PairEvaluator::new(&f.mesh, &f.mesh, &f.geodesics, &f.truth, &params)
            .expect("valid input")
            .samples()
            .len()
    });
}

#[divan::bench(args = ["good", "fair", "random"], sample_count = 20)]
fn evaluate(bencher: Bencher, map: &str) {
    let f = fixture();
    let params = EvaluationParams::default();
    let evaluator =
        PairEvaluator::new(&f.mesh, &f.mesh, &f.geodesics, &f.truth, &params).expect("valid input");
    let p2p = match map {
        "good" => &f.good,
        "fair" => &f.fair,
        _ => &f.random,
    };
    bencher.bench(|| evaluator.evaluate(p2p).expect("valid map").mean);
}
