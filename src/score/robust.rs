//! Robustness to pose error (SPEC §11): the perturbations, drawn once on the CPU from the
//! seed, and the Monte-Carlo means over them. `accumulate` and `robust_mean` are the Rust
//! twins of the functions of the same names in `shaders/score.wgsl` (its `reduce` pass).

use glam::{DQuat, DVec3, Quat, Vec3};

use super::{PoseResult, Status};
use crate::base::rng::SplitMix64;
use crate::error::{Error, Result};
use crate::poses::{Pose, ReachCone};

/// `--noise-samples` by default.
pub const DEFAULT_NOISE_SAMPLES: usize = 32;
/// The most samples per pose: the GPU's `reduce` loops over a pose's samples in one
/// invocation, and must stay far below the 65 535 iterations after which llvmpipe silently
/// stops an invocation.
pub const MAX_NOISE_SAMPLES: usize = 4096;

/// The wrist's pose error (`--pose-noise T,DEG`, `--noise-samples S`, `--seed`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseNoise {
    /// σ of each component of the wrist translation (metres).
    pub translation: f32,
    /// σ of each component of the rotation vector (degrees).
    pub rotation_deg: f32,
    /// Samples per pose `S`.
    pub samples: usize,
    /// Seed of the samples.
    pub seed: u64,
}

impl PoseNoise {
    /// Noise of σ `translation` metres and `rotation_deg` degrees, with the default sample
    /// count and seed 0.
    pub fn new(translation: f32, rotation_deg: f32) -> Self {
        PoseNoise {
            translation,
            rotation_deg,
            samples: DEFAULT_NOISE_SAMPLES,
            seed: 0,
        }
    }

    /// Parses `T,DEG` into `(T, DEG)`.
    pub fn parse(s: &str) -> std::result::Result<(f32, f32), String> {
        let v: Vec<f32> = s
            .split(',')
            .map(|t| t.trim().parse::<f32>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| format!("'{s}' is not T,DEG (metres, degrees)"))?;
        match v.as_slice() {
            [t, deg] => Ok((*t, *deg)),
            _ => Err(format!("'{s}' is not T,DEG (two numbers: metres, degrees)")),
        }
    }

    /// Checks that both σ are finite and ≥ 0 and that `1 ≤ S ≤ MAX_NOISE_SAMPLES`.
    pub fn validate(&self) -> Result<()> {
        for (what, v) in [
            ("translation σ", self.translation),
            ("rotation σ", self.rotation_deg),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(
                    "pose_noise",
                    format!("the {what} must be a finite number ≥ 0, got {v}"),
                ));
            }
        }
        if !(1..=MAX_NOISE_SAMPLES).contains(&self.samples) {
            return Err(Error::invalid(
                "noise_samples",
                format!(
                    "must be between 1 and {MAX_NOISE_SAMPLES}, got {}",
                    self.samples
                ),
            ));
        }
        Ok(())
    }

    /// The `S` perturbations, the same for every pose: SplitMix64 seeded with `seed` gives,
    /// for each sample in turn, six standard normals (Box–Muller, f64) `g1..g6`; then
    /// `t = T·(g1, g2, g3)` and `r = DEG·π/180·(g4, g5, g6)`, and the rotation is
    /// `exp([r]×)`, the turn by `|r|` about `r`.
    pub fn perturbations(&self) -> Vec<Perturbation> {
        let mut rng = SplitMix64::new(self.seed);
        let sigma_t = self.translation as f64;
        let sigma_r = (self.rotation_deg as f64).to_radians();
        (0..self.samples)
            .map(|_| {
                let mut g = [0.0f64; 6];
                for v in &mut g {
                    *v = rng.next_gaussian();
                }
                let t = DVec3::new(g[0], g[1], g[2]) * sigma_t;
                let r = DVec3::new(g[3], g[4], g[5]) * sigma_r;
                Perturbation {
                    translation: t.as_vec3(),
                    rotation: DQuat::from_scaled_axis(r).normalize().as_quat(),
                }
            })
            .collect()
    }
}

