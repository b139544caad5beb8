//! The convex hull of points (Quickhull, Barber et al. 1996, in f64): its volume and volume
//! centroid, for an object's mass when no closed mesh gives its volume (SPEC §16).

use glam::{DVec3, Vec3};

/// A triangle of the hull, its vertices counter-clockwise seen from outside.
#[derive(Clone, Debug)]
struct Face {
    v: [usize; 3],
    normal: DVec3,
    offset: f64,
    /// Points of the input above this face, still to be placed.
    outside: Vec<usize>,
    alive: bool,
}

impl Face {
    fn new(p: &[DVec3], v: [usize; 3], inside: DVec3) -> Face {
        let mut v = v;
        let mut n = (p[v[1]] - p[v[0]]).cross(p[v[2]] - p[v[0]]);
        if n.dot(inside - p[v[0]]) > 0.0 {
            v.swap(1, 2);
            n = -n;
        }
        let normal = n.normalize_or_zero();
        Face {
            v,
            normal,
            offset: normal.dot(p[v[0]]),
            outside: Vec::new(),
            alive: true,
        }
    }

    fn distance(&self, q: DVec3) -> f64 {
        self.normal.dot(q) - self.offset
    }
}

/// The volume (m³) and volume centroid of the convex hull of `points`, or `None` when they
/// span no volume (fewer than four points, or all on a plane or a line).
pub fn hull_volume(points: &[Vec3]) -> Option<(f64, DVec3)> {
    let p: Vec<DVec3> = points.iter().map(|q| q.as_dvec3()).collect();
    if p.len() < 4 {
        return None;
    }
    let (lo, hi) = p.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), q| (lo.min(*q), hi.max(*q)),
    );
    // Points within 10⁻⁵ of the extent of a face count as on it: a scan's flat faces are
    // flat to f32 rounding, and their points are not hull vertices.
    let eps = 1e-4 * (hi - lo).max_element().max(1e-12);
    let simplex = initial_simplex(&p, eps)?;
    let inside = simplex.iter().map(|&i| p[i]).sum::<DVec3>() / 4.0;
    let [a, b, c, d] = simplex;
    let mut faces: Vec<Face> = [[a, b, c], [a, b, d], [a, c, d], [b, c, d]]
        .into_iter()
        .map(|v| Face::new(&p, v, inside))
        .collect();
    assign(&p, &mut faces, 0, (0..p.len()).collect(), eps);
    // Faces that may have points outside them, and each live face's directed edges.
    let mut pending: Vec<usize> = (0..4).collect();
    let mut edge_face: rustc_hash::FxHashMap<(usize, usize), usize> = (0..4)
        .flat_map(|g| directed(faces[g].v).map(|e| (e, g)))
        .collect();
    // Per face, the last round that found it visible (in place of a set per round).
    let (mut seen, mut round) = (Vec::<u32>::new(), 0u32);
    while let Some(f) = pending.pop() {
        if !faces[f].alive || faces[f].outside.is_empty() {
            continue;
        }
        let eye = *faces[f]
            .outside
            .iter()
            .max_by(|&&i, &&j| faces[f].distance(p[i]).total_cmp(&faces[f].distance(p[j])))
            .expect("a non-empty outside set");
        // The faces the eye sees, found from `f` across shared edges (a numerically stray
        // face elsewhere would break the horizon).
        let mut visible = vec![f];
        round += 1;
        seen.resize(faces.len(), 0);
        seen[f] = round;
        let mut k = 0;
        while k < visible.len() {
            for (a, b) in directed(faces[visible[k]].v) {
                if let Some(&g) = edge_face.get(&(b, a)) {
                    if seen[g] != round && faces[g].distance(p[eye]) > 0.0 {
                        seen[g] = round;
                        visible.push(g);
                    }
                }
            }
            k += 1;
        }
        // The horizon: edges of visible faces whose reverse is on no visible face, in the
        // order the faces were found (the same hull whatever the hasher).
        let edges: Vec<(usize, usize)> =
            visible.iter().flat_map(|&g| directed(faces[g].v)).collect();
        let mut orphans = Vec::new();
        for &g in &visible {
            faces[g].alive = false;
            orphans.append(&mut faces[g].outside);
            for e in directed(faces[g].v) {
                edge_face.remove(&e);
            }
        }
        let first = faces.len();
        for &(u, w) in &edges {
            if edge_face.contains_key(&(w, u)) {
                faces.push(Face::new(&p, [u, w, eye], inside));
            }
        }
        for (g, face) in faces.iter().enumerate().skip(first) {
            for e in directed(face.v) {
                edge_face.insert(e, g);
            }
        }
        orphans.retain(|&i| i != eye);
        assign(&p, &mut faces, first, orphans, eps);
        pending.extend(first..faces.len());
    }
    let (mut volume, mut moment) = (0.0, DVec3::ZERO);
    for f in faces.iter().filter(|f| f.alive) {
        let [x, y, z] = f.v.map(|i| p[i] - inside);
        let v = x.dot(y.cross(z)) / 6.0;
        volume += v;
        moment += v * (x + y + z) / 4.0;
    }
    (volume > 0.0).then(|| (volume, inside + moment / volume))
}

