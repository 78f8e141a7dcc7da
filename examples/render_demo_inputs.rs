//! Writes inputs for `shapematch render`: two poses of the synthetic
//! articulated figure, the identity map between them (the ground truth: the
//! poses share vertex numbering) and a dozen sparse correspondences from
//! geodesic farthest point sampling.
//!
//! ```text
//! cargo run --example render_demo_inputs -- DIR
//! shapematch render DIR/source.off DIR/target.off --map DIR/map.txt \
//!     --sparse DIR/sparse.tsv --out pair.png
//! ```
//!
//! Without `DIR` the files go to a fresh directory under the system's
//! temporary directory, which is printed.

use std::fmt::Write as _;
use std::path::PathBuf;

use shape_features::{
    EdgeGeodesics, articulated_figure, farthest_point_sampling, read_mesh, write_off,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args_os().nth(1).map_or_else(
        || std::env::temp_dir().join(format!("render-demo-inputs-{}", std::process::id())),
        PathBuf::from,
    );
    std::fs::create_dir_all(&dir)?;
    let source = articulated_figure(4, [0.0; 5]);
    let target = articulated_figure(4, [0.8, -0.6, 0.5, 0.7, -0.4]);
    write_off(dir.join("source.off"), &source)?;
    write_off(dir.join("target.off"), &target)?;

    // p2p_12: line v holds the target vertex of source vertex v.
    let mut map = String::new();
    for v in 0..source.n_vertices() {
        writeln!(map, "{v}")?;
    }
    std::fs::write(dir.join("map.txt"), &map)?;

    let samples = farthest_point_sampling(&EdgeGeodesics::new(&source), 12, &[0])?;
    let mut sparse = String::from("# source_vertex\ttarget_vertex\tconfidence\n");
    for &v in &samples {
        writeln!(sparse, "{v}\t{v}\t1")?;
    }
    std::fs::write(dir.join("sparse.tsv"), &sparse)?;

    // What was written reads back as the same meshes, with a map line per
    // source vertex and distinct sample points.
    assert_eq!(read_mesh(dir.join("source.off"))?.mesh, source);
    assert_eq!(
        read_mesh(dir.join("target.off"))?.mesh.faces(),
        source.faces()
    );
    assert_eq!(map.lines().count(), source.n_vertices());
    let mut distinct = samples.clone();
    distinct.sort_unstable();
    distinct.dedup();
    assert_eq!(distinct.len(), 12);
    println!("{}", dir.display());
    Ok(())
}
