//! `shapematch features MESH --out DIR`: the per-shape features the matcher
//! uses (Laplace-Beltrami eigenvalues, heat kernel signature, feature
//! points), written as text files for inspection.

use super::output::{Progress, load_config, load_mesh_file, write_files_atomically};
use anyhow::Context;
use clap::Args;
use shape_corr::Matcher;
use shape_features::mesh_report;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `shapematch features`.
#[derive(Debug, Args)]
pub struct FeaturesArgs {
    /// The mesh (OFF, OBJ or PLY).
    pub mesh: PathBuf,
    /// Directory for `eigenvalues.tsv`, `hks.tsv` and `feature_points.tsv`
    /// (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Number of Laplace-Beltrami eigenpairs (overrides `eigenpairs` of the
    /// configuration).
    #[arg(long, value_parser = clap::value_parser!(u32).range(2..=5000))]
    pub k: Option<u32>,
    /// Parameters in TOML (any subset of the fields in docs/parameters.md).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// No progress messages on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `shapematch features`.
///
/// The features are computed on the largest connected component of the
/// mesh (as the matcher does); `hks.tsv` holds `nan` for vertices outside
/// it, and feature point ids are those of the input mesh. The ESF priors
/// are not computed (they do not influence the feature points).
pub fn run(args: &FeaturesArgs) -> anyhow::Result<()> {
    let start = Instant::now();
    let mut config = load_config(args.config.as_deref(), None)?;
    if let Some(k) = args.k {
        config.eigenpairs = k as usize;
    }
    // The features do not depend on the prior; skip its sampling cost
    // (unless it is the only weighted potential, which must stay valid).
    if config.weights().0 > 0.0 || config.orientation_weight > 0.0 {
        config.prior_weight = Some(0.0);
    }
    let progress = Progress::new("shapematch features", args.quiet);

    let clock = Instant::now();
    let file = load_mesh_file(&args.mesh)?;
    let mesh = file.mesh;
    let report = mesh_report(&mesh);
    let load_seconds = clock.elapsed().as_secs_f64();

    // Create the directory before the long computation so that a bad
    // `--out` fails at once; if the run fails, remove the directories it
    // created (they are still empty then), innermost first.
    let created: Vec<&Path> = args
        .out
        .ancestors()
        .take_while(|d| !d.as_os_str().is_empty() && !d.exists())
        .collect();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create directory", args.out.display()))?;
    let result = compute_and_write(args, config, &mesh, &progress);
    if result.is_err() {
        for directory in created {
            let _ = std::fs::remove_dir(directory);
        }
    }
    let outcome = result?;

    let summary = serde_json::json!({
        "mesh": args.mesh.display().to_string(),
        "vertices": report.n_vertices,
        "faces": report.n_faces,
        "area": mesh.area(),
        "components": report.components,
        "largest_component_vertices": report.largest_component_vertices,
        "boundary_loops": report.boundary_loops,
        "non_manifold_edges": report.non_manifold_edges,
        "non_manifold_vertices": report.non_manifold_vertices,
        "polygons_triangulated": file.polygons_triangulated,
        "degenerate_triangles_dropped": file.degenerate_triangles_dropped,
        "reoriented_faces": outcome.reoriented_faces,
        "eigenpairs": outcome.eigenpairs,
        "hks_time": outcome.hks_time,
        "hks_maxima": outcome.hks_maxima,
        "feature_points": outcome.feature_points,
        "outputs": args.out.display().to_string(),
        "seconds": {
            "load": load_seconds,
            "spectrum": outcome.timings.spectrum,
            "feature_points": outcome.timings.feature_points,
            "geodesics": outcome.timings.geodesics,
            "write": outcome.write_seconds,
            "total": start.elapsed().as_secs_f64(),
        },
    });
    println!("{summary}");
    Ok(())
}

/// What [`run`] reports of the computation.
struct FeatureOutcome {
    /// Seconds per preparation stage.
    timings: shape_corr::ShapeTimings,
    /// Absolute HKS time `t` of `hks.tsv`.
    hks_time: f64,
    /// Feature points that are HKS maxima.
    hks_maxima: usize,
    /// All feature points.
    feature_points: usize,
    /// Eigenpairs computed.
    eigenpairs: usize,
    /// Faces of the largest component reversed to orient it consistently.
    reoriented_faces: usize,
    /// Seconds spent formatting and writing the files.
    write_seconds: f64,
}

fn compute_and_write(
    args: &FeaturesArgs,
    config: shape_corr::MatchConfig,
    mesh: &shape_features::TriMesh,
    progress: &Progress,
) -> anyhow::Result<FeatureOutcome> {
    let name = args.mesh.display();
    let matcher = Matcher::new(config).context("--k")?;
    let stage = progress.stage(&format!(
        "spectrum, HKS, feature points ({} vertices)",
        mesh.n_vertices()
    ));
    let shape = matcher
        .prepare_source(mesh)
        .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
    stage.finish();

    let clock = Instant::now();
    let eigenvalues = &shape.spectrum.eigenvalues;
    let relative_time = matcher.config().hks_time;
    let hks_time = shape.hks_time;

    let mut eigen_text = String::with_capacity(eigenvalues.len() * 24);
    for lambda in eigenvalues {
        writeln!(eigen_text, "{lambda:.12e}").expect("writing to a String");
    }
    let mut hks = vec![f64::NAN; shape.input_vertex_count];
    for (v, &input) in shape.input_vertices.iter().enumerate() {
        hks[input] = shape.hks[v];
    }
    let mut hks_text = String::with_capacity(hks.len() * 22 + 200);
    writeln!(
        hks_text,
        "# heat kernel signature k_t(x,x) per input vertex at t = {hks_time:.9e} \
         (hks_time {relative_time} / lambda_1); nan outside the largest component"
    )
    .expect("writing to a String");
    for value in &hks {
        writeln!(hks_text, "{value:.12e}").expect("writing to a String");
    }
    let mut points_text = format!(
        "# vertex (0-based input ids): {} HKS maxima first, then geodesic farthest points\n",
        shape.hks_maxima
    );
    for &v in &shape.feature_points {
        writeln!(points_text, "{}", shape.input_vertices[v]).expect("writing to a String");
    }
    let (eigen_path, hks_path, points_path) = (
        args.out.join("eigenvalues.tsv"),
        args.out.join("hks.tsv"),
        args.out.join("feature_points.tsv"),
    );
    write_files_atomically(&[
        (&eigen_path, eigen_text.as_bytes()),
        (&hks_path, hks_text.as_bytes()),
        (&points_path, points_text.as_bytes()),
    ])?;
    Ok(FeatureOutcome {
        timings: shape.timings,
        hks_time,
        hks_maxima: shape.hks_maxima,
        feature_points: shape.feature_points.len(),
        eigenpairs: eigenvalues.len(),
        reoriented_faces: shape.reoriented_faces,
        write_seconds: clock.elapsed().as_secs_f64(),
    })
}
