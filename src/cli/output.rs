//! Helpers shared by the subcommands: loading meshes and configurations,
//! writing result files atomically, progress on stderr.

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use shape_corr::MatchConfig;
use shape_features::{MeshFile, TriMesh, read_mesh};
use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Reads a mesh, with the file name in every error.
pub(crate) fn load_mesh(path: &Path) -> anyhow::Result<TriMesh> {
    Ok(load_mesh_file(path)?.mesh)
}

/// Reads a mesh file with what the reader did to it. The error names the
/// file, the place and the problem on one line; it is flattened so that the
/// I/O cause it already shows is not repeated by the cause chain.
pub(crate) fn load_mesh_file(path: &Path) -> anyhow::Result<MeshFile> {
    read_mesh(path).map_err(|e| anyhow::anyhow!("{e}"))
}

/// The `--config` and `--seed` options of the subcommands that match.
#[derive(Debug, clap::Args)]
pub struct ConfigArgs {
    /// Parameters in TOML (any subset of the fields in docs/parameters.md).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Seed of every random choice (overrides the configuration).
    #[arg(long)]
    pub seed: Option<u64>,
}

impl ConfigArgs {
    /// The configuration these options name (see [`load_config`]).
    pub(crate) fn load(&self) -> anyhow::Result<MatchConfig> {
        load_config(self.config.as_deref(), self.seed)
    }

    /// [`ConfigArgs::load`], with the text of the `--config` file (`None`
    /// without one), read once, for callers that inspect what it names.
    pub(crate) fn load_with_text(&self) -> anyhow::Result<(MatchConfig, Option<String>)> {
        load_config_and_text(self.config.as_deref(), self.seed)
    }
}

/// The configuration of `--config FILE.toml` (or the defaults), with `--seed`
/// applied on top.
pub(crate) fn load_config(path: Option<&Path>, seed: Option<u64>) -> anyhow::Result<MatchConfig> {
    Ok(load_config_and_text(path, seed)?.0)
}

/// [`load_config`] and the file's text (`None` without a file).
fn load_config_and_text(
    path: Option<&Path>,
    seed: Option<u64>,
) -> anyhow::Result<(MatchConfig, Option<String>)> {
    let text = path
        .map(|path| {
            std::fs::read_to_string(path)
                .with_context(|| format!("{}: cannot read", path.display()))
        })
        .transpose()?;
    let config = parse_config(path.zip(text.as_deref()), seed)?;
    Ok((config, text))
}

/// The configuration in `file` (its path and text; the defaults without
/// one), with `seed` applied on top, validated.
fn parse_config(file: Option<(&Path, &str)>, seed: Option<u64>) -> anyhow::Result<MatchConfig> {
    let mut config = match file {
        Some((path, text)) => {
            toml::from_str::<MatchConfig>(text).map_err(|e| {
                // One line: the line number of the offending span, then
                // toml's message with its own line breaks folded.
                let line = e
                    .span()
                    .map(|span| format!("line {}: ", 1 + text[..span.start].matches('\n').count()))
                    .unwrap_or_default();
                let message: Vec<&str> = e.message().lines().map(str::trim).collect();
                anyhow::anyhow!(
                    "{}: {line}{}",
                    path.display(),
                    message.join("; ").trim_end_matches('.')
                )
            })?
        }
        None => MatchConfig::default(),
    };
    if let Some(seed) = seed {
        config.seed = seed;
    }
    config.validate().with_context(|| {
        file.map_or_else(|| "defaults".to_owned(), |(p, _)| p.display().to_string())
    })?;
    Ok(config)
}

/// The directory `path` will be written into (`.` for a bare file name).
fn parent_directory(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// The temporary file beside `path` that [`write_atomically`] renames over it.
fn temporary_path(path: &Path) -> anyhow::Result<PathBuf> {
    let name = path
        .file_name()
        .with_context(|| format!("{}: not a file name", path.display()))?;
    Ok(parent_directory(path).join(format!(
        ".{}.tmp{}",
        name.to_string_lossy(),
        std::process::id()
    )))
}

/// Writes `bytes` to a temporary file beside `path` and renames it over
/// `path`, so a failed run never leaves a half-written result.
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    write_files_atomically(&[(path, bytes)])
}

/// Writes several result files all or nothing (as far as the file system
/// allows): every file goes to a temporary beside its destination first, and
/// only when all of them are written are they renamed into place. On failure
/// every temporary is removed and no destination is touched.
pub(crate) fn write_files_atomically(files: &[(&Path, &[u8])]) -> anyhow::Result<()> {
    let mut temporaries: Vec<PathBuf> = Vec::with_capacity(files.len());
    let written = files.iter().try_for_each(|&(path, bytes)| {
        let temporary = temporary_path(path)?;
        let result = std::fs::File::create(&temporary)
            .and_then(|mut file| file.write_all(bytes).and_then(|()| file.sync_all()));
        // Even a failed create may leave nothing; removal below ignores that.
        temporaries.push(temporary);
        result.with_context(|| format!("{}: cannot write", path.display()))
    });
    let renamed = written.and_then(|()| {
        files
            .iter()
            .zip(&temporaries)
            .try_for_each(|(&(path, _), temporary)| {
                std::fs::rename(temporary, path)
                    .with_context(|| format!("{}: cannot write", path.display()))
            })
    });
    if renamed.is_err() {
        for temporary in &temporaries {
            let _ = std::fs::remove_file(temporary);
        }
    }
    renamed
}

