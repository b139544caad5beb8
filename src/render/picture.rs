//! A map's picture as `map`, `render` and Python ask for it (SPEC §8): the options in
//! their text forms, and the drawing of a `map.png`.

use std::path::{Path, PathBuf};

use super::{Aggregate, MapScene, RenderOptions};
use crate::error::{Error, Result};
use crate::score::Backend;

/// What a picture shows and how: the measure, how rolls are folded, the shell, the PLY,
/// and the render options (whose title and measure [`PictureSpec::options`] fills in).
#[derive(Clone, Debug)]
pub struct PictureSpec {
    /// The measure drawn.
    pub measure: String,
    /// How the rolls of a direction become one value.
    pub aggregate: Aggregate,
    /// The shell drawn.
    pub shell: i32,
    /// Views, cut, colormap, size, background and projection.
    pub look: RenderOptions,
    /// Also write the sphere and the object as a vertex-coloured PLY here.
    pub ply: Option<PathBuf>,
    /// Also write the sphere, the object's points and the gripper as glTF binary here.
    pub glb: Option<PathBuf>,
    /// Also write the interactive page here ([`super::page`]).
    pub html: Option<PathBuf>,
}

impl Default for PictureSpec {
    fn default() -> Self {
        PictureSpec {
            measure: "q_fs".into(),
            aggregate: Aggregate::Max,
            shell: 0,
            look: RenderOptions::default(),
            ply: None,
            glb: None,
            html: None,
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
            title: format!(
                "{name} - {} ({})",
                self.measure.to_uppercase(),
                self.aggregate.describe(rolls)
            ),
            measure: self.measure.clone(),
            ..self.look.clone()
        }
    }

    /// Draws `scene` into the PNG `out` (and the PLY and glTF when asked); returns what drew
    /// it.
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
        let field = || super::Field::new(&scene.values);
        if let Some(ply) = &self.ply {
            super::export_ply(ply, scene, &field(), &options.colormap.table())?;
        }
        if let Some(glb) = &self.glb {
            super::export_glb(glb, scene, &field(), &options.colormap.table())?;
        }
        Ok(picture.engine)
    }
}
