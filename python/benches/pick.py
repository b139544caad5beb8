"""The pick benchmark (issue 28, SPEC §13 "Pick trials"; ACCURACY.md "From one view to a held
grasp"): the sixteen YCB meshes of ../shared/data/ycb (masses from its masses.csv) and the
project's generated shapes (apple, cube, box, sphere, tray, a 17 mm cube, a 6 mm plate of
8 × 5 cm; 500 kg/m³), each alone on a table, seen by 4 cameras (0.55 m, 35°), noiseless and
with kinect noise, planned by `graspmap plan VIEW --camera file` with its defaults (it is not
told the mass), its top 5 executed in MuJoCo with the real mass; for jaw-100 and
franka-hand; the whole objects (20 000 points each with the table, no camera); and a
three-object scene.

    python python/benches/pick.py [--bin target/release/graspmap] [--out target/pick-bench]
        [--grippers jaw-100,franka-hand] [--configs view,kinect,whole,scene]
        [--objects 013_apple,cube,...] [--plan-args "..."] [--workers 2] [--cameras 4]
        [--tell mass,com]

writes OUT/<config>-<gripper>/picks.csv and pick.json, OUT/results.json, and prints the
Markdown tables of ACCURACY.md (per object: top-1 held, held within the top 5, blocked, no
grasp, plan time p50, and over all executed grasps the share held beside the mean `p_hold`
planned; the totals, with the top-1 rate's 95 % Wilson interval; and where the first grasps
fail). `--cameras 12` sees each object from 12 azimuths instead of 4 (three times
the views, for a tighter interval). `--tell mass,com` tells `plan` each lone object's true
mass and settled centre of mass (what knowing them is worth; the scene is planned as it is).
"""

import argparse
import csv
import json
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
sys.path.insert(0, str(ROOT / "python" / "tests"))
from shapes import tray, write_obj

YCB = ROOT.parent / "shared" / "data" / "ycb"
GENERATED = {
    "apple": ["apple"],
    "cube": ["cube"],
    "box": ["box"],
    "sphere": ["sphere"],
    "tray": None,  # gen tray's surface is open: the same tray as a closed mesh (shapes.tray)
    "cube_17mm": ["box", "--size", "0.017,0.017,0.017"],
    "plate_6mm": ["box", "--size", "0.08,0.05,0.006"],
}
CONFIGS = {
    "view": {"noise": None, "whole": False},
    "kinect": {"noise": "kinect", "whole": False},
    "whole": {"noise": None, "whole": True},
}
SCENE = [("013_apple", (-0.09, -0.05, 0.0), 0), ("004_sugar_box", (0.06, -0.06, 0.0), 20),
         ("007_tuna_fish_can", (0.0, 0.1, 0.0), 0)]  # fmt: skip


def meshes(binary, folder: pathlib.Path, names):
    """The benchmark's objects as mesh files: YCB's by path, the generated ones written."""
    out = []
    for f in sorted(YCB.glob("*.ply")):
        if names is None or f.stem in names:
            out.append(f)
    folder.mkdir(parents=True, exist_ok=True)
    for name, args in GENERATED.items():
        if names is not None and name not in names:
            continue
        path = folder / (f"{name}.ply" if args else f"{name}.obj")
        if args is None:
            write_obj(path, *tray(0.04, 0.03, 0.01, 0.04))
        elif not path.exists():
            subprocess.run([str(binary), "-q", "gen", *args, "--mesh", "--out", str(path)], check=True)
        out.append(path)
    return out


def scene_file(folder: pathlib.Path) -> pathlib.Path:
    """Three YCB objects side by side on the table (SPEC §15's scene format), each standing
    as its mesh frame has it, its volume centroid over the given point and turned about z."""
    lines = ["[table]", "height = 0.0", "size = [1.0, 1.0]"]
    for stem, at, yaw in SCENE:
        mesh = (YCB / (stem + ".ply")).resolve()
        v, f = graspmap.load_mesh(mesh)
        c = gpick._centroid(v, f)
        t = np.radians(yaw)
        turned = np.array([np.cos(t) * c[0] - np.sin(t) * c[1], np.sin(t) * c[0] + np.cos(t) * c[1]])
        x, y = np.asarray(at[:2]) - turned
        lines += ["", "[[object]]", f'mesh = "{mesh}"', f"position = [{x:.6f}, {y:.6f}, 0.0]",
                  f"rpy = [0, 0, {yaw}]"]
    path = folder / "scene.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def wilson(held: int, n: int, z: float = 1.96) -> tuple:
    """The 95 % Wilson score interval of a rate of `held` in `n` (as fractions)."""
    if n == 0:
        return (0.0, 1.0)
    p = held / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (centre - half, centre + half)


