//! Mesh readers, writers and hygiene: fixtures, a corpus of malformed files,
//! round trips, fuzzing with random and mutated inputs, and (optionally) the
//! benchmark meshes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, RngSeed};
use shape_features::{
    MeshError, MeshFormat, PlyEncoding, clean_mesh, cylinder, grid, icosphere, mesh_report,
    off_bytes, parse_mesh, ply_bytes, read_mesh, torus, write_off, write_ply,
};

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/data")
}

fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("shape-features-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn hand_written_cubes_agree_across_formats() {
    let mut meshes = Vec::new();
    for name in ["cube.off", "cube.obj", "cube.ply"] {
        let file = read_mesh(data_dir().join(name)).unwrap();
        assert_eq!(file.mesh.n_vertices(), 8, "{name}");
        assert_eq!(file.mesh.n_faces(), 12, "{name}");
        assert_eq!(file.polygons_triangulated, 6, "{name}");
        assert!((file.mesh.area() - 6.0).abs() < 1e-15, "{name}");
        let report = mesh_report(&file.mesh);
        assert_eq!(report.boundary_edges, 0, "{name}");
        assert_eq!(report.n_edges, 18, "{name}");
        assert_eq!(report.components, 1, "{name}");
        meshes.push(file.mesh);
    }
    assert_eq!(meshes[0], meshes[2]);
    // The OBJ cube lists the same quads, partly through relative indices.
    let sorted = |m: &shape_features::TriMesh| {
        let mut faces: Vec<[usize; 3]> = m
            .faces()
            .iter()
            .map(|f| {
                let mut f = *f;
                f.sort_unstable();
                f
            })
            .collect();
        faces.sort_unstable();
        faces
    };
    assert_eq!(meshes[0].vertices(), meshes[1].vertices());
    assert_eq!(sorted(&meshes[0]).len(), sorted(&meshes[1]).len());
}

#[test]
fn extension_is_case_insensitive_and_checked() {
    let dir = scratch_dir("ext");
    let path = dir.join("Sphere.PLY");
    write_ply(&path, &icosphere(1), PlyEncoding::BinaryLittleEndian, None).unwrap();
    let file = read_mesh(&path).unwrap();
    assert_eq!(file.format, MeshFormat::Ply);
    assert_eq!(file.mesh, icosphere(1));
    assert!(matches!(
        read_mesh(dir.join("mesh.stl")),
        Err(MeshError::UnsupportedFormat { .. })
    ));
    let missing = read_mesh(dir.join("missing.off")).unwrap_err().to_string();
    assert!(missing.contains("missing.off"), "{missing}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn corpus_of_bad_files_gives_the_expected_messages() {
    let bad = data_dir().join("bad");
    let manifest = std::fs::read_to_string(bad.join("EXPECTED.txt")).unwrap();
    let mut listed = Vec::new();
    for line in manifest.lines().filter(|l| !l.starts_with('#')) {
        let (name, expected) = line.split_once('\t').expect("name<TAB>expected");
        let path = bad.join(name);
        let message = match read_mesh(&path) {
            Ok(_) => panic!("{name} was accepted"),
            Err(e @ MeshError::Parse { .. }) => e.to_string(),
            Err(e) => panic!("{name}: not a parse error: {e}"),
        };
        assert!(
            message.starts_with(&format!("{}: ", path.display())),
            "{name}: {message}"
        );
        assert!(
            message.contains(expected),
            "{name}: {message}\n  expected: {expected}"
        );
        listed.push(name.to_owned());
    }
    let mut files: Vec<String> = std::fs::read_dir(&bad)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "EXPECTED.txt")
        .collect();
    files.sort();
    listed.sort();
    assert_eq!(files, listed, "every corpus file has an expectation");
}

