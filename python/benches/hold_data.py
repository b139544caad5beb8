"""Pick trials of map poses for fitting `p_hold` (SPEC §16, issue 29): each object of the pick
benchmark (the sixteen YCB meshes with their masses, the generated shapes at 500 kg/m³)
stands on the table and settles as `graspmap-sim pick` places it; it is mapped with the
table as the support plane (`--plane 0,0,1,0 --radius auto`, its true mass), whole (the
mesh sampled to 20 000 points) and from one camera (`graspmap scan`, 0.55 m away, 35° up,
`--camera file`); random `ok` poses and each measure's best are executed on the table
(SPEC §13's pick protocol, `graspmap.sim.simulate(table=0)`); a view's centre of mass is
the one `plan` gives it (the hull of its points and their shadow on the table, by SciPy). One `trials.csv` per gripper,
view and object, carrying the map's columns (holding's features included) and `object`,
`gripper`: what `graspmap calibrate` reads. The shipped model is

    python python/benches/hold_data.py                       # target/hold-data/, ~20 min
    graspmap calibrate target/hold-data/*/*/*/trials.csv --out assets/hold_model.json

    python python/benches/hold_data.py [--bin target/release/graspmap] [--out target/hold-data]
        [--grippers jaw-100,franka-hand] [--views whole,view] [--sample 200] [--objects ...]

`--views whole,view,completed` adds views mapped with `--complete auto`, as `plan` completes
a view on a table (ACCURACY.md, "One camera is enough": a model fitted with them as well
ranked the pick benchmark no better, and is not shipped). `--map-mass plan` maps with the
mass `plan` assumes (500 kg/m³ × the hull) while the trials keep the true one (the same
section: that model ranked worse, and is not shipped).
"""

import argparse
import os
import pathlib
import subprocess
import sys
import time

import numpy as np

import graspmap
import graspmap.sim as gs
from graspmap.sim import picks as gpick

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python" / "benches"))
import pick as bench

#: Each measure's best `ok` poses executed beside the random ones (the tops rankings reach).
TOPS = {"q_fs": False, "mu_min": True, "fca": False, "width": False}


def placed_mesh(mesh: pathlib.Path, folder: pathlib.Path, mass, density, gripper) -> tuple:
    """The mesh in its settled pose on the table (as `pick` places and settles it), written
    as OBJ; and its mass."""
    masses = (bench.YCB / "masses.csv", gpick.read_masses(bench.YCB / "masses.csv"))
    worlds = gpick._worlds([os.fspath(mesh)], None, "m", "auto", 0, mass, masses, density, 0.0)
    g = graspmap.gripper(gripper)
    prepared = gpick._prepare((worlds[0], g, 0.5, g["force"], True, 0))
    (p, q), = prepared["settled"]
    obj = worlds[0].objects[0]
    v = obj.shape.vertices @ gpick._rotation(q).T + p
    out = folder / f"{mesh.stem}.obj"
    gpick._write_obj(out, v, obj.shape.faces)
    return out, obj.mass


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=ROOT / "target" / "release" / "graspmap", type=pathlib.Path)
    ap.add_argument("--out", default=ROOT / "target" / "hold-data", type=pathlib.Path)
    ap.add_argument("--grippers", default="jaw-100,franka-hand")
    ap.add_argument("--views", default="whole,view")
    ap.add_argument("--sample", type=int, default=200)
    ap.add_argument("--directions", type=int, default=512)
    ap.add_argument("--objects", default=None)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--map-mass", default="true", choices=["true", "plan"],
                    help="the mass the maps' holding features use: the object's true one, or what plan "
                         "assumes (500 kg/m³ × the hull; the trials keep the true mass)")
    a = ap.parse_args()
    a.out = a.out.resolve()
    names = None if a.objects is None else set(a.objects.split(","))
    meshes = bench.meshes(a.bin, a.out / "meshes", names)
    start = time.perf_counter()
    for gripper in a.grippers.split(","):
        for view in a.views.split(","):
            for mesh in meshes:
                folder = a.out / gripper / view / mesh.stem
                if not (folder / "trials.csv").exists():
                    trials(a, gripper, view, mesh, folder)
                    print(f"{gripper} {view} {mesh.stem}: {time.perf_counter() - start:.0f} s", file=sys.stderr)


