//! Tests of the benchmark module: parsers on in-line text in the real
//! formats, evaluation on generated meshes against brute force, summary
//! arithmetic, plotting, and (when `SCB_DIR` points at the benchmark folder)
//! checks on the real benchmark.

// The numbers below are written as the benchmark's files print them.
#![allow(clippy::unreadable_literal)]

use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use shape_corr::benchmark::{
    BenchmarkError, BenchmarkSet, CURVE_PLOT_SIZE, DEFAULT_CURVE_POINTS, Dataset, EvaluationParams,
    GroundTruth, LandmarkSymmetry, Method, MethodSummary, ModelPair, ModelRef, PairEvaluation,
    PairEvaluator, ReflectedEvaluation, Scb, SetSummary, SkipReason, evaluate_pair,
    format_summary_table, parse_landmark_ids, parse_query, parse_stored_result, parse_symmetry,
    plot_cumulative_curves, summarize_stored, summarize_stored_methods, write_pair_tsv,
};
use shape_features::{EdgeGeodesics, TriMesh, grid, icosphere};

fn name(s: &str) -> &Path {
    Path::new(s)
}

fn parse_line(err: &BenchmarkError) -> usize {
    match err {
        BenchmarkError::Parse { line, .. } => *line,
        other => panic!("expected a parse error, got {other}"),
    }
}

// ---------------------------------------------------------------- parsers

#[test]
fn query_parses_pairs_in_order_with_the_naming_rules() {
    // The layout of Results/Corr_Humans.query: 3 lines per model, 2 models per pair.
    let text = "TOSCA\nmichael\n0\nSCAPE\n1\n30\nSHREC\n1\n10\nSCAPE\n1\n27\n\nTOSCA\ncat\n0\nSHREC\n20\n4\n";
    let pairs = parse_query(text, name("Corr_Humans.query")).unwrap();
    let names: Vec<(String, String)> = pairs
        .iter()
        .map(|p| (p.source.name(), p.target.name()))
        .collect();
    assert_eq!(
        names,
        [
            ("michael0".to_string(), "mesh030".to_string()),
            ("10".to_string(), "mesh027".to_string()),
            ("cat0".to_string(), "384".to_string()),
        ]
    );
    assert_eq!(pairs[0].source.dataset, Dataset::Tosca);
    assert_eq!(pairs[0].source.class, "michael");
    assert_eq!(
        pairs[1].result_file_name(Method::BestConf),
        "BenchResult_BestConf_10_to_mesh027.txt"
    );
    assert_eq!(
        pairs[2].target.mesh_path(),
        Path::new("Data/watertight_shrec07/Meshes/384.off")
    );
    assert_eq!(
        pairs[2].target.landmark_path(),
        Path::new("Data/watertight_shrec07/Corrs/384.vts")
    );
    assert_eq!(
        pairs[2].target.symmetry_path(),
        Path::new("Data/watertight_shrec07/Corrs/20.sym.info")
    );
    assert_eq!(
        pairs[0].target.landmark_path(),
        Path::new("Data/SCAPE/Corrs/1.pid")
    );
    assert!(!pairs[0].shares_numbering());
}

#[test]
fn query_errors_name_the_line() {
    let odd = "SCAPE\n1\n0\nSCAPE\n1\n1\nSCAPE\n1\n2\n";
    assert_eq!(parse_line(&parse_query(odd, name("q")).unwrap_err()), 7);
    let incomplete = "SCAPE\n1\n0\nSCAPE\n1\n";
    assert_eq!(
        parse_line(&parse_query(incomplete, name("q")).unwrap_err()),
        4
    );
    let unknown = "SCAPE\n1\n0\nFAUST\n1\n1\n";
    let err = parse_query(unknown, name("q")).unwrap_err();
    assert_eq!(parse_line(&err), 4);
    assert!(err.to_string().starts_with("q:4: unknown dataset"), "{err}");
    let bad_id = "SCAPE\n1\nx\nSCAPE\n1\n1\n";
    assert_eq!(parse_line(&parse_query(bad_id, name("q")).unwrap_err()), 3);
    let shrec_id = "SHREC\n1\n21\nSHREC\n1\n1\n";
    assert_eq!(
        parse_line(&parse_query(shrec_id, name("q")).unwrap_err()),
        3
    );
    let shrec_class = "SHREC\nhuman\n1\nSHREC\n1\n1\n";
    assert_eq!(
        parse_line(&parse_query(shrec_class, name("q")).unwrap_err()),
        2
    );
    assert!(parse_query("", name("q")).unwrap().is_empty());
}

