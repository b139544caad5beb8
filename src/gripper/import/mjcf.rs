//! MJCF: bodies, joints and the colliding geoms, defaults and classes resolved.

use super::*;
use roxmltree::{Document, Node};

/// Attributes of one default class, for geoms and joints, after its parents'.
#[derive(Clone, Debug, Default)]
struct Defaults {
    geom: HashMap<String, String>,
    joint: HashMap<String, String>,
}

struct Ctx<'a> {
    file: &'a Path,
    classes: HashMap<String, Defaults>,
    radians: bool,
    meshes: HashMap<String, (PathBuf, DVec3)>,
    joints: &'a HashMap<String, f64>,
    used: &'a mut Vec<String>,
}

fn read_defaults(n: Node<'_, '_>, parent: &Defaults, out: &mut HashMap<String, Defaults>) {
    let mut mine = parent.clone();
    for c in n.children().filter(|c| c.is_element()) {
        let target = match c.tag_name().name() {
            "geom" => &mut mine.geom,
            "joint" => &mut mine.joint,
            _ => continue,
        };
        for a in c.attributes() {
            target.insert(a.name().to_string(), a.value().to_string());
        }
    }
    let name = n.attribute("class").unwrap_or("main").to_string();
    for c in n.children().filter(|c| c.has_tag_name("default")) {
        read_defaults(c, &mine, out);
    }
    out.insert(name, mine);
}

