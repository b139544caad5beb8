"""A depth camera's new frame (issue 48): ``graspmap.load`` of a view of points only (as a
camera gives it: ``plan`` estimates what normals it needs), then ``Scorer.plan``, p50 and
p95 over every view of a folder, stage by stage.

    graspmap-sim clutter ../shared/data/vgn/pile --scene pile --rounds 2 --noise dex --views --out DIR
    python python/benches/frame_speed.py DIR/views [--passes 3] [--gripper franka-hand]

The views are the clutter benchmark's (SPEC §18): 640 × 480 from GIGA's side view, about
200 000 points each, the camera in the file (``camera="file"``).
"""

import argparse
import pathlib
import time

import numpy as np

import graspmap


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("views", type=pathlib.Path, help="a folder of .pcd or .ply views")
    ap.add_argument("--passes", type=int, default=3, help="times each view is planned")
    ap.add_argument("--gripper", default="franka-hand")
    ap.add_argument("--backend", default="cpu")
    a = ap.parse_args()
    views = sorted([*a.views.glob("*.pcd"), *a.views.glob("*.ply")])
    if not views:
        raise SystemExit(f"no .pcd or .ply view in {a.views}")
    scorer = graspmap.Scorer(backend=a.backend)
    scorer.plan(graspmap.load(views[0]), camera="file", gripper=a.gripper)
    frames, loads, stages, points = [], [], {}, []
    for _ in range(a.passes):
        for v in views:
            t = time.perf_counter()
            cloud = graspmap.load(v)
            loaded = time.perf_counter()
            p = scorer.plan(cloud, camera="file", gripper=a.gripper)
            frames.append(time.perf_counter() - t)
            loads.append(loaded - t)
            points.append(len(cloud))
            for k, s in p["timings_s"].items():
                stages.setdefault(k, []).append(s)

    def q(v, x):
        return 1e3 * float(np.percentile(v, x))

    print(
        f"{len(views)} views of {int(np.median(points))} points (median), {len(frames)} frames, "
        f"{a.gripper}, {a.backend}"
    )
    print(f"a new frame (load + Scorer.plan): p50 {q(frames, 50):.1f} ms, p95 {q(frames, 95):.1f} ms")
    print(f"  {'load':8s} p50 {q(loads, 50):.1f} ms, p95 {q(loads, 95):.1f} ms")
    for k, v in stages.items():
        print(f"  {k:8s} p50 {q(v, 50):.1f} ms, p95 {q(v, 95):.1f} ms")


if __name__ == "__main__":
    main()
