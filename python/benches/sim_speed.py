"""Physics trials per second (BENCHMARKS.md, issue 18's target: ≥ 25 a second on the 2-core
machine for a 16 k-triangle YCB mesh with its hull).

A 1 024 × 8 map of the mesh (its vertices as the cloud), then `--trials` random `ok` poses
(seed 0) executed by `graspmap.sim.simulate` with 1 and with `--workers` processes; each
figure is the wall time of the whole call (model compiled, workers started, trials run).

    python python/benches/sim_speed.py [--mesh ../shared/data/ycb/013_apple.ply]
        [--trials 200] [--workers 2] [--bin target/release/graspmap]
"""

import argparse
import json
import os
import pathlib
import subprocess
import tempfile
import time

import graspmap
import graspmap.sim as gs

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mesh", default=ROOT.parent / "shared" / "data" / "ycb" / "013_apple.ply", type=pathlib.Path)
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--bin", default=ROOT / "target" / "release" / "graspmap", type=pathlib.Path)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "m"
        subprocess.run([str(a.bin), "map", str(a.mesh), "--directions", "1024", "--rolls", "8",
                        "--backend", "cpu", "--no-render", "--quiet", "--out", str(out)], check=True)
        m = graspmap.load_map(out)
    _, faces = graspmap.load_mesh(a.mesh)
    rows = {}
    for workers in sorted({1, a.workers}):
        start = time.perf_counter()
        t = gs.simulate(a.mesh, m, which=f"sample:{a.trials}", workers=workers)
        seconds = time.perf_counter() - start
        rows[workers] = t
        print(json.dumps({
            "mesh": a.mesh.name, "triangles": len(faces), "collision": t.info["object"]["collision"],
            "workers": workers, "trials": t.rows, "held": t.info["counts"]["held"],
            "seconds": round(seconds, 2), "trials_per_s": round(t.rows / seconds, 1),
            "cores": len(os.sched_getaffinity(0)),
        }))
    first, *rest = rows.values()
    assert all(r.to_csv() == first.to_csv() for r in rest), "workers changed the trials"


if __name__ == "__main__":
    main()
