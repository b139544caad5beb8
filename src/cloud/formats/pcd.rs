//! PCD (Point Cloud Library): `DATA ascii`, `DATA binary` and `DATA binary_compressed`
//! (LZF, field-major, as PCL's `savePCDFileBinaryCompressed` and Open3D write it); fields
//! `x y z` and optional `normal_x normal_y normal_z`; other fields are skipped.

use std::path::Path;

use glam::Vec3;

use super::{lzf, PcdData, RawCloud};
use crate::error::{Error, Result};

/// Values per point (the sum of the fields' COUNTs) a PCD header may declare: far more than
/// any descriptor PCL writes (FPFH 33, VFH 308), and a bound on what one point allocates.
const MAX_VALUES_PER_POINT: usize = 1 << 16;

struct Field {
    name: String,
    size: usize,
    kind: u8,
    count: usize,
}

impl Field {
    fn decode(&self, b: &[u8]) -> f64 {
        let arr = |n: usize| -> [u8; 8] {
            let mut a = [0u8; 8];
            a[..n].copy_from_slice(&b[..n]);
            a
        };
        match (self.kind, self.size) {
            (b'F', 4) => f32::from_le_bytes(b[..4].try_into().expect("4 bytes")) as f64,
            (b'F', _) => f64::from_le_bytes(arr(8)),
            (b'I', 1) => b[0] as i8 as f64,
            (b'I', 2) => i16::from_le_bytes([b[0], b[1]]) as f64,
            (b'I', 4) => i32::from_le_bytes(b[..4].try_into().expect("4 bytes")) as f64,
            (b'I', _) => i64::from_le_bytes(arr(8)) as f64,
            (_, n) => u64::from_le_bytes(arr(n)) as f64,
        }
    }
}