def row_figures(figures: dict) -> str:
    pct = lambda v: "–" if v is None else f"{100 * v:.0f} %"
    return (f"{pct(figures['top1_held_rate'])} | {pct(figures['held_within_top5'])} | "
            f"{pct(figures['blocked_rate'])} | {pct(figures['no_grasp_rate'])} | "
            f"{figures['plan_ms']['p50']:.0f} ms")


#: The classes of a dropped first grasp, in the order they are tested (ACCURACY.md).
CLASSES = ("collides", "shallow", "heavy", "lever", "edge", "other")


def classify(row: dict, info: dict, gripper: dict, mu: float, scorer) -> str:
    """Why a dropped grasp dropped, from its pose rescored on the whole object (the mesh
    sampled to 20 000 points in its settled pose, its true centre of mass): `collides` (not
    `ok` on the true object), `shallow` (the contacts' midpoint within 5 mm of the fingertips),
    `heavy` (2 μ F below twice the weight), `lever` (gravity's torque about the contact line
    above half the pads' torsional friction, 2 × 0.005 m × F), `edge` (the true contacts
    need more friction than μ: mu_min > μ), else `other`."""
    obj = info["object"]
    mesh, mass = obj["object"], obj["mass_kg"]
    pos = np.array([float(row[c]) for c in ("ox", "oy", "oz")])
    q = [float(row[c]) for c in ("oqw", "oqx", "oqy", "oqz")]
    r = gpick._rotation(q)
    cloud = graspmap.load(mesh, sample=20000, seed=0)
    v, f = graspmap.load_mesh(mesh)
    com = r @ gpick._centroid(v, f) + pos
    pts = np.asarray(cloud.points, dtype=np.float64) @ r.T + pos
    nrm = np.asarray(cloud.normals, dtype=np.float64) @ r.T
    pose = np.array([[float(row[c]) for c in gs.POSE_COLUMNS]])
    m = scorer.score(pts.astype(np.float32), pose, normals=nrm.astype(np.float32), mu=mu,
                     com=com.tolist(), gripper=info["gripper"])
    if m["status"][0] != "ok":
        return "collides"
    force = gripper["force"]
    p1 = np.array([m["p1x"][0], m["p1y"][0], m["p1z"][0]])
    p2 = np.array([m["p2x"][0], m["p2y"][0], m["p2z"][0]])
    mid = (p1 + p2) / 2
    rot = gpick._rotation(gs.model.quat_wxyz(pose[0, 3:]))
    pad = gripper["pad"]
    tip = pad["z0"] + pad["length"] - rot[:, 2] @ (mid - pose[0, :3])
    u = (p2 - p1) / np.linalg.norm(p2 - p1)
    lever = abs(np.cross(com - mid, [0, 0, -1.0]) @ u)
    if tip < 0.005:
        return "shallow"
    if 2 * mu * force < 2 * mass * 9.81:
        return "heavy"
    if mass * 9.81 * lever > 0.5 * 2 * 0.005 * force:
        return "lever"
    if m["mu_min"][0] > mu:
        return "edge"
    return "other"


def failures(folder: pathlib.Path) -> dict:
    """How the first grasps that were not held failed: blocked, no grasp, or dropped — and
    each dropped one's class (`classify`)."""
    info = json.loads((folder / "pick.json").read_text())
    groups = info.get("objects") or {}
    gripper = info["settings"]["gripper_boxes"]
    mu = info["settings"]["mu"]
    scorer = graspmap.Scorer(backend="cpu")
    counts = {"blocked": 0, "none": 0, **{f"dropped: {c}": 0 for c in CLASSES}}
    with open(folder / "picks.csv") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        if r["rank"] != "1" or r["outcome"] == "held":
            continue
        if r["outcome"] != "dropped":
            counts[r["outcome"]] += 1
        elif r["object"] in groups:
            o = groups[r["object"]]["objects"][0]
            c = classify(r, {"object": o, "gripper": info["settings"]["gripper"]}, gripper, mu, scorer)
            counts[f"dropped: {c}"] += 1
    return counts


