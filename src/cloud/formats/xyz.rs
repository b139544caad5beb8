//! XYZ / CSV text: `x y z [nx ny nz]` per line, spaces or commas, `#` comments, an optional header.

use std::path::Path;

use glam::Vec3;

use super::RawCloud;
use crate::error::{Error, Result};

/// Reads `x y z [nx ny nz]` rows. A first data line with a non-numeric token is a header;
/// when it names `x y z` (and `nx ny nz`), those columns are used wherever they stand.
pub(super) fn read(path: &Path, data: &[u8]) -> Result<RawCloud> {
    let text =
        std::str::from_utf8(data).map_err(|_| Error::parse(path, "file", "not a text file"))?;
    let mut columns: Option<[usize; 6]> = None;
    let mut with_normals = None;
    let mut cloud = RawCloud::default();
    let mut seen_data = false;
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let tokens: Vec<&str> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|t| !t.is_empty())
            .collect();
        let numbers: Vec<Option<f32>> = tokens.iter().map(|t| t.parse::<f32>().ok()).collect();
        if !seen_data && numbers.iter().any(Option::is_none) {
            let find = |names: &[&str]| {
                tokens
                    .iter()
                    .position(|t| names.iter().any(|n| t.eq_ignore_ascii_case(n)))
            };
            let [x, y, z] = [find(&["x"]), find(&["y"]), find(&["z"])];
            let [nx, ny, nz] = [
                find(&["nx", "normal_x"]),
                find(&["ny", "normal_y"]),
                find(&["nz", "normal_z"]),
            ];
            let (Some(x), Some(y), Some(z)) = (x, y, z) else {
                return Err(Error::parse(
                    path,
                    format!("line {line_no}"),
                    format!("header '{line}' names no x, y, z columns"),
                ));
            };
            with_normals = Some(nx.is_some() && ny.is_some() && nz.is_some());
            columns = Some([x, y, z, nx.unwrap_or(0), ny.unwrap_or(0), nz.unwrap_or(0)]);
            seen_data = true;
            continue;
        }
        seen_data = true;
        let cols = *columns.get_or_insert([0, 1, 2, 3, 4, 5]);
        let normals = *with_normals.get_or_insert(tokens.len() >= 6);
        let needed = if normals {
            cols.iter().max().copied().unwrap_or(5) + 1
        } else {
            cols[..3].iter().max().copied().unwrap_or(2) + 1
        };
        if tokens.len() < needed {
            return Err(Error::parse(
                path,
                format!("line {line_no}"),
                format!("expected {needed} values, found {}", tokens.len()),
            ));
        }
        let value = |c: usize| {
            numbers[c].ok_or_else(|| {
                Error::parse(
                    path,
                    format!("line {line_no}"),
                    format!("non-numeric token '{}'", tokens[c]),
                )
            })
        };
        cloud
            .positions
            .push(Vec3::new(value(cols[0])?, value(cols[1])?, value(cols[2])?));
        if normals {
            let n = Vec3::new(value(cols[3])?, value(cols[4])?, value(cols[5])?);
            cloud.normals.get_or_insert_with(Vec::new).push(n);
        }
    }
    Ok(cloud)
}

/// Writes `x y z nx ny nz` rows with a header line.
pub(super) fn write(out: &mut Vec<u8>, points: &[Vec3], normals: Option<&[Vec3]>) {
    out.extend_from_slice(if normals.is_some() {
        b"x y z nx ny nz\n"
    } else {
        b"x y z\n"
    });
    for (i, p) in points.iter().enumerate() {
        let mut row = format!("{} {} {}", p.x, p.y, p.z);
        if let Some(n) = normals {
            row += &format!(" {} {} {}", n[i].x, n[i].y, n[i].z);
        }
        row.push('\n');
        out.extend_from_slice(row.as_bytes());
    }
}
