//! `shapematch bench`: the Surface Correspondence Benchmark, our dense maps
//! side by side with the stored results of the published methods.

use super::output::{ConfigArgs, vertex_shuffle, write_atomically};
use anyhow::Context;
use clap::Args;
use shape_corr::benchmark::{
    BenchmarkSet, DEFAULT_CURVE_POINTS, EvaluationParams, GroundTruth, MethodSummary, ModelPair,
    PairEvaluation, PairEvaluator, Scb, format_summary_table, plot_cumulative_curves,
    summarize_stored, write_pair_tsv, write_sample_tsv,
};
use shape_corr::{
    MapOrigin, Matcher, PairKind, PreparedShape, ReflectionParams, SpectralShape,
    intrinsic_reflection, orientation_agreement,
};
use shape_features::{EdgeGeodesics, TriMesh};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `shapematch bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Root of the benchmark (the folder holding `Data/` and `Results/`);
    /// defaults to the SCB_DIR environment variable.
    #[arg(long, env = "SCB_DIR")]
    pub scb: PathBuf,
    /// Which pair list to run.
    #[arg(long, value_parser = parse_set)]
    pub set: BenchmarkSet,
    /// Only pairs whose models are of this class (for SHREC: human, glasses,
    /// ant, teddy, fourleg, or the class number).
    #[arg(long)]
    pub class: Option<String>,
    /// Run at most this many pairs (the first ones of the list).
    #[arg(long)]
    pub limit: Option<usize>,
    /// Skip this many pairs at the start of the list (the others are
    /// shuffled and matched as in a run of the whole list).
    #[arg(long, default_value_t = 0)]
    pub skip: usize,
    /// Directory for the per-pair and per-sample TSVs, the table and the
    /// cumulative curves.
    #[arg(long, default_value = "bench-out")]
    pub out: PathBuf,
    #[command(flatten)]
    pub parameters: ConfigArgs,
    /// No progress lines on stderr.
    #[arg(long)]
    pub quiet: bool,
}

fn parse_set(name: &str) -> Result<BenchmarkSet, String> {
    name.parse::<BenchmarkSet>().map_err(|e| e.to_string())
}

/// SHREC'07 class numbers by name (NOTES.md of the benchmark).
fn class_filter(class: &str) -> String {
    match class {
        "human" => "1",
        "glasses" => "3",
        "ant" => "5",
        "teddy" => "9",
        "fourleg" => "20",
        other => other,
    }
    .to_owned()
}

/// The pairs of `pairs` whose source is of `class` (all without one),
/// less the first `skip`, at most `limit`, each with its position among the
/// pairs of the class. The position seeds the pair's vertex shuffles, so a
/// pair gets the same shuffles, and the same map, in every selection that
/// holds it (`--skip K --limit 1` reproduces the pair of a whole run).
fn select_pairs(
    pairs: &[ModelPair],
    class: Option<&str>,
    skip: usize,
    limit: usize,
) -> Vec<(usize, ModelPair)> {
    let class = class.map(class_filter);
    pairs
        .iter()
        .filter(|p| class.as_ref().is_none_or(|c| &p.source.class == c))
        .cloned()
        .enumerate()
        .skip(skip)
        .take(limit)
        .collect()
}

/// One evaluated pair.
struct PairRun {
    pair: ModelPair,
    evaluation: PairEvaluation,
    /// Errors of the sparse matches (shared-numbering pairs only): against
    /// the true images, and the better labelling of the two for
    /// "flips allowed" (true images, or true images composed with the
    /// target's intrinsic reflection, or the source's if the target has none).
    sparse_errors: Option<SparseErrors>,
    seconds: f64,
    orientation_score: f64,
    reflected_correspondences: usize,
    /// Whose reflection the mirror repair had: `target`, `source` or `-`.
    reflection: String,
    origin: MapOrigin,
    heat_kernel_energy: f64,
    extremity_energy: f64,
    /// Runs of the seeded stages compared, and the seed of the kept one.
    runs: usize,
    seed: u64,
    /// [`shape_corr::orientation_agreement`] of the kept sparse matches.
    sparse_orientation_agreement: Option<f64>,
    /// Source vertices the tear repair mapped again.
    tear_repaired_vertices: usize,
}

/// Errors of one pair's sparse matches.
struct SparseErrors {
    plain: Vec<f64>,
    flips_allowed: Vec<f64>,
    /// The same source points at their images under the dense map.
    refined_plain: Vec<f64>,
    refined_flips_allowed: Vec<f64>,
}

/// Matches one pair on vertex-shuffled copies (so nothing can use the shared
/// numbering of SCAPE and TOSCA) and evaluates the map in the original ids.
///
/// Returns `Ok(None)` for a pair the benchmark gives no usable truth for (a
/// mesh whose vertex count does not fit its class's numbering or landmarks,
/// such as SCAPE's mesh071, 11,254 vertices, in a pair list of 12,500-vertex poses).
fn run_pair(
    scb: &Scb,
    matcher: &Matcher,
    pair: &ModelPair,
    seed: u64,
) -> anyhow::Result<Option<PairRun>> {
    let source = scb.read_mesh(&pair.source)?;
    let target = scb.read_mesh(&pair.target)?;
    let truth = scb.ground_truth(pair)?;
    let fits =
        |landmarks: &[usize], mesh: &TriMesh| landmarks.iter().all(|&v| v < mesh.n_vertices());
    let numbering_fits = !matches!(truth, GroundTruth::SharedNumbering { .. })
        || source.n_vertices() == target.n_vertices();
    if !(numbering_fits
        && fits(truth.source_landmarks(), &source)
        && fits(truth.target_landmarks(), &target))
    {
        return Ok(None);
    }
    let source_perm = vertex_shuffle(source.n_vertices(), seed);
    let target_perm = vertex_shuffle(target.n_vertices(), seed.wrapping_add(1));
    let mut target_old_of_new = vec![0; target.n_vertices()];
    for (old, &new) in target_perm.iter().enumerate() {
        target_old_of_new[new] = old;
    }
    let shuffled_source = source.permute_vertices(&source_perm);
    let shuffled_target = target.permute_vertices(&target_perm);

    let clock = Instant::now();
    let (s, t) = rayon::join(
        || matcher.prepare_source(&shuffled_source),
        || matcher.prepare_target(&shuffled_target),
    );
    let (s, t) = (s?, t?);
    let (sparse, dense) = matcher.match_and_map(&s, &t)?;
    let seconds = clock.elapsed().as_secs_f64();
    let sparse_orientation_agreement = orientation_agreement(&s, &t, &sparse.correspondences)?;

    // Back to the benchmark's ids: p2p[v] for original source vertex v.
    let p2p_12: Vec<usize> = source_perm
        .iter()
        .map(|&new| target_old_of_new[dense.p2p_12[new]])
        .collect();
    let geodesics = EdgeGeodesics::new(&target);
    let evaluator = PairEvaluator::new(
        &source,
        &target,
        &geodesics,
        &truth,
        &EvaluationParams::default(),
    )?;
    let evaluation = evaluator.evaluate(&p2p_12)?;
    let sparse_errors = if pair.shares_numbering() {
        let mut source_old_of_new = vec![0; source.n_vertices()];
        for (old, &new) in source_perm.iter().enumerate() {
            source_old_of_new[new] = old;
        }
        // An intrinsic reflection in the benchmark's ids (the subset has no
        // vertex-level symmetry map): composed with the truth it gives the
        // mirrored labelling of "flips allowed". The target's, or the
        // source's when none is found on the target: the two share their
        // numbering, so either mirrors the labelling.
        let reflection_in_ids = |shape: &PreparedShape, old_of_new: &[usize]| {
            let spectral = SpectralShape::from_spectrum(&shape.mesh, &shape.spectrum)?;
            let found = intrinsic_reflection(&spectral, &ReflectionParams::default())?;
            Ok::<_, anyhow::Error>(found.map(|r| {
                let mut old = vec![0; shape.input_vertex_count];
                for (local, &image) in r.p2p.iter().enumerate() {
                    old[old_of_new[shape.input_vertices[local]]] =
                        old_of_new[shape.input_vertices[image]];
                }
                old
            }))
        };
        let reflection = match reflection_in_ids(&t, &target_old_of_new)? {
            Some(mirror) => Some(mirror),
            None => reflection_in_ids(&s, &source_old_of_new)?,
        };
        let sparse_matches: Vec<(usize, usize)> = sparse
            .correspondences
            .iter()
            .map(|c| (c.source, c.target))
            .collect();
        // The same source points, taken to their images under the dense map.
        let refined_matches: Vec<(usize, usize)> = sparse_matches
            .iter()
            .map(|&(source, _)| (source, dense.p2p_12[source]))
            .collect();
        let errors = |matches: &[(usize, usize)]| -> anyhow::Result<(Vec<f64>, Vec<f64>)> {
            let errors_against = |mirror| {
                match_errors(
                    matches,
                    &source_old_of_new,
                    &target_old_of_new,
                    &target,
                    &geodesics,
                    mirror,
                )
            };
            let plain = errors_against(None)?;
            let flips_allowed = match &reflection {
                Some(mirror) => {
                    let mirrored = errors_against(Some(mirror))?;
                    let mean = |e: &[f64]| e.iter().sum::<f64>() / e.len().max(1) as f64;
                    if mean(&mirrored) < mean(&plain) {
                        mirrored
                    } else {
                        plain.clone()
                    }
                }
                None => plain.clone(),
            };
            Ok((plain, flips_allowed))
        };
        let (plain, flips_allowed) = errors(&sparse_matches)?;
        let (refined_plain, refined_flips_allowed) = errors(&refined_matches)?;
        Some(SparseErrors {
            plain,
            flips_allowed,
            refined_plain,
            refined_flips_allowed,
        })
    } else {
        None
    };
    Ok(Some(PairRun {
        pair: pair.clone(),
        evaluation,
        sparse_errors,
        seconds,
        orientation_score: dense.orientation_score,
        reflected_correspondences: dense.reflected_correspondences,
        reflection: dense
            .reflection
            .map_or_else(|| "-".to_owned(), |side| side.to_string()),
        origin: dense.origin,
        heat_kernel_energy: dense.heat_kernel_energy,
        extremity_energy: dense.extremity_energy,
        runs: dense.runs,
        seed: sparse.seed,
        sparse_orientation_agreement,
        tear_repaired_vertices: dense.tear_repaired_vertices,
    }))
}

/// Errors of matches `(source, target)` (shuffled ids) of a shared-numbering
/// pair: the true image of source vertex `v` is target vertex `v` (or
/// `mirror[v]`, its mirror image, when given; benchmark ids).
fn match_errors(
    matches: &[(usize, usize)],
    source_old_of_new: &[usize],
    target_old_of_new: &[usize],
    target: &TriMesh,
    geodesics: &EdgeGeodesics,
    mirror: Option<&[usize]>,
) -> anyhow::Result<Vec<f64>> {
    let truths: Vec<usize> = matches
        .iter()
        .map(|&(source, _)| {
            let truth = source_old_of_new[source];
            mirror.map_or(truth, |m| m[truth])
        })
        .collect();
    let fields = geodesics.distances_from_each(&truths)?;
    let scale = 1.0 / target.area().sqrt();
    Ok(matches
        .iter()
        .zip(&fields)
        .map(|(&(_, target), field)| field[target_old_of_new[target]] * scale)
        .collect())
}

fn within(errors: &[f64], threshold: f64) -> f64 {
    errors.iter().filter(|&&e| e <= threshold).count() as f64 / errors.len().max(1) as f64
}

/// Whether the `--config` file's text sets `pair_kind` itself (else the
/// set's kind applies).
fn names_pair_kind(text: &str) -> anyhow::Result<bool> {
    let table: toml::Table = toml::from_str(text).context("--config: not a TOML table")?;
    Ok(table.contains_key("pair_kind"))
}

/// Runs `shapematch bench`.
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    let (mut config, text) = args.parameters.load_with_text()?;
    let names_kind = text.as_deref().map(names_pair_kind).transpose()?;
    if names_kind != Some(true)
        && matches!(
            args.set,
            BenchmarkSet::Humans | BenchmarkSet::Animals | BenchmarkSet::Shrec
        )
    {
        config.pair_kind = PairKind::NonIsometric;
    }
    let matcher = Matcher::new(config.clone())?;
    let scb = Scb::new(&args.scb)?;
    let list = scb.pairs(args.set)?;
    let selected = select_pairs(
        &list.pairs,
        args.class.as_deref(),
        args.skip,
        args.limit.unwrap_or(usize::MAX),
    );
    if selected.is_empty() {
        anyhow::bail!(
            "{}: no pair of set {} matches the selection",
            args.scb.display(),
            args.set
        );
    }
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create directory", args.out.display()))?;
    if !args.quiet {
        eprintln!(
            "shapematch bench: set {}, {} pairs selected, {} pairs of the list skipped (missing meshes)",
            args.set,
            selected.len(),
            list.skipped.len()
        );
    }
    let mut runs = Vec::with_capacity(selected.len());
    let mut without_truth = Vec::new();
    for (k, (position, pair)) in selected.iter().enumerate() {
        let seed = config.seed.wrapping_add(*position as u64);
        let Some(run) = run_pair(&scb, &matcher, pair, seed)
            .with_context(|| format!("pair {} -> {}", pair.source.name(), pair.target.name()))?
        else {
            if !args.quiet {
                eprintln!(
                    "[{}/{}] {} -> {}: skipped, the benchmark's truth does not fit these meshes",
                    k + 1,
                    selected.len(),
                    pair.source.name(),
                    pair.target.name()
                );
            }
            without_truth.push(pair.clone());
            continue;
        };
        if !args.quiet {
            eprintln!(
                "[{}/{}] {} -> {}: mean {:.4} max {:.3} (reflection allowed {:.4}{}), orientation {:.2}, {} correspondences mirrored{}, {:.1} s",
                k + 1,
                selected.len(),
                pair.source.name(),
                pair.target.name(),
                run.evaluation.mean,
                run.evaluation.max,
                run.evaluation.reflected.mean,
                if run.evaluation.reflected.flipped {
                    ", flipped"
                } else {
                    ""
                },
                run.orientation_score,
                run.reflected_correspondences,
                match run.origin {
                    MapOrigin::AllMatches => "",
                    MapOrigin::Extremities => " (map of the extremities)",
                    MapOrigin::RotationCheck => " (rotation check)",
                    MapOrigin::TwistCheck => " (twist check)",
                    MapOrigin::OrientationFit => " (orientation fit)",
                    MapOrigin::FrontBackCheck => " (front-back check)",
                    MapOrigin::ExtremitySwap => " (extremity swap)",
                },
                run.seconds
            );
        }
        runs.push(run);
    }

    let evaluated: Vec<ModelPair> = runs.iter().map(|r| r.pair.clone()).collect();
    let evaluations: Vec<PairEvaluation> = runs.iter().map(|r| r.evaluation.clone()).collect();
    let mut rows = vec![
        MethodSummary::from_evaluations("shape-corr (ours)", &evaluations, DEFAULT_CURVE_POINTS)
            .context("no evaluated pairs")?,
    ];
    for method in scb.stored_methods(args.set)? {
        if let Some(summary) =
            summarize_stored(&scb, args.set, method, &evaluated, DEFAULT_CURVE_POINTS)?
        {
            rows.push(summary);
        }
    }
    let mut seconds: Vec<f64> = runs.iter().map(|r| r.seconds).collect();
    seconds.sort_by(f64::total_cmp);
    let median_seconds = seconds[seconds.len() / 2];
    let mut report = format!(
        "set {}{}: {} pairs evaluated; skipped: {} of the list with missing meshes, {} whose truth does not fit the meshes{}; median {:.2} s per pair\n\n",
        args.set,
        args.class
            .as_deref()
            .map(|c| format!(" class {c}"))
            .unwrap_or_default(),
        runs.len(),
        list.skipped.len(),
        without_truth.len(),
        without_truth
            .iter()
            .map(|p| format!(" {} -> {}", p.source.name(), p.target.name()))
            .collect::<Vec<_>>()
            .join(","),
        median_seconds
    );
    report.push_str(&format_summary_table(&rows));
    let collect = |pick: fn(&SparseErrors) -> &Vec<f64>| -> Vec<f64> {
        runs.iter()
            .filter_map(|r| r.sparse_errors.as_ref())
            .flat_map(|e| pick(e).iter().copied())
            .collect()
    };
    for (label, errors) in [
        ("sparse correspondences", collect(|e| &e.plain)),
        (
            "sparse correspondences, flips allowed",
            collect(|e| &e.flips_allowed),
        ),
        (
            "sparse points through the dense map",
            collect(|e| &e.refined_plain),
        ),
        (
            "sparse points through the dense map, flips allowed",
            collect(|e| &e.refined_flips_allowed),
        ),
    ] {
        if errors.is_empty() {
            continue;
        }
        writeln!(
            report,
            "\n{label}: {} matches, mean error {:.4}, within 0.05 / 0.1 / 0.25: {:.1}% / {:.1}% / {:.1}%",
            errors.len(),
            errors.iter().sum::<f64>() / errors.len() as f64,
            100.0 * within(&errors, 0.05),
            100.0 * within(&errors, 0.1),
            100.0 * within(&errors, 0.25)
        )?;
    }
    print!("{report}");
    write_atomically(&args.out.join("summary.md"), report.as_bytes())?;
    let mut tsv = Vec::new();
    write_pair_tsv(&mut tsv, runs.iter().map(|r| (&r.pair, &r.evaluation)))?;
    write_atomically(&args.out.join("pairs.tsv"), &tsv)?;
    let mut sample_tsv = Vec::new();
    write_sample_tsv(
        &mut sample_tsv,
        runs.iter().map(|r| (&r.pair, &r.evaluation)),
    )?;
    write_atomically(&args.out.join("samples.tsv"), &sample_tsv)?;
    let mut run_tsv = String::from(
        "source\ttarget\tseconds\torientation_score\treflected_correspondences\tfrom_extremities\theat_kernel_energy\tsparse_within_0.1\tsparse_within_0.1_flips_allowed\trefined_within_0.1\trefined_within_0.1_flips_allowed\treflection\trotated\tuntwisted\torientation_fitted\truns\tseed\tfront_back_turned\tsparse_orientation_agreement\ttear_repaired_vertices\textremity_swapped\textremity_energy\n",
    );
    for r in &runs {
        // Empty fields for pairs without vertex-level truth.
        let fractions = r.sparse_errors.as_ref().map_or_else(
            || "\t\t\t".to_owned(),
            |e| {
                [
                    &e.plain,
                    &e.flips_allowed,
                    &e.refined_plain,
                    &e.refined_flips_allowed,
                ]
                .map(|errors| format!("{:.4}", within(errors, 0.1)))
                .join("\t")
            },
        );
        writeln!(
            run_tsv,
            "{}\t{}\t{:.3}\t{:.4}\t{}\t{}\t{:.4}\t{fractions}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{:.4}",
            r.pair.source,
            r.pair.target,
            r.seconds,
            r.orientation_score,
            r.reflected_correspondences,
            r.origin.from_extremities(),
            r.heat_kernel_energy,
            r.reflection,
            r.origin == MapOrigin::RotationCheck,
            r.origin == MapOrigin::TwistCheck,
            r.origin == MapOrigin::OrientationFit,
            r.runs,
            r.seed,
            r.origin == MapOrigin::FrontBackCheck,
            r.sparse_orientation_agreement
                .map_or_else(String::new, |a| format!("{a:.4}")),
            r.tear_repaired_vertices,
            r.origin == MapOrigin::ExtremitySwap,
            r.extremity_energy
        )?;
    }
    write_atomically(&args.out.join("runs.tsv"), run_tsv.as_bytes())?;
    let curves: Vec<(String, Vec<(f64, f64)>)> = rows
        .iter()
        .map(|r| (r.label.clone(), r.plain.cumulative_curve.clone()))
        .collect();
    plot_cumulative_curves(
        &args.out.join("curves.png"),
        &format!("{} (plain error)", args.set),
        &curves,
    )?;
    let reflected: Vec<(String, Vec<(f64, f64)>)> = rows
        .iter()
        .filter_map(|r| {
            Some((
                r.label.clone(),
                r.reflected.as_ref()?.cumulative_curve.clone(),
            ))
        })
        .collect();
    plot_cumulative_curves(
        &args.out.join("curves-reflected.png"),
        &format!("{} (reflection allowed)", args.set),
        &reflected,
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use shape_corr::benchmark::{Dataset, ModelRef};

    fn shrec_pair(class: &str, source: u32, target: u32) -> ModelPair {
        let model = |id| ModelRef {
            dataset: Dataset::Shrec,
            class: class.to_owned(),
            id,
        };
        ModelPair {
            source: model(source),
            target: model(target),
        }
    }

    #[test]
    fn a_pair_keeps_its_position_in_every_selection() {
        let pairs = vec![
            shrec_pair("5", 81, 82),
            shrec_pair("9", 161, 162),
            shrec_pair("5", 83, 84),
            shrec_pair("9", 163, 164),
            shrec_pair("5", 85, 86),
        ];
        let all = select_pairs(&pairs, None, 0, usize::MAX);
        assert_eq!(all.len(), 5);
        assert!(
            all.iter()
                .enumerate()
                .all(|(k, (position, _))| *position == k)
        );
        // Skipping does not renumber: the pair of --skip 3 --limit 1 is the
        // fourth of the whole run, with the fourth's position.
        assert_eq!(select_pairs(&pairs, None, 3, 1), vec![all[3].clone()]);
        // Positions count within the class (SHREC runs one class at a time).
        let ants = select_pairs(&pairs, Some("ant"), 0, usize::MAX);
        let positions: Vec<usize> = ants.iter().map(|(p, _)| *p).collect();
        assert_eq!(positions, [0, 1, 2]);
        assert_eq!(ants[2].1, pairs[4]);
        assert_eq!(select_pairs(&pairs, Some("ant"), 1, 5), ants[1..].to_vec());
    }

    /// A `--config` file keeps the set's pair kind unless it names one.
    #[test]
    fn config_files_that_name_the_pair_kind() {
        assert!(names_pair_kind("pair_kind = \"near-isometric\"\n").unwrap());
        assert!(!names_pair_kind("restarts = 1\n[dense]\npair_kind_note = 1\n").unwrap());
        assert!(names_pair_kind("pair_kind = [").is_err());
    }

    /// The set configurations of `bench/configs` are valid, set what their
    /// comments say, and leave the pair kind to the set.
    #[test]
    fn the_set_configurations_are_valid() {
        let load = |text: &str| {
            assert!(!names_pair_kind(text).unwrap());
            let config: shape_corr::MatchConfig = toml::from_str(text).unwrap();
            config.validate().unwrap();
            config
        };
        let defaults = shape_corr::MatchConfig::default();
        let animals = load(include_str!("../../bench/configs/animals.toml"));
        assert_eq!(animals.feature_points, 40);
        assert!(!animals.dense.nonisometric_extremities);
        assert_eq!(animals.restart_choice, defaults.restart_choice);
        assert!(animals.dense.extremity_swap && defaults.dense.extremity_swap);
        assert_eq!(animals.dense.extremity_swap_rounds, 2);
        let shrec = load(include_str!("../../bench/configs/shrec.toml"));
        assert_eq!(shrec.feature_points, 40);
        assert!(!shrec.dense.extremity_swap);
        assert_eq!(
            shape_corr::MatchConfig {
                feature_points: defaults.feature_points,
                dense: shape_corr::DenseConfig {
                    extremity_swap: defaults.dense.extremity_swap,
                    ..shrec.dense
                },
                ..shrec
            },
            defaults
        );
        let scape = load(include_str!("../../bench/configs/scape.toml"));
        assert_eq!(scape.refinement_anchor_scale, 0.3);
        assert_eq!(
            shape_corr::MatchConfig {
                refinement_anchor_scale: 0.0,
                ..scape
            },
            defaults
        );
    }
}
