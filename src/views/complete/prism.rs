//! `--complete prism`: the shadow's convex outline extruded up to the points' top.

use std::collections::BTreeMap;

use glam::{Vec2, Vec3};

use super::cuboid::min_area_rectangle;
use super::evidence::{bounds_2d, Evidence, Prediction};
use super::{Candidate, MAX_PRISM_RESIDUAL_SHARE};

/// Twice the signed area of a polygon (positive counter-clockwise): the shoelace sum.
pub(super) fn twice_area(poly: &[Vec2]) -> f32 {
    (0..poly.len())
        .map(|i| poly[i].perp_dot(poly[(i + 1) % poly.len()]))
        .sum()
}

/// The signed distance from `p` to a convex polygon (counter-clockwise), negative inside.
pub(super) fn polygon_distance(poly: &[Vec2], p: Vec2) -> f32 {
    let mut inside = true;
    let mut nearest = f32::INFINITY;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let e = b - a;
        let t = ((p - a).dot(e) / e.length_squared().max(1e-20)).clamp(0.0, 1.0);
        nearest = nearest.min(p.distance(a + e * t));
        inside &= e.perp_dot(p - a) >= 0.0;
    }
    if inside {
        -nearest
    } else {
        nearest
    }
}

/// An upright prism standing on the plane: the shadow's convex outline extruded up to the
/// points' top. A top seen whole casts the whole footprint, so a box with rounded corners or
/// an oval tin is completed as it is; a tapering object leaves its sides far from the
/// extrusion (the residual), and a top not seen leaves the footprint uncovered (the
/// coverage).
pub(super) fn fit_prism(ev: &Evidence<'_>) -> Option<Prediction> {
    let f = ev.frame;
    let top = ev.top;
    let mut poly = ev.outline.clone();
    let doubled = twice_area(&poly);
    if poly.len() < 3 || doubled.abs() < 1e-8 || top <= 0.001 {
        return None;
    }
    if doubled < 0.0 {
        poly.reverse();
    }
    let (centre, a, half) = min_area_rectangle(&poly)?;
    let sdf = |p: Vec3| {
        let h = f.height(p);
        let q = Vec2::new(
            polygon_distance(&poly, f.uv(p)),
            (h - top / 2.0).abs() - top / 2.0,
        );
        q.max(Vec2::ZERO).length() + q.max_element().min(0.0)
    };
    let residual = ev.residual(sdf);
    let perimeter: f32 = (0..poly.len())
        .map(|i| poly[i].distance(poly[(i + 1) % poly.len()]))
        .sum();
    let s = ev.sample_spacing(perimeter * top + 0.5 * doubled.abs());
    let (lo, hi) = bounds_2d(&poly);
    // Each side moved out by `grow` along its normal, and the top over the footprint grown
    // as much.
    let sample = |grow: f32| {
        let (mut pts, mut nrm) = (Vec::new(), Vec::new());
        let nh = ((top / s).ceil() as usize).max(1);
        for i in 0..poly.len() {
            let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
            let Some(out) = (q - p).try_normalize().map(|d| -d.perp()) else {
                continue;
            };
            let steps = ((p.distance(q) / s).ceil() as usize).max(1);
            for k in 0..steps {
                let at = p.lerp(q, k as f32 / steps as f32) + out * grow;
                for j in 0..=nh {
                    pts.push(f.point(at, top * j as f32 / nh as f32));
                    nrm.push(f.direction(out));
                }
            }
        }
        let size = hi - lo + Vec2::splat(2.0 * grow);
        let (nx, ny) = (
            ((size.x / s).ceil() as usize).max(1),
            ((size.y / s).ceil() as usize).max(1),
        );
        for i in 0..=nx {
            for j in 0..=ny {
                let c = lo - Vec2::splat(grow)
                    + size * Vec2::new(i as f32 / nx as f32, j as f32 / ny as f32);
                if polygon_distance(&poly, c) <= grow {
                    pts.push(f.point(c, top));
                    nrm.push(f.n);
                }
            }
        }
        (pts, nrm)
    };
    let (points, normals, violations) = ev.judge_and_grow(sample, 0.0, ev.inflate);
    let margin = 0.25 * (hi - lo).max_element();
    let coverage = ev.top_coverage(lo - margin, hi + margin, |c| {
        polygon_distance(&poly, c) <= 0.0
    });
    let outline: Vec<f32> = poly
        .iter()
        .flat_map(|&p| f.point(p, 0.0).to_array())
        .collect();
    let mut candidate = Candidate::fitted(
        "prism",
        residual,
        violations,
        coverage,
        BTreeMap::from([
            ("centre".into(), f.point(centre, 0.0).to_array().to_vec()),
            ("axes".into(), f.n.to_array().to_vec()),
            ("size".into(), vec![top]),
            ("outline".into(), outline),
        ]),
    );
    ev.accept_primitive(
        &mut candidate,
        (2.0 * half.max_element()).max(top),
        MAX_PRISM_RESIDUAL_SHARE,
    );
    Some(Prediction {
        candidate,
        points,
        normals,
        cameras: ev.facing_cameras(
            f.point(centre, top / 2.0),
            [f.direction(a), f.direction(a.perp())],
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_distance_to_a_polygon_is_signed_and_exact() {
        // The square [0, 1]² counter-clockwise: inside, the distance to the nearest side;
        // outside, to the nearest side or corner.
        let square = [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ];
        for (p, want) in [
            (Vec2::new(0.5, 0.5), -0.5),
            (Vec2::new(0.2, 0.6), -0.2),
            (Vec2::new(0.5, -0.3), 0.3),
            (Vec2::new(1.3, 1.4), 0.5),
            (Vec2::new(-0.25, 0.5), 0.25),
        ] {
            let d = polygon_distance(&square, p);
            assert!((d - want).abs() < 1e-6, "{p}: {d} vs {want}");
        }
    }
}