#[test]
fn landmarks_and_symmetry_parse_the_real_layouts() {
    // .pid: id then three unused numbers; .vts: id x y z with column padding.
    let pid = "361 0 0 0\n459 0 0 0\n335 0 0 0\n";
    assert_eq!(
        parse_landmark_ids(pid, name("1.pid")).unwrap(),
        [361, 459, 335]
    );
    let vts = "  1836     0.172326     0.114202      -0.9722\n  2270    -0.177461     0.114153      -0.9722\n";
    assert_eq!(
        parse_landmark_ids(vts, name("1.vts")).unwrap(),
        [1836, 2270]
    );
    let err = parse_landmark_ids("1 0 0 0\n-3 0 0 0\n", name("x.pid")).unwrap_err();
    assert_eq!(parse_line(&err), 2);

    // The TOSCA cat layout: pairs, a blank line, lone indices, trailing spaces.
    let sym = "2 3\n4 10\n5 11\n6 8\n7 9\n15 16\n17 18\n19 20\n\n0\n1\n12\n13\n14\n\n";
    let s = parse_symmetry(sym, name("cat.sym.info"), 21).unwrap();
    assert_eq!(s.len(), 21);
    assert_eq!((s.partner(2), s.partner(3), s.partner(10)), (3, 2, 4));
    assert_eq!((s.partner(0), s.partner(14)), (0, 14));
    assert!((0..21).all(|i| s.partner(s.partner(i)) == i));

    assert_eq!(
        parse_line(&parse_symmetry("0 1\n1 2\n", name("s"), 3).unwrap_err()),
        2
    );
    assert_eq!(
        parse_line(&parse_symmetry("0 5\n", name("s"), 3).unwrap_err()),
        1
    );
    assert_eq!(
        parse_line(&parse_symmetry("0\n\n1 2 0\n", name("s"), 3).unwrap_err()),
        3
    );
}

/// A shortened stored result in the real layout (tabs, bracketed values,
/// alternative blocks, a trailing newline).
const STORED: &str = "Stats:\n\
\tAverage\t[0.0390989]\n\
\tFolder\t[mesh000]\n\
\tGuessed\t[1]\n\
\tNumGen\t[5, 5]\n\
\tObjFn\t[0.888578]\n\
\tPerSampleErrors\t[4.18439e-09, 0.00569009, 0.111]\n\
\tTime\t[110]\n\
\tTimeBench\t[0]\n\
\tTimeInit\t[9]\n\
Stats1:\n\
\tAverage\t[0.5]\n\
\tGuessed\t[0.2]\n\
\tNumGen\t[5, 5]\n\
\tObjFn\t[0.87]\n\
\tPerSampleErrors\t[0.5, 0.5]\n\
StatsWithFlip:\n\
\tAverage\t[0.0405229]\n\
\tFlipped\t[false]\n\
\tGuessed\t[1]\n\
\tNumGen\t[5, 5]\n\
\tObjFn\t[0.888578]\n\
\tPerSampleErrors\t[0.00605034, 0.0056837, 0.0567682]\n\
StatsWithFlip1:\n\
\tAverage\t[0.113998]\n\
\tFlipped\t[true]\n\
\tPerSampleErrors\t[0.0138703]\n";

#[test]
fn stored_result_reads_stats_and_stats_with_flip_only() {
    let r = parse_stored_result(
        STORED,
        name("BenchResult_BlendedMap_mesh000_to_mesh037.txt"),
    )
    .unwrap();
    assert_eq!(r.stats.per_sample, [4.18439e-09, 0.00569009, 0.111]);
    assert_eq!(r.stats.average, 0.0390989);
    assert_eq!(r.stats.time, Some(110.0));
    assert_eq!(r.stats.flipped, None);
    let flip = r.stats_with_flip.unwrap();
    assert_eq!(flip.per_sample, [0.00605034, 0.0056837, 0.0567682]);
    assert_eq!(flip.flipped, Some(false));
    assert_eq!(flip.average, 0.0405229);
    assert!((flip.mean() - (0.00605034 + 0.0056837 + 0.0567682) / 3.0).abs() < 1e-15);
    assert_eq!(flip.max(), 0.0567682);

    // Without a StatsWithFlip block (as in some SmallSet files).
    let only = "Stats:\n\tAverage\t[0.2]\n\tPerSampleErrors\t[0.2]\n";
    assert!(
        parse_stored_result(only, name("x"))
            .unwrap()
            .stats_with_flip
            .is_none()
    );
}

