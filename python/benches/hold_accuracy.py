"""How well each measure ranks pick trials that held (ACCURACY.md "How each measure ranks pick trials", SPEC §16): the
trials of `hold_data.py` (each object on the table, whole and from one camera, jaw-100 and
franka-hand), per object, gripper and view the ROC AUC of each measure for `held` and the
held rate of its top 10; `p_hold` from a model fitted without that object (leave one
object out, `graspmap.calibrate`); and what each feature adds to the model.

    python python/benches/hold_accuracy.py [--data target/hold-data]
"""

import argparse
import collections
import glob
import pathlib

import numpy as np
import pandas as pd

import graspmap

ROOT = pathlib.Path(__file__).resolve().parents[2]
MEASURES = ["fca", "sdl", "q_fs", "q_fsp", "mu_min", "width", "tau_g", "tip_depth", "opposition",
            "torque_ratio", "p_hold"]
LOWER = {"mu_min", "tau_g", "torque_ratio"}
FEATURES = ["tip_depth", "opposition", "mu_min", "torque_ratio", "grip_ratio", "width", "fca", "sd"]


def p_hold(model: dict, df: pd.DataFrame) -> np.ndarray:
    """The model's probability for the trials' columns, as the scorer computes it."""
    z = np.full(len(df), model["parameters"]["bias"], dtype=np.float64)
    for t in model["parameters"]["terms"]:
        x = np.clip(df[t["feature"]].to_numpy(np.float64), t["min"], t["max"]) + t["offset"]
        v = np.log(x) if t["transform"] == "log" else x
        z += t["weight"] * (v - t["mean"]) / t["scale"]
    return 1.0 / (1.0 + np.exp(-z))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default=ROOT / "target" / "hold-data", type=pathlib.Path)
    a = ap.parse_args()
    files = sorted(glob.glob(str(a.data / "*" / "*" / "*" / "trials.csv")))
    by_object = collections.defaultdict(list)
    for f in files:
        by_object[pathlib.Path(f).parent.name].append(f)
    rows = []
    for obj, mine in sorted(by_object.items()):
        others = [f for f in files if f not in mine]
        model = graspmap.calibrate(others)
        for f in mine:
            df = pd.read_csv(f)
            df = df[(df.blocked == 0) & (df.status == "ok")].reset_index(drop=True)
            if df.empty:
                continue
            df["p_hold"] = p_hold(model, df)
            held = df.held.to_numpy() == 1
            parts = pathlib.Path(f).parts
            row = {"object": obj, "gripper": parts[-4], "view": parts[-3], "trials": len(df),
                   "held": float(held.mean())}
            for m in MEASURES:
                v = df[m].to_numpy(np.float32) * (-1 if m in LOWER else 1)
                r = graspmap.ranking(v.tolist(), held.tolist())
                row[f"{m}_auc"] = r["auc"]
                row[f"{m}_top10"] = r["top"].get(10)
            rows.append(row)
    t = pd.DataFrame(rows)
    anything = t[t.held > 0]
    print("| measure | median ROC AUC (pick trials) | its top 10 held, mean | worst |")
    print("|---|---|---|---|")
    for m in MEASURES:
        aucs = t[f"{m}_auc"].dropna()
        tops = anything[f"{m}_top10"]
        print(f"| `{m}` | {aucs.median():.3f} | {100 * tops.mean():.0f} % | {100 * tops.min():.0f} % |")
    print(f"\n{len(t)} object × gripper × view groups, {int(t.trials.sum())} executed trials; "
          f"{len(anything)} where anything held.\n")
    print("| model | leave-one-object-out median AUC | top 10 held, mean | worst object |")
    print("|---|---|---|---|")
    variants = [("the shipped eight", FEATURES)] + [
        (f"without {f}", [g for g in FEATURES if g != f]) for f in FEATURES] + [
        ("the first five (tip_depth … grip_ratio)", FEATURES[:5])]
    for name, feats in variants:
        d = graspmap.calibrate(files, features=feats)
        v = d["validation"]["leave_one_object_out"]
        t10 = [o["top10_held"] for o in v["objects"].values() if o["held"] > 0]
        print(f"| {name} | {v['median_auc']:.3f} | {100 * np.mean(t10):.0f} % | {100 * min(t10):.0f} % |")


if __name__ == "__main__":
    main()
