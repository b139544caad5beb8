"""How well `plan` orders its grasps in clutter, and what a ranking learned from physics
would gain (issue 46): reads the ``candidates.csv`` of ``graspmap-sim clutter
--candidates K`` runs (every attempt's first K grasps, each executed from the same start)
and prints, per run and for all together:

- the success rate of `plan`'s first grasp, of each rank, and of the best of the K (an
  oracle: some grasp of the K succeeds);
- the ROC AUC of `plan`'s measures over all candidates;
- the first grasp re-ranked by a model fitted on the other objects (leave-object-out:
  grouped by each grasp's target, the object nearest its contacts), for scikit-learn's
  logistic regression and gradient boosting on `plan`'s columns.

    python python/benches/candidates.py RUN_DIR [RUN_DIR ...] [--folds 5] [--seed 0]
"""

import argparse
import csv
import pathlib

import numpy as np

#: `plan.csv` columns a model may read: the measures, holding's terms, and where the
#: grasp is (height above the table, the approach's tilt, the jaw's opening).
FEATURES = (
    "score", "width", "fca", "sd", "sdw", "sdl", "pao", "q_fs", "q_fsp", "q_fw", "mu_min",
    "tau_g", "grip_ratio", "tip_depth", "opposition", "torque_ratio", "p_hold", "predicted",
    "az", "pz", "rank",
)  # fmt: skip


def read(dirs):
    rows = []
    for k, d in enumerate(dirs):
        with open(pathlib.Path(d) / "candidates.csv", newline="") as f:
            for r in csv.DictReader(f):
                r["run"] = k
                rows.append(r)
    return rows


def auc(y, s):
    """ROC AUC by ranks (ties shared)."""
    y = np.asarray(y, bool)
    if y.all() or not y.any():
        return float("nan")
    order = np.argsort(s, kind="mergesort")
    ranks = np.empty(len(s))
    ranks[order] = np.arange(1, len(s) + 1)
    for v in np.unique(s):
        m = s == v
        ranks[m] = ranks[m].mean()
    n1 = y.sum()
    return float((ranks[y].sum() - n1 * (n1 + 1) / 2) / (n1 * (len(y) - n1)))


def summary(rows, name):
    y = np.array([r["outcome"] == "success" for r in rows])
    attempts = {}
    for r, ok in zip(rows, y):
        attempts.setdefault((r["run"], r["round"], r["attempt"]), []).append((int(r["rank"]), ok))
    first = np.mean([dict(v)[0] for v in attempts.values()])
    oracle = np.mean([any(ok for _, ok in v) for v in attempts.values()])
    by_rank = {}
    for v in attempts.values():
        for k, ok in v:
            by_rank.setdefault(k, []).append(ok)
    ranks = " ".join(f"{k}:{100 * np.mean(by_rank[k]):.0f}" for k in sorted(by_rank)[:8])
    print(f"{name}: {len(rows)} candidates of {len(attempts)} attempts, {100 * y.mean():.1f} % succeed")
    print(f"  plan's first grasp {100 * first:.1f} %, the best of them {100 * oracle:.1f} %; by rank (%): {ranks}")
    for c in ("p_hold", "score", "tip_depth", "mu_min"):
        s = np.array([float(r[c]) for r in rows])
        print(f"  ROC AUC of {c}: {auc(y, s):.3f}")
    return attempts


def relearned(rows, folds, seed):
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.linear_model import LogisticRegression
    from sklearn.model_selection import GroupKFold
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    x = np.array([[float(r[c]) for c in FEATURES] for r in rows])
    y = np.array([r["outcome"] == "success" for r in rows])
    groups = np.array([r["target"] for r in rows])
    attempt = np.array([hash((r["run"], r["round"], r["attempt"])) for r in rows])
    models = {
        "logistic regression": lambda: make_pipeline(StandardScaler(), LogisticRegression(C=1.0, max_iter=2000)),
        "gradient boosting": lambda: HistGradientBoostingClassifier(max_iter=200, learning_rate=0.05, random_state=seed),
    }
    n_groups = len(set(groups))
    for name, make in models.items():
        p = np.full(len(y), np.nan)
        for train, test in GroupKFold(n_splits=min(folds, n_groups)).split(x, y, groups):
            p[test] = make().fit(x[train], y[train]).predict_proba(x[test])[:, 1]
        # Each attempt's grasp with the highest predicted success, among its candidates.
        picked = []
        for a in np.unique(attempt):
            m = np.flatnonzero(attempt == a)
            picked.append(y[m[np.argmax(p[m])]])
        print(f"  {name}, leave-object-out ({min(folds, n_groups)} folds by target, {n_groups} objects): "
              f"ROC AUC {auc(y, p):.3f}, its first grasp {100 * np.mean(picked):.1f} %")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--folds", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    rows = read(a.runs)
    for k, d in enumerate(a.runs):
        summary([r for r in rows if r["run"] == k], d)
    if len(a.runs) > 1:
        summary(rows, "all")
    relearned(rows, a.folds, a.seed)


if __name__ == "__main__":
    main()
