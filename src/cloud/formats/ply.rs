//! PLY: ascii, binary little- and big-endian, any property order and scalar type.

use std::path::Path;

use glam::Vec3;

use super::{Encoding, RawCloud};
use crate::error::{Error, Result};

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq)]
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
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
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

    fn decode(self, b: &[u8], big: bool) -> f64 {
        macro_rules! get {
            ($t:ty, $n:expr) => {{
                let a: [u8; $n] = b[..$n].try_into().expect("sized slice");
                (if big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }) as f64
            }};
        }
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => get!(i16, 2),
            Scalar::U16 => get!(u16, 2),
            Scalar::I32 => get!(i32, 4),
            Scalar::U32 => get!(u32, 4),
            Scalar::F32 => get!(f32, 4),
            Scalar::F64 => {
                let a: [u8; 8] = b[..8].try_into().expect("sized slice");
                if big {
                    f64::from_be_bytes(a)
                } else {
                    f64::from_le_bytes(a)
                }
            }
        }
    }
}

/// One property of an element: a scalar, or a list with a count type.
#[derive(Debug)]
struct Property {
    name: String,
    list_count: Option<Scalar>,
    value: Scalar,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

impl Element {
    fn index(&self, names: &[&str]) -> Option<usize> {
        self.properties
            .iter()
            .position(|p| p.list_count.is_none() && names.contains(&p.name.as_str()))
    }
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Byte offset of the body.
    body: usize,
    /// Number of header lines, so that ascii body lines can be numbered.
    lines: usize,
    /// A `comment camera X Y Z` line's position.
    viewpoint: Option<Vec3>,
}

fn parse_header(path: &Path, data: &[u8]) -> Result<Header> {
    let err = |line: usize, msg: String| Error::parse(path, format!("header line {line}"), msg);
    let mut pos = 0;
    let mut line_no = 0;
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut viewpoint = None;
    loop {
        let Some(end) = data[pos..].iter().position(|&b| b == b'\n') else {
            return Err(err(line_no + 1, "header has no end_header line".into()));
        };
        let raw = &data[pos..pos + end];
        pos += end + 1;
        line_no += 1;
        let line = std::str::from_utf8(raw)
            .map_err(|_| err(line_no, "header is not text".into()))?
            .trim_end_matches('\r')
            .trim();
        let words: Vec<&str> = line.split_whitespace().collect();
        if line_no == 1 {
            if line != "ply" {
                return Err(err(1, "not a PLY file (first line is not 'ply')".into()));
            }
            continue;
        }
        match words.first().copied() {
            Some("comment") if words.get(1) == Some(&"camera") => {
                let v: Vec<f32> = words[2..]
                    .iter()
                    .filter_map(|w| w.parse::<f32>().ok())
                    .collect();
                if words.len() != 5 || v.len() != 3 || !v.iter().all(|x| x.is_finite()) {
                    return Err(err(
                        line_no,
                        format!("expected 'comment camera X Y Z', found '{line}'"),
                    ));
                }
                viewpoint = Some(Vec3::new(v[0], v[1], v[2]));
            }
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                encoding = Some(match words.get(1).copied() {
                    Some("ascii") => Encoding::Ascii,
                    Some("binary_little_endian") => Encoding::BinaryLe,
                    Some("binary_big_endian") => Encoding::BinaryBe,
                    other => {
                        return Err(err(
                            line_no,
                            format!("unknown format {:?}", other.unwrap_or("")),
                        ))
                    }
                });
            }
            Some("element") => {
                let (Some(name), Some(count), None) = (words.get(1), words.get(2), words.get(3))
                else {
                    return Err(err(
                        line_no,
                        format!("expected 'element NAME COUNT', found '{line}'"),
                    ));
                };
                let count = count.parse().map_err(|_| {
                    err(
                        line_no,
                        format!("element count '{count}' is not a whole number"),
                    )
                })?;
                if elements.iter().any(|e: &Element| e.name == *name) {
                    return Err(err(line_no, format!("element {name} is declared twice")));
                }
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            Some("property") => {
                let Some(element) = elements.last_mut() else {
                    return Err(err(line_no, "property before any element".into()));
                };
                let scalar = |w: Option<&&str>| {
                    let w = w.copied().unwrap_or("");
                    Scalar::parse(w)
                        .ok_or_else(|| err(line_no, format!("unknown property type '{w}'")))
                };
                let property = if words.get(1) == Some(&"list") {
                    let (Some(name), None) = (words.get(4), words.get(5)) else {
                        return Err(err(
                            line_no,
                            format!("expected 'property list COUNT TYPE NAME', found '{line}'"),
                        ));
                    };
                    Property {
                        name: name.to_string(),
                        list_count: Some(scalar(words.get(2))?),
                        value: scalar(words.get(3))?,
                    }
                } else {
                    let (Some(name), None) = (words.get(2), words.get(3)) else {
                        return Err(err(
                            line_no,
                            format!("expected 'property TYPE NAME', found '{line}'"),
                        ));
                    };
                    Property {
                        name: name.to_string(),
                        list_count: None,
                        value: scalar(words.get(1))?,
                    }
                };
                element.properties.push(property);
            }
            Some("end_header") => break,
            Some(other) => return Err(err(line_no, format!("unknown header keyword '{other}'"))),
        }
    }
    let encoding = encoding.ok_or_else(|| err(line_no, "header has no format line".into()))?;
    if let Some(e) = elements
        .iter()
        .find(|e| e.count > 0 && e.properties.is_empty())
    {
        return Err(err(
            line_no,
            format!(
                "element {} declares {} rows but no properties",
                e.name, e.count
            ),
        ));
    }
    Ok(Header {
        encoding,
        elements,
        body: pos,
        lines: line_no,
        viewpoint,
    })
}

/// Reads a PLY file's `vertex` element (x, y, z, optional nx, ny, nz) and its `face` element.
pub(super) fn read(path: &Path, data: &[u8]) -> Result<RawCloud> {
    let header = parse_header(path, data)?;
    let vertex = header
        .elements
        .iter()
        .find(|e| e.name == "vertex")
        .ok_or_else(|| Error::parse(path, "header", "no 'element vertex'"))?;
    let xyz = ["x", "y", "z"].map(|n| vertex.index(&[n]));
    let [Some(ix), Some(iy), Some(iz)] = xyz else {
        return Err(Error::parse(
            path,
            "header",
            "element vertex lacks a property x, y or z",
        ));
    };
    let normal_idx =
        [["nx", "normal_x"], ["ny", "normal_y"], ["nz", "normal_z"]].map(|n| vertex.index(&n));
    let has_normals = normal_idx.iter().all(Option::is_some);
    let color_idx = [
        ["red", "diffuse_red"],
        ["green", "diffuse_green"],
        ["blue", "diffuse_blue"],
    ]
    .map(|n| vertex.index(&n));
    let has_colors = color_idx.iter().all(Option::is_some);
    let label_idx = vertex.index(&["label"]);
    let mut cloud = RawCloud {
        viewpoint: header.viewpoint,
        ..Default::default()
    };
    let mut sink =
        |element: &Element, row: usize, values: &[f64], lists: &[Vec<f64>]| -> Result<()> {
            if element.name == "vertex" {
                cloud.positions.push(Vec3::new(
                    values[ix] as f32,
                    values[iy] as f32,
                    values[iz] as f32,
                ));
                if has_normals {
                    let n = normal_idx.map(|i| values[i.expect("checked")] as f32);
                    cloud
                        .normals
                        .get_or_insert_with(Vec::new)
                        .push(Vec3::from(n));
                }
                if has_colors {
                    let c = color_idx.map(|i| values[i.expect("checked")].clamp(0.0, 255.0) as u8);
                    cloud.colors.get_or_insert_with(Vec::new).push(c);
                }
                if let Some(li) = label_idx {
                    let l = values[li];
                    if l.fract() != 0.0 || !l.is_finite() || l < 0.0 || l > u32::MAX as f64 {
                        return Err(Error::parse(
                            path,
                            format!("vertex {row}"),
                            format!(
                                "label {l} is not a whole number ≥ 0 (0 the plane, k > 0 object k)"
                            ),
                        ));
                    }
                    cloud.labels.get_or_insert_with(Vec::new).push(l as i64);
                }
            } else if element.name == "face" {
                let Some(list) = lists.first() else {
                    return Err(Error::parse(
                        path,
                        format!("face {row}"),
                        "element face has no list property",
                    ));
                };
                let mut idx = Vec::with_capacity(list.len());
                for &v in list {
                    if v < 0.0 || v.fract() != 0.0 || v >= vertex.count as f64 {
                        return Err(Error::parse(
                            path,
                            format!("face {row}"),
                            format!(
                                "vertex index {v} out of range (the file has {} vertices)",
                                vertex.count
                            ),
                        ));
                    }
                    idx.push(v as u32);
                }
                for k in 1..idx.len().saturating_sub(1) {
                    cloud.faces.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            Ok(())
        };
    match header.encoding {
        Encoding::Ascii => read_ascii(path, data, &header, &mut sink)?,
        Encoding::BinaryLe | Encoding::BinaryBe => read_binary(path, data, &header, &mut sink)?,
    }
    Ok(cloud)
}

type Sink<'a> = dyn FnMut(&Element, usize, &[f64], &[Vec<f64>]) -> Result<()> + 'a;

fn read_ascii(path: &Path, data: &[u8], header: &Header, sink: &mut Sink<'_>) -> Result<()> {
    let text = std::str::from_utf8(&data[header.body..])
        .map_err(|_| Error::parse(path, "body", "ascii PLY body is not text"))?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + header.lines + 1, l.trim()));
    let mut values = Vec::new();
    let mut lists: Vec<Vec<f64>> = Vec::new();
    for element in &header.elements {
        for row in 0..element.count {
            let (line_no, line) = loop {
                match lines.next() {
                    Some((_, "")) => continue,
                    Some(l) => break l,
                    None => {
                        return Err(Error::parse(
                            path,
                            format!("{} {row}", element.name),
                            format!(
                                "the header declares {} {} rows but the data ends after {row}",
                                element.count, element.name
                            ),
                        ))
                    }
                }
            };
            let at = || format!("line {line_no}");
            let mut tokens = line.split_whitespace();
            let mut next = |s: Scalar| -> Result<f64> {
                let token = tokens.next().ok_or_else(|| {
                    Error::parse(
                        path,
                        at(),
                        format!("too few values for element {}", element.name),
                    )
                })?;
                let bad = || Error::parse(path, at(), format!("non-numeric token '{token}'"));
                // f32 properties parse as f32 so that a written f32 reads back bit for bit.
                match s {
                    Scalar::F32 => token.parse::<f32>().map(f64::from).map_err(|_| bad()),
                    _ => token.parse::<f64>().map_err(|_| bad()),
                }
            };
            values.clear();
            lists.clear();
            for p in &element.properties {
                match p.list_count {
                    None => values.push(next(p.value)?),
                    Some(count) => {
                        let n = next(count)?;
                        let list = (0..n as usize)
                            .map(|_| next(p.value))
                            .collect::<Result<Vec<_>>>()?;
                        values.push(n);
                        lists.push(list);
                    }
                }
            }
            sink(element, row, &values, &lists)?;
        }
    }
    Ok(())
}

fn read_binary(path: &Path, data: &[u8], header: &Header, sink: &mut Sink<'_>) -> Result<()> {
    let big = header.encoding == Encoding::BinaryBe;
    let mut pos = header.body;
    let mut values = Vec::new();
    let mut lists: Vec<Vec<f64>> = Vec::new();
    for element in &header.elements {
        // Rows of scalars only have one size: a count the data cannot hold fails at once.
        if element.properties.iter().all(|p| p.list_count.is_none()) {
            let row: usize = element.properties.iter().map(|p| p.value.size()).sum();
            let left = data.len().saturating_sub(pos);
            if element.count.saturating_mul(row) > left {
                return Err(Error::parse(
                    path,
                    format!("{} {}", element.name, left / row.max(1)),
                    format!(
                        "truncated binary data: the header declares {} {} rows of {row} bytes, the file holds {} bytes after the header",
                        element.count,
                        element.name,
                        left
                    ),
                ));
            }
        }
        for row in 0..element.count {
            let truncated = || {
                Error::parse(
                    path,
                    format!("{} {row}", element.name),
                    format!(
                        "truncated binary data: the header declares {} {} rows",
                        element.count, element.name
                    ),
                )
            };
            let mut take = |s: Scalar| -> Result<f64> {
                let bytes = data.get(pos..pos + s.size()).ok_or_else(truncated)?;
                pos += s.size();
                Ok(s.decode(bytes, big))
            };
            values.clear();
            lists.clear();
            for p in &element.properties {
                match p.list_count {
                    None => values.push(take(p.value)?),
                    Some(count) => {
                        let n = take(count)?;
                        let list = (0..n as usize)
                            .map(|_| take(p.value))
                            .collect::<Result<Vec<_>>>()?;
                        values.push(n);
                        lists.push(list);
                    }
                }
            }
            sink(element, row, &values, &lists)?;
        }
    }
    Ok(())
}

/// Writes points with normals as PLY in the given encoding; a `viewpoint` is recorded as a
/// `comment camera X Y Z` line.
pub(super) fn write(
    out: &mut Vec<u8>,
    points: &[Vec3],
    normals: Option<&[Vec3]>,
    labels: Option<&[u32]>,
    encoding: Encoding,
    viewpoint: Option<Vec3>,
) {
    write_mesh(out, points, normals, labels, &[], encoding, viewpoint);
}

/// Writes points with normals, and triangles when `faces` has any, as PLY.
pub(super) fn write_mesh(
    out: &mut Vec<u8>,
    points: &[Vec3],
    normals: Option<&[Vec3]>,
    labels: Option<&[u32]>,
    faces: &[[u32; 3]],
    encoding: Encoding,
    viewpoint: Option<Vec3>,
) {
    let format = match encoding {
        Encoding::Ascii => "ascii",
        Encoding::BinaryLe => "binary_little_endian",
        Encoding::BinaryBe => "binary_big_endian",
    };
    let mut head = format!("ply\nformat {format} 1.0\ncomment written by graspmap\n");
    if let Some(v) = viewpoint {
        head += &format!("comment camera {} {} {}\n", v.x, v.y, v.z);
    }
    head += &format!("element vertex {}\n", points.len());
    head += "property float x\nproperty float y\nproperty float z\n";
    if normals.is_some() {
        head += "property float nx\nproperty float ny\nproperty float nz\n";
    }
    if labels.is_some() {
        head += "property uint label\n";
    }
    if !faces.is_empty() {
        head += &format!(
            "element face {}\nproperty list uchar uint vertex_indices\n",
            faces.len()
        );
    }
    head += "end_header\n";
    out.extend_from_slice(head.as_bytes());
    for (i, p) in points.iter().enumerate() {
        let mut row = p.to_array().to_vec();
        if let Some(n) = normals {
            row.extend_from_slice(&n[i].to_array());
        }
        let label = labels.map(|l| l[i]);
        match encoding {
            Encoding::Ascii => {
                let mut line: Vec<String> = row.iter().map(f32::to_string).collect();
                line.extend(label.map(|l| l.to_string()));
                out.extend_from_slice(line.join(" ").as_bytes());
                out.push(b'\n');
            }
            Encoding::BinaryLe => {
                row.iter()
                    .for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
                if let Some(l) = label {
                    out.extend_from_slice(&l.to_le_bytes());
                }
            }
            Encoding::BinaryBe => {
                row.iter()
                    .for_each(|v| out.extend_from_slice(&v.to_be_bytes()));
                if let Some(l) = label {
                    out.extend_from_slice(&l.to_be_bytes());
                }
            }
        }
    }
    for f in faces {
        match encoding {
            Encoding::Ascii => {
                out.extend_from_slice(format!("3 {} {} {}\n", f[0], f[1], f[2]).as_bytes());
            }
            Encoding::BinaryLe => {
                out.push(3);
                f.iter()
                    .for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
            }
            Encoding::BinaryBe => {
                out.push(3);
                f.iter()
                    .for_each(|v| out.extend_from_slice(&v.to_be_bytes()));
            }
        }
    }
}
