"""Which measures predict grasps that hold (ACCURACY.md, SPEC §13): for each object, mapped
whole and from one camera, on the default shell and with `--radius auto`, the map's `ok`
poses executed in MuJoCo.

Per configuration: a 1 024 × 8 map (with pose noise 2 mm / 2°, 16 samples, for `p_ok` and
`q_fs_mean`); `--sample` random `ok` poses (seed 0) give the random-`ok` held rate, the
held rate in each decile of each measure's ranking and its ROC AUC; each measure's own top
20 `ok` poses are executed too for its top-10/20 held rate (blocked poses left out, as
`sim.json` does). `p_hold` comes from a model fitted on the pick trials of `hold_data.py`
without the object's own (leave one object out), when target/hold-data holds them.

    python python/benches/sim_accuracy.py [--bin target/release/graspmap] [--sample 300]
        [--objects apple,cube,...] [--out target/sim-accuracy]

writes `OUT/results.json` and prints the Markdown tables of ACCURACY.md.
"""

import argparse
import json
import pathlib
import subprocess
import sys
import time

import numpy as np

import graspmap
import graspmap.sim as gs

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python" / "tests"))
from shapes import tray, write_obj

YCB = ROOT.parent / "shared" / "data" / "ycb"
OBJECTS = {
    "apple": ("gen", "apple"),
    "cube": ("gen", "cube"),
    "box": ("gen", "box"),
    "tray": ("tray", None),
    "ycb apple": ("ycb", "013_apple"),
    "ycb orange": ("ycb", "017_orange"),
    "ycb rubiks cube": ("ycb", "077_rubiks_cube"),
    "ycb sugar box": ("ycb", "004_sugar_box"),
    "ycb bleach bottle": ("ycb", "021_bleach_cleanser"),
    "ycb bowl": ("ycb", "024_bowl"),
}
MEASURES = ["fca", "sdl", "sdw", "q_fs", "q_fsp", "p_ok", "q_fs_mean", "width", "mu_min", "tip_depth",
            "p_hold"]
#: The pick trials of `hold_data.py`: `p_hold` of each object comes from a model fitted on the
#: other objects' trials (leave one object out), when they are there.
HOLD_DATA = ROOT / "target" / "hold-data"
GRID = ["--directions", "1024", "--rolls", "8", "--pose-noise", "0.002,2", "--noise-samples", "16"]


def sh(*args):
    subprocess.run([str(a) for a in args], check=True, capture_output=True)


def mesh_of(name, tmp, binary):
    kind, arg = OBJECTS[name]
    if kind == "ycb":
        return YCB / f"{arg}.ply"
    path = tmp / f"{name}.ply"
    if kind == "gen":
        sh(binary, "gen", arg, "--mesh", "--out", path)
        return path
    return write_obj(tmp / "tray.obj", *tray(0.045, 0.04, 0.005, 0.035))


def ranked(values, lower_is_better):
    return -values if lower_is_better else values


def loo_model(stem: str, tmp: pathlib.Path):
    """`--hold-model` of a model fitted without `stem`'s trials (none without hold data)."""
    files = [f for f in sorted(HOLD_DATA.glob("*/*/*/trials.csv")) if f.parent.name != stem]
    if not files:
        return []
    out = tmp / f"model-without-{stem}.json"
    if not out.exists():
        graspmap.calibrate([str(f) for f in files], out=str(out))
    return ["--hold-model", out]


