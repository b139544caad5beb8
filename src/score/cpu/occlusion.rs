//! The `occlusion` pass (SPEC §10), the CPU twin of the shader's: the gripper's finger
//! bodies and palm (and, when strict, the closing sweep) tested as volumes against the
//! cameras' depth images, with a tile pyramid to skip what is plainly free or hidden.

use glam::Vec3;
use wide::{f32x8, CmpGt, CmpLt};

use super::{Extremes, Regions, Transform, WIDE};
use crate::views::depth::{Camera, Views, FAR, MIN_AXIS_COSINE, TILE};

/// Loop steps (tiles, pixels, rows, boxes) one pose's occlusion test may take; past them the
/// pose is called `occluded` (the safe answer). It keeps every GPU invocation far below the
/// 65 535 loop iterations after which llvmpipe silently stops one.
pub const OCCLUSION_BUDGET: u32 = 16384;
/// Sub-boxes a box may be split into at once when several cameras each see part of it hidden.
pub const OCCLUSION_STACK: usize = 24;
/// `√2/2`, rounded up: a pixel's cone has at most this angular radius, in pixels.
pub const HALF_DIAGONAL: f32 = 0.7072;
/// Relative room for f32 rounding in [`box_unseen`]'s first look at a tile: the farthest a
/// point of the tile-grown box lies from the camera, `t_far (1 + √3 ρ)`, is taken this much
/// farther, so a tile whose nearest point lies beyond it is one the ray test would skip too.
pub const REACH_SLACK: f32 = 1e-4;

