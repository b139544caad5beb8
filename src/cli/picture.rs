//! The picture options `render` and `map` share, and the drawing of a map's picture.

use std::path::{Path, PathBuf};

use clap::Args;
use graspmap::render::{
    picture, Aggregate, Colormap, MapScene, PictureSpec, Projection, RenderOptions,
};
use graspmap::Backend;

/// How a map is drawn (SPEC §8).
#[derive(Debug, Clone, Args)]
pub(crate) struct PictureArgs {
    /// The measure drawn: fca, sd, sdw, sdl, pao, q_fs, q_fsp, q_fw, fc, mu_min, width, theta_max
    /// (and held, stable of an empirical map folder, as graspmap-sim writes it).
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

impl PictureArgs {
    /// The library's picture.
    pub(crate) fn picture(&self) -> anyhow::Result<PictureSpec> {
        Ok(PictureSpec {
            measure: self.measure.clone(),
            aggregate: self.aggregate,
            shell: self.shell,
            look: RenderOptions {
                views: match &self.views {
                    Some(list) => picture::parse_views(list)?,
                    None => vec![picture::parse_view(&self.view)?],
                },
                cut: self.cut,
                colormap: self.colormap,
                size: picture::parse_size(&self.size)?,
                background: picture::parse_background(&self.background)?,
                projection: self.projection,
                ..RenderOptions::default()
            },
            ply: self.ply.clone(),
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
    Ok(args.picture()?.draw(scene, name, backend, adapter, out)?)
}

pub(super) use graspmap::render::picture::{object_name, with_occluded};
