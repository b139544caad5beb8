"""Pick trials (SPEC §13, "Pick trials"): what a robot does with a planned grasp. Each object
(or each object of a scene) rests on a static table and settles; a simulated depth camera
(``graspmap scan``) sees it from a few sides; ``graspmap plan VIEW --camera file`` plans on the
view; its best grasps are executed in MuJoCo one by one, each from the same settled start.

>>> import graspmap.sim
>>> p = graspmap.sim.pick(["mug.ply", "box.ply"], cameras=4, masses="masses.csv")
>>> p.info["total"]["top1_held_rate"], p.info["objects"]["mug.ply"]["held_within_top5"]
>>> p.write("picks")                                            # picks.csv, pick.json

``graspmap scan`` and ``graspmap plan`` are the project's command: on the ``PATH``, or named by
``GRASPMAP_BIN``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import pathlib
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .. import _core
from . import mesh as _mesh
from . import model as _model

__all__ = ["OUTCOMES", "PICK_COLUMNS", "Picks", "pick"]

#: The columns of `picks.csv`, in order.
PICK_COLUMNS = (
    "object", "camera", "cx", "cy", "cz", "rank",
    "px", "py", "pz", "qx", "qy", "qz", "qw",
    "measure", "value", "outcome", "slip", "rotation", "plan_ms",
    "ox", "oy", "oz", "oqx", "oqy", "oqz", "oqw", "scene",
)  # fmt: skip
#: The plan's figures `picks.csv` carries after its own columns (plan.csv's: SPEC §5's
#: measures, the contacts, SPEC §16's holding, and whether a contact lies on a point the
#: completion predicted, SPEC §10), so that `graspmap calibrate` reads picks.
PLAN_COLUMNS = (
    "width", "fca", "sd", "sdw", "sdl", "pao", "q_fs", "q_fsp", "q_fw", "mu_min",
    "p1x", "p1y", "p1z", "p2x", "p2y", "p2z",
    "tau_g", "grip_ratio", "tip_depth", "opposition", "torque_ratio", "p_hold", "predicted",
)  # fmt: skip
#: A planned grasp's outcome: held, dropped (executed, not held), blocked (the open gripper
#: touched the object or the table), none (``plan`` returned fewer than ``top`` grasps).
OUTCOMES = ("held", "dropped", "blocked", "none")
#: The golden ratio's fraction: object i's cameras turn by i × this share of their spacing.
_GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
#: The whole object's table: a square of this side, a point every `_TABLE_STEP_M`.
_TABLE_SIDE_M = 0.5
_TABLE_STEP_M = 0.005


class Picks(Mapping):
    """The picks of a run: a mapping from each `picks.csv` column to a numpy array (one row
    per view and rank), so ``pandas.DataFrame(dict(p))`` is the table; ``.info`` is
    `pick.json`'s content; ``.write(dir)`` writes both."""

    def __init__(self, columns: dict, info: dict):
        self._columns = columns
        self.info = info

    def __getitem__(self, key: str) -> np.ndarray:
        try:
            return self._columns[key]
        except KeyError:
            raise KeyError(f"no column '{key}' (columns: {', '.join(self._columns)})") from None

    def __iter__(self):
        return iter(self._columns)

    def __len__(self) -> int:
        return len(self._columns)

    @property
    def rows(self) -> int:
        """The number of rows (views × ranks)."""
        return len(self._columns["rank"])

    def __repr__(self) -> str:
        t = self.info["total"]
        return (
            f"graspmap.sim.Picks({t['views']} views, first grasp held "
            f"{_percent(t['top1_held_rate'])}, within the top 5 {_percent(t['held_within_top5'])})"
        )

    def to_csv(self) -> str:
        """`picks.csv`'s text."""
        out = io.StringIO()
        w = csv.writer(out, lineterminator="\n")
        names = [n for n in (*PICK_COLUMNS, *PLAN_COLUMNS) if n in self._columns]
        w.writerow(names)
        cols = [[_text(v) for v in self._columns[n]] for n in names]
        for row in zip(*cols):
            w.writerow(row)
        return out.getvalue()

    def write(self, dir: str | os.PathLike) -> None:
        """Writes `dir/picks.csv` and `dir/pick.json`, each whole or not at all."""
        from . import _write_atomic

        d = pathlib.Path(dir)
        d.mkdir(parents=True, exist_ok=True)
        _write_atomic(d / "picks.csv", self.to_csv())
        _write_atomic(d / "pick.json", json.dumps(self.info, indent=2) + "\n")


def _percent(v) -> str:
    return "-" if v is None else f"{100 * v:.0f} %"


def _text(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.6g}"
    return str(v)


def find_binary(path: str | None = None) -> str:
    """The ``graspmap`` command pick and clutter run (``scan``, ``plan``): `path`, else
    ``GRASPMAP_BIN``, else ``graspmap`` on the ``PATH``, else the one this package installed
    beside the running Python (a virtual environment not activated)."""
    found = (
        path
        or os.environ.get("GRASPMAP_BIN")
        or shutil.which("graspmap")
        or shutil.which("graspmap", path=os.path.dirname(sys.executable))
    )
    if not found or not os.path.isfile(found):
        raise FileNotFoundError(
            "pick runs the graspmap command (scan and plan), which pip install graspmap puts "
            "on the PATH: put it there, or name one in GRASPMAP_BIN"
            + (f"; {found} is not a file" if found else "")
        )
    return os.fspath(found)


