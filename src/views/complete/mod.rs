//! Completion of a single view's unseen side (SPEC §10, `--complete`): an object standing on
//! a support plane, seen by one camera, shows its top and its front. A completion predicts
//! the rest — a box or an upright cylinder fitted to the points on the plane, or the points
//! mirrored through a vertical plane found by search (Bohg et al. 2011) — and the prediction
//! is tested against what the camera saw: a predicted point in space the camera saw free (in
//! front of the observed surface, or along a ray that hit nothing) contradicts it. The
//! predicted points are object like seen ones; a virtual camera that saw them (the real one
//! turned half a turn about the primitive's axis, or mirrored through the symmetry plane)
//! makes the space outside the prediction no longer unseen, and the rest stays so.

use std::collections::BTreeMap;

use glam::{Vec2, Vec3};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use serde::Serialize;

use crate::cloud::plane::Plane;
use crate::error::{Error, Result};
use crate::views::Views;

/// How the unseen side is completed (`--complete`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Completion {
    /// None: unseen space stays unseen.
    #[default]
    None,
    /// Bohg et al. (ICRA 2011): the observed points mirrored through the plane that holds
    /// the centre of mass and `u_p` and is perpendicular to the horizontal part of each
    /// camera's viewing direction; the mirrored points are object, and each camera's mirror
    /// image is added as a camera that saw them.
    Mirror,
    /// The observed points mirrored through the vertical plane (through the support plane's
    /// normal) found by search: the nearest to the camera, per direction, whose mirror image
    /// the camera does not contradict, and of those directions the one that gives the
    /// smallest footprint.
    Symmetry,
    /// A box standing on the plane: the smallest rectangle about the points' shadow, up to
    /// their top.
    Box,
    /// An upright cylinder standing on the plane: a circle fitted to the side points'
    /// shadow, up to their top.
    Cylinder,
    /// An upright prism standing on the plane: the convex outline of the points' shadow
    /// extruded up to their top (a box with rounded corners, an oval tin).
    Prism,
    /// Per object the prediction the data supports: the better fitting of box and cylinder
    /// when one fits and its top was seen, else the prism when it fits and its top was seen,
    /// else symmetry when a plane is found, else none.
    Auto,
}

impl crate::base::names::Named for Completion {
    const CHOICES: &'static [(Self, &'static str, &'static str)] = &[
        (Completion::None, "none", "No completion: unseen space stays unseen"),
        (
            Completion::Mirror,
            "mirror",
            "The points mirrored through the plane of the centre of mass and the peduncle axis that faces the camera (Bohg et al. 2011)",
        ),
        (
            Completion::Symmetry,
            "symmetry",
            "The points mirrored through a vertical plane found by search, the nearest the camera does not contradict (needs a support plane)",
        ),
        (
            Completion::Box,
            "box",
            "A box standing on the support plane about the points' shadow, up to their top",
        ),
        (
            Completion::Cylinder,
            "cylinder",
            "An upright cylinder standing on the support plane fitted to the side points",
        ),
        (
            Completion::Prism,
            "prism",
            "An upright prism standing on the support plane: the convex outline of the points' shadow, up to their top",
        ),
        (
            Completion::Auto,
            "auto",
            "Per object what the data supports: box or cylinder when one fits and its top was seen, else the prism, else symmetry, else none",
        ),
    ];
}

