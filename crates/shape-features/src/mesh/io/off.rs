//! Object File Format (OFF), ASCII.

use std::path::Path;

use super::{
    FaceSink, Lines, MeshFile, MeshFormat, parse_error, parse_f64, parse_usize, push_f64, shown,
    tokens, write_atomically,
};
use crate::error::MeshError;
use crate::mesh::TriMesh;

/// Smallest number of bytes any vertex or face line can take (one character
/// and a newline): counts beyond this are refused before allocating, while
/// short but plausible files still get the precise error of their first bad line.
const MIN_LINE_BYTES: usize = 2;
/// Smallest number of bytes a valid vertex line takes (`0 0 0\n`), used to
/// bound the initial allocation.
const MIN_VERTEX_BYTES: usize = 6;

/// Parses an ASCII OFF file held in memory.
///
/// Accepts the `OFF` keyword with the optional `ST`, `C` and `N` prefixes
/// (texture coordinates, colours and normals after `x y z` are ignored), the
/// counts on the keyword line or the next one (the edge count is optional and
/// ignored), `#` comments and blank lines anywhere. Each vertex is one line
/// starting with `x y z`; each face is one line `k i_1 ... i_k` with 0-based
/// indices, anything after the `k` indices (a face colour) is ignored.
/// Polygons are triangulated as fans; see the policy documented on [`MeshFile`].
///
/// Binary OFF and 4-D or n-D OFF (`4OFF`, `nOFF`) are not supported.
///
/// # Errors
/// [`MeshError::Parse`] naming `name`, the line and the problem: a bad
/// header, counts larger than the file can hold, fewer vertex or face lines
/// than announced, non-numeric or non-finite values, a face with fewer than
/// three vertices or an index out of range, no faces, or anything but
/// comments after the last face.
///
/// # Example
/// ```
/// use shape_features::parse_off;
/// let off = b"OFF\n# a unit square\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
/// let file = parse_off(off, "square.off".as_ref())?;
/// assert_eq!(file.mesh.n_faces(), 2);
/// assert!((file.mesh.area() - 1.0).abs() < 1e-15);
/// let bad = b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n";
/// let message = parse_off(bad, "bad.off".as_ref()).unwrap_err().to_string();
/// assert!(message.contains("line 6") && message.contains("vertex 7"));
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn parse_off(bytes: &[u8], name: &Path) -> Result<MeshFile, MeshError> {
    let mut lines = Lines::new(bytes);
    let at = |line: usize| format!("line {line}");

    let Some(header) = lines.next_content_line() else {
        return Err(parse_error(
            name,
            "line 1",
            "empty file, expected an OFF header",
        ));
    };
    let mut header_tokens = tokens(header);
    let keyword = header_tokens.next().unwrap_or_default();
    check_keyword(keyword).map_err(|m| parse_error(name, at(lines.line_number()), m))?;

    let mut counts: Vec<&[u8]> = header_tokens.collect();
    if counts.is_empty() {
        let Some(line) = lines.next_content_line() else {
            return Err(parse_error(
                name,
                at(lines.line_number() + 1),
                "file ends before the vertex and face counts",
            ));
        };
        counts = tokens(line).collect();
    }
    let count_line = lines.line_number();
    if counts.len() < 2 || counts.len() > 3 {
        return Err(parse_error(
            name,
            at(count_line),
            format!(
                "bad header: expected `vertices faces [edges]`, found {} values",
                counts.len()
            ),
        ));
    }
    let mut parsed = [0usize; 3];
    for (slot, token) in parsed.iter_mut().zip(&counts) {
        *slot = parse_usize(token).ok_or_else(|| {
            parse_error(
                name,
                at(count_line),
                format!(
                    "bad header: count `{}` is not a non-negative integer",
                    shown(token)
                ),
            )
        })?;
    }
    let [n_vertices, n_faces, _] = parsed;
    if n_vertices == 0 {
        return Err(parse_error(
            name,
            at(count_line),
            "header announces no vertices",
        ));
    }
    if n_faces == 0 {
        return Err(parse_error(
            name,
            at(count_line),
            "no faces: header announces 0 faces",
        ));
    }
    let remaining = bytes.len() - lines.position();
    let needed = n_vertices
        .saturating_add(n_faces)
        .saturating_mul(MIN_LINE_BYTES);
    if needed > remaining + 1 {
        return Err(parse_error(
            name,
            at(count_line),
            format!(
                "header announces {n_vertices} vertices and {n_faces} faces, \
                 more than the {remaining} remaining bytes can hold"
            ),
        ));
    }

    let mut vertices = Vec::with_capacity(n_vertices.min(remaining / MIN_VERTEX_BYTES));
    for v in 0..n_vertices {
        let Some(line) = lines.next_content_line() else {
            return Err(parse_error(
                name,
                at(lines.line_number() + 1),
                format!("file ends after {v} of {n_vertices} vertices"),
            ));
        };
        let mut p = [0.0; 3];
        let mut values = tokens(line);
        for (k, c) in p.iter_mut().enumerate() {
            let Some(token) = values.next() else {
                return Err(parse_error(
                    name,
                    at(lines.line_number()),
                    format!("vertex {v}: expected 3 coordinates, found {k}"),
                ));
            };
            *c = parse_f64(token).ok_or_else(|| {
                parse_error(
                    name,
                    at(lines.line_number()),
                    format!("vertex {v}: `{}` is not a number", shown(token)),
                )
            })?;
            if !c.is_finite() {
                return Err(parse_error(
                    name,
                    at(lines.line_number()),
                    format!("vertex {v} has a non-finite coordinate `{}`", shown(token)),
                ));
            }
        }
        vertices.push(p);
    }

    let mut sink = FaceSink::with_capacity(n_faces.min(remaining / MIN_VERTEX_BYTES));
    let mut polygon = Vec::new();
    for f in 0..n_faces {
        let Some(line) = lines.next_content_line() else {
            return Err(parse_error(
                name,
                at(lines.line_number() + 1),
                format!("file ends after {f} of {n_faces} faces"),
            ));
        };
        let here = lines.line_number();
        let mut values = tokens(line);
        let first = values.next().unwrap_or_default();
        let corners = parse_usize(first).ok_or_else(|| {
            parse_error(
                name,
                at(here),
                format!(
                    "face {f}: vertex count `{}` is not a non-negative integer",
                    shown(first)
                ),
            )
        })?;
        if corners < 3 {
            return Err(parse_error(
                name,
                at(here),
                format!("face {f} has {corners} vertices, at least 3 are needed"),
            ));
        }
        polygon.clear();
        for k in 0..corners {
            let Some(token) = values.next() else {
                return Err(parse_error(
                    name,
                    at(here),
                    format!("face {f} announces {corners} vertices but lists {k}"),
                ));
            };
            let index = parse_usize(token).ok_or_else(|| {
                parse_error(
                    name,
                    at(here),
                    format!("face {f}: `{}` is not a vertex index", shown(token)),
                )
            })?;
            if index >= n_vertices {
                return Err(parse_error(
                    name,
                    at(here),
                    format!(
                        "face {f} refers to vertex {index}, but the file has {n_vertices} vertices"
                    ),
                ));
            }
            polygon.push(index);
        }
        sink.push_polygon(&polygon);
    }
    if lines.next_content_line().is_some() {
        return Err(parse_error(
            name,
            at(lines.line_number()),
            format!("trailing data after the {n_faces} announced faces"),
        ));
    }
    sink.finish(vertices, MeshFormat::Off, name)
}

