"""Single views completed (SPEC §10 "Completion", issue 30; ACCURACY.md "Single views
completed"): each mesh of the pick benchmark standing on the table z = its lowest point, seen by 4
cameras (0.55 m, 35°, azimuths turned by the object's index as `graspmap-sim pick` turns
them), mapped with `--camera file --plane` and each `--complete` method (256 directions
× 8 rolls, CPU; the default shell, and `--radius auto`), and the same poses scored on the whole mesh (sampled to
20 000 points): false-ok is the share of the view's `ok` poses that collide with the whole
object, recall the share of the whole object's `ok` poses the view keeps `ok`; with the
method `auto` chose per view and the completion's time.

    python python/benches/completion.py [--bin target/release/graspmap]
        [--meshes target/pick-bench/meshes] [--methods none,symmetry,box,cylinder,auto]
        [--objects 004_sugar_box,...] [--out target/completion-bench]

`--meshes` is the folder `python/benches/pick.py` writes (the YCB meshes are read from
../shared/data/ycb, the generated ones from there). Writes OUT/results.json and prints the
tables.
"""

import argparse
import csv
import json
import math
import pathlib
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import trimesh

ROOT = pathlib.Path(__file__).resolve().parents[2]
YCB = ROOT.parent / "shared" / "data" / "ycb"
GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0


def run(*args):
    done = subprocess.run([str(a) for a in args], check=False, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, args))}: {done.stderr.strip()}")
    return done


def statuses(path):
    with open(path, newline="") as f:
        return [r["status"] for r in csv.DictReader(f)]


def cameras(centre, index, count=4, distance=0.55, elevation=35.0):
    out = []
    el = math.radians(elevation)
    for j in range(count):
        az = 2 * math.pi * (j + (index * GOLDEN) % 1.0) / count
        d = np.array(
            [math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)]
        )
        out.append(centre + distance * d)
    return out


def one(binary, mesh, index, methods, folder):
    m = trimesh.load(mesh, force="mesh")
    lo, hi = m.bounds
    centre = (lo + hi) / 2
    plane = f"0,0,1,{-float(lo[2])!r}"
    whole = folder / "whole.ply"
    rows = []
    for k, cam in enumerate(cameras(centre, index)):
        view = folder / f"view{k}.pcd"
        run(
            binary,
            "scan",
            mesh,
            "--camera",
            ",".join(repr(float(x)) for x in cam),
            "--look-at",
            ",".join(repr(float(x)) for x in centre),
            "--out",
            view,
        )
        for method in methods:
            for shell, radius in (("auto", ["--radius", "auto"]), ("default", [])):
                out = folder / f"{method}{k}{shell}"
                run(binary, "map", view, "--camera", "file", "--plane", plane, "--complete", method, *radius,
                "--directions", 256, "--rolls", 8, "--backend", "cpu", "--no-render", "--out", out)  # fmt: skip
                run(binary, "score", mesh, "--sample", 20000, "--poses", out / "map.csv", "--plane", plane,
                "--backend", "cpu", "--out", folder / f"w{method}{k}{shell}")  # fmt: skip
                sv = statuses(out / "map.csv")
                sw = statuses(folder / f"w{method}{k}{shell}" / "map.csv")
                info = json.loads((out / "map.json").read_text())
                c = info.get("completion") or {}
                rows.append({
                "object": pathlib.Path(mesh).stem, "camera": k, "method": method, "shell": shell,
                "chosen": c.get("method", method), "ok": sum(s == "ok" for s in sv),
                "false_ok": sum(a == "ok" and b == "collision" for a, b in zip(sv, sw)),
                "whole_ok": sum(b == "ok" for b in sw),
                "kept": sum(a == "ok" and b == "ok" for a, b in zip(sv, sw)),
                "seconds": c.get("seconds", 0.0), "predicted_points": c.get("predicted_points", 0),
            })  # fmt: skip
    del whole
    return rows


def main():
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "--bin", default=ROOT / "target" / "release" / "graspmap", type=pathlib.Path
    )
    ap.add_argument(
        "--meshes", default=ROOT / "target" / "pick-bench" / "meshes", type=pathlib.Path
    )
    ap.add_argument("--methods", default="none,symmetry,box,cylinder,auto")
    ap.add_argument("--objects", default=None)
    ap.add_argument(
        "--out", default=ROOT / "target" / "completion-bench", type=pathlib.Path
    )
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    methods = a.methods.split(",")
    meshes = sorted(YCB.glob("*.ply")) + sorted(
        p for p in a.meshes.glob("*") if p.suffix in (".ply", ".obj")
    )
    if a.objects:
        keep = set(a.objects.split(","))
        meshes = [m for m in meshes if m.stem in keep]
    if not meshes:
        sys.exit(
            "no meshes: run python/benches/pick.py first (it writes the generated ones) or give --meshes"
        )
    a.out.mkdir(parents=True, exist_ok=True)
    jobs = []
    with ThreadPoolExecutor(a.workers) as pool:
        for i, mesh in enumerate(meshes):
            folder = a.out / mesh.stem
            folder.mkdir(exist_ok=True)
            jobs.append(pool.submit(one, a.bin, mesh, i, methods, folder))
        rows = [r for j in jobs for r in j.result()]
    (a.out / "results.json").write_text(json.dumps(rows, indent=1))
    print(
        "| shell | method | views | ok poses | false-ok | recall | chosen | completion p50 / p95 |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for shell, method in [(sh, m) for sh in ("default", "auto") for m in methods]:
        rs = [r for r in rows if r["method"] == method and r["shell"] == shell]
        ok = sum(r["ok"] for r in rs)
        fo = sum(r["false_ok"] for r in rs)
        rec = sum(r["kept"] for r in rs) / max(1, sum(r["whole_ok"] for r in rs))
        chosen = {}
        for r in rs:
            chosen[r["chosen"]] = chosen.get(r["chosen"], 0) + 1
        sec = np.array([r["seconds"] for r in rs]) * 1e3
        print(f"| {shell} | {method} | {len(rs)} | {ok} | {100 * fo / max(1, ok):.2f} % ({fo}) | {100 * rec:.1f} % | "
              f"{', '.join(f'{k} {v}' for k, v in sorted(chosen.items()))} | "
              f"{np.percentile(sec, 50):.0f} / {np.percentile(sec, 95):.0f} ms |")  # fmt: skip
    print()
    print()
    print("Default shell, per object:")
    print("| object | " + " | ".join(f"{m}: false-ok, recall" for m in methods) + " |")
    print("|---|" + "---|" * len(methods))
    for obj in dict.fromkeys(r["object"] for r in rows):
        cells = []
        for method in methods:
            rs = [
                r
                for r in rows
                if r["object"] == obj
                and r["method"] == method
                and r["shell"] == "default"
            ]
            ok = sum(r["ok"] for r in rs)
            fo = sum(r["false_ok"] for r in rs)
            rec = sum(r["kept"] for r in rs) / max(1, sum(r["whole_ok"] for r in rs))
            tag = (
                "/".join(sorted({r["chosen"] for r in rs})) if method == "auto" else ""
            )
            cells.append(
                f"{100 * fo / max(1, ok):.1f} %, {100 * rec:.0f} %"
                + (f" ({tag})" if tag else "")
            )
        print(f"| {obj} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