def calibration(folder: pathlib.Path) -> dict:
    """Per object, over every executed grasp (all ranks): how many, the share held, and the
    mean `p_hold` that `plan` gave them, a check of the model's calibration on planned grasps."""
    rows = {}
    with open(folder / "picks.csv") as f:
        for r in csv.DictReader(f):
            if r["outcome"] in ("held", "dropped", "blocked") and r.get("p_hold"):
                rows.setdefault(r["object"], []).append((r["outcome"] == "held", float(r["p_hold"])))
    return {obj: (len(v), float(np.mean([h for h, _ in v])), float(np.mean([p for _, p in v])))
            for obj, v in rows.items()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=ROOT / "target" / "release" / "graspmap", type=pathlib.Path)
    ap.add_argument("--out", default=ROOT / "target" / "pick-bench", type=pathlib.Path)
    ap.add_argument("--grippers", default="jaw-100,franka-hand")
    ap.add_argument("--configs", default="view,kinect,whole,scene")
    ap.add_argument("--objects", default=None, help="stems to run (default: all 23)")
    ap.add_argument("--plan-args", default="", help="plan flags under test")
    ap.add_argument("--tell", default="", help="mass,com: tell plan the lone objects' true mass and centre of mass "
                    "(the scene is planned as it is)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--cameras", type=int, default=4, help="azimuths per object (and per scene)")
    a = ap.parse_args()
    a.out = a.out.resolve()
    os.environ["GRASPMAP_BIN"] = str(a.bin.resolve())
    names = None if a.objects is None else set(a.objects.split(","))
    objects = [os.fspath(m) for m in meshes(a.bin, a.out / "meshes", names)]
    results = {"objects": [pathlib.Path(m).stem for m in objects], "runs": {}}
    start = time.perf_counter()
    for gripper in a.grippers.split(","):
        for config in a.configs.split(","):
            folder = a.out / f"{config}-{gripper}"
            t = time.perf_counter()
            common = {"gripper": gripper, "plan_args": a.plan_args, "workers": a.workers,
                          "masses": YCB / "masses.csv", "density": 500.0}
            if config == "scene":
                p = gs.pick(scene=scene_file(a.out), cameras=a.cameras, **common)
            else:
                p = gs.pick(objects, cameras=a.cameras, noise=CONFIGS[config]["noise"],
                            whole=CONFIGS[config]["whole"], tell=a.tell, **common)
            p.write(folder)
            seconds = time.perf_counter() - t
            results["runs"][folder.name] = {"seconds": round(seconds, 1), "total": p.info["total"],
                                            "failures": failures(folder)}
            print(f"{folder.name}: {seconds:.0f} s, {p!r}", file=sys.stderr)
    results["seconds"] = round(time.perf_counter() - start, 1)
    (a.out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    print_tables(a.out, results)


def print_tables(out: pathlib.Path, results: dict):
    runs = results["runs"]
    print("| run | views | top-1 held | held within top 5 | blocked | no grasp | plan p50 | plan p95 | seconds "
          "| top-1 95 % interval |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, r in runs.items():
        t = r["total"]
        lo, hi = wilson(round(t["top1_held_rate"] * t["views"]), t["views"])
        print(f"| {name} | {t['views']} | {row_figures(t)} | {t['plan_ms']['p95']:.0f} ms | {r['seconds']:.0f} "
              f"| {100 * lo:.0f}–{100 * hi:.0f} % |")
    print(f"\nwhole benchmark: {results['seconds']:.0f} s\n")
    for name in runs:
        if name.startswith("scene"):
            continue
        info = json.loads((out / name / "pick.json").read_text())
        print(f"\n{name}: first-grasp failures {runs[name]['failures']}\n")
        cal = calibration(out / name)
        print("| object | top-1 held | within top 5 | blocked | no grasp | plan p50 | executed: held / mean p_hold |")
        print("|---|---|---|---|---|---|---|")
        for obj, f in info["objects"].items():
            n, held, p = cal.get(obj, (0, float("nan"), float("nan")))
            print(f"| {pathlib.Path(obj).stem} | {row_figures(f)} | {n}: {100 * held:.0f} % / {100 * p:.0f} % |")


if __name__ == "__main__":
    main()
