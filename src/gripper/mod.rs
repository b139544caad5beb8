//! The gripper: SPEC §2's parametric jaw or SPEC §14's palm and finger boxes with a pad;
//! presets, TOML, and the boxes prepared for the scorer's collision test ([`Solid`]).

pub mod import;

use std::path::Path;
use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use glam::{DMat3, DVec3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// SPEC §2's jaw: dimensions in metres, the names are the TOML keys.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Jaw {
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
}

/// The jaw of the `jaw-100` preset.
pub const JAW_100: Jaw = Jaw {
    opening: 0.100,
    finger_width: 0.020,
    finger_thickness: 0.010,
    finger_length: 0.060,
    palm_depth: 0.030,
    palm_width: 0.040,
};

impl Jaw {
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

    /// The pad of the jaw: its fingers' inner faces.
    pub fn pad(&self) -> Pad {
        Pad {
            opening: self.opening,
            width: self.finger_width,
            length: self.finger_length,
            z0: 0.0,
        }
    }

    /// The jaw written as SPEC §14's boxes: one palm box, one finger box, the pad on the
    /// finger's inner face.
    pub fn boxes(&self) -> Boxes {
        // Sums in f64 of the decimals the f32s stand for, so that 0.1 + 2 × 0.01 is 0.12.
        let d = |v: f32| v.to_string().parse::<f64>().unwrap_or(v as f64);
        let (h, t) = (d(self.opening) / 2.0, d(self.finger_thickness));
        Boxes {
            pad: self.pad(),
            palm: vec![GripperBox {
                center: [0.0, 0.0, (-d(self.palm_depth) / 2.0) as f32],
                size: [(2.0 * (h + t)) as f32, self.palm_width, self.palm_depth],
                rpy: [0.0; 3],
            }],
            finger: vec![GripperBox {
                center: [
                    (h + t / 2.0) as f32,
                    0.0,
                    (d(self.finger_length) / 2.0) as f32,
                ],
                size: [self.finger_thickness, self.finger_width, self.finger_length],
                rpy: [0.0; 3],
            }],
        }
    }
}

/// An oriented box in the gripper frame of the open gripper (SPEC §14).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperBox {
    /// Centre `[x, y, z]`, metres.
    pub center: [f32; 3],
    /// Full edge lengths `[sx, sy, sz]`, metres.
    pub size: [f32; 3],
    /// Orientation `[r, p, y]` in degrees, applied about x, then y, then z.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub rpy: [f32; 3],
}

fn is_zero(v: &[f32; 3]) -> bool {
    v.iter().all(|x| *x == 0.0)
}

impl GripperBox {
    /// The box's rotation: its axes as the columns, in gripper coordinates.
    pub fn rotation(&self) -> DMat3 {
        let [r, p, y] = self.rpy.map(|a| (a as f64).to_radians());
        DMat3::from_rotation_z(y) * DMat3::from_rotation_y(p) * DMat3::from_rotation_x(r)
    }

    /// The centre as f64.
    pub fn center64(&self) -> DVec3 {
        DVec3::from(self.center.map(f64::from))
    }

    /// Half the edge lengths as f64.
    pub fn half64(&self) -> DVec3 {
        DVec3::from(self.size.map(f64::from)) * 0.5
    }

    /// The eight corners, in gripper coordinates.
    pub fn corners(&self) -> [DVec3; 8] {
        let (rot, c, h) = (self.rotation(), self.center64(), self.half64());
        std::array::from_fn(|k| {
            let s = DVec3::new(
                if k & 1 == 0 { -1.0 } else { 1.0 },
                if k & 2 == 0 { -1.0 } else { 1.0 },
                if k & 4 == 0 { -1.0 } else { 1.0 },
            );
            c + rot * (s * h)
        })
    }

