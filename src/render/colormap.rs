//! Perceptual colormaps over [0, 1] (0 = bad grasp, 1 = good grasp), as 256-entry tables
//! that both renderers index the same way.

/// A colormap.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Colormap {
    /// Viridis (perceptually uniform, colour-blind safe).
    #[default]
    Viridis,
    /// Turbo (a rainbow with better perceptual order).
    Turbo,
    /// Grey levels, black to white.
    Gray,
}

impl crate::base::names::Named for Colormap {
    const CHOICES: &'static [(Self, &'static str, &'static str)] = &[
        (
            Colormap::Viridis,
            "viridis",
            "Viridis (perceptually uniform, colour-blind safe)",
        ),
        (
            Colormap::Turbo,
            "turbo",
            "Turbo (a rainbow with better perceptual order)",
        ),
        (Colormap::Gray, "gray", "Grey levels, black to white"),
    ];
}

/// The colour of the grey drawn where no pose is `ok`.
pub const NO_DATA: [f32; 3] = [0.62, 0.62, 0.62];

impl Colormap {
    /// 256 colours from 0 to 1, each channel in [0, 1].
    pub fn table(self) -> Vec<[f32; 3]> {
        (0..256)
            .map(|i| {
                let t = i as f64 / 255.0;
                let c = match self {
                    Colormap::Viridis => colorous::VIRIDIS.eval_continuous(t),
                    Colormap::Turbo => colorous::TURBO.eval_continuous(t),
                    Colormap::Gray => colorous::Color {
                        r: (t * 255.0).round() as u8,
                        g: (t * 255.0).round() as u8,
                        b: (t * 255.0).round() as u8,
                    },
                };
                [c.r as f32 / 255.0, c.g as f32 / 255.0, c.b as f32 / 255.0]
            })
            .collect()
    }
}

/// The table entry of a value in [0, 1]. WGSL twin: `lut_index` in `shaders/render.wgsl`.
pub fn lut_index(v: f32) -> usize {
    (v.clamp(0.0, 1.0) * 255.0 + 0.5) as usize
}