/// One sample of the pose error: `o_j = o + t_j`, `R_j = exp([r_j]×) R` (SPEC §11).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Perturbation {
    /// `t_j` (metres, object frame).
    pub translation: Vec3,
    /// `exp([r_j]×)` as a unit quaternion: the wrist turns about its own origin.
    pub rotation: Quat,
}

impl Perturbation {
    /// The perturbed pose. With no error (`t = 0`, `r = 0`) it is `pose` bit for bit.
    pub fn apply(&self, pose: &Pose) -> Pose {
        Pose {
            origin: pose.origin + self.translation,
            rotation: self.rotation * pose.rotation,
        }
    }
}

/// What every backend needs to score the samples: the perturbations and the reach cone
/// (a sample whose wrist leaves the cone is not `ok`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Noise {
    /// The perturbations, applied to every pose.
    pub perturbations: Vec<Perturbation>,
    /// The reach cone, when the map has one.
    pub reach_cone: Option<ReachCone>,
}

impl Noise {
    /// The samples of `noise`, with the reach cone `reach_cone`.
    pub fn new(noise: &PoseNoise, reach_cone: Option<ReachCone>) -> Self {
        Noise {
            perturbations: noise.perturbations(),
            reach_cone,
        }
    }

    /// Samples per pose.
    pub fn samples(&self) -> usize {
        self.perturbations.len()
    }

    /// Whether the sample `pose` of a map about `com` is reachable.
    pub fn reachable(&self, com: Vec3, pose: &Pose) -> bool {
        self.reach_cone
            .is_none_or(|cone| cone.contains(com, pose.origin))
    }
}

/// SPEC §11's measures of one pose: means over its samples, a non-`ok` sample counting 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Robust {
    /// Fraction of the samples that are `ok`.
    pub p_ok: f32,
    /// Fraction of the samples that are `ok` with `fc = 1`.
    pub p_fc: f32,
    /// Mean FCA.
    pub fca_mean: f32,
    /// Mean Q_FS.
    pub q_fs_mean: f32,
    /// Mean Q_FSP.
    pub q_fsp_mean: f32,
}

/// Running counts and means over a pose's samples. WGSL twin: `Accumulator`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Accumulator {
    /// Samples seen.
    pub n: u32,
    /// `ok` samples.
    pub ok: u32,
    /// `ok` samples with `fc = 1`.
    pub fc: u32,
    /// Mean FCA so far.
    pub fca: f32,
    /// Mean Q_FS so far.
    pub q_fs: f32,
    /// Mean Q_FSP so far.
    pub q_fsp: f32,
}

/// Adds one sample's result. The means run (`m += (x − m) / n`), so that `S` equal values
/// have exactly that value as their mean.
pub fn accumulate(acc: &mut Accumulator, r: &PoseResult, reachable: bool) {
    let ok = reachable && r.status == Status::Ok;
    let (mut fca, mut q_fs, mut q_fsp) = (0.0f32, 0.0f32, 0.0f32);
    if ok {
        acc.ok += 1;
        if r.fc == 1.0 {
            acc.fc += 1;
        }
        fca = r.fca;
        q_fs = r.q_fs;
        q_fsp = r.q_fsp;
    }
    acc.n += 1;
    let k = acc.n as f32;
    acc.fca += (fca - acc.fca) / k;
    acc.q_fs += (q_fs - acc.q_fs) / k;
    acc.q_fsp += (q_fsp - acc.q_fsp) / k;
}

/// The robust measures of `samples` accumulated samples.
pub fn robust_mean(acc: &Accumulator, samples: u32) -> Robust {
    let s = samples.max(1) as f32;
    Robust {
        p_ok: acc.ok as f32 / s,
        p_fc: acc.fc as f32 / s,
        fca_mean: acc.fca,
        q_fs_mean: acc.q_fs,
        q_fsp_mean: acc.q_fsp,
    }
}