/// At most this many points go into [`shadow_hull`] (every k-th point of a larger cloud):
/// an estimate of the volume and centre, not the scoring, takes them.
const HULL_POINTS: usize = 1024;

/// The volume and volume centroid of the convex hull of `points` together with their
/// shadow on `plane` (an object seen standing on a table: what lies under it is object),
/// or of the points alone without a plane.
pub fn shadow_hull(
    points: &[Vec3],
    plane: Option<&crate::cloud::plane::Plane>,
) -> Option<(f64, DVec3)> {
    let step = points.len().div_ceil(HULL_POINTS).max(1);
    let mut pts: Vec<Vec3> = points.iter().step_by(step).copied().collect();
    if let Some(plane) = plane {
        // The shadow's hull is its outline's: the outline alone joins the hull.
        let outline = outline(&pts, plane.normal);
        pts.extend(outline.iter().map(|p| plane.project(*p)));
    }
    hull_volume(&pts)
}

/// The vertices of the convex hull of `points` seen along `normal` (their 2-D hull in the
/// plane perpendicular to it, Andrew's monotone chain), in no particular order.
pub fn outline(points: &[Vec3], normal: Vec3) -> Vec<Vec3> {
    let n = normal.normalize_or_zero();
    let e1 = n.any_orthonormal_vector();
    let e2 = n.cross(e1);
    let mut idx: Vec<usize> = (0..points.len()).collect();
    let uv = |i: usize| (points[i].dot(e1) as f64, points[i].dot(e2) as f64);
    idx.sort_by(|&a, &b| {
        uv(a)
            .partial_cmp(&uv(b))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let cross = |o: usize, a: usize, b: usize| {
        let (o, a, b) = (uv(o), uv(a), uv(b));
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<usize> = Vec::new();
    for pass in [idx.clone(), idx.into_iter().rev().collect::<Vec<_>>()] {
        let start = hull.len();
        for i in pass {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], i) <= 0.0
            {
                hull.pop();
            }
            hull.push(i);
        }
        hull.pop();
    }
    hull.into_iter().map(|i| points[i]).collect()
}

/// A triangle's three directed edges.
fn directed(v: [usize; 3]) -> [(usize, usize); 3] {
    [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])]
}

/// Gives each point of `points` to the first live face from `first` on that it lies above.
fn assign(p: &[DVec3], faces: &mut [Face], first: usize, points: Vec<usize>, eps: f64) {
    for i in points {
        if let Some(f) =
            (first..faces.len()).find(|&f| faces[f].alive && faces[f].distance(p[i]) > eps)
        {
            faces[f].outside.push(i);
        }
    }
}