    /// The mirror image under `x → −x` (the "−" finger's box).
    pub fn mirrored(&self) -> GripperBox {
        let [r, p, y] = self.rpy;
        GripperBox {
            center: [-self.center[0], self.center[1], self.center[2]],
            size: self.size,
            rpy: [r, -p, -y],
        }
    }
}

/// The pad that defines the closing region (SPEC §14).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pad {
    /// Distance between the pads' inner faces when open.
    pub opening: f32,
    /// Size along y (SDW's `W_f`).
    pub width: f32,
    /// Size along z.
    pub length: f32,
    /// Where the pad starts along z.
    pub z0: f32,
}

/// SPEC §14's gripper: palm boxes, the "+" finger's boxes (the "−" finger is their mirror
/// image) and the pad.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Boxes {
    /// The pad.
    pub pad: Pad,
    /// Palm boxes (they do not move).
    #[serde(default)]
    pub palm: Vec<GripperBox>,
    /// The "+" finger's boxes.
    pub finger: Vec<GripperBox>,
}

/// Boxes a palm, and a finger, may have at most.
pub const MAX_BOXES: usize = 16;

/// What a gripper is made of.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// SPEC §2's parametric jaw.
    Jaw(Jaw),
    /// SPEC §14's boxes.
    Boxes(Boxes),
}

/// A gripper: its shape and closing force. Built only through its constructors, which
/// validate it and prepare the scorer's view of it.
#[derive(Clone, Debug)]
pub struct Gripper {
    shape: Shape,
    force: Option<f32>,
    /// The jaw the scorer uses: the shape's own, or the jaw that a box gripper in exactly
    /// SPEC §2's layout is (so its maps are the jaw's bytes).
    jaw: Option<Jaw>,
    /// The boxes prepared for the collision test, for a gripper that is not a jaw.
    solid: Option<Arc<Solid>>,
}

impl PartialEq for Gripper {
    fn eq(&self, other: &Self) -> bool {
        self.shape == other.shape && self.force == other.force
    }
}

/// The closing force, newtons, of a gripper whose TOML has no `force` key (SPEC §13).
pub const DEFAULT_FORCE: f32 = 20.0;

/// A built-in gripper: its name, a line about it and its TOML (with the sources of its
/// figures as comments).
#[derive(Clone, Copy, Debug)]
pub struct Preset {
    /// The name `--gripper` takes.
    pub name: &'static str,
    /// What it is, in a few words.
    pub about: &'static str,
    /// The stroke, millimetres: how far the pads travel together from open to closed (the
    /// datasheet's; for `jaw-100`, its opening).
    pub stroke_mm: f32,
    /// Its TOML; `None` for `jaw-100`, SPEC §2's parameters.
    pub toml: Option<&'static str>,
}

/// The built-in grippers. Every one but `jaw-100` is a TOML file under `assets/grippers/`
/// whose comments name the sources of its figures.
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "jaw-100",
        stroke_mm: 100.0,
        about: "SPEC §2's default jaw",
        toml: None,
    },
    Preset {
        name: "franka-hand",
        stroke_mm: 80.0,
        about: "Franka Emika (Franka Robotics) Hand",
        toml: Some(include_str!("../../assets/grippers/franka-hand.toml")),
    },
    Preset {
        name: "robotiq-2f-85",
        stroke_mm: 85.0,
        about: "Robotiq 2F-85 adaptive gripper, fingertips parallel",
        toml: Some(include_str!("../../assets/grippers/robotiq-2f-85.toml")),
    },
    Preset {
        name: "robotiq-2f-140",
        stroke_mm: 140.0,
        about: "Robotiq 2F-140 adaptive gripper, fingertips parallel",
        toml: Some(include_str!("../../assets/grippers/robotiq-2f-140.toml")),
    },
    Preset {
        name: "festo-hgpl-25-60",
        stroke_mm: 60.0,
        about: "Festo HGPL-25-60-A parallel gripper (the paper's)",
        toml: Some(include_str!("../../assets/grippers/festo-hgpl-25-60.toml")),
    },
    Preset {
        name: "onrobot-rg2",
        stroke_mm: 110.0,
        about: "OnRobot RG2, fingertips parallel",
        toml: Some(include_str!("../../assets/grippers/onrobot-rg2.toml")),
    },
];

