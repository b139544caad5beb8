//! Wrist poses (SPEC §3): directions on the sphere, shells, rolls, and pose lists from CSV.

use std::f32::consts::PI;

use glam::{Mat3, Quat, Vec3};

use crate::error::{Error, Result};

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

/// The wrist positions a robot can reach: a cone about `axis` from the centre of mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReachCone {
    /// The cone's axis (unit), from the centre of mass towards the robot.
    pub axis: Vec3,
    /// Half the opening angle, in radians.
    pub half_angle: f32,
}

impl ReachCone {
    /// Parses `X,Y,Z,DEG`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let v: Vec<f32> = s
            .split(',')
            .map(|t| t.trim().parse::<f32>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| format!("'{s}' is not X,Y,Z,DEG"))?;
        match v.as_slice() {
            [x, y, z, deg]
                if v.iter().all(|c| c.is_finite())
                    && Vec3::new(*x, *y, *z).length() > 1e-6
                    && *deg > 0.0
                    && *deg <= 180.0 =>
            {
                Ok(ReachCone {
                    axis: Vec3::new(*x, *y, *z).normalize(),
                    half_angle: deg.to_radians(),
                })
            }
            _ => Err(format!(
                "'{s}' needs a non-zero axis X,Y,Z and an angle in (0, 180] degrees"
            )),
        }
    }

    /// Whether a wrist at `origin` about `com` lies inside the cone.
    pub fn contains(&self, com: Vec3, origin: Vec3) -> bool {
        let d = origin - com;
        d.length() < 1e-9 || d.normalize().dot(self.axis).clamp(-1.0, 1.0).acos() <= self.half_angle
    }
}

/// How directions are laid on the unit sphere.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Directions {
    /// The Fibonacci sphere with this many points.
    Fibonacci(usize),
    /// Rows of equal latitude (north first, at cell centres) × longitudes `2π j / nlon`.
    LatLong {
        /// Latitude rows.
        nlat: usize,
        /// Longitudes per row.
        nlon: usize,
    },
}

impl Directions {
    /// The number of directions.
    pub fn count(&self) -> usize {
        match *self {
            Directions::Fibonacci(k) => k,
            Directions::LatLong { nlat, nlon } => nlat * nlon,
        }
    }

    /// Direction `k` (unit).
    pub fn direction(&self, k: usize) -> Vec3 {
        match *self {
            Directions::Fibonacci(n) => {
                let z = 1.0 - (2 * k + 1) as f64 / n as f64;
                let r = (1.0 - z * z).max(0.0).sqrt();
                let phi = k as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
                Vec3::new((r * phi.cos()) as f32, (r * phi.sin()) as f32, z as f32)
            }
            Directions::LatLong { nlat, nlon } => {
                let (i, j) = (k / nlon, k % nlon);
                let lat = PI / 2.0 - (i as f32 + 0.5) * PI / nlat as f32;
                let lon = 2.0 * PI * j as f32 / nlon as f32;
                Vec3::new(lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin())
            }
        }
    }

    /// Parses `fibonacci:K` or `latlong:NLAT,NLON`.
    pub fn parse(s: &str) -> Result<Self> {
        let bad = || {
            Error::invalid(
                "grid",
                format!("'{s}' is neither fibonacci:K nor latlong:NLAT,NLON"),
            )
        };
        let (kind, args) = s.split_once(':').ok_or_else(bad)?;
        let nums: Vec<usize> = args
            .split(',')
            .map(|t| t.trim().parse().map_err(|_| bad()))
            .collect::<Result<_>>()?;
        let d = match (kind, nums.as_slice()) {
            ("fibonacci", [k]) => Directions::Fibonacci(*k),
            ("latlong", [a, b]) => Directions::LatLong { nlat: *a, nlon: *b },
            _ => return Err(bad()),
        };
        if d.count() == 0 {
            return Err(Error::invalid("grid", "needs at least one direction"));
        }
        Ok(d)
    }

    /// A short description for `map.json`.
    pub fn describe(&self) -> String {
        match *self {
            Directions::Fibonacci(k) => format!("fibonacci:{k}"),
            Directions::LatLong { nlat, nlon } => format!("latlong:{nlat},{nlon}"),
        }
    }
}

/// The sampling of a map: directions, shells and rolls.
#[derive(Clone, Debug, PartialEq)]
pub struct Sampling {
    /// Directions on the sphere.
    pub directions: Directions,
    /// Shell radii about `c_m` (metres).
    pub radii: Vec<f32>,
    /// Rolls per direction, `ψ_m = m π / M`.
    pub rolls: usize,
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

impl Sampling {
    /// Checks counts and radii.
    pub fn validate(&self) -> Result<()> {
        if self.directions.count() == 0 {
            return Err(Error::invalid("directions", "needs at least one direction"));
        }
        if self.rolls == 0 {
            return Err(Error::invalid("rolls", "needs at least one roll"));
        }
        if self.radii.is_empty() || self.radii.iter().any(|r| !(r.is_finite() && *r > 0.0)) {
            return Err(Error::invalid(
                "radius",
                "every radius must be a finite length > 0",
            ));
        }
        Ok(())
    }

    /// The number of poses.
    pub fn count(&self) -> usize {
        self.radii.len() * self.directions.count() * self.rolls
    }

    /// Every pose, index `i = (s K + k) M + m`, about `com` with reference axis `peduncle`.
    pub fn poses(&self, com: Vec3, peduncle: Vec3) -> PoseSet {
        let (k_count, m_count) = (self.directions.count(), self.rolls);
        let mut set = PoseSet {
            poses: Vec::with_capacity(self.count()),
            ..Default::default()
        };
        for (s, &radius) in self.radii.iter().enumerate() {
            for k in 0..k_count {
                let d = self.directions.direction(k);
                let a = -d;
                let (e1, e2) = roll_basis(a, peduncle);
                for m in 0..m_count {
                    let psi = m as f32 * PI / m_count as f32;
                    let c = psi.cos() * e1 + psi.sin() * e2;
                    set.poses.push(Pose::from_axes(com + radius * d, c, a));
                    set.index.push(GridIndex {
                        shell: s as i32,
                        dir: k as i32,
                        roll: m as i32,
                    });
                }
            }
        }
        set
    }
}
