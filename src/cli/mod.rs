//! Command-line arguments and the dispatch to one file per subcommand.

mod batch;
mod bench;
mod best;
mod calibrate;
mod compare;
mod demo;
mod devices;
mod figures;
mod gen;
mod gripper;
mod info;
mod map;
mod options;
mod picture;
mod plan;
mod render;
mod scan;
mod score;
mod sweep;
mod validate;
mod view;

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use graspmap::cloud::LoadOptions;
use graspmap::Inputs;
use indicatif::{ProgressBar, ProgressStyle};

/// Graspability maps of two-finger parallel-jaw grasps from 3D point clouds.
#[derive(Debug, Parser)]
#[command(name = "graspmap", version, about, long_about = None)]
pub(crate) struct Cli {
    /// Print nothing but errors and warnings (no progress bar, no summary).
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
#[allow(
    clippy::large_enum_variant,
    reason = "one command is parsed once per run"
)]
pub(crate) enum Command {
    /// Score every pose on shells about the object and write DIR/map.csv and DIR/map.json.
    Map(map::MapArgs),
    /// Map many objects (files, folders, manifests) into one folder each; shards for Slurm arrays and Kubernetes Indexed Jobs; reruns skip finished objects.
    Batch(batch::BatchArgs),
    /// Score the poses listed in a CSV (px,py,pz,qx,qy,qz,qw) and write DIR/map.csv and DIR/map.json.
    Score(score::ScoreArgs),
    /// Describe a cloud: points, extents, centre of mass, R_max, normals.
    Info(info::InfoArgs),
    /// Simulate a depth camera: the single view of a mesh or cloud from --camera, as PLY or PCD.
    Scan(scan::ScanArgs),
    /// Write one of the project's generated objects (apple, cube, sphere, box) as a cloud file.
    Gen(gen::GenArgs),
    /// Generate an apple and a cube and map both into ./graspmap-demo/ (no argument needed).
    Demo(demo::DemoArgs),
    /// The best grasps of a scene: segment it into a table and objects, map each coarsely, refine, rank (SPEC §15).
    Plan(plan::PlanArgs),
    /// Show a gripper (preset or TOML) as TOML, list the presets, or import one from MJCF or URDF.
    Gripper(gripper::GripperArgs),
    /// Draw a map folder as a sphere heat-map picture (PNG), like the paper's figures.
    Render(render::RenderArgs),
    /// Write a map folder as one self-contained interactive HTML page: turn the sphere, switch measures, click a direction for the gripper at its best roll.
    View(view::ViewArgs),
    /// Make the paper's figure set (2a, 3a, 3b, 4b, 4c, 4d) with captions.md.
    Figures(figures::FiguresArgs),
    /// Score physical trials and report Eq. 6's Correlated(%) for the measures.
    Validate(validate::ValidateArgs),
    /// Fit a p_hold model (SPEC §16) from executed trials: graspmap-sim's trials.csv or picks.csv.
    Calibrate(calibrate::CalibrateArgs),
    /// Compare two maps on the same grid, or a map and an empirical map.
    Compare(compare::CompareArgs),
    /// The ranked best grasps of a map, as CSV, JSON and graspnet-style .npy.
    Best(best::BestArgs),
    /// One map per gripper variant and a summary table: compare and design grippers.
    GripperSweep(sweep::SweepArgs),
    /// List the wgpu adapters (GPUs and software adapters) with backend and type.
    Devices,
    /// Score one map on every available backend and print a timing table.
    Bench(bench::BenchArgs),
}

/// Runs the chosen subcommand.
pub(crate) fn dispatch(cli: Cli) -> anyhow::Result<()> {
    let quiet = cli.quiet;
    match cli.command {
        Command::Map(a) => map::run(a, quiet),
        Command::Score(a) => score::run(a, quiet),
        Command::Batch(a) => batch::run(a, quiet),
        Command::Info(a) => info::run(a),
        Command::Scan(a) => scan::run(a, quiet),
        Command::Gen(a) => gen::run(a, quiet),
        Command::Demo(a) => demo::run(a, quiet),
        Command::Gripper(a) => gripper::run(a, quiet),
        Command::Plan(a) => plan::run(a, quiet),
        Command::Devices => devices::run(),
        Command::Render(a) => render::run(a, quiet),
        Command::View(a) => view::run(a, quiet),
        Command::Figures(a) => figures::run(a, quiet),
        Command::Validate(a) => validate::run(a, quiet),
        Command::Calibrate(a) => calibrate::run(a, quiet),
        Command::Compare(a) => compare::run(a, quiet),
        Command::Best(a) => best::run(a, quiet),
        Command::GripperSweep(a) => sweep::run(a, quiet),
        Command::Bench(a) => bench::run(a),
    }
}

pub(crate) use graspmap::poses::parse_vec3;

/// The value parser of a library enum chosen by name: its names, with their help, are the
/// flag's possible values.
pub(crate) fn named<T: graspmap::base::names::Named + Clone + Send + Sync>(
) -> impl clap::builder::TypedValueParser<Value = T> {
    use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
    PossibleValuesParser::new(
        T::CHOICES
            .iter()
            .map(|(_, name, help)| PossibleValue::new(*name).help(*help)),
    )
    .map(|s| T::from_name(&s).expect("clap admits only listed names"))
}