impl Default for Gripper {
    fn default() -> Self {
        Gripper::jaw(JAW_100)
    }
}

/// The key and message of a validation failure.
pub type Invalid = (String, String);

/// The TOML's keys, either form.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    opening: Option<f32>,
    finger_width: Option<f32>,
    finger_thickness: Option<f32>,
    finger_length: Option<f32>,
    palm_depth: Option<f32>,
    palm_width: Option<f32>,
    force: Option<f32>,
    pad: Option<Pad>,
    palm: Option<Vec<GripperBox>>,
    finger: Option<Vec<GripperBox>>,
}

impl Raw {
    fn gripper(self) -> std::result::Result<Gripper, Invalid> {
        let jaw_keys = [
            ("opening", self.opening),
            ("finger_width", self.finger_width),
            ("finger_thickness", self.finger_thickness),
            ("finger_length", self.finger_length),
            ("palm_depth", self.palm_depth),
            ("palm_width", self.palm_width),
        ];
        let boxed = self.pad.is_some() || self.palm.is_some() || self.finger.is_some();
        if boxed {
            if let Some((k, _)) = jaw_keys.iter().find(|(_, v)| v.is_some()) {
                return Err((
                    k.to_string(),
                    "is a key of SPEC §2's jaw; a gripper of [[palm]], [[finger]] and [pad] boxes (SPEC §14) cannot have it".into(),
                ));
            }
            let pad = self.pad.ok_or_else(|| {
                (
                    "pad".to_string(),
                    "missing: a box gripper needs a [pad] with opening, width, length and z0"
                        .to_string(),
                )
            })?;
            let boxes = Boxes {
                pad,
                palm: self.palm.unwrap_or_default(),
                finger: self.finger.unwrap_or_default(),
            };
            return Gripper::from_boxes(boxes, self.force);
        }
        if let Some((k, _)) = jaw_keys.iter().find(|(_, v)| v.is_none()) {
            return Err((
                k.to_string(),
                "missing (a gripper is SPEC §2's six keys, or [pad], [[palm]] and [[finger]] boxes)"
                    .into(),
            ));
        }
        let v = |i: usize| jaw_keys[i].1.unwrap_or_default();
        Gripper::from_jaw(
            Jaw {
                opening: v(0),
                finger_width: v(1),
                finger_thickness: v(2),
                finger_length: v(3),
                palm_depth: v(4),
                palm_width: v(5),
            },
            self.force,
        )
    }
}

/// The TOML's keys as written back.
#[derive(Serialize)]
struct Written<'a> {
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    jaw: Option<&'a Jaw>,
    #[serde(skip_serializing_if = "Option::is_none")]
    force: Option<f32>,
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    boxes: Option<&'a Boxes>,
}

impl Serialize for Gripper {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let (jaw, boxes) = match &self.shape {
            Shape::Jaw(j) => (Some(j), None),
            Shape::Boxes(b) => (None, Some(b)),
        };
        Written {
            jaw,
            force: self.force,
            boxes,
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for Gripper {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        Raw::deserialize(d)?
            .gripper()
            .map_err(|(k, m)| serde::de::Error::custom(format!("key {k}: {m}")))
    }
}

fn positive(key: &str, v: f32, what: &str) -> std::result::Result<(), Invalid> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err((
            key.to_string(),
            format!("must be a finite {what} > 0, got {v}"),
        ))
    }
}

fn finite(key: &str, v: &[f32]) -> std::result::Result<(), Invalid> {
    match v.iter().find(|x| !x.is_finite()) {
        None => Ok(()),
        Some(x) => Err((key.to_string(), format!("must be finite, got {x}"))),
    }
}

