//! `graspmap scan`: a simulated depth camera's single view of a mesh or a cloud.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use glam::Vec3;
use graspmap::cloud::scan::{scan_mesh, scan_points, DepthNoise, ScanCamera};
use graspmap::cloud::{CloudFormat, LoadOptions, Units};

/// Arguments of `graspmap scan`.
#[derive(Debug, Args)]
pub(crate) struct ScanArgs {
    /// The object: a mesh (.ply with faces, .obj, .stl) is rendered by its triangles, a cloud by its points as small discs.
    #[arg(required_unless_present = "scene")]
    pub input: Option<PathBuf>,
    /// A scene instead (SPEC §15): a TOML of [[object]] meshes (mesh, position, quaternion or rpy, units, scale) on a [table] (height, size, center); the view's points carry a label (0 table, k object k): a PLY property, a PCD field.
    #[arg(long, value_name = "SCENE.toml", conflicts_with = "input")]
    pub scene: Option<PathBuf>,
    /// The input's length unit (the output is in metres).
    #[arg(long, value_parser = super::named::<Units>(), default_value = "m")]
    pub units: Units,
    /// The camera centre X,Y,Z in metres.
    #[arg(long, value_name = "X,Y,Z", value_parser = super::parse_vec3, allow_hyphen_values = true)]
    pub camera: Vec3,
    /// The point the camera looks at [default: the object's centre of mass].
    #[arg(long, value_name = "X,Y,Z", value_parser = super::parse_vec3, allow_hyphen_values = true)]
    pub look_at: Option<Vec3>,
    /// Image size W,H in pixels.
    #[arg(long, value_name = "W,H", default_value = "640,480", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Horizontal field of view in degrees (58: a RealSense D435).
    #[arg(long, value_name = "DEG", default_value_t = 58.0)]
    pub fov: f32,
    /// Depth noise: a standard deviation in metres along each ray, kinect (σ(z) = 0.0012 + 0.0019 (z − 0.4)², Nguyen et al. 2012), or dex (DexNet's as GIGA applies it: the depth image times one Gamma(1000, 1/1000) factor, then with probability ½ a smooth field of σ 5 mm drawn on a quarter-resolution grid).
    #[arg(long, value_name = "SIGMA|kinect|dex", default_value = "0", value_parser = DepthNoise::parse)]
    pub noise: DepthNoise,
    /// Keep only the pixels whose depth along the optical axis lies from NEAR to FAR metres (a camera's clipping planes) [all].
    #[arg(long, value_name = "NEAR,FAR", value_parser = parse_range)]
    pub range: Option<(f32, f32)>,
    /// Seed of the noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write the points and the camera only, as a depth camera gives them: no normals, no labels (plan then estimates the normals and segments the scene itself).
    #[arg(long)]
    pub points_only: bool,
    /// The single view to write: .ply (camera in a comment line) or .pcd (camera in VIEWPOINT).
    #[arg(long, value_name = "FILE.ply|FILE.pcd")]
    pub out: PathBuf,
}

fn parse_range(s: &str) -> Result<(f32, f32), String> {
    match s
        .split_once(',')
        .map(|(a, b)| (a.trim().parse::<f32>(), b.trim().parse::<f32>()))
    {
        Some((Ok(near), Ok(far)))
            if near.is_finite() && far.is_finite() && 0.0 <= near && near < far =>
        {
            Ok((near, far))
        }
        _ => Err(format!("'{s}' is not NEAR,FAR (metres, 0 ≤ NEAR < FAR)")),
    }
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    match s
        .split_once(',')
        .map(|(a, b)| (a.trim().parse::<u32>(), b.trim().parse::<u32>()))
    {
        Some((Ok(w), Ok(h))) if w > 0 && h > 0 => Ok((w, h)),
        _ => Err(format!("'{s}' is not W,H (two whole numbers > 0)")),
    }
}

/// Runs `graspmap scan`.
pub(super) fn run(args: ScanArgs, quiet: bool) -> anyhow::Result<()> {
    let format = CloudFormat::from_path(&args.out)?;
    anyhow::ensure!(
        !matches!(format, CloudFormat::Xyz),
        "invalid --out: write .ply or .pcd, which record the camera"
    );
    if let Some(scene) = &args.scene {
        return scan_scene(&args, scene, format, quiet);
    }
    let input = args
        .input
        .clone()
        .expect("clap asks for an input or --scene");
    let cloud = graspmap::cloud::load(
        &input,
        &LoadOptions {
            units: args.units,
            ..Default::default()
        },
    )?;
    let mut camera = ScanCamera::new(args.camera, args.look_at.unwrap_or(cloud.com));
    camera.size = args.size;
    camera.fov_deg = args.fov;
    camera.noise = args.noise;
    camera.range = args.range;
    camera.seed = args.seed;
    let raw = graspmap::cloud::read_raw(&input)?;
    let scale = if args.units == Units::Mm { 0.001 } else { 1.0 };
    let (points, normals) = if raw.faces.is_empty() {
        scan_points(
            &cloud.points,
            &cloud.normals,
            graspmap::cloud::median_spacing(&cloud.points),
            &camera,
        )?
    } else {
        let vertices: Vec<Vec3> = raw.positions.iter().map(|p| *p * scale).collect();
        scan_mesh(&vertices, &raw.faces, &camera)?
    };
    anyhow::ensure!(
        !points.is_empty(),
        "the camera at {} sees nothing of {}",
        args.camera,
        input.display()
    );
    let normals = (!args.points_only).then_some(&normals[..]);
    let bytes = graspmap::cloud::encode_view(&points, normals, format, Some(args.camera));
    graspmap::base::files::write_atomic(&args.out, &bytes)
        .with_context(|| format!("writing {}", args.out.display()))?;
    if !quiet {
        println!(
            "wrote {} points seen from {} to {}",
            points.len(),
            args.camera,
            args.out.display()
        );
    }
    Ok(())
}

/// `scan --scene`: the labelled view of a scene file, as binary PLY.
fn scan_scene(
    args: &ScanArgs,
    scene: &std::path::Path,
    format: CloudFormat,
    quiet: bool,
) -> anyhow::Result<()> {
    let (vertices, faces, labels) = graspmap::cloud::scan::load_scene(scene)?;
    let centre = vertices.iter().sum::<Vec3>() / vertices.len().max(1) as f32;
    let mut camera = ScanCamera::new(args.camera, args.look_at.unwrap_or(centre));
    camera.size = args.size;
    camera.fov_deg = args.fov;
    camera.noise = args.noise;
    camera.range = args.range;
    camera.seed = args.seed;
    let (points, normals, point_labels) =
        graspmap::cloud::scan::scan_mesh_labelled(&vertices, &faces, &labels, &camera)?;
    anyhow::ensure!(
        !points.is_empty(),
        "the camera at {} sees nothing of {}",
        args.camera,
        scene.display()
    );
    let bytes = if args.points_only {
        graspmap::cloud::encode_view(&points, None, format, Some(args.camera))
    } else {
        graspmap::cloud::encode_labelled(&points, &normals, &point_labels, format, args.camera)
    };
    graspmap::base::files::write_atomic(&args.out, &bytes)
        .with_context(|| format!("writing {}", args.out.display()))?;
    if !quiet {
        let objects = point_labels.iter().filter(|l| **l > 0).count();
        println!(
            "wrote {} points ({} on objects) seen from {} to {}",
            points.len(),
            objects,
            args.camera,
            args.out.display()
        );
    }
    Ok(())
}
