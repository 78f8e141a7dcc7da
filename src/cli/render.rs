//! `shapematch render`: a picture of a map between two shapes.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use clap::{Args, ValueEnum};
use shape_features::{PlyEncoding, TriMesh, read_mesh, write_ply};

use crate::render::{
    Axis, Projection, RenderOptions, ViewAngles, colours_to_rgb8, pair_colours, render_pair,
};

/// Arguments of `shapematch render`.
#[derive(Debug, Args)]
#[command(after_long_help = "\
Colouring: each source vertex gets its position normalised to the source's bounding box \
as RGB (x red, y green, z blue). The map carries these colours to the target: a target \
vertex gets the mean colour of the source vertices mapped to it; a target vertex no source \
vertex maps to takes the colour of the nearest such vertex along the target's surface \
(Dijkstra over the edge graph). A correct map shows the same colours at corresponding \
places; sparse correspondences are dots of matching colours on both shapes.

The map file is p2p_12 only (there is no option for the other direction): one line per \
source vertex, line v (0-based) holding the 0-based target vertex of source vertex v, as \
written by `shapematch match --out-map`.")]
pub struct RenderArgs {
    /// Source mesh (shape 1): OFF, OBJ or PLY.
    pub source: PathBuf,
    /// Target mesh (shape 2): OFF, OBJ or PLY.
    pub target: PathBuf,
    /// Point-to-point map p2p_12: line v (0-based) holds the 0-based target
    /// vertex of source vertex v, one line per source vertex.
    #[arg(long, value_name = "FILE")]
    pub map: PathBuf,
    /// Where to write the PNG picture.
    #[arg(long, value_name = "FILE.png")]
    pub out: PathBuf,
    /// Sparse correspondences to draw as dots: a `#` header line, then lines
    /// `source_vertex<TAB>target_vertex<TAB>confidence`.
    #[arg(long, value_name = "FILE")]
    pub sparse: Option<PathBuf>,
    /// Width of the picture in pixels (both shapes).
    #[arg(long, default_value_t = 1200, value_parser = clap::value_parser!(u32).range(2..=16384))]
    pub width: u32,
    /// Height of the picture in pixels.
    #[arg(long, default_value_t = 600, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: u32,
    /// Also write DIR/source.ply and DIR/target.ply with the per-vertex colours
    /// (binary PLY; DIR is created if needed).
    #[arg(long, value_name = "DIR")]
    pub ply_out: Option<PathBuf>,
    /// Camera projection.
    #[arg(long, value_enum, default_value_t = ProjectionArg::Perspective)]
    pub projection: ProjectionArg,
    /// Rotation of the camera about the up axis, in degrees.
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub azimuth: f64,
    /// Height of the camera above the horizontal plane, in degrees (-89..=89).
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    pub elevation: f64,
    /// The mesh axis that points up in the picture.
    #[arg(long, value_enum, default_value_t = AxisArg::Y)]
    pub up: AxisArg,
    /// The axis the camera looks along before turning by the azimuth (from
    /// its positive side); `auto`: the thinner horizontal side of the
    /// source's bounding box.
    #[arg(long, value_enum, default_value_t = FrontArg::Auto)]
    pub front: FrontArg,
    /// Supersampling factor per side for anti-aliasing (1: off).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(1..=4))]
    pub supersample: u8,
    /// Radius of the dots as a fraction of each shape's bounding-box diagonal.
    #[arg(long, default_value_t = 0.012)]
    pub dot_radius: f64,
}

/// Camera projection on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProjectionArg {
    /// Pinhole camera.
    Perspective,
    /// Parallel projection.
    Orthographic,
}

/// A mesh axis on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AxisArg {
    /// First coordinate.
    X,
    /// Second coordinate.
    Y,
    /// Third coordinate.
    Z,
}

/// The front axis on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FrontArg {
    /// Chosen from the bounding box.
    Auto,
    /// First coordinate.
    X,
    /// Second coordinate.
    Y,
    /// Third coordinate.
    Z,
}

impl AxisArg {
    fn axis(self) -> Axis {
        match self {
            Self::X => Axis::X,
            Self::Y => Axis::Y,
            Self::Z => Axis::Z,
        }
    }
}

