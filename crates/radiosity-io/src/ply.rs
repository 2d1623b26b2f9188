//! PLY, the polygon file format: the reader the Mitsuba loader uses for `ply` shapes
//! (ASCII and binary, positions and polygons) and the writer of
//! [`crate::export::write_ply`] (binary little-endian, baked vertex colours and
//! radiosity).

use crate::export::push_f32s;
use crate::messages::quote;
use radiosity::render::bake::BakedMesh;
use radiosity::render::tonemap::srgb8;
use radiosity::{Error, ErrorKind, Result, SourceLoc, Vec3};

// ---------------------------------------------------------------------------------------
// Reading.

/// Vertex positions and polygons (with the line they come from) of a PLY file.
#[derive(Debug)]
pub(crate) struct PlyMesh {
    pub(crate) positions: Vec<Vec3>,
    /// Each polygon's vertex indices and the line of the file it is on (the header's
    /// last line for binary files).
    pub(crate) faces: Vec<(Vec<u32>, u32)>,
}

#[derive(Clone, Copy, Debug)]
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
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
    /// Decode `b` (exactly `size()` bytes).
    fn decode(self, b: &[u8], big: bool) -> f64 {
        fn arr<const N: usize>(b: &[u8], big: bool) -> [u8; N] {
            let mut a = [0u8; N];
            for (d, s) in a.iter_mut().zip(b) {
                *d = *s;
            }
            if big {
                a.reverse();
            }
            a
        }
        match self {
            Scalar::I8 => f64::from(i8::from_le_bytes(arr(b, big))),
            Scalar::U8 => f64::from(u8::from_le_bytes(arr(b, big))),
            Scalar::I16 => f64::from(i16::from_le_bytes(arr(b, big))),
            Scalar::U16 => f64::from(u16::from_le_bytes(arr(b, big))),
            Scalar::I32 => f64::from(i32::from_le_bytes(arr(b, big))),
            Scalar::U32 => f64::from(u32::from_le_bytes(arr(b, big))),
            Scalar::F32 => f64::from(f32::from_le_bytes(arr(b, big))),
            Scalar::F64 => f64::from_le_bytes(arr(b, big)),
        }
    }
}

struct PlyProperty {
    name: String,
    /// Type of the count of a list property.
    list: Option<Scalar>,
    scalar: Scalar,
}

struct PlyElement {
    name: String,
    count: u64,
    /// Header line that declares it.
    line: u32,
    properties: Vec<PlyProperty>,
}

/// The body of a PLY file, ASCII or binary.
enum PlyBody<'b> {
    Ascii {
        bytes: &'b [u8],
        pos: usize,
        line: u32,
    },
    Binary {
        bytes: &'b [u8],
        pos: usize,
        big: bool,
        header_line: u32,
    },
}

impl PlyBody<'_> {
    fn line(&self) -> u32 {
        match self {
            PlyBody::Ascii { line, .. } => *line,
            PlyBody::Binary { header_line, .. } => *header_line,
        }
    }
    fn remaining(&self) -> usize {
        match self {
            PlyBody::Ascii { bytes, pos, .. } | PlyBody::Binary { bytes, pos, .. } => {
                bytes.len().saturating_sub(*pos)
            }
        }
    }
    /// At most how many more values of type `s` the body can hold.
    fn max_items(&self, s: Scalar) -> usize {
        match self {
            PlyBody::Ascii { .. } => self.remaining().div_ceil(2),
            PlyBody::Binary { .. } => self.remaining() / s.size(),
        }
    }
    /// Skip white space (ASCII), so that [`PlyBody::line`] is the line of the next value.
    fn skip_space(&mut self) {
        if let PlyBody::Ascii { bytes, pos, line } = self {
            while let Some(&b) = bytes.get(*pos) {
                if !b.is_ascii_whitespace() {
                    break;
                }
                if b == b'\n' {
                    *line = line.saturating_add(1);
                }
                *pos += 1;
            }
        }
    }
    fn next(&mut self, s: Scalar) -> std::result::Result<f64, String> {
        self.skip_space();
        match self {
            PlyBody::Ascii { bytes, pos, .. } => {
                let start = *pos;
                while bytes.get(*pos).is_some_and(|b| !b.is_ascii_whitespace()) {
                    *pos += 1;
                }
                if start == *pos {
                    return Err("unexpected end of the file".into());
                }
                let token = String::from_utf8_lossy(&bytes[start..*pos]);
                let v: f64 = token
                    .parse()
                    .ok()
                    .filter(|v: &f64| v.is_finite())
                    .ok_or_else(|| format!("expected a number, found {}", quote(&token)))?;
                if s.is_integer() && v.fract() != 0.0 {
                    return Err(format!("expected an integer, found {}", quote(&token)));
                }
                Ok(v)
            }
            PlyBody::Binary {
                bytes, pos, big, ..
            } => {
                let end = *pos + s.size();
                let Some(b) = bytes.get(*pos..end) else {
                    return Err(format!(
                        "unexpected end of the binary data at byte {}",
                        *pos
                    ));
                };
                *pos = end;
                Ok(s.decode(b, *big))
            }
        }
    }
}

