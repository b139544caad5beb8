//! The measure registry: every figure of a [`PoseResult`] by its `map.csv` column name, for
//! writing maps and for reading a measure by name (`--measure`, `best`, `render`).

use crate::error::{Error, Result};
use crate::score::PoseResult;

/// Reads one figure of a result.
pub type Measure = fn(&PoseResult) -> f32;

/// The result figures of [`COLUMNS`](super::COLUMNS), after `status`, with how to read each.
pub const RESULT_COLUMNS: [(&str, Measure); 25] = [
    ("width", |r| r.width),
    ("p1x", |r| r.p1.x),
    ("p1y", |r| r.p1.y),
    ("p1z", |r| r.p1.z),
    ("n1x", |r| r.n1.x),
    ("n1y", |r| r.n1.y),
    ("n1z", |r| r.n1.z),
    ("p2x", |r| r.p2.x),
    ("p2y", |r| r.p2.y),
    ("p2z", |r| r.p2.z),
    ("n2x", |r| r.n2.x),
    ("n2y", |r| r.n2.y),
    ("n2z", |r| r.n2.z),
    ("theta1", |r| r.theta1),
    ("theta2", |r| r.theta2),
    ("fca", |r| r.fca),
    ("sd", |r| r.sd),
    ("sdw", |r| r.sdw),
    ("sdl", |r| r.sdl),
    ("pao", |r| r.pao),
    ("q_fs", |r| r.q_fs),
    ("q_fsp", |r| r.q_fsp),
    ("fc", |r| r.fc),
    ("mu_min", |r| r.mu_min),
    ("q_fw", |r| r.q_fw),
];

/// The columns of [`HOLD_COLUMNS`](super::HOLD_COLUMNS), with how to read each from a result.
pub const HOLD_MEASURES: [(&str, Measure); 6] = [
    ("tau_g", |r| r.hold.tau_g),
    ("grip_ratio", |r| r.hold.grip_ratio),
    ("tip_depth", |r| r.hold.tip_depth),
    ("opposition", |r| r.hold.opposition),
    ("torque_ratio", |r| r.hold.torque_ratio),
    ("p_hold", |r| r.hold.p_hold),
];

/// SPEC §5's measures (and `width`, `theta_max`), with how to read each from a result.
pub const MEASURES: [(&str, Measure); 12] = [
    ("fca", |r| r.fca),
    ("sd", |r| r.sd),
    ("sdw", |r| r.sdw),
    ("sdl", |r| r.sdl),
    ("pao", |r| r.pao),
    ("q_fs", |r| r.q_fs),
    ("q_fsp", |r| r.q_fsp),
    ("fc", |r| r.fc),
    ("mu_min", |r| r.mu_min),
    ("q_fw", |r| r.q_fw),
    ("width", |r| r.width),
    ("theta_max", |r| r.theta1.max(r.theta2)),
];

/// Every measure of every map, summarised in `map.json`: [`MEASURES`], then
/// [`HOLD_MEASURES`].
pub fn map_measures() -> impl Iterator<Item = &'static (&'static str, Measure)> {
    MEASURES.iter().chain(HOLD_MEASURES.iter())
}

/// The robust measures (SPEC §11), summarised in `map.json` when the map has pose noise.
pub const ROBUST_MEASURES: [(&str, Measure); 5] = [
    ("p_ok", |r| r.robust.p_ok),
    ("p_fc", |r| r.robust.p_fc),
    ("fca_mean", |r| r.robust.fca_mean),
    ("q_fs_mean", |r| r.robust.q_fs_mean),
    ("q_fsp_mean", |r| r.robust.q_fsp_mean),
];

/// The reader of a measure by its `map.csv` name.
pub fn measure_reader(name: &str) -> Result<Measure> {
    map_measures()
        .chain(&ROBUST_MEASURES)
        .find(|(n, _)| *n == name)
        .map(|(_, f)| *f)
        .ok_or_else(|| {
            let names: Vec<&str> = map_measures()
                .chain(&ROBUST_MEASURES)
                .map(|(n, _)| *n)
                .collect();
            Error::invalid(
                "measure",
                format!("unknown measure '{name}' (one of {})", names.join(", ")),
            )
        })
}

/// The reader of a result figure of `map.csv` by its column name: [`RESULT_COLUMNS`],
/// [`HOLD_MEASURES`] (and `theta_max`, which has no column).
pub fn figure_reader(name: &str) -> Result<Measure> {
    RESULT_COLUMNS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, f)| Ok(*f))
        .unwrap_or_else(|| measure_reader(name))
}
