//! `--complete box`: a box standing on the plane about the shadow's outline.

use std::collections::BTreeMap;

use glam::{Vec2, Vec3};

use super::evidence::{Evidence, Prediction};
use super::{Candidate, BOX_TRIM, MAX_RESIDUAL_SHARE};

/// The smallest-area rectangle about a convex outline (rotating calipers over its edges):
/// centre, unit axis of its first side, half sizes.
pub(super) fn min_area_rectangle(outline: &[Vec2]) -> Option<(Vec2, Vec2, Vec2)> {
    if outline.len() < 3 {
        return None;
    }
    let mut best: Option<(f32, Vec2, Vec2, Vec2)> = None;
    for i in 0..outline.len() {
        let Some(a) = (outline[(i + 1) % outline.len()] - outline[i]).try_normalize() else {
            continue;
        };
        let b = a.perp();
        let (mut lo, mut hi) = (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY));
        for p in outline {
            let q = Vec2::new(p.dot(a), p.dot(b));
            lo = lo.min(q);
            hi = hi.max(q);
        }
        let area = (hi.x - lo.x) * (hi.y - lo.y);
        if best.is_none_or(|b| area < b.0) {
            let mid = (lo + hi) * 0.5;
            best = Some((area, a * mid.x + b * mid.y, a, (hi - lo) * 0.5));
        }
    }
    best.map(|(_, c, a, h)| (c, a, h))
}

/// The rectangle along `a` and its normal that leaves [`BOX_TRIM`] of the points' shadow
/// outside each side: its centre and half sizes. Depth noise scatters a seen face's points
/// outward, and the outline follows the farthest of them.
fn trimmed_rectangle(ev: &Evidence<'_>, centre: Vec2, a: Vec2) -> (Vec2, Vec2) {
    let b = a.perp();
    let k = ((ev.input.points.len() - 1) as f32 * BOX_TRIM) as usize;
    let range = |axis: Vec2| {
        let mut v: Vec<f32> = ev
            .input
            .points
            .iter()
            .map(|&p| (ev.frame.uv(p) - centre).dot(axis))
            .collect();
        let lo = *v.select_nth_unstable_by(k, f32::total_cmp).1;
        let last = v.len() - 1 - k;
        let hi = *v.select_nth_unstable_by(last, f32::total_cmp).1;
        (lo, hi)
    };
    let ((x0, x1), (y0, y1)) = (range(a), range(b));
    (
        centre + a * (x0 + x1) * 0.5 + b * (y0 + y1) * 0.5,
        Vec2::new(x1 - x0, y1 - y0) * 0.5,
    )
}

/// A box standing on the plane about the shadow's outline (its sides trimmed), up to the
/// points' top.
pub(super) fn fit_box(ev: &Evidence<'_>) -> Option<Prediction> {
    let (centre, a, _) = min_area_rectangle(&ev.outline)?;
    let b = a.perp();
    let (centre, half) = trimmed_rectangle(ev, centre, a);
    let top = ev.top;
    if !(half.min_element() > 0.0005 && top > 0.001) {
        return None;
    }
    let f = ev.frame;
    let local = |p: Vec3| {
        let d = f.uv(p) - centre;
        Vec3::new(d.dot(a), d.dot(b), f.height(p))
    };
    let sdf = |p: Vec3| {
        let l = local(p);
        let q = Vec3::new(
            l.x.abs() - half.x,
            l.y.abs() - half.y,
            (l.z - top / 2.0).abs() - top / 2.0,
        );
        q.max(Vec3::ZERO).length() + q.max_element().min(0.0)
    };
    let residual = ev.residual(sdf);
    let (w, d) = (2.0 * half.x, 2.0 * half.y);
    let s = ev.sample_spacing(2.0 * (w + d) * top + w * d);
    let sample = |half: Vec2| {
        let (w, d) = (2.0 * half.x, 2.0 * half.y);
        let (mut pts, mut nrm) = (Vec::new(), Vec::new());
        let steps = |len: f32| ((len / s).ceil() as usize).max(1);
        let at = |x: f32, y: f32, h: f32| f.point(centre + a * x + b * y, h);
        // The four sides, then the top.
        for (axis, other, sign) in [(0, 1, 1.0f32), (0, 1, -1.0), (1, 0, 1.0), (1, 0, -1.0)] {
            let (along, across) = (half[other], half[axis]);
            let (nu, nh) = (steps(2.0 * along), steps(top));
            for i in 0..=nu {
                for j in 0..=nh {
                    let t = -along + 2.0 * along * i as f32 / nu as f32;
                    let h = top * j as f32 / nh as f32;
                    let (x, y) = if axis == 0 {
                        (sign * across, t)
                    } else {
                        (t, sign * across)
                    };
                    pts.push(at(x, y, h));
                    let n2 = if axis == 0 { a * sign } else { b * sign };
                    nrm.push(f.direction(n2));
                }
            }
        }
        let (nx, ny) = (steps(w), steps(d));
        for i in 0..=nx {
            for j in 0..=ny {
                let x = -half.x + w * i as f32 / nx as f32;
                let y = -half.y + d * j as f32 / ny as f32;
                pts.push(at(x, y, top));
                nrm.push(f.n);
            }
        }
        (pts, nrm)
    };
    let (points, normals, violations) =
        ev.judge_and_grow(sample, half, half + Vec2::splat(ev.inflate));
    let (lo, hi) = (
        centre - half.x.max(half.y) * 1.5,
        centre + half.x.max(half.y) * 1.5,
    );
    let coverage = ev.top_coverage(lo, hi, |c| {
        let d = c - centre;
        d.dot(a).abs() <= half.x && d.dot(b).abs() <= half.y
    });
    let base = f.point(centre, 0.0);
    let mut candidate = Candidate::fitted(
        "box",
        residual,
        violations,
        coverage,
        BTreeMap::from([
            ("centre".into(), base.to_array().to_vec()),
            (
                "axes".into(),
                [f.direction(a).to_array(), f.direction(b).to_array()].concat(),
            ),
            ("size".into(), vec![w, d, top]),
        ]),
    );
    ev.accept_primitive(&mut candidate, w.max(d).max(top), MAX_RESIDUAL_SHARE);
    Some(Prediction {
        candidate,
        points,
        normals,
        cameras: ev.facing_cameras(f.point(centre, top / 2.0), [f.direction(a), f.direction(b)]),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_smallest_rectangle_of_a_turned_rectangle_is_itself() {
        let a = Vec2::from_angle(0.4);
        let b = a.perp();
        let c = Vec2::new(0.3, -0.1);
        let corners: Vec<Vec2> = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
            .iter()
            .map(|&(x, y)| c + a * (0.05 * x) + b * (0.02 * y))
            .collect();
        let (centre, axis, half) = min_area_rectangle(&corners).unwrap();
        assert!(centre.distance(c) < 1e-5, "{centre}");
        let mut h = [half.x, half.y];
        h.sort_by(f32::total_cmp);
        assert!(
            (h[0] - 0.02).abs() < 1e-5 && (h[1] - 0.05).abs() < 1e-5,
            "{half}"
        );
        assert!(axis.dot(a).abs() > 0.9999 || axis.dot(b).abs() > 0.9999);
    }
}
