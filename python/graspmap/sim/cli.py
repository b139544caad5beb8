"""``graspmap-sim MAP_DIR|POSES.csv --mesh MESH --out DIR``: the poses executed in MuJoCo
(SPEC §13), written as ``DIR/trials.csv`` and ``DIR/sim.json``; ``graspmap-sim pick OBJECT...
--out DIR``: pick trials on a table (SPEC §13), written as ``DIR/picks.csv`` and
``DIR/pick.json``; ``graspmap-sim dataset MESH...|DIR|MANIFEST --out DIR``: a physics-labelled
grasp dataset, one ``DIR/<stem>.h5`` per object in ACRONYM's layout, and ``DIR/dataset.json``."""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import time

from . import simulate


class Progress:
    """A progress bar on stderr: redrawn in place on a terminal, every tenth elsewhere."""

    def __init__(self, what: str = "trials") -> None:
        self.what = what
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
        sys.stderr.write(f"\r  {self.what} [{bar}] {done}/{total} ({rate:.1f} {self.what}/s){end}")
        sys.stderr.flush()


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="graspmap-sim",
        description="Execute a map's poses in MuJoCo (SPEC §13): close, lift 0.10 m, shake; "
        "writes DIR/trials.csv (one trial a pose: held, stable, blocked, slip, rotation, "
        "Q_B, Q_S, the map's measures) and DIR/sim.json (settings, counts, and per measure "
        "the held rate of its top 1/5/10/20 and ROC AUC). "
        "graspmap-sim pick OBJECT... --out DIR runs pick trials on a table instead "
        "(graspmap-sim pick --help); graspmap-sim dataset MESH... --out DIR makes a "
        "physics-labelled grasp dataset (graspmap-sim dataset --help).",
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
    p.add_argument("--table", type=float, metavar="Z", help="pick trials: the object stands on a table whose top is at height Z in the mesh frame, settles, and is picked from it (gravity on; a gripper touching the table is blocked) [none: it floats]")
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
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["pick"]:
        return pick_main(argv[1:])
    if argv[:1] == ["dataset"]:
        return dataset_main(argv[1:])
    if argv[:1] == ["clutter"]:
        return clutter_main(argv[1:])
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
            table=args.table,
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


def clutter_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="graspmap-sim clutter",
        description="Clutter removal (SPEC §18; VGN's benchmark): rounds of objects dropped in a pile or "
        "packed upright on the table, cleared one grasp at a time, each planned by graspmap plan from "
        "one depth view (points only, as a camera gives them) and executed as VGN executes it. Writes "
        "DIR/attempts.csv (one row per attempt) and DIR/clutter.json (gsr, dr, outcome counts, per "
        "object, per round, settings). graspmap comes from GRASPMAP_BIN or the PATH.",
    )
    p.add_argument("objects", metavar="FOLDER", help="objects in VGN's layout: NAME.urdf (mass, lateral_friction), NAME_collision.obj (convex pieces), NAME_visual.obj")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.add_argument("--scene", choices=["pile", "packed"], default="pile", help="dropped in a pile, or packed upright [pile]")
    p.add_argument("--rounds", type=int, default=40, metavar="N", help="rounds [40]")
    p.add_argument("--objects", type=int, default=5, metavar="N", dest="count", help="objects per round [5]")
    p.add_argument("--noise", default="none", metavar="none|SIGMA|dex", help="depth noise: none, a standard deviation in metres along each ray, or dex (GIGA's) [none]")
    p.add_argument("--phi", type=float, default=-90.0, metavar="DEG", help="the camera's azimuth on its sphere, degrees [-90: GIGA's side view]")
    p.add_argument("--random-view", action="store_true", help="a random azimuth for every view instead")
    p.add_argument("--gripper", default="franka-hand", metavar="PRESET|FILE.toml", help="the gripper, for plan and the trials [franka-hand]")
    p.add_argument("--force", type=float, help="closing force of each finger, newtons [the gripper's force]")
    p.add_argument("--plan-args", default="", metavar='"FLAGS"', help="more graspmap plan flags, in one string (--camera file and --gripper are always given)")
    p.add_argument("--workers", type=int, help="worker processes [all cores]; any number gives the same rounds")
    p.add_argument("--seed", type=int, default=0, help="seed of the scenes, the views and the noise [0]")
    p.add_argument("--views", action="store_true", help="keep each attempt's view: DIR/views/r<round>_a<attempt>.pcd (attempts.csv names it)")
    p.add_argument("--pictures", action="store_true", help="a picture of each attempt that failed, DIR/pictures/r<round>_a<attempt>.png: the grasp as planned on the view, and the scene after the attempt")
    p.add_argument("--candidates", type=int, default=0, metavar="K", help="label the first K grasps of every attempt's plan, each executed from the same start (a scene dataset, SPEC §17): DIR/candidates.csv, one row per grasp with its outcome, its target object and every plan.csv column [0: none]")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    return p