#[test]
fn stored_result_errors_name_file_and_line() {
    let bad_number = STORED.replace("0.00569009", "0.0056x9");
    let err = parse_stored_result(&bad_number, name("r.txt")).unwrap_err();
    assert_eq!(parse_line(&err), 7);
    assert!(
        err.to_string().starts_with("r.txt:7: PerSampleErrors"),
        "{err}"
    );

    let no_bracket = STORED.replace("\tAverage\t[0.0405229]", "\tAverage\t0.0405229");
    assert_eq!(
        parse_line(&parse_stored_result(&no_bracket, name("r")).unwrap_err()),
        18
    );

    let bad_flag = STORED.replace("[false]", "[maybe]");
    assert_eq!(
        parse_line(&parse_stored_result(&bad_flag, name("r")).unwrap_err()),
        19
    );

    let field_first = "\tAverage\t[0.1]\nStats:\n";
    assert_eq!(
        parse_line(&parse_stored_result(field_first, name("r")).unwrap_err()),
        1
    );

    let no_stats = "StatsWithFlip:\n\tAverage\t[0.1]\n\tPerSampleErrors\t[0.1]\n";
    assert!(parse_stored_result(no_stats, name("r")).is_err());

    let no_samples = "Stats:\n\tAverage\t[0.1]\n";
    assert_eq!(
        parse_line(&parse_stored_result(no_samples, name("r")).unwrap_err()),
        1
    );

    let empty_samples = "Stats:\n\tAverage\t[0.1]\n\tPerSampleErrors\t[]\n";
    assert!(parse_stored_result(empty_samples, name("r")).is_err());

    let twice = "Stats:\n\tAverage\t[0.1]\n\tAverage\t[0.2]\n\tPerSampleErrors\t[0.1]\n";
    assert_eq!(
        parse_line(&parse_stored_result(twice, name("r")).unwrap_err()),
        3
    );
}

#[test]
fn names_parse_back() {
    for set in BenchmarkSet::ALL {
        assert_eq!(set.name().parse::<BenchmarkSet>().unwrap(), set);
    }
    for m in Method::ALL {
        assert_eq!(m.file_tag().parse::<Method>().unwrap(), m);
    }
    let err = "x".parse::<Method>().unwrap_err();
    assert!(err.to_string().contains("BlendedMap"));
}

// ------------------------------------------------------------- evaluation

/// Brute force: one full Dijkstra per query.
fn brute_force(geodesics: &EdgeGeodesics, a: usize, b: usize) -> f64 {
    geodesics.distances(&[b]).unwrap()[a]
}

#[test]
fn shared_numbering_errors_match_brute_force() {
    let sphere = icosphere(3);
    let n = sphere.n_vertices();
    let geodesics = EdgeGeodesics::new(&sphere);
    let scale = 1.0 / sphere.area().sqrt();
    let truth = GroundTruth::SharedNumbering {
        landmarks: vec![0, 17, 200, 301],
        symmetry: LandmarkSymmetry::from_partners(vec![1, 0, 2, 3]).unwrap(),
    };
    let params = EvaluationParams { n_samples: 40 };
    let evaluator = PairEvaluator::new(&sphere, &sphere, &geodesics, &truth, &params).unwrap();
    assert_eq!(evaluator.samples().len(), 40);
    assert_eq!(evaluator.samples(), evaluator.true_images());
    let mut rng = Pcg64::seed_from_u64(5);
    // A one-to-one-ish random map (many distinct images) and a map onto
    // three vertices (few distinct images): both grouping directions.
    let random: Vec<usize> = (0..n).map(|_| rng.random_range(0..n)).collect();
    let collapsed: Vec<usize> = (0..n).map(|v| [3, 99, 400][v % 3]).collect();
    for p2p in [random, collapsed] {
        let eval = evaluator.evaluate(&p2p).unwrap();
        assert_eq!(eval.errors.len(), 40);
        for (&s, &e) in eval.samples.iter().zip(&eval.errors) {
            let expected = brute_force(&geodesics, p2p[s], s) * scale;
            assert!(
                (e - expected).abs() <= 1e-12 * expected.max(1.0),
                "{e} vs {expected}"
            );
        }
        let mean = eval.errors.iter().sum::<f64>() / 40.0;
        assert!((eval.mean - mean).abs() < 1e-12);
        assert_eq!(eval.max, eval.errors.iter().copied().fold(0.0, f64::max));
        assert_eq!(eval.reflected.errors.len(), 4);
    }
    let identity: Vec<usize> = (0..n).collect();
    let eval = evaluator.evaluate(&identity).unwrap();
    assert_eq!((eval.mean, eval.max, eval.reflected.max), (0.0, 0.0, 0.0));
    assert!(!eval.reflected.flipped);
}

