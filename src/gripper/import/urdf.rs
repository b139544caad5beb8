//! URDF: links, joints (mimic included) and collision elements.

use super::*;
use roxmltree::{Document, Node};

fn origin(file: &Path, doc: &Document<'_>, n: Node<'_, '_>) -> Result<Pose> {
    let Some(o) = n.children().find(|c| c.has_tag_name("origin")) else {
        return Ok(Pose::IDENTITY);
    };
    let at = line(doc, o);
    let p = match o.attribute("xyz") {
        Some(t) => vec3(file, &at, t)?,
        None => DVec3::ZERO,
    };
    let r = match o.attribute("rpy") {
        Some(t) => vec3(file, &at, t)?,
        None => DVec3::ZERO,
    };
    Ok(Pose {
        p,
        q: rpy_quat(r.x, r.y, r.z),
    })
}

/// A mesh's file: `package://PKG/rest` and `file://` resolved against the URDF's folder
/// and its parents.
fn mesh_path(file: &Path, name: &str) -> PathBuf {
    let dir = file.parent().unwrap_or(Path::new("."));
    if let Some(rest) = name.strip_prefix("file://") {
        return PathBuf::from(rest);
    }
    if let Some(rest) = name.strip_prefix("package://") {
        let tail = rest.split_once('/').map(|x| x.1).unwrap_or(rest);
        for base in dir.ancestors() {
            for candidate in [base.join(rest), base.join(tail)] {
                if candidate.exists() {
                    return candidate;
                }
            }
        }
        return dir.join(tail);
    }
    dir.join(name)
}

