//! `--complete symmetry`: the seen points mirrored through a vertical plane found by search
//! (Bohg et al. 2011).

use std::collections::BTreeMap;

use glam::{Vec2, Vec3};

use super::evidence::{Evidence, Prediction};
use super::prism::twice_area;
use super::{Candidate, MAX_PREDICTED, MAX_SYMMETRY_VIOLATIONS, MIN_SYMMETRY_SUPPORT};

/// Directions tried by the symmetry search, either side of the view's.
const SYMMETRY_TURNS: usize = 13;
/// How far either side of the view's direction the search turns the plane's normal.
const SYMMETRY_SPREAD: f32 = std::f32::consts::FRAC_PI_4;
/// Steps between the nearest and the farthest offset tried per direction (one more offsets).
const SYMMETRY_OFFSETS: usize = 40;
/// The share of mirrored points the search lets lie in seen free space.
const SYMMETRY_SEARCH_VIOLATIONS: f32 = 0.005;
/// Seen points the search mirrors (at most).
const SYMMETRY_POINTS: usize = 400;

/// The seen points mirrored through a vertical plane found by search: per direction turned
/// up to 45° from the camera's horizontal view, the nearest plane to the camera whose mirror
/// image the cameras do not contradict; of those, the one whose completed shadow is smallest.
pub(super) fn fit_symmetry(ev: &Evidence<'_>) -> Option<Prediction> {
    use rayon::prelude::*;
    let f = ev.frame;
    let pts = ev.input.points;
    let centre = pts.iter().sum::<Vec3>() / pts.len() as f32;
    let cam = *ev.input.cameras.first()?;
    let view = f.uv(centre) - f.uv(cam);
    let view = view.try_normalize()?;
    let step = pts.len().div_ceil(SYMMETRY_POINTS).max(1);
    let sub: Vec<Vec3> = pts.iter().step_by(step).copied().collect();
    let limit = (SYMMETRY_SEARCH_VIOLATIONS * sub.len() as f32) as usize;
    let reflect = |p: Vec3, h: Vec3, s: f32| p - 2.0 * (p.dot(h) - s) * h;
    let area = |pts2: &[Vec2]| -> f32 {
        let p3: Vec<Vec3> = pts2.iter().map(|p| f.point(*p, 0.0)).collect();
        let o: Vec<Vec2> = crate::cloud::hull::outline(&p3, f.n)
            .into_iter()
            .map(|p| f.uv(p))
            .collect();
        twice_area(&o).abs() / 2.0
    };
    let best = (0..SYMMETRY_TURNS)
        .into_par_iter()
        .filter_map(|k| {
            let t =
                -SYMMETRY_SPREAD + 2.0 * SYMMETRY_SPREAD * k as f32 / (SYMMETRY_TURNS - 1) as f32;
            let h = f.direction(Vec2::from_angle(t).rotate(view));
            let xs: Vec<f32> = sub.iter().map(|p| p.dot(h)).collect();
            let (x0, x1) = xs
                .iter()
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            let from = x0 + 0.25 * (x1 - x0);
            let to = x1 + 0.25 * (x1 - x0);
            (0..=SYMMETRY_OFFSETS).find_map(|j| {
                let s = from + (to - from) * j as f32 / SYMMETRY_OFFSETS as f32;
                // Counted only as far as the limit: most planes fail within a few points.
                let bad = sub
                    .iter()
                    .filter(|&&p| ev.views.seen_free(reflect(p, h, s), ev.tolerance, 0.0))
                    .take(limit + 1)
                    .count();
                (bad <= limit).then(|| {
                    let mut all: Vec<Vec2> = sub.iter().map(|&p| f.uv(p)).collect();
                    all.extend(sub.iter().map(|&p| f.uv(reflect(p, h, s))));
                    (area(&all), k, h, s)
                })
            })
        })
        .min_by(|a, b| {
            a.0.total_cmp(&b.0).then(
                a.1.abs_diff(SYMMETRY_TURNS / 2)
                    .cmp(&b.1.abs_diff(SYMMETRY_TURNS / 2)),
            )
        })?;
    let (_, _, h, s) = best;
    let support = sub
        .iter()
        .filter(|&&p| ev.nearest(reflect(p, h, s)) < ev.near)
        .count() as f32
        / sub.len() as f32;
    // Judged at the plane found; added from the plane moved back by half the inflation (the
    // mirror image a full inflation deeper).
    let judged = s;
    let s = s + 0.5 * ev.inflate;
    // The mirror image at the predicted points' spacing: every `thin`-th seen point.
    let (lo, hi) = crate::cloud::bounds(pts);
    let d = hi - lo;
    let area = 2.0 * (d.x * d.y + d.y * d.z + d.x * d.z);
    let spacing = ev.sample_spacing(area);
    let thin = ((spacing / ev.spacing).powi(2).floor() as usize)
        .max(pts.len().div_ceil(MAX_PREDICTED))
        .max(1);
    let mirrored: Vec<Vec3> = pts
        .iter()
        .step_by(thin)
        .map(|&p| reflect(p, h, s))
        .collect();
    let mirrored_n: Vec<Vec3> = ev
        .input
        .normals
        .iter()
        .step_by(thin)
        .map(|&n| n - 2.0 * n.dot(h) * h)
        .collect();
    let landed: Vec<f32> = mirrored
        .iter()
        .step_by(step.div_ceil(thin).max(1))
        .map(|&p| ev.nearest(p))
        .filter(|&d| d < ev.near)
        .collect();
    let residual = landed.iter().sum::<f32>() / landed.len().max(1) as f32;
    let (points, normals, violations) = ev.filter(mirrored, mirrored_n, 0.0);
    let note = if violations > MAX_SYMMETRY_VIOLATIONS {
        Some(format!(
            "{:.1} % of its points lie where the camera saw free space",
            violations * 100.0
        ))
    } else if support < MIN_SYMMETRY_SUPPORT {
        Some(format!(
            "only {:.0} % of the mirrored points land on seen ones (at least {:.0} %)",
            support * 100.0,
            MIN_SYMMETRY_SUPPORT * 100.0
        ))
    } else {
        None
    };
    let candidate = Candidate {
        method: "symmetry".into(),
        accepted: note.is_none(),
        residual,
        violations,
        top_coverage: None,
        parameters: BTreeMap::from([
            ("normal".into(), vec![h.x, h.y, h.z, -judged]),
            ("support".into(), vec![support]),
        ]),
        note,
    };
    Some(Prediction {
        candidate,
        points,
        normals,
        cameras: ev.input.cameras.iter().map(|&c| reflect(c, h, s)).collect(),
    })
}
