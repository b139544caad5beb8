//! `graspmap figures`: the paper's figure set (Figs. 2a, 3a, 3b, 4b, 4c, 4d) on the project's
//! generated apple and cube, and on real scans when given.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Args;
use graspmap::cloud::generate::{write_generated, Shape};
use graspmap::render::{self, Aggregate, MapScene, RenderOptions};
use graspmap::{Backend, Directions, Inputs, Sampling};

/// Arguments of `graspmap figures`.
#[derive(Debug, Args)]
pub(crate) struct FiguresArgs {
    /// Output folder for the PNGs and captions.md.
    #[arg(long, default_value = "graspmap-figures", value_name = "DIR")]
    pub out: PathBuf,
    /// A real apple scan (e.g. ../shared/data/ycb/013_apple.ply), sampled to --points.
    #[arg(long, value_name = "FILE")]
    pub apple: Option<PathBuf>,
    /// A real cube scan (e.g. ../shared/data/ycb/077_rubiks_cube.ply), sampled to --points.
    #[arg(long, value_name = "FILE")]
    pub cube: Option<PathBuf>,
    /// Points per object (generated, or sampled from a mesh).
    #[arg(long, default_value_t = 20000, value_name = "N")]
    pub points: usize,
    /// Directions on the Fibonacci sphere.
    #[arg(long, default_value_t = 4096, value_name = "K")]
    pub directions: usize,
    /// Rolls per direction.
    #[arg(long, default_value_t = 16, value_name = "M")]
    pub rolls: usize,
    /// Picture size in pixels.
    #[arg(long, default_value_t = 900, value_name = "W")]
    pub width: u32,
    /// Scoring and drawing engine.
    #[arg(long, value_parser = super::named::<Backend>(), default_value = "auto")]
    pub backend: Backend,
}

/// (figure, object kind, measure, cut, what the paper's figure shows)
const FIGURES: [(&str, &str, &str, bool, &str); 6] = [
    (
        "fig2a",
        "apple",
        "q_fs",
        true,
        "Q_FS graspability map, half cut to show the object",
    ),
    (
        "fig3a",
        "cube",
        "fca",
        false,
        "FCA map, symmetric like the object",
    ),
    (
        "fig3b",
        "cube",
        "q_fs",
        false,
        "Q_FS map: grasps far from the centre of mass score lower",
    ),
    ("fig4b", "apple", "fca", false, "map based on FCA"),
    (
        "fig4c",
        "apple",
        "q_fw",
        false,
        "map based on FCA and SDW_f",
    ),
    (
        "fig4d",
        "apple",
        "q_fsp",
        false,
        "map based on FCA, SDW_f and PAO (peduncle along +z)",
    ),
];

/// Runs `graspmap figures`.
pub(super) fn run(args: FiguresArgs, quiet: bool) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.out)?;
    let mut objects: Vec<(String, &str, PathBuf, bool)> = Vec::new();
    for (kind, shape) in [("apple", Shape::Apple), ("cube", Shape::Cube)] {
        let path = args.out.join(format!("generated_{kind}.ply"));
        write_generated(&path, shape, args.points)?;
        objects.push((format!("generated {kind}"), kind, path, false));
    }
    if let Some(p) = &args.apple {
        objects.push((
            format!("{} (scan)", super::picture::object_name(p)),
            "apple",
            p.clone(),
            true,
        ));
    }
    if let Some(p) = &args.cube {
        objects.push((
            format!("{} (scan)", super::picture::object_name(p)),
            "cube",
            p.clone(),
            true,
        ));
    }
    let mut captions = String::from("# graspmap figures\n\nThe paper's figure set (Eizicovits & Berman), made by `graspmap figures`.\n\n");
    for (label, kind, path, sampled) in &objects {
        let mut inputs = Inputs::new(path);
        inputs.backend = args.backend;
        if *sampled {
            inputs.load.sample = Some(args.points);
        }
        let prepared = graspmap::prepare(&inputs)?;
        let sampling = Sampling {
            directions: Directions::Fibonacci(args.directions),
            radii: vec![prepared.default_radius()],
            rolls: args.rolls,
        };
        let map = prepared.map(&sampling, &|_| {})?;
        let c = &prepared.cloud;
        for (fig, fig_kind, measure, cut, what) in FIGURES.iter().filter(|f| f.1 == *kind) {
            let scene =
                MapScene::from_map(&map, &c.points, &c.normals, measure, Aggregate::Max, 0)?;
            let stem = label
                .split_whitespace()
                .collect::<Vec<_>>()
                .join("_")
                .replace(['(', ')'], "");
            let file = format!("{fig}_{stem}.png");
            let options = RenderOptions {
                cut: *cut,
                size: (args.width, args.width * 3 / 4),
                title: format!("Fig. {} - {label}, {}", &fig[3..], measure.to_uppercase()),
                measure: measure.to_string(),
                ..Default::default()
            };
            render::render(&scene, &options, args.backend, None)?
                .save_png(&args.out.join(&file))?;
            let _ = writeln!(
                captions,
                "- `{file}`: Fig. {} ({fig_kind}) — {what}. {label}; {}, max over {} rolls{}; gripper jaw-100 (opening 100 mm); {} Fibonacci directions × {} rolls on one shell at R_max + 5 mm ({:.1} mm); μ = 0.5, δ = 1 mm; {} points.",
                &fig[3..],
                measure.to_uppercase(),
                args.rolls,
                if *cut { ", half cut" } else { "" },
                args.directions,
                args.rolls,
                prepared.default_radius() * 1000.0,
                c.points.len(),
            );
            if !quiet {
                println!("wrote {}", args.out.join(&file).display());
            }
        }
    }
    if args.apple.is_some() || args.cube.is_some() {
        captions += "\nScans: the YCB Object and Model Set (Calli et al. 2015), CC BY 4.0.\n";
    }
    let captions_path: &Path = &args.out.join("captions.md");
    graspmap::base::files::write_atomic(captions_path, captions.as_bytes())?;
    if !quiet {
        println!("wrote {}", captions_path.display());
    }
    Ok(())
}
