//! What a picture needs of a map: per-direction values, the sphere, the object's points.

use std::path::Path;

use glam::Vec3;

use super::field::{aggregate, Aggregate, DirectionValue, PoseSample};
use crate::cloud::{self, LoadOptions, Units};
use crate::error::{Error, Result};
use crate::map::folder::MapTable;
use crate::map::GraspMap;
use crate::score::Status;

/// A map ready to draw.
#[derive(Clone, Debug)]
pub struct MapScene {
    /// Aggregated values per direction.
    pub values: Vec<DirectionValue>,
    /// The centre of mass (the sphere's centre).
    pub com: Vec3,
    /// The shell radius.
    pub radius: f32,
    /// The object's points.
    pub points: Vec<Vec3>,
    /// Their normals.
    pub normals: Vec<Vec3>,
    /// Each point's disc radius in metres ([`splat_radii`]).
    pub radii: Vec<f32>,
    /// Rolls per direction (for captions).
    pub rolls: usize,
    /// Gripper boxes to draw (palm, "+" finger, "−" finger), each as its 8 corners in object
    /// coordinates ([`hand_at`]); empty: none.
    pub hand: Vec<[Vec3; 8]>,
    /// The gripper's boxes at the best `ok` pose by the drawn measure (the first of
    /// equals), as [`MapScene::hand`]; empty when no pose is `ok`. The `.glb` draws them
    /// when `hand` is empty.
    pub best_hand: Vec<[Vec3; 8]>,
}

/// The corners, in object coordinates, of every box of `gripper` (SPEC §2 as boxes, or
/// §14; the "−" finger mirrored) at `pose`.
pub fn hand_at(gripper: &crate::Gripper, pose: &crate::Pose) -> Vec<[Vec3; 8]> {
    let f = pose.frame();
    let b = gripper.boxes();
    let mirrored: Vec<_> = b.finger.iter().map(|x| x.mirrored()).collect();
    b.palm
        .iter()
        .chain(&b.finger)
        .chain(&mirrored)
        .map(|x| {
            x.corners().map(|c| {
                let c = c.as_vec3();
                f.origin + f.c * c.x + f.b * c.y + f.a * c.z
            })
        })
        .collect()
}

/// Which pose `--gripper-at` names in `table`: a pose index, or `best` (the `ok` pose with
/// the largest `measure`, the first of equals).
pub fn pose_named(table: &MapTable, which: &str, measure: &str) -> Result<usize> {
    if which == "best" {
        let values = table.column(measure)?;
        return best_ok(0..table.len(), |i| table.status[i], |i| values[i])
            .ok_or_else(|| Error::invalid("gripper-at", "the map has no ok pose"));
    }
    let i: usize = which.parse().map_err(|_| {
        Error::invalid(
            "gripper-at",
            format!("expected a pose index or best, got '{which}'"),
        )
    })?;
    if i >= table.len() {
        return Err(Error::invalid(
            "gripper-at",
            format!("pose {i} is past the map's {} poses", table.len()),
        ));
    }
    Ok(i)
}

/// The `ok` pose of `poses` with the largest value, the first of equals.
pub(crate) fn best_ok(
    poses: impl IntoIterator<Item = usize>,
    status: impl Fn(usize) -> Status,
    value: impl Fn(usize) -> f32,
) -> Option<usize> {
    poses
        .into_iter()
        .filter(|&i| status(i) == Status::Ok)
        .fold(None, |best: Option<usize>, i| match best {
            Some(b) if value(b) >= value(i) => Some(b),
            _ => Some(i),
        })
}

pub use crate::map::measure_reader;

/// The object of a map folder read back: the cloud file `map.json` names (in its units)
/// unless `cloud` is given.
/// `json` is `map.json`'s content, read from `json_path`.
pub fn map_cloud(
    json: &serde_json::Value,
    json_path: &Path,
    cloud: Option<&Path>,
) -> Result<cloud::Cloud> {
    let cloud_path = match cloud {
        Some(p) => p.to_path_buf(),
        None => json["cloud"]
            .as_str()
            .map(Into::into)
            .ok_or_else(|| Error::parse(json_path, "key cloud", "missing"))?,
    };
    let units = if json["units"] == "mm" {
        Units::Mm
    } else {
        Units::M
    };
    cloud::load(
        &cloud_path,
        &LoadOptions {
            units,
            ..Default::default()
        },
    )
}

/// Neighbours whose distance sets a point's disc: the 4th nearest, so that a disc reaches
/// past its neighbours on a grid (the diagonal gap is 0.71 of the spacing).
pub const SPLAT_NEIGHBOUR: usize = 4;

