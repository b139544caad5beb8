//! A view's object as a cloud of its own: its points, the normals `plan` estimates for
//! them alone, its centre of mass and volume on the table.

use glam::Vec3;

use crate::cloud::plane::Plane;
use crate::cloud::{Cloud, ComSource};

/// The object of `idx` as a cloud of its own: its points and `normals`; its centre of mass
/// the volume centroid of the hull of its points and their shadow on the support plane
/// (the object stands on the table: a view sees its top and front, and the mean of those
/// points lies too high and too near the camera), else the points' mean. A `given` centre
/// (`--com`) is taken instead, and the volume, so the mass, is then the hull's of the points
/// the completion leaves (as `map`'s).
pub(super) fn object_cloud(
    cloud: &Cloud,
    idx: &[usize],
    normals: Vec<Vec3>,
    plane: Option<&Plane>,
    given: Option<Vec3>,
) -> Cloud {
    let points: Vec<Vec3> = idx.iter().map(|&i| cloud.points[i]).collect();
    let hull = match given {
        Some(_) => None,
        None => plane.and_then(|p| crate::cloud::hull::shadow_hull(&points, Some(p))),
    };
    let (com, com_source, volume) = match (given, hull) {
        (Some(c), _) => (c, ComSource::User, None),
        (None, Some((v, c))) => (c.as_vec3(), ComSource::Hull, Some(v)),
        (None, None) => (
            points.iter().sum::<Vec3>() / points.len() as f32,
            ComSource::Points,
            None,
        ),
    };
    let r_max = points.iter().map(|p| p.distance(com)).fold(0.0, f32::max);
    Cloud {
        points,
        normals,
        face_count: 0,
        com,
        com_source,
        volume,
        r_max,
        normals_source: cloud.normals_source,
        bad_normals: 0,
        normals_seconds: 0.0,
        warnings: Vec::new(),
        viewpoint: cloud.viewpoint,
        labels: None,
        pending_normals: None,
    }
}

/// The normals of each object's points, estimated together when the view's are pending (a
/// view's table, most of its points, never needs them).
pub(super) fn object_normals(cloud: &Cloud, objects: &[Vec<usize>]) -> Vec<Vec<Vec3>> {
    let all: Vec<usize> = objects.concat();
    let mut normals = cloud.normals_at(&all).into_iter();
    objects
        .iter()
        .map(|idx| normals.by_ref().take(idx.len()).collect())
        .collect()
}
