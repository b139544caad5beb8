//! The `occlusion` pass (SPEC §10), the CPU twin of the shader's: the gripper's finger
//! bodies and palm (and, when strict, the closing sweep) tested as volumes against the
//! cameras' depth images, with a tile pyramid to skip what is plainly free or hidden.

use glam::Vec3;

use super::{Extremes, Regions, Transform};
use crate::views::depth::{Camera, Views, FAR, MIN_AXIS_COSINE, TILE};

/// Loop steps (tiles, pixels, rows, boxes) one pose's occlusion test may take; past them the
/// pose is called `occluded` (the safe answer). It keeps every GPU invocation far below the
/// 65 535 loop iterations after which llvmpipe silently stops one.
pub const OCCLUSION_BUDGET: u32 = 16384;
/// Sub-boxes a box may be split into at once when several cameras each see part of it hidden.
pub const OCCLUSION_STACK: usize = 24;
/// `√2/2`, rounded up: a pixel's cone has at most this angular radius, in pixels.
pub const HALF_DIAGONAL: f32 = 0.7072;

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
    for ty in j_lo / TILE..=j_hi / TILE {
        *steps += 1;
        for tx in i_lo / TILE..=i_hi / TILE {
            *steps += 1;
            if *steps > OCCLUSION_BUDGET {
                return (true, footprint);
            }
            let nearest = views.images[(cam.tile_offset + ty * cam.tiles_x + tx) as usize];
            if nearest >= FAR {
                continue;
            }
            let u = (cam.i0 as f32 + (tx * TILE) as f32 + 0.5 * TILE as f32) * alpha;
            let v = (cam.j0 as f32 + (ty * TILE) as f32 + 0.5 * TILE as f32) * alpha;
            let ray = w + u * e1 + v * e2;
            let exit = ray_box_exit(o, ray, lo - grow_tile, hi + grow_tile);
            if exit < 0.0 || exit * ray.length() * slack_tile <= nearest + margin {
                continue;
            }
            for j in (ty * TILE).max(j_lo)..=(ty * TILE + TILE - 1).min(j_hi) {
                *steps += 1;
                for i in (tx * TILE).max(i_lo)..=(tx * TILE + TILE - 1).min(i_hi) {
                    *steps += 1;
                    if *steps > OCCLUSION_BUDGET {
                        return (true, footprint);
                    }
                    let depth = views.images[(cam.depth_offset + j * cam.width + i) as usize];
                    if depth >= FAR {
                        continue;
                    }
                    let u = (cam.i0 as f32 + i as f32 + 0.5) * alpha;
                    let v = (cam.j0 as f32 + j as f32 + 0.5) * alpha;
                    let ray = w + u * e1 + v * e2;
                    let exit = ray_box_exit(o, ray, lo - grow_pixel, hi + grow_pixel);
                    if exit >= 0.0 && exit * ray.length() * slack_pixel > depth + margin {
                        return (true, footprint);
                    }
                }
            }
        }
    }
    (false, footprint)
}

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
