//! The map as glTF 2.0 binary (`.glb`) for Blender, three.js and trimesh: the sphere
//! coloured by the drawn measure (the PLY's mesh and colours), the object's points, and the
//! gripper's boxes at a pose; and the layout a plan's `.glb` shares ([`Part`]).

use std::path::Path;

use glam::Vec3;
use serde_json::{json, Value};

use super::field::Field;
use super::ply::sphere_mesh;
use super::view::{to_byte, OBJECT_COLOR};
use super::MapScene;
use crate::error::Result;

/// The gripper's colour (linear RGBA), a light grey.
const GRIPPER_COLOR: [f32; 4] = [0.7, 0.7, 0.72, 1.0];

/// The faces of a box whose corner `k` has bit 0 for +x, bit 1 for +y, bit 2 for +z (as
/// [`crate::gripper::GripperBox::corners`] lists them), two triangles each, wound outward.
pub(super) const BOX_TRIANGLES: [[u32; 3]; 12] = [
    [0, 2, 1],
    [1, 2, 3],
    [4, 5, 6],
    [5, 7, 6],
    [0, 1, 4],
    [1, 5, 4],
    [2, 6, 3],
    [3, 6, 7],
    [0, 4, 2],
    [2, 4, 6],
    [1, 3, 5],
    [3, 7, 5],
];

/// One mesh's data before it is laid out: its node's name, positions, optional RGBA
/// colours, optional triangle indices (none: points), optional material colour, and its
/// node's transform (translation, then rotation as `x, y, z, w`) when it is not the identity.
pub(super) struct Part {
    pub(super) name: String,
    pub(super) positions: Vec<Vec3>,
    pub(super) colors: Option<Vec<[u8; 4]>>,
    pub(super) triangles: Option<Vec<[u32; 3]>>,
    pub(super) material: Option<[f32; 4]>,
    pub(super) transform: Option<([f32; 3], [f32; 4])>,
}

/// Pads `bytes` with `with` to a multiple of 4 bytes (glTF's alignment).
fn pad(bytes: &mut Vec<u8>, with: u8) {
    while !bytes.len().is_multiple_of(4) {
        bytes.push(with);
    }
}

/// The glTF document and its binary chunk for `parts`.
pub(super) fn layout(parts: &[Part]) -> (Value, Vec<u8>) {
    let mut bin: Vec<u8> = Vec::new();
    let (mut views, mut accessors, mut meshes, mut nodes, mut materials) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut view = |bin: &mut Vec<u8>, bytes: &[u8], target: u32| -> usize {
        pad(bin, 0);
        views.push(json!({
            "buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len(), "target": target
        }));
        bin.extend_from_slice(bytes);
        views.len() - 1
    };
    for part in parts.iter().filter(|p| !p.positions.is_empty()) {
        let (lo, hi) = crate::cloud::bounds(&part.positions);
        let flat: Vec<f32> = part.positions.iter().flat_map(|p| p.to_array()).collect();
        let v = view(&mut bin, bytemuck::cast_slice(&flat), 34962);
        accessors.push(json!({
            "bufferView": v, "componentType": 5126, "count": part.positions.len(), "type": "VEC3",
            "min": lo.to_array(), "max": hi.to_array()
        }));
        let mut attributes = json!({ "POSITION": accessors.len() - 1 });
        if let Some(colors) = &part.colors {
            let v = view(&mut bin, bytemuck::cast_slice(colors), 34962);
            accessors.push(json!({
                "bufferView": v, "componentType": 5121, "normalized": true,
                "count": colors.len(), "type": "VEC4"
            }));
            attributes["COLOR_0"] = json!(accessors.len() - 1);
        }
        let mut primitive = json!({ "attributes": attributes, "mode": 0 });
        if let Some(triangles) = &part.triangles {
            let v = view(&mut bin, bytemuck::cast_slice(triangles), 34963);
            accessors.push(json!({
                "bufferView": v, "componentType": 5125, "count": 3 * triangles.len(),
                "type": "SCALAR"
            }));
            primitive["indices"] = json!(accessors.len() - 1);
            primitive["mode"] = json!(4);
        }
        if let Some(color) = part.material {
            materials.push(json!({
                "name": part.name,
                "pbrMetallicRoughness": { "baseColorFactor": color, "metallicFactor": 0.0 }
            }));
            primitive["material"] = json!(materials.len() - 1);
        }
        meshes.push(json!({ "name": part.name, "primitives": [primitive] }));
        let mut node = json!({ "name": part.name, "mesh": meshes.len() - 1 });
        if let Some((translation, rotation)) = part.transform {
            node["translation"] = json!(translation);
            node["rotation"] = json!(rotation);
        }
        nodes.push(node);
    }
    pad(&mut bin, 0);
    let mut doc = json!({
        "asset": { "version": "2.0", "generator": concat!("graspmap ", env!("CARGO_PKG_VERSION")) },
        "scene": 0,
        "scenes": [{ "nodes": (0..nodes.len()).collect::<Vec<_>>() }],
        "nodes": nodes,
        "meshes": meshes,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{ "byteLength": bin.len() }],
    });
    if !materials.is_empty() {
        doc["materials"] = json!(materials);
    }
    (doc, bin)
}

/// The bytes of a `.glb`: the 12-byte header, the JSON chunk (space-padded) and the binary
/// chunk (zero-padded), each a multiple of 4 bytes.
pub(super) fn container(doc: &Value, bin: &[u8]) -> Vec<u8> {
    let mut text = serde_json::to_vec(doc).expect("json serialises");
    pad(&mut text, b' ');
    let total = 12 + 8 + text.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(bin);
    out
}

/// Writes `scene` as `.glb`: the sphere (vertex colours from `field` through `lut`, as the
/// PLY), the object's points (a `POINTS` primitive in the pictures' object colour) and the
/// gripper's boxes (`scene.hand`, else `scene.best_hand`) as a grey triangle mesh.
pub fn export_glb(path: &Path, scene: &MapScene, field: &Field, lut: &[[f32; 3]]) -> Result<()> {
    let (sphere, faces) = sphere_mesh(scene, field, lut);
    let opaque = |c: [u8; 3]| [c[0], c[1], c[2], 255];
    let object = opaque(OBJECT_COLOR.map(to_byte));
    let hand = if scene.hand.is_empty() {
        &scene.best_hand
    } else {
        &scene.hand
    };
    let parts = [
        Part {
            name: "sphere".into(),
            positions: sphere.iter().map(|(p, _)| *p).collect(),
            colors: Some(sphere.iter().map(|(_, c)| opaque(*c)).collect()),
            triangles: Some(faces),
            material: None,
            transform: None,
        },
        Part {
            name: "points".into(),
            positions: scene.points.clone(),
            colors: Some(vec![object; scene.points.len()]),
            triangles: None,
            material: None,
            transform: None,
        },
        Part {
            name: "gripper".into(),
            positions: hand.iter().flatten().copied().collect(),
            colors: None,
            triangles: Some(
                (0..hand.len() as u32)
                    .flat_map(|b| BOX_TRIANGLES.map(|t| t.map(|k| 8 * b + k)))
                    .collect(),
            ),
            material: Some(GRIPPER_COLOR),
            transform: None,
        },
    ];
    let (doc, bin) = layout(&parts);
    crate::base::files::write_atomic(path, &container(&doc, &bin))
}
