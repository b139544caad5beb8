//! STL, ascii and binary. Identical corner positions are merged into one vertex.

use std::collections::HashMap;
use std::path::Path;

use glam::Vec3;

use super::RawCloud;
use crate::error::{Error, Result};

/// Reads an STL file, binary or ascii (told apart by content, not by the word `solid`).
pub(super) fn read(path: &Path, data: &[u8]) -> Result<RawCloud> {
    let binary_len = |n: u32| 84 + 50 * n as usize;
    let is_binary = data.len() >= 84
        && binary_len(u32::from_le_bytes(
            data[80..84].try_into().expect("4 bytes"),
        )) == data.len();
    let corners = if is_binary {
        read_binary(data)
    } else {
        read_ascii(path, data)?
    };
    let mut cloud = RawCloud::default();
    let mut index: HashMap<[u32; 3], u32> = HashMap::new();
    for tri in corners.chunks(3) {
        let mut face = [0u32; 3];
        for (k, p) in tri.iter().enumerate() {
            face[k] = *index
                .entry(p.to_array().map(f32::to_bits))
                .or_insert_with(|| {
                    cloud.positions.push(*p);
                    (cloud.positions.len() - 1) as u32
                });
        }
        cloud.faces.push(face);
    }
    Ok(cloud)
}

fn read_binary(data: &[u8]) -> Vec<Vec3> {
    let n = u32::from_le_bytes(data[80..84].try_into().expect("4 bytes")) as usize;
    let f = |o: usize| f32::from_le_bytes(data[o..o + 4].try_into().expect("4 bytes"));
    let mut corners = Vec::with_capacity(3 * n);
    for t in 0..n {
        let base = 84 + 50 * t + 12;
        for k in 0..3 {
            let o = base + 12 * k;
            corners.push(Vec3::new(f(o), f(o + 4), f(o + 8)));
        }
    }
    corners
}

fn read_ascii(path: &Path, data: &[u8]) -> Result<Vec<Vec3>> {
    let text = std::str::from_utf8(data).map_err(|_| {
        Error::parse(
            path,
            "file",
            "neither a binary STL (size does not match its triangle count) nor text",
        )
    })?;
    if !text.trim_start().starts_with("solid") {
        return Err(Error::parse(
            path,
            "line 1",
            "an ascii STL starts with 'solid'",
        ));
    }
    let mut corners = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() == Some("vertex") {
            let mut v = [0f32; 3];
            for c in &mut v {
                let t = words.next().ok_or_else(|| {
                    Error::parse(path, format!("line {}", i + 1), "vertex needs 3 values")
                })?;
                *c = t.parse().map_err(|_| {
                    Error::parse(
                        path,
                        format!("line {}", i + 1),
                        format!("non-numeric token '{t}'"),
                    )
                })?;
            }
            corners.push(Vec3::from(v));
        }
    }
    if corners.len() % 3 != 0 {
        return Err(Error::parse(
            path,
            "facets",
            "vertex count is not a multiple of 3",
        ));
    }
    Ok(corners)
}
