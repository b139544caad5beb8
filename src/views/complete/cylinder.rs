//! `--complete cylinder`: an upright cylinder fitted to the shadow of the side points.

use std::collections::BTreeMap;

use glam::{Vec2, Vec3};

use super::evidence::{bounds_2d, Evidence, Prediction};
use super::{Candidate, MAX_RESIDUAL_SHARE};

/// A circle through 2-D points: Kåsa's algebraic fit, then Gauss–Newton on the geometric
/// distances.
pub(super) fn fit_circle(p: &[Vec2]) -> Option<(Vec2, f32)> {
    if p.len() < 8 {
        return None;
    }
    let mean = p.iter().sum::<Vec2>() / p.len() as f32;
    let q: Vec<glam::DVec2> = p.iter().map(|v| (*v - mean).as_dvec2()).collect();
    // Kåsa: u² + v² + D u + E v + F = 0 in the least-squares sense.
    let mut m = glam::DMat3::ZERO;
    let mut r = glam::DVec3::ZERO;
    for v in &q {
        let row = glam::DVec3::new(v.x, v.y, 1.0);
        m += glam::DMat3::from_cols(row * row.x, row * row.y, row * row.z);
        r += row * -(v.x * v.x + v.y * v.y);
    }
    if m.determinant().abs() < 1e-30 {
        return None;
    }
    let s = m.inverse() * r;
    let mut c = glam::DVec2::new(-s.x / 2.0, -s.y / 2.0);
    let mut rad = (c.length_squared() - s.z).max(0.0).sqrt();
    for _ in 0..10 {
        let mut jtj = glam::DMat3::ZERO;
        let mut jtr = glam::DVec3::ZERO;
        for v in &q {
            let d = *v - c;
            let len = d.length().max(1e-12);
            let res = len - rad;
            let row = glam::DVec3::new(-d.x / len, -d.y / len, -1.0);
            jtj += glam::DMat3::from_cols(row * row.x, row * row.y, row * row.z);
            jtr += row * res;
        }
        if jtj.determinant().abs() < 1e-30 {
            break;
        }
        let step = jtj.inverse() * jtr;
        c -= glam::DVec2::new(step.x, step.y);
        rad -= step.z;
    }
    (rad.is_finite() && rad > 0.0).then(|| (c.as_vec2() + mean, rad as f32))
}

/// An upright cylinder standing on the plane: a circle fitted to the shadow of the side
/// points (normals within 66° of horizontal, below the top's band), up to the points' top.
pub(super) fn fit_cylinder(ev: &Evidence<'_>) -> Option<Prediction> {
    let f = ev.frame;
    let top = ev.top;
    let band = (0.1 * top).max(0.005);
    let step = ev.input.points.len().div_ceil(3_000).max(1);
    let side: Vec<Vec2> = ev
        .input
        .points
        .iter()
        .zip(ev.input.normals)
        .step_by(step)
        .filter(|(p, n)| n.dot(f.n).abs() < 0.4 && f.height(**p) < top - band)
        .map(|(p, _)| f.uv(*p))
        .collect();
    let (centre, radius) = fit_circle(&side)?;
    let (lo, hi) = bounds_2d(&ev.outline);
    let extent = (hi - lo).max_element();
    if !(radius > 0.002 && radius < extent.max(0.01) * 2.0 && top > 0.001) {
        return None;
    }
    // The arc the side points cover, about the fitted centre.
    let mut angles: Vec<f32> = side.iter().map(|p| (*p - centre).to_angle()).collect();
    angles.sort_by(f32::total_cmp);
    let gap = angles.windows(2).map(|w| w[1] - w[0]).fold(
        angles[0] + std::f32::consts::TAU - angles[angles.len() - 1],
        f32::max,
    );
    let arc = std::f32::consts::TAU - gap;
    let sdf = |p: Vec3| {
        let radial = (f.uv(p) - centre).length() - radius;
        let h = f.height(p);
        let dz = (h - top / 2.0).abs() - top / 2.0;
        let q = Vec2::new(radial, dz);
        q.max(Vec2::ZERO).length() + q.max_element().min(0.0)
    };
    let residual = ev.residual(sdf);
    let s = ev.sample_spacing(
        std::f32::consts::TAU * radius * top + std::f32::consts::PI * radius * radius,
    );
    let sample = |radius: f32| {
        let (mut pts, mut nrm) = (Vec::new(), Vec::new());
        let around = ((std::f32::consts::TAU * radius / s).ceil() as usize).max(8);
        let nh = ((top / s).ceil() as usize).max(1);
        for i in 0..around {
            let d = Vec2::from_angle(std::f32::consts::TAU * i as f32 / around as f32);
            for j in 0..=nh {
                pts.push(f.point(centre + d * radius, top * j as f32 / nh as f32));
                nrm.push(f.direction(d));
            }
        }
        let rings = ((radius / s).ceil() as usize).max(1);
        pts.push(f.point(centre, top));
        nrm.push(f.n);
        for k in 1..=rings {
            let r = radius * k as f32 / rings as f32;
            let m = ((std::f32::consts::TAU * r / s).ceil() as usize).max(6);
            for i in 0..m {
                let d = Vec2::from_angle(std::f32::consts::TAU * i as f32 / m as f32);
                pts.push(f.point(centre + d * r, top));
                nrm.push(f.n);
            }
        }
        (pts, nrm)
    };
    let (points, normals, violations) = ev.judge_and_grow(sample, radius, radius + ev.inflate);
    let coverage = ev.top_coverage(centre - radius, centre + radius, |c| {
        c.distance(centre) <= radius
    });
    let mut candidate = Candidate::fitted(
        "cylinder",
        residual,
        violations,
        coverage,
        BTreeMap::from([
            ("centre".into(), f.point(centre, 0.0).to_array().to_vec()),
            ("axes".into(), f.n.to_array().to_vec()),
            ("size".into(), vec![radius, top]),
            ("arc_deg".into(), vec![arc.to_degrees()]),
        ]),
    );
    ev.accept_primitive(&mut candidate, (2.0 * radius).max(top), MAX_RESIDUAL_SHARE);
    if candidate.accepted && arc < std::f32::consts::FRAC_PI_2 {
        candidate.accepted = false;
        candidate.note = Some(format!(
            "its side points cover only {:.0}° of the circle (at least 90°)",
            arc.to_degrees()
        ));
    }
    Some(Prediction {
        candidate,
        points,
        normals,
        cameras: ev.turned_cameras(f.point(centre, top / 2.0)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_circle_is_fitted_from_a_third_of_its_arc() {
        let c = Vec2::new(0.1, 0.2);
        let p: Vec<Vec2> = (0..60)
            .map(|i| c + Vec2::from_angle(0.3 + 2.1 * i as f32 / 59.0) * 0.033)
            .collect();
        let (centre, r) = fit_circle(&p).unwrap();
        assert!(
            centre.distance(c) < 1e-4 && (r - 0.033).abs() < 1e-4,
            "{centre} {r}"
        );
    }
}
