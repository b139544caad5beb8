//! Command-line arguments and the dispatch to one file per subcommand.

mod batch;
mod bench;
mod best;
mod compare;
mod demo;
mod devices;
mod figures;
mod gen;
mod gripper;
mod info;
mod map;
mod picture;
mod render;
mod scan;
mod score;
mod sweep;
mod validate;

use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use glam::Vec3;
use graspmap::cloud::{LoadOptions, NormalsMode, Units};
use graspmap::{Backend, Gripper, Inputs};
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
    /// Print a gripper preset or TOML file as TOML.
    Gripper(gripper::GripperArgs),
    /// Draw a map folder as a sphere heat-map picture (PNG), like the paper's figures.
    Render(render::RenderArgs),
    /// Make the paper's figure set (2a, 3a, 3b, 4b, 4c, 4d) with captions.md.
    Figures(figures::FiguresArgs),
    /// Score physical trials and report Eq. 6's Correlated(%) for the measures.
    Validate(validate::ValidateArgs),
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
        Command::Gripper(a) => gripper::run(a),
        Command::Devices => devices::run(),
        Command::Render(a) => render::run(a, quiet),
        Command::Figures(a) => figures::run(a, quiet),
        Command::Validate(a) => validate::run(a, quiet),
        Command::Compare(a) => compare::run(a, quiet),
        Command::Best(a) => best::run(a, quiet),
        Command::GripperSweep(a) => sweep::run(a, quiet),
        Command::Bench(a) => bench::run(a),
    }
}

pub(crate) use graspmap::poses::parse_vec3;

