//! Helpers shared by the subcommands: loading meshes and configurations,
//! writing result files atomically.

use anyhow::Context;
use shape_corr::MatchConfig;
use shape_features::{TriMesh, read_mesh};
use std::io::Write;
use std::path::Path;

/// Reads a mesh, with the file name in every error.
pub(crate) fn load_mesh(path: &Path) -> anyhow::Result<TriMesh> {
    Ok(read_mesh(path)?.mesh)
}

/// The configuration of `--config FILE.toml` (or the defaults), with `--seed`
/// applied on top.
pub(crate) fn load_config(path: Option<&Path>, seed: Option<u64>) -> anyhow::Result<MatchConfig> {
    let mut config = match path {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("{}: cannot read", path.display()))?;
            toml::from_str::<MatchConfig>(&text).map_err(|e| {
                anyhow::anyhow!("{}: {}", path.display(), e.message().trim_end_matches('.'))
            })?
        }
        None => MatchConfig::default(),
    };
    if let Some(seed) = seed {
        config.seed = seed;
    }
    config
        .validate()
        .with_context(|| path.map_or_else(|| "defaults".to_owned(), |p| p.display().to_string()))?;
    Ok(config)
}

/// Writes `bytes` to a temporary file beside `path` and renames it over
/// `path`, so a failed run never leaves a half-written result.
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let directory = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .with_context(|| format!("{}: not a file name", path.display()))?;
    let temporary = directory.join(format!(
        ".{}.tmp{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = std::fs::File::create(&temporary)
        .and_then(|mut file| file.write_all(bytes).and_then(|()| file.sync_all()))
        .and_then(|()| std::fs::rename(&temporary, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result.with_context(|| format!("{}: cannot write", path.display()))
}

/// The sparse correspondence file: a `#` header, then
/// `src_vertex<TAB>tgt_vertex<TAB>confidence` per line, 0-based.
pub(crate) fn sparse_tsv(correspondences: &[shape_corr::Correspondence]) -> String {
    let mut text = String::from("# src_vertex\ttgt_vertex\tconfidence\n");
    for c in correspondences {
        text.push_str(&format!(
            "{}\t{}\t{:.6}\n",
            c.source, c.target, c.confidence
        ));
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
