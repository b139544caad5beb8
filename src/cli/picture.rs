//! The picture options `render` and `map` share, and the drawing of a map's picture.

use std::path::Path;

use graspmap::render::{MapScene, PictureSpec};
use graspmap::Backend;

/// How a map is drawn (SPEC §8): the library's `Picture` options.
#[derive(Debug, Clone)]
pub(crate) struct PictureArgs {
    /// The values given.
    pub values: Vec<(&'static str, String)>,
}
super::options::group_args!(
    PictureArgs,
    graspmap::options::group(graspmap::options::Group::Picture)
);

impl PictureArgs {
    /// The library's picture.
    pub(crate) fn picture(&self) -> anyhow::Result<PictureSpec> {
        picture_of(&self.values)
    }
}

/// The library's picture from the given values of picture options.
fn picture_of(values: &[(&'static str, String)]) -> anyhow::Result<PictureSpec> {
    let mut settings = graspmap::options::Settings::new("");
    super::options::apply(&mut settings, values)?;
    Ok(settings.picture())
}

/// The interactive page's first look (SPEC §8's picture options it takes): the library's
/// page options.
#[derive(Debug, Clone)]
pub(crate) struct PageArgs {
    /// The values given.
    pub values: Vec<(&'static str, String)>,
}
super::options::group_args!(PageArgs, graspmap::options::page_options());

impl PageArgs {
    /// The library's picture, holding the page's look.
    pub(crate) fn picture(&self) -> anyhow::Result<PictureSpec> {
        picture_of(&self.values)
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