#[test]
fn samples_do_not_depend_on_the_target() {
    let sphere = icosphere(2);
    let moved = sphere
        .map_vertices(|[x, y, z]| [2.0 * x, y, z + 1.0])
        .unwrap();
    let truth = GroundTruth::SharedNumbering {
        landmarks: vec![1],
        symmetry: LandmarkSymmetry::identity(1),
    };
    let params = EvaluationParams { n_samples: 30 };
    let g1 = EdgeGeodesics::new(&sphere);
    let g2 = EdgeGeodesics::new(&moved);
    let a = PairEvaluator::new(&sphere, &sphere, &g1, &truth, &params).unwrap();
    let b = PairEvaluator::new(&sphere, &moved, &g2, &truth, &params).unwrap();
    assert_eq!(a.samples(), b.samples());
}

/// A 10 x 2 strip, left-right symmetric; landmarks at the two bottom corners
/// and the bottom middle, the corners swapping under reflection.
fn strip() -> (TriMesh, GroundTruth, Vec<usize>) {
    let (nx, ny) = (10, 2);
    let mesh = grid(nx, ny, 10.0, 2.0);
    let index = |i: usize, j: usize| j * (nx + 1) + i;
    let truth = GroundTruth::Landmarks {
        source: vec![index(0, 0), index(nx, 0), index(5, 0)],
        target: vec![index(0, 0), index(nx, 0), index(5, 0)],
        symmetry: LandmarkSymmetry::from_partners(vec![1, 0, 2]).unwrap(),
    };
    let mirror: Vec<usize> = (0..=ny)
        .flat_map(|j| (0..=nx).map(move |i| index(nx - i, j)))
        .collect();
    (mesh, truth, mirror)
}

#[test]
fn reflection_allowed_error_picks_the_flipped_labelling_for_a_mirror_map() {
    let (mesh, truth, mirror) = strip();
    let geodesics = EdgeGeodesics::new(&mesh);
    let params = EvaluationParams::default();
    let eval = evaluate_pair(&mirror, &mesh, &mesh, &geodesics, &truth, &params).unwrap();
    // Plain: the corners land 10 edges away from their true images; the
    // middle is fixed. Area 20, so errors are 10 / sqrt(20).
    let far = 10.0 / 20.0_f64.sqrt();
    assert_eq!(eval.samples, truth.source_landmarks());
    for (e, want) in eval.errors.iter().zip([far, far, 0.0]) {
        assert!((e - want).abs() < 1e-12, "{e} vs {want}");
    }
    assert!((eval.mean - 2.0 * far / 3.0).abs() < 1e-12);
    assert!((eval.max - far).abs() < 1e-12);
    // Reflected: the swapped labelling is exact.
    assert!(eval.reflected.flipped);
    assert_eq!(eval.reflected.errors, [0.0, 0.0, 0.0]);
    assert_eq!((eval.reflected.mean, eval.reflected.max), (0.0, 0.0));

    // The identity map keeps the plain labelling.
    let identity: Vec<usize> = (0..mesh.n_vertices()).collect();
    let eval = evaluate_pair(&identity, &mesh, &mesh, &geodesics, &truth, &params).unwrap();
    assert!(!eval.reflected.flipped);
    assert_eq!(eval.mean, 0.0);
}