/// Four points spanning a tetrahedron: the extremes along x, y, z, then the farthest from
/// their line and plane.
fn initial_simplex(p: &[DVec3], eps: f64) -> Option<[usize; 4]> {
    let extremes: Vec<usize> = (0..3)
        .flat_map(|k| {
            let lo = (0..p.len()).min_by(|&i, &j| p[i][k].total_cmp(&p[j][k]));
            let hi = (0..p.len()).max_by(|&i, &j| p[i][k].total_cmp(&p[j][k]));
            [lo, hi]
        })
        .flatten()
        .collect();
    let (mut a, mut b, mut best) = (0, 0, -1.0);
    for &i in &extremes {
        for &j in &extremes {
            let d = p[i].distance_squared(p[j]);
            if d > best {
                (a, b, best) = (i, j, d);
            }
        }
    }
    let line = (p[b] - p[a]).normalize_or_zero();
    let off_line = |q: DVec3| (q - p[a]).reject_from_normalized(line).length();
    let c = (0..p.len()).max_by(|&i, &j| off_line(p[i]).total_cmp(&off_line(p[j])))?;
    if off_line(p[c]) <= eps {
        return None;
    }
    let n = (p[b] - p[a]).cross(p[c] - p[a]).normalize_or_zero();
    let d = (0..p.len()).max_by(|&i, &j| {
        n.dot(p[i] - p[a])
            .abs()
            .total_cmp(&n.dot(p[j] - p[a]).abs())
    })?;
    (n.dot(p[d] - p[a]).abs() > eps).then_some([a, b, c, d])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cube_with_points_inside_has_its_volume_and_centre() {
        let mut pts = Vec::new();
        for x in [0.0, 0.2] {
            for y in [0.0, 0.1] {
                for z in [0.0, 0.05] {
                    pts.push(Vec3::new(x, y, z) + Vec3::new(1.0, -2.0, 0.5));
                }
            }
        }
        let mut rng = crate::base::rng::SplitMix64::new(3);
        for _ in 0..500 {
            let u = |r: &mut crate::base::rng::SplitMix64| r.next_f64() as f32;
            pts.push(Vec3::new(
                1.0 + 0.2 * u(&mut rng),
                -2.0 + 0.1 * u(&mut rng),
                0.5 + 0.05 * u(&mut rng),
            ));
        }
        let (v, c) = hull_volume(&pts).expect("a volume");
        assert!((v - 0.001).abs() < 1e-9, "{v}");
        assert!((c - DVec3::new(1.1, -1.95, 0.525)).length() < 1e-6, "{c}");
    }

    #[test]
    fn points_on_a_sphere_approach_its_volume() {
        let n = 4000;
        let pts: Vec<Vec3> = (0..n)
            .map(|k| {
                let z = 1.0 - (2.0 * k as f32 + 1.0) / n as f32;
                let r = (1.0 - z * z).sqrt();
                let phi = k as f32 * std::f32::consts::PI * (3.0 - 5f32.sqrt());
                Vec3::new(r * phi.cos(), r * phi.sin(), z) * 0.05
            })
            .collect();
        let (v, c) = hull_volume(&pts).expect("a volume");
        let ball = 4.0 / 3.0 * std::f64::consts::PI * 0.05f64.powi(3);
        assert!(v < ball && v > 0.995 * ball, "{v} against {ball}");
        assert!(c.length() < 1e-5, "{c}");
    }

    #[test]
    fn flat_or_few_points_have_no_volume() {
        assert!(hull_volume(&[Vec3::ZERO, Vec3::X, Vec3::Y]).is_none());
        let flat: Vec<Vec3> = (0..50)
            .map(|k| Vec3::new((k % 7) as f32, (k / 7) as f32, 0.0))
            .collect();
        assert!(hull_volume(&flat).is_none());
    }
}