/// Fails early, before any long computation, if `path` cannot be written
/// because its directory does not exist or is not a directory.
pub(crate) fn check_output_path(path: &Path) -> anyhow::Result<()> {
    let directory = parent_directory(path);
    if !directory.is_dir() {
        anyhow::bail!(
            "{}: cannot write: {} is not an existing directory",
            path.display(),
            directory.display()
        );
    }
    if path.is_dir() {
        anyhow::bail!("{}: cannot write: is a directory", path.display());
    }
    Ok(())
}

/// Progress of a subcommand's long stages on stderr: a spinner per stage
/// when stderr is a terminal, one plain line per stage otherwise, nothing
/// when quiet.
pub(crate) struct Progress {
    mode: ProgressMode,
    prefix: &'static str,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum ProgressMode {
    Quiet,
    Lines,
    Spinners,
}

impl Progress {
    /// Progress for the subcommand named `prefix` (`"shapematch match"`).
    pub(crate) fn new(prefix: &'static str, quiet: bool) -> Self {
        let mode = if quiet {
            ProgressMode::Quiet
        } else if std::io::stderr().is_terminal() {
            ProgressMode::Spinners
        } else {
            ProgressMode::Lines
        };
        Self { mode, prefix }
    }

    /// Starts a stage described by `message`; it ends with
    /// [`ProgressStage::finish`] (or silently when dropped, for example on
    /// an error, so the error message stands alone on its line).
    pub(crate) fn stage(&self, message: &str) -> ProgressStage {
        let bar = match self.mode {
            ProgressMode::Quiet => None,
            ProgressMode::Lines => {
                eprintln!("{}: {message}", self.prefix);
                None
            }
            ProgressMode::Spinners => {
                let bar = ProgressBar::new_spinner().with_message(message.to_owned());
                bar.set_style(
                    ProgressStyle::with_template("{spinner} {prefix}: {msg} ({elapsed})")
                        .expect("a valid template")
                        .tick_chars("⠋⠙⠹⠸⠼⠴⠦⠧⠇⠏ "),
                );
                bar.set_prefix(self.prefix);
                bar.enable_steady_tick(Duration::from_millis(100));
                Some(bar)
            }
        };
        ProgressStage {
            bar,
            message: message.to_owned(),
            start: Instant::now(),
        }
    }

    /// A one-off message (a line, unless quiet).
    pub(crate) fn note(&self, message: &str) {
        if self.mode != ProgressMode::Quiet {
            eprintln!("{}: {message}", self.prefix);
        }
    }
}

/// One running stage of a [`Progress`].
pub(crate) struct ProgressStage {
    bar: Option<ProgressBar>,
    message: String,
    start: Instant,
}

impl ProgressStage {
    /// Ends the stage; a spinner is replaced by the message and its time.
    pub(crate) fn finish(self) {
        if let Some(bar) = &self.bar {
            bar.set_style(
                ProgressStyle::with_template("✓ {prefix}: {msg}").expect("a valid template"),
            );
            bar.finish_with_message(format!(
                "{} ({:.1} s)",
                self.message,
                self.start.elapsed().as_secs_f64()
            ));
        }
    }
}

impl Drop for ProgressStage {
    fn drop(&mut self) {
        if let Some(bar) = &self.bar
            && !bar.is_finished()
        {
            bar.finish_and_clear();
        }
    }
}

/// The sparse correspondence file: a `#` header, then
/// `src_vertex<TAB>tgt_vertex<TAB>confidence` per line, 0-based.
pub(crate) fn sparse_tsv(correspondences: &[shape_corr::Correspondence]) -> String {
    let mut text = String::from("# src_vertex\ttgt_vertex\tconfidence\n");
    for c in correspondences {
        writeln!(text, "{}\t{}\t{:.6}", c.source, c.target, c.confidence)
            .expect("writing to a String");
    }
    text
}

/// The map file: one 0-based target vertex per source vertex, one per line.
pub(crate) fn map_txt(p2p_12: &[usize]) -> String {
    let mut text = String::with_capacity(p2p_12.len() * 7);
    for v in p2p_12 {
        text.push_str(&v.to_string());
        text.push('\n');
    }
    text
}

/// A seeded permutation of `0..n` (Fisher-Yates on a 64-bit LCG):
/// `new_of_old[v]` is the new id of vertex `v`. Used to shuffle the vertices
/// of inputs whose numbering would otherwise reveal the correspondence.
pub(crate) fn vertex_shuffle(n: usize, seed: u64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    let mut state = seed ^ 0x9E37_79B9_7F4A_7C15;
    for i in (1..n).rev() {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        order.swap(i, (state >> 33) as usize % (i + 1));
    }
    order
}