/// The distance along `d` (unnormalised) from `o` at which the ray leaves the box
/// `[lo, hi]`, or −1 when it misses the box.
pub fn ray_box_exit(o: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> f32 {
    let safe = |x: f32| if x.abs() < 1e-12 { 1e-12 } else { x };
    let inv = Vec3::new(1.0 / safe(d.x), 1.0 / safe(d.y), 1.0 / safe(d.z));
    let t1 = (lo - o) * inv;
    let t2 = (hi - o) * inv;
    let near = t1.min(t2).max_element();
    let far = t1.max(t2).min_element();
    if far < near.max(0.0) {
        -1.0
    } else {
        far
    }
}

/// Whether camera `cam` may see the box `[lo, hi]` (gripper coordinates of the pose `t`)
/// reach past its observed surface: some pixel the box covers holds a point, and the box's
/// far depth along that pixel's rays exceeds the pixel's depth by more than the margin. The
/// box is inflated by a pixel cone's radius at its far corner, so no box location is missed
/// (and at most a pixel too many is flagged); tiles whose far depth is in front of their
/// nearest point are skipped whole. Also returns the box's pixel footprint `α·t_far`.
pub fn box_unseen(
    views: &Views,
    cam: &Camera,
    t: &Transform,
    lo: Vec3,
    hi: Vec3,
    steps: &mut u32,
) -> (bool, f32) {
    let o = t.apply(cam.position[0], cam.position[1], cam.position[2]);
    let w = t.rotate(Vec3::from(cam.w));
    let e1 = t.rotate(Vec3::from(cam.e1));
    let e2 = t.rotate(Vec3::from(cam.e2));
    let alpha = cam.alpha;
    let mut t_far = 0.0f32;
    let mut u_lo = f32::INFINITY;
    let mut u_hi = f32::NEG_INFINITY;
    let mut v_lo = f32::INFINITY;
    let mut v_hi = f32::NEG_INFINITY;
    let mut whole = false;
    for corner in 0..8u32 {
        let x = Vec3::new(
            if corner & 1 == 0 { lo.x } else { hi.x },
            if corner & 2 == 0 { lo.y } else { hi.y },
            if corner & 4 == 0 { lo.z } else { hi.z },
        );
        let d = x - o;
        let dist = d.length();
        t_far = t_far.max(dist);
        let dw = d.dot(w);
        if dw <= MIN_AXIS_COSINE * dist {
            whole = true;
        } else {
            let u = d.dot(e1) / dw / alpha;
            let v = d.dot(e2) / dw / alpha;
            u_lo = u_lo.min(u);
            u_hi = u_hi.max(u);
            v_lo = v_lo.min(v);
            v_hi = v_hi.max(v);
        }
    }
    let footprint = alpha * t_far;
    let (width, height) = (cam.width as f32, cam.height as f32);
    let (mut i_lo, mut i_hi, mut j_lo, mut j_hi) = (0.0, width - 1.0, 0.0, height - 1.0);
    if !whole {
        i_lo = (u_lo.floor() - cam.i0 as f32 - 1.0).max(0.0);
        i_hi = (u_hi.floor() - cam.i0 as f32 + 1.0).min(width - 1.0);
        j_lo = (v_lo.floor() - cam.j0 as f32 - 1.0).max(0.0);
        j_hi = (v_hi.floor() - cam.j0 as f32 + 1.0).min(height - 1.0);
    }
    if i_lo > i_hi || j_lo > j_hi {
        return (false, footprint);
    }
    let (i_lo, i_hi, j_lo, j_hi) = (i_lo as u32, i_hi as u32, j_lo as u32, j_hi as u32);
    let rho_pixel = alpha * HALF_DIAGONAL;
    let rho_tile = rho_pixel * TILE as f32;
    let grow_pixel = Vec3::splat(t_far * rho_pixel);
    let grow_tile = Vec3::splat(t_far * rho_tile);
    let slack_pixel = 1.0 + rho_pixel * rho_pixel;
    let slack_tile = 1.0 + rho_tile * rho_tile;
    let margin = views.margin;
    let reach_tile = t_far * (1.0 + 3f32.sqrt() * rho_tile) * slack_tile * (1.0 + REACH_SLACK);
    for ty in j_lo / TILE..=j_hi / TILE {
        *steps += 1;
        for tx in i_lo / TILE..=i_hi / TILE {
            *steps += 1;
            if *steps > OCCLUSION_BUDGET {
                return (true, footprint);
            }
            let nearest = views.images[(cam.tile_offset + ty * cam.tiles_x + tx) as usize];
            if nearest >= FAR || reach_tile <= nearest + margin {
                continue;
            }
            let u = (cam.i0 as f32 + (tx * TILE) as f32 + 0.5 * TILE as f32) * alpha;
            let v = (cam.j0 as f32 + (ty * TILE) as f32 + 0.5 * TILE as f32) * alpha;
            let ray = w + u * e1 + v * e2;
            let exit = ray_box_exit(o, ray, lo - grow_tile, hi + grow_tile);
            if exit < 0.0 || exit * ray.length() * slack_tile <= nearest + margin {
                continue;
            }
            let (i_first, i_last) = ((tx * TILE).max(i_lo), (tx * TILE + TILE - 1).min(i_hi));
            let pixels = PixelRow {
                o,
                w,
                e1,
                e2,
                lo: lo - grow_pixel,
                hi: hi + grow_pixel,
                slack: slack_pixel,
                margin,
            };
            for j in (ty * TILE).max(j_lo)..=(ty * TILE + TILE - 1).min(j_hi) {
                *steps += 1;
                let start = (cam.depth_offset + j * cam.width + i_first) as usize;
                let depths = &views.images[start..=start + (i_last - i_first) as usize];
                let u0 = cam.i0 as f32 + i_first as f32;
                let v = (cam.j0 as f32 + j as f32 + 0.5) * alpha;
                if pixels.unseen(depths, u0, v, alpha, steps) {
                    return (true, footprint);
                }
            }
        }
    }
    (false, footprint)
}

/// A tile row's pixel test in [`box_unseen`], [`WIDE`] pixels at a time: each lane takes
/// the scalar test's operations in its order (the ray `w + u·e1 + v·e2`, [`ray_box_exit`]
/// of the grown box, the ray's length), so each lane is the scalar answer bit for bit.
struct PixelRow {
    o: Vec3,
    w: Vec3,
    e1: Vec3,
    e2: Vec3,
    lo: Vec3,
    hi: Vec3,
    slack: f32,
    margin: f32,
}

impl PixelRow {
    /// Whether a pixel of `depths` (at most [`WIDE`], the first at column `u0` less the
    /// image's `i0`, the row's `v` already scaled by `alpha`) sees the box reach past its
    /// depth by more than the margin, with `steps` counted as the scalar loop counts them:
    /// one per pixel, and `true` once they pass [`OCCLUSION_BUDGET`]; when it says `true`,
    /// `steps` is where the scalar loop stopped.
    fn unseen(&self, depths: &[f32], u0: f32, v: f32, alpha: f32, steps: &mut u32) -> bool {
        let s = f32x8::splat;
        let n = depths.len() as u32;
        let mut d = [FAR; WIDE];
        d[..depths.len()].copy_from_slice(depths);
        let depth = f32x8::from(d);
        // `i0 + i` as the scalar test adds it: whole numbers far below 2^24, so exact.
        let u = (s(u0) + f32x8::from(LANES) + s(0.5)) * s(alpha);
        let v = s(v);
        let ray = [
            s(self.w.x) + u * s(self.e1.x) + v * s(self.e2.x),
            s(self.w.y) + u * s(self.e1.y) + v * s(self.e2.y),
            s(self.w.z) + u * s(self.e1.z) + v * s(self.e2.z),
        ];
        let safe = |x: f32x8| x.abs().cmp_lt(s(1e-12)).blend(s(1e-12), x);
        let lt = |a: f32x8, b: f32x8| a.cmp_lt(b).blend(a, b);
        let gt = |a: f32x8, b: f32x8| a.cmp_gt(b).blend(a, b);
        let (o, lo, hi) = (self.o.to_array(), self.lo.to_array(), self.hi.to_array());
        let mut near = [s(0.0); 3];
        let mut far = [s(0.0); 3];
        for k in 0..3 {
            let inv = s(1.0) / safe(ray[k]);
            let t1 = (s(lo[k]) - s(o[k])) * inv;
            let t2 = (s(hi[k]) - s(o[k])) * inv;
            near[k] = lt(t1, t2);
            far[k] = gt(t1, t2);
        }
        let near = gt(near[0], gt(near[1], near[2]));
        let far = lt(far[0], lt(far[1], far[2]));
        let missed = far.cmp_lt(near.max(s(0.0)));
        let length = (ray[0] * ray[0] + ray[1] * ray[1] + ray[2] * ray[2]).sqrt();
        let hit = !missed
            & depth.cmp_lt(s(FAR))
            & (far * length * s(self.slack)).cmp_gt(depth + s(self.margin));
        let first_hit = (hit.move_mask() as u32).trailing_zeros().min(n);
        let past_budget = OCCLUSION_BUDGET.saturating_sub(*steps);
        let stop = first_hit.min(past_budget);
        if stop < n {
            *steps += stop + 1;
            return true;
        }
        *steps += n;
        false
    }
}

/// Lane `k` holds `k`: the column offsets of a [`PixelRow`].
const LANES: [f32; WIDE] = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];

