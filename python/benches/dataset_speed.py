"""How fast `graspmap-sim dataset` labels grasps (issue 31): one run over meshes, then a
Markdown table per object (grasps, held rate, blocked, seconds, grasps/s) and the total, as
BENCHMARKS.md records it.

    python python/benches/dataset_speed.py ../shared/data/ycb --masses ../shared/data/ycb/masses.csv \
        --grasps 2000 --workers 2 --out target/ds-jaw
    python python/benches/dataset_speed.py ... --ray        # one Ray task per object, local

Every object is made again (``redo``), so a rerun measures the same work; CoACD's
decompositions come from the cache (``GRASPMAP_CACHE``) after their first run.
"""

import argparse
import json
import os
import platform
import time

import graspmap.sim as gs


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("inputs", nargs="+")
    p.add_argument("--out", required=True)
    p.add_argument("--grasps", type=int, default=2000)
    p.add_argument("--gripper", default="jaw-100")
    p.add_argument("--masses")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--ray", action="store_true", help="a local Ray cluster of --workers CPUs")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    t0 = time.perf_counter()
    info = gs.dataset(
        a.inputs, a.out, grasps=a.grasps, gripper=a.gripper, masses=a.masses, workers=a.workers,
        seed=a.seed, ray="local" if a.ray else None, redo=True,
    )  # fmt: skip
    wall = time.perf_counter() - t0
    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores; gripper {a.gripper}, "
          f"{a.grasps} grasps per object, workers {a.workers}{', Ray' if a.ray else ''}")  # fmt: skip
    print()
    print("| object | collision | mass kg | held | blocked | seconds | grasps/s (one worker's) |")
    print("|---|---|---|---|---|---|---|")
    for stem, o in info["objects"].items():
        if o["status"] != "done":
            print(f"| {stem} | {o['status']}: {o.get('error', '')} |")
            continue
        print(
            f"| {stem} | {o['collision']} | {o['mass_kg']:.3f} | {100 * o['held_rate']:.1f} % | "
            f"{o['blocked']} | {o['seconds']:.1f} | {o['grasps'] / o['seconds']:.1f} |"
        )
    c = info["counts"]
    print()
    print(
        f"total: {c['grasps']} grasps, {c['held']} held ({100 * c['held'] / max(1, c['grasps']):.1f} %), "
        f"{info['grasps_per_s']} grasps/s while labelling, {wall:.0f} s wall (the call, whole)"
    )
    print(json.dumps({"grasps_per_s": info["grasps_per_s"], "wall_s": round(wall, 1), "counts": c}))


if __name__ == "__main__":
    main()
