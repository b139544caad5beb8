//! The centre of mass `c_m` (SPEC §1): user, mesh volume, mesh surface or point centroid.

use std::collections::HashMap;

use glam::{DVec3, Vec3};

/// How the centre of mass was found; `map.json` records it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ComSource {
    /// Given with `--com`.
    User,
    /// The volume centroid of a closed mesh (signed tetrahedra from the origin).
    MeshVolume,
    /// The area-weighted centroid of an open mesh's surface.
    MeshSurface,
    /// The mean of the points.
    Points,
    /// The volume centroid of the convex hull of a view's points and their shadow on the
    /// support plane (`plan`'s objects, SPEC §15–16).
    Hull,
}

/// The mean of the points (accumulated in f64).
pub(super) fn point_centroid(points: &[Vec3]) -> Vec3 {
    let sum: DVec3 = points.iter().map(|p| p.as_dvec3()).sum();
    (sum / points.len().max(1) as f64).as_vec3()
}

/// Whether every undirected edge is shared by exactly two faces.
fn is_closed(faces: &[[u32; 3]]) -> bool {
    let mut edges: HashMap<(u32, u32), u32> = HashMap::with_capacity(faces.len() * 3 / 2);
    for f in faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    !edges.is_empty() && edges.values().all(|&n| n == 2)
}

/// The centre of mass of a mesh: its volume centroid when closed with positive volume
/// (and that volume, m³), otherwise its area-weighted surface centroid; `None` when the
/// faces have no area.
pub(super) fn mesh_centroid(
    positions: &[Vec3],
    faces: &[[u32; 3]],
) -> Option<(Vec3, ComSource, Option<f64>)> {
    let corner = |f: &[u32; 3], k: usize| positions[f[k] as usize].as_dvec3();
    if is_closed(faces) {
        let (mut volume, mut moment) = (0.0f64, DVec3::ZERO);
        for f in faces {
            let (a, b, c) = (corner(f, 0), corner(f, 1), corner(f, 2));
            let v = a.dot(b.cross(c)) / 6.0;
            volume += v;
            moment += v * (a + b + c) / 4.0;
        }
        if volume > 0.0 {
            return Some((
                (moment / volume).as_vec3(),
                ComSource::MeshVolume,
                Some(volume),
            ));
        }
    }
    let (mut area, mut moment) = (0.0f64, DVec3::ZERO);
    for f in faces {
        let (a, b, c) = (corner(f, 0), corner(f, 1), corner(f, 2));
        let w = 0.5 * (b - a).cross(c - a).length();
        area += w;
        moment += w * (a + b + c) / 3.0;
    }
    (area > 0.0).then(|| ((moment / area).as_vec3(), ComSource::MeshSurface, None))
}