const _: () = assert!(TILE as usize == WIDE, "a tile row is one set of lanes");

/// Whether some location of the box `[lo, hi]` may be unseen by every camera. One camera
/// decides at once; with several, a box that each camera sees partly hidden is halved along
/// its longest side until a camera sees a half whole, or the half is no larger than the
/// cameras' pixel footprint there (then it counts as unseen).
pub fn box_occluded(views: &Views, t: &Transform, lo: Vec3, hi: Vec3, steps: &mut u32) -> bool {
    let mut stack_lo = [Vec3::ZERO; OCCLUSION_STACK];
    let mut stack_hi = [Vec3::ZERO; OCCLUSION_STACK];
    stack_lo[0] = lo;
    stack_hi[0] = hi;
    let mut n = 1;
    while n > 0 {
        n -= 1;
        let (lo, hi) = (stack_lo[n], stack_hi[n]);
        let mut hidden = true;
        let mut footprint = 0.0f32;
        for cam in &views.cameras {
            *steps += 1;
            let (unseen, foot) = box_unseen(views, cam, t, lo, hi, steps);
            footprint = footprint.max(foot);
            if !unseen {
                hidden = false;
                break;
            }
        }
        if *steps > OCCLUSION_BUDGET {
            return true;
        }
        if !hidden {
            continue;
        }
        let size = hi - lo;
        if views.cameras.len() == 1 || size.max_element() <= footprint || n + 2 > OCCLUSION_STACK {
            return true;
        }
        let axis = if size.x >= size.y && size.x >= size.z {
            Vec3::X
        } else if size.y >= size.z {
            Vec3::Y
        } else {
            Vec3::Z
        };
        let mid = (lo + hi) * 0.5;
        stack_lo[n] = lo;
        stack_hi[n] = hi - axis * (hi - mid);
        stack_lo[n + 1] = lo + axis * (mid - lo);
        stack_hi[n + 1] = hi;
        n += 2;
    }
    false
}

