//! Stanford PLY: ASCII, binary little-endian and binary big-endian.

use std::fmt::Write as _;
use std::path::Path;

use super::{
    FaceSink, Lines, MeshFile, MeshFormat, parse_error, parse_f64, parse_i64, parse_usize,
    push_f64, shown, tokens, write_atomically,
};
use crate::error::MeshError;
use crate::mesh::TriMesh;

/// How the body of a PLY file is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PlyEncoding {
    /// Whitespace-separated decimal text.
    Ascii,
    /// Binary, least significant byte first (the common choice).
    BinaryLittleEndian,
    /// Binary, most significant byte first.
    BinaryBigEndian,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn from_name(name: &[u8]) -> Option<Self> {
        Some(match name {
            b"char" | b"int8" => Self::I8,
            b"uchar" | b"uint8" => Self::U8,
            b"short" | b"int16" => Self::I16,
            b"ushort" | b"uint16" => Self::U16,
            b"int" | b"int32" => Self::I32,
            b"uint" | b"uint32" => Self::U32,
            b"float" | b"float32" => Self::F32,
            b"double" | b"float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Self::F32 | Self::F64)
    }
}

#[derive(Debug, Clone, Copy)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

impl Element {
    /// The fewest bytes one instance can occupy in the body.
    fn min_bytes(&self, encoding: PlyEncoding) -> usize {
        self.properties
            .iter()
            .map(|p| match (encoding, p.kind) {
                (PlyEncoding::Ascii, _) => 2,
                (_, Kind::Scalar(s) | Kind::List { count: s, .. }) => s.size(),
            })
            .sum()
    }
}

macro_rules! decode {
    ($t:ty, $bytes:expr, $big:expr) => {{
        let array = <[u8; std::mem::size_of::<$t>()]>::try_from($bytes).expect("sized slice");
        f64::from(if $big {
            <$t>::from_be_bytes(array)
        } else {
            <$t>::from_le_bytes(array)
        })
    }};
}

/// Cursor over the body of a PLY file.
struct Body<'a> {
    bytes: &'a [u8],
    pos: usize,
    encoding: PlyEncoding,
    line: usize,
}

impl Body<'_> {
    fn scalar(&mut self, ty: Scalar) -> Result<f64, String> {
        if self.encoding == PlyEncoding::Ascii {
            return self.ascii_scalar(ty);
        }
        let n = ty.size();
        let Some(b) = self.bytes.get(self.pos..self.pos + n) else {
            return Err("file ends early".to_owned());
        };
        self.pos += n;
        let big = self.encoding == PlyEncoding::BinaryBigEndian;
        Ok(match ty {
            Scalar::I8 => decode!(i8, b, big),
            Scalar::U8 => decode!(u8, b, big),
            Scalar::I16 => decode!(i16, b, big),
            Scalar::U16 => decode!(u16, b, big),
            Scalar::I32 => decode!(i32, b, big),
            Scalar::U32 => decode!(u32, b, big),
            Scalar::F32 => decode!(f32, b, big),
            Scalar::F64 => decode!(f64, b, big),
        })
    }

    /// Moves past whitespace, counting lines (ASCII bodies only).
    fn skip_whitespace(&mut self) {
        while let Some(&b) = self.bytes.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
    }

    fn ascii_scalar(&mut self, ty: Scalar) -> Result<f64, String> {
        self.skip_whitespace();
        let start = self.pos;
        while self
            .bytes
            .get(self.pos)
            .is_some_and(|b| !b.is_ascii_whitespace())
        {
            self.pos += 1;
        }
        let token = &self.bytes[start..self.pos];
        if token.is_empty() {
            return Err("file ends early".to_owned());
        }
        let value = if ty.is_float() {
            parse_f64(token)
        } else {
            parse_i64(token).map(|i| i as f64)
        };
        value.ok_or_else(|| format!("`{}` is not a number", shown(token)))
    }

    /// A list length or vertex index: a non-negative integer.
    fn integer(&mut self, ty: Scalar) -> Result<usize, String> {
        let value = self.scalar(ty)?;
        if value.is_finite() && value >= 0.0 && value.fract() == 0.0 && value < 1e18 {
            Ok(value as usize)
        } else {
            Err(format!("{value} is not a non-negative integer"))
        }
    }

    fn skip(&mut self, ty: Scalar, n: usize) -> Result<(), String> {
        if self.encoding == PlyEncoding::Ascii {
            for _ in 0..n {
                self.scalar(ty)?;
            }
            return Ok(());
        }
        let end = n
            .checked_mul(ty.size())
            .and_then(|len| self.pos.checked_add(len))
            .filter(|&end| end <= self.bytes.len())
            .ok_or_else(|| "file ends early".to_owned())?;
        self.pos = end;
        Ok(())
    }
}