#[test]
fn evaluation_rejects_inconsistent_input() {
    let (mesh, truth, mirror) = strip();
    let geodesics = EdgeGeodesics::new(&mesh);
    let params = EvaluationParams::default();
    let evaluator = PairEvaluator::new(&mesh, &mesh, &geodesics, &truth, &params).unwrap();
    assert!(matches!(
        evaluator.evaluate(&mirror[1..]),
        Err(BenchmarkError::MapLength {
            len: 32,
            n_vertices: 33
        })
    ));
    let mut bad = mirror.clone();
    bad[4] = 33;
    assert!(matches!(
        evaluator.evaluate(&bad),
        Err(BenchmarkError::MapOutOfBounds {
            source_vertex: 4,
            target_vertex: 33,
            ..
        })
    ));
    let other = EdgeGeodesics::new(&icosphere(1));
    assert!(matches!(
        PairEvaluator::new(&mesh, &mesh, &other, &truth, &params),
        Err(BenchmarkError::GeodesicsMismatch { .. })
    ));
    let out_of_range = GroundTruth::Landmarks {
        source: vec![0],
        target: vec![40],
        symmetry: LandmarkSymmetry::identity(1),
    };
    assert!(matches!(
        PairEvaluator::new(&mesh, &mesh, &geodesics, &out_of_range, &params),
        Err(BenchmarkError::LandmarkOutOfBounds {
            side: "target",
            landmark: 0,
            vertex: 40,
            n_vertices: 33
        })
    ));
    let wrong_symmetry = GroundTruth::Landmarks {
        source: vec![0, 1],
        target: vec![0, 1],
        symmetry: LandmarkSymmetry::identity(3),
    };
    assert!(matches!(
        PairEvaluator::new(&mesh, &mesh, &geodesics, &wrong_symmetry, &params),
        Err(BenchmarkError::SymmetrySizeMismatch { .. })
    ));
    let shared = GroundTruth::SharedNumbering {
        landmarks: vec![0],
        symmetry: LandmarkSymmetry::identity(1),
    };
    let sphere = icosphere(1);
    assert!(matches!(
        PairEvaluator::new(&sphere, &mesh, &geodesics, &shared, &params),
        Err(BenchmarkError::VertexCountMismatch { .. })
    ));
    let no_samples = EvaluationParams { n_samples: 0 };
    assert!(matches!(
        PairEvaluator::new(&mesh, &mesh, &geodesics, &shared, &no_samples),
        Err(BenchmarkError::NoSamples)
    ));
}

// -------------------------------------------------------------- summaries

fn evaluation(errors: &[f64], reflected: &[f64]) -> PairEvaluation {
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    PairEvaluation {
        samples: (0..errors.len()).collect(),
        errors: errors.to_vec(),
        mean: mean(errors),
        max: max(errors),
        reflected: ReflectedEvaluation {
            errors: reflected.to_vec(),
            mean: mean(reflected),
            max: max(reflected),
            flipped: false,
        },
    }
}

#[test]
fn summary_arithmetic_by_hand() {
    // Pair A: 0.01, 0.07, 0.30 (mean 0.126..., max 0.30).
    // Pair B: 0.1, 0.2 (mean 0.15, max 0.2).
    let evals = [
        evaluation(&[0.01, 0.07, 0.30], &[0.01]),
        evaluation(&[0.1, 0.2], &[0.29, 0.05]),
    ];
    let s = MethodSummary::from_evaluations("ours", &evals, 6).unwrap();
    let plain = &s.plain;
    assert_eq!((plain.pairs, plain.samples), (2, 5));
    assert!((plain.average_error - f64::midpoint(0.38 / 3.0, 0.15)).abs() < 1e-12);
    assert!((plain.average_max_error - 0.25).abs() < 1e-12);
    // Of the 5 pooled samples: <= 0.05: {0.01}; <= 0.1: {0.01, 0.07, 0.1}; <= 0.25: 4.
    assert_eq!(plain.fraction_within, [0.2, 0.6, 0.8]);
    let thresholds: Vec<f64> = plain.cumulative_curve.iter().map(|p| p.0).collect();
    for (t, want) in thresholds.iter().zip([0.0, 0.05, 0.1, 0.15, 0.2, 0.25]) {
        assert!((t - want).abs() < 1e-15);
    }
    let fractions: Vec<f64> = plain.cumulative_curve.iter().map(|p| p.1).collect();
    assert_eq!(fractions, [0.0, 0.2, 0.6, 0.6, 0.8, 0.8]);

    let refl = s.reflected.as_ref().unwrap();
    assert_eq!((refl.pairs, refl.samples), (2, 3));
    assert!((refl.average_error - f64::midpoint(0.01, 0.17)).abs() < 1e-12);
    assert!((refl.average_max_error - f64::midpoint(0.01, 0.29)).abs() < 1e-12);
    assert_eq!(refl.fraction_within, [2.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0]);

    assert!(SetSummary::from_pair_errors(std::iter::empty::<&[f64]>(), 2).is_none());

    let table = format_summary_table(&[s]);
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 3);
    assert_eq!(
        lines[2],
        "| ours | 2 | 0.138 | 0.250 | 20.0% | 60.0% | 80.0% | 0.090 | 0.150 | 66.7% | 66.7% | 66.7% |"
    );
}

