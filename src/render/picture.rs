//! A map's picture as `map`, `render` and Python ask for it (SPEC §8): the options in
//! their text forms, and the drawing of a `map.png`.

use std::path::{Path, PathBuf};

use super::{colormap::Colormap, Aggregate, MapScene, Projection, RenderOptions};
use crate::error::{Error, Result};
use crate::score::Backend;

/// What a picture shows and how, before it has a title.
#[derive(Clone, Debug)]
pub struct PictureSpec {
    /// The measure drawn.
    pub measure: String,
    /// How the rolls of a direction become one value.
    pub aggregate: Aggregate,
    /// The shell drawn.
    pub shell: i32,
    /// Camera azimuth and elevation in degrees, one per view.
    pub views: Vec<(f32, f32)>,
    /// Remove the half of the sphere facing the camera.
    pub cut: bool,
    /// The colormap.
    pub colormap: Colormap,
    /// Picture size in pixels.
    pub size: (u32, u32),
    /// Background colour, channels in [0, 1].
    pub background: [f32; 3],
    /// Sphere views or a flat projection.
    pub projection: Projection,
    /// Also write the sphere and the object as a vertex-coloured PLY here.
    pub ply: Option<PathBuf>,
}

impl Default for PictureSpec {
    fn default() -> Self {
        PictureSpec {
            measure: "q_fs".into(),
            aggregate: Aggregate::Max,
            shell: 0,
            views: vec![(30.0, 20.0)],
            cut: false,
            colormap: Colormap::Viridis,
            size: (1024, 768),
            background: [1.0; 3],
            projection: Projection::Sphere,
            ply: None,
        }
    }
}

fn pair(s: &str, what: &str) -> Result<(f32, f32)> {
    let v: Vec<f32> = s
        .split(',')
        .map(|t| t.trim().parse::<f32>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| Error::invalid(what, format!("'{s}' is not two numbers A,B")))?;
    match v.as_slice() {
        [a, b] if a.is_finite() && b.is_finite() => Ok((*a, *b)),
        _ => Err(Error::invalid(
            what,
            format!("expected two numbers A,B, got '{s}'"),
        )),
    }
}

/// `AZ,EL` (degrees).
pub fn parse_view(s: &str) -> Result<(f32, f32)> {
    pair(s, "view")
}

/// `AZ,EL;AZ,EL;…`: a row of views.
pub fn parse_views(s: &str) -> Result<Vec<(f32, f32)>> {
    s.split(';').map(|v| pair(v, "views")).collect()
}

/// `W,H` in pixels.
pub fn parse_size(s: &str) -> Result<(u32, u32)> {
    let (w, h) = pair(s, "size")?;
    Ok((w as u32, h as u32))
}

/// `white`, `black`, `gray` or `R,G,B` (0–255).
pub fn parse_background(s: &str) -> Result<[f32; 3]> {
    Ok(match s {
        "white" => [1.0; 3],
        "black" => [0.0; 3],
        "gray" | "grey" => [0.5; 3],
        other => {
            let c: Vec<f32> = other
                .split(',')
                .filter_map(|t| t.trim().parse::<f32>().ok())
                .collect();
            if !(c.len() == 3 && c.iter().all(|v| (0.0..=255.0).contains(v))) {
                return Err(Error::invalid(
                    "background",
                    format!("'{other}' is not white, black, gray or R,G,B (0–255)"),
                ));
            }
            [c[0] / 255.0, c[1] / 255.0, c[2] / 255.0]
        }
    })
}

/// The object's name for titles: the file stem.
pub fn object_name(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "object".into())
}

/// A title name that counts the occluded poses of a single-view map, when there are any.
pub fn with_occluded(name: String, occluded: u64) -> String {
    if occluded == 0 {
        name
    } else {
        format!("{name}, {occluded} occluded")
    }
}

impl PictureSpec {
    /// The render options, titled with `name` (`rolls`: the map's rolls per direction).
    pub fn options(&self, name: &str, rolls: usize) -> RenderOptions {
        RenderOptions {
            views: self.views.clone(),
            cut: self.cut,
            colormap: self.colormap,
            size: self.size,
            background: self.background,
            projection: self.projection,
            title: format!(
                "{name} - {} ({})",
                self.measure.to_uppercase(),
                self.aggregate.describe(rolls)
            ),
            measure: self.measure.clone(),
        }
    }

    /// Draws `scene` into the PNG `out` (and the PLY when asked); returns what drew it.
    pub fn draw(
        &self,
        scene: &MapScene,
        name: &str,
        backend: Backend,
        adapter: Option<&str>,
        out: &Path,
    ) -> Result<String> {
        let options = self.options(name, scene.rolls);
        let picture = super::render(scene, &options, backend, adapter)?;
        picture.save_png(out)?;
        if let Some(ply) = &self.ply {
            super::export_ply(
                ply,
                scene,
                &super::Field::new(&scene.values),
                &options.colormap.table(),
            )?;
        }
        Ok(picture.engine)
    }
}
