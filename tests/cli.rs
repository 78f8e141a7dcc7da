//! `shapematch features` and `shapematch match` run as a program: outputs on
//! generated meshes, and every kind of bad input failing with exit code 1, a
//! one-line message naming the file and no output left behind; usage errors
//! exit with 2.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

use shape_features::{PlyEncoding, TriMesh, icosphere, write_off, write_ply};

/// A fresh, empty directory under the system's temporary directory.
fn scratch_dir(name: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "shapematch-cli-{name}-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn shapematch(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shapematch"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Every path under `dir` (hidden temporaries included), relative to it.
fn listing(dir: &Path) -> BTreeSet<PathBuf> {
    let mut found = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path.clone());
            }
            found.insert(path.strip_prefix(dir).unwrap().to_path_buf());
        }
    }
    found
}

/// Runs `args` in `dir` and checks the failure contract: exit code 1, one
/// line on stderr containing every string of `expected`, and no file or
/// directory created in `dir`.
fn assert_fails(dir: &Path, args: &[&str], expected: &[&str]) {
    let before = listing(dir);
    let output = shapematch(dir, args);
    let message = stderr(&output);
    assert_eq!(output.status.code(), Some(1), "{args:?}: {message}");
    assert_eq!(message.lines().count(), 1, "{args:?}: {message}");
    for text in expected {
        assert!(
            message.contains(text),
            "{args:?}: `{text}` not in {message}"
        );
    }
    assert!(output.stdout.is_empty(), "{args:?}");
    assert_eq!(listing(dir), before, "{args:?} left files behind");
}

/// An icosphere with a small second sphere beside it (two components).
fn two_spheres() -> (TriMesh, usize) {
    let big = icosphere(3);
    let small = icosphere(1)
        .map_vertices(|p| [0.2 * p[0] + 3.0, 0.2 * p[1], 0.2 * p[2]])
        .unwrap();
    let n = big.n_vertices();
    let mut vertices = small.vertices().to_vec();
    vertices.extend_from_slice(big.vertices());
    let offset = small.n_vertices();
    let mut faces = small.faces().to_vec();
    faces.extend(big.faces().iter().map(|f| f.map(|v| v + offset)));
    (TriMesh::new(vertices, faces).unwrap(), n)
}

/// Parses the lines of a file that are not `#` comments.
fn data_lines(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(str::to_owned)
        .collect()
}

