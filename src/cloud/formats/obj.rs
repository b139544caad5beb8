//! Wavefront OBJ: `v`, `vn` and `f` lines (polygons fanned into triangles, negative indices allowed).

use std::path::Path;

use glam::Vec3;

use super::RawCloud;
use crate::error::{Error, Result};

/// A face corner: vertex index and optional normal index, as written (1-based or negative).
type Corner = (i64, Option<i64>);

/// Reads an OBJ mesh. A vertex's normal is the `vn` its faces name, when they name one.
pub(super) fn read(path: &Path, data: &[u8]) -> Result<RawCloud> {
    let text =
        std::str::from_utf8(data).map_err(|_| Error::parse(path, "file", "not a text file"))?;
    let mut cloud = RawCloud::default();
    let mut file_normals: Vec<Vec3> = Vec::new();
    let mut vertex_normal: Vec<Option<Vec3>> = Vec::new();
    let mut faces: Vec<(usize, Vec<Corner>)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let at = || format!("line {line_no}");
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut words = line.split_whitespace();
        let number = |t: Option<&str>| -> Result<f32> {
            let t = t.ok_or_else(|| Error::parse(path, at(), "too few values"))?;
            t.parse()
                .map_err(|_| Error::parse(path, at(), format!("non-numeric token '{t}'")))
        };
        match words.next() {
            Some("v") => {
                let (x, y, z) = (
                    number(words.next())?,
                    number(words.next())?,
                    number(words.next())?,
                );
                cloud.positions.push(Vec3::new(x, y, z));
                vertex_normal.push(None);
            }
            Some("vn") => file_normals.push(Vec3::new(
                number(words.next())?,
                number(words.next())?,
                number(words.next())?,
            )),
            Some("f") => {
                let mut corners = Vec::new();
                for w in words {
                    let mut parts = w.split('/');
                    let index = |t: Option<&str>| -> Result<Option<i64>> {
                        match t {
                            None | Some("") => Ok(None),
                            Some(t) => t.parse().map(Some).map_err(|_| {
                                Error::parse(path, at(), format!("bad face index '{w}'"))
                            }),
                        }
                    };
                    let v = index(parts.next())?
                        .ok_or_else(|| Error::parse(path, at(), format!("bad face index '{w}'")))?;
                    let _texture = parts.next();
                    corners.push((v, index(parts.next())?));
                }
                if corners.len() < 3 {
                    return Err(Error::parse(path, at(), "a face needs at least 3 vertices"));
                }
                faces.push((line_no, corners));
            }
            _ => {}
        }
    }
    let resolve = |i: i64, len: usize| -> Option<usize> {
        let r = if i < 0 { len as i64 + i } else { i - 1 };
        (r >= 0 && (r as usize) < len).then_some(r as usize)
    };
    for (line_no, corners) in faces {
        let mut idx = Vec::with_capacity(corners.len());
        for (v, vn) in corners {
            let vi = resolve(v, cloud.positions.len()).ok_or_else(|| {
                Error::parse(
                    path,
                    format!("line {line_no}"),
                    format!("vertex index {v} out of range"),
                )
            })?;
            if let Some(n) = vn {
                let ni = resolve(n, file_normals.len()).ok_or_else(|| {
                    Error::parse(
                        path,
                        format!("line {line_no}"),
                        format!("normal index {n} out of range"),
                    )
                })?;
                vertex_normal[vi] = Some(file_normals[ni]);
            }
            idx.push(vi as u32);
        }
        for k in 1..idx.len() - 1 {
            cloud.faces.push([idx[0], idx[k], idx[k + 1]]);
        }
    }
    if !vertex_normal.is_empty() && vertex_normal.iter().all(Option::is_some) {
        cloud.normals = Some(
            vertex_normal
                .into_iter()
                .map(|n| n.expect("checked"))
                .collect(),
        );
    }
    Ok(cloud)
}
