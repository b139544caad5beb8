//! A support plane as an exact obstacle (SPEC §15): a table top that no palm or finger box
//! may reach below.

use glam::Vec3;

use crate::error::{Error, Result};

/// The plane `normal · p + offset = 0` with `normal` a unit vector pointing away from the
/// support (into the free side): points with `normal · p + offset < 0` are below its top
/// surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal, towards the free side.
    pub normal: Vec3,
    /// Offset: `−normal · p` for any point `p` of the top surface.
    pub offset: f32,
}

impl Plane {
    /// The plane `a x + b y + c z + d = 0` from `A,B,C,D`, scaled so that `(a, b, c)` is a
    /// unit vector (it points to the free side).
    pub fn parse(text: &str) -> Result<Self> {
        let bad = |m: &str| Error::invalid("plane", format!("'{text}': {m}"));
        let v: Vec<f32> = text
            .split(',')
            .map(|t| t.trim().parse::<f32>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad("expected A,B,C,D, four numbers"))?;
        let [a, b, c, d] = v[..] else {
            return Err(bad("expected A,B,C,D, four numbers"));
        };
        Plane::new(Vec3::new(a, b, c), d).map_err(|e| bad(&e))
    }

    /// The plane `n · p + d = 0`, scaled so that the normal is a unit vector.
    pub fn new(n: Vec3, d: f32) -> std::result::Result<Self, String> {
        let len = n.length();
        if !(len.is_finite() && len > 1e-9 && d.is_finite()) {
            return Err("the normal (A,B,C) must be finite and not zero, D finite".into());
        }
        Ok(Plane {
            normal: n / len,
            offset: d / len,
        })
    }

    /// The point of the plane's top surface nearest to `p` (its shadow along the normal).
    pub fn project(&self, p: Vec3) -> Vec3 {
        p - (self.normal.dot(p) + self.offset) * self.normal
    }

    /// `[a, b, c, d]`, the normal a unit vector.
    pub fn to_array(&self) -> [f32; 4] {
        [self.normal.x, self.normal.y, self.normal.z, self.offset]
    }
}
