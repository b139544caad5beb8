//! The reach cone: the wrist positions a robot can reach, about an axis from the centre of
//! mass; poses outside it are `unreachable`.

use glam::Vec3;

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