/// The value parser of a library enum chosen by name: its names, with their help, are the
/// flag's possible values.
pub(crate) fn named<T: graspmap::names::Named + Clone + Send + Sync>(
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

/// How a cloud file is read.
#[derive(Debug, Clone, Args)]
pub(crate) struct LoadArgs {
    /// The file's length unit.
    #[arg(long, value_parser = named::<Units>(), default_value = "m")]
    pub units: Units,
    /// Sample N area-weighted surface points of a mesh instead of using its vertices.
    #[arg(long, value_name = "N")]
    pub sample: Option<usize>,
    /// Seed of --sample and of --pose-noise (the same seed gives the same points and samples).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Where normals come from: auto (the file's when it has them), file, or estimate.
    #[arg(long, value_parser = named::<NormalsMode>(), default_value = "auto")]
    pub normals: NormalsMode,
    /// Neighbours used to estimate a normal (the point included).
    #[arg(long, default_value_t = 20, value_name = "K")]
    pub knn: usize,
    /// Turn estimated normals towards a sensor at X,Y,Z instead of away from the centre of mass.
    #[arg(long, value_parser = parse_vec3, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub viewpoint: Option<Vec3>,
    /// Centre of mass X,Y,Z in metres [default: mesh volume centroid, else point centroid].
    #[arg(long, value_parser = parse_vec3, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub com: Option<Vec3>,
}

impl LoadArgs {
    /// The library's load options.
    pub(crate) fn load_options(&self) -> anyhow::Result<LoadOptions> {
        anyhow::ensure!(
            self.knn >= 3,
            "invalid --knn: needs at least 3 neighbours, got {}",
            self.knn
        );
        Ok(LoadOptions {
            units: self.units,
            sample: self.sample,
            seed: self.seed,
            normals: self.normals,
            knn: self.knn,
            viewpoint: self.viewpoint,
            com: self.com,
        })
    }
}

/// The scoring options `map` and `score` share (SPEC §9).
#[derive(Debug, Clone, Args)]
pub(crate) struct ScoringArgs {
    /// The gripper: a preset name (jaw-100) or a TOML file with SPEC §2's keys.
    #[arg(long, default_value = "jaw-100", value_name = "FILE.toml|PRESET")]
    pub gripper: String,
    /// Friction coefficient μ (> 0).
    #[arg(long, default_value_t = 0.5, allow_hyphen_values = true)]
    pub mu: f32,
    /// Contact patch depth δ in metres (0: the extreme points only).
    #[arg(long, default_value_t = 0.001, allow_hyphen_values = true)]
    pub contact_depth: f32,
    /// Peduncle axis u_p X,Y,Z (PAO and the roll reference).
    #[arg(long, value_parser = parse_vec3, default_value = "0,0,1", value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub peduncle: Vec3,
    /// Largest object feature L in metres [default: 2 R_max].
    #[arg(long, value_name = "L", allow_hyphen_values = true)]
    pub largest_feature: Option<f32>,
    /// Scoring engine: auto (a real GPU when present, else the CPU), cpu or gpu.
    #[arg(long, value_parser = named::<Backend>(), default_value = "auto")]
    pub backend: Backend,
    /// Use the GPU adapter whose name contains NAME (see `graspmap devices`).
    #[arg(long, value_name = "NAME")]
    pub adapter: Option<String>,
    /// Poses whose wrist lies outside this cone (axis X,Y,Z from the centre of mass, half-angle DEG) are unreachable.
    #[arg(long, value_name = "X,Y,Z,DEG", value_parser = graspmap::pipeline::ReachCone::parse, allow_hyphen_values = true)]
    pub reach_cone: Option<graspmap::pipeline::ReachCone>,
    /// An obstacle cloud (branches, a table): its points collide, never contact.
    #[arg(long, value_name = "CLOUD")]
    pub obstacles: Option<PathBuf>,
    /// Also write the object's points with the normals used (.ply, .pcd or .xyz, by extension).
    #[arg(long, value_name = "FILE.ply|FILE.pcd")]
    pub normals_out: Option<PathBuf>,
    /// The DATA section of a .pcd written by --normals-out.
    #[arg(long, value_parser = named::<graspmap::cloud::PcdData>(), default_value = "binary")]
    pub pcd_data: graspmap::cloud::PcdData,
    /// A camera that saw the cloud, X,Y,Z in the cloud's frame and units, or `file` (a PCD VIEWPOINT, or the camera comment `scan` writes into PLY); repeat for merged views. Poses reaching space no camera saw become `occluded`.
    #[arg(long, value_name = "X,Y,Z|file", value_parser = graspmap::pipeline::CameraSource::parse, allow_hyphen_values = true)]
    pub camera: Vec<graspmap::pipeline::CameraSource>,
    /// Angular pixel of the cameras' depth images in radians [default: median point spacing / median distance to the camera].
    #[arg(long, value_name = "RAD")]
    pub camera_pixel: Option<f32>,
    /// How far behind the observed surface space counts as unseen, in metres.
    #[arg(long, default_value_t = graspmap::pipeline::DEFAULT_OCCLUSION_MARGIN, value_name = "M", allow_hyphen_values = true)]
    pub occlusion_margin: f32,
    /// What must lie in seen space: the finger bodies and palm (bodies), or also the closing sweep between each finger and its contact (strict).
    #[arg(long, value_enum, default_value = "bodies")]
    pub occlusion: OcclusionArg,
    /// Complete the unseen side: none, or mirror (the observed points mirrored through the plane of the centre of mass and the peduncle axis that faces the camera; Bohg et al. 2011).
    #[arg(long, value_enum, default_value = "none")]
    pub complete: CompleteArg,
    /// Pose error of the robot: σ of the wrist translation in metres and of its rotation in degrees (e.g. 0.005,3). Each pose's --noise-samples perturbations are scored too and map.csv gains p_ok, p_fc, fca_mean, q_fs_mean, q_fsp_mean (SPEC §11).
    #[arg(long, value_name = "T,DEG", value_parser = graspmap::score::PoseNoise::parse, allow_hyphen_values = true)]
    pub pose_noise: Option<(f32, f32)>,
    /// Noise samples per pose, with --pose-noise (the same perturbations for every pose, drawn from --seed).
    #[arg(long, default_value_t = graspmap::score::robust::DEFAULT_NOISE_SAMPLES, value_name = "S", requires = "pose_noise")]
    pub noise_samples: usize,
}

/// The pose grid `map` and `batch` share (SPEC §3).
#[derive(Debug, Clone, Args)]
pub(crate) struct GridArgs {
    /// Directions on the Fibonacci sphere.
    #[arg(long, default_value_t = 4096, value_name = "K")]
    pub directions: usize,
    /// Direction grid instead of --directions: fibonacci:K or latlong:NLAT,NLON.
    #[arg(long, value_name = "SPEC")]
    pub grid: Option<String>,
    /// Rolls per direction (ψ = mπ/M).
    #[arg(long, default_value_t = 16, value_name = "M")]
    pub rolls: usize,
    /// Shell radii about the centre of mass in metres, comma-separated, or auto[:STEP] (approach until contact, shells every STEP, default 0.005) [default: R_max + 0.005].
    #[arg(long, value_name = "R[,R…]|auto[:STEP]", allow_hyphen_values = true)]
    pub radius: Option<String>,
}

impl GridArgs {
    /// The directions and the shells.
    pub(crate) fn parse(
        &self,
    ) -> anyhow::Result<(graspmap::Directions, graspmap::pipeline::RadiusSpec)> {
        let directions = match &self.grid {
            Some(spec) => graspmap::Directions::parse(spec)?,
            None => graspmap::Directions::Fibonacci(self.directions),
        };
        let radius = self
            .radius
            .as_deref()
            .map(graspmap::pipeline::RadiusSpec::parse)
            .transpose()
            .map_err(|e| anyhow::anyhow!("invalid --radius: {e}"))?
            .unwrap_or_default();
        Ok((directions, radius))
    }
}

/// `--occlusion`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum OcclusionArg {
    /// Finger bodies and palm must lie in seen space.
    Bodies,
    /// The closing sweep too.
    Strict,
}