@dataclass
class _Object:
    """One object of a world: its name (the path given), mesh file for the scan, shape and
    mass, and where it is placed (position, quaternion w, x, y, z; mesh frame → table)."""

    name: str
    mesh_file: str
    units: str
    shape: _mesh.Shape
    mass: float
    mass_source: str
    centroid: np.ndarray
    placed: tuple


@dataclass
class _World:
    """A table and what stands on it: one object alone, or a scene's objects."""

    name: str
    scene: str | None
    index: int
    table: float
    table_center: tuple
    objects: list


def _vec3(text: str, what: str) -> np.ndarray:
    parts = str(text).split(",")
    try:
        v = np.array([float(p) for p in parts], dtype=np.float64)
    except ValueError:
        v = np.zeros(0)
    if len(v) != 3 or not np.isfinite(v).all():
        raise ValueError(f"{what}: '{text}' is not X,Y,Z (three finite numbers, metres)")
    return v


def read_masses(path: str | os.PathLike) -> dict:
    """A masses table (columns ``object``: a mesh file's stem, ``mass_kg``; others ignored)
    as {stem: kilograms}; a bad row is named by its line."""
    p = pathlib.Path(path)
    try:
        text = p.read_text()
    except OSError as e:
        raise ValueError(f"{p}: {e.strerror or e}") from None
    rows = list(csv.reader(io.StringIO(text)))
    header = [h.strip() for h in rows[0]] if rows else []
    if "object" not in header or "mass_kg" not in header:
        raise ValueError(f"{p}: line 1: a masses table needs the columns object and mass_kg")
    io_, im = header.index("object"), header.index("mass_kg")
    out = {}
    for n, row in enumerate(rows[1:], start=2):
        if not row or not any(c.strip() for c in row):
            continue
        try:
            name, mass = row[io_].strip(), float(row[im])
        except (IndexError, ValueError):
            raise ValueError(f"{p}: line {n}: mass_kg must be a number of kilograms") from None
        if not (math.isfinite(mass) and mass > 0):
            raise ValueError(f"{p}: line {n}: mass_kg must be > 0, got {row[im].strip()}")
        out[name] = mass
    return out


def _centroid(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """The volume centroid of a closed mesh (signed tetrahedra from the origin)."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    w = np.einsum("ij,ij->i", a, np.cross(b, c))
    return (w[:, None] * (a + b + c)).sum(0) / (4.0 * w.sum())


def _rotation(q_wxyz) -> np.ndarray:
    w, x, y, z = (float(c) for c in q_wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _settled_centres(objects, settled) -> list:
    """Each object's centre of mass where it came to rest: its volume centroid, posed."""
    return [p + _rotation(q) @ o.centroid for o, (p, q) in zip(objects, settled)]


def _inside(point: np.ndarray, v: np.ndarray, f: np.ndarray) -> bool:
    """Whether `point` lies inside the closed mesh: a ray's crossings, counted."""
    d = np.array([0.5773, 0.5774, 0.5773])
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    e1, e2 = b - a, c - a
    h = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, h)
    ok = np.abs(det) > 1e-15
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = point - a
    u = inv * np.einsum("ij,ij->i", s, h)
    q = np.cross(s, e1)
    w = inv * (q @ d)
    t = inv * np.einsum("ij,ij->i", e2, q)
    hit = ok & (u >= 0) & (w >= 0) & (u + w <= 1) & (t > 0)
    return bool(hit.sum() % 2 == 1)


def _make_object(mesh, name, units, collision, seed, mass, masses, density) -> _Object:
    shape = _mesh.shape(mesh, collision, seed, units, parts=False)
    stem = pathlib.Path(name).stem
    if mass is not None:
        kg, source = _mesh.mass_of(shape, mass, 1.0), "mass"
    elif masses is not None and stem in masses[1]:
        kg, source = masses[1][stem], os.fspath(masses[0])
    elif density is not None:
        kg, source = _mesh.mass_of(shape, None, density), f"density {density:g} kg/m³"
    else:
        raise ValueError(
            f"{name}: no mass: '{stem}' is not in {masses[0]} (its object column holds mesh "
            "file stems); add it, or give density (--density) for the objects it lacks"
        )
    centroid = _centroid(shape.vertices, shape.faces) if shape.closed else shape.vertices.mean(0)
    return _Object(name, "", units, shape, kg, source, centroid, (None, None))