fn check_keyword(keyword: &[u8]) -> Result<(), String> {
    let Some(prefix) = keyword.strip_suffix(b"OFF") else {
        return Err(format!(
            "bad header: expected `OFF`, found `{}`",
            super::shown(keyword)
        ));
    };
    if prefix.contains(&b'4') || prefix.contains(&b'n') {
        return Err(format!(
            "bad header: `{}` (only 3-D OFF is supported)",
            shown(keyword)
        ));
    }
    let known = [
        &b""[..],
        b"ST",
        b"C",
        b"N",
        b"STC",
        b"STN",
        b"CN",
        b"STCN",
        b"NC",
    ];
    if !known.contains(&prefix) {
        return Err(format!(
            "bad header: unknown OFF variant `{}`",
            shown(keyword)
        ));
    }
    Ok(())
}

/// The OFF text of `mesh`: `OFF`, counts, one `x y z` line per vertex, one
/// `3 a b c` line per face.
///
/// Coordinates are written in the shortest decimal form that parses back to
/// the same `f64`, so [`parse_off`] returns a mesh bitwise equal to `mesh`.
///
/// # Example
/// ```
/// use shape_features::{grid, off_bytes, parse_off};
/// let plane = grid(3, 2, 1.0, 0.5);
/// let back = parse_off(&off_bytes(&plane), "plane.off".as_ref())?;
/// assert_eq!(back.mesh, plane);
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn off_bytes(mesh: &TriMesh) -> Vec<u8> {
    let mut out = Vec::with_capacity(32 * mesh.n_vertices() + 16 * mesh.n_faces() + 32);
    out.extend_from_slice(format!("OFF\n{} {} 0\n", mesh.n_vertices(), mesh.n_faces()).as_bytes());
    for p in mesh.vertices() {
        push_f64(&mut out, p[0]);
        out.push(b' ');
        push_f64(&mut out, p[1]);
        out.push(b' ');
        push_f64(&mut out, p[2]);
        out.push(b'\n');
    }
    for [a, b, c] in mesh.faces() {
        out.extend_from_slice(format!("3 {a} {b} {c}\n").as_bytes());
    }
    out
}

