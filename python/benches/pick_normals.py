"""Would the true contact normals rank the pick benchmark's top 5 better than `plan` did?

    python python/benches/pick_normals.py RUN_DIR [RUN_DIR ...] [--samples 200000]

RUN_DIR is one `pick.py` run folder of single views or whole objects (OUT/<config>-<gripper>,
with `picks.csv` and `pick.json`). For every executed grasp that held or dropped, each
contact's normal is read off the object's mesh in its settled pose (the mean face normal of
the 8 nearest of `--samples` surface samples) and compared with the contact line: the angle
between the line and the inward normal at each contact, the larger of the two printed by
bins with the share held. Then each view's executed grasps are reordered with those whose
larger angle exceeds T degrees last (`plan`'s order otherwise), and the first grasps held
are counted: what a feature that knew the true surface at the contacts could give.
ACCURACY.md ("Five trials at twelve views") has the figures.
"""

import argparse
import csv
import itertools
import json
import pathlib

import numpy as np
import trimesh
from graspmap.sim import picks
from scipy.spatial import cKDTree


def surface_normal(tree, normals, p):
    """The mean face normal of the 8 surface samples nearest each point."""
    _, near = tree.query(p, k=8)
    n = normals[near].sum(axis=1)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def contact_angles(run: pathlib.Path, samples: int) -> list:
    """(object, camera, rank, held, larger angle in degrees) of each executed grasp."""
    info = json.loads((run / "pick.json").read_text())
    with open(run / "picks.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["outcome"] in ("held", "dropped")]
    out = []
    for name in sorted({r["object"] for r in rows}):
        placed = info["objects"][name]["objects"][0]["settled"]
        mesh = trimesh.load(name, force="mesh")
        x, y, z, w = placed["quaternion_xyzw"]
        mesh.vertices = mesh.vertices @ picks._rotation((w, x, y, z)).T + placed["position"]
        points, faces = trimesh.sample.sample_surface(mesh, samples, seed=1)
        tree, normals = cKDTree(points), mesh.face_normals[faces]
        mine = [r for r in rows if r["object"] == name]
        p1 = np.array([[float(r[c]) for c in ("p1x", "p1y", "p1z")] for r in mine])
        p2 = np.array([[float(r[c]) for c in ("p2x", "p2y", "p2z")] for r in mine])

        u = p2 - p1
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        a1 = np.degrees(np.arccos(np.clip(-(surface_normal(tree, normals, p1) * u).sum(axis=1), -1, 1)))
        a2 = np.degrees(np.arccos(np.clip((surface_normal(tree, normals, p2) * u).sum(axis=1), -1, 1)))
        for r, a in zip(mine, np.maximum(a1, a2)):
            out.append((name, r["camera"], int(r["rank"]), r["outcome"] == "held", float(a)))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--samples", type=int, default=200000)
    a = ap.parse_args()
    for run in map(pathlib.Path, a.runs):
        grasps = contact_angles(run, a.samples)
        angle = np.array([g[4] for g in grasps])
        held = np.array([g[3] for g in grasps])
        print(f"{run.name}: {len(grasps)} executed grasps that held or dropped")
        edges = [0, 10, 20, 30, 45, 90, 180]
        for lo, hi in itertools.pairwise(edges):
            inside = (angle > lo) & (angle <= hi)
            if inside.any():
                print(f"  larger contact angle {lo:>3}–{hi:<3}°: {held[inside].mean():6.1%} held of {inside.sum()}")
        views = {}
        for g in grasps:
            views.setdefault((g[0], g[1]), []).append(g)
        first = np.mean([min(v, key=lambda g: g[2])[3] for v in views.values()])
        print(f"  first grasp held in plan's order: {first:.1%} of {len(views)} views")
        for t in (20, 30, 45):
            moved = np.mean([min(v, key=lambda g: (g[4] > t, g[2]))[3] for v in views.values()])
            print(f"  first grasp held, those over {t}° last: {moved:.1%}")


if __name__ == "__main__":
    main()