def _scene_objects(path, units, collision, seed, mass, masses, density):
    """A scene file's table (height, center) and objects with their poses (SPEC §15)."""
    import tomllib

    p = pathlib.Path(path)
    try:
        doc = tomllib.loads(p.read_text())
    except OSError as e:
        raise ValueError(f"{p}: {e.strerror or e}") from None
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{p}: {e}") from None
    table = doc.get("table", {})
    height = float(table.get("height", 0.0))
    center = tuple(float(c) for c in table.get("center", (0.0, 0.0)))
    items = doc.get("object", [])
    if not items:
        raise ValueError(f"{p}: the scene has no [[object]] to pick")
    out = []
    for k, o in enumerate(items):
        if "mesh" not in o:
            raise ValueError(f"{p}: key object[{k}].mesh: missing")
        file = (p.parent / o["mesh"]).resolve()
        u = o.get("units", units)
        obj = _make_object(os.fspath(file), o["mesh"], u, collision, seed, mass, masses, density)
        pos = np.array([float(c) for c in o.get("position", (0.0, 0.0, 0.0))])
        if "quaternion" in o and "rpy" in o:
            raise ValueError(f"{p}: key object[{k}].rpy: give quaternion or rpy, not both")
        if "quaternion" in o:
            x, y, z, w = (float(c) for c in o["quaternion"])
            q = np.array([w, x, y, z])
        elif "rpy" in o:
            r, pi, ya = (math.radians(float(c)) for c in o["rpy"])
            q = _model._qmul(
                _model._axis_angle_wxyz(np.array([0.0, 0.0, 1.0]), ya),
                _model._qmul(
                    _model._axis_angle_wxyz(np.array([0.0, 1.0, 0.0]), pi),
                    _model._axis_angle_wxyz(np.array([1.0, 0.0, 0.0]), r),
                ),
            )
        else:
            q = np.array([1.0, 0.0, 0.0, 0.0])
        n = np.linalg.norm(q)
        if not (n > 1e-6 and np.isfinite(n)):
            raise ValueError(f"{p}: key object[{k}].quaternion: must be finite and not zero")
        obj.mesh_file = os.fspath(file)
        obj.placed = (pos, q / n)
        out.append(obj)
    return height, center, out


def _place_alone(obj: _Object, table: float) -> None:
    """A lone object stands on the table as its mesh frame has it (+z up), its volume
    centroid above the table's centre and its lowest collision point on the table."""
    low = float(obj.shape.collision_vertices()[:, 2].min())
    obj.placed = (
        np.array([-obj.centroid[0], -obj.centroid[1], table - low]),
        np.array([1.0, 0.0, 0.0, 0.0]),
    )


def _settings(world: _World, gripper: dict, mu: float, force: float, shake: bool) -> _model.Settings:
    return _model.Settings(
        gripper=gripper, mu=mu, force=force, mass=world.objects[0].mass, shake=shake, table=world.table
    )


def _prepare(job) -> dict:
    """Decomposes a world's objects where they need it (CoACD, the slow part, so on the
    workers), places a lone object on the table, settles them and returns what the views
    need: the trial model and the settled poses."""
    world, gripper, mu, force, shake, seed = job
    for o in world.objects:
        _mesh.decompose_parts(o.shape, seed)
    if world.scene is None:
        _place_alone(world.objects[0], world.table)
    s = _settings(world, gripper, mu, force, shake)
    objects = [(o.shape, o.mass) for o in world.objects]
    placed = [o.placed for o in world.objects]
    settled = _model.settle(_model.build_xml(objects, s, hand=False, placed=placed), len(objects))
    return {
        "xml": _model.build_xml(objects, s, hand=True, placed=settled),
        "settled": settled,
    }


def _camera_positions(centre, count, distance, elevation_deg, index) -> list:
    el = math.radians(elevation_deg)
    out = []
    for j in range(count):
        az = 2 * math.pi * (j + (index * _GOLDEN) % 1.0) / count
        out.append(centre + distance * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)]))
    return out


def _fmt(v) -> str:
    return ",".join(f"{float(c):.9g}" for c in v)


def _scene_toml(world: _World, settled, folder: pathlib.Path) -> pathlib.Path:
    lines = [
        "[table]",
        f"height = {world.table!r}",
        f"size = [{_model.TABLE_SIZE_M!r}, {_model.TABLE_SIZE_M!r}]",
        f"center = [{float(world.table_center[0])!r}, {float(world.table_center[1])!r}]",
    ]
    for o, (p, q) in zip(world.objects, settled):
        lines += [
            "",
            "[[object]]",
            f"mesh = {json.dumps(o.mesh_file)}",
            f"position = [{', '.join(repr(float(c)) for c in p)}]",
            f"quaternion = [{float(q[1])!r}, {float(q[2])!r}, {float(q[3])!r}, {float(q[0])!r}]",
            f'units = "{o.units}"',
        ]
    path = folder / "scene.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _whole_cloud(world: _World, settled, sample: int, seed: int, folder: pathlib.Path) -> pathlib.Path:
    """The whole objects sampled to `sample` points each, in their settled poses, on a table
    of points (a 0.5 m square every 5 mm about the objects), as a binary PLY with normals."""
    pts, nrm = [], []
    for o, (p, q) in zip(world.objects, settled):
        c = _core.load(o.mesh_file, sample=sample, seed=seed, units=o.units)
        r = _rotation(q)
        pts.append(np.asarray(c.points, dtype=np.float64) @ r.T + p)
        nrm.append(np.asarray(c.normals, dtype=np.float64) @ r.T)
    centre = np.mean([p for p, _ in settled], axis=0)
    n = round(_TABLE_SIDE_M / _TABLE_STEP_M)
    g = (np.arange(n) - (n - 1) / 2) * _TABLE_STEP_M
    gx, gy = np.meshgrid(g + centre[0], g + centre[1])
    pts.append(np.c_[gx.ravel(), gy.ravel(), np.full(gx.size, world.table)])
    nrm.append(np.tile([0.0, 0.0, 1.0], (gx.size, 1)))
    data = np.hstack([np.vstack(pts), np.vstack(nrm)]).astype("<f4")
    path = folder / "whole.ply"
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {len(data)}\n"
        + "".join(f"property float {k}\n" for k in ("x", "y", "z", "nx", "ny", "nz"))
        + "end_header\n"
    )
    path.write_bytes(header.encode() + data.tobytes())
    return path


