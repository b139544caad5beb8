"""Two pick benchmark runs compared view by view: ACCURACY.md's "+a / −b" and the sign test's p.

    python python/benches/pick_compare.py BASE NEW [--runs view-jaw-100,kinect-jaw-100]

BASE and NEW are `python/benches/pick.py --out` folders of the same views (the same objects,
`--cameras` and seed). For each run folder both hold (`view-jaw-100`, `scene-franka-hand`, …;
`--runs` picks some) it prints the first grasp held, some grasp of the top 5 held and the
blocked share of the executed grasps, BASE → NEW, and the first grasps gained and lost: views
whose first grasp held in NEW and not in BASE, and the reverse. A view is an object's (a
scene's) camera, the object known by its file name. Last, over all those runs, the gains and losses and the two-sided sign
test's p (the exact binomial with p = ½): how likely so lopsided a split is if the change
did nothing.
"""

import argparse
import csv
import math
import pathlib
import sys

from graspmap.sim.picks import _figures

RUNS = ("view-jaw-100", "kinect-jaw-100", "whole-jaw-100", "scene-jaw-100",
        "view-franka-hand", "kinect-franka-hand", "whole-franka-hand", "scene-franka-hand")


def views(run: pathlib.Path) -> dict:
    """A run folder's views: (object or scene file name, camera) → its rows in rank order, each
    `{"outcome", "plan_ms"}` (the generated meshes and the scene lie in each run's own folder,
    so the name, not the path)."""
    out: dict = {}
    with open(run / "picks.csv", newline="") as f:
        for r in csv.DictReader(f):
            key = (pathlib.Path(r.get("scene") or r["object"]).name, int(r["camera"]))
            row = {"outcome": r["outcome"], "plan_ms": float(r["plan_ms"])}
            out.setdefault(key, []).append((int(r["rank"]), row))
    return {k: [row for _, row in sorted(v, key=lambda x: x[0])] for k, v in out.items()}


def figures(v: dict) -> tuple:
    """First grasp held, some grasp of the top 5 held, blocked share of executed grasps: the
    figures `graspmap.sim.picks` gives a run (`Picks.info`)."""
    f = _figures(list(v.values()))
    return f["top1_held_rate"], f["held_within_top5"], f["blocked_rate"] or 0.0


def _held(rows: list) -> bool:
    return rows[0]["outcome"] == "held"


def gained_lost(base: dict, new: dict) -> tuple:
    """First grasps held in `new` and not in `base`, and the reverse, over the shared views."""
    if base.keys() != new.keys():
        only = sorted(set(base) ^ set(new))[:3]
        raise ValueError(f"the runs saw different views (e.g. {only}): compare runs of the same views")
    up = sum(_held(new[k]) and not _held(base[k]) for k in base)
    down = sum(_held(base[k]) and not _held(new[k]) for k in base)
    return up, down


def sign_test(up: int, down: int) -> float:
    """Two-sided exact sign test: 2 · P(X ≤ min(up, down)), X ~ Binomial(up + down, ½), at most 1."""
    n = up + down
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(min(up, down) + 1)) / 2**n
    return min(1.0, 2.0 * tail)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base", type=pathlib.Path)
    ap.add_argument("new", type=pathlib.Path)
    ap.add_argument("--runs", default=",".join(RUNS), help="run folders to compare, comma separated")
    a = ap.parse_args(argv)
    total_up = total_down = 0
    print("| run | first grasp held | within top 5 | blocked | gained / lost |")
    print("|---|---|---|---|---|")
    for run in a.runs.split(","):
        if not ((a.base / run / "picks.csv").exists() and (a.new / run / "picks.csv").exists()):
            continue
        b, n = views(a.base / run), views(a.new / run)
        try:
            up, down = gained_lost(b, n)
        except ValueError as e:
            print(f"{run}: {e}", file=sys.stderr)
            return 1
        total_up, total_down = total_up + up, total_down + down
        fb, fn = figures(b), figures(n)
        cells = [f"{100 * x:.1f} → {100 * y:.1f} %" for x, y in zip(fb[:2], fn[:2])]
        cells.append(f"{100 * fb[2]:.2f} → {100 * fn[2]:.2f} %")
        print(f"| {run} | {' | '.join(cells)} | +{up} / −{down} |")
    p = sign_test(total_up, total_down)
    print(f"all runs: +{total_up} / −{total_down}, sign test p {'< 0.001' if p < 1e-3 else f'= {p:.3f}'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