def clutter_main(argv) -> int:
    import shlex

    from .clutters import clutter

    args = clutter_parser().parse_args(_joined(list(argv)))
    try:
        result = clutter(
            args.objects,
            scene=args.scene,
            rounds=args.rounds,
            count=args.count,
            noise=args.noise,
            phi=args.phi,
            random_view=args.random_view,
            gripper=args.gripper,
            force=args.force,
            plan_args=args.plan_args,
            workers=args.workers,
            seed=args.seed,
            views=os.path.join(args.out, "views") if args.views else None,
            pictures=os.path.join(args.out, "pictures") if args.pictures else None,
            candidates=args.candidates,
            progress=None if args.quiet else Progress("rounds"),
            command=shlex.join(["graspmap-sim", "clutter", *argv]),
        )
        result.write(args.out)
    except (ValueError, ImportError, OSError) as e:
        print(f"graspmap-sim clutter: error: {e}", file=sys.stderr)
        return 2 if isinstance(e, ValueError) else 1
    except RuntimeError as e:
        print(f"graspmap-sim clutter: error: {e}", file=sys.stderr)
        return 1
    if not args.quiet:
        i = result.info
        pct = lambda v: "-" if v is None else f"{100 * v:.1f} %"
        c = i["counts"]
        print(
            f"{i['rounds']} rounds, {i['attempts']} attempts: GSR {pct(i['gsr'])}, DR {pct(i['dr'])} "
            f"({c['success']} success, {c['dropped']} dropped, {c['empty']} empty, {c['blocked']} blocked); "
            f"plan p50 {i['plan_ms']['p50']:.0f} ms, p95 {i['plan_ms']['p95']:.0f} ms"
        )
        for s in i["skipped"]:
            print(f"skipped {s['file']}: {s['error']}", file=sys.stderr)
        if result.candidates is not None:
            n = i["candidates"]["labelled"]
            held = i["candidates"]["counts"]["success"]
            print(f"{n} candidates labelled, {held} succeed ({100 * held / max(n, 1):.1f} %)")
        print(f"wrote {args.out}/attempts.csv and clutter.json" + (" and candidates.csv" if result.candidates is not None else ""))
    return 0


def pick_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="graspmap-sim pick",
        description="Pick trials (SPEC §13): each object alone on a table (or a scene's objects "
        "together) settles, is seen by a simulated depth camera (graspmap scan), planned on "
        "(graspmap plan VIEW --camera file) and its best grasps executed in MuJoCo in rank order, "
        "each from the same settled start. Writes DIR/picks.csv (one row per view and rank) and "
        "DIR/pick.json (per object and in total: top1_held_rate, held_within_top5, "
        "blocked_rate, no_grasp_rate, plan_ms p50/p95). graspmap comes from GRASPMAP_BIN or "
        "the PATH.",
    )
    p.add_argument("objects", nargs="*", metavar="OBJECT", help="closed meshes (PLY, OBJ, STL), each placed alone on the table as its frame stands (+z up)")
    p.add_argument("--scene", metavar="SCENE.toml", help="a scene (SPEC §15's format) instead: all its objects on the table, each grasp judged on the object it is for")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.add_argument("--cameras", type=int, default=4, metavar="N", help="views around each object, azimuths spread evenly and turned by the object's index [4]")
    p.add_argument("--camera", action="append", metavar="X,Y,Z", help="a camera position in the table's frame instead (repeatable)")
    p.add_argument("--camera-distance", type=float, default=0.55, metavar="M", help="the cameras' distance from the object's centre, metres [0.55]")
    p.add_argument("--elevation", type=float, default=35.0, metavar="DEG", help="the cameras' elevation above the table, degrees [35]")
    p.add_argument("--noise", default="0", metavar="SIGMA|kinect", help="depth noise, as graspmap scan takes it [0]")
    p.add_argument("--plan-args", default="", metavar='"FLAGS"', help="more graspmap plan flags, in one string (--camera file is always given)")
    p.add_argument("--whole", action="store_true", help="plan on the whole object instead: its mesh sampled to --sample points with the table's, no camera")
    p.add_argument("--sample", type=int, default=20000, metavar="N", help="points of each whole object [20000]")
    p.add_argument("--tell", default="", metavar="mass,com", help="tell plan each lone object's true mass (--mass) and settled centre of mass (--com), or either [neither: plan guesses them]")
    p.add_argument("--gripper", default="jaw-100", metavar="PRESET|FILE.toml", help="the gripper, for plan and the trials [jaw-100]")
    p.add_argument("--mu", type=float, default=0.5, help="friction coefficient, for plan and the trials [0.5]")
    p.add_argument("--force", type=float, help="closing force of each finger, newtons [the gripper's force]")
    p.add_argument("--top", type=int, default=5, metavar="K", help="grasps executed per view, in rank order [5]")
    p.add_argument("--mass", type=float, metavar="KG", help="every object's mass, kg")
    p.add_argument("--masses", metavar="CSV", help="a masses table: columns object (the mesh file's stem) and mass_kg")
    p.add_argument("--density", type=float, metavar="KG/M3", help="kg/m³ × volume for objects without a mass [500 without --masses]")
    p.add_argument("--table", type=float, default=0.0, metavar="Z", help="the table top's height for lone objects [0]")
    p.add_argument("--units", choices=["m", "mm"], default="m", help="the meshes' units [m]")
    p.add_argument("--collision", choices=["auto", "hull", "decompose"], default="auto", help="the objects' collision shapes [auto]")
    p.add_argument("--shake", choices=["on", "off"], default="on", help="shake after the lift [on]")
    p.add_argument("--workers", type=int, help="worker processes [all cores]; any number gives the same picks")
    p.add_argument("--seed", type=int, default=0, help="seed of the depth noise and the decompositions [0]")
    p.add_argument("--pictures", action="store_true", help="a picture of each row of picks.csv that did not hold, DIR/pictures/<row>.png: the grasp as planned on the view, and the scene after the attempt")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    return p


