//! The map as a smooth field on the unit sphere: per-direction values aggregated over rolls
//! (SPEC §8), interpolated between samples and tabulated on a latitude–longitude grid that
//! both renderers sample the same way.

use std::f32::consts::PI;
use std::num::NonZero;

use glam::Vec3;
use kiddo::{ImmutableKdTree, SquaredEuclidean};

/// How the rolls of one direction become one value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Aggregate {
    /// The best roll (the default).
    Max,
    /// The mean over all rolls, non-`ok` rolls counting as 0.
    Mean,
    /// One roll.
    Roll(i32),
}

impl Aggregate {
    /// Parses `max`, `mean` or `roll:M`.
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "max" => Ok(Aggregate::Max),
            "mean" => Ok(Aggregate::Mean),
            _ => s
                .strip_prefix("roll:")
                .and_then(|m| m.parse().ok())
                .map(Aggregate::Roll)
                .ok_or_else(|| format!("'{s}' is not max, mean or roll:M")),
        }
    }

    /// Words for captions.
    pub fn describe(&self, rolls: usize) -> String {
        match self {
            Aggregate::Max | Aggregate::Mean if rolls <= 1 => "per direction".into(),
            Aggregate::Max => format!("max over {rolls} rolls"),
            Aggregate::Mean => format!("mean over {rolls} rolls"),
            Aggregate::Roll(m) => format!("roll {m}"),
        }
    }
}

/// One pose's contribution: where it looks from, its grid place, and its value (`None`
/// when the pose is not `ok`).
#[derive(Clone, Copy, Debug)]
pub struct PoseSample {
    /// Unit direction from the centre of mass to the wrist.
    pub direction: Vec3,
    /// Grid shell, −1 for file poses.
    pub shell: i32,
    /// Grid direction, −1 for file poses.
    pub dir: i32,
    /// Grid roll, −1 for file poses.
    pub roll: i32,
    /// The measure, when the pose is `ok`.
    pub value: Option<f32>,
}

/// A direction with its aggregated value; `None` where no pose is `ok` (drawn grey).
#[derive(Clone, Copy, Debug)]
pub struct DirectionValue {
    /// Unit direction.
    pub direction: Vec3,
    /// The aggregated value.
    pub value: Option<f32>,
}

/// One direction of a shell and its poses: the direction, its grid index (−1 for file
/// poses) and the indices of its poses in the samples.
#[derive(Clone, Debug)]
pub struct DirectionGroup {
    /// Unit direction (its first pose's).
    pub direction: Vec3,
    /// Grid direction, −1 for file poses.
    pub dir: i32,
    /// The poses' indices in the samples, in sample order.
    pub poses: Vec<usize>,
}

/// The poses of shell `shell` grouped per direction, in grid-direction order (file poses,
/// dir −1, first, grouped by their direction to 1e-4, so that several rolls at one wrist
/// position make one direction).
pub fn groups(poses: &[PoseSample], shell: i32) -> Vec<DirectionGroup> {
    let mut groups: std::collections::BTreeMap<(i32, [i32; 3]), DirectionGroup> =
        Default::default();
    for (i, p) in poses.iter().enumerate() {
        let key = if p.dir < 0 {
            (-1, (p.direction * 1e4).round().as_ivec3().to_array())
        } else if p.shell == shell {
            (p.dir, [0; 3])
        } else {
            continue;
        };
        groups
            .entry(key)
            .or_insert(DirectionGroup {
                direction: p.direction,
                dir: key.0,
                poses: Vec::new(),
            })
            .poses
            .push(i);
    }
    groups.into_values().collect()
}

/// The value of one direction from its poses' `(roll, value)`: the best roll, the mean
/// (non-`ok` rolls counting 0) or one roll (`roll:M` is the best for file poses, which
/// have no roll index); `None` when no pose is `ok` (or roll M is not).
pub fn aggregate_rolls(rolls: &[(i32, Option<f32>)], dir: i32, how: Aggregate) -> Option<f32> {
    let any_ok = rolls.iter().any(|(_, v)| v.is_some());
    let best = || any_ok.then(|| rolls.iter().filter_map(|(_, v)| *v).fold(0.0, f32::max));
    match how {
        Aggregate::Max => best(),
        Aggregate::Mean => any_ok
            .then(|| rolls.iter().map(|(_, v)| v.unwrap_or(0.0)).sum::<f32>() / rolls.len() as f32),
        Aggregate::Roll(_) if dir < 0 => best(),
        Aggregate::Roll(m) => rolls.iter().find(|(r, _)| *r == m).and_then(|(_, v)| *v),
    }
}

/// Aggregates the poses of shell `shell` per direction ([`groups`], [`aggregate_rolls`]).
pub fn aggregate(poses: &[PoseSample], shell: i32, how: Aggregate) -> Vec<DirectionValue> {
    groups(poses, shell)
        .into_iter()
        .map(|g| {
            let rolls: Vec<(i32, Option<f32>)> = g
                .poses
                .iter()
                .map(|&i| (poses[i].roll, poses[i].value))
                .collect();
            DirectionValue {
                direction: g.direction,
                value: aggregate_rolls(&rolls, g.dir, how),
            }
        })
        .collect()
}

/// Width of the tabulated field (longitudes).
pub const FIELD_WIDTH: usize = 720;
/// Height of the tabulated field (latitudes).
pub const FIELD_HEIGHT: usize = 360;
/// Neighbours blended per field cell.
const NEIGHBOURS: usize = 8;