#[test]
fn tsv_has_one_line_per_pair() {
    let scape = |id| ModelRef {
        dataset: Dataset::Scape,
        class: "1".into(),
        id,
    };
    let pairs = [
        ModelPair {
            source: scape(1),
            target: scape(2),
        },
        ModelPair {
            source: scape(3),
            target: scape(4),
        },
    ];
    let evals = [evaluation(&[0.5], &[0.25]), evaluation(&[0.1, 0.3], &[0.2])];
    let mut out = Vec::new();
    write_pair_tsv(&mut out, pairs.iter().zip(&evals)).unwrap();
    let text = String::from_utf8(out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3);
    assert!(lines[0].starts_with("source\ttarget\t"));
    assert_eq!(
        lines[2],
        "mesh003\tmesh004\t2\t0.200000\t0.300000\t0.200000\t0.200000\tfalse"
    );
}

// ----------------------------------------------------------------- plots

#[test]
fn plot_writes_a_decodable_png_of_the_right_size() {
    let dir = std::env::temp_dir().join(format!("shape-corr-plot-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("curves.png");
    let curve = |scale: f64| -> Vec<(f64, f64)> {
        (0..=50)
            .map(|k| {
                let t = 0.005 * f64::from(k);
                (t, (t / scale).min(1.0))
            })
            .collect()
    };
    let curves = [
        ("shape-corr".to_string(), curve(0.1)),
        ("Blended Intrinsic Maps".to_string(), curve(0.2)),
    ];
    plot_cumulative_curves(&path, "SCAPE (71 pairs)", &curves).unwrap();

    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), CURVE_PLOT_SIZE);
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let pixels = &buf[..info.buffer_size()];
    // Mostly white background, with dark text/axes and coloured curves.
    let (mut white, mut dark, mut coloured) = (0, 0, 0);
    for p in pixels.chunks(3) {
        let (r, g, b) = (i32::from(p[0]), i32::from(p[1]), i32::from(p[2]));
        if r > 250 && g > 250 && b > 250 {
            white += 1;
        } else if r + g + b < 150 {
            dark += 1;
        } else if (r - g).abs() > 60 || (g - b).abs() > 60 || (r - b).abs() > 60 {
            coloured += 1;
        }
    }
    let total = pixels.len() / 3;
    assert!(white > total / 2, "white {white} of {total}");
    assert!(dark > 1000, "dark {dark}");
    assert!(coloured > 500, "coloured {coloured}");
    // Only the image is left in the folder (the temporary file was renamed).
    let entries: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(entries.len(), 1);
    std::fs::remove_dir_all(&dir).unwrap();

    let missing_dir = Path::new("/nonexistent-folder-for-plot-test/curves.png");
    assert!(matches!(
        plot_cumulative_curves(missing_dir, "x", &curves),
        Err(BenchmarkError::Io { .. })
    ));
}

// ------------------------------------------------- the real benchmark (SCB_DIR)

fn scb() -> Option<Scb> {
    let Some(dir) = std::env::var_os("SCB_DIR") else {
        println!("SCB_DIR is not set: skipping the checks on the real benchmark");
        return None;
    };
    Some(Scb::new(dir).expect("SCB_DIR must point at the benchmark folder"))
}