impl Ctx<'_> {
    fn angle(&self, v: f64) -> f64 {
        if self.radians {
            v
        } else {
            v.to_radians()
        }
    }

    /// An element's orientation (quat, axisangle, euler, xyaxes, zaxis).
    fn orientation(
        &self,
        doc: &Document<'_>,
        n: Node<'_, '_>,
        attr: &dyn Fn(&str) -> Option<String>,
    ) -> Result<DQuat> {
        let at = line(doc, n);
        if let Some(q) = attr("quat") {
            let v = numbers(self.file, &at, &q, 4)?;
            let q = DQuat::from_xyzw(v[1], v[2], v[3], v[0]);
            if q.length() < 1e-12 {
                return Err(bad(self.file, at, "quat is zero"));
            }
            return Ok(q.normalize());
        }
        if let Some(a) = attr("axisangle") {
            let v = numbers(self.file, &at, &a, 4)?;
            let axis = DVec3::new(v[0], v[1], v[2]);
            if axis.length() < 1e-12 {
                return Err(bad(self.file, at, "axisangle's axis is zero"));
            }
            return Ok(DQuat::from_axis_angle(axis.normalize(), self.angle(v[3])));
        }
        if let Some(e) = attr("euler") {
            let v = numbers(self.file, &at, &e, 3)?;
            // MuJoCo's default eulerseq "xyz": rotations about the moving axes.
            return Ok(DQuat::from_rotation_x(self.angle(v[0]))
                * DQuat::from_rotation_y(self.angle(v[1]))
                * DQuat::from_rotation_z(self.angle(v[2])));
        }
        if let Some(x) = attr("xyaxes") {
            let v = numbers(self.file, &at, &x, 6)?;
            let a = DVec3::new(v[0], v[1], v[2]).normalize();
            let b = DVec3::new(v[3], v[4], v[5]);
            let b = (b - b.dot(a) * a).normalize();
            return Ok(DQuat::from_mat3(&DMat3::from_cols(a, b, a.cross(b))));
        }
        if let Some(z) = attr("zaxis") {
            let v = vec3(self.file, &at, &z)?;
            return Ok(DQuat::from_rotation_arc(DVec3::Z, v.normalize()));
        }
        Ok(DQuat::IDENTITY)
    }

    fn geom(
        &self,
        doc: &Document<'_>,
        n: Node<'_, '_>,
        class: &str,
        index: usize,
        body: &str,
    ) -> Result<Option<Geom>> {
        let at = line(doc, n);
        let class = n.attribute("class").unwrap_or(class);
        let defaults = self
            .classes
            .get(class)
            .ok_or_else(|| bad(self.file, &at, format!("unknown class '{class}'")))?;
        let attr = |k: &str| {
            n.attribute(k)
                .map(str::to_string)
                .or_else(|| defaults.geom.get(k).cloned())
        };
        let int = |k: &str| -> Result<i64> {
            match attr(k) {
                None => Ok(1),
                Some(v) => v
                    .trim()
                    .parse()
                    .map_err(|_| bad(self.file, &at, format!("{k} '{v}' is not an integer"))),
            }
        };
        if int("contype")? == 0 && int("conaffinity")? == 0 {
            return Ok(None);
        }
        let kind = attr("type").unwrap_or_else(|| "sphere".into());
        let size = match attr("size") {
            Some(s) => numbers(self.file, &at, &s, 1)?,
            None => vec![],
        };
        let s = |i: usize| size.get(i).copied();
        let need = |i: usize| {
            s(i).ok_or_else(|| {
                bad(
                    self.file,
                    &at,
                    format!("a {kind} geom needs {} size values", i + 1),
                )
            })
        };
        let mut pose = Pose {
            p: match attr("pos") {
                Some(p) => vec3(self.file, &at, &p)?,
                None => DVec3::ZERO,
            },
            q: self.orientation(doc, n, &attr)?,
        };
        let mut half_length = None;
        if let Some(ft) = attr("fromto") {
            let v = numbers(self.file, &at, &ft, 6)?;
            let (a, b) = (DVec3::new(v[0], v[1], v[2]), DVec3::new(v[3], v[4], v[5]));
            let d = b - a;
            if d.length() < 1e-12 {
                return Err(bad(self.file, &at, "fromto's two points coincide"));
            }
            pose = Pose {
                p: (a + b) * 0.5,
                q: DQuat::from_rotation_arc(DVec3::Z, d.normalize()),
            };
            half_length = Some(d.length() / 2.0);
        }
        let solid = match kind.as_str() {
            "box" => Solid::Box(DVec3::new(need(0)?, need(1)?, need(2)?)),
            "sphere" => Solid::Box(DVec3::splat(need(0)?)),
            "ellipsoid" => Solid::Box(DVec3::new(need(0)?, need(1)?, need(2)?)),
            "capsule" => {
                let r = need(0)?;
                let h = match half_length {
                    Some(h) => h,
                    None => need(1)?,
                };
                Solid::Box(DVec3::new(r, r, h + r))
            }
            "cylinder" => {
                let r = need(0)?;
                let h = match half_length {
                    Some(h) => h,
                    None => need(1)?,
                };
                Solid::Box(DVec3::new(r, r, h))
            }
            "mesh" => {
                let m = attr("mesh").ok_or_else(|| bad(self.file, &at, "a mesh geom without mesh="))?;
                let (path, scale) = self.meshes.get(&m).cloned().ok_or_else(|| {
                    bad(self.file, &at, format!("no mesh asset named '{m}'"))
                })?;
                Solid::Mesh(path, scale)
            }
            other => {
                return Err(bad(
                    self.file,
                    &at,
                    format!("a colliding geom of type '{other}' cannot be a gripper box (box, sphere, capsule, ellipsoid, cylinder and mesh can)"),
                ))
            }
        };
        if let Solid::Box(h) = &solid {
            if h.min_element() <= 0.0 {
                return Err(bad(
                    self.file,
                    &at,
                    format!("a {kind} geom's sizes must be > 0"),
                ));
            }
        }
        let name = n
            .attribute("name")
            .map(str::to_string)
            .unwrap_or_else(|| format!("{body}:{index}"));
        Ok(Some(Geom { name, pose, solid }))
    }

    fn body(
        &mut self,
        doc: &Document<'_>,
        n: Node<'_, '_>,
        parent: Option<usize>,
        frame: Pose,
        class: &str,
        out: &mut Vec<Body>,
    ) -> Result<()> {
        let at = line(doc, n);
        let class = n.attribute("childclass").unwrap_or(class).to_string();
        let no_defaults = Defaults::default();
        let attr = |k: &str| n.attribute(k).map(str::to_string);
        let mut pose = frame.then(&Pose {
            p: match attr("pos") {
                Some(p) => vec3(self.file, &at, &p)?,
                None => DVec3::ZERO,
            },
            q: self.orientation(doc, n, &attr)?,
        });
        let name = n
            .attribute("name")
            .map(str::to_string)
            .unwrap_or_else(|| format!("body{}", out.len()));
        for j in n.children().filter(|c| c.has_tag_name("joint")) {
            let jat = line(doc, j);
            let jclass = j.attribute("class").unwrap_or(&class);
            let d = self.classes.get(jclass).unwrap_or(&no_defaults);
            let jattr = |k: &str| {
                j.attribute(k)
                    .map(str::to_string)
                    .or_else(|| d.joint.get(k).cloned())
            };
            let Some(jname) = j.attribute("name") else {
                continue;
            };
            let Some(&value) = self.joints.get(jname) else {
                continue;
            };
            self.used.push(jname.to_string());
            let axis = match jattr("axis") {
                Some(a) => vec3(self.file, &jat, &a)?,
                None => DVec3::Z,
            };
            if axis.length() < 1e-12 {
                return Err(bad(self.file, jat, "the joint's axis is zero"));
            }
            let axis = axis.normalize();
            let jpos = match jattr("pos") {
                Some(p) => vec3(self.file, &jat, &p)?,
                None => DVec3::ZERO,
            };
            let motion = match jattr("type").as_deref().unwrap_or("hinge") {
                "slide" => Pose {
                    p: axis * value,
                    q: DQuat::IDENTITY,
                },
                "hinge" => {
                    let q = DQuat::from_axis_angle(axis, value);
                    Pose {
                        p: jpos - q * jpos,
                        q,
                    }
                }
                other => {
                    return Err(bad(
                        self.file,
                        jat,
                        format!(
                            "--joint sets slide and hinge joints; '{jname}' is a {other} joint"
                        ),
                    ))
                }
            };
            pose = pose.then(&motion);
        }
        let index = out.len();
        out.push(Body {
            name: name.clone(),
            parent,
            pose,
            geoms: Vec::new(),
        });
        let mut geoms = Vec::new();
        self.children(
            doc,
            n,
            index,
            Pose::IDENTITY,
            &class,
            &name,
            &mut geoms,
            out,
        )?;
        out[index].geoms = geoms;
        Ok(())
    }

    /// The geoms, frames and bodies under `n` (a body or a frame).
    #[allow(clippy::too_many_arguments, reason = "the walk's state, passed down")]
    fn children(
        &mut self,
        doc: &Document<'_>,
        n: Node<'_, '_>,
        body: usize,
        frame: Pose,
        class: &str,
        body_name: &str,
        geoms: &mut Vec<Geom>,
        out: &mut Vec<Body>,
    ) -> Result<()> {
        for c in n.children().filter(|c| c.is_element()) {
            match c.tag_name().name() {
                "geom" => {
                    if let Some(mut g) = self.geom(doc, c, class, geoms.len(), body_name)? {
                        g.pose = frame.then(&g.pose);
                        geoms.push(g);
                    }
                }
                "body" => self.body(doc, c, Some(body), frame, class, out)?,
                "frame" => {
                    let at = line(doc, c);
                    let attr = |k: &str| c.attribute(k).map(str::to_string);
                    let f = frame.then(&Pose {
                        p: match attr("pos") {
                            Some(p) => vec3(self.file, &at, &p)?,
                            None => DVec3::ZERO,
                        },
                        q: self.orientation(doc, c, &attr)?,
                    });
                    let class = c.attribute("childclass").unwrap_or(class).to_string();
                    self.children(doc, c, body, f, &class, body_name, geoms, out)?;
                }
                _ => {}
            }
        }
        Ok(())
    }
}