/// Parses a PLY file held in memory (ASCII, binary little- or big-endian).
///
/// The `vertex` element must have scalar `x`, `y` and `z` properties of any
/// type; the `face` element must have a list property `vertex_indices` (or
/// `vertex_index`) of any count and index types. All other properties and
/// elements are read past and ignored. `f32` and integer coordinates are
/// converted to `f64` exactly. Polygons are triangulated as fans; see the
/// policy documented on [`MeshFile`]. Only ASCII whitespace may follow the last element.
///
/// # Errors
/// [`MeshError::Parse`] naming `name` and the header line or the element
/// instance (for example `face 12`, with the line for ASCII files): a bad
/// header, element counts larger than the file can hold, missing `x`, `y`,
/// `z` or face indices, data ending early, non-numeric or non-finite values,
/// a face with fewer than three vertices or an index out of range, no faces,
/// or trailing data.
///
/// # Example
/// ```
/// use shape_features::parse_ply;
/// let ply = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n\
///     property float y\nproperty float z\nelement face 1\n\
///     property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
/// let file = parse_ply(ply, "tri.ply".as_ref())?;
/// assert_eq!(file.mesh.faces(), &[[0, 1, 2]]);
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn parse_ply(bytes: &[u8], name: &Path) -> Result<MeshFile, MeshError> {
    let (encoding, elements, body_start, header_lines) = parse_header(bytes, name)?;
    let header_error = |message: String| parse_error(name, "header", message);

    let find = |element: &str| -> Result<Option<usize>, MeshError> {
        let mut found = elements
            .iter()
            .enumerate()
            .filter(|(_, e)| e.name == element);
        let first = found.next().map(|(i, _)| i);
        if found.next().is_some() {
            return Err(header_error(format!("more than one `{element}` element")));
        }
        Ok(first)
    };
    let vertex_element =
        find("vertex")?.ok_or_else(|| header_error("no `vertex` element".to_owned()))?;
    let face_element =
        find("face")?.ok_or_else(|| header_error("no faces: no `face` element".to_owned()))?;
    let mut xyz = [usize::MAX; 3];
    for (slot, axis) in xyz.iter_mut().zip(["x", "y", "z"]) {
        *slot = elements[vertex_element]
            .properties
            .iter()
            .position(|p| p.name == axis && matches!(p.kind, Kind::Scalar(_)))
            .ok_or_else(|| {
                header_error(format!(
                    "the `vertex` element has no scalar property `{axis}`"
                ))
            })?;
    }
    let index_property = elements[face_element]
        .properties
        .iter()
        .position(|p| {
            (p.name == "vertex_indices" || p.name == "vertex_index")
                && matches!(p.kind, Kind::List { .. })
        })
        .ok_or_else(|| {
            header_error("the `face` element has no list property `vertex_indices`".to_owned())
        })?;
    let n_vertices = elements[vertex_element].count;
    let n_faces = elements[face_element].count;
    if n_vertices == 0 {
        return Err(header_error("header announces no vertices".to_owned()));
    }
    if n_faces == 0 {
        return Err(header_error(
            "no faces: header announces 0 faces".to_owned(),
        ));
    }
    let remaining = bytes.len() - body_start;
    let needed = elements.iter().fold(0usize, |total, e| {
        total.saturating_add(e.count.saturating_mul(e.min_bytes(encoding)))
    });
    if needed > remaining + 1 {
        return Err(header_error(format!(
            "elements announced in the header need at least {needed} bytes, \
             but only {remaining} follow"
        )));
    }

    let mut body = Body {
        bytes,
        pos: body_start,
        encoding,
        line: header_lines + 1,
    };
    // Initial capacities are also bounded by the file size (a stored face
    // takes at least 8 bytes in practice); the vectors grow if needed.
    let mut vertices = Vec::with_capacity(n_vertices.min(remaining / 8));
    let mut sink = FaceSink::with_capacity(n_faces.min(remaining / 8));
    let mut polygon = Vec::new();
    for (e, element) in elements.iter().enumerate() {
        if element.properties.is_empty() {
            continue;
        }
        for i in 0..element.count {
            if encoding == PlyEncoding::Ascii {
                body.skip_whitespace();
            }
            let start_line = body.line;
            let fail = |message: String| {
                let location = if encoding == PlyEncoding::Ascii {
                    format!("{} {i} (line {start_line})", element.name)
                } else {
                    format!("{} {i}", element.name)
                };
                parse_error(name, location, message)
            };
            let mut p = [0.0; 3];
            for (k, property) in element.properties.iter().enumerate() {
                let context = |m: String| fail(format!("property `{}`: {m}", property.name));
                match property.kind {
                    Kind::Scalar(ty) => {
                        let value = body.scalar(ty).map_err(context)?;
                        if e == vertex_element
                            && let Some(axis) = xyz.iter().position(|&a| a == k)
                        {
                            if !value.is_finite() {
                                return Err(fail(format!("non-finite coordinate {value}")));
                            }
                            p[axis] = value;
                        }
                    }
                    Kind::List { count, item } => {
                        let len = body.integer(count).map_err(context)?;
                        if e == face_element && k == index_property {
                            if len < 3 {
                                return Err(fail(format!(
                                    "face has {len} vertices, at least 3 are needed"
                                )));
                            }
                            polygon.clear();
                            for _ in 0..len {
                                let index = body.integer(item).map_err(context)?;
                                if index >= n_vertices {
                                    return Err(fail(format!(
                                        "face refers to vertex {index}, \
                                         but the file has {n_vertices} vertices"
                                    )));
                                }
                                polygon.push(index);
                            }
                            sink.push_polygon(&polygon);
                        } else {
                            body.skip(item, len).map_err(context)?;
                        }
                    }
                }
            }
            if e == vertex_element {
                vertices.push(p);
            }
        }
    }
    let trailing = bytes[body.pos..]
        .iter()
        .filter(|b| !b.is_ascii_whitespace())
        .count();
    if trailing > 0 {
        return Err(parse_error(
            name,
            "end of data",
            format!(
                "trailing data after the last element ({trailing} bytes that are not whitespace)"
            ),
        ));
    }
    sink.finish(vertices, MeshFormat::Ply, name)
}