/// Runs `shapematch render`.
///
/// # Errors
/// Unreadable or invalid meshes, map or sparse files (naming the file and
/// line), bad numeric options, or a picture or PLY file that cannot be written.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    if !(-89.0..=89.0).contains(&args.elevation) {
        bail!(
            "--elevation must be between -89 and 89 degrees, got {}",
            args.elevation
        );
    }
    if !args.azimuth.is_finite() {
        bail!("--azimuth must be a finite number of degrees");
    }
    if !(args.dot_radius.is_finite() && (0.0..=0.5).contains(&args.dot_radius)) {
        bail!(
            "--dot-radius must be between 0 and 0.5, got {}",
            args.dot_radius
        );
    }
    let samples =
        u64::from(args.width) * u64::from(args.height) * u64::from(args.supersample).pow(2);
    if samples > MAX_SAMPLES {
        bail!(
            "--width x --height x --supersample^2 = {samples} samples, more than the limit of \
             {MAX_SAMPLES}; lower the size or the supersampling"
        );
    }
    let source = load_mesh(&args.source)?;
    let target = load_mesh(&args.target)?;
    let p2p_12 = read_p2p_map(&args.map, source.n_vertices(), target.n_vertices())?;
    let sparse = match &args.sparse {
        Some(path) => read_sparse_correspondences(path, source.n_vertices(), target.n_vertices())?,
        None => Vec::new(),
    };
    let options = RenderOptions {
        width: args.width as usize,
        height: args.height as usize,
        projection: match args.projection {
            ProjectionArg::Perspective => Projection::Perspective,
            ProjectionArg::Orthographic => Projection::Orthographic,
        },
        view: ViewAngles {
            up: args.up.axis(),
            front: match args.front {
                FrontArg::Auto => None,
                FrontArg::X => Some(Axis::X),
                FrontArg::Y => Some(Axis::Y),
                FrontArg::Z => Some(Axis::Z),
            },
            azimuth_deg: args.azimuth,
            elevation_deg: args.elevation,
        },
        supersample: usize::from(args.supersample),
        marker_radius: args.dot_radius,
        ..RenderOptions::default()
    };
    let image = render_pair(&source, &target, &p2p_12, &sparse, &options);
    image
        .save_png(&args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    if let Some(dir) = &args.ply_out {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create directory {}", dir.display()))?;
        let (source_colours, target_colours) = pair_colours(&source, &target, &p2p_12);
        for (name, mesh, colours) in [
            ("source.ply", &source, &source_colours),
            ("target.ply", &target, &target_colours),
        ] {
            let path = dir.join(name);
            write_ply(
                &path,
                mesh,
                PlyEncoding::BinaryLittleEndian,
                Some(&colours_to_rgb8(colours)),
            )
            // The mesh error names the file and carries the I/O error.
            .map_err(|error| anyhow::anyhow!("cannot write {error}"))?;
        }
    }
    Ok(())
}

/// Most samples (pixels times supersampling) a picture may take: 16 bytes
/// each, 1 GiB of buffers.
const MAX_SAMPLES: u64 = 1 << 26;

fn load_mesh(path: &Path) -> anyhow::Result<TriMesh> {
    // The mesh error names the file, the place and the problem; flatten it
    // so the I/O cause is not repeated.
    let file = read_mesh(path).map_err(|error| anyhow::anyhow!("cannot read mesh {error}"))?;
    if u32::try_from(file.mesh.n_vertices()).is_err() {
        bail!("{}: more than 2^32 vertices", path.display());
    }
    Ok(file.mesh)
}

/// Reads a `p2p_12` map file: exactly `n_source` lines, line `v` (0-based)
/// holding the 0-based target vertex (`< n_target`) of source vertex `v`.
/// Surrounding whitespace and a final newline are allowed.
fn read_p2p_map(path: &Path, n_source: usize, n_target: usize) -> anyhow::Result<Vec<usize>> {
    let text = read_text(path)?;
    parse_p2p_map(&text, path, n_source, n_target)
}

fn parse_p2p_map(
    text: &str,
    path: &Path,
    n_source: usize,
    n_target: usize,
) -> anyhow::Result<Vec<usize>> {
    let name = path.display();
    let lines: Vec<&str> = text.lines().collect();
    if lines.len() != n_source {
        bail!(
            "{name}: {} lines, expected {n_source} (one target vertex per source vertex, p2p_12)",
            lines.len()
        );
    }
    lines
        .iter()
        .enumerate()
        .map(|(i, line)| {
            let token = line.trim();
            let v2: usize = token.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{name}: line {}: expected a target vertex id, found `{}`",
                    i + 1,
                    shown(token)
                )
            })?;
            if v2 >= n_target {
                bail!(
                    "{name}: line {}: target vertex {v2} out of range (the target has {n_target} vertices)",
                    i + 1
                );
            }
            Ok(v2)
        })
        .collect()
}

