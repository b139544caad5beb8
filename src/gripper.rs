//! The two-finger parallel-jaw gripper (SPEC §2): parameters, presets, TOML.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Jaw dimensions in metres; the names are SPEC §2's and the TOML keys.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gripper {
    /// Distance between the inner finger faces when open.
    pub opening: f32,
    /// Finger pad size along the gripper's y axis (`W_f`).
    pub finger_width: f32,
    /// Finger size along x (`T_f`).
    pub finger_thickness: f32,
    /// Finger size along z, the approach (`L_f`).
    pub finger_length: f32,
    /// Palm size along z (`D_p`).
    pub palm_depth: f32,
    /// Palm size along y (`W_p`).
    pub palm_width: f32,
    /// Closing force of each finger in newtons (SPEC §13, for the physics trials); absent
    /// means [`DEFAULT_FORCE`]. The map's measures do not depend on it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<f32>,
}

/// The closing force, newtons, of a gripper whose TOML has no `force` key (SPEC §13).
pub const DEFAULT_FORCE: f32 = 20.0;

/// The built-in grippers: name and parameters.
pub const PRESETS: &[(&str, Gripper)] = &[(
    "jaw-100",
    Gripper {
        opening: 0.100,
        finger_width: 0.020,
        finger_thickness: 0.010,
        finger_length: 0.060,
        palm_depth: 0.030,
        palm_width: 0.040,
        force: None,
    },
)];

impl Default for Gripper {
    fn default() -> Self {
        PRESETS[0].1
    }
}

impl Gripper {
    /// A preset by name, or a TOML file when `spec` names an existing `.toml` file.
    pub fn resolve(spec: &str) -> Result<Self> {
        if let Some((_, g)) = PRESETS.iter().find(|(name, _)| *name == spec) {
            return Ok(*g);
        }
        let path = Path::new(spec);
        if path.extension().is_some_and(|e| e == "toml") || path.exists() {
            return Self::from_toml_file(path);
        }
        let names: Vec<&str> = PRESETS.iter().map(|(n, _)| *n).collect();
        Err(Error::invalid(
            "gripper",
            format!(
                "unknown preset '{spec}' (presets: {}; or a .toml file)",
                names.join(", ")
            ),
        ))
    }

    /// Reads and validates a gripper TOML file with SPEC §2's keys.
    pub fn from_toml_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_toml_str(path, &text)
    }

    /// Parses and validates gripper TOML `text` (`path` names it in messages).
    pub fn from_toml_str(path: &Path, text: &str) -> Result<Self> {
        let g: Gripper = toml::from_str(text).map_err(|e| {
            let at = e
                .span()
                .map(|s| format!("line {}", text[..s.start].matches('\n').count() + 1))
                .unwrap_or_else(|| "toml".into());
            Error::parse(path, at, e.message().to_string())
        })?;
        g.validate()
            .map_err(|(key, message)| Error::parse(path, format!("key {key}"), message))?;
        Ok(g)
    }

    /// The parameters as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a gripper serialises")
    }

    /// Checks that every parameter is finite and > 0; the error names the key.
    pub fn validate(&self) -> std::result::Result<(), (&'static str, String)> {
        for (key, v) in self.fields() {
            if !(v.is_finite() && v > 0.0) {
                return Err((key, format!("must be a finite length > 0, got {v}")));
            }
        }
        match self.force {
            Some(f) if !(f.is_finite() && f > 0.0) => Err((
                "force",
                format!("must be a finite force > 0 (newtons), got {f}"),
            )),
            _ => Ok(()),
        }
    }

    /// The closing force in newtons: the TOML's `force`, else [`DEFAULT_FORCE`].
    pub fn force(&self) -> f32 {
        self.force.unwrap_or(DEFAULT_FORCE)
    }

    /// The parameters with their names.
    pub fn fields(&self) -> [(&'static str, f32); 6] {
        [
            ("opening", self.opening),
            ("finger_width", self.finger_width),
            ("finger_thickness", self.finger_thickness),
            ("finger_length", self.finger_length),
            ("palm_depth", self.palm_depth),
            ("palm_width", self.palm_width),
        ]
    }
}