/// The object's file and how it is read (shared by every command that reads a cloud).
#[derive(Debug, Clone, Args)]
pub(crate) struct CloudArgs {
    /// The object: .ply, .xyz/.txt/.csv, .pcd, .obj or .stl.
    pub cloud: PathBuf,
    /// How it is read.
    #[command(flatten)]
    pub load: LoadArgs,
}

impl CloudArgs {
    /// The library's load options.
    pub(crate) fn load_options(&self) -> anyhow::Result<LoadOptions> {
        self.load.load_options()
    }
}

/// How a cloud file is read: the library's `Load` options.
#[derive(Debug, Clone)]
pub(crate) struct LoadArgs {
    /// The values given.
    pub values: Vec<(&'static str, String)>,
}
options::group_args!(
    LoadArgs,
    graspmap::options::group(graspmap::options::Group::Load)
);

impl LoadArgs {
    /// The library's load options.
    pub(crate) fn load_options(&self) -> anyhow::Result<LoadOptions> {
        let mut settings = graspmap::options::Settings::new("");
        options::apply(&mut settings, &self.values)?;
        Ok(settings.inputs.load)
    }
}

/// The scoring options `map` and `score` share (SPEC §9): the library's `Scoring` options.
#[derive(Debug, Clone)]
pub(crate) struct ScoringArgs {
    /// The values given.
    pub values: Vec<(&'static str, String)>,
}
options::group_args!(
    ScoringArgs,
    graspmap::options::group(graspmap::options::Group::Scoring)
);

/// The pose grid `map` and `batch` share (SPEC §3): the library's `Grid` options.
#[derive(Debug, Clone)]
pub(crate) struct GridArgs {
    /// The values given.
    pub values: Vec<(&'static str, String)>,
}
options::group_args!(
    GridArgs,
    graspmap::options::group(graspmap::options::Group::Grid)
);

impl GridArgs {
    /// The directions, the shells and the rolls.
    pub(crate) fn parse(
        &self,
    ) -> anyhow::Result<(
        graspmap::Directions,
        graspmap::map::pipeline::RadiusSpec,
        usize,
    )> {
        let mut settings = graspmap::options::Settings::new("");
        options::apply(&mut settings, &self.values)?;
        Ok((
            settings.directions(),
            settings.radius.clone(),
            settings.rolls,
        ))
    }
}

/// The library inputs of a cloud and scoring options.
pub(crate) fn inputs(cloud: &CloudArgs, s: &ScoringArgs) -> anyhow::Result<Inputs> {
    inputs_for(&cloud.cloud, &cloud.load, s)
}

/// The settings of the cloud `path`, read as `load` says, and scoring options.
pub(crate) fn settings_for(
    path: &std::path::Path,
    load: &LoadArgs,
    s: &ScoringArgs,
) -> anyhow::Result<graspmap::options::Settings> {
    let mut settings = graspmap::options::Settings::new(path);
    options::apply(&mut settings, &load.values)?;
    options::apply(&mut settings, &s.values)?;
    Ok(settings)
}

/// The library inputs of the cloud `path`, read as `load` says, and scoring options.
pub(crate) fn inputs_for(
    path: &std::path::Path,
    load: &LoadArgs,
    s: &ScoringArgs,
) -> anyhow::Result<Inputs> {
    Ok(settings_for(path, load, s)?.inputs())
}

/// Checks a `--measure` before any work: a known name, and a robust one only with
/// `--pose-noise`.
pub(crate) fn check_measure(measure: &str, inputs: &Inputs) -> anyhow::Result<()> {
    graspmap::map::measure_reader(measure)?;
    anyhow::ensure!(
        inputs.pose_noise.is_some() || !graspmap::map::ROBUST_COLUMNS.contains(&measure),
        "invalid --measure: {measure} is a mean over pose-noise samples (SPEC §11): give --pose-noise"
    );
    Ok(())
}

/// Checks an output file before any work: it ends in `.ext` and its folder exists (nothing
/// creates folders a file flag names, so that a mistyped path fails at once).
pub(crate) fn check_output_file(
    path: &std::path::Path,
    ext: &str,
    flag: &str,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        path.extension()
            .is_some_and(|e| e.eq_ignore_ascii_case(ext)),
        "invalid {flag}: {} must end in .{ext}",
        path.display()
    );
    let folder = path.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(folder) = folder {
        anyhow::ensure!(
            folder.is_dir(),
            "invalid {flag}: {}: the folder {} does not exist",
            path.display(),
            folder.display()
        );
    }
    Ok(())
}

/// Pose evaluations per pose: 1, plus the noise samples with --pose-noise.
pub(crate) fn evaluations_per_pose(inputs: &Inputs) -> f64 {
    1.0 + inputs.pose_noise.as_ref().map_or(0.0, |n| n.samples as f64)
}

/// Prints the cloud's warnings to stderr.
pub(crate) fn warn_all(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {}", with_flags(w));
    }
}

/// A library message with the options it names in backticks written as this command
/// line's flags (`` `camera_pixel` `` → `--camera-pixel`).
pub(crate) fn with_flags(text: &str) -> String {
    static FLAGS: std::sync::OnceLock<std::collections::HashSet<String>> =
        std::sync::OnceLock::new();
    let flags = FLAGS.get_or_init(|| {
        fn walk(c: &clap::Command, out: &mut std::collections::HashSet<String>) {
            for a in c.get_arguments() {
                if let Some(long) = a.get_long() {
                    out.insert(format!("--{long}"));
                }
            }
            for sub in c.get_subcommands() {
                walk(sub, out);
            }
        }
        let mut out = std::collections::HashSet::new();
        walk(&<Cli as clap::CommandFactory>::command(), &mut out);
        out
    });
    graspmap::error::with_flags(text, |f| flags.contains(f))
}

/// A progress bar over `total` items, hidden when quiet or when the work is short.
pub(crate) fn progress_bar(total: usize, work: f64, quiet: bool, what: &str) -> ProgressBar {
    const VISIBLE_WORK: f64 = 3e8;
    if quiet || work < VISIBLE_WORK {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} poses, {eta} left")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}

/// Writes the cloud with its normals when --normals-out asks (a .pcd with --pcd-data), and
/// the completed cloud when --completed-out asks.
pub(crate) fn write_clouds(
    s: &graspmap::options::Settings,
    prepared: &graspmap::Prepared,
) -> anyhow::Result<()> {
    if let Some(path) = &s.completed_out {
        prepared
            .write_completed(path)
            .with_context(|| "writing --completed-out")?;
    }
    write_normals(s, &prepared.cloud)
}

/// Writes `cloud` with its normals when --normals-out asks (a .pcd with --pcd-data).
pub(crate) fn write_normals(
    s: &graspmap::options::Settings,
    cloud: &graspmap::cloud::Cloud,
) -> anyhow::Result<()> {
    if let Some(path) = &s.normals_out {
        let format = match graspmap::cloud::CloudFormat::from_path(path)? {
            graspmap::cloud::CloudFormat::Pcd(_) => graspmap::cloud::CloudFormat::Pcd(s.pcd_data),
            other => other,
        };
        let bytes = graspmap::cloud::encode(&cloud.points, Some(&cloud.all_normals()), format);
        graspmap::base::files::write_atomic(path, &bytes)
            .with_context(|| "writing --normals-out")?;
    }
    Ok(())
}

/// Writes `map.csv` and `map.json` into `out` and, unless quiet, says what was scored and
/// written.
pub(crate) fn write_map(
    map: &mut graspmap::GraspMap,
    out: &std::path::Path,
    quiet: bool,
) -> anyhow::Result<()> {
    map.write(out)?;
    if !quiet {
        println!("{}", summary_line(map));
        println!(
            "wrote {} and {}",
            out.join("map.csv").display(),
            out.join("map.json").display()
        );
    }
    Ok(())
}

/// One line about a scored map: counts, time, engine.
pub(crate) fn summary_line(map: &graspmap::GraspMap) -> String {
    let counts: Vec<String> = map
        .counts()
        .iter()
        .filter(|(_, n)| **n > 0)
        .map(|(s, n)| format!("{} {n}", s.name()))
        .collect();
    let samples = map.info.noise.as_ref().map_or(String::new(), |n| {
        format!(" (and {} noise samples each)", n.noise_samples)
    });
    format!(
        "{}\nscored {} poses{samples} × {} points in {:.2} s on {} ({}): {}",
        map.notice,
        map.results.len(),
        map.info.points + map.info.obstacle_points,
        map.info.timings_s.score,
        map.info.backend,
        map.info.adapter,
        counts.join(", ")
    )
}

/// The command line `args` (the program's name first) run as the `graspmap` binary runs it:
/// its exit code (0 success, 1 failure; a usage error prints clap's message and exits the
/// process with 2). The binary's `main` and Python's `graspmap` command both call it.
pub(crate) fn run_cli<I, T>(args: I) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    quiet_broken_pipes();
    graspmap::gpu::quiet_window_system();
    match run(args) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {}", describe(&e));
            1
        }
    }
}

/// The error chain as one line, with the library's option names shown as the flags the
/// user typed (`invalid mu` → `invalid --mu`).
fn describe(e: &anyhow::Error) -> String {
    let mut text = format!("{e:#}");
    for cause in e.chain() {
        if let Some(graspmap::Error::Invalid { name, message }) = cause.downcast_ref() {
            let flagged = format!("invalid {}: {message}", graspmap::error::flag_name(name));
            text = text.replace(&cause.to_string(), &flagged);
        }
    }
    with_flags(&text)
}

fn run<I, T>(args: I) -> anyhow::Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    dispatch(Cli::parse_from(args))
}

/// `graspmap best DIR | head -1`: when the reader goes away, printing fails with a broken
/// pipe, and the standard library's print macros panic. That is no failure of ours: end
/// quietly with exit code 0, as `cat` and `ripgrep` do; every other panic keeps its message.
fn quiet_broken_pipes() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.contains("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(0);
        }
        default(info);
    }));
}
