//! `shapematch profile`: seconds per pipeline stage and peak memory on two
//! generated poses of the articulated figure, for a list of vertex counts.

use super::output::{ConfigArgs, vertex_shuffle};
use clap::Args;
use shape_corr::{MatchConfig, Matcher};
use shape_features::{
    ARTICULATED_JOINTS, EdgeGeodesics, MeshFormat, TriMesh, articulated_figure_from,
    geodesic_sphere, off_bytes, parse_mesh,
};
use std::path::Path;
use std::time::Instant;

/// Arguments of `shapematch profile`.
#[derive(Debug, Args)]
pub struct ProfileArgs {
    /// Approximate vertex counts of the generated figures (comma-separated);
    /// each is rounded to the nearest geodesic sphere, `10 f^2 + 2` vertices.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "5000,12500,25000,50000,100000"
    )]
    pub sizes: Vec<usize>,
    /// Runs per size; every column is the median over the runs.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=50))]
    pub repeats: u32,
    #[command(flatten)]
    pub parameters: ConfigArgs,
    /// Also print every run as one JSON line on stderr.
    #[arg(long)]
    pub verbose: bool,
}

/// Joint angles of the two poses (radians), as in `shapematch demo`.
const SOURCE_POSE: [f64; ARTICULATED_JOINTS] = [0.0; ARTICULATED_JOINTS];
const TARGET_POSE: [f64; ARTICULATED_JOINTS] = [0.8, -0.7, 0.6, 0.7, -0.5];

/// Source vertices whose dense-map error is measured (evenly strided).
const ERROR_SAMPLES: usize = 200;

/// The columns of the table: name and how to read one run's value.
const COLUMNS: [&str; 14] = [
    "load",
    "spectrum",
    "features",
    "geodesics",
    "priors",
    "prepare",
    "tensor",
    "power",
    "hungarian",
    "trilateration",
    "sparse",
    "dense",
    "total",
    "peak MiB",
];

/// One run at one size: the values of [`COLUMNS`] and the dense map.
struct Run {
    values: [f64; COLUMNS.len()],
    p2p_12: Vec<usize>,
}

/// Resets the kernel's peak resident set size of this process (Linux 4.0+);
/// false where that is not possible.
fn reset_peak_memory() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// Peak resident set size (VmHWM) of this process in MiB, if known.
fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Mean normalised geodesic error of `p2p_12` (source to shuffled target)
/// over evenly strided source vertices.
fn dense_error(target: &TriMesh, p2p_12: &[usize], new_of_old: &[usize]) -> anyhow::Result<f64> {
    let stride = (p2p_12.len() / ERROR_SAMPLES).max(1);
    let sources: Vec<usize> = (0..p2p_12.len()).step_by(stride).collect();
    let truths: Vec<usize> = sources.iter().map(|&v| new_of_old[v]).collect();
    let fields = EdgeGeodesics::new(target).distances_from_each(&truths)?;
    let sqrt_area = target.area().sqrt();
    let total: f64 = sources
        .iter()
        .zip(&fields)
        .map(|(&v, field)| field[p2p_12[v]] / sqrt_area)
        .sum();
    Ok(total / sources.len() as f64)
}

/// One end-to-end run from OFF bytes to the dense map.
fn run_once(config: &MatchConfig, source_off: &[u8], target_off: &[u8]) -> anyhow::Result<Run> {
    let start = Instant::now();
    let (source, target) = rayon::join(
        || parse_mesh(source_off, MeshFormat::Off, Path::new("source.off")),
        || parse_mesh(target_off, MeshFormat::Off, Path::new("target.off")),
    );
    let (source, target) = (source?.mesh, target?.mesh);
    let load = start.elapsed().as_secs_f64();
    let matcher = Matcher::new(config.clone())?;
    let clock = Instant::now();
    let (s, t) = rayon::join(
        || matcher.prepare_source(&source),
        || matcher.prepare_target(&target),
    );
    let (s, t) = (s?, t?);
    let prepare = clock.elapsed().as_secs_f64();
    let clock = Instant::now();
    let sparse = matcher.match_prepared(&s, &t)?;
    let matching = clock.elapsed().as_secs_f64();
    let clock = Instant::now();
    let dense = matcher.dense_map(&s, &t, &sparse)?;
    let dense_seconds = clock.elapsed().as_secs_f64();
    let total = start.elapsed().as_secs_f64();
    let (a, b) = (s.timings, t.timings);
    let m = sparse.timings;
    Ok(Run {
        values: [
            load,
            a.spectrum.max(b.spectrum),
            a.feature_points.max(b.feature_points),
            a.geodesics.max(b.geodesics),
            a.priors.max(b.priors),
            prepare,
            m.tensor,
            m.power_iteration,
            m.assignment,
            m.refinement,
            load + prepare + matching,
            dense_seconds,
            total,
            peak_memory_mib().unwrap_or(f64::NAN),
        ],
        p2p_12: dense.p2p_12,
    })
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Runs `shapematch profile`.
pub fn run(args: &ProfileArgs) -> anyhow::Result<()> {
    let config = args.parameters.load()?;
    let resettable = reset_peak_memory();
    println!("| vertices | {} | dense error |", COLUMNS.join(" | "));
    println!("|---:|{}---:|", "---:|".repeat(COLUMNS.len()));
    for &size in &args.sizes {
        let frequency = (((size.max(12) - 2) as f64 / 10.0).sqrt().round() as usize).max(1);
        let sphere = geodesic_sphere(frequency);
        let source = articulated_figure_from(&sphere, SOURCE_POSE);
        let posed = articulated_figure_from(&sphere, TARGET_POSE);
        let new_of_old = vertex_shuffle(posed.n_vertices(), config.seed);
        let target = posed.permute_vertices(&new_of_old);
        let (source_off, target_off) = (off_bytes(&source), off_bytes(&target));
        drop((sphere, posed));
        let mut values: Vec<[f64; COLUMNS.len()]> = Vec::new();
        let mut errors = Vec::new();
        for repeat in 0..args.repeats {
            reset_peak_memory();
            let run = run_once(&config, &source_off, &target_off)?;
            // Measured after the peak memory was read.
            errors.push(dense_error(&target, &run.p2p_12, &new_of_old)?);
            if args.verbose {
                let seconds: serde_json::Map<String, serde_json::Value> = COLUMNS
                    .iter()
                    .zip(run.values)
                    .map(|(c, v)| ((*c).to_owned(), v.into()))
                    .collect();
                eprintln!(
                    "{}",
                    serde_json::json!({
                        "vertices": source.n_vertices(),
                        "repeat": repeat,
                        "values": seconds,
                        "dense_error": errors.last(),
                    })
                );
            }
            values.push(run.values);
        }
        let cells: Vec<String> = (0..COLUMNS.len())
            .map(|c| {
                let m = median(&mut values.iter().map(|v| v[c]).collect::<Vec<_>>());
                match (COLUMNS[c], resettable) {
                    ("peak MiB", true) => format!("{m:.0}"),
                    ("peak MiB", false) => format!("{m:.0} (cumulative)"),
                    _ => format!("{m:.3}"),
                }
            })
            .collect();
        println!(
            "| {} | {} | {:.4} |",
            source.n_vertices(),
            cells.join(" | "),
            median(&mut errors)
        );
    }
    Ok(())
}