/// Read a PLY file (ASCII, binary little- or big-endian): the `vertex` element's `x y z`
/// and the `face` element's `vertex_indices` (or `vertex_index`) lists, polygons kept
/// whole; other elements and properties are read past. `file` is the name in messages.
///
/// # Errors
///
/// [`ErrorKind::Parse`] at `file:line` (the header line, or the body line of ASCII data)
/// for a malformed header, counts larger than the data can hold, values that are not
/// numbers (or not integers where the type is), non-finite coordinates, faces of fewer
/// than 3 vertices or naming vertices that do not exist.
pub(crate) fn parse_ply(bytes: &[u8], file: &str) -> Result<PlyMesh> {
    let err = |line: u32, m: String| {
        let at = SourceLoc {
            file: file.to_owned(),
            line: line.max(1),
        };
        Error::at(ErrorKind::Parse, at, m)
    };
    let mut pos = 0;
    let mut line = 0u32;
    let mut format: Option<Option<bool>> = None; // None: ascii; Some(big)
    let mut elements: Vec<PlyElement> = Vec::new();
    loop {
        if pos >= bytes.len() {
            return Err(err(line, "PLY header has no 'end_header' line".into()));
        }
        let end = bytes[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(bytes.len(), |i| pos + i);
        line += 1;
        let raw = &bytes[pos..end];
        pos = (end + 1).min(bytes.len());
        let text = std::str::from_utf8(raw)
            .map_err(|_| err(line, "PLY header line is not text".into()))?
            .trim();
        if line == 1 {
            if text != "ply" {
                return Err(err(
                    line,
                    "not a PLY file: the first line must be 'ply'".into(),
                ));
            }
            continue;
        }
        let mut t = text.split_whitespace();
        match t.next() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                format = Some(match t.next() {
                    Some("ascii") => None,
                    Some("binary_little_endian") => Some(false),
                    Some("binary_big_endian") => Some(true),
                    _ => {
                        return Err(err(
                            line,
                            format!("unknown PLY format line {}", quote(text)),
                        ))
                    }
                })
            }
            Some("element") => {
                let (Some(name), Some(count)) = (t.next(), t.next().and_then(|c| c.parse().ok()))
                else {
                    return Err(err(line, format!("bad PLY element line {}", quote(text))));
                };
                elements.push(PlyElement {
                    name: name.to_owned(),
                    count,
                    line,
                    properties: Vec::new(),
                });
            }
            Some("property") => {
                let bad = || err(line, format!("bad PLY property line {}", quote(text)));
                let Some(element) = elements.last_mut() else {
                    return Err(err(line, "PLY property before any element".into()));
                };
                let property = match t.next() {
                    Some("list") => {
                        let count = t.next().and_then(Scalar::parse).ok_or_else(bad)?;
                        let scalar = t.next().and_then(Scalar::parse).ok_or_else(bad)?;
                        if !count.is_integer() {
                            return Err(bad());
                        }
                        PlyProperty {
                            name: t.next().ok_or_else(bad)?.to_owned(),
                            list: Some(count),
                            scalar,
                        }
                    }
                    ty => PlyProperty {
                        scalar: ty.and_then(Scalar::parse).ok_or_else(bad)?,
                        name: t.next().ok_or_else(bad)?.to_owned(),
                        list: None,
                    },
                };
                element.properties.push(property);
            }
            Some("end_header") => break,
            Some(other) => {
                return Err(err(
                    line,
                    format!("unknown PLY header line {}", quote(other)),
                ))
            }
        }
    }
    let Some(format) = format else {
        return Err(err(line, "PLY header has no 'format' line".into()));
    };
    let header_line = line;
    let body = &bytes[pos..];
    let mut reader = match format {
        None => PlyBody::Ascii {
            bytes: body,
            pos: 0,
            line: header_line + 1,
        },
        Some(big) => PlyBody::Binary {
            bytes: body,
            pos: 0,
            big,
            header_line,
        },
    };
    let Some(vi) = elements.iter().position(|e| e.name == "vertex") else {
        return Err(err(header_line, "PLY file has no 'vertex' element".into()));
    };
    let mut xyz = [0usize; 3];
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        xyz[k] = elements[vi]
            .properties
            .iter()
            .position(|p| p.name == *axis && p.list.is_none())
            .ok_or_else(|| {
                err(
                    header_line,
                    format!("PLY vertex element has no '{axis}' property"),
                )
            })?;
    }
    let fi = elements.iter().position(|e| e.name == "face");
    let face_list = match fi {
        Some(fi) => Some(
            elements[fi]
                .properties
                .iter()
                .position(|p| {
                    (p.name == "vertex_indices" || p.name == "vertex_index") && p.list.is_some()
                })
                .ok_or_else(|| {
                    err(
                        header_line,
                        "PLY face element has no 'vertex_indices' list".into(),
                    )
                })?,
        ),
        None => None,
    };
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    for (ei, element) in elements.iter().enumerate() {
        if element.properties.is_empty() {
            continue;
        }
        let min_size: usize = match reader {
            PlyBody::Ascii { .. } => 2 * element.properties.len(),
            PlyBody::Binary { .. } => element
                .properties
                .iter()
                .map(|p| p.list.unwrap_or(p.scalar).size())
                .sum(),
        };
        let slack = match reader {
            PlyBody::Ascii { .. } => 1,
            PlyBody::Binary { .. } => 0,
        };
        if element.count > ((reader.remaining() + slack) / min_size.max(1)) as u64 {
            return Err(err(
                element.line,
                format!(
                    "PLY element '{}' claims {} entries, more than the file holds",
                    element.name, element.count
                ),
            ));
        }
        let count = element.count as usize;
        if ei == vi {
            positions.reserve(count);
        } else if Some(ei) == fi {
            faces.reserve(count);
        }
        for i in 0..count {
            let mut point = [0.0; 3];
            reader.skip_space();
            let at_line = reader.line();
            for (pi, p) in element.properties.iter().enumerate() {
                let read_err = |r: &PlyBody<'_>, m: String| {
                    err(
                        r.line(),
                        format!("PLY {} {i}, property '{}': {m}", element.name, p.name),
                    )
                };
                match p.list {
                    Some(count_type) => {
                        let n = reader.next(count_type).map_err(|m| read_err(&reader, m))?;
                        if !(n >= 0.0 && n <= reader.max_items(p.scalar) as f64) {
                            return Err(read_err(
                                &reader,
                                format!(
                                    "bad list length {n} (negative, or past the end of the data)"
                                ),
                            ));
                        }
                        let mut items = Vec::with_capacity(n as usize);
                        for _ in 0..n as usize {
                            items.push(reader.next(p.scalar).map_err(|m| read_err(&reader, m))?);
                        }
                        if Some(ei) == fi && Some(pi) == face_list {
                            if items.len() < 3 {
                                return Err(read_err(
                                    &reader,
                                    format!(
                                        "a face needs at least 3 vertices, this one has {}",
                                        items.len()
                                    ),
                                ));
                            }
                            let mut vertices = Vec::with_capacity(items.len());
                            for v in items {
                                if !(v >= 0.0 && v < u32::MAX as f64 && v.fract() == 0.0) {
                                    return Err(read_err(&reader, format!("bad vertex index {v}")));
                                }
                                vertices.push(v as u32);
                            }
                            faces.push((vertices, at_line));
                        }
                    }
                    None => {
                        let v = reader.next(p.scalar).map_err(|m| read_err(&reader, m))?;
                        if ei == vi {
                            if let Some(k) = xyz.iter().position(|&x| x == pi) {
                                if !v.is_finite() {
                                    return Err(read_err(&reader, "non-finite coordinate".into()));
                                }
                                point[k] = v;
                            }
                        }
                    }
                }
            }
            if ei == vi {
                positions.push(Vec3::from_array(point));
            }
        }
    }
    for (vertices, line) in &faces {
        if let Some(v) = vertices.iter().find(|&&v| v as usize >= positions.len()) {
            return Err(err(
                *line,
                format!(
                    "PLY face uses vertex {v}, but there are only {} vertices",
                    positions.len()
                ),
            ));
        }
    }
    Ok(PlyMesh { positions, faces })
}