def _run(binary: str, *args) -> subprocess.CompletedProcess:
    return subprocess.run([binary, "-q", *[os.fspath(a) for a in args]], capture_output=True, check=False, text=True)


def _target(world: _World, settled, origin, r, pad) -> int:
    """The object a grasp is for: the one nearest to its closing region's centre (distance
    to each object's box in its own frame)."""
    point = origin + r @ np.array([0.0, 0.0, pad["z0"] + pad["length"] / 2])
    best, at = 0, math.inf
    for i, (o, (p, q)) in enumerate(zip(world.objects, settled)):
        local = _rotation(q).T @ (point - p)
        lo, hi = o.shape.vertices.min(0), o.shape.vertices.max(0)
        d = float(np.linalg.norm(np.maximum(0.0, np.maximum(lo - local, local - hi))))
        if d < at - 1e-12:
            best, at = i, d
    return best


_RUNNERS: dict = {}


def _runner(xml: str, settings: _model.Settings) -> _model.Runner:
    """The compiled trial model of a world, kept while a process runs its views."""
    key = (xml, repr(settings))
    if key not in _RUNNERS:
        _RUNNERS.clear()  # one world at a time: its model is all that is kept
        _RUNNERS[key] = _model.Runner(xml, settings)
    return _RUNNERS[key]


def _surface(obj: _Object, pose, count: int = 10000) -> tuple:
    """`count` points sampled on an object's mesh (and their normals), moved to `pose`
    (position, quaternion w, x, y, z)."""
    import graspmap

    c = graspmap.load(obj.mesh_file, sample=count, units=obj.units)
    r = _rotation(pose[1])
    return np.asarray(c.points) @ r.T + pose[0], np.asarray(c.normals) @ r.T


def _attempt_picture(world: _World, camera, view, grasp, state, row, opts, path) -> None:
    """`path`: the grasp of a row that did not hold as planned on the view (left) and the
    scene after the attempt (right: the objects where the trial left them, the hand at its
    last pose with its fingers as far apart as they came to rest), both from the camera."""
    import graspmap

    gripper, measure = opts["gripper_arg"], row["measure"]
    value = [float(row["value"])] if grasp is not None else None
    grasps = None if grasp is None else np.array([grasp])
    if view is not None:
        c = graspmap.load(view)
        points, normals = np.asarray(c.points), np.asarray(c.normals)
        segments = np.where(points[:, 2] <= world.table + 0.004, 0, 1)
    else:
        parts = [_surface(o, p) for o, p in zip(world.objects, state["settled"])]
        points, normals = np.vstack([p for p, _ in parts]), np.vstack([n for _, n in parts])
        segments = np.concatenate([np.full(len(p), k + 1) for k, (p, _) in enumerate(parts)])
    width = [float(row["width"])] if grasp is not None and row.get("width") is not None else None
    title = f"{os.path.basename(world.name)}, rank {row['rank']}: as planned"
    planned, _ = graspmap.draw_grasps(
        points, grasps=grasps, widths=width, values=value, segments=segments.tolist(), normals=normals,
        gripper=gripper, camera=None if camera is None else tuple(camera), title=title, measure=measure,
    )  # fmt: skip
    # After: every object where it came to rest, the table about them, the hand.
    parts = [_surface(o, p) for o, p in zip(world.objects, state["objects"])]
    centre = np.mean([p for p, _ in state["objects"]], axis=0)
    g = np.arange(-0.3, 0.3, 0.005)
    xy = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2) + centre[:2]
    table = np.c_[xy, np.full(len(xy), world.table)]
    points = np.vstack([table, *[p for p, _ in parts]])
    normals = np.vstack([np.tile([0.0, 0.0, 1.0], (len(table), 1)), *[n for _, n in parts]])
    segments = np.concatenate([np.zeros(len(table), int), *[np.full(len(p), k + 1) for k, (p, _) in enumerate(parts)]])
    hand = None
    if grasp is not None:
        p, q = state["hand"]
        hand = np.array([[*p, *_xyzw(q)]])
    after, _ = graspmap.draw_grasps(
        points, grasps=hand, widths=None if hand is None else [state["gap"]], values=value,
        segments=segments.tolist(), normals=normals, gripper=gripper,
        camera=None if camera is None else tuple(camera), title=f"after the attempt: {row['outcome']}", measure=measure,
    )  # fmt: skip
    graspmap.write_png(np.concatenate([planned, after], axis=1), path)