/// A prediction's mean distance of the seen points to its surface may be at most this share
/// of its largest side (or [`MIN_RESIDUAL`]) for `auto` to take it.
pub const MAX_RESIDUAL_SHARE: f32 = 0.025;
/// The same for the prism, which `auto` tries only when neither box nor cylinder fits: a
/// scanned tin's seams and lid rim leave its seen points some 3 mm from the extruded outline.
pub const MAX_PRISM_RESIDUAL_SHARE: f32 = 0.04;
/// … or this many metres, whichever is larger.
pub const MIN_RESIDUAL: f32 = 0.002;
/// The share of the points a box's side may leave outside it (each side), so that points
/// scattered outward by depth noise do not widen the box (Kinect noise, σ ≈ 1.2 mm at 0.55 m,
/// widened the YCB pudding box's 89.7 mm side by 2.3 mm). A side seen only as the top's
/// edge moves in by the width of this share of the points: at most 0.6 mm on a noiseless
/// view of a 60 × 40 × 100 mm box (1.9 mm at 1 %).
pub const BOX_TRIM: f32 = 0.003;
/// At most this share of a prediction's points may lie where a camera saw free space.
pub const MAX_VIOLATIONS: f32 = 0.02;
/// The same for the whole mirror image of a symmetry the search (on a sample of the points,
/// at [`MAX_VIOLATIONS`]) found.
pub const MAX_SYMMETRY_VIOLATIONS: f32 = 0.03;
/// At least this share of a sample of the seen points, mirrored through a symmetry's plane,
/// must land on seen points (within twice their spacing, 3 mm at least) for `auto` to take
/// it: the seen side overlapping its own mirror image (a top seen whole, two sides seen
/// aslant) is the evidence of the symmetry, where a plane the cameras only do not contradict
/// bounds the back from one side. The symmetries accepted on the single-view benchmark's
/// views land 31–81 %; the YCB bleach bottle seen face on, 7–14 %, its back 15–16 mm beyond
/// the mirror image.
pub const MIN_SYMMETRY_SUPPORT: f32 = 0.25;
/// At least this share of a primitive's top must hold seen points for `auto` to take it
/// (a top not seen leaves the footprint unknown).
pub const MIN_TOP_COVERAGE: f32 = 0.6;
/// The unseen side is predicted at least this much fuller than the fit (metres).
pub const INFLATE: f32 = 0.003;
/// A predicted point whose normal is turned towards a camera by more than this cosine lies
/// on the seen side, which the camera's own points describe.
const FACING: f32 = 0.1;
/// At most this many predicted points (their spacing grows to keep within it).
pub const MAX_PREDICTED: usize = 4_000;
/// Predicted points lie at least this far apart (metres): dense enough for a finger's pad
/// to find them, sparse enough to keep scoring quick.
pub const MIN_PREDICTED_SPACING: f32 = 0.003;

/// What a completion needs: the seen points, the support plane and the cameras.
#[derive(Clone, Copy, Debug)]
pub struct Input<'a> {
    /// The observed points.
    pub points: &'a [Vec3],
    /// Their normals (outward).
    pub normals: &'a [Vec3],
    /// The support plane the object stands on.
    pub plane: Option<&'a Plane>,
    /// The real cameras.
    pub cameras: &'a [Vec3],
    /// `ε` of SPEC §10 (metres).
    pub margin: f32,
}

/// One prediction tried, as `map.json`'s `completion.candidates` lists it.
#[derive(Clone, Debug, Serialize)]
pub struct Candidate {
    /// `box`, `cylinder` or `symmetry`.
    pub method: String,
    /// Whether `auto` could take it.
    pub accepted: bool,
    /// The seen points' mean distance to the predicted surface (metres; symmetry: to their
    /// mirror image's nearest seen point, over those that landed on seen ones).
    pub residual: f32,
    /// The share of predicted points that lie where a camera saw free space.
    pub violations: f32,
    /// The share of a primitive's top holding seen points.
    pub top_coverage: Option<f32>,
    /// The fit: `centre` (x, y, z of the axis at the plane), `axes`, `size` (box: length,
    /// width, height; cylinder: radius, height; prism: height), `outline` (prism: x, y, z of
    /// each corner of its footprint on the plane, in turn), `normal` (symmetry: the plane's
    /// normal and offset).
    pub parameters: BTreeMap<String, Vec<f32>>,
    /// Why it was not taken, when it was not.
    pub note: Option<String>,
}

impl Candidate {
    /// A fitted primitive's candidate, not yet judged (`Evidence::accept_primitive`).
    fn fitted(
        method: &str,
        residual: f32,
        violations: f32,
        coverage: f32,
        parameters: BTreeMap<String, Vec<f32>>,
    ) -> Candidate {
        Candidate {
            method: method.into(),
            accepted: false,
            residual,
            violations,
            top_coverage: Some(coverage),
            parameters,
            note: None,
        }
    }
}

