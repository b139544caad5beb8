//! `graspmap gripper`: show a gripper, list the presets, import one from MJCF or URDF.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use graspmap::gripper::import::{self, Format, ImportSpec};
use graspmap::Gripper;

/// Arguments of `graspmap gripper`.
#[derive(Debug, Args)]
pub(crate) struct GripperArgs {
    /// Print this preset (or TOML file) as TOML.
    #[arg(long, value_name = "PRESET|FILE.toml", default_value = "jaw-100")]
    pub show: String,
    /// Print the gripper as SPEC §14's boxes (a jaw's one palm box, one finger box and pad).
    #[arg(long)]
    pub boxes: bool,
    /// List the presets with their stroke, opening and closing force (in brackets: the default force of a preset without one).
    #[arg(long)]
    pub list: bool,
    /// Import a gripper from a MuJoCo MJCF file.
    #[arg(long, value_name = "FILE.xml", conflicts_with = "from_urdf")]
    pub from_mjcf: Option<PathBuf>,
    /// Import a gripper from a URDF file.
    #[arg(long, value_name = "FILE.urdf")]
    pub from_urdf: Option<PathBuf>,
    /// Import: the palm's body (MJCF) or link (URDF); its collision geometry and that of its descendants other than the fingers is the palm [default: the root body].
    #[arg(long, value_name = "BODY")]
    pub palm: Option<String>,
    /// Import: the "+" finger's body or link (its collision geometry and its descendants').
    #[arg(long, value_name = "BODY")]
    pub finger: Option<String>,
    /// Import: the "−" finger's body or link, checked to be the "+" finger's mirror image.
    #[arg(long, value_name = "BODY")]
    pub finger_minus: Option<String>,
    /// Import: a joint's value in the open pose, NAME=VALUE (metres or radians; repeat) [default: every joint at 0].
    #[arg(long, value_name = "NAME=VALUE")]
    pub joint: Vec<String>,
    /// Import: the "+" finger's geom (MJCF name) or collision (URDF name, or link:INDEX) whose inner face is the pad.
    #[arg(long, value_name = "GEOM")]
    pub pad: Option<String>,
    /// Import: at most this many boxes cover one mesh.
    #[arg(long, value_name = "N", default_value_t = import::DEFAULT_MESH_BOXES)]
    pub mesh_boxes: usize,
    /// Import: leave out collision meshes whose files are absent (named on stderr) instead of failing.
    #[arg(long)]
    pub skip_missing_meshes: bool,
    /// Import: write the gripper TOML here [default: print it].
    #[arg(long, value_name = "FILE.toml")]
    pub out: Option<PathBuf>,
}

/// Runs `graspmap gripper`.
pub(super) fn run(args: GripperArgs, quiet: bool) -> anyhow::Result<()> {
    if args.list {
        println!(
            "{:<18} {:>10} {:>11} {:>8}  about",
            "name", "stroke_mm", "opening_mm", "force_n"
        );
        for p in graspmap::gripper::PRESETS {
            let g = p.gripper();
            let force = match g.force_key() {
                Some(f) => format!("{f}"),
                None => format!("({})", g.force()),
            };
            println!(
                "{:<18} {:>10} {:>11} {:>8}  {}",
                p.name,
                format!("{:.1}", p.stroke_mm),
                format!("{:.1}", g.pad().opening * 1e3),
                force,
                p.about
            );
        }
        return Ok(());
    }
    let imported = match (&args.from_mjcf, &args.from_urdf) {
        (Some(f), _) => Some((Format::Mjcf, f)),
        (None, Some(f)) => Some((Format::Urdf, f)),
        (None, None) => None,
    };
    let Some((format, file)) = imported else {
        let g = Gripper::resolve(&args.show)?;
        print!(
            "{}",
            if args.boxes {
                g.to_boxes_toml()
            } else {
                g.to_toml()
            }
        );
        return Ok(());
    };
    let finger = args
        .finger
        .clone()
        .context("--finger BODY is needed to import a gripper (the \"+\" finger's body)")?;
    let pad = args.pad.clone().context(
        "--pad GEOM is needed to import a gripper (the geom whose inner face is the pad)",
    )?;
    let mut joints = Vec::new();
    for j in &args.joint {
        let (name, value) = j
            .split_once('=')
            .with_context(|| format!("--joint '{j}': expected NAME=VALUE"))?;
        let value: f64 = value
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .with_context(|| format!("--joint '{j}': VALUE is not a finite number"))?;
        joints.push((name.trim().to_string(), value));
    }
    let spec = ImportSpec {
        format,
        palm: args.palm.clone(),
        finger,
        finger_minus: args.finger_minus.clone(),
        joints,
        pad,
        mesh_boxes: args.mesh_boxes,
        skip_missing_meshes: args.skip_missing_meshes,
    };
    let out = import::import(file, &spec)?;
    for w in &out.warnings {
        eprintln!("warning: {w}");
    }
    let text = format!(
        "# Imported by graspmap from {}\n{}",
        file.display(),
        out.gripper.to_toml()
    );
    match &args.out {
        Some(path) => {
            graspmap::base::files::write_atomic(path, text.as_bytes())?;
            if !quiet {
                let pad = out.gripper.pad();
                println!(
                    "wrote {} ({} palm and {} finger boxes; pads {:.2} mm apart)",
                    path.display(),
                    out.palm_boxes,
                    out.finger_boxes,
                    pad.opening * 1e3
                );
            }
        }
        None => print!("{text}"),
    }
    Ok(())
}