def _view(job) -> dict:
    """One view: scan (or the whole objects), plan, execute the planned grasps; with
    ``opts["pictures"]``, a picture of each that did not hold."""
    (world, prepared, camera, cam_index, opts) = job
    settled = prepared["settled"]
    with tempfile.TemporaryDirectory(prefix="graspmap-pick-") as tmp:
        folder = pathlib.Path(tmp)
        top = ["--top", str(opts["top"])]
        if opts["draws"] and "--no-render" not in opts["plan_args"]:
            top.append("--no-render")
        common = ["--gripper", opts["gripper_arg"], "--mu", repr(opts["mu"]), *top]
        if camera is None:
            cloud = _whole_cloud(world, settled, opts["sample"], opts["seed"], folder)
            args = ["plan", cloud, *common, *_told(world, settled, opts["tell"]), *opts["plan_args"], "--out", folder / "plan"]
        else:
            scene = _scene_toml(world, settled, folder)
            view = folder / "view.pcd"
            centre = np.mean(_settled_centres(world.objects, settled), axis=0)
            seed = opts["seed"] + 1000 * world.index + cam_index
            done = _run(
                opts["binary"], "scan", "--scene", scene, "--camera", _fmt(camera), "--look-at", _fmt(centre),
                "--noise", opts["noise"], "--seed", str(seed), "--out", view,
            )  # fmt: skip
            if done.returncode != 0:
                raise RuntimeError(f"{world.name}: graspmap scan failed: {done.stderr.strip()}")
            told = _told(world, settled, opts["tell"])
            args = ["plan", view, "--camera", "file", *common, *told, *opts["plan_args"], "--out", folder / "plan"]
        done = _run(opts["binary"], *args)
        if done.returncode != 0:
            raise RuntimeError(f"{world.name}: graspmap plan failed: {done.stderr.strip()}")
        with open(folder / "plan" / "plan.csv", newline="") as f:
            grasps = list(csv.DictReader(f))
        plan = json.loads((folder / "plan" / "plan.json").read_text())
        t = plan["timings_s"]
        plan_ms = 1000.0 * sum(t.get(k, 0.0) for k in ("segment", "coarse", "refine"))
        settings = _settings(world, opts["gripper"], opts["mu"], opts["force"], opts["shake"])
        runner = _runner(prepared["xml"], settings)
        pad = opts["gripper"]["pad"]
        rows = []
        for rank in range(1, opts["top"] + 1):
            row = {"rank": rank, "measure": plan["measure"], "plan_ms": plan_ms}
            pose = None
            if rank <= len(grasps):
                g = grasps[rank - 1]
                pose = np.array([float(g[c]) for c in ("px", "py", "pz", "qx", "qy", "qz", "qw")])
                target = _target(world, settled, pose[:3], _rotation(_model.quat_wxyz(pose[3:])), pad)
                r = runner.run(pose[:3], pose[3:], target)
                row.update({c: g[c] for c in ("px", "py", "pz", "qx", "qy", "qz", "qw")})
                row.update({c: float(g[c]) for c in PLAN_COLUMNS if c in g})
                row["value"] = g["score"]
                row["outcome"] = "blocked" if r["blocked"] else ("held" if r["held"] else "dropped")
                row["slip"], row["rotation"] = r["slip"], r["rotation"]
                row["target"] = target
            else:
                row.update({"outcome": "none", "target": None})
            if opts["pictures"] and row["outcome"] != "held":
                state = runner.state() if pose is not None else {"objects": settled, "hand": None, "gap": 0.0}
                state["settled"] = settled
                path = pathlib.Path(opts["pictures"]) / f"{world.index}-{cam_index}-{rank}.png"
                view_file = None if camera is None else view
                _attempt_picture(world, camera, view_file, pose, state, row, opts, path)
                row["picture"] = os.fspath(path)
            rows.append(row)
    return {"rows": rows, "plan_ms": plan_ms}


TELL = ("mass", "com")


def _told(world: _World, settled, tell) -> list:
    """The ``plan`` flags that tell it the truth of a lone object: its mass (``--mass``) and
    its settled centre of mass (``--com``, the mesh's volume centroid where it came to rest);
    nothing when told nothing (a scene always)."""
    if not tell:
        return []
    ((o,), (com,)) = world.objects, _settled_centres(world.objects, settled)
    out = []
    if "mass" in tell:
        out += ["--mass", repr(float(o.mass))]
    if "com" in tell:
        out += ["--com", _fmt(com)]
    return out


def _tell(tell, scene, plan_list) -> tuple:
    """Checks ``tell``: a subset of `TELL`, for objects alone, and not also in the plan flags."""
    items = [tell] if isinstance(tell, str) else list(tell)
    items = [t.strip() for i in items for t in str(i).split(",") if t.strip()]
    for t in items:
        if t not in TELL:
            raise ValueError(f"tell: '{t}' is not one of {', '.join(TELL)}")
    if items and scene is not None:
        raise ValueError("tell: only for objects alone on the table (plan takes one mass and one centre of mass, a scene has several objects)")
    for t in items:
        if f"--{t}" in plan_list or any(a.startswith(f"--{t}=") for a in plan_list):
            raise ValueError(f"tell: {t} is told, and plan_args gives --{t} too")
    return tuple(t for t in TELL if t in items)


def _positive(name, v, unit=""):
    from . import _positive as positive

    return positive(name, v, unit)


def _whole_number(name, v, least=1) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < least:
        raise ValueError(f"{name} must be a whole number ≥ {least}, got {v!r}")
    return int(v)


