//! `shapematch bench` on the real benchmark (one SCAPE pair), when `SCB_DIR`
//! points at it; skipped with a message otherwise.

use std::path::PathBuf;
use std::process::Command;

#[test]
fn bench_runs_one_scape_pair_and_writes_its_outputs() {
    let Some(scb) = std::env::var_os("SCB_DIR") else {
        println!("SCB_DIR is not set: skipping the bench command on the real benchmark");
        return;
    };
    let out: PathBuf =
        std::env::temp_dir().join(format!("shapematch-bench-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let output = Command::new(env!("CARGO_BIN_EXE_shapematch"))
        .args([
            "bench", "--set", "scape", "--limit", "1", "--quiet", "--scb",
        ])
        .arg(&scb)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "bench failed: {stderr}");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert_eq!(stdout, summary, "stdout is the summary");
    assert!(
        summary.starts_with("set scape: 1 pairs evaluated"),
        "{summary}"
    );
    assert!(summary.contains("| shape-corr (ours) | 1 |"), "{summary}");
    assert!(
        summary.contains("| Blended Intrinsic Maps | 1 |"),
        "{summary}"
    );
    assert!(
        summary.contains("\nsparse correspondences: 30 matches"),
        "{summary}"
    );
    assert!(
        summary.contains("\nsparse correspondences, flips allowed: 30 matches"),
        "{summary}"
    );
    assert!(
        summary.contains("\nsparse points through the dense map, flips allowed: 30 matches"),
        "{summary}"
    );

    let pairs = std::fs::read_to_string(out.join("pairs.tsv")).unwrap();
    let lines: Vec<&str> = pairs.lines().collect();
    assert_eq!(lines.len(), 2, "{pairs}");
    let fields: Vec<&str> = lines[1].split('\t').collect();
    assert_eq!(&fields[..3], ["mesh000", "mesh037", "1024"]);
    let mean: f64 = fields[3].parse().unwrap();
    // A pair the matcher gets right (0.03 in the documented runs): a gross
    // regression of the pipeline shows here.
    assert!(mean < 0.1, "mean error {mean}");

    // One line per evaluated sample, whose errors average to the pair's mean.
    let samples = std::fs::read_to_string(out.join("samples.tsv")).unwrap();
    let sample_lines: Vec<&str> = samples.lines().collect();
    assert_eq!(
        sample_lines[0],
        "source\ttarget\tsample\tsource_vertex\terror"
    );
    assert_eq!(sample_lines.len(), 1 + 1024);
    let errors: Vec<f64> = sample_lines[1..]
        .iter()
        .map(|line| line.rsplit('\t').next().unwrap().parse().unwrap())
        .collect();
    let sample_mean = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!((sample_mean - mean).abs() < 1e-5, "{sample_mean} vs {mean}");

    let runs = std::fs::read_to_string(out.join("runs.tsv")).unwrap();
    assert_eq!(
        runs.lines().next(),
        Some(
            "source\ttarget\tseconds\torientation_score\treflected_correspondences\tfrom_extremities\theat_kernel_energy\tsparse_within_0.1\tsparse_within_0.1_flips_allowed\trefined_within_0.1\trefined_within_0.1_flips_allowed\treflection\trotated\tuntwisted\torientation_fitted\truns\tseed\tfront_back_turned\tsparse_orientation_agreement\ttear_repaired_vertices\textremity_swapped\textremity_energy"
        )
    );
    // SCAPE pairs share a numbering: all four sparse fractions are filled in.
    let row: Vec<&str> = runs.lines().nth(1).unwrap().split('\t').collect();
    for field in &row[7..11] {
        let fraction: f64 = field.parse().unwrap();
        assert!((0.0..=1.0).contains(&fraction), "{row:?}");
    }
    assert!(["target", "source", "-"].contains(&row[11]), "{row:?}");
    assert!(["true", "false"].contains(&row[12]), "{row:?}");
    assert_eq!(row.len(), 22, "{row:?}");
    let agreement: f64 = row[18].parse().unwrap();
    assert!((-1.0..=1.0).contains(&agreement), "{row:?}");
    // A SCAPE pair is near-isometric: the tear repair and the extremity
    // swap do not run.
    assert_eq!(row[19], "0", "{row:?}");
    assert_eq!(row[20], "false", "{row:?}");
    let extremity_energy: f64 = row[21].parse().unwrap();
    assert!(extremity_energy > 0.0, "{row:?}");
    assert_eq!(runs.lines().count(), 2);
    for image in ["curves.png", "curves-reflected.png"] {
        let bytes = std::fs::read(out.join(image)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{image} is not a PNG");
    }
    std::fs::remove_dir_all(&out).unwrap();
}
