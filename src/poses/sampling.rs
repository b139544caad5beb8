//! A map's sampling (SPEC §3): directions on the unit sphere (Fibonacci or latitude–longitude),
//! shells and rolls, and the pose set they make about the centre of mass.

use std::f32::consts::PI;

use glam::Vec3;

use super::{roll_basis, GridIndex, Pose, PoseSet};
use crate::error::{Error, Result};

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