def _noise(noise) -> str:
    if noise is None:
        return "0"
    text = str(noise).strip()
    if text == "kinect":
        return text
    try:
        sigma = float(text)
    except ValueError:
        sigma = float("nan")
    if not (math.isfinite(sigma) and sigma >= 0):
        raise ValueError(f"noise must be a standard deviation in metres ≥ 0 or kinect, got '{noise}'")
    return repr(sigma)


def _check_plan_args(binary: str, plan_args: list, top: int) -> None:
    """Parses the plan flags as ``graspmap plan`` does, before anything runs: a bad flag gets
    plan's own message."""
    with tempfile.TemporaryDirectory(prefix="graspmap-pick-") as tmp:
        missing = pathlib.Path(tmp) / "no-such-view.pcd"
        done = _run(binary, "plan", missing, "--camera", "file", "--top", str(top), *plan_args, "--out", pathlib.Path(tmp) / "p")
    if done.returncode == 2:
        raise ValueError(f"plan_args (--plan-args): graspmap plan says: {done.stderr.strip()}")


def _draws(binary: str) -> bool:
    """Whether this ``graspmap plan`` draws pictures unless told ``--no-render`` (an older
    binary, run to compare with, draws none)."""
    return "--no-render" in _run(binary, "plan", "--help").stdout


