//! Wrist poses (SPEC §3): a pose and its frame, pose sets with their grid index, the roll
//! basis; the map's sampling (directions, shells, rolls: [`Sampling`]) and the reach cone
//! ([`ReachCone`]).

mod reach;
mod sampling;

use glam::{Mat3, Quat, Vec3};

pub use reach::ReachCone;
pub use sampling::{Directions, Sampling};

/// A wrist pose: the gripper frame's origin and its orientation (gripper → object).
///
/// The quaternion is the pose's one true orientation: the frame used for scoring is
/// derived from it, so a pose written to CSV and read back scores bit for bit the same.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Origin `o`, the centre of the palm's front face.
    pub origin: Vec3,
    /// Orientation, unit, `w ≥ 0`.
    pub rotation: Quat,
}

/// The gripper axes of a pose in object coordinates (SPEC §2).
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// Origin `o`.
    pub origin: Vec3,
    /// Closing direction `c` (gripper x).
    pub c: Vec3,
    /// `b = a × c` (gripper y).
    pub b: Vec3,
    /// Approach direction `a` (gripper z).
    pub a: Vec3,
}

impl Pose {
    /// The pose whose frame has closing axis `c` and approach axis `a` (orthonormal).
    pub fn from_axes(origin: Vec3, c: Vec3, a: Vec3) -> Self {
        let rotation = Quat::from_mat3(&Mat3::from_cols(c, a.cross(c), a)).normalize();
        Pose {
            origin,
            rotation: if rotation.w < 0.0 {
                -rotation
            } else {
                rotation
            },
        }
    }

    /// The frame `o, c, b, a`.
    pub fn frame(&self) -> Frame {
        let m = Mat3::from_quat(self.rotation);
        Frame {
            origin: self.origin,
            c: m.x_axis,
            b: m.y_axis,
            a: m.z_axis,
        }
    }
}

/// Where a pose sits in a map's grid; all −1 for poses read from a file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GridIndex {
    /// Shell `s`.
    pub shell: i32,
    /// Direction `k`.
    pub dir: i32,
    /// Roll `m`.
    pub roll: i32,
}

impl GridIndex {
    /// The index of a pose that is not on a grid (`score`): −1 throughout.
    pub const NONE: GridIndex = GridIndex {
        shell: -1,
        dir: -1,
        roll: -1,
    };
}

/// The pose of `px,py,pz,qx,qy,qz,qw` (finite): a quaternion within 1e-5 of unit length is
/// kept as it is, so that a written pose reads back bit for bit; one within 10 % is
/// normalised (the flag says so); another is an error. The sign is chosen so that `qw ≥ 0`.
pub fn pose_from_values(v: [f32; 7]) -> std::result::Result<(Pose, bool), String> {
    let mut q = Quat::from_xyzw(v[3], v[4], v[5], v[6]);
    let norm = q.length();
    if norm == 0.0 {
        return Err("zero quaternion".into());
    }
    if (norm - 1.0).abs() > 0.1 {
        return Err(format!("quaternion norm {norm} is not 1 (within 10 %)"));
    }
    let normalised = (norm - 1.0).abs() > 1e-5;
    if normalised {
        q = q.normalize();
    }
    if q.w < 0.0 {
        q = -q;
    }
    Ok((
        Pose {
            origin: Vec3::new(v[0], v[1], v[2]),
            rotation: q,
        },
        normalised,
    ))
}

/// Parses `X,Y,Z`: three finite numbers.
pub fn parse_vec3(s: &str) -> std::result::Result<Vec3, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<f32>()
                .map_err(|_| format!("'{t}' is not a number"))
        })
        .collect::<std::result::Result<_, _>>()?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(Vec3::new(*x, *y, *z)),
        _ => Err(format!("expected three finite numbers X,Y,Z, got '{s}'")),
    }
}

/// Poses with their grid indices and any extra CSV columns they carry.
#[derive(Clone, Debug, Default)]
pub struct PoseSet {
    /// The poses, in order.
    pub poses: Vec<Pose>,
    /// Each pose's grid index.
    pub index: Vec<GridIndex>,
    /// Names of extra input columns, carried through to `map.csv`.
    pub extra_header: Vec<String>,
    /// Per pose, the extra columns' values.
    pub extra: Vec<Vec<String>>,
}

/// The roll basis `e1, e2` for approach `a` (SPEC §3).
pub fn roll_basis(a: Vec3, peduncle: Vec3) -> (Vec3, Vec3) {
    let mut r = peduncle;
    if a.dot(peduncle).abs() > 0.999 {
        r = if a.dot(Vec3::X).abs() > 0.999 {
            Vec3::Y
        } else {
            Vec3::X
        };
    }
    let e1 = a.cross(r).normalize();
    (e1, a.cross(e1))
}
