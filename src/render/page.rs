//! A map as one self-contained interactive HTML page (`graspmap view`, `--html`,
//! `Map.to_html`): three.js (vendored in `viewer/three/`, inlined) draws the sphere of
//! directions coloured as SPEC §8 colours it, the object's points and the gripper at a chosen
//! direction's best roll; the map's data travel in the page as zlib-compressed binary arrays
//! in base64, described by a JSON manifest. No request leaves the page.
//!
//! What the page embeds, per measure: each direction's value (as the picture aggregates
//! it), the row of its best `ok` roll, its ten best poses, and the SPEC §8 field sampled at
//! the vertices of a latitude–longitude mesh ([`SPHERE_LATS`] × [`SPHERE_LONS`]; row 0 at
//! the north pole, column 0 at longitude −π, as `viewer/viewer.js` builds it), as colormap
//! indices. Every `map.csv` column of the rows any of those name, every pose's status and
//! direction, the points (at most [`MAX_POINTS`]) and the gripper's boxes.

use std::f32::consts::PI;
use std::io::Write as _;
use std::path::Path;
use std::sync::OnceLock;

use base64::Engine as _;
use glam::{Quat, Vec3};
use rayon::prelude::*;
use serde_json::{json, Value};

use super::colormap::{lut_index, NO_DATA};
use super::field::{aggregate_rolls, DirectionValue};
use super::field::{direction, groups, Field, PoseSample};
use super::picture::{object_name, with_occluded, PictureSpec};
use super::scene::hand_at;
use super::view::to_byte;
use super::Colormap;
use crate::base::names::Named;
use crate::error::{Error, Result};
use crate::map::folder::MapTable;
use crate::map::table::{Column, Table};
use crate::poses::Pose;
use crate::score::Status;

/// Latitude rows of the page's sphere mesh (vertices: `SPHERE_LATS + 1` rows).
pub const SPHERE_LATS: usize = 128;
/// Longitude columns of the page's sphere mesh (the mesh wraps: no seam column).
pub const SPHERE_LONS: usize = 256;
/// The most object points a page draws (evenly strided beyond).
pub const MAX_POINTS: usize = 50_000;
/// Best poses listed per measure.
pub const TOP: usize = 10;

const TEMPLATE: &str = include_str!("../../viewer/page.html");
const F32TEXT: &str = include_str!("../../viewer/f32text.js");
const COMMON: &str = include_str!("../../viewer/common.js");
const APP: &str = include_str!("../../viewer/viewer.js");
const THREE_CORE: &str = include_str!("../../viewer/three/three.core.js");
const THREE_MODULE: &str = include_str!("../../viewer/three/three.module.js");
const ORBIT_CONTROLS: &str = include_str!("../../viewer/three/OrbitControls.js");

/// The measures a page offers, in this order, where `map.csv` has their column.
fn measure_names() -> impl Iterator<Item = &'static str> {
    crate::map::map_measures()
        .chain(&crate::map::ROBUST_MEASURES)
        .map(|(n, _)| *n)
        .chain(crate::map::OUTCOME_COLUMNS)
}

/// The page's binary arrays, laid out one after another, and their manifest entries.
#[derive(Default)]
pub(super) struct Blob {
    pub(super) bytes: Vec<u8>,
    pub(super) arrays: serde_json::Map<String, Value>,
}

impl Blob {
    /// Appends an array of `kind` (`u8`, `i8`, `u32`, `f32`, `f64`) whose elements are
    /// `size` bytes, stored byte-plane by byte-plane (all first bytes, then all second
    /// bytes, …), which compresses numbers far better than element order.
    pub(super) fn push(&mut self, name: &str, kind: &str, size: usize, raw: &[u8]) {
        let n = raw.len() / size;
        let offset = self.bytes.len();
        for b in 0..size {
            self.bytes.extend((0..n).map(|i| raw[i * size + b]));
        }
        self.arrays.insert(
            name.into(),
            json!({ "offset": offset, "count": n, "type": kind }),
        );
    }