pub(super) fn bodies(
    file: &Path,
    doc: &Document<'_>,
    joints: &HashMap<String, f64>,
    used: &mut Vec<String>,
) -> Result<Vec<Body>> {
    let root = doc.root_element();
    if root.tag_name().name() != "mujoco" {
        return Err(bad(
            file,
            "line 1",
            format!("expected <mujoco>, found <{}>", root.tag_name().name()),
        ));
    }
    let dir = file.parent().unwrap_or(Path::new("."));
    let compiler = root.children().find(|c| c.has_tag_name("compiler"));
    let radians = compiler.and_then(|c| c.attribute("angle")) == Some("radian");
    let meshdir = compiler
        .and_then(|c| c.attribute("meshdir").or(c.attribute("assetdir")))
        .map(|d| dir.join(d))
        .unwrap_or_else(|| dir.to_path_buf());
    let mut classes = HashMap::new();
    classes.insert("main".to_string(), Defaults::default());
    for d in root.children().filter(|c| c.has_tag_name("default")) {
        read_defaults(d, &Defaults::default(), &mut classes);
    }
    let mut meshes = HashMap::new();
    for asset in root.children().filter(|c| c.has_tag_name("asset")) {
        for m in asset.children().filter(|c| c.has_tag_name("mesh")) {
            let at = line(doc, m);
            let Some(f) = m.attribute("file") else {
                continue;
            };
            let name = m.attribute("name").map(str::to_string).unwrap_or_else(|| {
                Path::new(f)
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default()
            });
            let scale = match m.attribute("scale") {
                Some(s) => vec3(file, &at, s)?,
                None => DVec3::ONE,
            };
            meshes.insert(name, (meshdir.join(f), scale));
        }
    }
    let world = root
        .children()
        .find(|c| c.has_tag_name("worldbody"))
        .ok_or_else(|| bad(file, "mujoco", "no <worldbody>"))?;
    let mut ctx = Ctx {
        file,
        classes,
        radians,
        meshes,
        joints,
        used,
    };
    let mut out = Vec::new();
    for b in world.children().filter(|c| c.has_tag_name("body")) {
        ctx.body(doc, b, None, Pose::IDENTITY, "main", &mut out)?;
    }
    if out.is_empty() {
        return Err(bad(file, "worldbody", "no <body> in <worldbody>"));
    }
    Ok(out)
}