#[test]
fn scb_pair_counts() {
    let Some(scb) = scb() else { return };
    for set in BenchmarkSet::ALL {
        let list = scb.pairs(set).unwrap();
        println!(
            "{set}: {} listed, {} evaluable, {} skipped (missing meshes)",
            list.pairs.len() + list.skipped.len(),
            list.pairs.len(),
            list.skipped.len()
        );
        for pair in &list.pairs {
            assert!(scb.mesh_path(&pair.source).is_file());
            assert!(scb.mesh_path(&pair.target).is_file());
        }
        for skipped in &list.skipped {
            let SkipReason::MissingMesh { paths } = &skipped.reason else {
                panic!("unexpected reason {}", skipped.reason)
            };
            assert!(!paths.is_empty());
            assert!(paths.iter().all(|p| !scb.root().join(p).exists()));
        }
        let listed = list.pairs.len() + list.skipped.len();
        match set {
            BenchmarkSet::Scape => assert_eq!((list.pairs.len(), list.skipped.len()), (71, 0)),
            BenchmarkSet::Tosca => {
                assert_eq!(listed, 80);
                assert!(
                    list.skipped
                        .iter()
                        .any(|s| s.pair.source.name() == "dog8" || s.pair.target.name() == "dog8")
                );
            }
            _ => assert!(listed > 0),
        }
    }
}

#[test]
fn scb_ground_truth_and_stored_results_are_consistent() {
    let Some(scb) = scb() else { return };
    for set in BenchmarkSet::ALL {
        let list = scb.pairs(set).unwrap();
        let methods = scb.stored_methods(set).unwrap();
        assert!(methods.contains(&Method::BlendedMap));
        let mut files = 0;
        for pair in &list.pairs {
            let truth = scb.ground_truth(pair).unwrap();
            assert_eq!(
                matches!(truth, GroundTruth::SharedNumbering { .. }),
                matches!(set, BenchmarkSet::Scape | BenchmarkSet::Tosca)
            );
            let n_landmarks = truth.source_landmarks().len();
            for &method in &methods {
                let Some(r) = scb.stored_result(set, method, pair).unwrap() else {
                    continue;
                };
                files += 1;
                // Average is the mean of PerSampleErrors, printed to 6 digits.
                for stats in std::iter::once(&r.stats).chain(&r.stats_with_flip) {
                    let tolerance = 1e-5 * stats.average.abs() + 1e-9;
                    assert!(
                        (stats.mean() - stats.average).abs() <= tolerance,
                        "{set} {method} {pair}: mean {} vs average {}",
                        stats.mean(),
                        stats.average
                    );
                }
                let expected = if truth.source_landmarks() == truth.target_landmarks()
                    && matches!(truth, GroundTruth::SharedNumbering { .. })
                {
                    1024
                } else {
                    n_landmarks
                };
                assert_eq!(r.stats.per_sample.len(), expected, "{set} {method} {pair}");
                let flip = r.stats_with_flip.as_ref().expect("StatsWithFlip block");
                assert_eq!(flip.per_sample.len(), n_landmarks, "{set} {method} {pair}");
                assert!(flip.flipped.is_some());
            }
        }
        println!("{set}: {files} stored results checked for methods {methods:?}");
        assert!(files > 0);
    }
}

#[test]
fn scb_stored_summaries_reproduce_the_published_scape_figures_and_cover_all_methods() {
    let Some(scb) = scb() else { return };
    let pairs = scb.pairs(BenchmarkSet::Scape).unwrap().pairs;
    let s = summarize_stored(
        &scb,
        BenchmarkSet::Scape,
        Method::BlendedMap,
        &pairs,
        DEFAULT_CURVE_POINTS,
    )
    .unwrap()
    .unwrap();
    println!("{}", format_summary_table(std::slice::from_ref(&s)));
    assert_eq!((s.plain.pairs, s.pairs_without_result), (71, 0));
    // Published (Kim et al. 2011; NOTES.md): 0.081 average, 0.252 average max.
    assert!((s.plain.average_error - 0.081).abs() < 5e-4);
    assert!((s.plain.average_max_error - 0.252).abs() < 5e-4);
    assert_eq!(s.plain.samples, 71 * 1024);
    assert_eq!(s.reflected.unwrap().samples, 71 * 36);

    // All six methods on the TOSCA pairs whose meshes are present.
    let tosca = scb.pairs(BenchmarkSet::Tosca).unwrap().pairs;
    let all =
        summarize_stored_methods(&scb, BenchmarkSet::Tosca, &tosca, DEFAULT_CURVE_POINTS).unwrap();
    println!("{}", format_summary_table(&all));
    assert_eq!(all.len(), Method::ALL.len());
    assert!(
        all.iter()
            .all(|m| m.plain.pairs + m.pairs_without_result == tosca.len())
    );
}