    pub(super) fn f32(&mut self, name: &str, v: &[f32]) {
        self.push(name, "f32", 4, bytemuck::cast_slice(v));
    }

    pub(super) fn u32(&mut self, name: &str, v: &[u32]) {
        self.push(name, "u32", 4, bytemuck::cast_slice(v));
    }

    pub(super) fn u8(&mut self, name: &str, v: &[u8]) {
        self.push(name, "u8", 1, v);
    }
}

/// zlib-compressed, then base64: how the page carries bytes.
fn packed(bytes: &[u8]) -> String {
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
    z.write_all(bytes).expect("writes to memory");
    base64::engine::general_purpose::STANDARD.encode(z.finish().expect("writes to memory"))
}

/// three.js's two modules and its orbit controls, packed (once per process).
fn three_packed() -> &'static [String; 3] {
    static THREE: OnceLock<[String; 3]> = OnceLock::new();
    THREE.get_or_init(|| [THREE_CORE, THREE_MODULE, ORBIT_CONTROLS].map(|s| packed(s.as_bytes())))
}

/// JSON text safe inside a `<script>` element: `<`, `>`, `&` and the two line separators
/// JavaScript once rejected are written as `\u` escapes (they occur only inside strings).
fn script_json(v: &Value) -> String {
    let text = serde_json::to_string(v).expect("json serialises");
    let mut out = String::with_capacity(text.len());
    for ch in text.chars() {
        match ch {
            '<' | '>' | '&' | '\u{2028}' | '\u{2029}' => {
                out.push_str(&format!("\\u{:04x}", ch as u32));
            }
            _ => out.push(ch),
        }
    }
    out
}

/// What a page shows: the map (its `map.csv` table and `map.json`), the object's points and
/// normals, the initial look (`spec`: measure, aggregate, shell, view, cut, colormap,
/// background) and where the map is (its `map.csv`, for messages and the caption).
pub struct PageInput<'a> {
    /// `map.csv`'s columns.
    pub table: &'a Table,
    /// `map.json`'s content.
    pub json: &'a Value,
    /// The object's points.
    pub points: &'a [Vec3],
    /// Their normals.
    pub normals: &'a [Vec3],
    /// Per point, whether completion predicted it (SPEC §10); drawn apart.
    pub predicted: Option<&'a [bool]>,
    /// The initial look.
    pub spec: &'a PictureSpec,
    /// The map's `map.csv` (written or to be written).
    pub source: &'a Path,
}

