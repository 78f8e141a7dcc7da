//! `shapematch match SRC TGT`: sparse correspondences (and a dense map).

use super::output::{
    ConfigArgs, Progress, check_output_path, load_mesh, map_txt, sparse_tsv, write_files_atomically,
};
use crate::render::{RenderOptions, render_pair};
use anyhow::Context;
use clap::Args;
use shape_corr::{MapOrigin, Matcher, orientation_agreement};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `shapematch match`.
#[derive(Debug, Args)]
pub struct MatchArgs {
    /// Source mesh (OFF, OBJ or PLY).
    pub source: PathBuf,
    /// Target mesh (OFF, OBJ or PLY).
    pub target: PathBuf,
    /// Write the sparse correspondences here (TSV: src, tgt, confidence).
    #[arg(long)]
    pub out_sparse: Option<PathBuf>,
    /// Write the dense map here: one 0-based target vertex per source vertex.
    #[arg(long)]
    pub out_map: Option<PathBuf>,
    /// Render both shapes side by side, coloured by the dense map, to a PNG.
    #[arg(long)]
    pub render: Option<PathBuf>,
    #[command(flatten)]
    pub parameters: ConfigArgs,
    /// No progress messages on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `shapematch match`.
///
/// Output paths are checked before the computation; all result files are
/// written together at the end ([`write_files_atomically`]), so a failed run
/// leaves none of them behind.
pub fn run(args: &MatchArgs) -> anyhow::Result<()> {
    let start = Instant::now();
    let config = args.parameters.load()?;
    let outputs = [&args.out_sparse, &args.out_map, &args.render];
    for path in outputs.into_iter().flatten() {
        check_output_path(path)?;
    }
    let progress = Progress::new("shapematch match", args.quiet);
    let clock = Instant::now();
    let (source, target) = rayon::join(|| load_mesh(&args.source), || load_mesh(&args.target));
    let (source, target) = (source?, target?);
    let load_seconds = clock.elapsed().as_secs_f64();
    let matcher = Matcher::new(config)?;
    let both = format!("{} and {}", args.source.display(), args.target.display());
    let stage = progress.stage(&format!(
        "preparing both shapes ({} + {} vertices)",
        source.n_vertices(),
        target.n_vertices()
    ));
    let (s, t) = rayon::join(
        || matcher.prepare_source(&source),
        || matcher.prepare_target(&target),
    );
    let (s, t) = (
        s.map_err(|e| anyhow::anyhow!("{}: {e}", args.source.display()))?,
        t.map_err(|e| anyhow::anyhow!("{}: {e}", args.target.display()))?,
    );
    stage.finish();
    // The dense map is built when it is written or drawn, and with restarts,
    // which choose among dense maps.
    let needs_dense = args.out_map.is_some() || args.render.is_some();
    let (mut result, dense) = if needs_dense || matcher.config().restarts > 1 {
        let stage = progress.stage("matching feature points, dense map (functional map, ZoomOut)");
        let (result, dense) = matcher
            .match_and_map(&s, &t)
            .map_err(|e| anyhow::anyhow!("{both}: {e}"))?;
        stage.finish();
        (result, Some(dense))
    } else {
        let stage = progress.stage("matching feature points");
        let result = matcher
            .match_prepared(&s, &t)
            .map_err(|e| anyhow::anyhow!("{both}: {e}"))?;
        stage.finish();
        (result, None)
    };
    result.timings.source = s.timings;
    result.timings.target = t.timings;
    let agreement = orientation_agreement(&s, &t, &result.correspondences)
        .map_err(|e| anyhow::anyhow!("{both}: {e}"))?;
    let mut files: Vec<(&Path, Vec<u8>)> = Vec::new();
    if let Some(path) = &args.out_sparse {
        files.push((path, sparse_tsv(&result.correspondences).into_bytes()));
    }
    if let (Some(path), Some(dense)) = (&args.out_map, &dense) {
        files.push((path, map_txt(&dense.p2p_12).into_bytes()));
    }
    if let (Some(path), Some(dense)) = (&args.render, &dense) {
        let stage = progress.stage("rendering");
        let sparse: Vec<(usize, usize)> = result
            .correspondences
            .iter()
            .map(|c| (c.source, c.target))
            .collect();
        let png = render_pair(
            &source,
            &target,
            &dense.p2p_12,
            &sparse,
            &RenderOptions::default(),
        )
        .png_bytes()
        .with_context(|| format!("{}: cannot encode", path.display()))?;
        files.push((path, png));
        stage.finish();
    }
    let files: Vec<(&Path, &[u8])> = files.iter().map(|(p, b)| (*p, b.as_slice())).collect();
    write_files_atomically(&files)?;
    let summary = serde_json::json!({
        "source_vertices": source.n_vertices(),
        "target_vertices": target.n_vertices(),
        "source_reoriented_faces": s.reoriented_faces,
        "target_reoriented_faces": t.reoriented_faces,
        "source_feature_points": result.source_features.len(),
        "target_feature_points": result.target_features.len(),
        "correspondences": result.correspondences.len(),
        "tensor_entries": result.tensor_entries,
        "score": result.score,
        "iterations": result.iterations,
        "converged": result.converged,
        "seed": result.seed,
        "sparse_orientation_agreement": agreement,
        "orientation_score": dense.as_ref().map(|d| d.orientation_score),
        "reflected_correspondences": dense.as_ref().map(|d| d.reflected_correspondences),
        "reflection": dense.as_ref().and_then(|d| d.reflection.map(|side| side.to_string())),
        "from_extremities": dense.as_ref().map(|d| d.origin.from_extremities()),
        "rotated": dense.as_ref().map(|d| d.origin == MapOrigin::RotationCheck),
        "runs": dense.as_ref().map(|d| d.runs),
        "untwisted": dense.as_ref().map(|d| d.origin == MapOrigin::TwistCheck),
        "orientation_fitted": dense.as_ref().map(|d| d.origin == MapOrigin::OrientationFit),
        "front_back_turned": dense.as_ref().map(|d| d.origin == MapOrigin::FrontBackCheck),
        "extremity_swapped": dense.as_ref().map(|d| d.origin == MapOrigin::ExtremitySwap),
        "tear_repaired_vertices": dense.as_ref().map(|d| d.tear_repaired_vertices),
        "heat_kernel_energy": dense.as_ref().map(|d| d.heat_kernel_energy),
        "extremity_energy": dense.as_ref().map(|d| d.extremity_energy),
        "seconds": {
            "load": load_seconds,
            "source": result.timings.source,
            "target": result.timings.target,
            "tensor": result.timings.tensor,
            "power_iteration": result.timings.power_iteration,
            "assignment": result.timings.assignment,
            "refinement": result.timings.refinement,
            "dense": dense.as_ref().map(|d| d.seconds),
            "total": start.elapsed().as_secs_f64(),
        },
    });
    println!("{summary}");
    Ok(())
}
