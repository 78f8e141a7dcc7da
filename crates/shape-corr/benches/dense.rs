//! Benchmarks of the dense-map stage on two poses of the articulated figure
//! at subdivision 5 (10,242 vertices, about the size of a SCAPE mesh), with
//! k = 100 eigenpairs per shape and 22 correspondences (20 right, 2 wrong).
//!
//! Run with `cargo bench -p shape-corr --bench dense`.

use std::sync::OnceLock;

use divan::Bencher;
use faer::Mat;
use shape_corr::{
    CorrespondenceDescriptor, DenseConfig, DenseMapParams, FunctionalMapParams, SpectralShape,
    ZoomOutParams, correspondence_descriptors, dense_map, functional_map_from_descriptors,
    nearest_rows, p2p_from_fmap, zoomout,
};
use shape_features::{
    ARTICULATED_JOINTS, EdgeGeodesics, Spectrum, SpectrumParams, TriMesh, articulated_figure,
    farthest_point_sampling, laplacian_spectrum,
};

fn main() {
    divan::main();
}

struct Fixture {
    meshes: [TriMesh; 2],
    spectra: [Spectrum; 2],
    pairs: Vec<(usize, usize, f64)>,
}

fn fixture() -> &'static Fixture {
    static FIXTURE: OnceLock<Fixture> = OnceLock::new();
    FIXTURE.get_or_init(|| {
        let meshes = [
            articulated_figure(5, [0.0; ARTICULATED_JOINTS]),
            articulated_figure(5, [0.8, -0.6, 0.5, 0.7, -0.4]),
        ];
        let params = SpectrumParams {
            k: 100,
            ..Default::default()
        };
        let spectra = [
            laplacian_spectrum(&meshes[0], &params).expect("spectrum"),
            laplacian_spectrum(&meshes[1], &params).expect("spectrum"),
        ];
        let points =
            farthest_point_sampling(&EdgeGeodesics::new(&meshes[0]), 22, &[]).expect("fps");
        let mut pairs: Vec<(usize, usize, f64)> =
            points[..20].iter().map(|&a| (a, a, 1.0)).collect();
        pairs.push((points[20], points[3], 1.0));
        pairs.push((points[21], points[7], 1.0));
        Fixture {
            meshes,
            spectra,
            pairs,
        }
    })
}

fn shapes(f: &Fixture) -> (SpectralShape<'_>, SpectralShape<'_>) {
    (
        SpectralShape::from_spectrum(&f.meshes[0], &f.spectra[0]).expect("shape"),
        SpectralShape::from_spectrum(&f.meshes[1], &f.spectra[1]).expect("shape"),
    )
}

/// The whole stage with the default parameters (k 20 -> 100 in steps of 5,
/// ZoomOut on 3,000 farthest-point samples, orientation term on).
#[divan::bench(sample_count = 10, sample_size = 1)]
fn dense_map_default(bencher: Bencher) {
    let f = fixture();
    let (s1, s2) = shapes(f);
    let params = DenseMapParams::default();
    bencher.bench(|| dense_map(&s1, &s2, &f.pairs, &params).expect("dense map"));
}

/// One map with the pipeline's dense parameters (`DenseConfig::default()`:
/// no orientation term in the initial fit, heat kernel guidance on), the
/// cost of each map `Matcher::dense_map` builds.
#[divan::bench(sample_count = 10, sample_size = 1)]
fn dense_map_pipeline(bencher: Bencher) {
    let f = fixture();
    let (s1, s2) = shapes(f);
    let params = DenseConfig::default().params(100);
    bencher.bench(|| dense_map(&s1, &s2, &f.pairs, &params).expect("dense map"));
}

/// The initial 20 x 20 functional map from 88 heat kernel maps, with and
/// without the orientation term.
#[divan::bench(args = [0.0, 0.1], sample_count = 10, sample_size = 1)]
fn initial_fmap(bencher: Bencher, orientation_weight: f64) {
    let f = fixture();
    let (s1, s2) = shapes(f);
    let descriptor = CorrespondenceDescriptor::default();
    let a: Vec<usize> = f.pairs.iter().map(|p| p.0).collect();
    let b: Vec<usize> = f.pairs.iter().map(|p| p.1).collect();
    let f1 = correspondence_descriptors(&s1, &a, &descriptor).expect("descriptors");
    let f2 = correspondence_descriptors(&s2, &b, &descriptor).expect("descriptors");
    let weights = vec![1.0; f1.ncols()];
    let params = FunctionalMapParams {
        orientation_weight,
        ..Default::default()
    };
    bencher.bench(|| {
        functional_map_from_descriptors(&s1, &s2, f1.as_ref(), f2.as_ref(), &weights, &params)
            .expect("fmap")
    });
}

/// ZoomOut from the identity 20 x 20 map to 100 on 3,000 samples, including
/// the final full-resolution conversion.
#[divan::bench(sample_count = 10, sample_size = 1)]
fn zoomout_20_to_100(bencher: Bencher) {
    let f = fixture();
    let (s1, s2) = shapes(f);
    let start = Mat::<f64>::identity(20, 20);
    let params = ZoomOutParams::default();
    bencher.bench(|| zoomout(&s1, &s2, start.as_ref(), &params).expect("zoomout"));
}

/// The full-resolution conversion of a 100 x 100 map: 10,242 x 10,242
/// nearest neighbours in 100 dimensions.
#[divan::bench(sample_count = 10, sample_size = 1)]
fn p2p_from_fmap_k100(bencher: Bencher) {
    let f = fixture();
    let (s1, s2) = shapes(f);
    let c = Mat::<f64>::identity(100, 100);
    bencher.bench(|| p2p_from_fmap(&s1, &s2, c.as_ref()).expect("p2p"));
}

/// Brute force over the same rows, for comparison with the blocked GEMM
/// (one block of 512 queries against the whole database).
#[divan::bench(sample_count = 10, sample_size = 1)]
fn nearest_rows_512_queries(bencher: Bencher) {
    let f = fixture();
    let (s1, s2) = shapes(f);
    let queries = s1.eigenvectors().subrows(0, 512);
    let database = s2.eigenvectors();
    bencher.bench(|| nearest_rows(queries, database));
}

/// The same 512 queries by a plain double loop.
#[divan::bench(sample_count = 10, sample_size = 1)]
fn brute_force_512_queries(bencher: Bencher) {
    let f = fixture();
    let (s1, s2) = shapes(f);
    let queries = s1.eigenvectors().subrows(0, 512);
    let database = s2.eigenvectors();
    let d = queries.ncols();
    bencher.bench(|| {
        (0..queries.nrows())
            .map(|q| {
                let mut best = (f64::INFINITY, 0);
                for y in 0..database.nrows() {
                    let dist: f64 = (0..d)
                        .map(|j| (queries[(q, j)] - database[(y, j)]).powi(2))
                        .sum();
                    if dist < best.0 {
                        best = (dist, y);
                    }
                }
                best.1
            })
            .collect::<Vec<usize>>()
    });
}