/// Each point's disc radius in metres: 0.75 × its distance to its [`SPLAT_NEIGHBOUR`]-th
/// nearest neighbour, so discs follow the local point spacing (a scan's sparse grazing rows
/// get larger discs) and the sphere behind never shows between them.
pub fn splat_radii(points: &[Vec3]) -> Vec<f32> {
    crate::cloud::neighbour_distances(points, SPLAT_NEIGHBOUR)
        .into_iter()
        .map(|d| 0.75 * d)
        .collect()
}

impl MapScene {
    /// The scene of a map in memory, for `measure` on shell `shell`.
    pub fn from_map(
        map: &GraspMap,
        points: &[Vec3],
        normals: &[Vec3],
        measure: &str,
        how: Aggregate,
        shell: i32,
    ) -> Result<Self> {
        let get = map.measure(measure)?;
        let com = Vec3::from(map.info.com);
        let samples: Vec<PoseSample> = map
            .poses
            .poses
            .iter()
            .zip(&map.poses.index)
            .zip(&map.results)
            .map(|((pose, g), r)| PoseSample {
                direction: (pose.origin - com).normalize_or(Vec3::Z),
                shell: g.shell,
                dir: g.dir,
                roll: g.roll,
                value: (r.status == Status::Ok).then(|| get(r)),
            })
            .collect();
        let radii: Vec<f32> = map
            .poses
            .poses
            .iter()
            .zip(&map.poses.index)
            .filter(|(_, g)| g.shell == shell || g.shell < 0)
            .map(|(p, _)| p.origin.distance(com))
            .collect();
        let mut scene = Self::new(
            &samples,
            shell,
            how,
            com,
            radii,
            points,
            normals,
            map.info.sampling.rolls.unwrap_or(1),
        )?;
        let r = &map.results;
        if let Some(i) = best_ok(0..r.len(), |i| r[i].status, |i| get(&r[i])) {
            scene.best_hand = hand_at(&map.info.gripper, &map.poses.poses[i]);
        }
        Ok(scene)
    }

    /// The scene of a map folder (`map.csv`, `map.json`); the object is read from the cloud
    /// file `map.json` names unless `cloud` is given.
    pub fn from_dir(
        dir: &Path,
        cloud: Option<&Path>,
        measure: &str,
        how: Aggregate,
        shell: i32,
    ) -> Result<Self> {
        if !crate::map::OUTCOME_COLUMNS.contains(&measure) {
            measure_reader(measure)?;
        }
        let table = MapTable::read(dir)?;
        let com = table.com()?;
        let values = table.column(measure)?;
        let mut radii = Vec::new();
        let mut samples = Vec::with_capacity(table.len());
        for (i, &v) in values.iter().enumerate() {
            let [s, d, r] = table.index[i];
            let origin = table.poses[i].origin;
            if s == shell || s < 0 {
                radii.push(origin.distance(com));
            }
            let value = (table.status[i] == Status::Ok).then_some(v);
            samples.push(PoseSample {
                direction: (origin - com).normalize_or(Vec3::Z),
                shell: s,
                dir: d,
                roll: r,
                value,
            });
        }
        let rolls = table.json["sampling"]["rolls"].as_u64().unwrap_or(1) as usize;
        let c = map_cloud(&table.json, &table.path.with_file_name("map.json"), cloud)?;
        let mut scene = Self::new(
            &samples, shell, how, com, radii, &c.points, &c.normals, rolls,
        )?;
        let gripper: Option<crate::Gripper> =
            serde_json::from_value(table.json["gripper"].clone()).ok();
        if let (Some(gripper), Ok(i)) = (gripper, pose_named(&table, "best", measure)) {
            scene.best_hand = hand_at(&gripper, &table.poses[i]);
        }
        Ok(scene)
    }

    #[allow(
        clippy::too_many_arguments,
        reason = "a scene is made of its samples, grid, centre, radii, points, normals and rolls"
    )]
    fn new(
        samples: &[PoseSample],
        shell: i32,
        how: Aggregate,
        com: Vec3,
        radii: Vec<f32>,
        points: &[Vec3],
        normals: &[Vec3],
        rolls: usize,
    ) -> Result<Self> {
        let values = aggregate(samples, shell, how);
        if values.is_empty() || radii.is_empty() {
            return Err(Error::invalid(
                "shell",
                format!("the map has no poses on shell {shell}"),
            ));
        }
        let radius = radii.iter().sum::<f32>() / radii.len() as f32;
        Ok(MapScene {
            values,
            com,
            radius,
            points: points.to_vec(),
            normals: normals.to_vec(),
            radii: splat_radii(points),
            rolls,
            hand: Vec::new(),
            best_hand: Vec::new(),
        })
    }
}