/// Reads a PCD file.
pub(super) fn read(path: &Path, data: &[u8]) -> Result<RawCloud> {
    let mut pos = 0;
    let mut line_no = 0;
    let mut names: Vec<String> = Vec::new();
    let mut sizes: Vec<usize> = Vec::new();
    let mut kinds: Vec<u8> = Vec::new();
    let mut counts: Vec<usize> = Vec::new();
    let mut points: Option<usize> = None;
    let (mut width, mut height) = (None, None);
    let mut viewpoint = None;
    let body;
    loop {
        let end = data[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .ok_or_else(|| {
                Error::parse(
                    path,
                    format!("line {}", line_no + 1),
                    "header has no DATA line",
                )
            })?;
        let line = String::from_utf8_lossy(&data[pos..pos + end])
            .trim()
            .to_string();
        pos += end + 1;
        line_no += 1;
        let at = format!("line {line_no}");
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let rest: Vec<&str> = words.collect();
        let numbers = |rest: &[&str]| -> Result<Vec<usize>> {
            rest.iter()
                .map(|w| {
                    w.parse().map_err(|_| {
                        Error::parse(path, at.clone(), format!("'{w}' is not a whole number"))
                    })
                })
                .collect()
        };
        match key.to_ascii_uppercase().as_str() {
            k if k.starts_with('#') => {}
            "VERSION" => {}
            "VIEWPOINT" => {
                let v: Vec<f32> = rest
                    .iter()
                    .map(|w| {
                        w.parse::<f32>().map_err(|_| {
                            Error::parse(
                                path,
                                at.clone(),
                                format!("VIEWPOINT value '{w}' is not a number"),
                            )
                        })
                    })
                    .collect::<Result<_>>()?;
                if v.len() != 7 || !v.iter().all(|x| x.is_finite()) {
                    return Err(Error::parse(
                        path,
                        at,
                        "VIEWPOINT needs 7 finite numbers: tx ty tz qw qx qy qz",
                    ));
                }
                viewpoint = Some(Vec3::new(v[0], v[1], v[2]));
            }
            "FIELDS" => names = rest.iter().map(|s| s.to_string()).collect(),
            "SIZE" => sizes = numbers(&rest)?,
            "TYPE" => {
                kinds = rest
                    .iter()
                    .map(|s| s.bytes().next().unwrap_or(b'?').to_ascii_uppercase())
                    .collect();
            }
            "COUNT" => counts = numbers(&rest)?,
            "WIDTH" => width = numbers(&rest)?.first().copied(),
            "HEIGHT" => height = numbers(&rest)?.first().copied(),
            "POINTS" => points = numbers(&rest)?.first().copied(),
            "DATA" => {
                body = match rest.first().copied() {
                    Some("ascii") => PcdData::Ascii,
                    Some("binary") => PcdData::Binary,
                    Some("binary_compressed") => PcdData::BinaryCompressed,
                    other => {
                        return Err(Error::parse(
                            path,
                            at,
                            format!(
                                "DATA {} is not supported (ascii, binary or binary_compressed)",
                                other.unwrap_or("")
                            ),
                        ))
                    }
                };
                break;
            }
            other => {
                return Err(Error::parse(
                    path,
                    at,
                    format!("unknown header keyword '{other}'"),
                ))
            }
        }
    }
    if counts.is_empty() {
        counts = vec![1; names.len()];
    }
    if counts.contains(&0) {
        return Err(Error::parse(path, "header", "a field's COUNT is 0"));
    }
    if names.is_empty()
        || sizes.len() != names.len()
        || kinds.len() != names.len()
        || counts.len() != names.len()
    {
        return Err(Error::parse(
            path,
            "header",
            "FIELDS, SIZE, TYPE and COUNT must list the same number of fields",
        ));
    }
    let fields: Vec<Field> = (0..names.len())
        .map(|i| Field {
            name: names[i].clone(),
            size: sizes[i],
            kind: kinds[i],
            count: counts[i],
        })
        .collect();
    for f in &fields {
        if !matches!(
            (f.kind, f.size),
            (b'F', 4 | 8) | (b'I' | b'U', 1 | 2 | 4 | 8)
        ) {
            return Err(Error::parse(
                path,
                "header",
                format!(
                    "field {} has unsupported TYPE/SIZE {}{}",
                    f.name, f.kind as char, f.size
                ),
            ));
        }
    }
    let n = points
        .or(width.zip(height).map(|(w, h)| w * h))
        .ok_or_else(|| Error::parse(path, "header", "no POINTS or WIDTH/HEIGHT"))?;
    let find = |name: &str| -> Option<usize> {
        let mut offset = 0;
        for f in &fields {
            if f.name == name {
                return Some(offset);
            }
            offset += f.count;
        }
        None
    };
    let [Some(ix), Some(iy), Some(iz)] = ["x", "y", "z"].map(find) else {
        return Err(Error::parse(path, "header", "FIELDS lacks x, y or z"));
    };
    let normal = ["normal_x", "normal_y", "normal_z"].map(find);
    let has_normals = normal.iter().all(Option::is_some);
    let label = find("label");
    let per_point = fields
        .iter()
        .try_fold(0usize, |sum, f| sum.checked_add(f.count))
        .unwrap_or(usize::MAX);
    if per_point > MAX_VALUES_PER_POINT {
        return Err(Error::parse(
            path,
            "header",
            format!(
                "COUNT gives a point {per_point} values, more than the {MAX_VALUES_PER_POINT} this reader takes"
            ),
        ));
    }
    let mut cloud = RawCloud {
        viewpoint,
        ..Default::default()
    };
    let mut push = |v: &[f64]| -> Result<()> {
        if let Some(li) = label {
            let l = v[li];
            if l.fract() != 0.0 || !l.is_finite() || l < 0.0 || l > u32::MAX as f64 {
                return Err(Error::parse(
                    path,
                    format!("point {}", cloud.positions.len()),
                    format!("label {l} is not a whole number ≥ 0 (0 the plane, k > 0 object k)"),
                ));
            }
            cloud.labels.get_or_insert_with(Vec::new).push(l as i64);
        }
        cloud
            .positions
            .push(Vec3::new(v[ix] as f32, v[iy] as f32, v[iz] as f32));
        if has_normals {
            let n = normal.map(|i| v[i.expect("checked")] as f32);
            cloud
                .normals
                .get_or_insert_with(Vec::new)
                .push(Vec3::from(n));
        }
        Ok(())
    };
    let mut values = vec![0.0f64; per_point];
    let stride: usize = fields.iter().map(|f| f.size * f.count).sum();
    if body == PcdData::Binary {
        for row in 0..n {
            let start = pos + row * stride;
            let bytes = data.get(start..start + stride).ok_or_else(|| {
                Error::parse(
                    path,
                    format!("point {row}"),
                    format!("truncated binary data: the header declares {n} points"),
                )
            })?;
            let mut off = 0;
            let mut k = 0;
            for f in &fields {
                for _ in 0..f.count {
                    values[k] = f.decode(&bytes[off..]);
                    off += f.size;
                    k += 1;
                }
            }
            push(&values)?;
        }
    } else if body == PcdData::BinaryCompressed {
        let word = |at: usize| -> Result<usize> {
            data.get(at..at + 4)
                .map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")) as usize)
                .ok_or_else(|| {
                    Error::parse(path, "compressed data", "the size words are cut short")
                })
        };
        let (packed, unpacked) = (word(pos)?, word(pos + 4)?);
        if Some(unpacked) != n.checked_mul(stride) {
            return Err(Error::parse(
                path,
                "compressed data",
                format!(
                    "{unpacked} bytes uncompressed, but {n} points of {stride} bytes are {}",
                    n as u128 * stride as u128
                ),
            ));
        }
        let stream = data.get(pos + 8..pos + 8 + packed).ok_or_else(|| {
            Error::parse(
                path,
                "compressed data",
                format!("truncated: the header declares {packed} compressed bytes"),
            )
        })?;
        let raw = lzf::decompress(stream, unpacked)
            .map_err(|m| Error::parse(path, "compressed data", m))?;
        // Field-major: each field's values for every point, one field after the other.
        let mut starts = Vec::with_capacity(fields.len());
        let mut start = 0;
        for f in &fields {
            starts.push(start);
            start += n * f.size * f.count;
        }
        for row in 0..n {
            let mut k = 0;
            for (f, &s) in fields.iter().zip(&starts) {
                for c in 0..f.count {
                    values[k] = f.decode(&raw[s + (row * f.count + c) * f.size..]);
                    k += 1;
                }
            }
            push(&values)?;
        }
    } else {
        let text = String::from_utf8_lossy(&data[pos..]);
        let mut rows = 0;
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || rows == n {
                continue;
            }
            let at = format!("line {}", line_no + i + 1);
            let tokens: Vec<&str> = line.split_whitespace().collect();
            if tokens.len() < per_point {
                return Err(Error::parse(
                    path,
                    at,
                    format!("expected {per_point} values, found {}", tokens.len()),
                ));
            }
            for (k, t) in tokens.iter().take(per_point).enumerate() {
                values[k] = t
                    .parse::<f32>()
                    .map(f64::from)
                    .or_else(|_| t.parse::<f64>())
                    .map_err(|_| {
                        Error::parse(path, at.clone(), format!("non-numeric token '{t}'"))
                    })?;
            }
            push(&values)?;
            rows += 1;
        }
        if rows < n {
            return Err(Error::parse(
                path,
                format!("point {rows}"),
                format!("the header declares {n} points but the data ends after {rows}"),
            ));
        }
    }
    Ok(cloud)
}

