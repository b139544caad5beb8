//! Holding (SPEC §16): the features of an `ok` pose that the paper's two-contact measures
//! leave out — gravity's lever about the contact line, how many times friction carries the
//! weight, how deep the object sits in the fingers, how squarely the contact patches face
//! each other, gravity's torque against the pads' torsional friction — and `p_hold`, the
//! probability that the grasp holds, from a data-only model (a logistic regression on
//! transformed features, [`HoldModel`]). The Rust half of the scoring logic: its WGSL twins
//! are `holding` and `hold_probability` in `shaders/score.wgsl`.

use std::sync::Arc;

use glam::Vec3;
use serde::Serialize;
use serde_json::Value;

use crate::error::{Error, Result};
use crate::poses::Frame;

/// Standard gravity, m/s².
pub const STANDARD_GRAVITY: f32 = 9.81;

/// The most terms a model may have (the GPU's `Params` holds them; WGSL twin
/// `MAX_HOLD_TERMS`).
pub const MAX_HOLD_TERMS: usize = 8;

/// The model file's version this build reads.
pub const MODEL_VERSION: u64 = 1;

/// The model kinds this build evaluates.
pub const MODEL_KINDS: [&str; 1] = ["logistic"];

/// The features a model may read, in the order both twins lay them out (`holding`'s
/// features, then SPEC §5's `mu_min`, `fca`, `sd` and `width`). A term names one by its
/// index here (WGSL twin: `hold_features`).
pub const MODEL_FEATURES: [&str; 9] = [
    "tau_g",
    "grip_ratio",
    "tip_depth",
    "opposition",
    "torque_ratio",
    "mu_min",
    "fca",
    "sd",
    "width",
];

/// A term's transform of its (clamped) feature: the value itself (0), or its natural
/// logarithm (1). WGSL twins: `TRANSFORM_LINEAR`, `TRANSFORM_LOG`.
pub const TRANSFORMS: [&str; 2] = ["linear", "log"];

/// One term of a logistic model: `weight · (t(clamp(x, min, max) + offset) − mean) / scale`
/// with `t` the transform and `x` the feature.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HoldTerm {
    /// Index into [`MODEL_FEATURES`].
    #[serde(skip)]
    pub feature: usize,
    /// Index into [`TRANSFORMS`].
    #[serde(skip)]
    pub transform: usize,
    /// Added after clamping, before the transform (keeps a logarithm's argument > 0).
    pub offset: f32,
    /// The feature is clamped to `[min, max]` first.
    pub min: f32,
    /// Upper clamp.
    pub max: f32,
    /// Standardisation: subtracted from the transformed value.
    pub mean: f32,
    /// Standardisation: the transformed value is divided by it (> 0).
    pub scale: f32,
    /// The term's weight.
    pub weight: f32,
}

/// A `p_hold` model: `p = 1 / (1 + exp(−(bias + Σ terms)))`, with the file it came from.
#[derive(Clone, Debug, PartialEq)]
pub struct HoldModel {
    /// The intercept.
    pub bias: f32,
    /// The terms, at most [`MAX_HOLD_TERMS`].
    pub terms: Vec<HoldTerm>,
    /// Where it came from: a file path, or `default` (the shipped model).
    pub source: String,
    /// The file's `trained_on` and `validation`, for `map.json`.
    pub about: Value,
}

/// The shipped model (`assets/hold_model.json`), fitted on the shared YCB meshes and the
/// generated shapes only (docs/holding.md says how to make it again).
pub const DEFAULT_MODEL: &str = include_str!("../../assets/hold_model.json");

impl Default for HoldModel {
    fn default() -> Self {
        HoldModel::parse(DEFAULT_MODEL, "default").expect("the shipped hold model reads")
    }
}