fn parse_header(
    bytes: &[u8],
    name: &Path,
) -> Result<(PlyEncoding, Vec<Element>, usize, usize), MeshError> {
    let mut lines = Lines::new(bytes);
    let magic = lines.next_line().unwrap_or_default();
    if magic.trim_ascii() != b"ply" {
        return Err(parse_error(
            name,
            "line 1",
            "bad header: the file does not start with `ply`",
        ));
    }
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        let Some(line) = lines.next_line() else {
            return Err(parse_error(
                name,
                "header",
                "bad header: no `end_header` line",
            ));
        };
        let here = format!("line {}", lines.line_number());
        let bad =
            |message: String| parse_error(name, here.clone(), format!("bad header: {message}"));
        let words: Vec<&[u8]> = tokens(line).collect();
        match words.as_slice() {
            [] | [b"comment" | b"obj_info", ..] => {}
            [b"end_header"] => break,
            [b"format", kind, _version] => {
                encoding = Some(match *kind {
                    b"ascii" => PlyEncoding::Ascii,
                    b"binary_little_endian" => PlyEncoding::BinaryLittleEndian,
                    b"binary_big_endian" => PlyEncoding::BinaryBigEndian,
                    other => return Err(bad(format!("unknown format `{}`", shown(other)))),
                });
            }
            [b"element", element, count] => {
                let count = parse_usize(count).ok_or_else(|| {
                    bad(format!(
                        "element count `{}` is not a non-negative integer",
                        shown(count)
                    ))
                })?;
                elements.push(Element {
                    name: String::from_utf8_lossy(element).into_owned(),
                    count,
                    properties: Vec::new(),
                });
            }
            [b"property", rest @ ..] => {
                let scalar = |word: &[u8]| {
                    Scalar::from_name(word)
                        .ok_or_else(|| bad(format!("unknown property type `{}`", shown(word))))
                };
                let (kind, property) = match rest {
                    [b"list", count, item, property] => (
                        Kind::List {
                            count: scalar(count)?,
                            item: scalar(item)?,
                        },
                        property,
                    ),
                    [ty, property] if *ty != b"list" => (Kind::Scalar(scalar(ty)?), property),
                    _ => return Err(bad("malformed property line".to_owned())),
                };
                let Some(element) = elements.last_mut() else {
                    return Err(bad("property before any element".to_owned()));
                };
                element.properties.push(Property {
                    name: String::from_utf8_lossy(property).into_owned(),
                    kind,
                });
            }
            _ => return Err(bad(format!("unexpected line `{}`", shown(line)))),
        }
    }
    let encoding =
        encoding.ok_or_else(|| parse_error(name, "header", "bad header: no `format` line"))?;
    Ok((encoding, elements, lines.position(), lines.line_number()))
}

