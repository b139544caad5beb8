"""Map a folder of objects across a Ray cluster: one Ray task per object, each writing
``OUT/<stem>/map.parquet`` (with ``map.csv`` and ``map.json``), as ``graspmap batch
--format parquet`` does.

    python ray_batch.py objects/ --out maps/ --directions 1024 --rolls 8
    python ray_batch.py objects/ --out maps/ --address auto        # on a running cluster

Every worker needs ``pip install ./python`` (or the wheel); Ray schedules one CPU per task.
"""

import argparse
import pathlib

import ray

CLOUD_SUFFIXES = {".ply", ".xyz", ".txt", ".csv", ".pcd", ".obj", ".stl"}


@ray.remote
def map_object(path: str, out: str, options: dict) -> dict:
    """Maps one object into ``out`` and says what it did."""
    import graspmap

    try:
        m = graspmap.map(path, **options)
        m.write(out, format="parquet")
        return {"path": path, "out": out, "status": "done", "poses": m.rows}
    except (ValueError, RuntimeError) as e:
        return {"path": path, "out": out, "status": "failed", "error": str(e)}


def run(folder, out, options, address=None, num_cpus=None):
    """Maps every cloud file of ``folder`` into ``out/<stem>/``; returns one report per object."""
    if not ray.is_initialized():
        ray.init(address=address, num_cpus=num_cpus)
    files = sorted(
        p for p in pathlib.Path(folder).iterdir() if p.is_file() and p.suffix.lower() in CLOUD_SUFFIXES
    )
    out = pathlib.Path(out)
    tasks = [map_object.remote(str(p), str(out / p.stem), options) for p in files]
    return ray.get(tasks)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder")
    parser.add_argument("--out", required=True)
    parser.add_argument("--directions", type=int, default=4096)
    parser.add_argument("--rolls", type=int, default=16)
    parser.add_argument("--address", default=None, help="a Ray cluster (auto: the running one)")
    parser.add_argument("--num-cpus", type=int, default=None, help="CPUs of a local Ray")
    args = parser.parse_args(argv)
    options = {"directions": args.directions, "rolls": args.rolls, "backend": "auto"}
    reports = run(args.folder, args.out, options, args.address, args.num_cpus)
    failed = [r for r in reports if r["status"] == "failed"]
    for r in failed:
        print(f"error: {r['path']}: {r['error']}")
    print(f"{len(reports) - len(failed)} of {len(reports)} objects mapped into {args.out}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