def shadow_hull_centroid(view: pathlib.Path) -> np.ndarray:
    """The centre of mass `plan` gives a view's object: the volume centroid of the convex
    hull of its points (every k-th, at most 1 024) and their shadow on the table (z = 0)."""
    from scipy.spatial import ConvexHull

    p = np.asarray(graspmap.load(view).points, dtype=np.float64)
    p = p[:: max(1, -(-len(p) // 1024))]
    outline = p[ConvexHull(p[:, :2]).vertices] * [1.0, 1.0, 0.0]
    q = np.vstack([p, outline])
    hull = ConvexHull(q)
    inside = q[hull.vertices].mean(0)
    a, b, c = (q[hull.simplices[:, k]] - inside for k in range(3))
    v = np.abs(np.einsum("ij,ij->i", a, np.cross(b, c))) / 6.0
    return inside + (v[:, None] * (a + b + c) / 4.0).sum(0) / v.sum()


#: The camera of the `view` maps, from the object's centre of mass: 0.55 m, 35° up.
CAMERA = 0.55 * np.array([np.cos(np.radians(35.0)), 0.0, np.sin(np.radians(35.0))])


def trials(a, gripper: str, view: str, mesh: pathlib.Path, folder: pathlib.Path) -> None:
    import pandas as pd

    folder.mkdir(parents=True, exist_ok=True)
    placed, mass = placed_mesh(mesh, folder, None, 500.0, gripper)
    if view == "whole":
        cloud, extra = placed, ["--sample", "20000"]
    else:
        v, f = graspmap.load_mesh(placed)
        camera = gpick._centroid(v, f) + CAMERA
        cloud = folder / "view.ply"
        subprocess.run([str(a.bin), "-q", "scan", str(placed), "--camera", ",".join(f"{c:.6f}" for c in camera),
                        "--out", str(cloud)], check=True)
        if view == "completed":
            # The view completed as plan completes it; the centre of mass and volume are then
            # the completed cloud's (its hull and shadow), as plan gives them.
            extra = ["--camera", "file", "--complete", "auto"]
        else:
            extra = ["--camera", "file", "--com", ",".join(f"{c:.7g}" for c in shadow_hull_centroid(cloud))]
    m_dir = folder / "map"
    subprocess.run([str(a.bin), "-q", "map", str(cloud), *extra, "--plane", "0,0,1,0", "--radius", "auto",
                    "--directions", str(a.directions), "--rolls", "8", "--gripper", gripper,
                    *(["--mass", repr(mass)] if a.map_mass == "true" else []),
                    "--backend", "cpu", "--no-render", "--out", str(m_dir)], check=True)
    m = graspmap.load_map(m_dir)
    ok = np.flatnonzero(m["status"] == "ok")
    rows = set()
    if len(ok):
        rng = np.random.default_rng(0)
        rows = set(rng.choice(ok, size=min(a.sample, len(ok)), replace=False).tolist())
        for name, lower in TOPS.items():
            values = m[name][ok].astype(np.float64) * (1 if lower else -1)
            rows |= set(ok[np.lexsort((ok, values))[:20]].tolist())
    rows = np.array(sorted(rows), dtype=np.int64)
    cols = {}
    if len(rows):
        poses = np.stack([np.asarray(m[c])[rows] for c in gs.POSE_COLUMNS], axis=1).astype(np.float64)
        t = gs.simulate(placed, poses, mu=0.5, mass=mass, gripper=gripper, workers=a.workers, table=0.0)
        cols = {c: np.asarray(t[c]) for c in t}
        for c in m:
            if c not in cols:
                cols[c] = np.asarray(m[c])[rows]
        cols["pose"] = np.asarray(m["pose"])[rows]
    cols["object"] = np.array([mesh.stem] * len(rows), dtype=object)
    cols["gripper"] = np.array([gripper] * len(rows), dtype=object)
    cols["view"] = np.array([view] * len(rows), dtype=object)
    pd.DataFrame(cols).to_csv(folder / "trials.csv", index=False)


if __name__ == "__main__":
    main()
