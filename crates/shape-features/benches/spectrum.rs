//! Benchmarks of the Laplace-Beltrami eigensolver: k = 100 eigenpairs on
//! 12,500-vertex meshes (the sizes of the SCAPE meshes), for comparison with
//! `bench/eigsh_scipy.py` on the same matrices (written by the
//! `export_spectrum_matrices` example).
//!
//! Run with `cargo bench -p shape-features --bench spectrum`.

use divan::Bencher;
use faer::sparse::SparseColMat;
use shape_features::{
    SpectrumParams, TriMesh, cotan_laplacian, generalized_spectrum, icosphere, lumped_mass, torus,
};

fn main() {
    divan::main();
}

/// The benchmark meshes: a 125 x 100 torus (12,500 vertices) and the
/// subdivision-5 icosphere (10,242 vertices).
fn mesh(name: &str) -> TriMesh {
    match name {
        "torus_125x100" => torus(2.0, 0.5, 125, 100),
        "icosphere_5" => icosphere(5),
        _ => unreachable!("unknown benchmark mesh {name}"),
    }
}

fn matrices(name: &str) -> (SparseColMat<usize, f64>, Vec<f64>) {
    let mesh = mesh(name);
    (cotan_laplacian(&mesh), lumped_mass(&mesh))
}

const MESHES: [&str; 2] = ["torus_125x100", "icosphere_5"];

/// k = 100 smallest eigenpairs with the default parameters.
#[divan::bench(args = MESHES, sample_count = 10, sample_size = 1)]
fn spectrum_k100(bencher: Bencher, name: &str) {
    let (l, mass) = matrices(name);
    let params = SpectrumParams::default();
    bencher.bench(|| {
        let spectrum = generalized_spectrum(l.as_ref(), &mass, &params).expect("solver runs");
        assert!(spectrum.info.converged);
        spectrum
    });
}

/// Building the cotangent Laplacian and the lumped mass.
#[divan::bench(args = MESHES, sample_count = 20)]
fn laplacian_assembly(bencher: Bencher, name: &str) {
    let mesh = mesh(name);
    bencher.bench(|| (cotan_laplacian(&mesh), lumped_mass(&mesh)));
}