#[test]
fn scb_identity_scores_zero_and_a_constant_map_matches_brute_force() {
    let Some(scb) = scb() else { return };
    let pair = scb.pairs(BenchmarkSet::Scape).unwrap().pairs[0].clone();
    let source = scb.read_mesh(&pair.source).unwrap();
    let target = scb.read_mesh(&pair.target).unwrap();
    let truth = scb.ground_truth(&pair).unwrap();
    let geodesics = EdgeGeodesics::new(&target);
    let params = EvaluationParams::default();
    let evaluator = PairEvaluator::new(&source, &target, &geodesics, &truth, &params).unwrap();
    assert_eq!(evaluator.samples().len(), 1024);

    let identity: Vec<usize> = (0..source.n_vertices()).collect();
    let eval = evaluator.evaluate(&identity).unwrap();
    assert_eq!((eval.mean, eval.max), (0.0, 0.0));
    assert_eq!((eval.reflected.mean, eval.reflected.flipped), (0.0, false));

    // Everything mapped to vertex 0: one Dijkstra from vertex 0 gives every error.
    let constant = vec![0; source.n_vertices()];
    let eval = evaluator.evaluate(&constant).unwrap();
    let from_zero = geodesics.distances(&[0]).unwrap();
    let scale = 1.0 / target.area().sqrt();
    for (&v, &e) in eval.samples.iter().zip(&eval.errors) {
        assert!((e - from_zero[v] * scale).abs() <= 1e-12 * e.max(1.0));
    }
    println!(
        "{pair}: constant map mean {:.4} max {:.4}",
        eval.mean, eval.max
    );
    assert!(eval.mean > 0.1);
}

#[test]
fn scb_landmark_pair_errors_match_brute_force() {
    let Some(scb) = scb() else { return };
    // One pair per landmark set: across datasets (humans, animals) and within SHREC.
    for set in [
        BenchmarkSet::Humans,
        BenchmarkSet::Animals,
        BenchmarkSet::Shrec,
    ] {
        let pair = scb.pairs(set).unwrap().pairs[0].clone();
        let source = scb.read_mesh(&pair.source).unwrap();
        let target = scb.read_mesh(&pair.target).unwrap();
        let truth = scb.ground_truth(&pair).unwrap();
        let GroundTruth::Landmarks {
            target: target_lm,
            symmetry,
            ..
        } = &truth
        else {
            panic!("{set} {pair}: expected landmark ground truth");
        };
        let geodesics = EdgeGeodesics::new(&target);
        // Every source vertex to target landmark 0: landmark i's error is the
        // distance between target landmarks 0 and i.
        let p2p = vec![target_lm[0]; source.n_vertices()];
        let eval = evaluate_pair(
            &p2p,
            &source,
            &target,
            &geodesics,
            &truth,
            &EvaluationParams::default(),
        )
        .unwrap();
        let from_first = geodesics.distances(&[target_lm[0]]).unwrap();
        let scale = 1.0 / target.area().sqrt();
        assert_eq!(eval.errors.len(), target_lm.len());
        for (i, &e) in eval.errors.iter().enumerate() {
            let want = from_first[target_lm[i]] * scale;
            assert!(
                (e - want).abs() <= 1e-12 * want.max(1.0),
                "{set} {pair} landmark {i}"
            );
        }
        let flipped_mean = (0..target_lm.len())
            .map(|i| from_first[target_lm[symmetry.partner(i)]] * scale)
            .sum::<f64>()
            / target_lm.len() as f64;
        assert!((eval.reflected.mean - eval.mean.min(flipped_mean)).abs() < 1e-12);
        println!(
            "{set} {pair}: {} landmarks, constant map mean {:.4} (reflected {:.4})",
            target_lm.len(),
            eval.mean,
            eval.reflected.mean
        );
    }
}
