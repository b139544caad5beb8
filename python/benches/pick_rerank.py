"""Could the planned columns rank the pick benchmark's top 5 better than `plan` did?

    python python/benches/pick_rerank.py RUN_DIR [RUN_DIR ...]

RUN_DIR is one `pick.py` run folder (OUT/<config>-<gripper>, with `picks.csv`). Every executed
grasp (held, dropped or blocked) is one sample, held = 1. A logistic model of the planned
columns (`p_hold`'s logit and FEATURES, standardized, L2 1.0) is fitted on all objects but
one and ranks that object's grasps in each view; printed per run: the first grasps held in
`plan`'s order, by `p_hold`'s logit alone refitted so, by the whole model, and the share of
views where some executed grasp held (what any reranking of the top 5 could reach).
ACCURACY.md ("Twelve views per object") has the figures.
"""

import argparse
import csv
import pathlib

import numpy as np
from scipy.optimize import minimize

#: The planned columns the model may use besides `p_hold` (log of the ratios).
FEATURES = ("fca", "sd", "pao", "mu_min", "tau_g", "grip_ratio", "tip_depth", "opposition",
            "torque_ratio", "width", "predicted", "q_fs")
LOGGED = ("mu_min", "grip_ratio", "torque_ratio")


def load(runs):
    rows = []
    for run in runs:
        with open(pathlib.Path(run) / "picks.csv") as f:
            for r in csv.DictReader(f):
                if r["outcome"] not in ("held", "dropped", "blocked"):
                    continue
                p = min(max(float(r["p_hold"]), 1e-4), 1 - 1e-4)
                x = [np.log(p / (1 - p))]
                for name in FEATURES:
                    v = float(r[name] or 0.0)
                    x.append(np.log(min(max(v, 1e-3), 1e3)) if name in LOGGED else v)
                rows.append((str(run), r["object"], int(r["camera"]), int(r["rank"]),
                             r["outcome"] == "held", x))
    return rows


def fit(x, y, l2=1.0):
    xm = np.c_[np.ones(len(x)), x]

    def loss(w):
        z = xm @ w
        return np.sum(np.logaddexp(0, z) - y * z) + l2 * np.sum(w[1:] ** 2)

    return minimize(loss, np.zeros(xm.shape[1]), method="L-BFGS-B").x


def first_held(rows, score):
    """Per view (run, object, camera): the best score and whether that grasp held."""
    best = {}
    for (run, obj, cam, _, held, _), s in zip(rows, score):
        key = (run, obj, cam)
        if key not in best or s > best[key][0]:
            best[key] = (s, held)
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+", type=pathlib.Path)
    a = ap.parse_args()
    rows = load(a.runs)
    x = np.array([r[5] for r in rows])
    x = (x - x.mean(axis=0)) / np.where(x.std(axis=0) > 0, x.std(axis=0), 1.0)
    y = np.array([r[4] for r in rows], dtype=float)
    objects = np.array([r[1] for r in rows])
    scores = {"plan's order": -np.array([r[3] for r in rows], dtype=float)}
    for name, cols in (("p_hold's logit, refitted", [0]), ("all columns", list(range(x.shape[1])))):
        s = np.empty(len(rows))
        for obj in np.unique(objects):
            out = objects == obj
            w = fit(x[~out][:, cols], y[~out])
            s[out] = np.c_[np.ones(out.sum()), x[out][:, cols]] @ w
        scores[name] = s
    for run in map(str, a.runs):
        print(f"{run}:")
        for name, s in scores.items():
            best = [held for (r, *_), (_, held) in first_held(rows, s).items() if r == run]
            print(f"  {name}: first grasp held {100 * np.mean(best):.1f} % of {len(best)} views")
        any_held = {}
        for r, obj, cam, _, held, _ in rows:
            if r == run:
                any_held[(obj, cam)] = any_held.get((obj, cam), False) or held
        print(f"  some executed grasp held: {100 * np.mean(list(any_held.values())):.1f} %")


if __name__ == "__main__":
    main()
