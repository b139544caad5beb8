//! Every option of the scoring commands, defined once (issue 19): its name (as Python
//! spells it; the command line's flag is `--` and the name with `-` for `_`), the name of
//! its value, its default, its one line of help, the commands that take it (by group) and
//! how its text is read. The command line builds its arguments from [`OPTIONS`] and Python
//! reads its keywords through [`Settings::set`], so both take the same values, the same
//! defaults and give the same messages. Adding an option is one entry here (and, where it
//! sets something new, one field of [`Settings`]).

use std::path::PathBuf;

use glam::Vec3;

use crate::base::names::Named;
use crate::cloud::{NormalsMode, PcdData, Units};
use crate::error::{Error, Result};
use crate::gripper::Gripper;
use crate::map::pipeline::{CameraSource, Completion, Inputs, RadiusSpec, ReachCone};
use crate::poses::{parse_vec3, Directions};
use crate::render::{picture, Aggregate, Colormap, PictureSpec, Projection};
use crate::score::{Backend, PoseNoise};

/// Which commands take an option.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// How the cloud file is read: every command that reads a cloud.
    Load,
    /// Scoring: `map`, `score`, `batch`, `validate`, `gripper-sweep` and Python's `map` and
    /// `Scorer.score`.
    Scoring,
    /// The pose grid: `map`, `batch` and Python's `map`.
    Grid,
    /// The picture: `map`, `render` and Python's `map`.
    Picture,
}

/// One option.
#[derive(Clone, Copy)]
pub struct OptionDef {
    /// The name, as Python spells it (`contact_depth`; the flag is `--contact-depth`).
    pub name: &'static str,
    /// Who takes it.
    pub group: Group,
    /// The name of its value in `--help` (`X,Y,Z`); `None` for a switch, which takes none.
    pub value_name: Option<&'static str>,
    /// The default, as text (shown by `--help`, and read like a given value).
    pub default: Option<&'static str>,
    /// The one line of help.
    pub help: &'static str,
    /// The values it takes, with a line of help each, when it is a choice.
    pub choices: &'static [(&'static str, &'static str)],
    /// Whether a value may start with `-` (a negative coordinate).
    pub negative: bool,
    /// Whether it may be given more than once (every value counts).
    pub repeated: bool,
    /// Another option it needs.
    pub requires: Option<&'static str>,
    /// Whether the interactive page takes it too (`graspmap view`, Python's `Map.to_html`).
    pub page: bool,
    set: fn(&mut Settings, &str) -> std::result::Result<(), String>,
}

impl std::fmt::Debug for OptionDef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OptionDef")
            .field("name", &self.name)
            .finish()
    }
}

impl OptionDef {
    /// The command line's flag: `--` and the name with `-` for `_`.
    pub fn flag(&self) -> String {
        format!("--{}", self.name.replace('_', "-"))
    }

    /// Whether it is a switch (no value: given or not).
    pub fn is_switch(&self) -> bool {
        self.value_name.is_none()
    }

    /// Checks `text` as a value of this option, with the message [`Settings::set`] gives.
    pub fn check(&self, text: &str) -> std::result::Result<(), String> {
        (self.set)(&mut Settings::new(""), text)
    }
}

/// Every option's value: the library's inputs, the grid, the picture and the outputs.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The scoring inputs (and how the cloud is read).
    pub inputs: Inputs,
    /// Directions on the Fibonacci sphere, unless `grid` is given.
    pub directions: usize,
    /// The direction grid given as `grid`.
    pub grid: Option<Directions>,
    /// Rolls per direction.
    pub rolls: usize,
    /// The shells.
    pub radius: RadiusSpec,
    /// Where the points are written with the normals used.
    pub normals_out: Option<PathBuf>,
    /// Where the object's points and those completion predicted are written (`label` 0 seen,
    /// 1 predicted).
    pub completed_out: Option<PathBuf>,
    /// The DATA section of a `.pcd` written by `normals_out`.
    pub pcd_data: PcdData,
    /// The picture.
    pub picture: PictureSpec,
    views: Option<Vec<(f32, f32)>>,
    view: (f32, f32),
    noise: Option<(f32, f32)>,
    noise_samples: usize,
}