/// The lower and upper corners of 2-D points.
fn bounds_2d(points: &[Vec2]) -> (Vec2, Vec2) {
    points.iter().fold(
        (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// A completion's outcome.
#[derive(Clone, Debug, Default)]
pub struct Completed {
    /// The method used (`auto` resolved), or [`Completion::None`] when `auto` found none.
    pub method: Completion,
    /// The predicted points, none within reach of a seen one.
    pub points: Vec<Vec3>,
    /// Their outward normals.
    pub normals: Vec<Vec3>,
    /// The virtual cameras that saw them (a mirror image's: the real ones mirrored).
    pub cameras: Vec<Vec3>,
    /// Every prediction tried.
    pub candidates: Vec<Candidate>,
    /// Why `auto` completed nothing, when it did not.
    pub note: Option<String>,
}

/// The plane's frame: heights above it and coordinates in it.
#[derive(Clone, Copy, Debug)]
struct Frame {
    n: Vec3,
    e1: Vec3,
    e2: Vec3,
    offset: f32,
}

impl Frame {
    fn new(plane: &Plane) -> Frame {
        let n = plane.normal;
        let e1 = n.any_orthonormal_vector();
        Frame {
            n,
            e1,
            e2: n.cross(e1),
            offset: plane.offset,
        }
    }

    fn uv(&self, p: Vec3) -> Vec2 {
        Vec2::new(self.e1.dot(p), self.e2.dot(p))
    }

    fn height(&self, p: Vec3) -> f32 {
        self.n.dot(p) + self.offset
    }

    fn point(&self, uv: Vec2, h: f32) -> Vec3 {
        self.e1 * uv.x + self.e2 * uv.y + self.n * (h - self.offset)
    }

    fn direction(&self, d: Vec2) -> Vec3 {
        self.e1 * d.x + self.e2 * d.y
    }
}

/// What the seen points tell every prediction: their frame, shadow and spacing, the
/// cameras' depth images and a tree to find the nearest seen point (a mirror image's fit).
struct Evidence<'a> {
    input: Input<'a>,
    frame: Frame,
    views: Views,
    tree: ImmutableKdTree<f32, 3>,
    /// A predicted point within this of the observed surface along a camera's ray is seen
    /// already (metres).
    near: f32,
    /// A predicted point more than this in front of the observed surface contradicts it.
    tolerance: f32,
    /// The seen points' spacing.
    spacing: f32,
    /// How far the unseen side is grown beyond the fit (metres): room for a fit a little
    /// smaller than the object.
    inflate: f32,
    /// The points' top above the plane (99.5th percentile).
    top: f32,
    /// The shadow's outline on the plane.
    outline: Vec<Vec2>,
}

impl<'a> Evidence<'a> {
    fn new(input: Input<'a>, plane: &Plane) -> Result<Evidence<'a>> {
        let frame = Frame::new(plane);
        let coords: Vec<[f32; 3]> = input.points.iter().map(|p| p.to_array()).collect();
        let tree = ImmutableKdTree::new_from_slice(&coords).expect("finite points build a tree");
        let spacing = crate::cloud::median_spacing_in(&tree, &coords, 2_000).clamp(0.001, 0.01);
        let centre = input.points.iter().sum::<Vec3>() / input.points.len() as f32;
        let alphas: Vec<f32> = input
            .cameras
            .iter()
            .map(|&c| crate::views::depth::default_pixel(input.points, spacing, c))
            .collect();
        let views = Views::build(
            input.points,
            input.cameras,
            &alphas,
            centre,
            input.margin,
            false,
        )?;
        let mut heights: Vec<f32> = input.points.iter().map(|&p| frame.height(p)).collect();
        heights.sort_by(f32::total_cmp);
        let top = heights[((heights.len() - 1) as f32 * 0.995) as usize].max(0.0);
        let step = input.points.len().div_ceil(2_000).max(1);
        let sub: Vec<Vec3> = input.points.iter().step_by(step).copied().collect();
        let outline = crate::cloud::hull::outline(&sub, frame.n)
            .into_iter()
            .map(|p| frame.uv(p))
            .collect();
        Ok(Evidence {
            input,
            frame,
            views,
            tree,
            near: (2.0 * spacing).max(0.003),
            tolerance: input.margin.max(0.003),
            spacing,
            inflate: INFLATE.max(2.0 * spacing),
            top,
            outline,
        })
    }

    fn nearest(&self, p: Vec3) -> f32 {
        let nn = self
            .tree
            .query(&p.to_array())
            .nearest_n::<SquaredEuclidean<f32>>(std::num::NonZero::new(1).expect("1"))
            .execute();
        nn.first().map_or(f32::INFINITY, |n| n.distance.sqrt())
    }

    /// Keeps the candidate points that are neither seen already (on a side facing a
    /// camera, or on its observed surface) nor contradicted by a camera; returns them and
    /// the share contradicted.
    fn filter(
        &self,
        points: Vec<Vec3>,
        normals: Vec<Vec3>,
        halo: f32,
    ) -> (Vec<Vec3>, Vec<Vec3>, f32) {
        use rayon::prelude::*;
        let verdict: Vec<Option<bool>> = points
            .par_iter()
            .zip(&normals)
            .map(|(&p, &n)| {
                // The side the cameras face is seen: the prediction is what they did not see.
                let faces = self
                    .input
                    .cameras
                    .iter()
                    .any(|&c| n.dot((c - p).normalize_or_zero()) > FACING);
                if faces {
                    return None;
                }
                // Per camera: on its observed surface (seen already), in front of it or off
                // its silhouette (seen free: a contradiction), or behind it (unseen: kept).
                let mut seen = false;
                for k in 0..self.views.cameras.len() {
                    match self.views.behind_surface(k, p, halo) {
                        Ok(gap) if gap < -self.tolerance => return Some(true),
                        Ok(gap) if gap < self.near => seen = true,
                        Err(false) => return Some(true),
                        _ => {}
                    }
                }
                (!seen).then_some(false)
            })
            .collect();
        let tested = verdict.iter().filter(|v| v.is_some()).count();
        let bad = verdict.iter().filter(|v| **v == Some(true)).count();
        let (mut kept, mut kept_n) = (Vec::new(), Vec::new());
        for ((p, n), v) in points.into_iter().zip(normals).zip(verdict) {
            if v == Some(false) {
                kept.push(p);
                kept_n.push(n);
            }
        }
        (kept, kept_n, bad as f32 / tested.max(1) as f32)
    }

    /// A primitive's prediction: its surface `sample`d at the `fitted` size is judged (the
    /// share the cameras contradict), and the points added are sampled `grown` by the
    /// inflation, the unseen side a little fuller.
    fn judge_and_grow<S>(
        &self,
        sample: impl Fn(S) -> (Vec<Vec3>, Vec<Vec3>),
        fitted: S,
        grown: S,
    ) -> (Vec<Vec3>, Vec<Vec3>, f32) {
        let (pts, nrm) = sample(fitted);
        let (_, _, violations) = self.filter(pts, nrm, self.tolerance);
        let (pts, nrm) = sample(grown);
        let (points, normals, _) = self.filter(pts, nrm, self.tolerance);
        (points, normals, violations)
    }

    /// The share of the cells (about `cell` wide) of a top region `inside` that hold a seen
    /// point near the top.
    fn top_coverage(&self, lo: Vec2, hi: Vec2, inside: impl Fn(Vec2) -> bool) -> f32 {
        let cell = (3.0 * self.spacing).max(0.005);
        let nx = (((hi.x - lo.x) / cell).ceil() as usize).clamp(1, 400);
        let ny = (((hi.y - lo.y) / cell).ceil() as usize).clamp(1, 400);
        let mut hit = vec![false; nx * ny];
        let band = (0.1 * self.top).max(0.005);
        for &p in self.input.points {
            if self.frame.height(p) < self.top - band {
                continue;
            }
            let q = (self.frame.uv(p) - lo) / cell;
            if q.x >= 0.0 && q.y >= 0.0 && (q.x as usize) < nx && (q.y as usize) < ny {
                hit[q.y as usize * nx + q.x as usize] = true;
            }
        }
        let (mut cells, mut covered) = (0usize, 0usize);
        for j in 0..ny {
            for i in 0..nx {
                let c = lo + Vec2::new((i as f32 + 0.5) * cell, (j as f32 + 0.5) * cell);
                if inside(c) {
                    cells += 1;
                    covered += hit[j * nx + i] as usize;
                }
            }
        }
        covered as f32 / cells.max(1) as f32
    }

    /// The mean distance of (at most 2 000 of) the seen points to a surface given by its
    /// signed distance.
    fn residual(&self, sdf: impl Fn(Vec3) -> f32) -> f32 {
        let step = self.input.points.len().div_ceil(2_000).max(1);
        let d: Vec<f32> = self
            .input
            .points
            .iter()
            .step_by(step)
            .map(|&p| sdf(p).abs())
            .collect();
        d.iter().sum::<f32>() / d.len().max(1) as f32
    }

    /// The real cameras turned half a turn about the vertical axis through `axis`: virtual
    /// cameras that saw a primitive's unseen side.
    fn turned_cameras(&self, axis: Vec3) -> Vec<Vec3> {
        let q = glam::Quat::from_axis_angle(self.frame.n, std::f32::consts::PI);
        self.input
            .cameras
            .iter()
            .map(|&c| axis + q * (c - axis))
            .collect()
    }

    /// Virtual cameras that saw a box's (or a prism's rectangle's) unseen sides, one per real
    /// camera and side it did not see, each facing that side square (along its normal, at the
    /// real camera's distance and elevation): a side seen at a grazing angle puts a finger
    /// beside it behind the nearest depth of its coarse pixels, square it does not. When those
    /// and the real cameras would pass [`crate::views::depth::MAX_CAMERAS`], the real cameras
    /// turned half a turn instead.
    fn facing_cameras(&self, centre: Vec3, sides: [Vec3; 2]) -> Vec<Vec3> {
        let n = self.frame.n;
        let mut out = Vec::new();
        for &c in self.input.cameras {
            let d = c - centre;
            let (rise, level) = (d.dot(n), (d - n * d.dot(n)).length());
            for side in [sides[0], -sides[0], sides[1], -sides[1]] {
                if side.dot(d) <= 0.0 {
                    out.push(centre + side * level + n * rise);
                }
            }
        }
        if out.len() + self.input.cameras.len() > crate::views::depth::MAX_CAMERAS {
            return self.turned_cameras(centre);
        }
        out
    }

    /// Spacing of a primitive's surface samples: the cloud's, grown to keep within
    /// [`MAX_PREDICTED`] for a surface of `area`.
    fn sample_spacing(&self, area: f32) -> f32 {
        self.spacing
            .max(MIN_PREDICTED_SPACING)
            .max((area / MAX_PREDICTED as f32).sqrt())
    }

    fn accept_primitive(&self, c: &mut Candidate, size: f32, share: f32) {
        let limit = MIN_RESIDUAL.max(share * size);
        let coverage = c.top_coverage.unwrap_or(0.0);
        c.note = if c.residual > limit {
            Some(format!(
                "the points lie {:.1} mm from it on average (at most {:.1} mm)",
                c.residual * 1e3,
                limit * 1e3
            ))
        } else if c.violations > MAX_VIOLATIONS {
            Some(format!(
                "{:.1} % of it lies where the camera saw free space",
                c.violations * 100.0
            ))
        } else if coverage < MIN_TOP_COVERAGE {
            Some(format!(
                "only {:.0} % of its top was seen",
                coverage * 100.0
            ))
        } else {
            None
        };
        c.accepted = c.note.is_none();
    }
}

/// A fitted prediction: what was tried, its points and its cameras.
struct Prediction {
    candidate: Candidate,
    points: Vec<Vec3>,
    normals: Vec<Vec3>,
    cameras: Vec<Vec3>,
}

/// The smallest-area rectangle about a convex outline (rotating calipers over its edges):
/// centre, unit axis of its first side, half sizes.
fn min_area_rectangle(outline: &[Vec2]) -> Option<(Vec2, Vec2, Vec2)> {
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
fn fit_box(ev: &Evidence<'_>) -> Option<Prediction> {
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

/// A circle through 2-D points: Kåsa's algebraic fit, then Gauss–Newton on the geometric
/// distances.
fn fit_circle(p: &[Vec2]) -> Option<(Vec2, f32)> {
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
fn fit_cylinder(ev: &Evidence<'_>) -> Option<Prediction> {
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

/// Twice the signed area of a polygon (positive counter-clockwise): the shoelace sum.
fn twice_area(poly: &[Vec2]) -> f32 {
    (0..poly.len())
        .map(|i| poly[i].perp_dot(poly[(i + 1) % poly.len()]))
        .sum()
}

/// The signed distance from `p` to a convex polygon (counter-clockwise), negative inside.
fn polygon_distance(poly: &[Vec2], p: Vec2) -> f32 {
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
fn fit_prism(ev: &Evidence<'_>) -> Option<Prediction> {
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
fn fit_symmetry(ev: &Evidence<'_>) -> Option<Prediction> {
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

/// Completes a view by `method` (not [`Completion::None`] or [`Completion::Mirror`], which
/// the pipeline does itself). `box`, `cylinder` and `symmetry` need the plane and a camera;
/// `auto` completes nothing without them.
pub fn complete(method: Completion, input: &Input<'_>) -> Result<Completed> {
    let name = crate::base::names::Named::name(method);
    let none = |note: &str| Completed {
        note: Some(note.into()),
        ..Default::default()
    };
    let Some(plane) = input.plane else {
        if method == Completion::Auto {
            return Ok(none(
                "no support plane: nothing is known of the unseen side",
            ));
        }
        return Err(Error::invalid(
            "complete",
            format!("{name} completion needs the support plane the object stands on (`plane`, or plan's segmentation)"),
        ));
    };
    if input.cameras.is_empty() || input.points.len() < 8 {
        if method == Completion::Auto {
            return Ok(none(
                "no camera or too few points: the cloud is taken as it is",
            ));
        }
        return Err(Error::invalid(
            "complete",
            format!("{name} completion needs the camera that saw the cloud (`camera`) and at least 8 points"),
        ));
    }
    let ev = Evidence::new(*input, plane)?;
    let mut tried: Vec<Prediction> = Vec::new();
    match method {
        Completion::Box => tried.extend(fit_box(&ev)),
        Completion::Cylinder => tried.extend(fit_cylinder(&ev)),
        Completion::Prism => tried.extend(fit_prism(&ev)),
        Completion::Symmetry => tried.extend(fit_symmetry(&ev)),
        Completion::Auto => {
            tried.extend(fit_box(&ev));
            tried.extend(fit_cylinder(&ev));
            if !tried.iter().any(|p| p.candidate.accepted) {
                tried.extend(fit_prism(&ev));
            }
            if !tried.iter().any(|p| p.candidate.accepted) {
                tried.extend(fit_symmetry(&ev));
            }
        }
        Completion::None | Completion::Mirror => {
            return Err(Error::invalid(
                "complete",
                format!("{name} is not a fitted completion"),
            ))
        }
    }
    let candidates: Vec<Candidate> = tried.iter().map(|p| p.candidate.clone()).collect();
    let chosen = if method == Completion::Auto {
        tried
            .into_iter()
            .filter(|p| p.candidate.accepted)
            .min_by(|a, b| a.candidate.residual.total_cmp(&b.candidate.residual))
    } else {
        tried.into_iter().next()
    };
    let Some(p) = chosen else {
        return Ok(Completed {
            candidates,
            note: Some(if method == Completion::Auto {
                "no prediction fits: unseen space stays unseen".into()
            } else {
                format!("{name}: the points give no fit")
            }),
            ..Default::default()
        });
    };
    let method = match p.candidate.method.as_str() {
        "box" => Completion::Box,
        "cylinder" => Completion::Cylinder,
        "prism" => Completion::Prism,
        _ => Completion::Symmetry,
    };
    Ok(Completed {
        method,
        points: p.points,
        normals: p.normals,
        cameras: p.cameras,
        candidates,
        note: None,
    })
}

/// The format a completed cloud is written in at `path`: `.ply` or `.pcd`, which carry the
/// label field (checked before the work that makes the cloud).
pub fn completed_format(path: &std::path::Path) -> Result<crate::cloud::CloudFormat> {
    let format = crate::cloud::CloudFormat::from_path(path)?;
    if matches!(format, crate::cloud::CloudFormat::Xyz) {
        return Err(Error::invalid(
            "completed_out",
            format!(
                "{}: needs .ply or .pcd (a label field marks the predicted points)",
                path.display()
            ),
        ));
    }
    Ok(format)
}

/// Writes a completed cloud to `path` (`.ply` or `.pcd` by extension): the points, their
/// normals and a `label` field, 0 seen and 1 predicted, with `viewpoint` as the camera.
pub fn write_completed(
    path: &std::path::Path,
    points: &[Vec3],
    normals: &[Vec3],
    labels: &[u32],
    viewpoint: Vec3,
) -> Result<()> {
    let format = completed_format(path)?;
    let bytes = crate::cloud::encode_labelled(points, normals, labels, format, viewpoint);
    crate::base::files::write_atomic(path, &bytes)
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
