"""The issue-10 speed figures, in one run on one machine:

1. `graspmap batch` over 20 generated objects: each object's time beyond its score phase
   (load, normals, writing, the engine), per backend, against a loop of `graspmap map`.
2. `graspmap.map` from Python against the CLI's `graspmap map` on the same map.

    python python/benches/overhead.py [--bin target/release/graspmap] [--backends cpu,gpu]
"""

import argparse
import json
import pathlib
import statistics
import subprocess
import tempfile
import time

import graspmap

ROOT = pathlib.Path(__file__).resolve().parents[2]


def run(cmd):
    start = time.perf_counter()
    subprocess.run([str(c) for c in cmd], check=True, capture_output=True)
    return time.perf_counter() - start


def batch_overhead(binary, backend, tmp, n=20):
    objects = tmp / "objects"
    if not objects.exists():
        objects.mkdir()
        shapes = ["apple", "cube", "sphere"]
        for i in range(n):
            run([binary, "gen", shapes[i % 3], "--points", "5000", "--out", objects / f"o{i:02}.ply", "--quiet"])
    grid = ["--directions", "1024", "--rolls", "8", "--backend", backend]
    out = tmp / f"batch-{backend}"
    wall = run([binary, "batch", objects, *grid, "--quiet", "--force", "--out", out])
    score = sum(json.loads((out / f"o{i:02}" / "map.json").read_text())["timings_s"]["score"] for i in range(n))
    loop = sum(
        run([binary, "map", objects / f"o{i:02}.ply", *grid, "--no-render", "--quiet", "--out", tmp / "loop"])
        for i in range(n)
    )
    return {
        "backend": backend,
        "objects": n,
        "batch_s": wall,
        "score_s": score,
        "overhead_ms_per_object": 1000 * (wall - score) / n,
        "map_loop_s": loop,
        "map_loop_ms_per_object": 1000 * loop / n,
    }


def python_overhead(binary, tmp, runs=5):
    apple = ROOT.parent / "shared" / "data" / "ycb" / "013_apple.ply"
    args = ["--sample", "20000", "--backend", "cpu"]
    cli, py = [], []
    for _ in range(runs):
        cli.append(run([binary, "map", apple, *args, "--no-render", "--quiet", "--out", tmp / "cli"]))
        start = time.perf_counter()
        m = graspmap.map(str(apple), sample=20000, backend="cpu")
        m.write(tmp / "py")
        py.append(time.perf_counter() - start)
    c, p = statistics.median(cli), statistics.median(py)
    return {"map": "YCB apple, 20 000 points, 4096 x 16 poses, CPU", "cli_s": c, "python_s": p, "python_vs_cli": p / c}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--bin", default=ROOT / "target" / "release" / "graspmap")
    parser.add_argument("--backends", default="cpu,gpu")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as t:
        tmp = pathlib.Path(t)
        for backend in args.backends.split(","):
            print(json.dumps(batch_overhead(args.bin, backend, tmp)))
        print(json.dumps(python_overhead(args.bin, tmp)))


if __name__ == "__main__":
    main()
