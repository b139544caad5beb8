"""Online planning's speed (issue 21): ``Scorer.plan`` on one view, p50 and p95 over warm
calls, stage by stage, and ``graspmap plan`` as a process.

    python python/benches/plan_speed.py [--calls 100] [--backend cpu] [--depth-scale 0]

The view is ``graspmap demo``'s table scene: a generated apple, box and sphere on a
60 × 50 cm table, seen by a 640 × 480 ``scan --scene`` camera (labels, normals and the
camera in the PLY), planned with ``camera="file"`` so that occlusion applies (``--camera none``:
without occlusion) and each object's unseen side is completed (``--complete none``: not).
"""

import argparse
import os
import pathlib
import subprocess
import tempfile
import time

import numpy as np

import graspmap

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("GRASPMAP_BIN", ROOT / "target" / "release" / "graspmap"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--calls", type=int, default=100)
    ap.add_argument("--backend", default="cpu")
    ap.add_argument("--camera", default="file", help="file (occlusion from the view's camera) or none")
    ap.add_argument("--complete", default=None, help="plan's completion (default: auto on the table; none: off)")
    ap.add_argument("--depth-scale", type=float, default=None,
                    help="plan's depth-scale check (default: plan's own, 0.03; 0: off)")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        d = pathlib.Path(d)
        subprocess.run([BIN, "-q", "demo", "--out", d / "demo"], check=True)
        path = d / "demo" / "scene" / "view.ply"
        cloud = graspmap.load(path)
        scorer = graspmap.Scorer(backend=a.backend)
        camera = None if a.camera == "none" else a.camera
        flags = [] if camera is None else ["--camera", camera]
        extra = {} if a.complete is None else {"complete": a.complete}
        if a.depth_scale is not None:
            extra["depth_scale"] = a.depth_scale
            flags += ["--depth-scale", str(a.depth_scale)]
        scorer.plan(cloud, camera=camera, **extra)
        walls, stages = [], {}
        for _ in range(a.calls):
            t = time.perf_counter()
            p = scorer.plan(cloud, camera=camera, **extra)
            walls.append(time.perf_counter() - t)
            for k, v in p["timings_s"].items():
                stages.setdefault(k, []).append(v)
        q = lambda v, x: 1e3 * float(np.percentile(v, x))
        print(f"view: {len(np.asarray(cloud.points))} points, {len(p['objects'])} objects, "
              f"{sum(o['poses_scored'] for o in p['objects'])} poses scored per call")
        print(f"Scorer.plan ({a.backend}, {a.calls} warm calls): p50 {q(walls, 50):.1f} ms, p95 {q(walls, 95):.1f} ms")
        for k, v in stages.items():
            print(f"  {k:8s} p50 {q(v, 50):.1f} ms, p95 {q(v, 95):.1f} ms")
        runs = []
        for _ in range(10):
            t = time.perf_counter()
            subprocess.run([BIN, "-q", "plan", path, *flags, "--backend", a.backend, "--out", d / "p"],
                           check=True)
            runs.append(time.perf_counter() - t)
        print(f"graspmap plan (process, 10 runs): p50 {q(runs, 50):.1f} ms, p95 {q(runs, 95):.1f} ms")


if __name__ == "__main__":
    main()