/// The field on a latitude–longitude grid: per cell `(value × valid, valid)`, where `valid`
/// is the share of the blend that came from directions with an `ok` pose.
#[derive(Clone, Debug)]
pub struct Field {
    /// `FIELD_WIDTH × FIELD_HEIGHT` cells, row 0 at the north pole, column 0 at longitude −π.
    pub cells: Vec<[f32; 2]>,
}

/// The direction of longitude `lon` and latitude `lat`.
pub fn direction(lon: f32, lat: f32) -> Vec3 {
    Vec3::new(lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin())
}

impl Field {
    /// A field of one empty cell: what the GPU is handed for a view without a sphere.
    pub fn empty() -> Self {
        Field {
            cells: vec![[0.0; 2]],
        }
    }

    /// A Gaussian blend of the nearest directions at every grid cell, its width the mean
    /// spacing of the directions.
    pub fn new(values: &[DirectionValue]) -> Self {
        let spacing2 = 4.0 * PI / values.len().max(1) as f32;
        let coords: Vec<[f32; 3]> = values.iter().map(|v| v.direction.to_array()).collect();
        let tree: ImmutableKdTree<f32, 3> =
            ImmutableKdTree::new_from_slice(&coords).expect("finite directions");
        let k = NonZero::new(NEIGHBOURS.min(values.len()).max(1)).expect("k ≥ 1");
        let mut cells = Vec::with_capacity(FIELD_WIDTH * FIELD_HEIGHT);
        for j in 0..FIELD_HEIGHT {
            let lat = PI / 2.0 - (j as f32 + 0.5) * PI / FIELD_HEIGHT as f32;
            for i in 0..FIELD_WIDTH {
                let lon = -PI + (i as f32 + 0.5) * 2.0 * PI / FIELD_WIDTH as f32;
                let d = direction(lon, lat);
                let near = tree
                    .query(&d.to_array())
                    .nearest_n::<SquaredEuclidean<f32>>(k)
                    .execute();
                let (mut sum_w, mut sum_valid, mut sum_v) = (0.0f32, 0.0f32, 0.0f32);
                for n in &near {
                    let w = (-n.distance / spacing2).exp() + 1e-12;
                    sum_w += w;
                    if let Some(v) = values[n.item as usize].value {
                        sum_valid += w;
                        sum_v += w * v;
                    }
                }
                let valid = sum_valid / sum_w;
                let value = if sum_valid > 0.0 {
                    sum_v / sum_valid
                } else {
                    0.0
                };
                cells.push([value * valid, valid]);
            }
        }
        Field { cells }
    }

    /// The field at a unit direction, bilinear between cells (longitude wraps): `Some(value)`,
    /// or `None` where it is grey. WGSL twin: `field_at` in `shaders/render.wgsl`.
    pub fn field_at(&self, u: Vec3) -> Option<f32> {
        let lon = u.y.atan2(u.x);
        let lat = u.z.clamp(-1.0, 1.0).asin();
        let fx = (lon + PI) / (2.0 * PI) * FIELD_WIDTH as f32 - 0.5;
        let fy = (PI / 2.0 - lat) / PI * FIELD_HEIGHT as f32 - 0.5;
        let (x0, y0) = (fx.floor(), fy.floor());
        let (tx, ty) = (fx - x0, fy - y0);
        let w = FIELD_WIDTH as i32;
        let h = FIELD_HEIGHT as i32;
        let cell = |x: i32, y: i32| self.cells[(y.clamp(0, h - 1) * w + x.rem_euclid(w)) as usize];
        let (xi, yi) = (x0 as i32, y0 as i32);
        let mix =
            |a: [f32; 2], b: [f32; 2], t: f32| [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t];
        let top = mix(cell(xi, yi), cell(xi + 1, yi), tx);
        let bottom = mix(cell(xi, yi + 1), cell(xi + 1, yi + 1), tx);
        let [premultiplied, valid] = mix(top, bottom, ty);
        (valid >= 0.5).then(|| (premultiplied / valid).clamp(0.0, 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(direction: Vec3, dir: i32, roll: i32, value: Option<f32>) -> PoseSample {
        PoseSample {
            direction,
            shell: if dir < 0 { -1 } else { 0 },
            dir,
            roll,
            value,
        }
    }

    #[test]
    fn rolls_aggregate_by_grid_direction_and_file_poses_by_position() {
        let grid = [
            sample(Vec3::X, 0, 0, Some(0.2)),
            sample(Vec3::X, 0, 1, None),
            sample(Vec3::Y, 1, 0, None),
            sample(Vec3::Y, 1, 1, None),
        ];
        let max = aggregate(&grid, 0, Aggregate::Max);
        assert_eq!((max[0].value, max[1].value), (Some(0.2), None));
        assert_eq!(aggregate(&grid, 0, Aggregate::Mean)[0].value, Some(0.1));
        assert_eq!(aggregate(&grid, 0, Aggregate::Roll(1))[0].value, None);
        let file = [
            sample(Vec3::Z, -1, -1, Some(0.3)),
            sample(Vec3::Z, -1, -1, Some(0.7)),
            sample(-Vec3::Z, -1, -1, Some(0.5)),
        ];
        let v = aggregate(&file, 0, Aggregate::Max);
        assert_eq!(v.len(), 2);
        assert!(v
            .iter()
            .any(|d| d.direction == Vec3::Z && d.value == Some(0.7)));
    }
}
