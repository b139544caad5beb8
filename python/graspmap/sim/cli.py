"""``graspmap-sim MAP_DIR|POSES.csv --mesh MESH --out DIR``: the poses executed in MuJoCo
(SPEC §13), written as ``DIR/trials.csv`` and ``DIR/sim.json``."""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

from . import simulate


class Progress:
    """A progress bar on stderr: redrawn in place on a terminal, every tenth elsewhere."""

    def __init__(self) -> None:
        self.start = time.perf_counter()
        self.tty = sys.stderr.isatty()
        self.shown = -1

    def __call__(self, done: int, total: int) -> None:
        tenth = 10 * done // total
        if not self.tty and tenth == self.shown and done != total:
            return
        self.shown = tenth
        rate = done / max(1e-9, time.perf_counter() - self.start)
        bar = "#" * (3 * tenth) + "." * (30 - 3 * tenth)
        end = "\n" if done == total or not self.tty else ""
        sys.stderr.write(f"\r  trials [{bar}] {done}/{total} ({rate:.1f} trials/s){end}")
        sys.stderr.flush()


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="graspmap-sim",
        description="Execute a map's poses in MuJoCo (SPEC §13): close, lift 0.10 m, shake; "
        "writes DIR/trials.csv (one trial a pose: held, stable, blocked, slip, rotation, "
        "Q_B, Q_S, the map's measures) and DIR/sim.json (settings, counts, and per measure "
        "the held rate of its top 1/5/10/20 and ROC AUC).",
    )
    p.add_argument("poses", metavar="MAP_DIR|POSES.csv", help="a map folder or a poses CSV (px,py,pz,qx,qy,qz,qw)")
    p.add_argument("--mesh", metavar="MESH", help="the object's mesh (PLY, OBJ, STL) in the map's frame [the map's cloud, when it is a mesh]")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.add_argument("--poses", dest="which", default="ok", metavar="ok|all|sample:N|top:K:MEASURE", help="which of a map's poses [ok]; all also writes DIR/empirical/, a map folder with held and stable")
    p.add_argument("--gripper", metavar="PRESET|FILE.toml", help="the gripper [the map's, else jaw-100]")
    p.add_argument("--mu", type=float, help="friction coefficient [the map's, else 0.5]")
    p.add_argument("--force", type=float, help="closing force of each finger, newtons [the gripper's force, 20 for jaw-100]")
    p.add_argument("--mass", type=float, help="the object's mass, kg [density × mesh volume]")
    p.add_argument("--density", type=float, default=500.0, help="kg/m³, when no --mass [500]")
    p.add_argument("--units", choices=["m", "mm"], default="m", help="the mesh's units [m]")
    p.add_argument("--collision", choices=["auto", "hull", "decompose"], default="auto", help="the object's collision shape: the convex hull when the mesh fills ≥ 95 %% of it, else a CoACD decomposition [auto]")
    p.add_argument("--shake", choices=["on", "off"], default="on", help="shake after the lift [on]")
    p.add_argument("--workers", type=int, help="worker processes [all cores]; any number gives the same trials")
    p.add_argument("--seed", type=int, default=0, help="seed of sample:N and of the decomposition [0]")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    return p


def _mesh_of(args) -> str:
    if args.mesh:
        return args.mesh
    folder = pathlib.Path(args.poses)
    info = folder / "map.json"
    if folder.is_dir() and info.is_file():
        cloud = json.loads(info.read_text()).get("cloud")
        if isinstance(cloud, str) and pathlib.Path(cloud).suffix.lower() in (".ply", ".obj", ".stl"):
            return cloud
    raise ValueError("--mesh MESH is needed (the map's cloud is not a mesh file)")


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        trials = simulate(
            _mesh_of(args),
            args.poses,
            gripper=args.gripper,
            mu=args.mu,
            force=args.force,
            mass=args.mass,
            density=args.density,
            collision=args.collision,
            shake=args.shake == "on",
            workers=args.workers,
            seed=args.seed,
            which=args.which,
            units=args.units,
            progress=None if args.quiet else Progress(),
        )
        trials.write(args.out)
    except (ValueError, ImportError, OSError) as e:
        print(f"graspmap-sim: error: {e}", file=sys.stderr)
        return 2 if isinstance(e, ValueError) else 1
    if not args.quiet:
        i = trials.info
        c = i["counts"]
        rate = i["random_ok"]
        print(
            f"{c['trials']} trials ({i['object']['collision']}, {i['trials_per_s']} trials/s): "
            f"{c['held']} held, {c['stable']} stable, {c['blocked']} blocked; "
            f"held by a random ok pose: {'-' if rate is None else f'{100 * rate:.0f} %'}"
        )
        for name, r in i["measures"].items():
            tops = "  ".join(f"top {k} {100 * v:.0f} %" for k, v in r["top"].items())
            auc = "-" if r["auc"] is None else f"{r['auc']:.3f}"
            print(f"  {name:<10} {tops}  AUC {auc}")
        print(f"wrote {args.out}/trials.csv and sim.json")
    return 0