/// The page's HTML.
pub fn page_html(input: &PageInput<'_>) -> Result<String> {
    let table = MapTable::from_table(input.source, input.table, input.json.clone())?;
    let com = table.com()?;
    let spec = input.spec;
    let measures: Vec<&str> = measure_names()
        .filter(|m| table.column(m).is_ok())
        .collect();
    if !measures.contains(&spec.measure.as_str()) {
        return Err(Error::invalid(
            "measure",
            format!(
                "the map has no column '{}' (it has {})",
                spec.measure,
                measures.join(", ")
            ),
        ));
    }
    let samples: Vec<PoseSample> = (0..table.len())
        .map(|i| {
            let [shell, dir, roll] = table.index[i];
            PoseSample {
                direction: (table.poses[i].origin - com).normalize_or(Vec3::Z),
                shell,
                dir,
                roll,
                value: None,
            }
        })
        .collect();
    let dirs = groups(&samples, spec.shell);
    if dirs.is_empty() {
        return Err(Error::invalid(
            "shell",
            format!("the map has no poses on shell {}", spec.shell),
        ));
    }
    let radii: Vec<f32> = dirs
        .iter()
        .flat_map(|g| &g.poses)
        .map(|&i| table.poses[i].origin.distance(com))
        .collect();
    let radius = radii.iter().sum::<f32>() / radii.len() as f32;
    // Per measure: each direction's value and best row, the field at the mesh's vertices.
    let per_measure: Vec<MeasureData> = measures
        .par_iter()
        .map(|m| measure_data(&table, &samples, &dirs, m, spec))
        .collect::<Result<_>>()?;
    // The rows the page can list: every direction's best and every measure's top.
    let mut rows: Vec<usize> = per_measure
        .iter()
        .flat_map(|d| d.best.iter().chain(&d.top).copied())
        .collect();
    rows.sort_unstable();
    rows.dedup();
    let row_of = |pose: usize| rows.binary_search(&pose).expect("listed") as u32;

    let mut blob = Blob::default();
    let status_code: Vec<u8> = table
        .status
        .iter()
        .map(|s| Status::ALL.iter().position(|a| a == s).expect("listed") as u8)
        .collect();
    blob.u8("pose_status", &status_code);
    let mut pose_group = vec![u32::MAX; table.len()];
    for (g, d) in dirs.iter().enumerate() {
        for &i in &d.poses {
            pose_group[i] = g as u32;
        }
    }
    blob.u32("pose_group", &pose_group);
    let group_dir: Vec<f32> = dirs.iter().flat_map(|g| g.direction.to_array()).collect();
    blob.f32("group_dir", &group_dir);
    let row_poses: Vec<u32> = rows.iter().map(|&r| r as u32).collect();
    blob.u32("rows", &row_poses);
    let columns = carry_rows(&mut blob, input.table, &rows);
    for d in &per_measure {
        blob.f32(&format!("value:{}", d.name), &d.values);
        let best: Vec<u32> = d.best.iter().map(|&p| row_of(p)).collect();
        blob.u32(&format!("best:{}", d.name), &best);
        let top: Vec<u32> = d.top.iter().map(|&p| row_of(p)).collect();
        blob.u32(&format!("top:{}", d.name), &top);
        let column = table.column(d.name)?;
        let top_value: Vec<f32> = d.top.iter().map(|&p| column[p]).collect();
        blob.f32(&format!("top_value:{}", d.name), &top_value);
        blob.u8(&format!("field:{}", d.name), &d.field);
        blob.u8(&format!("valid:{}", d.name), &d.valid);
    }
    let colormaps: Vec<&str> = Colormap::CHOICES.iter().map(|(_, n, _)| *n).collect();
    for (c, name, _) in Colormap::CHOICES {
        let lut: Vec<u8> = c.table().iter().flat_map(|x| x.map(to_byte)).collect();
        blob.u8(&format!("lut:{name}"), &lut);
    }
    let (kept, point_size, predicted) = carry_object(&mut blob, input);

    let cloud = input.json["cloud"].as_str().unwrap_or("").to_string();
    let occluded = table
        .status
        .iter()
        .filter(|s| **s == Status::Occluded)
        .count() as u64;
    let view = spec.look.views.first().copied().unwrap_or((30.0, 20.0));
    let rolls = table.json["sampling"]["rolls"].as_u64().unwrap_or(1) as usize;
    let current = Colormap::CHOICES
        .iter()
        .find(|(c, _, _)| *c == spec.look.colormap)
        .map_or("viridis", |(_, n, _)| *n);
    let meta = json!({
        "title": with_occluded(object_name(Path::new(&cloud)), occluded),
        "cloud": cloud,
        "source": input.source.parent().unwrap_or(Path::new("")).display().to_string(),
        "com": com.to_array(),
        "radius": radius,
        "poses": table.len(),
        "directions": dirs.len(),
        "rolls": rolls,
        "aggregate": spec.aggregate.describe(rolls),
        "shell": spec.shell,
        "measure": spec.measure,
        "measures": measures,
        "colormap": current,
        "colormaps": colormaps,
        "no_data": NO_DATA.map(to_byte),
        "cut": spec.look.cut,
        "view": [view.0, view.1],
        "background": spec.look.background.map(to_byte),
        "statuses": Status::ALL.map(Status::name),
        "columns": columns,
        "sphere": { "lats": SPHERE_LATS, "lons": SPHERE_LONS },
        "box_triangles": super::glb::BOX_TRIANGLES,
        "box_edges": super::EDGES,
        "points": kept,
        "point_size": point_size,
        "points_total": input.points.len(),
        "predicted": predicted,
        "arrays": blob.arrays,
        "generator": concat!("graspmap ", env!("CARGO_PKG_VERSION")),
    });
    Ok(fill_template(TEMPLATE, APP, &meta, &blob.bytes))
}