def run_config(binary, mesh, view, radius, tmp, sample, seed=0):
    v, _ = graspmap.load_mesh(mesh)
    centre = (v.min(0) + v.max(0)) / 2
    tag = f"{mesh.stem}-{view}-{radius}"
    if view == "whole":
        cloud, extra = mesh, ["--sample", "20000"]
    else:
        camera = centre + np.array([0.5, 0.0, 0.25])
        cloud = tmp / f"{tag}-view.ply"
        sh(binary, "scan", mesh, "--camera", ",".join(f"{c:.4f}" for c in camera), "--out", cloud, "--quiet")
        extra = ["--camera", "file"]
    out = tmp / tag
    radius_flag = ["--radius", "auto"] if radius == "auto" else []
    stem = {"ycb apple": "013_apple"}.get(mesh.stem, mesh.stem)
    sh(binary, "map", cloud, *GRID, *extra, *radius_flag, *loo_model(stem, tmp), "--backend", "cpu",
       "--no-render", "--quiet", "--out", out)
    m = graspmap.load_map(out)
    ok = np.flatnonzero(m["status"] == "ok")
    rng = np.random.default_rng(seed)
    random_rows = np.sort(rng.choice(ok, size=min(sample, len(ok)), replace=False))
    lower = {n for n, low in graspmap.RANKED_MEASURES if low}
    top_rows = {}
    for name in MEASURES:
        vals = ranked(m[name][ok].astype(np.float64), name in lower)
        order = np.lexsort((ok, -vals))
        top_rows[name] = ok[order[:40]]  # 40: room for blocked poses among the top 20
    rows = np.unique(np.concatenate([random_rows, *top_rows.values()]))
    poses = np.stack([m[c][rows] for c in gs.POSE_COLUMNS], axis=1)
    start = time.perf_counter()
    t = gs.simulate(mesh, poses, mu=m.info["mu"], workers=2, seed=seed)
    seconds = time.perf_counter() - start
    held = dict(zip(rows.tolist(), t["held"].tolist()))
    blocked = dict(zip(rows.tolist(), t["blocked"].tolist()))
    executed = [r for r in random_rows.tolist() if not blocked[r]]
    outcome = np.array([held[r] for r in executed], dtype=bool)
    result = {
        "object": mesh.stem,
        "view": view,
        "radius": radius,
        "ok_poses": len(ok),
        "collision": t.info["object"]["collision"],
        "sampled": len(random_rows),
        "executed_sampled": len(executed),
        "blocked_sampled": int(len(random_rows) - len(executed)),
        "random_ok": float(outcome.mean()) if len(outcome) else None,
        "trials": len(rows),
        "seconds": round(seconds, 1),
        "measures": {},
    }
    for name in MEASURES:
        vals = ranked(m[name][executed].astype(np.float32), name in lower)
        r = graspmap.ranking(vals.tolist(), outcome.tolist())
        order = np.lexsort((np.array(executed), -vals.astype(np.float64)))
        deciles = [float(outcome[chunk].mean()) if len(chunk) else None
                   for chunk in np.array_split(order, 10)]
        top = [row for row in top_rows[name].tolist() if not blocked[row]]
        result["measures"][name] = {
            "auc": r["auc"],
            "top10": float(np.mean([held[x] for x in top[:10]])),
            "top20": float(np.mean([held[x] for x in top[:20]])),
            "deciles": deciles,
        }
    return result


def pct(x):
    return "–" if x is None else f"{100 * x:.0f}"


def tables(results):
    head = "| object | view | shell | ok poses | random ok held | " + " | ".join(MEASURES) + " |"
    rule = "|" + "---|" * (5 + len(MEASURES))
    lines = ["### Top-10 / top-20 held (%)", "", head, rule]
    for r in results:
        cells = [f"{pct(r['measures'][n]['top10'])} / {pct(r['measures'][n]['top20'])}" for n in MEASURES]
        lines.append(f"| {r['object']} | {r['view']} | {r['radius']} | {r['ok_poses']} | "
                     f"{pct(r['random_ok'])} ({r['executed_sampled']}) | " + " | ".join(cells) + " |")
    lines += ["", "### ROC AUC for held over the sampled `ok` poses", "", head, rule]
    for r in results:
        cells = ["–" if r["measures"][n]["auc"] is None else f"{r['measures'][n]['auc']:.2f}" for n in MEASURES]
        lines.append(f"| {r['object']} | {r['view']} | {r['radius']} | {r['ok_poses']} | "
                     f"{pct(r['random_ok'])} ({r['executed_sampled']}) | " + " | ".join(cells) + " |")
    lines += ["", "### Held (%) per decile of the ranking, best decile first", "",
              "| object | view | shell | measure | deciles 1 … 10 |", "|---|---|---|---|---|"]
    for r in results:
        for n in ("q_fs", "fca", "mu_min", "width", "q_fs_mean"):
            d = " ".join(pct(x) for x in r["measures"][n]["deciles"])
            lines.append(f"| {r['object']} | {r['view']} | {r['radius']} | {n} | {d} |")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=ROOT / "target" / "release" / "graspmap", type=pathlib.Path)
    ap.add_argument("--sample", type=int, default=300)
    ap.add_argument("--objects", default=",".join(OBJECTS))
    ap.add_argument("--views", default="whole,camera")
    ap.add_argument("--radii", default="default,auto")
    ap.add_argument("--out", default=ROOT / "target" / "sim-accuracy", type=pathlib.Path)
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    results = []
    for name in a.objects.split(","):
        mesh = mesh_of(name, a.out, a.bin)
        for view in a.views.split(","):
            for radius in a.radii.split(","):
                r = run_config(a.bin, mesh, view, radius, a.out, a.sample)
                r["object"] = name
                results.append(r)
                print(json.dumps({k: r[k] for k in ("object", "view", "radius", "random_ok", "trials", "seconds")}),
                      file=sys.stderr, flush=True)
                (a.out / "results.json").write_text(json.dumps(results, indent=1))
    print(tables(results))


if __name__ == "__main__":
    main()
