//! The picture options `render` and `map` share, and the drawing of a map's picture.

use std::path::{Path, PathBuf};

use clap::Args;
use graspmap::render::{self, Aggregate, Colormap, MapScene, Projection, RenderOptions};
use graspmap::Backend;

/// How a map is drawn (SPEC §8).
#[derive(Debug, Clone, Args)]
pub(crate) struct PictureArgs {
    /// The measure drawn: fca, sd, sdw, sdl, pao, q_fs, q_fsp, q_fw, fc, mu_min, width, theta_max.
    #[arg(long, default_value = "q_fs")]
    pub measure: String,
    /// How the rolls of a direction become one value: max, mean (non-ok rolls count 0) or roll:M.
    #[arg(long, default_value = "max", value_parser = Aggregate::parse)]
    pub aggregate: Aggregate,
    /// The shell drawn, for multi-shell maps.
    #[arg(long, default_value_t = 0)]
    pub shell: i32,
    /// Camera azimuth and elevation in degrees (0,0 looks along +y: +x right, +z up).
    #[arg(
        long,
        value_name = "AZ,EL",
        default_value = "30,20",
        allow_hyphen_values = true
    )]
    pub view: String,
    /// A row of views instead of --view: "AZ,EL;AZ,EL;…".
    #[arg(long, value_name = "AZ,EL;…", allow_hyphen_values = true)]
    pub views: Option<String>,
    /// Remove the half of the sphere facing the camera, showing the object inside.
    #[arg(long)]
    pub cut: bool,
    /// The colormap over [0, 1].
    #[arg(long, value_parser = super::named::<Colormap>(), default_value = "viridis")]
    pub colormap: Colormap,
    /// Picture size in pixels.
    #[arg(long, value_name = "W,H", default_value = "1024,768")]
    pub size: String,
    /// Background: white, black, gray or R,G,B (0–255).
    #[arg(long, default_value = "white")]
    pub background: String,
    /// Sphere views, or the whole map flat: equirect or mollweide.
    #[arg(long, value_parser = super::named::<Projection>(), default_value = "sphere")]
    pub projection: Projection,
    /// Also write the map sphere and the object as a vertex-coloured PLY.
    #[arg(long, value_name = "FILE.ply")]
    pub ply: Option<PathBuf>,
}

fn pair(s: &str, what: &str) -> anyhow::Result<(f32, f32)> {
    let v: Vec<f32> = s
        .split(',')
        .map(|t| t.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow::anyhow!("invalid {what}: '{s}'"))?;
    match v.as_slice() {
        [a, b] if a.is_finite() && b.is_finite() => Ok((*a, *b)),
        _ => anyhow::bail!("invalid {what}: expected two numbers A,B, got '{s}'"),
    }
}

impl PictureArgs {
    /// The library's render options, titled with `name`.
    pub(crate) fn options(&self, name: &str, rolls: usize) -> anyhow::Result<RenderOptions> {
        let views = match &self.views {
            Some(list) => list
                .split(';')
                .map(|v| pair(v, "--views"))
                .collect::<anyhow::Result<Vec<_>>>()?,
            None => vec![pair(&self.view, "--view")?],
        };
        let (w, h) = pair(&self.size, "--size")?;
        let background = match self.background.as_str() {
            "white" => [1.0; 3],
            "black" => [0.0; 3],
            "gray" | "grey" => [0.5; 3],
            other => {
                let c: Vec<f32> = other
                    .split(',')
                    .filter_map(|t| t.trim().parse::<f32>().ok())
                    .collect();
                anyhow::ensure!(
                    c.len() == 3 && c.iter().all(|v| (0.0..=255.0).contains(v)),
                    "invalid --background: '{other}'"
                );
                [c[0] / 255.0, c[1] / 255.0, c[2] / 255.0]
            }
        };
        let title = format!(
            "{name} - {} ({})",
            self.measure.to_uppercase(),
            self.aggregate.describe(rolls)
        );
        Ok(RenderOptions {
            views,
            cut: self.cut,
            colormap: self.colormap,
            size: (w as u32, h as u32),
            background,
            projection: self.projection,
            title,
            measure: self.measure.clone(),
        })
    }
}

/// Draws `scene` to `out` (and the PLY when asked); returns what drew it.
pub(super) fn draw(
    scene: &MapScene,
    args: &PictureArgs,
    name: &str,
    backend: Backend,
    adapter: Option<&str>,
    out: &Path,
) -> anyhow::Result<String> {
    let options = args.options(name, scene.rolls)?;
    let picture = render::render(scene, &options, backend, adapter)?;
    picture.save_png(out)?;
    if let Some(ply) = &args.ply {
        render::export_ply(
            ply,
            scene,
            &render::Field::new(&scene.values),
            &options.colormap.table(),
        )?;
    }
    Ok(picture.engine)
}

/// The object's name for titles: the file stem.
pub(super) fn object_name(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "object".into())
}

/// A title name that counts the occluded poses of a single-view map, when there are any.
pub(super) fn with_occluded(name: String, occluded: u64) -> String {
    if occluded == 0 {
        name
    } else {
        format!("{name}, {occluded} occluded")
    }
}
