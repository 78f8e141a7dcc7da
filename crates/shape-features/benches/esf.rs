//! ESF descriptor timings: `cargo bench -p shape-features --bench esf`.
//!
//! Clouds of 20,000 points (the size the pipeline describes around each
//! feature point) on a sphere cap and a half-cylinder patch, PCL's 20,000
//! triangles and 64^3 grid.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;
use shape_features::{EsfParams, esf_descriptor};
use std::f64::consts::PI;

fn main() {
    divan::main();
}

/// `n` points uniform on the spherical cap of polar angle below 60 degrees.
fn sphere_cap(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let z_min = (PI / 3.0).cos();
    (0..n)
        .map(|_| {
            let z: f64 = rng.random_range(z_min..1.0);
            let phi: f64 = rng.random_range(0.0..2.0 * PI);
            let s = (1.0 - z * z).sqrt();
            [s * phi.cos(), s * phi.sin(), z]
        })
        .collect()
}

/// `n` points uniform on a half cylinder of radius 1 and height 2.
fn cylinder_patch(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let t: f64 = rng.random_range(-PI / 2.0..PI / 2.0);
            [t.sin(), rng.random_range(-1.0..1.0), t.cos()]
        })
        .collect()
}

#[divan::bench(args = [20_000])]
fn esf_sphere_cap_20k_samples(bencher: divan::Bencher, n_points: usize) {
    let points = sphere_cap(n_points, 1);
    let params = EsfParams::default();
    bencher.bench_local(|| esf_descriptor(divan::black_box(&points), &params).unwrap());
}

#[divan::bench(args = [20_000])]
fn esf_cylinder_patch_20k_samples(bencher: divan::Bencher, n_points: usize) {
    let points = cylinder_patch(n_points, 1);
    let params = EsfParams::default();
    bencher.bench_local(|| esf_descriptor(divan::black_box(&points), &params).unwrap());
}