impl Settings {
    /// Every option at its default, for the cloud file `cloud`.
    pub fn new(cloud: impl Into<PathBuf>) -> Self {
        let mut s = Settings {
            inputs: Inputs::new(cloud),
            directions: 0,
            grid: None,
            rolls: 0,
            radius: RadiusSpec::Default,
            normals_out: None,
            completed_out: None,
            pcd_data: PcdData::Binary,
            picture: PictureSpec::default(),
            views: None,
            view: (0.0, 0.0),
            noise: None,
            noise_samples: 0,
        };
        for o in OPTIONS {
            if let Some(d) = o.default {
                (o.set)(&mut s, d).expect("every default reads");
            }
        }
        s
    }

    /// Sets the option `name` from `text`, as the command line reads its flag; a bad value
    /// is an error naming the option (`` `mu` ``, the CLI's `--mu`), an unknown name too.
    pub fn set(&mut self, name: &str, text: &str) -> Result<()> {
        let o = option(name).ok_or_else(|| Error::invalid(name, "no such option"))?;
        (o.set)(self, text).map_err(|m| Error::invalid(name, m))
    }

    /// The scoring inputs, pose noise included.
    pub fn inputs(&self) -> Inputs {
        let mut i = self.inputs.clone();
        i.pose_noise = self.noise.map(|(t, deg)| PoseNoise {
            translation: t,
            rotation_deg: deg,
            samples: self.noise_samples,
            seed: i.load.seed,
        });
        i
    }

    /// The direction grid: `grid`, else the Fibonacci sphere of `directions`.
    pub fn directions(&self) -> Directions {
        self.grid.unwrap_or(Directions::Fibonacci(self.directions))
    }

    /// The picture, its views included.
    pub fn picture(&self) -> PictureSpec {
        let mut p = self.picture.clone();
        p.look.views = self.views.clone().unwrap_or_else(|| vec![self.view]);
        p
    }
}

/// The option called `name`.
pub fn option(name: &str) -> Option<&'static OptionDef> {
    OPTIONS.iter().find(|o| o.name == name)
}

/// The options of `group`, in `--help` order.
pub fn group(group: Group) -> impl Iterator<Item = &'static OptionDef> {
    OPTIONS.iter().filter(move |o| o.group == group)
}

/// The options the interactive page takes (its initial look: measure, aggregate, shell,
/// view, cut, colormap, background), in `--help` order.
pub fn page_options() -> impl Iterator<Item = &'static OptionDef> {
    OPTIONS.iter().filter(|o| o.page)
}

fn number(t: &str) -> std::result::Result<f32, String> {
    t.trim()
        .parse::<f32>()
        .ok()
        .filter(|v| !v.is_nan())
        .ok_or_else(|| format!("expected a number, got '{t}'"))
}

fn count(t: &str) -> std::result::Result<usize, String> {
    t.trim()
        .parse::<usize>()
        .map_err(|_| format!("expected a whole number ≥ 0, got '{t}'"))
}

fn seed(t: &str) -> std::result::Result<u64, String> {
    t.trim()
        .parse::<u64>()
        .map_err(|_| format!("expected a whole number ≥ 0, got '{t}'"))
}

fn switch(t: &str) -> std::result::Result<bool, String> {
    match t {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(format!("expected true or false, got '{t}'")),
    }
}

fn named<T: Named>(t: &str) -> std::result::Result<T, String> {
    T::from_name(t)
}

fn text_error(e: Error) -> String {
    match e {
        Error::Invalid { message, .. } => message,
        other => other.to_string(),
    }
}

fn vec3(t: &str) -> std::result::Result<Vec3, String> {
    parse_vec3(t)
}

macro_rules! choices {
    ($t:ty) => {
        &{
            const N: usize = <$t as Named>::CHOICES.len();
            const C: [(&str, &str); N] = {
                let mut out = [("", ""); N];
                let mut i = 0;
                while i < N {
                    out[i] = (<$t as Named>::CHOICES[i].1, <$t as Named>::CHOICES[i].2);
                    i += 1;
                }
                out
            };
            C
        }
    };
}

const fn def(
    name: &'static str,
    group: Group,
    value_name: Option<&'static str>,
    default: Option<&'static str>,
    help: &'static str,
    set: fn(&mut Settings, &str) -> std::result::Result<(), String>,
) -> OptionDef {
    OptionDef {
        name,
        group,
        value_name,
        default,
        help,
        choices: &[],
        negative: false,
        repeated: false,
        requires: None,
        page: false,
        set,
    }
}