pub(super) fn bodies(
    file: &Path,
    doc: &Document<'_>,
    joints: &HashMap<String, f64>,
    used: &mut Vec<String>,
) -> Result<Vec<Body>> {
    let root = doc.root_element();
    if root.tag_name().name() != "robot" {
        return Err(bad(
            file,
            "line 1",
            format!("expected <robot>, found <{}>", root.tag_name().name()),
        ));
    }
    let links: Vec<Node<'_, '_>> = root.children().filter(|c| c.has_tag_name("link")).collect();
    let joint_nodes: Vec<Node<'_, '_>> = root
        .children()
        .filter(|c| c.has_tag_name("joint"))
        .collect();
    // Joint values, mimic joints following theirs.
    let mut values: HashMap<String, f64> = HashMap::new();
    for j in &joint_nodes {
        let name = j.attribute("name").unwrap_or_default();
        if let Some(v) = joints.get(name) {
            used.push(name.to_string());
            values.insert(name.to_string(), *v);
        }
    }
    for j in &joint_nodes {
        let name = j.attribute("name").unwrap_or_default();
        if let Some(m) = j.children().find(|c| c.has_tag_name("mimic")) {
            if joints.contains_key(name) {
                continue;
            }
            let leader = m.attribute("joint").unwrap_or_default();
            let at = line(doc, m);
            let num = |k: &str, d: f64| -> Result<f64> {
                m.attribute(k).map_or(Ok(d), |t| {
                    t.trim()
                        .parse()
                        .map_err(|_| bad(file, &at, format!("{k} '{t}' is not a number")))
                })
            };
            let v = values.get(leader).copied().unwrap_or(0.0);
            values.insert(
                name.to_string(),
                num("multiplier", 1.0)? * v + num("offset", 0.0)?,
            );
        }
    }
    let mut parent_of: HashMap<String, (String, Pose)> = HashMap::new();
    for j in &joint_nodes {
        let at = line(doc, *j);
        let name = j.attribute("name").unwrap_or_default();
        let get = |tag: &str| {
            j.children()
                .find(|c| c.has_tag_name(tag))
                .and_then(|c| c.attribute("link"))
                .map(str::to_string)
                .ok_or_else(|| bad(file, &at, format!("joint '{name}' has no <{tag} link=…>")))
        };
        let (parent, child) = (get("parent")?, get("child")?);
        let o = origin(file, doc, *j)?;
        let axis = match j
            .children()
            .find(|c| c.has_tag_name("axis"))
            .and_then(|a| a.attribute("xyz"))
        {
            Some(t) => vec3(file, &at, t)?,
            None => DVec3::X,
        };
        let value = values.get(name).copied().unwrap_or(0.0);
        let motion = match j.attribute("type").unwrap_or("fixed") {
            "prismatic" => Pose {
                p: axis.normalize_or_zero() * value,
                q: DQuat::IDENTITY,
            },
            "revolute" | "continuous" => Pose {
                p: DVec3::ZERO,
                q: DQuat::from_axis_angle(axis.normalize_or(DVec3::X), value),
            },
            _ => Pose::IDENTITY,
        };
        parent_of.insert(child, (parent, o.then(&motion)));
    }
    let names: Vec<String> = links
        .iter()
        .map(|l| l.attribute("name").unwrap_or_default().to_string())
        .collect();
    let index: HashMap<&str, usize> = names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    let mut out: Vec<Body> = Vec::new();
    for (i, l) in links.iter().enumerate() {
        let (parent, pose) = match parent_of.get(&names[i]) {
            Some((p, pose)) => (
                Some(*index.get(p.as_str()).ok_or_else(|| {
                    bad(
                        file,
                        line(doc, *l),
                        format!("a joint names the parent link '{p}', which does not exist"),
                    )
                })?),
                *pose,
            ),
            None => (None, Pose::IDENTITY),
        };
        let mut geoms = Vec::new();
        for (k, c) in l
            .children()
            .filter(|c| c.has_tag_name("collision"))
            .enumerate()
        {
            let at = line(doc, c);
            let pose = origin(file, doc, c)?;
            let g = c
                .children()
                .find(|x| x.has_tag_name("geometry"))
                .and_then(|g| g.children().find(|x| x.is_element()))
                .ok_or_else(|| bad(file, &at, "a <collision> without <geometry>"))?;
            let num = |k: &str| -> Result<f64> {
                let t = g.attribute(k).ok_or_else(|| {
                    bad(file, &at, format!("<{}> needs {k}", g.tag_name().name()))
                })?;
                let v: f64 = t
                    .trim()
                    .parse()
                    .map_err(|_| bad(file, &at, format!("{k} '{t}' is not a number")))?;
                if v.is_finite() && v > 0.0 {
                    Ok(v)
                } else {
                    Err(bad(file, &at, format!("{k} must be > 0, got {t}")))
                }
            };
            let solid = match g.tag_name().name() {
                "box" => {
                    let s = vec3(file, &at, g.attribute("size").unwrap_or(""))?;
                    if s.min_element() <= 0.0 {
                        return Err(bad(file, &at, "box sizes must be > 0"));
                    }
                    Solid::Box(s * 0.5)
                }
                "sphere" => Solid::Box(DVec3::splat(num("radius")?)),
                "cylinder" => {
                    let r = num("radius")?;
                    Solid::Box(DVec3::new(r, r, num("length")? / 2.0))
                }
                "capsule" => {
                    let r = num("radius")?;
                    Solid::Box(DVec3::new(r, r, num("length")? / 2.0 + r))
                }
                "mesh" => {
                    let f = g
                        .attribute("filename")
                        .ok_or_else(|| bad(file, &at, "<mesh> needs filename"))?;
                    let scale = match g.attribute("scale") {
                        Some(s) => vec3(file, &at, s)?,
                        None => DVec3::ONE,
                    };
                    Solid::Mesh(mesh_path(file, f), scale)
                }
                other => return Err(bad(file, &at, format!("unknown geometry <{other}>"))),
            };
            let name = c
                .attribute("name")
                .map(str::to_string)
                .unwrap_or_else(|| format!("{}:{k}", names[i]));
            geoms.push(Geom { name, pose, solid });
        }
        out.push(Body {
            name: names[i].clone(),
            parent,
            pose,
            geoms,
        });
    }
    if out.is_empty() {
        return Err(bad(file, "robot", "no <link>"));
    }
    // Joints must make a tree: every walk up ends at a root within as many steps as links.
    for (i, b) in out.iter().enumerate() {
        let (mut at, mut steps) = (b.parent, 0);
        while let Some(p) = at {
            steps += 1;
            if steps > out.len() {
                return Err(bad(
                    file,
                    "robot",
                    format!("the joints form a cycle through link '{}'", out[i].name),
                ));
            }
            at = out[p].parent;
        }
    }
    // The root link first, so that it is the default palm.
    match out.iter().position(|b| b.parent.is_none()) {
        Some(r) if r != 0 => Ok(reorder(out, r)),
        _ => Ok(out),
    }
}

/// `bodies` with body `r` moved to the front (parent indices renumbered).
fn reorder(bodies: Vec<Body>, r: usize) -> Vec<Body> {
    let n = bodies.len();
    let new_index = |i: usize| {
        if i == r {
            0
        } else if i < r {
            i + 1
        } else {
            i
        }
    };
    let mut out: Vec<Option<Body>> = (0..n).map(|_| None).collect();
    for (i, mut b) in bodies.into_iter().enumerate() {
        b.parent = b.parent.map(new_index);
        out[new_index(i)] = Some(b);
    }
    out.into_iter().map(|b| b.expect("a permutation")).collect()
}
