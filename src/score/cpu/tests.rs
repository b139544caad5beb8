//! The CPU passes against their uncut twins: sums over every point in point order.

use glam::{Quat, Vec3};

use super::*;
use crate::base::rng::SplitMix64;
use crate::cloud::generate::{generate, Shape};
use crate::gripper::Gripper;

/// The contact patches of the pose `t` summed over every object point in the scene's order
/// (no blocks, no hierarchy), the limits from the extremes found.
fn uncut_patches(scene: &Scene, regions: &Regions<'_>, t: &Transform, ex: &Extremes) -> Patches {
    let mut p = Patches::default();
    let (lim1, lim2) = (ex.x_max - regions.depth, ex.x_min + regions.depth);
    for i in 0..scene.normals.len() {
        let q = t.apply(scene.x[i], scene.y[i], scene.z[i]);
        if !regions.closing(q) {
            continue;
        }
        let n = scene.normals[i];
        let nx = t.c.dot(n);
        if q.x >= lim1 {
            p.sum_p1 += scene.point(i);
            p.sum_n1 += if nx >= 0.0 { n } else { -n };
            p.count1 += 1;
        }
        if q.x <= lim2 {
            p.sum_p2 += scene.point(i);
            p.sum_n2 += if nx <= 0.0 { n } else { -n };
            p.count2 += 1;
        }
    }
    p
}

#[test]
fn patches_over_the_classified_leaves_are_the_uncut_sums_bit_for_bit() {
    let mut rng = SplitMix64::new(11);
    let mut f = || rng.next_f64() as f32 * 2.0 - 1.0;
    let (points, normals) = generate(Shape::Apple, 6000, 0.0005, 3);
    let (cube, _) = generate(Shape::Box(Vec3::splat(0.03)), 800, 0.0, 0);
    let obstacles: Vec<Vec3> = cube
        .iter()
        .map(|p| *p + Vec3::new(0.0, 0.09, 0.0))
        .collect();
    let scene = Scene::new(&points, &normals, &obstacles);
    let mut compared = 0;
    for gripper in [Gripper::default(), Gripper::resolve("franka-hand").unwrap()] {
        let params = ScoreParams {
            gripper,
            mu: 0.5,
            contact_depth: 0.002,
            com: Vec3::ZERO,
            largest_feature: 0.09,
            peduncle: Vec3::Z,
            hold: Default::default(),
        };
        let regions = Regions::new(&params);
        for _ in 0..3000 {
            let rotation = Quat::from_xyzw(f(), f(), f(), f()).normalize();
            let a = rotation * Vec3::Z;
            let pose = Pose {
                origin: -a * (0.03 + 0.03 * f().abs()) + Vec3::new(f(), f(), f()) * 0.01,
                rotation,
            };
            let t = Transform::new(&pose.frame());
            let mut leaves = Vec::new();
            let ex = extremes_and_leaves(&scene, &regions, &t, &mut leaves);
            if ex.collision || ex.count == 0 {
                continue;
            }
            let got = patches(&scene, &regions, &t, &ex, &mut leaves);
            let want = uncut_patches(&scene, &regions, &t, &ex);
            let sums = |p: &Patches| (p.sum_p1, p.sum_n1, p.count1, p.sum_p2, p.sum_n2, p.count2);
            assert_eq!(sums(&got), sums(&want), "{pose:?}");
            compared += 1;
        }
    }
    assert!(compared > 1500, "most poses hold points: {compared}");
}
