//! What every completion method starts from: the support plane's frame, the seen points'
//! shadow and spacing, the cameras' depth images, and the test of a prediction against
//! them; and [`Prediction`], what a method returns.

use glam::{Vec2, Vec3};
use kiddo::{ImmutableKdTree, SquaredEuclidean};

use super::{
    Candidate, Input, INFLATE, MAX_PREDICTED, MAX_VIOLATIONS, MIN_PREDICTED_SPACING, MIN_RESIDUAL,
    MIN_TOP_COVERAGE,
};
use crate::cloud::plane::Plane;
use crate::error::Result;
use crate::views::Views;

/// A predicted point whose normal is turned towards a camera by more than this cosine lies
/// on the seen side, which the camera's own points describe.
const FACING: f32 = 0.1;

/// The lower and upper corners of 2-D points.
pub(super) fn bounds_2d(points: &[Vec2]) -> (Vec2, Vec2) {
    points.iter().fold(
        (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// The plane's frame: heights above it and coordinates in it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Frame {
    pub(super) n: Vec3,
    pub(super) e1: Vec3,
    pub(super) e2: Vec3,
    pub(super) offset: f32,
}

impl Frame {
    pub(super) fn new(plane: &Plane) -> Frame {
        let n = plane.normal;
        let e1 = n.any_orthonormal_vector();
        Frame {
            n,
            e1,
            e2: n.cross(e1),
            offset: plane.offset,
        }
    }

    pub(super) fn uv(&self, p: Vec3) -> Vec2 {
        Vec2::new(self.e1.dot(p), self.e2.dot(p))
    }

    pub(super) fn height(&self, p: Vec3) -> f32 {
        self.n.dot(p) + self.offset
    }

    pub(super) fn point(&self, uv: Vec2, h: f32) -> Vec3 {
        self.e1 * uv.x + self.e2 * uv.y + self.n * (h - self.offset)
    }

    pub(super) fn direction(&self, d: Vec2) -> Vec3 {
        self.e1 * d.x + self.e2 * d.y
    }
}

/// What the seen points tell every prediction: their frame, shadow and spacing, the
/// cameras' depth images and a tree to find the nearest seen point (a mirror image's fit).
pub(super) struct Evidence<'a> {
    pub(super) input: Input<'a>,
    pub(super) frame: Frame,
    pub(super) views: Views,
    pub(super) tree: ImmutableKdTree<f32, 3>,
    /// A predicted point within this of the observed surface along a camera's ray is seen
    /// already (metres).
    pub(super) near: f32,
    /// A predicted point more than this in front of the observed surface contradicts it.
    pub(super) tolerance: f32,
    /// The seen points' spacing.
    pub(super) spacing: f32,
    /// How far the unseen side is grown beyond the fit (metres): room for a fit a little
    /// smaller than the object.
    pub(super) inflate: f32,
    /// The points' top above the plane (99.5th percentile).
    pub(super) top: f32,
    /// The shadow's outline on the plane.
    pub(super) outline: Vec<Vec2>,
}

impl<'a> Evidence<'a> {
    pub(super) fn new(input: Input<'a>, plane: &Plane) -> Result<Evidence<'a>> {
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

    pub(super) fn nearest(&self, p: Vec3) -> f32 {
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
    pub(super) fn filter(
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
    pub(super) fn judge_and_grow<S>(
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
    pub(super) fn top_coverage(&self, lo: Vec2, hi: Vec2, inside: impl Fn(Vec2) -> bool) -> f32 {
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
    pub(super) fn residual(&self, sdf: impl Fn(Vec3) -> f32) -> f32 {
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
    pub(super) fn turned_cameras(&self, axis: Vec3) -> Vec<Vec3> {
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
    pub(super) fn facing_cameras(&self, centre: Vec3, sides: [Vec3; 2]) -> Vec<Vec3> {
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
    pub(super) fn sample_spacing(&self, area: f32) -> f32 {
        self.spacing
            .max(MIN_PREDICTED_SPACING)
            .max((area / MAX_PREDICTED as f32).sqrt())
    }

    pub(super) fn accept_primitive(&self, c: &mut Candidate, size: f32, share: f32) {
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
pub(super) struct Prediction {
    pub(super) candidate: Candidate,
    pub(super) points: Vec<Vec3>,
    pub(super) normals: Vec<Vec3>,
    pub(super) cameras: Vec<Vec3>,
}