#[test]
fn features_writes_eigenvalues_hks_and_feature_points() {
    let dir = scratch_dir("features");
    let (mesh, n_big) = two_spheres();
    let n_small = mesh.n_vertices() - n_big;
    // 16 faces of the big sphere (after the small one's 80) turned over.
    let turned: Vec<usize> = (0..16).map(|k| 80 + 10 * k).collect();
    let mesh = mesh.with_faces_reversed(&turned);
    write_ply(
        dir.join("spheres.ply"),
        &mesh,
        PlyEncoding::BinaryLittleEndian,
        None,
    )
    .unwrap();
    let output = shapematch(
        &dir,
        &["features", "spheres.ply", "--out", "out/f", "--k", "20"],
    );
    assert!(output.status.success(), "{}", stderr(&output));
    // stderr is not a terminal here: one plain line per long stage.
    let progress = stderr(&output);
    assert_eq!(progress.lines().count(), 1, "{progress}");
    assert!(progress.starts_with("shapematch features: "), "{progress}");
    let summary: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(summary["vertices"], mesh.n_vertices());
    assert_eq!(summary["faces"], mesh.n_faces());
    assert_eq!(summary["components"], 2);
    assert_eq!(summary["largest_component_vertices"], n_big);
    assert_eq!(summary["boundary_loops"], 0);
    assert_eq!(summary["non_manifold_edges"], 0);
    assert_eq!(summary["reoriented_faces"], turned.len());
    assert_eq!(summary["eigenpairs"], 20);
    assert!((summary["area"].as_f64().unwrap() - mesh.area()).abs() < 1e-9 * mesh.area());
    assert!(summary["seconds"]["spectrum"].as_f64().unwrap() >= 0.0);
    let out = dir.join("out/f");
    assert_eq!(
        listing(&out),
        ["eigenvalues.tsv", "feature_points.tsv", "hks.tsv"]
            .map(PathBuf::from)
            .into()
    );

    // 20 ascending eigenvalues of the unit sphere's largest component: 0,
    // then the l = 1 cluster near l(l+1) = 2.
    let eigenvalues: Vec<f64> = data_lines(&out.join("eigenvalues.tsv"))
        .iter()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(eigenvalues.len(), 20);
    assert!(eigenvalues.windows(2).all(|w| w[0] <= w[1]));
    assert!(eigenvalues[0].abs() < 1e-8);
    assert!((eigenvalues[1] - 2.0).abs() < 0.1, "{}", eigenvalues[1]);

    // One HKS value per input vertex; the small sphere (input ids
    // 0..n_small) is outside the largest component, so nan there.
    let hks_text = std::fs::read_to_string(out.join("hks.tsv")).unwrap();
    let header = hks_text.lines().next().unwrap();
    assert!(
        header.starts_with("# ") && header.contains("t = "),
        "{header}"
    );
    let t: f64 = header
        .split("t = ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((t - summary["hks_time"].as_f64().unwrap()).abs() <= 1e-8 * t);
    let hks: Vec<f64> = data_lines(&out.join("hks.tsv"))
        .iter()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(hks.len(), mesh.n_vertices());
    assert!(hks[..n_small].iter().all(|h| h.is_nan()));
    assert!(hks[n_small..].iter().all(|h| h.is_finite() && *h > 0.0));

    // Feature points: distinct input ids of the big sphere.
    let points_text = std::fs::read_to_string(out.join("feature_points.tsv")).unwrap();
    assert!(points_text.starts_with('#'));
    let points: Vec<usize> = data_lines(&out.join("feature_points.tsv"))
        .iter()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(points.len(), 30);
    assert_eq!(summary["feature_points"], 30);
    assert!(summary["hks_maxima"].as_u64().unwrap() <= 30);
    assert!(
        points
            .iter()
            .all(|&v| (n_small..mesh.n_vertices()).contains(&v))
    );
    assert_eq!(points.iter().collect::<BTreeSet<_>>().len(), points.len());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A small, fast configuration.
const FAST_CONFIG: &str = "eigenpairs = 20\nfeature_points = 12\nprior_samples = 400\n\
                           esf_samples = 400\nnearest_triangles = 60\n";

#[test]
fn match_writes_sparse_correspondences_map_and_summary() {
    let dir = scratch_dir("match");
    let source = icosphere(3);
    let (c, s) = (0.6_f64.cos(), 0.6_f64.sin());
    // Rotated, with five faces turned over (the summary counts them).
    let target = source
        .map_vertices(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]])
        .unwrap()
        .with_faces_reversed(&[1, 2, 3, 4, 5]);
    let n = source.n_vertices();
    write_off(dir.join("source.off"), &source).unwrap();
    write_ply(dir.join("target.ply"), &target, PlyEncoding::Ascii, None).unwrap();
    std::fs::write(dir.join("fast.toml"), FAST_CONFIG).unwrap();
    let output = shapematch(
        &dir,
        &[
            "match",
            "source.off",
            "target.ply",
            "--config",
            "fast.toml",
            "--out-sparse",
            "corr.tsv",
            "--out-map",
            "map.txt",
            "--quiet",
        ],
    );
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(output.stderr.is_empty(), "--quiet: {}", stderr(&output));
    let summary: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(summary["source_vertices"], n);
    assert_eq!(summary["target_vertices"], n);
    assert_eq!(summary["source_reoriented_faces"], 0);
    assert_eq!(summary["target_reoriented_faces"], 5);

    let text = std::fs::read_to_string(dir.join("corr.tsv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("# src_vertex\ttgt_vertex\tconfidence"));
    let mut sources = BTreeSet::new();
    let mut count = 0;
    for line in lines {
        let fields: Vec<&str> = line.split('\t').collect();
        assert_eq!(fields.len(), 3, "{line}");
        let (src, tgt): (usize, usize) = (fields[0].parse().unwrap(), fields[1].parse().unwrap());
        let confidence: f64 = fields[2].parse().unwrap();
        assert!(src < n && tgt < n, "{line}");
        assert!(confidence > 0.0 && confidence <= 1.0, "{line}");
        assert!(sources.insert(src), "source vertex {src} matched twice");
        count += 1;
    }
    assert!(
        (1..=12).contains(&count),
        "{count} correspondences for 12 feature points"
    );
    assert_eq!(summary["correspondences"], count);
    let agreement = &summary["sparse_orientation_agreement"];
    if count >= 3 {
        let value = agreement
            .as_f64()
            .expect("a number for three or more matches");
        assert!((-1.0..=1.0).contains(&value), "{value}");
    } else {
        assert!(agreement.is_null(), "{agreement}");
    }

    let map: Vec<usize> = data_lines(&dir.join("map.txt"))
        .iter()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(map.len(), n);
    assert!(map.iter().all(|&w| w < n));
    let names: BTreeSet<PathBuf> = [
        "corr.tsv",
        "fast.toml",
        "map.txt",
        "source.off",
        "target.ply",
    ]
    .map(PathBuf::from)
    .into();
    assert_eq!(listing(&dir), names, "no temporary left behind");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_mesh_files_fail_with_one_line_naming_the_file() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/bad");
    let expected = std::fs::read_to_string(data.join("EXPECTED.txt")).unwrap();
    let dir = scratch_dir("bad-mesh");
    write_off(dir.join("good.off"), &icosphere(2)).unwrap();
    let mut checked = 0;
    for line in expected.lines().filter(|l| !l.starts_with('#')) {
        let (name, message) = line.split_once('\t').unwrap();
        let path = data.join(name);
        let path = path.to_str().unwrap();
        assert_fails(&dir, &["features", path, "--out", "out"], &[name, message]);
        // Source or target of a match: nothing written either.
        assert_fails(
            &dir,
            &[
                "match",
                "good.off",
                path,
                "--out-sparse",
                "corr.tsv",
                "--quiet",
            ],
            &[name, message],
        );
        checked += 1;
    }
    assert!(checked >= 30, "{checked}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unreadable_and_unusable_inputs_fail_with_one_line() {
    let dir = scratch_dir("unusable");
    let cube = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/cube.off");
    let cube = cube.to_str().unwrap();
    write_off(dir.join("good.off"), &icosphere(2)).unwrap();
    std::fs::create_dir(dir.join("folder.off")).unwrap();
    std::fs::write(dir.join("mesh.stl"), "solid x\n").unwrap();
    std::fs::write(dir.join("binary.off"), [0xff, 0xfe, 0x00, 0x01]).unwrap();
    std::fs::write(dir.join("file"), "").unwrap();
    for (args, expected) in [
        (
            vec!["features", "missing.off", "--out", "out"],
            vec!["missing.off", "No such file"],
        ),
        (
            vec!["features", "folder.off", "--out", "out"],
            vec!["folder.off"],
        ),
        (
            vec!["features", "mesh.stl", "--out", "out"],
            vec!["mesh.stl", "unsupported"],
        ),
        (
            vec!["features", "binary.off", "--out", "out"],
            vec!["binary.off"],
        ),
        // The cube has 8 vertices: fewer than the feature points and
        // eigenpairs need (--quiet: the failure comes after a progress line).
        (
            vec!["features", cube, "--out", "out", "--quiet"],
            vec!["cube.off", "8 vertices, fewer than"],
        ),
        // The directories a failed run created are removed again.
        (
            vec!["features", cube, "--out", "new/nested/out", "--quiet"],
            vec!["cube.off", "8 vertices, fewer than"],
        ),
        (
            vec![
                "match",
                cube,
                "good.off",
                "--out-sparse",
                "c.tsv",
                "--quiet",
            ],
            vec!["cube.off", "8 vertices, fewer than"],
        ),
        (
            vec![
                "match",
                "good.off",
                cube,
                "--out-sparse",
                "c.tsv",
                "--quiet",
            ],
            vec!["cube.off", "target mesh has 8 vertices"],
        ),
        // Outputs that cannot be written fail before any computation.
        (
            vec!["features", "good.off", "--out", "file/sub"],
            vec!["file/sub", "cannot create directory"],
        ),
        (
            vec![
                "match",
                "good.off",
                "good.off",
                "--out-sparse",
                "nowhere/c.tsv",
            ],
            vec!["nowhere/c.tsv", "cannot write"],
        ),
        (
            vec!["match", "good.off", "good.off", "--out-map", "folder.off"],
            vec!["folder.off", "is a directory"],
        ),
        (
            vec!["match", "good.off", "missing.off", "--out-map", "m.txt"],
            vec!["missing.off"],
        ),
    ] {
        assert_fails(&dir, &args, &expected);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_configurations_fail_with_one_line_naming_the_config() {
    let dir = scratch_dir("bad-config");
    write_off(dir.join("good.off"), &icosphere(2)).unwrap();
    for (name, text, expected) in [
        (
            "unknown.toml",
            "eigenpairs = 20\nfoo = 1\n",
            "line 2: unknown field `foo`",
        ),
        (
            "type.toml",
            "eigenpairs = \"many\"\n",
            "line 1: invalid type: string",
        ),
        ("negative.toml", "seed = -3\n", "line 1:"),
        ("syntax.toml", "[dense\nk_final = 3\n", "line 1:"),
        (
            "nested.toml",
            "[dense]\nk_final = 1.5\n",
            "line 2: invalid type",
        ),
        (
            "small.toml",
            "feature_points = 1\n",
            "feature_points must be between 3 and 200",
        ),
        (
            "weights.toml",
            "prior_weight = -1.0\n",
            "must be non-negative",
        ),
        (
            "kind.toml",
            "pair_kind = \"similar\"\n",
            "unknown variant `similar`",
        ),
    ] {
        std::fs::write(dir.join(name), text).unwrap();
        for command in ["features", "match"] {
            let mut args = vec![command, "good.off"];
            if command == "match" {
                args.extend(["good.off", "--out-sparse", "c.tsv"]);
            } else {
                args.extend(["--out", "out"]);
            }
            args.extend(["--config", name]);
            assert_fails(&dir, &args, &[name, expected]);
        }
    }
    assert_fails(
        &dir,
        &[
            "features",
            "good.off",
            "--out",
            "out",
            "--config",
            "none.toml",
        ],
        &["none.toml", "cannot read"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn usage_errors_exit_with_2() {
    let dir = scratch_dir("usage");
    for args in [
        vec![],
        vec!["features"],
        vec!["features", "a.off"],
        vec!["features", "a.off", "--out", "o", "--k", "1"],
        vec!["features", "a.off", "--out", "o", "--k", "lots"],
        vec!["match", "a.off"],
        vec!["match", "a.off", "b.off", "--bogus"],
        vec!["frobnicate"],
    ] {
        let output = shapematch(&dir, &args);
        assert_eq!(
            output.status.code(),
            Some(2),
            "{args:?}: {}",
            stderr(&output)
        );
        assert!(!stderr(&output).is_empty());
    }
    assert!(listing(&dir).is_empty());
    std::fs::remove_dir_all(&dir).unwrap();
}