def pick(
    objects: Sequence = (),
    scene: str | os.PathLike | None = None,
    cameras: int = 4,
    camera: Sequence | None = None,
    camera_distance: float = 0.55,
    elevation: float = 35.0,
    noise: None | float | str = None,
    plan_args: str | Sequence[str] = "",
    gripper: str = "jaw-100",
    mu: float = 0.5,
    force: float | None = None,
    top: int = 5,
    mass: float | None = None,
    masses: str | os.PathLike | None = None,
    density: float | None = None,
    whole: bool = False,
    sample: int = 20000,
    tell: str | Sequence[str] = (),
    table: float = 0.0,
    collision: str = "auto",
    shake: bool = True,
    units: str = "m",
    workers: int | None = None,
    seed: int = 0,
    progress: Callable[[int, int], Any] | None = None,
    binary: str | None = None,
    command: str | None = None,
    pictures: str | os.PathLike | None = None,
) -> Picks:
    """Pick trials (SPEC §13): each object on a table, seen, planned and its planned grasps
    executed in MuJoCo; returns the `Picks` (``picks.csv``'s columns, ``pick.json`` in
    ``.info``).

    objects: mesh files (PLY, OBJ, STL, closed), each placed alone on the table as its mesh
        frame stands (+z up), its volume centroid above the table's centre; or ``scene``, a
        SPEC §15 scene file whose objects stand on the table together.
    cameras, camera_distance, elevation: views around each object (or the scene): azimuths
        spread evenly and turned by the object's index, at that distance (m) and elevation
        (degrees) from its centre; or ``camera``, positions X,Y,Z in the table's frame.
    noise: depth noise (``graspmap scan --noise``: metres or "kinect"). plan_args: more
        ``graspmap plan`` flags (``--camera file`` is always given). whole: plan on the whole
        objects instead (``sample`` points each, with the table's, no camera). tell: what
        ``plan`` is told of each lone object that a robot may not know, for studies of what it
        is worth: ``"mass"`` (its true mass, ``--mass``), ``"com"`` (its centre of mass as it
        settled, ``--com``), or both [neither: plan guesses both, SPEC §16].
    gripper, mu, force: the gripper (preset or TOML file), friction and each finger's force
        [the gripper's]. top: grasps executed per view, in rank order.
    mass, masses, density: one mass for every object (kg), else a table (columns object =
        the mesh file's stem, mass_kg), else density (kg/m³) × volume [500 without masses].
    table: the table top's height; collision, shake, units, workers, seed: as ``simulate``.
    pictures: a folder for a picture of each row that did not hold, ``<row>.png`` (``<row>``
        its index among ``picks.csv``'s rows, from 0): the grasp as planned on the view, and
        the scene after the attempt, from the view's camera.
    """
    from . import _workers

    bin_ = find_binary(binary)
    if scene is None and not objects:
        raise ValueError("give objects (mesh files) or a scene (--scene SCENE.toml)")
    if scene is not None and objects:
        raise ValueError("give objects or a scene, not both")
    if isinstance(objects, (str, os.PathLike)):
        objects = [objects]
    top = _whole_number("top", top)
    cameras = _whole_number("cameras", cameras)
    sample = _whole_number("sample", sample)
    camera_distance = _positive("camera_distance", camera_distance, "metres")
    if not (isinstance(elevation, (int, float)) and -90 < float(elevation) < 90):
        raise ValueError(f"elevation must be between -90 and 90 degrees, got {elevation}")
    mu = _positive("mu", mu)
    if not math.isfinite(float(table)):
        raise ValueError(f"table must be a finite height, got {table}")
    table = float(table)
    g = _core_gripper(gripper)
    force = _positive("force", g["force"] if force is None else force, "newtons")
    g["force"] = force
    if mass is not None:
        mass = _positive("mass", mass, "kilograms")
    if density is not None:
        density = _positive("density", density, "kg/m³")
    table_masses = None
    if masses is not None:
        table_masses = (os.fspath(masses), read_masses(masses))
    elif density is None:
        density = 500.0
    noise_text = _noise(noise)
    plan_list = shlex.split(plan_args) if isinstance(plan_args, str) else [str(a) for a in plan_args]
    given = None
    if camera is not None:
        given = [_vec3(c if isinstance(c, str) else ",".join(str(x) for x in c), "camera") for c in camera]
        if not given:
            raise ValueError("camera: give at least one position X,Y,Z")
    _check_plan_args(bin_, plan_list, top)
    told = _tell(tell, scene, plan_list)
    n_workers = _workers(workers)
    worlds = _worlds(objects, scene, units, collision, int(seed), mass, table_masses, density, table)
    for w in worlds:
        for c in given or []:
            if c[2] <= w.table:
                raise ValueError(f"camera {_fmt(c)}: below the table (its top is at z = {w.table:g})")
    t0 = time.perf_counter()
    if pictures is not None:
        os.makedirs(pictures, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="graspmap-pick-meshes-") as tmp:
        pictures_tmp = None
        if pictures is not None:
            pictures_tmp = os.path.join(tmp, "pictures")
            os.makedirs(pictures_tmp)
        for w in worlds:
            for k, o in enumerate(w.objects):
                if not o.mesh_file:
                    path = pathlib.Path(tmp) / f"object{w.index}_{k}.obj"
                    _write_obj(path, o.shape.vertices, o.shape.faces)
                    o.mesh_file, o.units = os.fspath(path), "m"
        prepared = _map(_prepare, [(w, g, mu, force, shake, int(seed)) for w in worlds], n_workers)
        t_settle = time.perf_counter() - t0
        views = []
        for w, pr in zip(worlds, prepared):
            settled = pr["settled"]
            centre = np.mean(_settled_centres(w.objects, settled), axis=0)
            cams = given if given is not None else _camera_positions(centre, cameras, camera_distance, elevation, w.index)
            for c in cams:
                for o, (p, q) in zip(w.objects, settled):
                    if _inside(_rotation(q).T @ (c - p), o.shape.vertices, o.shape.faces):
                        raise ValueError(f"camera {_fmt(c)}: inside the object {o.name}")
            if whole:
                views.append((w, pr, None, -1))
            else:
                views += [(w, pr, c, j) for j, c in enumerate(cams)]
        opts = {
            "binary": bin_, "top": top, "gripper": g, "gripper_arg": os.fspath(gripper), "mu": mu,
            "force": force, "shake": shake, "plan_args": plan_list, "noise": noise_text,
            "sample": sample, "seed": int(seed), "tell": told, "draws": _draws(bin_),
            "pictures": pictures_tmp,
        }  # fmt: skip
        t1 = time.perf_counter()
        results = _map(_view, [(w, pr, c, j, opts) for (w, pr, c, j) in views], n_workers, progress)
        t_views = time.perf_counter() - t1
        if pictures is not None:
            # Each row's picture under its index among picks.csv's rows.
            rows = [row for res in results for row in res["rows"]]
            for i, row in enumerate(rows):
                if "picture" in row:
                    shutil.move(row["picture"], pathlib.Path(pictures) / f"{i}.png")
    columns = _columns(views, results)
    settings = {
        "cameras": cameras, "camera": None if given is None else [c.tolist() for c in given],
        "camera_distance": camera_distance, "elevation": elevation, "noise": noise_text,
        "plan_args": plan_list, "gripper": os.fspath(gripper), "gripper_boxes": g, "mu": mu,
        "force": force, "top": top, "whole": whole, "sample": sample, "table": table,
        "collision": collision, "shake": shake, "seed": int(seed), "density": density,
        "masses": table_masses[0] if table_masses else None, "mass": mass, "tell": list(told),
    }  # fmt: skip
    info = _info(worlds, prepared, views, results, columns, settings, command, n_workers,
                 {"settle": t_settle, "views": t_views})
    return Picks(columns, info)


def _worlds(objects, scene, units, collision, seed, mass, masses, density, table) -> list:
    """The tables to pick from: each object alone, or the scene's objects together."""
    if scene is not None:
        height, center, objs = _scene_objects(scene, units, collision, seed, mass, masses, density)
        return [_World(os.fspath(scene), os.fspath(scene), 0, height, center, objs)]
    worlds = []
    for i, m in enumerate(objects):
        name = os.fspath(m) if isinstance(m, (str, os.PathLike)) else "(vertices, faces)"
        obj = _make_object(m, name, units, collision, seed, mass, masses, density)
        obj.mesh_file = os.path.abspath(m) if isinstance(m, (str, os.PathLike)) else ""
        worlds.append(_World(name, None, i, table, (0.0, 0.0), [obj]))
    return worlds


def _core_gripper(gripper) -> dict:
    from .. import gripper as resolve

    if not isinstance(gripper, (str, os.PathLike)):
        raise ValueError(  # noqa: TRY004 (SPEC §12: bad input raises ValueError)
            "gripper must be a preset name or a gripper TOML file (graspmap plan reads it)"
        )
    return resolve(os.fspath(gripper))


def _write_obj(path: pathlib.Path, v: np.ndarray, f: np.ndarray) -> None:
    with open(path, "w") as out:
        out.writelines(f"v {x!r} {y!r} {z!r}\n" for x, y, z in v.tolist())
        out.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f.tolist())