impl HoldModel {
    /// Reads a model file's text; `name` (the file) is named in every message, with the key.
    pub fn parse(text: &str, name: &str) -> Result<Self> {
        let bad = |key: &str, message: String| Error::parse(name, format!("key {key}"), message);
        let doc: Value = serde_json::from_str(text)
            .map_err(|e| Error::parse(name, format!("line {}", e.line()), e.to_string()))?;
        let obj = doc
            .as_object()
            .ok_or_else(|| bad("(top)", "a hold model is a JSON object".into()))?;
        let version = obj
            .get("version")
            .and_then(Value::as_u64)
            .ok_or_else(|| bad("version", "missing or not a whole number".into()))?;
        if version != MODEL_VERSION {
            return Err(bad(
                "version",
                format!("this build reads version {MODEL_VERSION} models, the file is version {version}"),
            ));
        }
        let kind = obj.get("kind").and_then(Value::as_str).unwrap_or("");
        if !MODEL_KINDS.contains(&kind) {
            return Err(bad(
                "kind",
                format!(
                    "'{kind}' is not a model kind this build evaluates (one of {})",
                    MODEL_KINDS.join(", ")
                ),
            ));
        }
        let features: Vec<&str> = obj
            .get("features")
            .and_then(Value::as_array)
            .ok_or_else(|| bad("features", "missing or not a list of feature names".into()))?
            .iter()
            .map(|v| {
                v.as_str()
                    .ok_or_else(|| bad("features", "names must be strings".into()))
            })
            .collect::<Result<_>>()?;
        for f in &features {
            if !MODEL_FEATURES.contains(f) {
                return Err(bad(
                    "features",
                    format!(
                        "unknown feature '{f}' (a model reads {})",
                        MODEL_FEATURES.join(", ")
                    ),
                ));
            }
        }
        let p = obj
            .get("parameters")
            .and_then(Value::as_object)
            .ok_or_else(|| bad("parameters", "missing or not an object".into()))?;
        let number = |v: Option<&Value>, key: &str| -> Result<f32> {
            v.and_then(Value::as_f64)
                .filter(|x| x.is_finite())
                .map(|x| x as f32)
                .ok_or_else(|| bad(key, "missing or not a finite number".into()))
        };
        let bias = number(p.get("bias"), "parameters.bias")?;
        let list = p
            .get("terms")
            .and_then(Value::as_array)
            .ok_or_else(|| bad("parameters.terms", "missing or not a list".into()))?;
        if list.len() > MAX_HOLD_TERMS {
            return Err(bad(
                "parameters.terms",
                format!("{} terms, at most {MAX_HOLD_TERMS}", list.len()),
            ));
        }
        let mut terms = Vec::new();
        for (k, t) in list.iter().enumerate() {
            let key = |what: &str| format!("parameters.terms[{k}].{what}");
            let feature = t.get("feature").and_then(Value::as_str).unwrap_or("");
            if !features.contains(&feature) {
                return Err(bad(
                    &key("feature"),
                    format!(
                        "'{feature}' is not one of the model's features ({})",
                        features.join(", ")
                    ),
                ));
            }
            let transform = t
                .get("transform")
                .and_then(Value::as_str)
                .unwrap_or("linear");
            let transform = TRANSFORMS
                .iter()
                .position(|x| *x == transform)
                .ok_or_else(|| {
                    bad(
                        &key("transform"),
                        format!("'{transform}' is not one of {}", TRANSFORMS.join(", ")),
                    )
                })?;
            let term = HoldTerm {
                feature: MODEL_FEATURES
                    .iter()
                    .position(|x| *x == feature)
                    .expect("checked"),
                transform,
                offset: number(t.get("offset"), &key("offset"))?,
                min: number(t.get("min"), &key("min"))?,
                max: number(t.get("max"), &key("max"))?,
                mean: number(t.get("mean"), &key("mean"))?,
                scale: number(t.get("scale"), &key("scale"))?,
                weight: number(t.get("weight"), &key("weight"))?,
            };
            if term.scale <= 0.0 || term.min > term.max {
                return Err(bad(&key("scale"), "scale must be > 0 and min ≤ max".into()));
            }
            if transform == 1 && term.min + term.offset <= 0.0 {
                return Err(bad(
                    &key("offset"),
                    "a log term needs min + offset > 0 (its argument stays positive)".into(),
                ));
            }
            terms.push(term);
        }
        let about = serde_json::json!({
            "trained_on": obj.get("trained_on").cloned().unwrap_or(Value::Null),
            "validation": obj.get("validation").cloned().unwrap_or(Value::Null),
        });
        Ok(HoldModel {
            bias,
            terms,
            source: name.to_string(),
            about,
        })
    }