impl Gripper {
    /// SPEC §2's jaw `jaw` with the default force.
    pub fn jaw(jaw: Jaw) -> Self {
        Gripper {
            shape: Shape::Jaw(jaw),
            force: None,
            jaw: Some(jaw),
            solid: None,
        }
    }

    /// SPEC §2's jaw, validated: every parameter finite and > 0, `force` too when given.
    pub fn from_jaw(jaw: Jaw, force: Option<f32>) -> std::result::Result<Self, Invalid> {
        for (key, v) in jaw.fields() {
            positive(key, v, "length")?;
        }
        if let Some(f) = force {
            positive("force", f, "force (newtons)")?;
        }
        Ok(Gripper {
            force,
            ..Gripper::jaw(jaw)
        })
    }

    /// SPEC §14's boxes, validated: sizes finite and > 0, centres and angles finite, at
    /// most [`MAX_BOXES`] palm and finger boxes, at least one finger box, a pad with
    /// positive sizes and no finger box reaching into the closing region.
    pub fn from_boxes(boxes: Boxes, force: Option<f32>) -> std::result::Result<Self, Invalid> {
        let p = &boxes.pad;
        positive("pad.opening", p.opening, "length")?;
        positive("pad.width", p.width, "length")?;
        positive("pad.length", p.length, "length")?;
        finite("pad.z0", &[p.z0])?;
        if let Some(f) = force {
            positive("force", f, "force (newtons)")?;
        }
        if boxes.finger.is_empty() {
            return Err((
                "finger".into(),
                "missing: a box gripper needs at least one [[finger]] box".into(),
            ));
        }
        for (group, list) in [("palm", &boxes.palm), ("finger", &boxes.finger)] {
            if list.len() > MAX_BOXES {
                return Err((
                    group.into(),
                    format!("has {} boxes; at most {MAX_BOXES}", list.len()),
                ));
            }
            for (i, b) in list.iter().enumerate() {
                let key = |k: &str| format!("{group}[{i}].{k}");
                finite(&key("center"), &b.center)?;
                finite(&key("rpy"), &b.rpy)?;
                for v in b.size {
                    positive(&key("size"), v, "length")?;
                }
            }
        }
        for (i, b) in boxes.finger.iter().enumerate() {
            if let Some(depth) = reaches_closing(b, p) {
                return Err((
                    format!("finger[{i}]"),
                    format!(
                        "reaches {:.3} mm into the closing region |x| < opening/2 = {} m (a finger box must stay outside the pads' gap)",
                        depth * 1e3,
                        p.opening / 2.0
                    ),
                ));
            }
        }
        let jaw = boxes.jaw_layout();
        let solid = match jaw {
            Some(_) => None,
            None => Some(Arc::new(Solid::new(&boxes))),
        };
        Ok(Gripper {
            shape: Shape::Boxes(boxes),
            force,
            jaw,
            solid,
        })
    }

    /// A preset by name, a TOML file when `spec` names an existing file or ends in `.toml`,
    /// or the gripper's keys as JSON when `spec` starts with `{` (Python's dicts).
    pub fn resolve(spec: &str) -> Result<Self> {
        if let Some(p) = PRESETS.iter().find(|p| p.name == spec) {
            return Ok(p.gripper());
        }
        if spec.trim_start().starts_with('{') {
            return serde_json::from_str(spec)
                .map_err(|e| Error::invalid("gripper", e.to_string()));
        }
        let path = Path::new(spec);
        if path.extension().is_some_and(|e| e == "toml") || path.exists() {
            return Self::from_toml_file(path);
        }
        let names: Vec<&str> = PRESETS.iter().map(|p| p.name).collect();
        Err(Error::invalid(
            "gripper",
            format!(
                "unknown preset '{spec}' (presets: {}; or a .toml file)",
                names.join(", ")
            ),
        ))
    }

