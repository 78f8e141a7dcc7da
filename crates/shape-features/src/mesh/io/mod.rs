//! Reading and writing OFF, OBJ and PLY files (policy on [`MeshFile`]).

use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use super::TriMesh;
use crate::error::MeshError;

mod obj;
mod off;
mod ply;

pub use obj::*;
pub use off::*;
pub use ply::*;

/// A mesh file format, chosen from a file extension or named explicitly.
///
/// # Example
/// ```
/// use shape_features::MeshFormat;
/// use std::path::Path;
/// assert_eq!(MeshFormat::from_path(Path::new("cat0.OFF"))?, MeshFormat::Off);
/// assert!(MeshFormat::from_path(Path::new("cat0.stl")).is_err());
/// # Ok::<(), shape_features::MeshError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum MeshFormat {
    /// Object File Format (`.off`), ASCII, including the `COFF`/`NOFF` variants.
    Off,
    /// Wavefront OBJ (`.obj`): `v` and `f` records.
    Obj,
    /// Stanford PLY (`.ply`): ASCII, binary little- or big-endian.
    Ply,
}

impl MeshFormat {
    /// The format named by the extension of `path` (case-insensitive).
    ///
    /// # Errors
    /// [`MeshError::UnsupportedFormat`] if the extension is not `off`, `obj` or `ply`.
    pub fn from_path(path: &Path) -> Result<Self, MeshError> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match extension.as_deref() {
            Some("off") => Ok(Self::Off),
            Some("obj") => Ok(Self::Obj),
            Some("ply") => Ok(Self::Ply),
            _ => Err(MeshError::UnsupportedFormat {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// A mesh read from a file, with what the reader did to make it a [`TriMesh`].
///
/// All readers ([`read_mesh`], [`parse_mesh`], [`parse_off`], [`parse_obj`],
/// [`parse_ply`]) share one policy, so a mesh means the same thing whatever
/// its format:
///
/// - Polygons with more than three corners are triangulated as fans around
///   their first corner: `a b c d e` becomes `a b c`, `a c d`, `a d e`.
/// - A fan triangle that uses a vertex twice (from a face such as `3 4 4 5`)
///   is dropped and counted in [`MeshFile::degenerate_triangles_dropped`]
///   instead of failing the whole file; [`TriMesh`] cannot hold it.
/// - Faces with fewer than three corners, indices out of range, non-numeric
///   tokens, NaN or infinite coordinates, counts that do not match the data
///   and files without faces are errors ([`MeshError::Parse`]) naming the
///   file, the line or element, and the problem.
/// - Header counts are checked against the size of the file before anything
///   is allocated, so a header announcing 10^15 vertices fails at once.
/// - Nothing but whitespace and comments may follow the announced data.
///
/// Writers produce the whole file in memory, write it to a temporary file in
/// the destination directory and rename it into place, so an interrupted run
/// never leaves a half-written mesh behind.
///
/// # Example
/// ```
/// use shape_features::{parse_off, MeshFormat};
/// // A pentagon (three fan triangles) and a face using vertex 4 twice.
/// let off = b"OFF\n6 2 0\n0 0 0\n1 0 0\n2 1 0\n1 2 0\n0 1 0\n0 0 1\n5 0 1 2 3 4\n4 0 4 4 5\n";
/// let file = parse_off(off, "fan.off".as_ref())?;
/// assert_eq!(file.format, MeshFormat::Off);
/// assert_eq!(file.mesh.faces(), &[[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]]);
/// assert_eq!(file.polygons_triangulated, 2);
/// assert_eq!(file.degenerate_triangles_dropped, 1);
/// # Ok::<(), shape_features::MeshError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MeshFile {
    /// The triangle mesh, vertices in file order (vertex ids are the file's).
    pub mesh: TriMesh,
    /// The format it was read from.
    pub format: MeshFormat,
    /// Number of polygons with more than three corners that were triangulated as fans.
    pub polygons_triangulated: usize,
    /// Number of fan triangles dropped because they use a vertex twice.
    pub degenerate_triangles_dropped: usize,
}

/// Reads a mesh file, choosing the format from the extension (case-insensitive).
///
/// See [`MeshFile`] for the policy on polygons, degenerate faces and errors.
///
/// # Errors
/// [`MeshError::UnsupportedFormat`] for an unknown extension,
/// [`MeshError::Io`] if the file cannot be read, [`MeshError::Parse`] if its
/// content is not a valid mesh.
///
/// # Example
/// ```
/// use shape_features::{icosphere, read_mesh, write_off};
/// let sphere = icosphere(1);
/// let path = std::env::temp_dir().join(format!("doc-read-mesh-{}.off", std::process::id()));
/// write_off(&path, &sphere)?;
/// let file = read_mesh(&path)?;
/// assert_eq!(file.mesh, sphere);
/// # std::fs::remove_file(&path).unwrap();
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn read_mesh(path: impl AsRef<Path>) -> Result<MeshFile, MeshError> {
    let path = path.as_ref();
    let format = MeshFormat::from_path(path)?;
    let bytes = std::fs::read(path).map_err(|source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_mesh(&bytes, format, path)
}

/// Parses a mesh held in memory.
///
/// `name` is only used in error messages (it need not exist on disk).
///
/// # Errors
/// [`MeshError::Parse`] if `bytes` is not a valid mesh in `format`.
///
/// # Example
/// ```
/// use shape_features::{parse_mesh, MeshFormat};
/// let obj = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
/// let file = parse_mesh(obj, MeshFormat::Obj, "quad.obj".as_ref())?;
/// assert_eq!(file.mesh.faces(), &[[0, 1, 2], [0, 2, 3]]);
/// assert_eq!(file.polygons_triangulated, 1);
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn parse_mesh(bytes: &[u8], format: MeshFormat, name: &Path) -> Result<MeshFile, MeshError> {
    match format {
        MeshFormat::Off => parse_off(bytes, name),
        MeshFormat::Obj => parse_obj(bytes, name),
        MeshFormat::Ply => parse_ply(bytes, name),
    }
}

pub(crate) fn parse_error(
    path: &Path,
    location: impl Into<String>,
    message: impl Into<String>,
) -> MeshError {
    MeshError::Parse {
        path: path.to_path_buf(),
        location: location.into(),
        message: message.into(),
    }
}

/// Collects polygons as fan triangles and counts what it had to do.
pub(crate) struct FaceSink {
    pub(crate) faces: Vec<[usize; 3]>,
    polygons_triangulated: usize,
    degenerate_triangles_dropped: usize,
}

impl FaceSink {
    pub(crate) fn with_capacity(capacity: usize) -> Self {
        Self {
            faces: Vec::with_capacity(capacity),
            polygons_triangulated: 0,
            degenerate_triangles_dropped: 0,
        }
    }

    /// Adds a polygon of at least three corners, already range-checked.
    pub(crate) fn push_polygon(&mut self, polygon: &[usize]) {
        debug_assert!(polygon.len() >= 3);
        if polygon.len() > 3 {
            self.polygons_triangulated += 1;
        }
        let a = polygon[0];
        for pair in polygon[1..].windows(2) {
            let (b, c) = (pair[0], pair[1]);
            if a == b || b == c || a == c {
                self.degenerate_triangles_dropped += 1;
            } else {
                self.faces.push([a, b, c]);
            }
        }
    }

    /// Validates and builds the mesh.
    pub(crate) fn finish(
        self,
        vertices: Vec<[f64; 3]>,
        format: MeshFormat,
        path: &Path,
    ) -> Result<MeshFile, MeshError> {
        if vertices.is_empty() {
            return Err(parse_error(path, "file", "no vertices"));
        }
        if self.faces.is_empty() {
            let message = if self.degenerate_triangles_dropped > 0 {
                format!(
                    "no faces: all {} triangles use a vertex twice",
                    self.degenerate_triangles_dropped
                )
            } else {
                "no faces".to_owned()
            };
            return Err(parse_error(path, "file", message));
        }
        // The readers check coordinates and indices with precise locations;
        // this only catches what they missed, as a parse error all the same.
        let mesh = TriMesh::new(vertices, self.faces)
            .map_err(|e| parse_error(path, "file", e.to_string()))?;
        Ok(MeshFile {
            mesh,
            format,
            polygons_triangulated: self.polygons_triangulated,
            degenerate_triangles_dropped: self.degenerate_triangles_dropped,
        })
    }
}

/// Line cursor over raw bytes (1-based line numbers, `\r\n` tolerated).
pub(crate) struct Lines<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Self {
            bytes,
            pos: 0,
            line: 0,
        }
    }

    /// Byte offset of the start of the next line.
    pub(crate) fn position(&self) -> usize {
        self.pos
    }

    /// Number of the last line returned.
    pub(crate) fn line_number(&self) -> usize {
        self.line
    }

    /// The next line without its terminator.
    pub(crate) fn next_line(&mut self) -> Option<&'a [u8]> {
        if self.pos >= self.bytes.len() {
            return None;
        }
        let rest = &self.bytes[self.pos..];
        let end = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        self.pos += (end + 1).min(rest.len());
        self.line += 1;
        let mut line = &rest[..end];
        if let [head @ .., b'\r'] = line {
            line = head;
        }
        Some(line)
    }

    /// The next line that is not blank after removing a `#` comment.
    pub(crate) fn next_content_line(&mut self) -> Option<&'a [u8]> {
        while let Some(line) = self.next_line() {
            let line = strip_comment(line);
            if line.iter().any(|b| !b.is_ascii_whitespace()) {
                return Some(line);
            }
        }
        None
    }
}