/// Writes the page of `input` to `path` (through a temporary file renamed into place).
pub fn write_page(path: &Path, input: &PageInput<'_>) -> Result<()> {
    crate::base::files::write_atomic(path, page_html(input)?.as_bytes())
}

/// Writes the page of `map` (about to be written, or written, to `dir`), whose object has
/// `points` and `normals` (and, per point, whether completion predicted it), to `out`.
pub fn write_map_page(
    map: &crate::GraspMap,
    points: &[Vec3],
    normals: &[Vec3],
    predicted: Option<&[bool]>,
    spec: &PictureSpec,
    dir: &Path,
    out: &Path,
) -> Result<()> {
    write_page(
        out,
        &PageInput {
            table: &map.to_table(),
            json: &map.to_json(),
            points,
            normals,
            predicted,
            spec,
            source: &dir.join("map.csv"),
        },
    )
}

/// Writes the page of the map folder `dir` (its `map.csv`, else `map.parquet`, and
/// `map.json`) to `out`; the object is the cloud `map.json` names unless `cloud` is given.
pub fn write_dir_page(
    dir: &Path,
    cloud: Option<&Path>,
    spec: &PictureSpec,
    out: &Path,
) -> Result<()> {
    let (csv, table, json) = crate::map::folder::read_folder(dir)?;
    let object = super::scene::map_cloud(&json, &dir.join("map.json"), cloud)?;
    // A completed cloud (`--completed-out`) labels its predicted points 1.
    let predicted: Option<Vec<bool>> = object
        .labels
        .as_ref()
        .filter(|_| json["completion"]["predicted_points"].as_u64().unwrap_or(0) > 0)
        .map(|l| l.iter().map(|&v| v == 1).collect());
    write_page(
        out,
        &PageInput {
            table: &table,
            json: &json,
            points: &object.points,
            normals: &object.normals,
            predicted: predicted.as_deref(),
            spec,
            source: &csv,
        },
    )
}

/// A page template (`viewer/page.html`, `viewer/plan.html`) with its placeholders filled:
/// the manifest, the data and three.js packed, the page's script `app`.
pub(super) fn fill_template(template: &str, app: &str, meta: &Value, bytes: &[u8]) -> String {
    let [core, module, orbit] = three_packed();
    let data = packed(bytes);
    let mut out = String::with_capacity(template.len() + data.len() + 2_000_000);
    let mut rest = template;
    while let Some(start) = rest.find("{{") {
        let end = start
            + rest[start..]
                .find("}}")
                .expect("template placeholders close");
        out.push_str(&rest[..start]);
        out.push_str(
            match &rest[start + 2..end] {
                "META" => script_json(meta),
                "DATA" => data.clone(),
                "THREE_CORE" => core.clone(),
                "THREE_MODULE" => module.clone(),
                "ORBIT_CONTROLS" => orbit.clone(),
                "APP" => format!("{F32TEXT}\n{COMMON}\n{app}"),
                other => unreachable!("unknown placeholder {other}"),
            }
            .as_str(),
        );
        rest = &rest[end + 2..];
    }
    out.push_str(rest);
    out
}

