//! Software renderer timings on a 50,000-vertex, 100,000-face torus (the
//! size of the largest TOSCA shapes): `cargo bench -p shapematch --bench render`.
//!
//! The renderer lives in the `shapematch` binary, which has no library
//! target; the bench compiles the module directly.

#![allow(
    dead_code,
    unused_imports,
    reason = "the whole render module is compiled (its unit tests too); the bench uses part of it"
)]

#[path = "../src/render/mod.rs"]
mod render;

use divan::Bencher;
use render::{Image, RenderOptions, position_colours, render_mesh, render_pair, transfer_colours};
use shape_features::{TriMesh, torus};

fn main() {
    divan::main();
}

fn torus_50k() -> TriMesh {
    torus(2.0, 0.5, 250, 200)
}

fn options(supersample: usize) -> RenderOptions {
    RenderOptions {
        width: 1024,
        height: 512,
        supersample,
        ..RenderOptions::default()
    }
}

/// One mesh filling a 1024 x 512 picture, 1x or 2x supersampled.
#[divan::bench(args = [1, 2])]
fn render_mesh_1024x512(bencher: Bencher, supersample: usize) {
    let mesh = torus_50k();
    let colours = position_colours(&mesh);
    let options = options(supersample);
    bencher.bench(|| render_mesh(&mesh, &colours, &[], &options));
}

/// A pair side by side in 1024 x 512 (two 512 x 512 halves) with the colour
/// transfer through an identity map and 40 sparse dots: what
/// `shapematch render` does between reading the files and writing the PNG.
#[divan::bench(args = [1, 2])]
fn render_pair_1024x512(bencher: Bencher, supersample: usize) {
    let mesh = torus_50k();
    let identity: Vec<usize> = (0..mesh.n_vertices()).collect();
    let sparse: Vec<(usize, usize)> = (0..40).map(|i| (i * 1249, i * 1249)).collect();
    let options = options(supersample);
    bencher.bench(|| render_pair(&mesh, &mesh, &identity, &sparse, &options));
}

/// PNG encoding of the 1024 x 512 pair picture.
#[divan::bench]
fn png_bytes_1024x512(bencher: Bencher) {
    let mesh = torus_50k();
    let identity: Vec<usize> = (0..mesh.n_vertices()).collect();
    let image: Image = render_pair(&mesh, &mesh, &identity, &[], &options(2));
    bencher.bench(|| image.png_bytes().map(|bytes| bytes.len()));
}

/// Colour transfer through a map that hits every other target vertex, so the
/// Dijkstra flood fills half the torus.
#[divan::bench]
fn transfer_colours_half_hit(bencher: Bencher) {
    let mesh = torus_50k();
    let colours = position_colours(&mesh);
    let p2p_12: Vec<usize> = (0..mesh.n_vertices()).map(|v| v - v % 2).collect();
    bencher.bench(|| transfer_colours(&mesh, &p2p_12, &colours));
}