    /// Reads and validates a gripper TOML file.
    pub fn from_toml_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_toml_str(path, &text)
    }

    /// Parses and validates gripper TOML `text` (`path` names it in messages).
    pub fn from_toml_str(path: &Path, text: &str) -> Result<Self> {
        let raw: Raw = toml::from_str(text).map_err(|e| {
            let at = e
                .span()
                .map(|s| format!("line {}", text[..s.start].matches('\n').count() + 1))
                .unwrap_or_else(|| "toml".into());
            Error::parse(path, at, e.message().to_string())
        })?;
        raw.gripper()
            .map_err(|(key, message)| Error::parse(path, format!("key {key}"), message))
    }

    /// The gripper as TOML, in the form it was given.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a gripper serialises")
    }

    /// The gripper as SPEC §14's boxes (a jaw converted), as TOML.
    pub fn to_boxes_toml(&self) -> String {
        let boxes = Gripper {
            shape: Shape::Boxes(self.boxes()),
            force: self.force,
            jaw: None,
            solid: None,
        };
        toml::to_string(&boxes).expect("a gripper serialises")
    }

    /// What the gripper is made of, as it was given.
    pub fn shape(&self) -> &Shape {
        &self.shape
    }

    /// The gripper as boxes: its own, or the jaw's ([`Jaw::boxes`]).
    pub fn boxes(&self) -> Boxes {
        match &self.shape {
            Shape::Jaw(j) => j.boxes(),
            Shape::Boxes(b) => b.clone(),
        }
    }

    /// The jaw the scorer uses: SPEC §2's, or the jaw a box gripper in exactly its layout
    /// is; `None` for every other box gripper.
    pub fn as_jaw(&self) -> Option<&Jaw> {
        self.jaw.as_ref()
    }

    /// The boxes prepared for the collision test; `None` when [`Gripper::as_jaw`] is a jaw.
    pub fn solid(&self) -> Option<&Solid> {
        self.solid.as_deref()
    }

    /// The pad: SPEC §14's, or the jaw's finger faces.
    pub fn pad(&self) -> Pad {
        match &self.shape {
            Shape::Jaw(j) => j.pad(),
            Shape::Boxes(b) => b.pad,
        }
    }

    /// This gripper with room to spare: every palm box's front face and every finger box's
    /// tip end (those of their boxes that are not turned) `margin` further along the
    /// approach, the pad as it is — a pose that does not collide with it keeps the object
    /// and the table at least `margin` from the real palm face and fingertips (`plan`'s
    /// clearance).
    pub fn with_clearance(&self, margin: f32) -> Result<Gripper> {
        if margin == 0.0 {
            return Ok(self.clone());
        }
        let mut boxes = self.boxes();
        for b in boxes.palm.iter_mut().chain(boxes.finger.iter_mut()) {
            if is_zero(&b.rpy) {
                b.size[2] += margin;
                b.center[2] += margin / 2.0;
            }
        }
        Gripper::from_boxes(boxes, self.force)
            .map_err(|(key, message)| Error::invalid("clearance", format!("{key}: {message}")))
    }

    /// The closing force in newtons: the TOML's `force`, else [`DEFAULT_FORCE`].
    pub fn force(&self) -> f32 {
        self.force.unwrap_or(DEFAULT_FORCE)
    }

    /// The TOML's `force`, if it has one.
    pub fn force_key(&self) -> Option<f32> {
        self.force
    }
}

impl Preset {
    /// The preset's gripper.
    pub fn gripper(&self) -> Gripper {
        match self.toml {
            None => Gripper::default(),
            Some(text) => Gripper::from_toml_str(Path::new(self.name), text)
                .unwrap_or_else(|e| panic!("preset {}: {e}", self.name)),
        }
    }
}