/// Stores every column of `table` for the `rows` the page can list (f32 figures as f32,
/// whole numbers as f64, text as indices into the column's texts) and returns the
/// manifest's column entries.
pub(super) fn carry_rows(blob: &mut Blob, table: &Table, rows: &[usize]) -> Vec<Value> {
    let mut columns = Vec::new();
    for (name, c) in table.names.iter().zip(&table.columns) {
        let key = format!("col:{name}");
        match c {
            Column::Int(v) => {
                let x: Vec<f64> = rows.iter().map(|&r| v[r] as f64).collect();
                blob.push(&key, "f64", 8, bytemuck::cast_slice(&x));
                columns.push(json!({ "name": name, "type": "int" }));
            }
            Column::Float(v) => {
                let x: Vec<f32> = rows.iter().map(|&r| v[r]).collect();
                blob.f32(&key, &x);
                columns.push(json!({ "name": name, "type": "f32" }));
            }
            Column::Text(v) => {
                let mut texts: Vec<&str> = rows.iter().map(|&r| v[r].as_str()).collect();
                texts.sort_unstable();
                texts.dedup();
                let codes: Vec<u32> = rows
                    .iter()
                    .map(|&r| texts.binary_search(&v[r].as_str()).expect("listed") as u32)
                    .collect();
                blob.u32(&key, &codes);
                columns.push(json!({ "name": name, "type": "text", "texts": texts }));
            }
        }
    }
    columns
}

/// Stores the object's points (at most [`MAX_POINTS`]), their normals (i8), which were
/// predicted (u8, when any) and the gripper's boxes at rest; returns how many points, their
/// square's width in metres and how many of them were predicted.
fn carry_object(blob: &mut Blob, input: &PageInput<'_>) -> (usize, f32, usize) {
    let keep = strided(input.points.len(), MAX_POINTS);
    let mut predicted = 0;
    if let Some(flags) = input.predicted {
        let drawn: Vec<u8> = keep
            .iter()
            .map(|&i| flags.get(i).copied().unwrap_or(false) as u8)
            .collect();
        predicted = drawn.iter().map(|&f| f as usize).sum();
        if predicted > 0 {
            blob.push("predicted", "u8", 1, &drawn);
        }
    }
    let points: Vec<f32> = keep
        .iter()
        .flat_map(|&i| input.points[i].to_array())
        .collect();
    blob.f32("points", &points);
    // Each point a square as wide as the discs of the pictures (SPEC §8's splats): twice
    // the median disc radius of the points drawn, in metres.
    let kept: Vec<Vec3> = keep.iter().map(|&i| input.points[i]).collect();
    let mut radii = super::scene::splat_radii(&kept);
    radii.sort_unstable_by(f32::total_cmp);
    let point_size = 2.0 * radii.get(radii.len() / 2).copied().unwrap_or(0.0);
    let normals: Vec<u8> = keep
        .iter()
        .flat_map(|&i| {
            let n = input.normals.get(i).copied().unwrap_or(Vec3::Z);
            n.to_array()
                .map(|x| ((x.clamp(-1.0, 1.0) * 127.0).round() as i8) as u8)
        })
        .collect();
    blob.push("normals", "i8", 1, &normals);
    let gripper: Option<crate::Gripper> =
        serde_json::from_value(input.json["gripper"].clone()).ok();
    let at_rest = Pose {
        origin: Vec3::ZERO,
        rotation: Quat::IDENTITY,
    };
    let hand: Vec<f32> = gripper
        .map(|g| hand_at(&g, &at_rest))
        .unwrap_or_default()
        .iter()
        .flatten()
        .flat_map(|c| c.to_array())
        .collect();
    blob.f32("hand", &hand);
    (keep.len(), point_size, predicted)
}

/// `m` evenly strided indices of `0..n` (all of them when `n ≤ m`).
pub(super) fn strided(n: usize, m: usize) -> Vec<usize> {
    if n <= m {
        (0..n).collect()
    } else {
        (0..m).map(|k| k * n / m).collect()
    }
}