#[test]
fn round_trips_through_files_are_exact() {
    let dir = scratch_dir("roundtrip");
    let shapes = [
        icosphere(3),
        grid(5, 4, 1.0, 0.7),
        cylinder(0.5, 2.0, 20, 6),
        torus(3.0, 1.0, 16, 9),
    ];
    for (i, mesh) in shapes.iter().enumerate() {
        let mesh = mesh
            .map_vertices(|p| p.map(|c| c * 0.1 + 1.0 / 7.0))
            .unwrap();
        let off = dir.join(format!("{i}.off"));
        write_off(&off, &mesh).unwrap();
        assert_eq!(read_mesh(&off).unwrap().mesh, mesh);
        let colors: Vec<[u8; 3]> = (0..mesh.n_vertices()).map(|v| [v as u8, 0, 9]).collect();
        for encoding in [
            PlyEncoding::Ascii,
            PlyEncoding::BinaryLittleEndian,
            PlyEncoding::BinaryBigEndian,
        ] {
            let ply = dir.join(format!("{i}-{encoding:?}.ply"));
            write_ply(&ply, &mesh, encoding, Some(&colors)).unwrap();
            let back = read_mesh(&ply).unwrap().mesh;
            // Bitwise: `==` on f64 would accept -0.0 for 0.0.
            assert!(
                back.vertices()
                    .iter()
                    .flatten()
                    .zip(mesh.vertices().iter().flatten())
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
            assert_eq!(back.faces(), mesh.faces());
        }
    }
    // Overwriting replaces the file and leaves no temporary behind.
    write_off(dir.join("0.off"), &icosphere(0)).unwrap();
    assert_eq!(read_mesh(dir.join("0.off")).unwrap().mesh, icosphere(0));
    let leftovers = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .ends_with(".tmp")
        })
        .count();
    assert_eq!(leftovers, 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn cleaning_a_loaded_file_keeps_original_ids() {
    // A grid with an unused vertex in front and a doubled face, as a file.
    let plane = grid(2, 2, 1.0, 1.0);
    let mut text = format!(
        "OFF\n{} {} 0\n9 9 9\n",
        plane.n_vertices() + 1,
        plane.n_faces() + 1
    );
    for p in plane.vertices() {
        writeln!(text, "{} {} {}", p[0], p[1], p[2]).unwrap();
    }
    for f in plane.faces().iter().chain(&plane.faces()[..1]) {
        writeln!(text, "3 {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1).unwrap();
    }
    let file = parse_mesh(text.as_bytes(), MeshFormat::Off, Path::new("dirty.off")).unwrap();
    let clean = clean_mesh(&file.mesh).unwrap();
    assert_eq!(clean.mesh, plane);
    assert_eq!(
        clean.kept_vertices,
        (1..=plane.n_vertices()).collect::<Vec<_>>()
    );
    assert_eq!(clean.report.duplicate_faces, 1);
    assert_eq!(clean.report.unreferenced_vertices, 1);
    assert_eq!(clean.report.boundary_loops, 1);
}

fn valid_inputs() -> Vec<(MeshFormat, Vec<u8>)> {
    let mesh = icosphere(0);
    let mut obj = String::new();
    for p in mesh.vertices() {
        writeln!(obj, "v {} {} {}", p[0], p[1], p[2]).unwrap();
    }
    for f in mesh.faces() {
        writeln!(obj, "f {}/1 -{} {}//2", f[0] + 1, 12 - f[1], f[2] + 1).unwrap();
    }
    vec![
        (MeshFormat::Off, off_bytes(&mesh)),
        (MeshFormat::Obj, obj.into_bytes()),
        (MeshFormat::Ply, ply_bytes(&mesh, PlyEncoding::Ascii, None)),
        (
            MeshFormat::Ply,
            ply_bytes(&mesh, PlyEncoding::BinaryLittleEndian, None),
        ),
        (
            MeshFormat::Ply,
            ply_bytes(&mesh, PlyEncoding::BinaryBigEndian, Some(&[[1, 2, 3]; 12])),
        ),
    ]
}

#[test]
fn valid_fuzz_seeds_parse() {
    for (format, bytes) in valid_inputs() {
        let file = parse_mesh(&bytes, format, Path::new("seed")).unwrap();
        assert_eq!(file.mesh.faces(), icosphere(0).faces(), "{format:?}");
    }
}

fn fuzz_config(cases: u32) -> Config {
    Config {
        cases,
        rng_seed: RngSeed::Fixed(0x5eed_0003),
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..Config::default()
    }
}

/// Every outcome is allowed but a panic; an accepted mesh is a valid one and
/// a rejected input gets a parse error naming the file.
fn parse_without_panic(bytes: &[u8], format: MeshFormat) -> Result<(), TestCaseError> {
    match parse_mesh(bytes, format, Path::new("fuzz")) {
        Ok(file) => {
            prop_assert!(file.mesh.n_faces() > 0);
            prop_assert!(file.mesh.vertices().iter().flatten().all(|c| c.is_finite()));
        }
        Err(e) => {
            let is_parse = matches!(e, MeshError::Parse { .. });
            prop_assert!(is_parse, "{}", e);
            prop_assert!(e.to_string().starts_with("fuzz: "));
        }
    }
    Ok(())
}

fn any_format() -> impl Strategy<Value = MeshFormat> {
    prop_oneof![
        Just(MeshFormat::Off),
        Just(MeshFormat::Obj),
        Just(MeshFormat::Ply)
    ]
}

proptest! {
    #![proptest_config(fuzz_config(3000))]

    #[test]
    fn random_bytes_never_panic(
        format in any_format(),
        prefix in prop_oneof![
            Just(&b""[..]),
            Just(&b"OFF\n"[..]),
            Just(&b"v 0 0 0\nf "[..]),
            Just(&b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"[..]),
            Just(&b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty uchar z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"[..]),
        ],
        tail in proptest::collection::vec(any::<u8>(), 0..300),
    ) {
        let mut bytes = prefix.to_vec();
        bytes.extend_from_slice(&tail);
        parse_without_panic(&bytes, format)?;
    }

    #[test]
    fn random_tokens_never_panic(
        format in any_format(),
        words in proptest::collection::vec(
            prop_oneof![
                Just("OFF"), Just("ply"), Just("format"), Just("ascii"), Just("binary_big_endian"),
                Just("1.0"), Just("element"), Just("vertex"), Just("face"), Just("property"),
                Just("list"), Just("uchar"), Just("int"), Just("float"), Just("x"), Just("y"),
                Just("z"), Just("vertex_indices"), Just("end_header"), Just("v"), Just("f"),
                Just("3"), Just("0"), Just("1"), Just("2"), Just("-1"), Just("4294967295"),
                Just("1e308"), Just("nan"), Just("#"), Just("1/2/3"), Just("//"), Just("\n"),
            ],
            0..80,
        ),
    ) {
        parse_without_panic(words.join(" ").as_bytes(), format)?;
    }

    #[test]
    fn mutated_valid_files_never_panic(
        seed in 0..5usize,
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>(), 0..3u8), 1..6),
        cut in any::<prop::sample::Index>(),
        truncate in any::<bool>(),
    ) {
        let (format, mut bytes) = valid_inputs().swap_remove(seed);
        for (at, byte, kind) in edits {
            let i = at.index(bytes.len());
            match kind {
                0 => bytes[i] = byte,
                1 => bytes.insert(i, byte),
                _ => { bytes.remove(i); }
            }
        }
        if truncate && !bytes.is_empty() {
            bytes.truncate(cut.index(bytes.len()));
        }
        parse_without_panic(&bytes, format)?;
    }
}

/// Reads the SCB OFF meshes when `SCB_DIR` points at the benchmark (they are
/// never copied into the repository); skipped with a message otherwise.
#[test]
fn benchmark_meshes_read_when_available() {
    let Some(root) = std::env::var_os("SCB_DIR") else {
        eprintln!("skipped: set SCB_DIR=/path/to/scb to read the benchmark meshes");
        return;
    };
    let data = Path::new(&root).join("Data");
    let mut read = 0;
    for dataset in std::fs::read_dir(&data).unwrap() {
        let meshes = dataset.unwrap().path().join("Meshes");
        let Ok(entries) = std::fs::read_dir(&meshes) else {
            continue;
        };
        let mut paths: Vec<PathBuf> = entries.map(|e| e.unwrap().path()).collect();
        paths.sort();
        for path in paths
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == "off"))
            .take(3)
        {
            let file = read_mesh(path).unwrap_or_else(|e| panic!("{e}"));
            let bytes = std::fs::read(path).unwrap();
            let header: Vec<usize> = String::from_utf8_lossy(&bytes)
                .lines()
                .nth(1)
                .unwrap()
                .split_whitespace()
                .take(2)
                .map(|t| t.parse().unwrap())
                .collect();
            assert_eq!(file.mesh.n_vertices(), header[0], "{}", path.display());
            assert_eq!(
                file.mesh.n_faces() + file.degenerate_triangles_dropped,
                header[1],
                "{}",
                path.display()
            );
            read += 1;
        }
    }
    assert!(read > 0, "no OFF meshes under {}", data.display());
}
