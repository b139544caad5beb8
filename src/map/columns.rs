//! The column names of `map.csv`: the file's schema, a leaf every layer may read.

/// The columns of `map.csv`, in order: SPEC §9's, then `q_fw`; extra input columns follow.
pub const COLUMNS: [&str; 43] = [
    "pose", "shell", "dir", "roll", "px", "py", "pz", "qx", "qy", "qz", "qw", "ax", "ay", "az",
    "cx", "cy", "cz", "status", "width", "p1x", "p1y", "p1z", "n1x", "n1y", "n1z", "p2x", "p2y",
    "p2z", "n2x", "n2y", "n2z", "theta1", "theta2", "fca", "sd", "sdw", "sdl", "pao", "q_fs",
    "q_fsp", "fc", "mu_min", "q_fw",
];

/// The columns SPEC §11 adds after [`COLUMNS`] when the map has pose noise.
pub const ROBUST_COLUMNS: [&str; 5] = ["p_ok", "p_fc", "fca_mean", "q_fs_mean", "q_fsp_mean"];

/// The columns SPEC §16 adds after every other column of a map: holding's features and
/// `p_hold` (0 for a pose that is not `ok`).
pub const HOLD_COLUMNS: [&str; 6] = [
    "tau_g",
    "grip_ratio",
    "tip_depth",
    "opposition",
    "torque_ratio",
    "p_hold",
];

/// The outcome columns of an empirical map (SPEC §13: `graspmap-sim --poses all` writes its
/// map folder with them), drawn and compared as measures of a map folder.
pub const OUTCOME_COLUMNS: [&str; 2] = ["held", "stable"];
