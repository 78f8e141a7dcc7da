//! `shapematch render` run as a program: pictures of generated meshes, bad
//! inputs and usage errors.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

use shape_features::{articulated_figure, read_mesh, write_off};

/// A fresh, empty directory under the system's temporary directory.
fn scratch_dir(name: &str) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "shapematch-render-cli-{name}-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A map file: one id per line.
fn map_text(ids: impl Iterator<Item = usize>) -> String {
    ids.fold(String::new(), |mut text, v| {
        writeln!(text, "{v}").unwrap();
        text
    })
}

/// Two poses of the articulated figure and the identity map between them.
fn write_inputs(dir: &Path) -> usize {
    let source = articulated_figure(2, [0.0; 5]);
    let target = articulated_figure(2, [0.8, -0.6, 0.5, 0.7, -0.4]);
    write_off(dir.join("source.off"), &source).unwrap();
    write_off(dir.join("target.off"), &target).unwrap();
    let map = map_text(0..source.n_vertices());
    std::fs::write(dir.join("map.txt"), map).unwrap();
    std::fs::write(
        dir.join("sparse.tsv"),
        "# source_vertex\ttarget_vertex\tconfidence\n0\t0\t0.9\n17\t17\t0.5\n",
    )
    .unwrap();
    source.n_vertices()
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

/// Decodes a PNG: `(width, height, RGB bytes)`.
fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut data = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut data).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    data.truncate(info.buffer_size());
    (info.width, info.height, data)
}

#[test]
fn renders_a_pair_to_png_and_coloured_ply() {
    let dir = scratch_dir("ok");
    let n = write_inputs(&dir);
    let output = shapematch(
        &dir,
        &[
            "render",
            "source.off",
            "target.off",
            "--map",
            "map.txt",
            "--sparse",
            "sparse.tsv",
            "--out",
            "pair.png",
            "--width",
            "320",
            "--height",
            "160",
            "--ply-out",
            ".",
        ],
    );
    assert!(output.status.success(), "{}", stderr(&output));
    let (width, height, data) = decode(&dir.join("pair.png"));
    assert_eq!((width, height), (320, 160));
    let pixels: Vec<&[u8]> = data.chunks(3).collect();
    let background = pixels.iter().filter(|p| **p == [255, 255, 255]).count();
    // Both halves show a shape on a white background.
    assert!(background > pixels.len() / 10, "{background}");
    for half in [0..160, 160..320] {
        let covered = (0..160usize)
            .flat_map(|y| half.clone().map(move |x| y * 320 + x))
            .filter(|&i| pixels[i] != [255, 255, 255])
            .count();
        assert!(covered > 160 * 160 / 20, "{covered}");
    }
    // Many colours, not a flat fill.
    let mut distinct: Vec<&[u8]> = pixels.clone();
    distinct.sort_unstable();
    distinct.dedup();
    assert!(distinct.len() > 200, "{}", distinct.len());
    // The coloured meshes read back with the right vertex count.
    for name in ["source.ply", "target.ply"] {
        assert_eq!(read_mesh(dir.join(name)).unwrap().mesh.n_vertices(), n);
        let header = std::fs::read(dir.join(name)).unwrap();
        let header = String::from_utf8_lossy(&header[..200]);
        assert!(header.contains("property uchar red"), "{header}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_map_files_fail_with_a_message_naming_the_file() {
    let dir = scratch_dir("bad-map");
    let n = write_inputs(&dir);
    let short = map_text(0..n - 1);
    let mut letters = map_text(0..n);
    letters.replace_range(0..1, "a");
    let out_of_range = map_text(1..=n);
    for (contents, expected) in [
        (short, format!("{} lines, expected {n}", n - 1)),
        (
            letters,
            "line 1: expected a target vertex id, found `a`".to_owned(),
        ),
        (
            out_of_range,
            format!("line {n}: target vertex {n} out of range"),
        ),
    ] {
        std::fs::write(dir.join("bad.txt"), contents).unwrap();
        let output = shapematch(
            &dir,
            &[
                "render",
                "source.off",
                "target.off",
                "--map",
                "bad.txt",
                "--out",
                "x.png",
            ],
        );
        assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
        let message = stderr(&output);
        assert_eq!(message.lines().count(), 1, "{message}");
        assert!(
            message.contains("bad.txt") && message.contains(&expected),
            "{message}"
        );
        assert!(!dir.join("x.png").exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_files_and_bad_sparse_lines_fail_with_exit_code_1() {
    let dir = scratch_dir("bad-input");
    write_inputs(&dir);
    std::fs::write(dir.join("corr.tsv"), "# header\n0\t1\n").unwrap();
    for (args, expected) in [
        (
            [
                "render",
                "nope.off",
                "target.off",
                "--map",
                "map.txt",
                "--out",
                "x.png",
            ],
            "nope.off",
        ),
        (
            [
                "render",
                "source.off",
                "target.off",
                "--map",
                "nope.txt",
                "--out",
                "x.png",
            ],
            "nope.txt",
        ),
        (
            [
                "render",
                "source.off",
                "target.off",
                "--map",
                "map.txt",
                "--out",
                "no/such/dir/x.png",
            ],
            "x.png",
        ),
        (
            [
                "render",
                "source.off",
                "target.off",
                "--map=map.txt",
                "--out=x.png",
                "--width=16384",
                "--supersample=4",
            ],
            "samples, more than the limit",
        ),
    ] {
        let output = shapematch(&dir, &args);
        assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
        assert!(stderr(&output).contains(expected), "{}", stderr(&output));
    }
    let output = shapematch(
        &dir,
        &[
            "render",
            "source.off",
            "target.off",
            "--map",
            "map.txt",
            "--sparse",
            "corr.tsv",
            "--out",
            "x.png",
        ],
    );
    assert_eq!(output.status.code(), Some(1));
    assert!(
        stderr(&output).contains("corr.tsv: line 2"),
        "{}",
        stderr(&output)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn usage_errors_exit_with_code_2() {
    let dir = scratch_dir("usage");
    write_inputs(&dir);
    for args in [
        &["render", "source.off", "target.off", "--out", "x.png"][..],
        &["render", "source.off", "--map", "map.txt", "--out", "x.png"][..],
        &[
            "render",
            "source.off",
            "target.off",
            "--map",
            "map.txt",
            "--out",
            "x.png",
            "--width",
            "0",
        ][..],
        &[
            "render",
            "source.off",
            "target.off",
            "--map",
            "map.txt",
            "--out",
            "x.png",
            "--projection",
            "fisheye",
        ][..],
    ] {
        let output = shapematch(&dir, args);
        assert_eq!(
            output.status.code(),
            Some(2),
            "{args:?}: {}",
            stderr(&output)
        );
    }
    let help = shapematch(&dir, &["render", "--help"]);
    assert!(help.status.success());
    assert!(String::from_utf8_lossy(&help.stdout).contains("p2p_12"));
    std::fs::remove_dir_all(&dir).unwrap();
}