/// Writes points with normals as PCD (`DATA ascii`, `binary` or `binary_compressed`), with
/// the sensor at `viewpoint` (identity orientation), and a `label` field (`U 4`) when
/// `labels` are given.
pub(super) fn write(
    out: &mut Vec<u8>,
    points: &[Vec3],
    normals: Option<&[Vec3]>,
    labels: Option<&[u32]>,
    body: PcdData,
    viewpoint: Vec3,
) {
    let (mut fields, k) = if normals.is_some() {
        ("x y z normal_x normal_y normal_z".to_string(), 6)
    } else {
        ("x y z".to_string(), 3)
    };
    let (mut size, mut kind, mut count) = (" 4".repeat(k), " F".repeat(k), " 1".repeat(k));
    if labels.is_some() {
        fields += " label";
        size += " 4";
        kind += " U";
        count += " 1";
    }
    let n = points.len();
    let data = match body {
        PcdData::Ascii => "ascii",
        PcdData::Binary => "binary",
        PcdData::BinaryCompressed => "binary_compressed",
    };
    let head = format!(
        "# .PCD v0.7 - written by graspmap\nVERSION 0.7\nFIELDS {fields}\nSIZE{size}\nTYPE{kind}\nCOUNT{count}\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT {} {} {} 1 0 0 0\nPOINTS {n}\nDATA {data}\n",
        viewpoint.x, viewpoint.y, viewpoint.z,
    );
    out.extend_from_slice(head.as_bytes());
    let row = |i: usize| -> Vec<f32> {
        let mut row = points[i].to_array().to_vec();
        if let Some(nm) = normals {
            row.extend_from_slice(&nm[i].to_array());
        }
        row
    };
    let label = |i: usize| labels.map(|l| l[i]);
    match body {
        PcdData::Ascii => {
            for i in 0..n {
                let mut line: Vec<String> = row(i).iter().map(f32::to_string).collect();
                line.extend(label(i).map(|l| l.to_string()));
                out.extend_from_slice(line.join(" ").as_bytes());
                out.push(b'\n');
            }
        }
        PcdData::Binary => {
            for i in 0..n {
                row(i)
                    .iter()
                    .for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
                if let Some(l) = label(i) {
                    out.extend_from_slice(&l.to_le_bytes());
                }
            }
        }
        PcdData::BinaryCompressed => {
            let rows: Vec<Vec<f32>> = (0..n).map(row).collect();
            let mut raw = Vec::with_capacity(n * (k + 1) * 4);
            for field in 0..k {
                rows.iter()
                    .for_each(|r| raw.extend_from_slice(&r[field].to_le_bytes()));
            }
            if let Some(l) = labels {
                l.iter()
                    .for_each(|v| raw.extend_from_slice(&v.to_le_bytes()));
            }
            let packed = lzf::compress(&raw);
            out.extend_from_slice(&(packed.len() as u32).to_le_bytes());
            out.extend_from_slice(&(raw.len() as u32).to_le_bytes());
            out.extend_from_slice(&packed);
        }
    }
}