/// `--complete`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum CompleteArg {
    /// No completion.
    None,
    /// Mirror completion.
    Mirror,
}

/// The library inputs of a cloud and scoring options.
pub(crate) fn inputs(cloud: &CloudArgs, s: &ScoringArgs) -> anyhow::Result<Inputs> {
    inputs_for(&cloud.cloud, &cloud.load, s)
}

/// The library inputs of the cloud `path`, read as `load` says, and scoring options.
pub(crate) fn inputs_for(
    path: &std::path::Path,
    load: &LoadArgs,
    s: &ScoringArgs,
) -> anyhow::Result<Inputs> {
    let cloud = load;
    let mut inputs = Inputs::new(path);
    inputs.load = cloud.load_options()?;
    inputs.gripper = Gripper::resolve(&s.gripper)?;
    inputs.mu = s.mu;
    inputs.contact_depth = s.contact_depth;
    inputs.peduncle = s.peduncle;
    inputs.largest_feature = s.largest_feature;
    inputs.backend = s.backend;
    inputs.adapter = s.adapter.clone();
    inputs.reach_cone = s.reach_cone;
    inputs.obstacles = s.obstacles.clone();
    inputs.cameras = s.camera.clone();
    inputs.camera_pixel = s.camera_pixel;
    inputs.occlusion_margin = s.occlusion_margin;
    inputs.strict_occlusion = s.occlusion == OcclusionArg::Strict;
    inputs.complete = match s.complete {
        CompleteArg::None => graspmap::pipeline::Completion::None,
        CompleteArg::Mirror => graspmap::pipeline::Completion::Mirror,
    };
    inputs.pose_noise = s.pose_noise.map(|(t, deg)| graspmap::score::PoseNoise {
        translation: t,
        rotation_deg: deg,
        samples: s.noise_samples,
        seed: cloud.seed,
    });
    Ok(inputs)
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

/// Pose evaluations per pose: 1, plus the noise samples with --pose-noise.
pub(crate) fn evaluations_per_pose(s: &ScoringArgs) -> f64 {
    1.0 + s.pose_noise.map_or(0.0, |_| s.noise_samples as f64)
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

/// Writes the cloud with its normals when --normals-out asks (a .pcd with --pcd-data).
pub(crate) fn write_normals(s: &ScoringArgs, cloud: &graspmap::Cloud) -> anyhow::Result<()> {
    if let Some(path) = &s.normals_out {
        let format = match graspmap::cloud::CloudFormat::from_path(path)? {
            graspmap::cloud::CloudFormat::Pcd(_) => graspmap::cloud::CloudFormat::Pcd(s.pcd_data),
            other => other,
        };
        let bytes = graspmap::cloud::encode(&cloud.points, Some(&cloud.normals), format);
        graspmap::map::write_atomic(path, &bytes).with_context(|| "writing --normals-out")?;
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
