"""Do grasps with many `ok` neighbours hold more often? A look at the pick benchmark's top 5.

    python python/benches/pick_neighbours.py RUN_DIR [RUN_DIR ...] [--bin BIN] [--radius 0.005]
        [--cos 0.7] [--pool 400] [--work DIR]

RUN_DIR is one `pick.py` run folder of single views (OUT/<config>-<gripper>, with `picks.csv`
and `pick.json`). Each view is scanned again as the run scanned it (the same settled object,
camera, noise and seed) and planned again with the run's flags and `--top POOL
--min-distance 0`: the best POOL `ok` poses, near-duplicates kept. For each executed grasp,
its neighbours are the pool's poses whose contact midpoint lies within `--radius` of its own
and whose approach is within `acos(--cos)` of its own. Each view's executed grasps are then
reordered by `logit(p_hold) + w · log(1 + neighbours)` for a few w, and the first grasps held
are counted against `plan`'s order (views gained / lost, two-sided sign test): what a
ranking that favoured grasps robust to a few millimetres of pose error could give. The
pool is capped, so a grasp ranked low has fewer neighbours in it: a look, not a measure.
ACCURACY.md ("Five trials at twelve views") has the figures.
"""

import argparse
import csv
import functools
import json
import math
import pathlib
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from graspmap.sim import picks as gpick
from scipy.stats import binomtest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def views(run: pathlib.Path, work: pathlib.Path):
    """(object, camera index, view folder, scan arguments) of every view of the run."""
    info = json.loads((run / "pick.json").read_text())
    s = info["settings"]
    masses = (s["masses"], gpick.read_masses(s["masses"])) if s["masses"] else None
    out = []
    for index, name in enumerate(info["objects"]):
        w = gpick._worlds([name], None, "m", s["collision"], s["seed"], s["mass"], masses, s["density"], s["table"])[0]
        w.index = index
        g = gpick._core_gripper(s["gripper"])
        settled = gpick._prepare((w, g, s["mu"], s["force"], s["shake"], s["seed"]))["settled"]
        centre = np.mean([p + gpick._rotation(q) @ o.centroid for o, (p, q) in zip(w.objects, settled)], axis=0)
        cams = gpick._camera_positions(centre, s["cameras"], s["camera_distance"], s["elevation"], index)
        for ci, c in enumerate(cams):
            folder = work / pathlib.Path(name).stem / str(ci)
            folder.mkdir(parents=True, exist_ok=True)
            scene = gpick._scene_toml(w, settled, folder)
            scan = ["scan", "--scene", scene, "--camera", gpick._fmt(c), "--look-at", gpick._fmt(centre),
                    "--noise", s["noise"], "--seed", str(s["seed"] + 1000 * index + ci)]  # fmt: skip
            out.append((name, ci, folder, scan))
    return out, s


def pool(binary, view, s, size):
    """Scans the view and plans it with near-duplicates kept; returns the pool's rows."""
    name, ci, folder, scan = view
    subprocess.run([binary, "-q", *map(str, scan), "--out", str(folder / "view.pcd")], check=True)
    subprocess.run([binary, "-q", "plan", str(folder / "view.pcd"), "--camera", "file", "--gripper", s["gripper"],
                    "--mu", repr(s["mu"]), *s["plan_args"], "--top", str(size), "--min-distance", "0",
                    "--out", str(folder / "pool")], check=True)  # fmt: skip
    with open(folder / "pool" / "plan.csv", newline="") as f:
        return name, ci, list(csv.DictReader(f))


def vec(row, names):
    return np.array([float(row[c]) for c in names])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "graspmap"))
    ap.add_argument("--radius", type=float, default=0.005)
    ap.add_argument("--cos", type=float, default=0.7)
    ap.add_argument("--pool", type=int, default=400)
    ap.add_argument("--work", default=None, help="where the views are kept [a temporary folder]")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for run in map(pathlib.Path, a.runs):
            work = pathlib.Path(a.work or tmp) / run.name
            todo, s = views(run, work)
            with ThreadPoolExecutor(2) as ex:
                pools = {(n, ci): rows for n, ci, rows in ex.map(functools.partial(pool, a.bin, s=s, size=a.pool), todo)}
            with open(run / "picks.csv", newline="") as f:
                executed = [r for r in csv.DictReader(f) if r["outcome"] in ("held", "dropped", "blocked")]
            by_view = {}
            for r in executed:
                rows = pools[(r["object"], int(r["camera"]))]
                mids = np.array([(vec(p, ("p1x", "p1y", "p1z")) + vec(p, ("p2x", "p2y", "p2z"))) / 2 for p in rows])
                approach = np.array([vec(p, ("ax", "ay", "az")) for p in rows])
                pose = vec(r, ("px", "py", "pz"))
                own = int(np.argmin([np.abs(vec(p, ("px", "py", "pz")) - pose).sum() for p in rows]))
                mid = (vec(r, ("p1x", "p1y", "p1z")) + vec(r, ("p2x", "p2y", "p2z"))) / 2
                near = (np.linalg.norm(mids - mid, axis=1) < a.radius) & (approach @ approach[own] > a.cos)
                p = min(max(float(r["p_hold"]), 1e-9), 1 - 1e-9)
                by_view.setdefault((r["object"], r["camera"]), []).append(
                    (int(r["rank"]), r["outcome"] == "held", math.log(p / (1 - p)), int(near.sum())))
            first = {k: min(v)[1] for k, v in by_view.items()}
            print(f"{run.name}: {len(by_view)} views, first grasp held in plan's order {np.mean(list(first.values())):.1%}")
            for w in (0.25, 0.5, 1.0):
                moved = {k: max(v, key=lambda g: (g[2] + w * math.log1p(g[3]), -g[0]))[1] for k, v in by_view.items()}
                up = sum(moved[k] and not first[k] for k in first)
                down = sum(first[k] and not moved[k] for k in first)
                p = binomtest(up, up + down).pvalue if up + down else 1.0
                print(f"  w {w}: first grasp held {np.mean(list(moved.values())):.1%}, gained {up} / lost {down} (p = {p:.3f})")


if __name__ == "__main__":
    main()