    /// Reads a model file.
    pub fn read(path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        HoldModel::parse(&text, &path.display().to_string())
    }

    /// The model's features by name, in the order of its terms.
    pub fn feature_names(&self) -> Vec<&'static str> {
        self.terms
            .iter()
            .map(|t| MODEL_FEATURES[t.feature])
            .collect()
    }
}

/// What holding needs besides the contacts (SPEC §16).
#[derive(Clone, Debug, PartialEq)]
pub struct HoldParams {
    /// The object's mass `m`, kg.
    pub mass: f32,
    /// Where `mass` came from (for `map.json`).
    pub mass_source: String,
    /// Gravity's direction `ĝ` (unit).
    pub gravity: Vec3,
    /// Each finger's force `F`, newtons.
    pub force: f32,
    /// The `p_hold` model.
    pub model: Arc<HoldModel>,
}

impl Default for HoldParams {
    fn default() -> Self {
        HoldParams {
            mass: 0.1,
            mass_source: "default".into(),
            gravity: Vec3::NEG_Z,
            force: crate::gripper::DEFAULT_FORCE,
            model: Arc::new(HoldModel::default()),
        }
    }
}

impl HoldParams {
    /// Checks the mass, force and gravity.
    pub fn validate(&self) -> Result<()> {
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(Error::invalid(
                "mass",
                format!(
                    "must be a finite number of kilograms > 0, got {}",
                    self.mass
                ),
            ));
        }
        if !(self.force.is_finite() && self.force > 0.0) {
            return Err(Error::invalid(
                "force",
                format!("must be a finite number of newtons > 0, got {}", self.force),
            ));
        }
        if !self.gravity.is_finite() || (self.gravity.length() - 1.0).abs() > 1e-4 {
            return Err(Error::invalid("gravity", "must be a unit vector"));
        }
        Ok(())
    }
}

/// The pose-independent values holding derives from the parameters, computed once for both
/// twins (the GPU's `Params` carries them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HoldDerived {
    /// `grip_ratio = 2 μ F / (m g)`.
    pub grip_ratio: f32,
    /// `m g / (μ F W)`: `torque_ratio` per metre of `tau_g` (W the pad's width).
    pub torque_scale: f32,
    /// Where the fingertips are along the approach: the pad's `z0 + length`.
    pub tips: f32,
}

impl HoldDerived {
    /// The derived values for friction `mu`, the pad of `gripper` and `hold`.
    pub fn new(mu: f32, gripper: &crate::Gripper, hold: &HoldParams) -> Self {
        let pad = gripper.pad();
        let weight = hold.mass * STANDARD_GRAVITY;
        HoldDerived {
            grip_ratio: 2.0 * mu * hold.force / weight,
            torque_scale: weight / (mu * hold.force * pad.width),
            tips: pad.z0 + pad.length,
        }
    }
}

/// Holding's columns of one pose (0 unless it is `ok`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Hold {
    /// `|((c_m − c̄) × ĝ) · u|`: gravity's lever about the contact line (m).
    pub tau_g: f32,
    /// `2 μ F / (m g)`: how many times friction carries the weight.
    pub grip_ratio: f32,
    /// How far the contacts' midpoint lies from the fingertips along the approach (m).
    pub tip_depth: f32,
    /// `−n_i · n_j`: 1 when the contact normals are opposite (the patches face each other).
    pub opposition: f32,
    /// `m g tau_g / (μ F W)`: gravity's torque about the contact line over the torsional
    /// friction two pads of width `W` can give.
    pub torque_ratio: f32,
    /// The probability that the pose holds under SPEC §13's pick protocol.
    pub p_hold: f32,
}