/// Boxes the occlusion test may take: every box of a box gripper (each as its bounding
/// box in gripper coordinates) and two closing sweeps.
pub const OCCLUSION_BOXES: usize = 3 * crate::gripper::MAX_BOXES + 2;

/// The boxes of the gripper's bodies that [`occlusion`] tests, in its order: a jaw's two
/// finger bodies and palm, or each box of a box gripper (its bounding box in gripper
/// coordinates); the rest of the array is free for the strict closing sweeps.
fn body_boxes(r: &Regions<'_>) -> ([(Vec3, Vec3); OCCLUSION_BOXES], usize) {
    let mut boxes = [(Vec3::ZERO, Vec3::ZERO); OCCLUSION_BOXES];
    let mut count = 0;
    match r.solid {
        None => {
            boxes[..3].copy_from_slice(&r.jaw_boxes());
            count = 3;
        }
        Some(solid) => {
            for b in &solid.boxes {
                boxes[count] = (
                    Vec3::from_slice(&b.aabb_lo[..3]),
                    Vec3::from_slice(&b.aabb_hi[..3]),
                );
                count += 1;
            }
        }
    }
    (boxes, count)
}

/// Whether [`occlusion`] (not strict) says at its first look that the pose reaches no
/// unseen space: each body box has a camera that sees it whole, within the step budget.
/// Those are the very steps [`box_occluded`] takes before it would split a box, so `true`
/// is [`occlusion`]'s `false`; `false` leaves it undecided.
pub(super) fn seen_at_a_glance(views: &Views, regions: &Regions<'_>, t: &Transform) -> bool {
    let mut steps = 0u32;
    let (boxes, count) = body_boxes(regions);
    boxes[..count].iter().all(|&(lo, hi)| {
        let seen = views.cameras.iter().any(|cam| {
            steps += 1;
            !box_unseen(views, cam, t, lo, hi, &mut steps).0
        });
        seen && steps <= OCCLUSION_BUDGET
    })
}