/// Reads sparse correspondences: `#` comment lines (the header) and blank
/// lines are skipped; every other line is `source<TAB>target<TAB>confidence`
/// (any whitespace separates), ids in range, confidence a finite number.
fn read_sparse_correspondences(
    path: &Path,
    n_source: usize,
    n_target: usize,
) -> anyhow::Result<Vec<(usize, usize)>> {
    let text = read_text(path)?;
    parse_sparse_correspondences(&text, path, n_source, n_target)
}

fn parse_sparse_correspondences(
    text: &str,
    path: &Path,
    n_source: usize,
    n_target: usize,
) -> anyhow::Result<Vec<(usize, usize)>> {
    let name = path.display();
    let mut pairs = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let at = i + 1;
        let fields: Vec<&str> = line.split_whitespace().collect();
        let [source, target, confidence] = fields[..] else {
            bail!(
                "{name}: line {at}: expected `source_vertex<TAB>target_vertex<TAB>confidence`, found `{}`",
                shown(line)
            );
        };
        let id = |token: &str, what: &str, n: usize| -> anyhow::Result<usize> {
            let v: usize = token.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{name}: line {at}: expected a {what} vertex id, found `{}`",
                    shown(token)
                )
            })?;
            if v >= n {
                bail!(
                    "{name}: line {at}: {what} vertex {v} out of range (the {what} has {n} vertices)"
                );
            }
            Ok(v)
        };
        let pair = (
            id(source, "source", n_source)?,
            id(target, "target", n_target)?,
        );
        if !confidence.parse::<f64>().is_ok_and(f64::is_finite) {
            bail!(
                "{name}: line {at}: expected a finite confidence, found `{}`",
                shown(confidence)
            );
        }
        pairs.push(pair);
    }
    Ok(pairs)
}

fn read_text(path: &Path) -> anyhow::Result<String> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    String::from_utf8(bytes)
        .map_err(|_| anyhow::anyhow!("{}: not a text file (invalid UTF-8)", path.display()))
}

/// At most 40 characters of `token`, for error messages.
fn shown(token: &str) -> String {
    let mut short: String = token.chars().take(40).collect();
    if short.len() < token.len() {
        short.push('…');
    }
    short
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(text: &str) -> anyhow::Result<Vec<usize>> {
        parse_p2p_map(text, Path::new("map.txt"), 3, 5)
    }

    fn sparse(text: &str) -> anyhow::Result<Vec<(usize, usize)>> {
        parse_sparse_correspondences(text, Path::new("corr.tsv"), 3, 5)
    }

    fn message<T: std::fmt::Debug>(result: anyhow::Result<T>) -> String {
        result.unwrap_err().to_string()
    }

    #[test]
    fn map_file_accepts_one_id_per_line() {
        assert_eq!(map("4\n0\n2\n").unwrap(), vec![4, 0, 2]);
        assert_eq!(map(" 4 \r\n0\r\n2").unwrap(), vec![4, 0, 2]);
    }

    #[test]
    fn map_file_errors_name_the_file_and_line() {
        assert_eq!(
            message(map("1\n2\n")),
            "map.txt: 2 lines, expected 3 (one target vertex per source vertex, p2p_12)"
        );
        assert_eq!(
            message(map("1\nx2\n3\n")),
            "map.txt: line 2: expected a target vertex id, found `x2`"
        );
        assert_eq!(
            message(map("1\n2\n5\n")),
            "map.txt: line 3: target vertex 5 out of range (the target has 5 vertices)"
        );
        assert_eq!(
            message(map("1\n-2\n3\n")),
            "map.txt: line 2: expected a target vertex id, found `-2`"
        );
        assert_eq!(
            message(map("1\n\n3\n")),
            "map.txt: line 2: expected a target vertex id, found ``"
        );
    }

    #[test]
    fn sparse_file_skips_the_header_and_checks_fields() {
        assert_eq!(
            sparse("# source\ttarget\tconfidence\n0\t4\t0.9\n2\t1\t1e-3\n\n").unwrap(),
            vec![(0, 4), (2, 1)]
        );
        assert_eq!(
            message(sparse("#\n0\t4\n")),
            "corr.tsv: line 2: expected `source_vertex<TAB>target_vertex<TAB>confidence`, found `0\t4`"
        );
        assert_eq!(
            message(sparse("#\n3\t4\t1\n")),
            "corr.tsv: line 2: source vertex 3 out of range (the source has 3 vertices)"
        );
        assert_eq!(
            message(sparse("#\n0\tfive\t1\n")),
            "corr.tsv: line 2: expected a target vertex id, found `five`"
        );
        assert_eq!(
            message(sparse("#\n0\t1\tNaN\n")),
            "corr.tsv: line 2: expected a finite confidence, found `NaN`"
        );
    }
}