/// How far (metres) the finger box `b` reaches into the closing region of `pad`, if it
/// does by more than 1 µm: the depth is the smallest push along a separating axis
/// candidate that would part them (the two boxes overlap exactly when every one of the 15
/// axes of the separating-axis test shows an overlap).
fn reaches_closing(b: &GripperBox, pad: &Pad) -> Option<f64> {
    let region = GripperBox {
        center: [0.0, 0.0, pad.z0 + pad.length / 2.0],
        size: [pad.opening, pad.width, pad.length],
        rpy: [0.0; 3],
    };
    let depth = overlap_depth(b, &region);
    (depth > 1e-6).then_some(depth)
}

/// The smallest overlap of two oriented boxes' projections over the separating-axis
/// test's axes (≤ 0 when they do not overlap).
pub fn overlap_depth(a: &GripperBox, b: &GripperBox) -> f64 {
    let (ra, rb) = (a.rotation(), b.rotation());
    let axes_a = [ra.x_axis, ra.y_axis, ra.z_axis];
    let axes_b = [rb.x_axis, rb.y_axis, rb.z_axis];
    let mut axes: Vec<DVec3> = axes_a.iter().chain(&axes_b).copied().collect();
    for u in axes_a {
        for v in axes_b {
            let c = u.cross(v);
            if c.length() > 1e-9 {
                axes.push(c.normalize());
            }
        }
    }
    let (ca, cb) = (a.center64(), b.center64());
    let (ha, hb) = (a.half64(), b.half64());
    let radius = |axes: &[DVec3; 3], h: DVec3, n: DVec3| {
        axes[0].dot(n).abs() * h.x + axes[1].dot(n).abs() * h.y + axes[2].dot(n).abs() * h.z
    };
    axes.into_iter()
        .map(|n| radius(&axes_a, ha, n) + radius(&axes_b, hb, n) - (cb - ca).dot(n).abs())
        .fold(f64::INFINITY, f64::min)
}

impl Boxes {
    /// The jaw these boxes are, when they are SPEC §2's layout to within 1 µm: one
    /// unrotated finger box on the pad's outer side spanning the pad, one unrotated palm box
    /// behind `z = 0` spanning both fingers, the pad starting at `z0 = 0`.
    pub fn jaw_layout(&self) -> Option<Jaw> {
        let ([palm], [finger]) = (self.palm.as_slice(), self.finger.as_slice()) else {
            return None;
        };
        let p = &self.pad;
        let same = |a: f32, b: f64| (a as f64 - b).abs() <= 1e-6;
        let t = finger.size[0] as f64;
        let (h, w, l) = (p.opening as f64 / 2.0, p.width as f64, p.length as f64);
        let d = palm.size[2] as f64;
        let fits = is_zero(&palm.rpy)
            && is_zero(&finger.rpy)
            && same(p.z0, 0.0)
            && same(finger.center[0], h + t / 2.0)
            && same(finger.center[1], 0.0)
            && same(finger.center[2], l / 2.0)
            && same(finger.size[1], w)
            && same(finger.size[2], l)
            && same(palm.center[0], 0.0)
            && same(palm.center[1], 0.0)
            && same(palm.center[2], -d / 2.0)
            && same(palm.size[0], 2.0 * (h + t));
        fits.then_some(Jaw {
            opening: p.opening,
            finger_width: p.width,
            finger_thickness: finger.size[0],
            finger_length: p.length,
            palm_depth: palm.size[2],
            palm_width: palm.size[1],
        })
    }
}

/// One box of the collision test, in the form both scorers read (WGSL twin: `SolidBox` in
/// `shaders/score.wgsl`): `u = (x·q, y·q, z·q)` are a point's coordinates along the box's
/// axes, and the point is in the box when `lo ≤ u ≤ hi` componentwise, `lo` being the
/// axes' `w`. `aabb_lo`/`aabb_hi` bound the box in gripper coordinates (occlusion).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SolidBox {
    /// The box's x axis in gripper coordinates; `w`: the low bound along it.
    pub x: [f32; 4],
    /// Its y axis; `w`: the low bound.
    pub y: [f32; 4],
    /// Its z axis; `w`: the low bound.
    pub z: [f32; 4],
    /// The high bounds along x, y, z; `w` unused.
    pub hi: [f32; 4],
    /// Low corner of the box's bounding box in gripper coordinates; `w` unused.
    pub aabb_lo: [f32; 4],
    /// High corner; `w` unused.
    pub aabb_hi: [f32; 4],
}