def _map(fn, jobs: list, workers: int, progress=None) -> list:
    """`fn` over `jobs` in order, on `workers` processes (the results are the same for any)."""
    if workers == 1 or len(jobs) <= 1:
        out = []
        for j in jobs:
            out.append(fn(j))
            if progress:
                progress(len(out), len(jobs))
        return out
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("spawn")
    out = []
    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx) as pool:
        for r in pool.map(fn, jobs):
            out.append(r)
            if progress:
                progress(len(out), len(jobs))
    return out


def _xyzw(q_wxyz) -> list:
    w, x, y, z = (float(c) for c in q_wxyz)
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    return [x, y, z, w]


def _columns(views, results) -> dict:
    cols = {c: [] for c in (*PICK_COLUMNS, *PLAN_COLUMNS)}
    for (w, pr, cam, j), res in zip(views, results):
        for row in res["rows"]:
            t = row["target"]
            obj = w.objects[t] if t is not None else None
            cols["object"].append(obj.name if obj is not None else (w.objects[0].name if w.scene is None else ""))
            cols["camera"].append(j)
            for k, c in zip(("cx", "cy", "cz"), cam if cam is not None else (None, None, None)):
                cols[k].append(None if c is None else float(c))
            cols["rank"].append(row["rank"])
            for c in ("px", "py", "pz", "qx", "qy", "qz", "qw", "value"):
                cols[c].append(float(row[c]) if c in row else None)
            cols["measure"].append(row["measure"])
            cols["outcome"].append(row["outcome"])
            cols["slip"].append(row.get("slip"))
            cols["rotation"].append(row.get("rotation"))
            cols["plan_ms"].append(row["plan_ms"])
            pose = pr["settled"][t if t is not None else 0]
            if t is None and w.scene is not None:
                pose = None
            vals = (None,) * 7 if pose is None else (*[float(c) for c in pose[0]], *_xyzw(pose[1]))
            for c, v in zip(("ox", "oy", "oz", "oqx", "oqy", "oqz", "oqw"), vals):
                cols[c].append(v)
            cols["scene"].append(w.scene or "")
            for c in PLAN_COLUMNS:
                cols[c].append(row.get(c))
    out = {}
    for c, v in cols.items():
        if c in ("camera", "rank"):
            out[c] = np.array(v, dtype=np.int64)
        elif c in ("object", "measure", "outcome", "scene"):
            out[c] = np.array(v, dtype=object)
        else:
            out[c] = np.array([np.nan if x is None else x for x in v], dtype=np.float64)
    return out


def _figures(views_rows: list) -> dict:
    """A group of views' figures: each view's rows by rank."""
    n = len(views_rows)
    if n == 0:
        return {"views": 0}
    first = [rows[0]["outcome"] for rows in views_rows]
    within = [any(r["outcome"] == "held" for r in rows[:5]) for rows in views_rows]
    executed = [r for rows in views_rows for r in rows if r["outcome"] != "none"]
    plan_ms = np.array([rows[0]["plan_ms"] for rows in views_rows])
    return {
        "views": n,
        "top1_held_rate": round(sum(o == "held" for o in first) / n, 6),
        "held_within_top5": round(sum(within) / n, 6),
        "top1_blocked_rate": round(sum(o == "blocked" for o in first) / n, 6),
        "blocked_rate": round(sum(r["outcome"] == "blocked" for r in executed) / len(executed), 6) if executed else None,
        "no_grasp_rate": round(sum(o == "none" for o in first) / n, 6),
        "grasps_executed": len(executed),
        "grasps_held": sum(r["outcome"] == "held" for r in executed),
        "plan_ms": {
            "p50": round(float(np.percentile(plan_ms, 50)), 3),
            "p95": round(float(np.percentile(plan_ms, 95)), 3),
        },
    }


def _info(worlds, prepared, views, results, columns, settings, command, workers, timings) -> dict:
    import mujoco

    groups: dict = {}
    for (w, _, _, _), res in zip(views, results):
        groups.setdefault(w.name, []).append(res["rows"])
    per = {}
    for w, pr in zip(worlds, prepared):
        f = _figures(groups.get(w.name, []))
        f["objects"] = [
            {
                "object": o.name,
                "mass_kg": o.mass,
                "mass_source": o.mass_source,
                "collision": o.shape.collision,
                "settled": {"position": [float(c) for c in p], "quaternion_xyzw": _xyzw(q)},
            }
            for o, (p, q) in zip(w.objects, pr["settled"])
        ]
        per[w.name] = f
    key = "scenes" if any(w.scene for w in worlds) else "objects"
    return {
        "graspmap": _core.__version__,
        "mujoco": mujoco.__version__,
        "command": command or "graspmap.sim.pick",
        "settings": settings,
        "masses_kg": {o.name: o.mass for w in worlds for o in w.objects},
        key: per,
        "total": _figures([rows for rows_list in groups.values() for rows in rows_list]),
        "outcomes": {o: int((columns["outcome"] == o).sum()) for o in OUTCOMES},
        "timings_s": {k: round(v, 3) for k, v in timings.items()},
        "workers": workers,
    }