/// Whether the pose reaches unseen space (SPEC §10): a finger body or the palm, and with
/// `strict` the closing sweep between each finger's inner face and its contact patch (more
/// than `ε + α·t` beyond the patch; the whole closing region when it holds no point).
pub fn occlusion(views: &Views, regions: &Regions<'_>, t: &Transform, ex: &Extremes) -> bool {
    if views.cameras.is_empty() {
        return false;
    }
    let r = regions;
    let mut steps = 0u32;
    let (mut boxes, mut count) = body_boxes(r);
    if views.strict {
        if ex.count == 0 {
            boxes[count] = (
                Vec3::new(-r.h, -r.half_finger_width, r.z0),
                Vec3::new(r.h, r.half_finger_width, r.length),
            );
            count += 1;
        } else {
            let centre = Vec3::new(0.0, 0.0, 0.5 * (r.z0 + r.length));
            let mut slack = 0.0f32;
            for cam in &views.cameras {
                let o = t.apply(cam.position[0], cam.position[1], cam.position[2]);
                slack = slack.max(cam.alpha * o.distance(centre));
            }
            let beyond = views.margin + slack;
            if ex.x_max + beyond < r.h {
                boxes[count] = (
                    Vec3::new(ex.x_max + beyond, -r.half_finger_width, r.z0),
                    Vec3::new(r.h, r.half_finger_width, r.length),
                );
                count += 1;
            }
            if ex.x_min - beyond > -r.h {
                boxes[count] = (
                    Vec3::new(-r.h, -r.half_finger_width, r.z0),
                    Vec3::new(ex.x_min - beyond, r.half_finger_width, r.length),
                );
                count += 1;
            }
        }
    }
    boxes[..count]
        .iter()
        .any(|&(lo, hi)| box_occluded(views, t, lo, hi, &mut steps))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::base::rng::SplitMix64;

    /// The pixel loop [`PixelRow`] replaces, one pixel at a time.
    fn scalar_row(
        row: &PixelRow,
        depths: &[f32],
        u0: f32,
        v: f32,
        alpha: f32,
        steps: &mut u32,
    ) -> bool {
        for (k, &depth) in depths.iter().enumerate() {
            *steps += 1;
            if *steps > OCCLUSION_BUDGET {
                return true;
            }
            if depth >= FAR {
                continue;
            }
            let u = (u0 + k as f32 + 0.5) * alpha;
            let ray = row.w + u * row.e1 + v * row.e2;
            let exit = ray_box_exit(row.o, ray, row.lo, row.hi);
            if exit >= 0.0 && exit * ray.length() * row.slack > depth + row.margin {
                return true;
            }
        }
        false
    }

    #[test]
    fn a_pixel_row_in_lanes_is_the_scalar_loop_with_its_steps() {
        let mut rng = SplitMix64::new(7);
        let mut f = |lo: f32, hi: f32| lo + (hi - lo) * rng.next_f64() as f32;
        let (mut hits, mut budget) = (0, 0);
        for case in 0..20_000 {
            let w = Vec3::new(f(-0.05, 0.05), f(-0.05, 0.05), 1.0).normalize();
            let e1 = w.cross(Vec3::Y).normalize();
            let e2 = w.cross(e1);
            let lo = Vec3::new(f(-0.05, 0.0), f(-0.05, 0.0), f(0.3, 0.6));
            let row = PixelRow {
                o: Vec3::new(f(-0.01, 0.01), f(-0.01, 0.01), f(-0.01, 0.01)),
                w,
                e1,
                e2,
                lo,
                hi: lo + Vec3::new(f(0.0, 0.05), f(0.0, 0.05), f(0.0, 0.1)),
                slack: 1.0 + f(0.0, 1e-5),
                margin: f(0.0, 0.005),
            };
            let alpha = f(5e-4, 2e-3);
            let n = 1 + case % WIDE;
            let depths: Vec<f32> = (0..n)
                .map(|_| if f(0.0, 1.0) < 0.2 { FAR } else { f(0.3, 0.7) })
                .collect();
            let (u0, v) = ((f(-60.0, 60.0)).round(), f(-60.0, 60.0) * alpha);
            let start = if case % 5 == 0 {
                OCCLUSION_BUDGET + 1 - (case as u32 / 5) % 12
            } else {
                case as u32 % 1000
            };
            let (mut lanes, mut scalar) = (start, start);
            let got = row.unseen(&depths, u0, v, alpha, &mut lanes);
            let want = scalar_row(&row, &depths, u0, v, alpha, &mut scalar);
            assert_eq!((got, lanes), (want, scalar), "case {case}");
            hits += usize::from(want && scalar <= OCCLUSION_BUDGET);
            budget += usize::from(scalar > OCCLUSION_BUDGET);
        }
        assert!(
            hits > 1000 && budget > 500,
            "both ways out are taken: {hits}, {budget}"
        );
    }
}