def _joined(argv: list) -> list:
    """`--plan-args FLAGS` and `--camera -X,Y,Z` as one token each, so that a value starting
    with a minus is taken as the value it is."""
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a in ("--plan-args", "--camera") and i + 1 < len(argv):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def pick_main(argv) -> int:
    import shlex

    from .picks import pick

    args = pick_parser().parse_args(_joined(list(argv)))
    try:
        picks = pick(
            args.objects,
            scene=args.scene,
            cameras=args.cameras,
            camera=args.camera,
            camera_distance=args.camera_distance,
            elevation=args.elevation,
            noise=args.noise,
            plan_args=args.plan_args,
            gripper=args.gripper,
            mu=args.mu,
            force=args.force,
            top=args.top,
            mass=args.mass,
            masses=args.masses,
            density=args.density,
            whole=args.whole,
            sample=args.sample,
            tell=args.tell,
            table=args.table,
            collision=args.collision,
            shake=args.shake == "on",
            units=args.units,
            workers=args.workers,
            seed=args.seed,
            progress=None if args.quiet else Progress("views"),
            command=shlex.join(["graspmap-sim", "pick", *argv]),
            pictures=os.path.join(args.out, "pictures") if args.pictures else None,
        )
        picks.write(args.out)
    except (ValueError, ImportError, OSError) as e:
        print(f"graspmap-sim pick: error: {e}", file=sys.stderr)
        return 2 if isinstance(e, ValueError) else 1
    except RuntimeError as e:
        print(f"graspmap-sim pick: error: {e}", file=sys.stderr)
        return 1
    if not args.quiet:
        t = picks.info["total"]
        pct = lambda v: "-" if v is None else f"{100 * v:.0f} %"
        print(
            f"{t['views']} views: first grasp held {pct(t['top1_held_rate'])}, some grasp of the "
            f"top 5 {pct(t['held_within_top5'])}, blocked {pct(t['blocked_rate'])}, no grasp "
            f"{pct(t['no_grasp_rate'])}; plan p50 {t['plan_ms']['p50']:.0f} ms, p95 "
            f"{t['plan_ms']['p95']:.0f} ms"
        )
        print(f"wrote {args.out}/picks.csv and pick.json")
    return 0