const fn for_page(mut o: OptionDef) -> OptionDef {
    o.page = true;
    o
}

const fn negative(mut o: OptionDef) -> OptionDef {
    o.negative = true;
    o
}

const fn with_choices(
    mut o: OptionDef,
    choices: &'static [(&'static str, &'static str)],
) -> OptionDef {
    o.choices = choices;
    o
}

use Group::{Grid, Load, Picture, Scoring};

/// Every option, in `--help` order within each group.
pub static OPTIONS: &[OptionDef] = &[
    // How the cloud file is read.
    with_choices(
        def("units", Load, Some("UNITS"), Some("m"), "The file's length unit", |s, t| {
            s.inputs.load.units = named(t)?;
            Ok(())
        }),
        choices!(Units),
    ),
    def(
        "sample",
        Load,
        Some("N"),
        None,
        "Sample N area-weighted surface points of a mesh instead of using its vertices",
        |s, t| {
            s.inputs.load.sample = Some(count(t)?);
            Ok(())
        },
    ),
    def(
        "seed",
        Load,
        Some("SEED"),
        Some("0"),
        "Seed of --sample and of --pose-noise (the same seed gives the same points and samples)",
        |s, t| {
            s.inputs.load.seed = seed(t)?;
            Ok(())
        },
    ),
    with_choices(
        def(
            "normals",
            Load,
            Some("NORMALS"),
            Some("auto"),
            "Where normals come from: auto (the file's when it has them), file, or estimate",
            |s, t| {
                s.inputs.load.normals = named(t)?;
                Ok(())
            },
        ),
        choices!(NormalsMode),
    ),
    def(
        "knn",
        Load,
        Some("K"),
        Some("20"),
        "Neighbours used to estimate a normal (the point included)",
        |s, t| {
            let k = count(t)?;
            if k < 3 {
                return Err(format!("needs at least 3 neighbours, got {k}"));
            }
            s.inputs.load.knn = k;
            Ok(())
        },
    ),
    negative(def(
        "viewpoint",
        Load,
        Some("X,Y,Z"),
        None,
        "Turn estimated normals towards a sensor at X,Y,Z instead of away from the centre of mass",
        |s, t| {
            s.inputs.load.viewpoint = Some(vec3(t)?);
            Ok(())
        },
    )),
    negative(def(
        "com",
        Load,
        Some("X,Y,Z"),
        None,
        "Centre of mass X,Y,Z in metres [default: mesh volume centroid, else point centroid; plan: each object's from the hull of its points and their shadow, this one for the object whose points come nearest to it]",
        |s, t| {
            s.inputs.load.com = Some(vec3(t)?);
            Ok(())
        },
    )),
    // Scoring.
    def(
        "gripper",
        Scoring,
        Some("FILE.toml|PRESET"),
        Some("jaw-100"),
        "The gripper: a preset name (jaw-100, franka-hand, robotiq-2f-85, …: the gripper command lists them) or a TOML file (SPEC §2's six keys, or §14's palm and finger boxes)",
        |s, t| {
            s.inputs.gripper = Gripper::resolve(t).map_err(text_error)?;
            Ok(())
        },
    ),
    negative(def("mu", Scoring, Some("MU"), Some("0.5"), "Friction coefficient μ (> 0)", |s, t| {
        s.inputs.mu = number(t)?;
        Ok(())
    })),
    negative(def(
        "contact_depth",
        Scoring,
        Some("CONTACT_DEPTH"),
        Some("0.001"),
        "Contact patch depth δ in metres (0: the extreme points only)",
        |s, t| {
            s.inputs.contact_depth = number(t)?;
            Ok(())
        },
    )),
    negative(def(
        "peduncle",
        Scoring,
        Some("X,Y,Z"),
        Some("0,0,1"),
        "Peduncle axis u_p X,Y,Z (PAO and the roll reference)",
        |s, t| {
            s.inputs.peduncle = vec3(t)?;
            Ok(())
        },
    )),
    negative(def(
        "largest_feature",
        Scoring,
        Some("L"),
        None,
        "Largest object feature L in metres [default: 2 R_max]",
        |s, t| {
            s.inputs.largest_feature = Some(number(t)?);
            Ok(())
        },
    )),
    negative(def(
        "mass",
        Scoring,
        Some("KG"),
        None,
        "The object's mass in kg, for holding (SPEC §16) [default: --density × the volume of the closed mesh, else of the convex hull of the points (and their shadow on --plane)]",
        |s, t| {
            let m = number(t)?;
            if !(m.is_finite() && m > 0.0) {
                return Err(format!("must be a finite number of kilograms > 0, got {t}"));
            }
            s.inputs.mass = Some(m);
            Ok(())
        },
    )),
    negative(def(
        "density",
        Scoring,
        Some("KG_M3"),
        Some("500"),
        "kg/m³ times the object's volume, its mass when --mass is not given",
        |s, t| {
            let d = number(t)?;
            if !(d.is_finite() && d > 0.0) {
                return Err(format!("must be a finite number of kg/m³ > 0, got {t}"));
            }
            s.inputs.density = d;
            Ok(())
        },
    )),
    negative(def(
        "gravity",
        Scoring,
        Some("X,Y,Z"),
        None,
        "Gravity's direction in the cloud's frame, for holding [default: 0,0,-1; plan: minus the support plane's normal]",
        |s, t| {
            let g = vec3(t)?;
            if !(g.is_finite() && g.length() > 1e-9) {
                return Err(format!("must be a non-zero finite vector, got '{t}'"));
            }
            s.inputs.gravity = Some(g.normalize());
            Ok(())
        },
    )),
    def(
        "hold_model",
        Scoring,
        Some("FILE.json"),
        None,
        "The p_hold model (SPEC §16; graspmap calibrate fits one) [default: the shipped model, fitted on the shared YCB meshes and generated shapes]",
        |s, t| {
            s.inputs.hold_model = std::sync::Arc::new(
                crate::score::HoldModel::read(std::path::Path::new(t)).map_err(|e| e.to_string())?,
            );
            Ok(())
        },
    ),
    with_choices(
        def(
            "backend",
            Scoring,
            Some("BACKEND"),
            Some("auto"),
            "Scoring engine: auto (a real GPU when present, else the CPU), cpu or gpu",
            |s, t| {
                s.inputs.backend = named::<Backend>(t)?;
                Ok(())
            },
        ),
        choices!(Backend),
    ),
    def(
        "adapter",
        Scoring,
        Some("NAME"),
        None,
        "Use the GPU adapter whose name contains NAME (see `graspmap devices`)",
        |s, t| {
            s.inputs.adapter = Some(t.to_string());
            Ok(())
        },
    ),
    negative(def(
        "reach_cone",
        Scoring,
        Some("X,Y,Z,DEG"),
        None,
        "Poses whose wrist lies outside this cone (axis X,Y,Z from the centre of mass, half-angle DEG) are unreachable",
        |s, t| {
            s.inputs.reach_cone = Some(ReachCone::parse(t)?);
            Ok(())
        },
    )),
    negative(def(
        "plane",
        Scoring,
        Some("A,B,C,D"),
        None,
        "A support plane A·x + B·y + C·z + D = 0, (A,B,C) pointing away from the table: a pose whose palm or finger boxes reach below it is a collision (tested exactly, box against half-space)",
        |s, t| {
            s.inputs.plane = Some(crate::score::Plane::parse(t).map_err(text_error)?);
            Ok(())
        },
    )),
    def(
        "obstacles",
        Scoring,
        Some("CLOUD"),
        None,
        "An obstacle cloud (branches, a table): its points collide, never contact",
        |s, t| {
            s.inputs.obstacles = Some(t.into());
            Ok(())
        },
    ),
    def(
        "normals_out",
        Scoring,
        Some("FILE.ply|FILE.pcd"),
        None,
        "Also write the object's points (plan: the whole view's) with the normals used (.ply, .pcd or .xyz, by extension)",
        |s, t| {
            s.normals_out = Some(t.into());
            Ok(())
        },
    ),
    def(
        "completed_out",
        Scoring,
        Some("FILE.ply|FILE.pcd"),
        None,
        "Also write the object's points (plan: every object's) and the points --complete predicted, with a label field: 0 seen, 1 predicted (.ply or .pcd)",
        |s, t| {
            s.completed_out = Some(t.into());
            Ok(())
        },
    ),
    with_choices(
        def(
            "pcd_data",
            Scoring,
            Some("PCD_DATA"),
            Some("binary"),
            "The DATA section of a .pcd written by --normals-out",
            |s, t| {
                s.pcd_data = named(t)?;
                Ok(())
            },
        ),
        choices!(PcdData),
    ),
    OptionDef {
        repeated: true,
        ..negative(def(
            "camera",
            Scoring,
            Some("X,Y,Z|file"),
            None,
            "A camera that saw the cloud, X,Y,Z in the cloud's frame and units, or `file` (a PCD VIEWPOINT, or the camera comment `scan` writes into PLY); repeat for merged views. Poses reaching space no camera saw become `occluded`",
            |s, t| {
                s.inputs.cameras.push(CameraSource::parse(t)?);
                Ok(())
            },
        ))
    },
    def(
        "camera_pixel",
        Scoring,
        Some("RAD"),
        None,
        "Angular pixel of the cameras' depth images in radians [default: median point spacing / median distance to the camera]",
        |s, t| {
            s.inputs.camera_pixel = Some(number(t)?);
            Ok(())
        },
    ),
    negative(def(
        "occlusion_margin",
        Scoring,
        Some("M"),
        Some("0.002"),
        "How far behind the observed surface space counts as unseen, in metres",
        |s, t| {
            s.inputs.occlusion_margin = number(t)?;
            Ok(())
        },
    )),
    with_choices(
        def(
            "occlusion",
            Scoring,
            Some("OCCLUSION"),
            Some("bodies"),
            "What must lie in seen space: the finger bodies and palm (bodies), or also the closing sweep between each finger and its contact (strict)",
            |s, t| {
                s.inputs.strict_occlusion = match t {
                    "bodies" => false,
                    "strict" => true,
                    _ => return Err(format!("'{t}' is not one of bodies, strict")),
                };
                Ok(())
            },
        ),
        &[
            ("bodies", "Finger bodies and palm must lie in seen space"),
            ("strict", "The closing sweep too"),
        ],
    ),
    with_choices(
        def(
            "complete",
            Scoring,
            Some("COMPLETE"),
            None,
            "Complete the unseen side of an object on a support plane (SPEC §10) [default: none; plan: auto when it finds a plane]",
            |s, t| {
                s.inputs.complete = Some(named(t)?);
                Ok(())
            },
        ),
        choices!(Completion),
    ),
    negative(def(
        "pose_noise",
        Scoring,
        Some("T,DEG"),
        None,
        "Pose error of the robot: σ of the wrist translation in metres and of its rotation in degrees (e.g. 0.005,3). Each pose's --noise-samples perturbations are scored too and map.csv gains p_ok, p_fc, fca_mean, q_fs_mean, q_fsp_mean (SPEC §11)",
        |s, t| {
            s.noise = Some(PoseNoise::parse(t)?);
            Ok(())
        },
    )),
    OptionDef {
        requires: Some("pose_noise"),
        ..def(
            "noise_samples",
            Scoring,
            Some("S"),
            Some("32"),
            "Noise samples per pose, with --pose-noise (the same perturbations for every pose, drawn from --seed)",
            |s, t| {
                s.noise_samples = count(t)?;
                Ok(())
            },
        )
    },
    // The pose grid.
    def("directions", Grid, Some("K"), Some("4096"), "Directions on the Fibonacci sphere", |s, t| {
        s.directions = count(t)?;
        Ok(())
    }),
    def(
        "grid",
        Grid,
        Some("SPEC"),
        None,
        "Direction grid instead of --directions: fibonacci:K or latlong:NLAT,NLON",
        |s, t| {
            s.grid = Some(Directions::parse(t).map_err(text_error)?);
            Ok(())
        },
    ),
    def("rolls", Grid, Some("M"), Some("16"), "Rolls per direction (ψ = mπ/M)", |s, t| {
        s.rolls = count(t)?;
        Ok(())
    }),
    negative(def(
        "radius",
        Grid,
        Some("R[,R…]|auto[:STEP]"),
        None,
        "Shell radii about the centre of mass in metres, comma-separated, or auto[:STEP] (approach until contact, shells every STEP, default 0.005) [default: R_max + 0.005]",
        |s, t| {
            s.radius = RadiusSpec::parse(t)?;
            Ok(())
        },
    )),
    // The picture.
    for_page(def(
        "measure",
        Picture,
        Some("MEASURE"),
        Some("q_fs"),
        "The measure drawn: fca, sd, sdw, sdl, pao, q_fs, q_fsp, q_fw, fc, mu_min, width, theta_max (and held, stable of an empirical map folder, as graspmap-sim writes it)",
        |s, t| {
            s.picture.measure = t.to_string();
            Ok(())
        },
    )),
    for_page(def(
        "aggregate",
        Picture,
        Some("AGGREGATE"),
        Some("max"),
        "How the rolls of a direction become one value: max, mean (non-ok rolls count 0) or roll:M",
        |s, t| {
            s.picture.aggregate = Aggregate::parse(t)?;
            Ok(())
        },
    )),
    for_page(def("shell", Picture, Some("SHELL"), Some("0"), "The shell drawn, for multi-shell maps", |s, t| {
        s.picture.shell = t
            .trim()
            .parse()
            .map_err(|_| format!("expected a whole number, got '{t}'"))?;
        Ok(())
    })),
    for_page(negative(def(
        "view",
        Picture,
        Some("AZ,EL"),
        Some("30,20"),
        "Camera azimuth and elevation in degrees (0,0 looks along +y: +x right, +z up)",
        |s, t| {
            s.view = picture::parse_view(t).map_err(text_error)?;
            Ok(())
        },
    ))),
    negative(def(
        "views",
        Picture,
        Some("AZ,EL;…"),
        None,
        "A row of views instead of --view: \"AZ,EL;AZ,EL;…\"",
        |s, t| {
            s.views = Some(picture::parse_views(t).map_err(text_error)?);
            Ok(())
        },
    )),
    for_page(def(
        "cut",
        Picture,
        None,
        None,
        "Remove the half of the sphere facing the camera, showing the object inside",
        |s, t| {
            s.picture.look.cut = switch(t)?;
            Ok(())
        },
    )),
    for_page(with_choices(
        def("colormap", Picture, Some("COLORMAP"), Some("viridis"), "The colormap over [0, 1]", |s, t| {
            s.picture.look.colormap = named::<Colormap>(t)?;
            Ok(())
        }),
        choices!(Colormap),
    )),
    def("size", Picture, Some("W,H"), Some("1024,768"), "Picture size in pixels", |s, t| {
        s.picture.look.size = picture::parse_size(t).map_err(text_error)?;
        Ok(())
    }),
    for_page(def(
        "background",
        Picture,
        Some("BACKGROUND"),
        Some("white"),
        "Background: white, black, gray or R,G,B (0–255)",
        |s, t| {
            s.picture.look.background = picture::parse_background(t).map_err(text_error)?;
            Ok(())
        },
    )),
    with_choices(
        def(
            "projection",
            Picture,
            Some("PROJECTION"),
            Some("sphere"),
            "Sphere views, or the whole map flat: equirect or mollweide",
            |s, t| {
                s.picture.look.projection = named::<Projection>(t)?;
                Ok(())
            },
        ),
        choices!(Projection),
    ),
    def(
        "ply",
        Picture,
        Some("FILE.ply"),
        None,
        "Also write the map sphere and the object as a vertex-coloured PLY",
        |s, t| {
            s.picture.ply = Some(t.into());
            Ok(())
        },
    ),
    def(
        "glb",
        Picture,
        Some("FILE.glb"),
        None,
        "Also write the map sphere (coloured as the picture), the object's points and the gripper's boxes at the best ok pose (with render's gripper-at, at that pose) as glTF 2.0 binary, for Blender, three.js and trimesh",
        |s, t| {
            s.picture.glb = Some(t.into());
            Ok(())
        },
    ),
    def(
        "html",
        Picture,
        Some("FILE.html"),
        None,
        "Also write the map as one self-contained interactive page (turn the sphere, switch measures, click a direction for the gripper at its best roll and its row), as graspmap view does",
        |s, t| {
            s.picture.html = Some(t.into());
            Ok(())
        },
    ),
];
