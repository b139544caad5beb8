//! `graspmap gen`: the project's generated objects as cloud files.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use glam::Vec3;
use graspmap::cloud::generate::{generate, Shape};
use graspmap::cloud::{encode, CloudFormat, Encoding, PcdData};

/// Which generated object.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub(crate) enum ShapeName {
    /// An apple-like surface of revolution about +z, ~75 mm across, with a stem dimple.
    Apple,
    /// A 57.5 mm axis-aligned cube with 2 mm rounded edges.
    Cube,
    /// A sphere of --radius.
    Sphere,
    /// An axis-aligned box of --size.
    Box,
    /// An 80 × 80 × 40 mm box with a 60 × 60 × 30 mm cavity open towards +z.
    Tray,
}

/// A cloud file format to write.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub(crate) enum FormatName {
    /// PLY, binary little-endian.
    Ply,
    /// PLY, ascii.
    PlyAscii,
    /// PLY, binary big-endian.
    PlyBe,
    /// `x y z nx ny nz` text.
    Xyz,
    /// PCD, binary.
    Pcd,
    /// PCD, ascii.
    PcdAscii,
    /// PCD, LZF-compressed binary (DATA binary_compressed).
    PcdCompressed,
}

impl FormatName {
    fn format(self) -> CloudFormat {
        match self {
            FormatName::Ply => CloudFormat::Ply(Encoding::BinaryLe),
            FormatName::PlyAscii => CloudFormat::Ply(Encoding::Ascii),
            FormatName::PlyBe => CloudFormat::Ply(Encoding::BinaryBe),
            FormatName::Xyz => CloudFormat::Xyz,
            FormatName::Pcd => CloudFormat::Pcd(PcdData::Binary),
            FormatName::PcdAscii => CloudFormat::Pcd(PcdData::Ascii),
            FormatName::PcdCompressed => CloudFormat::Pcd(PcdData::BinaryCompressed),
        }
    }
}

/// Arguments of `graspmap gen`.
#[derive(Debug, Args)]
pub(crate) struct GenArgs {
    /// The object.
    #[arg(value_enum)]
    pub shape: ShapeName,
    /// About how many points.
    #[arg(long, default_value_t = 20000, value_name = "N")]
    pub points: usize,
    /// Gaussian position noise, standard deviation in metres per axis.
    #[arg(long, default_value_t = 0.0, value_name = "SIGMA")]
    pub noise: f32,
    /// Seed of the noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Sphere radius in metres.
    #[arg(long, default_value_t = 0.04)]
    pub radius: f32,
    /// Box sizes X,Y,Z in metres.
    #[arg(long, value_parser = super::parse_vec3, default_value = "0.06,0.04,0.1", value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub size: Vec3,
    /// File format [default: by the extension of --out; .ply is binary little-endian].
    #[arg(long, value_enum)]
    pub format: Option<FormatName>,
    /// Write the object's triangle mesh (binary PLY with faces) instead of points: an input for `scan` and `--sample`.
    #[arg(long)]
    pub mesh: bool,
    /// The file to write (.ply, .xyz, .pcd).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// The library shape for a name and its size options.
pub(super) fn shape(name: ShapeName, radius: f32, size: Vec3) -> anyhow::Result<Shape> {
    Ok(match name {
        ShapeName::Apple => Shape::Apple,
        ShapeName::Cube => Shape::Cube,
        ShapeName::Sphere => {
            anyhow::ensure!(
                radius.is_finite() && radius > 0.0,
                "invalid --radius: must be > 0, got {radius}"
            );
            Shape::Sphere(radius)
        }
        ShapeName::Box => {
            anyhow::ensure!(
                size.is_finite() && size.min_element() > 0.0,
                "invalid --size: every size must be > 0"
            );
            Shape::Box(size)
        }
        ShapeName::Tray => Shape::Tray,
    })
}

/// Runs `graspmap gen`.
pub(super) fn run(args: GenArgs, quiet: bool) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.points >= 2,
        "invalid --points: needs at least 2, got {}",
        args.points
    );
    anyhow::ensure!(
        args.noise.is_finite() && args.noise >= 0.0,
        "invalid --noise: must be ≥ 0"
    );
    let shape = shape(args.shape, args.radius, args.size)?;
    let format = match args.format {
        Some(f) => f.format(),
        None => CloudFormat::from_path(&args.out)?,
    };
    if args.mesh {
        anyhow::ensure!(
            matches!(format, CloudFormat::Ply(_)),
            "invalid --out: --mesh writes .ply"
        );
        let (vertices, faces) = graspmap::cloud::generate::mesh(shape);
        graspmap::base::files::write_atomic(
            &args.out,
            &graspmap::cloud::encode_mesh(&vertices, None, &faces),
        )?;
        if !quiet {
            println!(
                "wrote a mesh of {} vertices and {} triangles to {}",
                vertices.len(),
                faces.len(),
                args.out.display()
            );
        }
        return Ok(());
    }
    let (points, normals) = generate(shape, args.points, args.noise, args.seed);
    graspmap::base::files::write_atomic(&args.out, &encode(&points, Some(&normals), format))?;
    if !quiet {
        println!("wrote {} points to {}", points.len(), args.out.display());
    }
    Ok(())
}