def dataset_parser() -> argparse.ArgumentParser:
    from .datasets import FORMATS, MIX, SAMPLES, TRIALS

    mix = ", ".join(f"{k} {100 * v:.0f} %%" for k, v in MIX.items())
    p = argparse.ArgumentParser(
        prog="graspmap-sim dataset",
        description="A physics-labelled grasp dataset for learned grasping (docs/datasets.md): "
        "per object, a map for the gripper (radius auto), --grasps poses drawn from it, each "
        "executed in MuJoCo (SPEC §13), and one DIR/<stem>.h5 in ACRONYM's layout "
        "(grasps/transforms, grasps/qualities/flex/object_in_gripper = MuJoCo's held, "
        "object/..., gripper/...) with graspmap's keys (grasps/graspmap/poses and every map "
        "column, grasps/qualities/mujoco/...); DIR/dataset.json lists every object. Objects run "
        "in parallel; a rerun skips objects whose file holds the same settings.",
    )
    p.add_argument("inputs", nargs="+", metavar="MESH|DIR|MANIFEST", help="closed meshes (PLY, OBJ, STL), folders of them, or manifest CSVs (a path column, relative to the manifest)")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.add_argument("--grasps", type=int, default=2000, metavar="N", help="grasps per object [2000]")
    p.add_argument("--sample", choices=SAMPLES, default="mix", help=f"how grasps are drawn from the map: mix ({mix}: the best ok poses by p_hold, random ok poses, perturbed ok poses, ok poses drawn back to the fingertips or just past), ok (random ok poses) or all (random poses) [mix]")
    p.add_argument("--trial", choices=TRIALS, default="floating", help="floating (SPEC §13) or pick (on a table at the mesh's lowest point, as its frame stands) [floating]")
    p.add_argument("--gripper", default="jaw-100", metavar="PRESET|FILE.toml", help="the gripper [jaw-100]")
    p.add_argument("--mu", type=float, default=0.5, help="friction coefficient [0.5]")
    p.add_argument("--force", type=float, help="closing force of each finger, newtons [the gripper's force]")
    p.add_argument("--mass", type=float, metavar="KG", help="every object's mass, kg")
    p.add_argument("--masses", metavar="CSV", help="a masses table: columns object (the mesh file's stem) and mass_kg")
    p.add_argument("--density", type=float, default=500.0, metavar="KG/M3", help="kg/m³ × volume for objects without a mass [500]")
    p.add_argument("--format", choices=FORMATS, default="h5", help="h5 (ACRONYM's layout) or parquet (one row per grasp, the same columns) [h5]")
    p.add_argument("--shard", metavar="K/N|auto", help="this job's share of the objects: every object whose index in the sorted list is K-1 mod N; auto from a Slurm job array or a Kubernetes Indexed Job (--shards N)")
    p.add_argument("--shards", type=int, metavar="N", help="with --shard auto in a Kubernetes Indexed Job: its completions")
    p.add_argument("--ray", nargs="?", const="local", metavar="ADDRESS", help="one Ray task per object on the Ray cluster at ADDRESS (auto, ray://HOST:PORT); alone: a local cluster of --workers CPUs (pip install \"graspmap[sim,ray]\")")
    p.add_argument("--directions", type=int, default=1024, metavar="K", help="the map's directions [1024]")
    p.add_argument("--rolls", type=int, default=8, metavar="M", help="the map's rolls [8]")
    p.add_argument("--units", choices=["m", "mm"], default="m", help="the meshes' units (object/scale is 0.001 for mm) [m]")
    p.add_argument("--collision", choices=["auto", "hull", "decompose"], default="auto", help="the objects' collision shapes [auto]")
    p.add_argument("--redo", action="store_true", help="make finished objects again")
    p.add_argument("--workers", type=int, help="worker processes [all cores]; any number gives the same files")
    p.add_argument("--seed", type=int, default=0, help="seed of every draw [0]; with it a file depends on its object alone")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    return p


def dataset_main(argv) -> int:
    from .datasets import dataset

    args = dataset_parser().parse_args(list(argv))
    try:
        info = dataset(
            args.inputs,
            args.out,
            grasps=args.grasps,
            sample=args.sample,
            trial=args.trial,
            gripper=args.gripper,
            mu=args.mu,
            force=args.force,
            mass=args.mass,
            masses=args.masses,
            density=args.density,
            seed=args.seed,
            workers=args.workers,
            format=args.format,
            shard=args.shard,
            shards=args.shards,
            ray=args.ray,
            units=args.units,
            collision=args.collision,
            directions=args.directions,
            rolls=args.rolls,
            redo=args.redo,
            progress=None if args.quiet else Progress("grasps"),
        )
    except (ValueError, ImportError, OSError) as e:
        print(f"graspmap-sim dataset: error: {e}", file=sys.stderr)
        return 2 if isinstance(e, ValueError) else 1
    c = info["counts"]
    for stem, o in info["objects"].items():
        if o["status"] == "failed":
            print(f"graspmap-sim dataset: {stem}: failed: {o['error']}", file=sys.stderr)
    if not args.quiet:
        rate = info["grasps_per_s"]
        print(
            f"{c['objects']} objects: {c['done']} done, {c['skipped']} skipped, {c['failed']} failed; "
            f"{c['grasps']} grasps labelled, {c['held']} held"
            + (f", {rate} grasps/s" if rate else "")
        )
        print(f"wrote {args.out}/")
    return 1 if c["failed"] else 0