/// The PLY file of `mesh`, with optional per-vertex colours.
///
/// The header declares `double x y z`, then `uchar red green blue` if
/// `colors` is given, and faces as `list uchar uint vertex_indices`. Binary
/// encodings store the `f64` coordinates bit for bit; ASCII writes the
/// shortest decimal that parses back to the same `f64`. Either way
/// [`parse_ply`] returns a mesh equal to `mesh`.
///
/// # Panics
/// If `colors` is given and its length is not `mesh.n_vertices()`.
///
/// # Example
/// ```
/// use shape_features::{icosphere, parse_ply, ply_bytes, PlyEncoding};
/// let sphere = icosphere(1);
/// let red = vec![[255, 0, 0]; sphere.n_vertices()];
/// let bytes = ply_bytes(&sphere, PlyEncoding::BinaryLittleEndian, Some(&red));
/// assert_eq!(parse_ply(&bytes, "sphere.ply".as_ref())?.mesh, sphere);
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn ply_bytes(mesh: &TriMesh, encoding: PlyEncoding, colors: Option<&[[u8; 3]]>) -> Vec<u8> {
    if let Some(colors) = colors {
        assert_eq!(
            colors.len(),
            mesh.n_vertices(),
            "one colour per vertex is needed"
        );
    }
    let format = match encoding {
        PlyEncoding::Ascii => "ascii",
        PlyEncoding::BinaryLittleEndian => "binary_little_endian",
        PlyEncoding::BinaryBigEndian => "binary_big_endian",
    };
    let mut header = format!(
        "ply\nformat {format} 1.0\ncomment written by shape-features\nelement vertex {}\n\
         property double x\nproperty double y\nproperty double z\n",
        mesh.n_vertices()
    );
    if colors.is_some() {
        header.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    writeln!(header, "element face {}", mesh.n_faces()).expect("writing to a String cannot fail");
    header.push_str("property list uchar uint vertex_indices\nend_header\n");
    let mut out = Vec::with_capacity(header.len() + 32 * mesh.n_vertices() + 16 * mesh.n_faces());
    out.extend_from_slice(header.as_bytes());
    let big = encoding == PlyEncoding::BinaryBigEndian;
    let put_u32 = |out: &mut Vec<u8>, value: u32| {
        out.extend_from_slice(&if big {
            value.to_be_bytes()
        } else {
            value.to_le_bytes()
        });
    };
    for (v, p) in mesh.vertices().iter().enumerate() {
        let color = colors.map(|c| c[v]);
        if encoding == PlyEncoding::Ascii {
            push_f64(&mut out, p[0]);
            out.push(b' ');
            push_f64(&mut out, p[1]);
            out.push(b' ');
            push_f64(&mut out, p[2]);
            if let Some([r, g, b]) = color {
                out.extend_from_slice(format!(" {r} {g} {b}").as_bytes());
            }
            out.push(b'\n');
        } else {
            for c in p {
                out.extend_from_slice(&if big {
                    c.to_be_bytes()
                } else {
                    c.to_le_bytes()
                });
            }
            if let Some(rgb) = color {
                out.extend_from_slice(&rgb);
            }
        }
    }
    for &[a, b, c] in mesh.faces() {
        if encoding == PlyEncoding::Ascii {
            out.extend_from_slice(format!("3 {a} {b} {c}\n").as_bytes());
        } else {
            out.push(3);
            for index in [a, b, c] {
                let index = u32::try_from(index).expect("PLY indices are 32-bit");
                put_u32(&mut out, index);
            }
        }
    }
    out
}

/// Writes `mesh` as a PLY file ([`ply_bytes`]), atomically: the data goes to
/// a temporary file in the same directory, which is then renamed.
///
/// # Errors
/// [`MeshError::Io`] if the file cannot be written.
///
/// # Panics
/// If `colors` is given and its length is not `mesh.n_vertices()`, or the
/// mesh has more than `u32::MAX` vertices (PLY indices are 32-bit).
///
/// # Example
/// ```
/// use shape_features::{grid, read_mesh, write_ply, PlyEncoding};
/// let plane = grid(4, 4, 1.0, 1.0);
/// let path = std::env::temp_dir().join(format!("doc-write-ply-{}.ply", std::process::id()));
/// write_ply(&path, &plane, PlyEncoding::Ascii, None)?;
/// assert_eq!(read_mesh(&path)?.mesh, plane);
/// # std::fs::remove_file(&path).unwrap();
/// # Ok::<(), shape_features::MeshError>(())
/// ```
pub fn write_ply(
    path: impl AsRef<Path>,
    mesh: &TriMesh,
    encoding: PlyEncoding,
    colors: Option<&[[u8; 3]]>,
) -> Result<(), MeshError> {
    write_atomically(path.as_ref(), &ply_bytes(mesh, encoding, colors))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{cylinder, grid, icosphere};

    fn header(format: &str, vertex_props: &str, face_props: &str, nv: usize, nf: usize) -> Vec<u8> {
        format!(
            "ply\nformat {format} 1.0\nelement vertex {nv}\n{vertex_props}element face {nf}\n\
             {face_props}end_header\n"
        )
        .into_bytes()
    }

    #[test]
    fn binary_big_endian_f32_with_extra_elements_and_properties() {
        let mut bytes = header(
            "binary_big_endian",
            "property uchar flag\nproperty float x\nproperty float y\nproperty float z\n\
             property list ushort short junk\n",
            "property int material\nproperty list uint ushort vertex_index\n",
            4,
            1,
        );
        // An element after the faces that must be skipped.
        bytes.truncate(bytes.len() - b"end_header\n".len());
        bytes.extend_from_slice(b"element edge 1\nproperty list uchar double w\nend_header\n");
        let points: [[f32; 3]; 4] = [
            [0.0, 0.0, 0.0],
            [1.5, 0.0, 0.0],
            [1.5, 0.1, 0.0],
            [0.0, 0.1, 0.0],
        ];
        for p in points {
            bytes.push(7);
            for c in p {
                bytes.extend_from_slice(&c.to_be_bytes());
            }
            bytes.extend_from_slice(&2u16.to_be_bytes());
            bytes.extend_from_slice(&[0, 1, 0, 2]);
        }
        bytes.extend_from_slice(&9i32.to_be_bytes());
        bytes.extend_from_slice(&4u32.to_be_bytes());
        for i in [0u16, 1, 2, 3] {
            bytes.extend_from_slice(&i.to_be_bytes());
        }
        bytes.push(1);
        bytes.extend_from_slice(&2.5f64.to_be_bytes());
        let file = parse_ply(&bytes, Path::new("be.ply")).unwrap();
        assert_eq!(file.mesh.faces(), &[[0, 1, 2], [0, 2, 3]]);
        for (got, want) in file.mesh.vertices().iter().zip(points) {
            assert_eq!(*got, want.map(f64::from));
        }
    }

    #[test]
    fn ascii_with_comments_and_colours() {
        let mut bytes = b"ply\r\nformat ascii 1.0\r\ncomment hello\r\nobj_info x\r\n".to_vec();
        bytes.extend_from_slice(
            b"element vertex 3\r\nproperty double x\r\nproperty double y\r\nproperty double z\r\n\
              property uchar red\r\nelement face 1\r\nproperty list uchar int vertex_indices\r\n\
              end_header\r\n0 0 0 1\r\n1 0 0 2\r\n0 1 0 3\r\n3 2 1 0\r\n\r\n",
        );
        let file = parse_ply(&bytes, Path::new("a.ply")).unwrap();
        assert_eq!(file.mesh.faces(), &[[2, 1, 0]]);
    }

    #[test]
    fn round_trips_in_every_encoding() {
        for mesh in [icosphere(2), grid(3, 5, 1.0, 2.0), cylinder(0.3, 1.0, 9, 2)] {
            let mesh = mesh.map_vertices(|p| p.map(|c| c / 3.0 + 1e-9)).unwrap();
            let colors: Vec<[u8; 3]> = (0..mesh.n_vertices())
                .map(|v| [v as u8, (v * 7) as u8, 255])
                .collect();
            for encoding in [
                PlyEncoding::Ascii,
                PlyEncoding::BinaryLittleEndian,
                PlyEncoding::BinaryBigEndian,
            ] {
                for colors in [None, Some(colors.as_slice())] {
                    let bytes = ply_bytes(&mesh, encoding, colors);
                    let back = parse_ply(&bytes, Path::new("r.ply")).unwrap();
                    assert_eq!(back.mesh, mesh, "{encoding:?}");
                }
            }
        }
    }

    #[test]
    fn errors_name_element_and_problem() {
        let xyz = "property float x\nproperty float y\nproperty float z\n";
        let list = "property list uchar int vertex_indices\n";
        let ascii = |nv, nf, body: &str| {
            let mut b = header("ascii", xyz, list, nv, nf);
            b.extend_from_slice(body.as_bytes());
            b
        };
        let tri = "0 0 0\n1 0 0\n0 1 0\n";
        let cases: Vec<(Vec<u8>, &str)> = vec![
            (b"plx\n".to_vec(), "does not start with `ply`"),
            (b"ply\nformat ascii 1.0\n".to_vec(), "no `end_header`"),
            (
                b"ply\nelement vertex 1\nend_header\n".to_vec(),
                "no `format` line",
            ),
            (
                b"ply\nformat utf8 1.0\nend_header\n".to_vec(),
                "unknown format",
            ),
            (
                b"ply\nformat ascii 1.0\nproperty float x\nend_header\n".to_vec(),
                "property before any element",
            ),
            (
                b"ply\nformat ascii 1.0\nelement vertex -1\nend_header\n".to_vec(),
                "line 3: bad header: element count",
            ),
            (
                b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n".to_vec(),
                "unknown property type `quad`",
            ),
            (
                b"ply\nformat ascii 1.0\nbogus\nend_header\n".to_vec(),
                "unexpected line",
            ),
            (
                header("ascii", "property float x\nproperty float y\n", list, 3, 1),
                "no scalar property `z`",
            ),
            (
                header("ascii", xyz, "property list uchar int other\n", 3, 1),
                "no list property `vertex_indices`",
            ),
            (ascii(3, 0, tri), "no faces"),
            (
                header("binary_little_endian", xyz, list, 1_000_000_000_000_000, 1),
                "need at least",
            ),
            (
                ascii(3, 1, "0.0 0.0 0.0\n1.0 0.0 0.0\n"),
                "vertex 2 (line 12): property `x`: file ends early",
            ),
            (
                ascii(3, 1, &format!("{tri}3 0 1\n")),
                "face 0 (line 13): property `vertex_indices`: file ends early",
            ),
            (
                ascii(3, 1, "0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n"),
                "vertex 1 (line 11): property `y`: `zero` is not a number",
            ),
            (
                ascii(3, 1, "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n"),
                "vertex 1 (line 11): non-finite",
            ),
            (
                ascii(3, 1, &format!("{tri}2 0 1\n")),
                "face 0 (line 13): face has 2 vertices",
            ),
            (
                ascii(3, 1, &format!("{tri}3 0 1 3\n")),
                "face refers to vertex 3, but the file has 3 vertices",
            ),
            (
                ascii(3, 1, &format!("{tri}3 0 -1 2\n")),
                "-1 is not a non-negative integer",
            ),
            (
                ascii(3, 1, &format!("{tri}3 0 1 2\n3 0 1 2\n")),
                "trailing data",
            ),
            (
                ascii(3, 1, &format!("{tri}3 0 1 1\n")),
                "no faces: all 1 triangles",
            ),
        ];
        for (bytes, expected) in cases {
            let m = parse_ply(&bytes, Path::new("test.ply"))
                .unwrap_err()
                .to_string();
            assert!(m.starts_with("test.ply: "), "{m}");
            assert!(
                m.contains(expected),
                "{}: {m} (expected {expected})",
                String::from_utf8_lossy(&bytes)
            );
        }
    }

    #[test]
    fn truncated_binary_names_the_element() {
        let bytes = ply_bytes(&icosphere(0), PlyEncoding::BinaryLittleEndian, None);
        let m = parse_ply(&bytes[..bytes.len() - 3], Path::new("t.ply"))
            .unwrap_err()
            .to_string();
        assert!(
            m.contains("face 19") && m.contains("file ends early"),
            "{m}"
        );
    }
}