/// Holding's features of an `ok` pose with contacts `p_i, n_i` ("+") and `p_j, n_j` ("−")
/// and SPEC §5's `mu_min`, `fca`, `sd`, `width`; then `p_hold`.
#[allow(
    clippy::too_many_arguments,
    reason = "the WGSL twin's arguments, one for one"
)]
pub fn holding(
    com: Vec3,
    hold: &HoldParams,
    derived: &HoldDerived,
    frame: &Frame,
    p_i: Vec3,
    n_i: Vec3,
    p_j: Vec3,
    n_j: Vec3,
    measures: [f32; 4],
) -> Hold {
    let u = (p_j - p_i).normalize();
    let mid = 0.5 * (p_i + p_j);
    let tau_g = (com - mid).cross(hold.gravity).dot(u).abs();
    let tip_depth = (derived.tips - frame.a.dot(mid - frame.origin)).max(0.0);
    let mut h = Hold {
        tau_g,
        grip_ratio: derived.grip_ratio,
        tip_depth,
        opposition: -n_i.dot(n_j),
        torque_ratio: tau_g * derived.torque_scale,
        p_hold: 0.0,
    };
    let [mu_min, fca, sd, width] = measures;
    let features = [
        h.tau_g,
        h.grip_ratio,
        h.tip_depth,
        h.opposition,
        h.torque_ratio,
        mu_min,
        fca,
        sd,
        width,
    ];
    h.p_hold = hold_probability(&hold.model, &features);
    h
}

/// A model's probability for the features laid out as [`MODEL_FEATURES`].
pub fn hold_probability(model: &HoldModel, features: &[f32; MODEL_FEATURES.len()]) -> f32 {
    let mut z = model.bias;
    for t in &model.terms {
        let x = features[t.feature].clamp(t.min, t.max) + t.offset;
        let v = if t.transform == 1 { x.ln() } else { x };
        z += t.weight * (v - t.mean) / t.scale;
    }
    1.0 / (1.0 + (-z).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(text: &str) -> Result<HoldModel> {
        HoldModel::parse(text, "m.json")
    }

    #[test]
    fn the_shipped_model_reads() {
        let m = HoldModel::default();
        assert!(!m.terms.is_empty() && m.terms.len() <= MAX_HOLD_TERMS);
    }

    #[test]
    fn bad_files_name_their_key() {
        let ok = r#"{"version": 1, "kind": "logistic", "features": ["tip_depth"],
            "parameters": {"bias": 0.5, "terms": [{"feature": "tip_depth", "transform": "log",
            "offset": 0.002, "min": 0, "max": 0.1, "mean": -4, "scale": 1, "weight": 2}]}}"#;
        let m = model(ok).unwrap();
        let features = [0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let z = 0.5 + 2.0 * ((0.012f32).ln() + 4.0);
        assert!((hold_probability(&m, &features) - 1.0 / (1.0 + (-z).exp())).abs() < 1e-6);
        for (text, key) in [
            (
                ok.replace("\"version\": 1", "\"version\": 2"),
                "key version",
            ),
            (ok.replace("logistic", "forest"), "key kind"),
            (
                ok.replace("[\"tip_depth\"]", "[\"tip_dept\"]"),
                "key features",
            ),
            (
                ok.replace("\"scale\": 1", "\"scale\": 0"),
                "key parameters.terms[0].scale",
            ),
            (
                ok.replace("\"offset\": 0.002", "\"offset\": 0"),
                "key parameters.terms[0].offset",
            ),
            (ok.replace("\"bias\": 0.5,", ""), "key parameters.bias"),
            ("{\"version\": 1,".to_string(), "line"),
        ] {
            let e = model(&text).unwrap_err().to_string();
            assert!(e.contains("m.json") && e.contains(key), "{e} (want {key})");
        }
    }
}
