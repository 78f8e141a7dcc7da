//! `shapematch demo`: the whole pipeline on two generated poses whose true
//! correspondence is known.

use super::output::{ConfigArgs, Progress, map_txt, sparse_tsv, vertex_shuffle, write_atomically};
use crate::render::{RenderOptions, render_pair};
use anyhow::Context;
use clap::Args;
use shape_corr::{MapOrigin, Matcher};
use shape_features::{ARTICULATED_JOINTS, EdgeGeodesics, TriMesh, articulated_figure, write_off};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `shapematch demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Directory for the outputs (created if missing).
    #[arg(long, default_value = "demo-out")]
    pub out: PathBuf,
    /// Icosphere subdivisions of the figure (4: 2,562 vertices; 5: 10,242).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u8).range(3..=6))]
    pub subdivisions: u8,
    #[command(flatten)]
    pub parameters: ConfigArgs,
    /// No progress messages on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Joint angles of the two poses (radians).
const SOURCE_POSE: [f64; ARTICULATED_JOINTS] = [0.0; ARTICULATED_JOINTS];
const TARGET_POSE: [f64; ARTICULATED_JOINTS] = [0.8, -0.7, 0.6, 0.7, -0.5];

/// Normalised geodesic error on `target` of each `(target vertex, true vertex)`.
fn errors(target: &TriMesh, pairs: &[(usize, usize)]) -> anyhow::Result<Vec<f64>> {
    let geodesics = EdgeGeodesics::new(target);
    let sqrt_area = target.area().sqrt();
    let truths: Vec<usize> = pairs.iter().map(|p| p.1).collect();
    let fields = geodesics.distances_from_each(&truths)?;
    Ok(pairs
        .iter()
        .zip(&fields)
        .map(|(&(predicted, _), field)| field[predicted] / sqrt_area)
        .collect())
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len().max(1) as f64
}

fn within(values: &[f64], threshold: f64) -> f64 {
    values.iter().filter(|&&e| e <= threshold).count() as f64 / values.len().max(1) as f64
}

/// Runs `shapematch demo`.
pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    let start = Instant::now();
    let config = args.parameters.load()?;
    let progress = Progress::new("shapematch demo", args.quiet);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create directory", args.out.display()))?;
    let subdivisions = usize::from(args.subdivisions);
    let source = articulated_figure(subdivisions, SOURCE_POSE);
    let posed = articulated_figure(subdivisions, TARGET_POSE);
    // Vertex v of the source corresponds to vertex new_of_old[v] of the target.
    let new_of_old = vertex_shuffle(posed.n_vertices(), config.seed);
    let target = posed.permute_vertices(&new_of_old);
    progress.note(&format!(
        "two poses of a five-limbed figure, {} vertices each, target vertices shuffled",
        source.n_vertices()
    ));
    write_off(args.out.join("source.off"), &source)?;
    write_off(args.out.join("target.off"), &target)?;

    let matcher = Matcher::new(config)?;
    let stage = progress.stage("preparing both shapes");
    let (s, t) = rayon::join(
        || matcher.prepare_source(&source),
        || matcher.prepare_target(&target),
    );
    let (s, t) = (s?, t?);
    stage.finish();
    let stage = progress.stage("matching feature points, dense map (functional map, ZoomOut)");
    let (sparse, dense) = matcher.match_and_map(&s, &t)?;
    stage.finish();
    let seconds = start.elapsed().as_secs_f64();

    let stage = progress.stage("measuring the errors");
    let sparse_pairs: Vec<(usize, usize)> = sparse
        .correspondences
        .iter()
        .map(|c| (c.target, new_of_old[c.source]))
        .collect();
    let sparse_errors = errors(&target, &sparse_pairs)?;
    let dense_pairs: Vec<(usize, usize)> = dense
        .p2p_12
        .iter()
        .enumerate()
        .map(|(v, &w)| (w, new_of_old[v]))
        .collect();
    let dense_errors = errors(&target, &dense_pairs)?;
    stage.finish();

    write_atomically(
        &args.out.join("corr.tsv"),
        sparse_tsv(&sparse.correspondences).as_bytes(),
    )?;
    write_atomically(&args.out.join("map.txt"), map_txt(&dense.p2p_12).as_bytes())?;
    let markers: Vec<(usize, usize)> = sparse
        .correspondences
        .iter()
        .map(|c| (c.source, c.target))
        .collect();
    let picture = args.out.join("pair.png");
    render_pair(
        &source,
        &target,
        &dense.p2p_12,
        &markers,
        &RenderOptions::default(),
    )
    .save_png(&picture)
    .with_context(|| format!("{}: cannot write", picture.display()))?;
    let summary = serde_json::json!({
        "vertices": source.n_vertices(),
        "sparse_correspondences": sparse.correspondences.len(),
        "sparse_mean_error": mean(&sparse_errors),
        "sparse_within_0.1": within(&sparse_errors, 0.1),
        "dense_mean_error": mean(&dense_errors),
        "dense_within_0.05": within(&dense_errors, 0.05),
        "orientation_score": dense.orientation_score,
        "reflected_correspondences": dense.reflected_correspondences,
        "from_extremities": dense.origin.from_extremities(),
        "rotated": dense.origin == MapOrigin::RotationCheck,
        "runs": dense.runs,
        "untwisted": dense.origin == MapOrigin::TwistCheck,
        "orientation_fitted": dense.origin == MapOrigin::OrientationFit,
        "front_back_turned": dense.origin == MapOrigin::FrontBackCheck,
        "extremity_swapped": dense.origin == MapOrigin::ExtremitySwap,
        "tear_repaired_vertices": dense.tear_repaired_vertices,
        "heat_kernel_energy": dense.heat_kernel_energy,
        "extremity_energy": dense.extremity_energy,
        "seconds": seconds,
        "outputs": args.out.display().to_string(),
    });
    write_atomically(
        &args.out.join("summary.json"),
        format!("{summary}\n").as_bytes(),
    )?;
    progress.note(&format!(
        "sparse: {} matches, {:.0}% within 0.1 (mean error {:.3}); dense: mean error {:.3}, {:.0}% of vertices within 0.05; {:.1} s; outputs in {}",
        sparse.correspondences.len(),
        100.0 * within(&sparse_errors, 0.1),
        mean(&sparse_errors),
        mean(&dense_errors),
        100.0 * within(&dense_errors, 0.05),
        seconds,
        args.out.display()
    ));
    println!("{summary}");
    Ok(())
}
