"""Issue 11's direction-major gather, measured: the share of the cloud that lies in the
cylinder holding every roll's gripper of a direction (radius sqrt(outer² + w²) about the
approach axis, w the larger of the finger and palm half-widths, from the palm's back to
the finger tips), against the share of poses × points the scorer examines (`map.json`'s
`work`).

    python python/benches/direction_cylinder.py MAP_DIR [--sample S]

MAP_DIR holds a `map.csv` and `map.json` written by `graspmap map CLOUD [--sample S]`; the
cloud is loaded again with `graspmap.load(CLOUD, sample=S)`, which samples the same points.
Prints one JSON object.
"""

import argparse
import csv
import json
import pathlib

import numpy as np

import graspmap


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("map_dir", type=pathlib.Path)
    parser.add_argument("--sample", type=int, default=None, help="the map's --sample")
    args = parser.parse_args()
    info = json.loads((args.map_dir / "map.json").read_text())
    points = np.asarray(graspmap.load(info["cloud"], sample=args.sample).points, dtype=np.float64)
    assert len(points) == info["points"], "the same sampled cloud"
    g = info["gripper"]
    outer = 0.5 * g["opening"] + g["finger_thickness"]
    half_width = 0.5 * max(g["finger_width"], g["palm_width"])
    radius = np.hypot(outer, half_width)
    with open(args.map_dir / "map.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["roll"] == "0"]
    shares = []
    for r in rows:
        o = np.array([float(r[k]) for k in ("px", "py", "pz")])
        a = np.array([float(r[k]) for k in ("ax", "ay", "az")])
        v = points - o
        z = v @ a
        off_axis = np.linalg.norm(v - np.outer(z, a), axis=1)
        inside = (z >= -g["palm_depth"]) & (z <= g["finger_length"]) & (off_axis <= radius)
        shares.append(inside.mean())
    work = info["work"]
    print(json.dumps({
        "directions": len(shares),
        "cylinder_share_mean": float(np.mean(shares)),
        "cylinder_share_min": float(np.min(shares)),
        "cylinder_share_max": float(np.max(shares)),
        "examined_share": work["pairs_examined"] / work["pairs_total"],
    }, indent=2))


if __name__ == "__main__":
    main()
