//! Wavefront OBJ, vertices and faces only.

use std::path::Path;

use super::{
    FaceSink, Lines, MeshFile, MeshFormat, parse_error, parse_f64, parse_i64, shown, strip_comment,
    tokens,
};
use crate::error::MeshError;

/// Parses a Wavefront OBJ file held in memory.
///
/// Reads `v x y z` records (a trailing `w` or colour is ignored) and `f`
/// records whose corners are `v`, `v/vt`, `v//vn` or `v/vt/vn`; only the
/// position index `v` is used. Indices are 1-based; a negative index counts
/// back from the last vertex defined so far (`-1` is the latest). A face may
/// only use vertices defined before it. Every other record (`vt`, `vn`, `g`,
/// `o`, `s`, `usemtl`, `mtllib`, `l`, ...) is ignored, as are `#` comments.
/// Line continuations (`\` at the end of a line) are not supported. Polygons
/// are triangulated as fans; see the policy documented on [`MeshFile`].
///
/// # Errors
/// [`MeshError::Parse`] naming `name`, the line and the problem: a vertex
/// with fewer than three coordinates, a non-numeric or non-finite
/// coordinate, a face with fewer than three corners, an index that is not
/// an integer, is zero or is out of range, or no vertices or faces at all.
///
/// # Example
/// ```
/// use shape_features::parse_obj;
/// let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 -1//1\n";
/// let file = parse_obj(obj, "tri.obj".as_ref())?;
/// assert_eq!(file.mesh.faces(), &[[0, 1, 2]]);
/// let bad = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n";
/// let message = parse_obj(bad, "bad.obj".as_ref()).unwrap_err().to_string();
/// assert!(message.contains("line 4") && message.contains("vertex 4"));
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn parse_obj(bytes: &[u8], name: &Path) -> Result<MeshFile, MeshError> {
    let mut lines = Lines::new(bytes);
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    let mut sink = FaceSink::with_capacity(0);
    let mut polygon = Vec::new();
    let mut n_faces = 0usize;
    while let Some(raw) = lines.next_line() {
        let here = lines.line_number();
        let at = || format!("line {here}");
        let mut values = tokens(strip_comment(raw));
        match values.next() {
            Some(b"v") => {
                let v = vertices.len();
                let mut p = [0.0; 3];
                for (k, c) in p.iter_mut().enumerate() {
                    let Some(token) = values.next() else {
                        return Err(parse_error(
                            name,
                            at(),
                            format!("vertex {}: expected 3 coordinates, found {k}", v + 1),
                        ));
                    };
                    *c = parse_f64(token).ok_or_else(|| {
                        parse_error(
                            name,
                            at(),
                            format!("vertex {}: `{}` is not a number", v + 1, shown(token)),
                        )
                    })?;
                    if !c.is_finite() {
                        return Err(parse_error(
                            name,
                            at(),
                            format!(
                                "vertex {} has a non-finite coordinate `{}`",
                                v + 1,
                                shown(token)
                            ),
                        ));
                    }
                }
                vertices.push(p);
            }
            Some(b"f") => {
                n_faces += 1;
                polygon.clear();
                for token in values {
                    let position = token.split(|&b| b == b'/').next().unwrap_or_default();
                    let index = parse_i64(position).ok_or_else(|| {
                        parse_error(
                            name,
                            at(),
                            format!("face {n_faces}: `{}` is not a vertex index", shown(token)),
                        )
                    })?;
                    let defined = vertices.len();
                    let resolved = match index {
                        0 => None,
                        i if i > 0 => usize::try_from(i - 1).ok().filter(|&i| i < defined),
                        i => usize::try_from(i.unsigned_abs())
                            .ok()
                            .and_then(|back| defined.checked_sub(back)),
                    };
                    let Some(resolved) = resolved else {
                        return Err(parse_error(
                            name,
                            at(),
                            format!(
                                "face {n_faces} refers to vertex {index}, but {defined} vertices \
                                 are defined before it (OBJ indices start at 1)"
                            ),
                        ));
                    };
                    polygon.push(resolved);
                }
                if polygon.len() < 3 {
                    return Err(parse_error(
                        name,
                        at(),
                        format!(
                            "face {n_faces} has {} vertices, at least 3 are needed",
                            polygon.len()
                        ),
                    ));
                }
                sink.push_polygon(&polygon);
            }
            _ => {}
        }
    }
    sink.finish(vertices, MeshFormat::Obj, name)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(text: &str) -> String {
        parse_obj(text.as_bytes(), Path::new("test.obj"))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn all_corner_forms_and_negative_indices() {
        let text = "# square\no square\nv 0 0 0\nv 1 0 0 1.0\nv 1 1 0 0.5 0.5 0.5\nv 0 1 0\n\
            vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\ng top\ns off\nusemtl none\n\
            f 1 2/2 3/3/1\nf -4//1 -2 4\n";
        let file = parse_obj(text.as_bytes(), Path::new("sq.obj")).unwrap();
        assert_eq!(file.mesh.faces(), &[[0, 1, 2], [0, 2, 3]]);
        assert_eq!(file.mesh.vertices()[3], [0.0, 1.0, 0.0]);
    }

    #[test]
    fn quad_becomes_two_triangles() {
        let file = parse_obj(
            b"v 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nf 1 2 3 4\n",
            Path::new("q.obj"),
        )
        .unwrap();
        assert_eq!(file.mesh.n_faces(), 2);
        assert_eq!(file.polygons_triangulated, 1);
        assert!((file.mesh.area() - 2.0).abs() < 1e-15);
    }

    #[test]
    fn errors_name_line_and_problem() {
        let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        let cases = [
            (String::new(), "no vertices"),
            (tri.to_owned(), "no faces"),
            (
                format!("{tri}f 1 2 2\n"),
                "no faces: all 1 triangles use a vertex twice",
            ),
            (
                format!("{tri}v 1 2\nf 1 2 3\n"),
                "line 4: vertex 4: expected 3 coordinates",
            ),
            (format!("{tri}v 1 2 z\n"), "`z` is not a number"),
            (format!("{tri}v 1 2 NaN\n"), "non-finite"),
            (format!("{tri}f 1 2\n"), "line 4: face 1 has 2 vertices"),
            (format!("{tri}f 1 2 0\n"), "refers to vertex 0"),
            (
                format!("{tri}f 1 2 4\n"),
                "refers to vertex 4, but 3 vertices",
            ),
            (format!("{tri}f 1 2 -4\n"), "refers to vertex -4"),
            (format!("{tri}f 1 2 a/1\n"), "`a/1` is not a vertex index"),
            (
                format!("f 1 2 3\n{tri}"),
                "line 1: face 1 refers to vertex 1, but 0",
            ),
            (
                format!("{tri}f 1 2 -9223372036854775808\n"),
                "refers to vertex -9223372036854775808",
            ),
        ];
        for (text, expected) in cases {
            let m = message(&text);
            assert!(m.starts_with("test.obj: "), "{m}");
            assert!(m.contains(expected), "{text:?}: {m} (expected {expected})");
        }
    }
}