/// One measure's share of the page.
struct MeasureData {
    name: &'static str,
    /// Per direction: the aggregated value, NaN where no pose is `ok`.
    values: Vec<f32>,
    /// Per direction: the pose of the best `ok` roll (the first of equals), else its first.
    best: Vec<usize>,
    /// The best `ok` poses ([`TOP`]), best first.
    top: Vec<usize>,
    /// Per mesh vertex: the colormap index of the field there.
    field: Vec<u8>,
    /// Per mesh vertex: 1 where the field has a value, 0 where it is grey.
    valid: Vec<u8>,
}

fn measure_data(
    table: &MapTable,
    samples: &[PoseSample],
    dirs: &[super::field::DirectionGroup],
    name: &'static str,
    spec: &PictureSpec,
) -> Result<MeasureData> {
    let column = table.column(name)?;
    let value = |i: usize| (table.status[i] == Status::Ok).then_some(column[i]);
    let mut values = Vec::with_capacity(dirs.len());
    let mut best = Vec::with_capacity(dirs.len());
    let mut field_values = Vec::with_capacity(dirs.len());
    for g in dirs {
        let rolls: Vec<(i32, Option<f32>)> = g
            .poses
            .iter()
            .map(|&i| (samples[i].roll, value(i)))
            .collect();
        let v = aggregate_rolls(&rolls, g.dir, spec.aggregate);
        values.push(v.unwrap_or(f32::NAN));
        field_values.push(DirectionValue {
            direction: g.direction,
            value: v,
        });
        let top =
            super::scene::best_ok(g.poses.iter().copied(), |i| table.status[i], |i| column[i]);
        best.push(top.unwrap_or(g.poses[0]));
    }
    let top = crate::map::folder::best(
        table,
        &crate::map::folder::BestOptions {
            measure: name.into(),
            top: TOP,
            min_distance: None,
        },
    )?;
    let field = Field::new(&field_values);
    let (mut index, mut valid) = (Vec::new(), Vec::new());
    for j in 0..=SPHERE_LATS {
        let lat = PI / 2.0 - j as f32 * PI / SPHERE_LATS as f32;
        for i in 0..SPHERE_LONS {
            let d = direction(-PI + i as f32 * 2.0 * PI / SPHERE_LONS as f32, lat);
            let v = field.field_at(d);
            index.push(v.map_or(0, |v| lut_index(v) as u8));
            valid.push(v.is_some() as u8);
        }
    }
    Ok(MeasureData {
        name,
        values,
        best,
        top,
        field: index,
        valid,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn script_json_escapes_what_could_close_the_script_and_stays_the_same_json() {
        let v = json!({ "cloud": "a</script><script>alert('x')</script>&\u{2028}\"" });
        let text = script_json(&v);
        assert!(!text.contains('<') && !text.contains('>') && !text.contains('&'));
        assert_eq!(serde_json::from_str::<Value>(&text).unwrap(), v);
    }

    #[test]
    fn byte_planes_hold_each_element_whole() {
        let mut blob = Blob::default();
        blob.u8("a", &[7]);
        blob.f32("b", &[1.5, -2.0]);
        let (o, n) = (
            blob.arrays["b"]["offset"].as_u64().unwrap() as usize,
            blob.arrays["b"]["count"].as_u64().unwrap() as usize,
        );
        let back: Vec<f32> = (0..n)
            .map(|i| f32::from_le_bytes(std::array::from_fn(|b| blob.bytes[o + b * n + i])))
            .collect();
        assert_eq!((o, back), (1, vec![1.5, -2.0]));
    }

    #[test]
    fn strided_keeps_every_point_up_to_the_cap_and_spreads_beyond() {
        assert_eq!(strided(3, 5), vec![0, 1, 2]);
        assert_eq!(strided(10, 4), vec![0, 2, 5, 7]);
    }
}