/// Writes `mesh` as an ASCII OFF file ([`off_bytes`]), atomically: the data
/// goes to a temporary file in the same directory, which is then renamed.
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be written.
///
/// # Example
/// ```
/// use shape_features::{icosphere, read_mesh, write_off};
/// let path = std::env::temp_dir().join(format!("doc-write-off-{}.off", std::process::id()));
/// write_off(&path, &icosphere(0))?;
/// assert_eq!(read_mesh(&path)?.mesh.n_faces(), 20);
/// # std::fs::remove_file(&path).unwrap();
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn write_off(path: impl AsRef<Path>, mesh: &TriMesh) -> Result<(), MeshError> {
    write_atomically(path.as_ref(), &off_bytes(mesh))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{cylinder, grid, icosphere, torus};

    fn parse(text: &str) -> Result<MeshFile, MeshError> {
        parse_off(text.as_bytes(), Path::new("test.off"))
    }

    fn message(text: &str) -> String {
        parse(text).unwrap_err().to_string()
    }

    #[test]
    fn single_triangle() {
        let file = parse("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n").unwrap();
        assert_eq!(file.mesh.faces(), &[[0, 1, 2]]);
        assert_eq!(file.mesh.vertices()[1], [1.0, 0.0, 0.0]);
        assert_eq!(file.polygons_triangulated, 0);
    }

    #[test]
    fn hand_written_cube() {
        let cube = "OFF\n8 6 12\n\
            0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n\
            4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n";
        let file = parse(cube).unwrap();
        assert_eq!(file.mesh.n_vertices(), 8);
        assert_eq!(file.mesh.n_faces(), 12);
        assert_eq!(file.polygons_triangulated, 6);
        assert!((file.mesh.area() - 6.0).abs() < 1e-15);
        // Outward orientation: the signed volume is +1.
        let volume: f64 = (0..12)
            .map(|f| {
                let [a, b, c] = file.mesh.face_corners(f);
                crate::mesh::dot(a, crate::mesh::cross(b, c)) / 6.0
            })
            .sum();
        assert!((volume - 1.0).abs() < 1e-15);
    }

    #[test]
    fn variants_comments_and_extra_data() {
        let coff = "# leading comment\nCOFF 3 1 0 # counts on the keyword line\n\
            0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n\n0 1 0 0 0 255 255\n3 0 1 2 10 20 30\n  \n# end\n";
        let file = parse(coff).unwrap();
        assert_eq!(file.mesh.n_faces(), 1);
        let noff = "NOFF\r\n3 1\r\n0 0 0 0 0 1\r\n1 0 0 0 0 1\r\n0 1 0 0 0 1\r\n3 2 1 0";
        assert_eq!(parse(noff).unwrap().mesh.faces(), &[[2, 1, 0]]);
    }

    #[test]
    fn repeated_index_faces_are_dropped_and_counted() {
        let text = "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n4 1 3 3 2\n";
        let file = parse(text).unwrap();
        assert_eq!(file.mesh.faces(), &[[0, 1, 2], [1, 3, 2]]);
        assert_eq!(file.degenerate_triangles_dropped, 1);
        let all_bad = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 1\n";
        assert!(message(all_bad).contains("no faces"));
    }

    #[test]
    fn errors_name_line_and_problem() {
        let cases = [
            ("", "empty file"),
            ("PLY\n3 1 0\n", "expected `OFF`"),
            ("4OFF\n3 1 0\n", "only 3-D"),
            ("OFF\n3\n", "bad header"),
            ("OFF\nthree 1 0\n", "not a non-negative integer"),
            ("OFF\n-3 1 0\n", "not a non-negative integer"),
            ("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "no faces"),
            ("OFF\n0 1 0\n3 0 1 2\n", "no vertices"),
            ("OFF\n1000000000000000 1 0\n0 0 0\n", "remaining bytes"),
            (
                "OFF\n3 1 0\n0.000 0 0\n1.000 0 0\n0.000 1 0\n",
                "line 6: file ends after 0 of 1 faces",
            ),
            (
                "OFF\n3 1 0\n0.000000 0 0\n1.000000 0 0\n",
                "ends after 2 of 3 vertices",
            ),
            (
                "OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n",
                "line 4: vertex 1: `x` is not a number",
            ),
            (
                "OFF\n3 1 0\n0 0 0\n1.0 0.0\n0 1 0\n3 0 1 2\n",
                "expected 3 coordinates, found 2",
            ),
            ("OFF\n3 1 0\n0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", "non-finite"),
            ("OFF\n3 1 0\n0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n", "non-finite"),
            (
                "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n",
                "face 0 has 2 vertices",
            ),
            (
                "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1\n",
                "announces 3 vertices but lists 2",
            ),
            (
                "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
                "line 6: face 0 refers to vertex 3",
            ),
            (
                "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n",
                "not a vertex index",
            ),
            (
                "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n",
                "line 7: trailing data",
            ),
        ];
        for (text, expected) in cases {
            let m = message(text);
            assert!(m.starts_with("test.off: "), "{m}");
            assert!(m.contains(expected), "{text:?}: {m} (expected {expected})");
        }
    }

    #[test]
    fn round_trip_is_bitwise() {
        for mesh in [
            icosphere(2),
            grid(4, 3, 2.0, 1.0),
            cylinder(1.0, 2.0, 16, 3),
            torus(2.0, 0.5, 12, 8),
        ] {
            let scaled = mesh
                .map_vertices(|p| p.map(|c| c * std::f64::consts::PI * 1e-7))
                .unwrap();
            let back = parse_off(&off_bytes(&scaled), Path::new("x.off")).unwrap();
            assert_eq!(back.mesh, scaled);
        }
    }
}