/// A group of boxes (the palm, the "+" finger, the "−" finger) and their bounding box in
/// gripper coordinates, widened by a rounding margin. WGSL twin: `BoxGroup`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct BoxGroup {
    /// Low corner.
    pub lo: [f32; 3],
    /// First box of the group in [`Solid::boxes`].
    pub first: u32,
    /// High corner.
    pub hi: [f32; 3],
    /// One past its last box.
    pub end: u32,
}

/// Groups of a [`Solid`]: palm, "+" finger, "−" finger.
pub const GROUPS: usize = 3;

/// A box gripper prepared for the collision test: its boxes (palm, "+" finger, "−" finger
/// mirrored, in that order) and a bounding box per group.
#[derive(Clone, Debug, PartialEq)]
pub struct Solid {
    /// The groups.
    pub groups: [BoxGroup; GROUPS],
    /// The boxes.
    pub boxes: Vec<SolidBox>,
}

/// The margin (metres) by which a group's bounding box is widened: far above the f32
/// rounding of a box test at gripper scale, far below any size that matters.
pub const GROUP_MARGIN: f32 = 1e-6;

impl Solid {
    /// The boxes of `b`, the "−" finger mirrored from the "+" one.
    pub fn new(b: &Boxes) -> Self {
        let mirrored: Vec<GripperBox> = b.finger.iter().map(GripperBox::mirrored).collect();
        let mut boxes = Vec::new();
        let mut groups = [BoxGroup::default(); GROUPS];
        for (g, list) in [&b.palm, &b.finger, &mirrored].into_iter().enumerate() {
            let first = boxes.len() as u32;
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for bx in list {
                let rot = bx.rotation();
                let (c, h) = (bx.center64(), bx.half64());
                let local = rot.transpose() * c;
                let (l, u) = (local - h, local + h);
                let axis = |a: DVec3, low: f64| [a.x as f32, a.y as f32, a.z as f32, low as f32];
                let corners = bx.corners();
                let blo = corners
                    .iter()
                    .fold(DVec3::splat(f64::INFINITY), |m, c| m.min(*c));
                let bhi = corners
                    .iter()
                    .fold(DVec3::splat(f64::NEG_INFINITY), |m, c| m.max(*c));
                lo = lo.min(blo);
                hi = hi.max(bhi);
                boxes.push(SolidBox {
                    x: axis(rot.x_axis, l.x),
                    y: axis(rot.y_axis, l.y),
                    z: axis(rot.z_axis, l.z),
                    hi: [u.x as f32, u.y as f32, u.z as f32, 0.0],
                    aabb_lo: [blo.x as f32, blo.y as f32, blo.z as f32, 0.0],
                    aabb_hi: [bhi.x as f32, bhi.y as f32, bhi.z as f32, 0.0],
                });
            }
            let end = boxes.len() as u32;
            groups[g] = if first == end {
                // An empty group: a bounding box nothing touches.
                BoxGroup {
                    lo: [f32::INFINITY; 3],
                    first,
                    hi: [f32::NEG_INFINITY; 3],
                    end,
                }
            } else {
                let m = GROUP_MARGIN as f64;
                let lo = lo - DVec3::splat(m + 1e-6 * lo.abs().max_element());
                let hi = hi + DVec3::splat(m + 1e-6 * hi.abs().max_element());
                BoxGroup {
                    lo: [lo.x as f32, lo.y as f32, lo.z as f32],
                    first,
                    hi: [hi.x as f32, hi.y as f32, hi.z as f32],
                    end,
                }
            };
        }
        Solid { groups, boxes }
    }
}