pub(crate) fn strip_comment(line: &[u8]) -> &[u8] {
    match line.iter().position(|&b| b == b'#') {
        Some(i) => &line[..i],
        None => line,
    }
}

/// Whitespace-separated tokens of a line.
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(u8::is_ascii_whitespace)
        .filter(|t| !t.is_empty())
}

/// A token for an error message (lossy, shortened).
pub(crate) fn shown(token: &[u8]) -> String {
    let text = String::from_utf8_lossy(token);
    if text.chars().count() > 40 {
        format!("{}...", text.chars().take(40).collect::<String>())
    } else {
        text.into_owned()
    }
}

pub(crate) fn parse_f64(token: &[u8]) -> Option<f64> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

pub(crate) fn parse_i64(token: &[u8]) -> Option<i64> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

pub(crate) fn parse_usize(token: &[u8]) -> Option<usize> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

/// Appends `value` in the shortest form that parses back to the same bits.
pub(crate) fn push_f64(out: &mut Vec<u8>, value: f64) {
    write!(out, "{value:?}").expect("writing to a Vec cannot fail");
}

/// Writes `bytes` to `path` through a temporary file in the same directory
/// and a rename, so `path` is either the old file or the complete new one.
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), MeshError> {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let io_error = |source| MeshError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file_name = path.file_name().ok_or_else(|| {
        io_error(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "path has no file name",
        ))
    })?;
    let dir = match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    };
    let temporary = dir.join(format!(
        ".{}.{}-{}.tmp",
        file_name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut file = std::fs::File::create_new(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&temporary, path)
    })();
    if let Err(source) = result {
        // Best effort: the write already failed and that error is reported;
        // a leftover temporary file is harmless and clearly named.
        let _ = std::fs::remove_file(&temporary);
        return Err(io_error(source));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fan_triangulation_and_degenerate_triangles() {
        let mut sink = FaceSink::with_capacity(0);
        sink.push_polygon(&[0, 1, 2, 3, 4]);
        sink.push_polygon(&[3, 4, 4, 5]);
        assert_eq!(sink.faces, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [3, 4, 5]]);
        assert_eq!(sink.polygons_triangulated, 2);
        assert_eq!(sink.degenerate_triangles_dropped, 1);
    }

    #[test]
    fn lines_and_tokens() {
        let mut lines = Lines::new(b"a b\r\n\n  # only a comment\nc  d # e\n");
        assert_eq!(lines.next_content_line(), Some(&b"a b"[..]));
        assert_eq!(lines.line_number(), 1);
        let line = lines.next_content_line().unwrap();
        assert_eq!(lines.line_number(), 4);
        assert_eq!(tokens(line).collect::<Vec<_>>(), vec![&b"c"[..], &b"d"[..]]);
        assert_eq!(lines.next_content_line(), None);
    }

    #[test]
    fn shortest_float_form_round_trips() {
        for value in [0.1, -1e-300, 1e300, 1.0 / 3.0, f64::MIN_POSITIVE, 5e-324] {
            let mut out = Vec::new();
            push_f64(&mut out, value);
            assert_eq!(parse_f64(&out).unwrap().to_bits(), value.to_bits());
        }
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir =
            std::env::temp_dir().join(format!("shape-features-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.off");
        write_atomically(&path, b"first").unwrap();
        write_atomically(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        let entries = std::fs::read_dir(&dir).unwrap().count();
        assert_eq!(entries, 1);
        let missing = dir.join("no-such-dir").join("y.off");
        assert!(matches!(
            write_atomically(&missing, b"x"),
            Err(MeshError::Io { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