// ---------------------------------------------------------------------------------------
// Writing.

/// The binary PLY of a baked mesh that [`crate::export::write_ply`] has checked: the
/// layout it documents.
pub(crate) fn write_baked(mesh: &BakedMesh) -> Vec<u8> {
    let header = format!(
        "ply\n\
         format binary_little_endian 1.0\n\
         comment radiosity {version}: a radiosity solution baked to vertices\n\
         comment x y z: position in metres, the scene's own axes\n\
         comment radiosity_r radiosity_g radiosity_b: radiosity in W/m^2 (unscaled linear RGB)\n\
         comment red green blue: sRGB 8-bit of clamp(radiosity / pi * 2^EV, 0, 1) at EV = {ev:+}\n\
         element vertex {n}\n\
         property float x\n\
         property float y\n\
         property float z\n\
         property uchar red\n\
         property uchar green\n\
         property uchar blue\n\
         property float radiosity_r\n\
         property float radiosity_g\n\
         property float radiosity_b\n\
         element face {m}\n\
         property list uchar uint vertex_indices\n\
         end_header\n",
        version = env!("CARGO_PKG_VERSION"),
        ev = mesh.exposure_ev,
        n = mesh.positions.len(),
        m = mesh.triangles.len(),
    );
    let mut out = header.into_bytes();
    out.reserve(mesh.positions.len() * 27 + mesh.triangles.len() * 13);
    for i in 0..mesh.positions.len() {
        push_f32s(&mut out, mesh.positions[i].to_array());
        out.extend(mesh.colour[i].0.map(srgb8));
        push_f32s(&mut out, mesh.radiosity[i].0);
    }
    for t in &mesh.triangles {
        out.push(3);
        for v in t {
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use radiosity::Rgb;

    /// What the writer writes, the reader reads back: the positions (as 32-bit floats),
    /// and the triangles with their vertex order, past the colour and radiosity
    /// properties it does not use.
    #[test]
    fn written_meshes_read_back() {
        let positions = vec![
            Vec3::new(0.1, 0.2, 0.3),
            Vec3::new(1.0, 0.0, -2.5),
            Vec3::new(0.0, 3.0, 1e-3),
            Vec3::new(-1.0, -1.0, 7.0),
        ];
        let mesh = BakedMesh {
            radiosity: vec![Rgb::new(1.0, 2.0, 3.0); 4],
            colour: vec![Rgb::splat(0.5); 4],
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            triangle_element: vec![radiosity::geometry::ElementId(0); 2],
            exposure_ev: 0.0,
            positions,
        };
        let read = parse_ply(&write_baked(&mesh), "baked.ply").unwrap();
        let want: Vec<Vec3> = mesh
            .positions
            .iter()
            .map(|p| Vec3::from_array(p.to_array().map(|x| f64::from(x as f32))))
            .collect();
        assert_eq!(read.positions, want);
        let faces: Vec<&[u32]> = read.faces.iter().map(|(v, _)| v.as_slice()).collect();
        assert_eq!(faces, [[0, 1, 2], [0, 2, 3]]);
    }

    /// A header the reader cannot use is an error at its line, naming what is wrong.
    #[test]
    fn bad_headers_are_errors_at_their_line() {
        for (text, line, needle) in [
            ("plx\n", 1, "first line must be 'ply'"),
            ("ply\nformat ascii 1.0\nelement vertex 1\nproperty floot x\n", 4, "bad PLY property line"),
            ("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n", 5, "no 'y' property"),
            ("ply\nelement vertex 0\nend_header\n", 3, "no 'format' line"),
            ("ply\nformat ascii 1.0\nelement vertex 1000\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n", 3, "claims 1000 entries"),
        ] {
            let err = parse_ply(text.as_bytes(), "m.ply").unwrap_err();
            assert_eq!(err.location.as_ref().map(|l| l.line), Some(line), "{err}");
            assert!(err.message.contains(needle), "{err}");
        }
    }
}
