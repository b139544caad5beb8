"""Physics-labelled grasp datasets for learned grasping, in ACRONYM's layout (issue 31): per
object, a map for the gripper, grasps sampled from it (good ones, random ones and near
misses), each executed in MuJoCo (SPEC §13), and one ``<stem>.h5`` that ACRONYM's,
Contact-GraspNet's and GraspGen's loaders read (``<stem>.parquet`` with
``format="parquet"``).

>>> import graspmap.sim
>>> d = graspmap.sim.dataset(["mug.ply", "box.ply"], "data", grasps=2000, gripper="franka-hand")
>>> d["objects"]["mug"]["held"], d["grasps_per_s"]          # dataset.json's content

Files are written whole or not at all; a rerun skips an object whose file holds the same
settings; ``shard=(K, N)``/``"K/N"``/``"auto"`` takes one share of the objects (Slurm job
arrays, Kubernetes Indexed Jobs), ``ray=ADDRESS`` runs one Ray task per object.
"""

from __future__ import annotations

import io
import json
import os
import pathlib
import time
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .. import _core
from . import POSE_COLUMNS, _write_atomic
from . import mesh as _mesh

__all__ = ["ACRONYM_TYPES", "FORMATS", "MIX", "SAMPLES", "TRIALS", "dataset", "mount_offset"]

#: How the grasps are drawn from the map: ``mix`` (the map's best by its ranking, random
#: ``ok`` poses, and near misses: perturbed ``ok`` poses and ``ok`` poses drawn back until
#: their contacts sit at the fingertips or just beyond), ``ok`` (random ``ok`` poses) or
#: ``all`` (random poses of any status).
SAMPLES = ("mix", "ok", "all")
#: ``floating``: SPEC §13's trial of a floating object; ``pick``: on a table (SPEC §13's pick
#: trials), the object standing at its lowest point as its mesh frame stands.
TRIALS = ("floating", "pick")
FORMATS = ("h5", "parquet")
#: The shares of ``mix``: the best ``ok`` poses by ``p_hold``, random ``ok`` poses,
#: perturbed ``ok`` poses, and ``ok`` poses drawn back along the approach.
MIX = {"top": 0.2, "ok": 0.3, "perturbed": 0.3, "outside": 0.2}
#: A perturbed pose: each position coordinate moves by N(0, PERTURB_M) metres, and the
#: gripper turns by N(0, PERTURB_DEG) degrees about a random axis through its origin.
PERTURB_M = 0.005
PERTURB_DEG = 10.0
#: An "outside" pose is drawn back along its approach until its contacts' midpoint sits
#: U(−OUTSIDE_M, OUTSIDE_M) from the fingertips (negative: beyond them, a miss).
OUTSIDE_M = 0.010
#: ACRONYM's `gripper/type` for graspmap's presets (the others keep graspmap's name).
ACRONYM_TYPES = {"franka-hand": "franka_panda"}
#: The distance from SPEC §2's origin (the palm's front face) back to the frame ACRONYM's
#: grasps give, per preset: for the Franka Hand the hand's mounting flange (``panda_hand``,
#: 0.07 m behind the palm's front, as ACRONYM's ``franka_panda`` grasps are). Every other
#: gripper: the back face of its palm (where a wrist mounts).
MOUNT_M = {"franka-hand": 0.07}
#: The cloud each object's map is computed on: this many points sampled on the mesh.
POINTS = 20000

#: The map columns written as whole numbers.
_INT_COLUMNS = ("pose", "shell", "dir", "roll")


def mount_offset(gripper) -> np.ndarray:
    """The fixed 4 × 4 transform from SPEC §3's pose frame to ACRONYM's gripper frame for
    `gripper` (a preset name, a TOML file, or a dict): ``transforms = pose @ offset``, a
    translation of −d along the approach axis z (``MOUNT_M``'s d for a preset it names,
    else the distance to the back face of the palm)."""
    name = gripper if isinstance(gripper, str) else None
    if name in MOUNT_M:
        d = MOUNT_M[name]
    else:
        from .. import gripper as resolve

        g = resolve(gripper)
        d = max(0.0, -min(_box_low_z(b) for b in g["palm"]))
    t = np.eye(4)
    t[2, 3] = -d
    return t


def _box_low_z(b: dict) -> float:
    """The lowest z of a gripper box's corners, turned as the simulator turns it."""
    from .model import _box
    from .picks import _rotation

    centre, q, half = _box(b, 1.0)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    return float((corners @ _rotation(q).T)[:, 2].min() + centre[2])


@dataclass(frozen=True)
class _Job:
    """One object's work: everything `_label` needs, picklable for worker processes and Ray."""

    path: str
    stem: str
    grasps: int
    sample: str
    trial: str
    gripper: Any  # the spec as given: a preset name, a TOML path or a dict
    mu: float
    force: float | None
    mass: float | None
    mass_source: str
    density: float
    seed: int
    units: str
    collision: str
    directions: int
    rolls: int
    format: str
    workers: int = 1


def _rng(seed: int, stem: str) -> np.random.Generator:
    """An object's generator: from the run's seed and the object's name alone, so that a
    file is the same whatever else the run holds, its shard or its worker."""
    return np.random.default_rng([int(seed), zlib.crc32(stem.encode())])


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products of (…, 4) quaternions x, y, z, w."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def _matrices(poses: np.ndarray) -> np.ndarray:
    """(N, 4, 4) homogeneous transforms of (N, 7) poses px, py, pz, qx, qy, qz, qw."""
    x, y, z, w = poses[:, 3], poses[:, 4], poses[:, 5], poses[:, 6]
    t = np.zeros((len(poses), 4, 4))
    t[:, 0, 0] = 1 - 2 * (y * y + z * z)
    t[:, 0, 1] = 2 * (x * y - w * z)
    t[:, 0, 2] = 2 * (x * z + w * y)
    t[:, 1, 0] = 2 * (x * y + w * z)
    t[:, 1, 1] = 1 - 2 * (x * x + z * z)
    t[:, 1, 2] = 2 * (y * z - w * x)
    t[:, 2, 0] = 2 * (x * z - w * y)
    t[:, 2, 1] = 2 * (y * z + w * x)
    t[:, 2, 2] = 1 - 2 * (x * x + y * y)
    t[:, :3, 3] = poses[:, :3]
    t[:, 3, 3] = 1.0
    return t


def _draw(m, job: _Job, rng: np.random.Generator) -> tuple[np.ndarray, list, np.ndarray]:
    """The job's poses drawn from map `m`: (N, 7) poses, each one's source, and the map
    pose it came from."""
    poses = np.stack([np.asarray(m[c], dtype=np.float64) for c in POSE_COLUMNS], axis=1)
    index = np.asarray(m["pose"], dtype=np.int64)
    ok = np.flatnonzero(np.asarray(m["status"]) == "ok")
    n = job.grasps
    if job.sample == "all" or len(ok) == 0:
        rows = rng.choice(len(poses), size=n, replace=len(poses) < n)
        return poses[rows], ["any"] * n, index[rows]
    if job.sample == "ok":
        rows = rng.choice(ok, size=n, replace=len(ok) < n)
        return poses[rows], ["ok"] * n, index[rows]
    counts = {k: round(share * n) for k, share in MIX.items()}
    counts["outside"] = n - counts["top"] - counts["ok"] - counts["perturbed"]
    rank = np.asarray(m["p_hold"] if "p_hold" in m else m["q_fs"], dtype=np.float64)[ok]
    best = ok[np.lexsort((index[ok], -rank))]
    top = best[: counts["top"]]
    rest = best[counts["top"] :]
    rand = np.sort(rng.choice(rest, size=min(counts["ok"], len(rest)), replace=False))
    counts["perturbed"] += counts["top"] + counts["ok"] - len(top) - len(rand)
    out, source, base = [poses[top], poses[rand]], ["top"] * len(top) + ["ok"] * len(rand), [top, rand]

    k = counts["perturbed"]
    rows = rng.choice(ok, size=k, replace=True)
    p = poses[rows].copy()
    p[:, :3] += rng.normal(0.0, PERTURB_M, size=(k, 3))
    axis = rng.normal(size=(k, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    half = np.radians(rng.normal(0.0, PERTURB_DEG, size=k)) / 2
    turn = np.concatenate([axis * np.sin(half)[:, None], np.cos(half)[:, None]], axis=1)
    p[:, 3:] = _quat_mul(turn, p[:, 3:])
    out.append(p)
    source += ["perturbed"] * k
    base.append(rows)

    k = counts["outside"]
    rows = rng.choice(ok, size=k, replace=True)
    p = poses[rows].copy()
    approach = np.stack([np.asarray(m[c], dtype=np.float64)[rows] for c in ("ax", "ay", "az")], axis=1)
    depth = np.asarray(m["tip_depth"], dtype=np.float64)[rows] if "tip_depth" in m else np.zeros(k)
    back = depth + rng.uniform(-OUTSIDE_M, OUTSIDE_M, size=k)
    p[:, :3] -= approach * back[:, None]
    out.append(p)
    source += ["outside"] * k
    base.append(rows)

    all_poses = np.concatenate(out)
    q = all_poses[:, 3:]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 3] < 0] *= -1
    return all_poses, source, index[np.concatenate(base)]


def _object_facts(shape, kg: float, units: str) -> dict:
    """ACRONYM's `object/…` figures of a shape (in metres, whatever the mesh's units)."""
    from .picks import _centroid

    closed = shape.closed
    volume = shape.volume if closed else shape.hull_volume
    com = _centroid(shape.vertices, shape.faces) if closed else shape.vertices.mean(0)
    return {
        "scale": 0.001 if units == "mm" else 1.0,
        "mass": float(kg),
        "com": np.asarray(com, dtype=np.float64),
        "volume": float(volume),
        "density": float(kg) / float(volume),
    }


def _label(job: _Job) -> dict:
    """One object: its map, the drawn grasps scored and executed, the file's bytes."""
    from .. import Scorer
    from .. import map as make_map
    from . import simulate

    _core.quiet_window_system()
    t0 = time.perf_counter()
    shape = _mesh.shape(job.path, job.collision, job.seed, job.units)
    kg = _mesh.mass_of(shape, job.mass, job.density)
    resolved = _gripper_dict(job.gripper, job.force)
    spec = json.loads(_spec_text(resolved))
    options = {
        "gripper": spec, "mu": job.mu, "mass": kg, "sample": POINTS, "seed": job.seed, "units": job.units,
    }  # fmt: skip
    table = None
    if job.trial == "pick":
        table = float(shape.collision_vertices()[:, 2].min())
        options["plane"] = f"0,0,1,{-table!r}"
    m = make_map(job.path, directions=job.directions, rolls=job.rolls, radius="auto", **options)
    rng = _rng(job.seed, job.stem)
    poses, source, base = _draw(m, job, rng)
    order = rng.permutation(len(poses))
    poses, base = poses[order], base[order]
    source = [source[i] for i in order]
    scored = Scorer().score(job.path, poses, **options)
    t_map = time.perf_counter() - t0
    trials = simulate(
        job.path, poses, gripper=spec, mu=job.mu, force=resolved["force"], mass=kg,
        collision=job.collision, workers=job.workers, seed=job.seed, which="all",
        units=job.units, table=table,
    )  # fmt: skip
    seconds = time.perf_counter() - t0
    offset = mount_offset(job.gripper)
    columns = {c: np.asarray(scored[c]) for c in scored}
    labels = {k: np.asarray(trials[k]) for k in ("held", "stable", "blocked", "slip", "rotation")}
    facts = _object_facts(shape, kg, job.units)
    content = {
        "job": job, "poses": poses, "source": source, "base": base, "columns": columns, "labels": labels,
        "offset": offset, "facts": facts, "toml": _core.gripper_toml(_spec_text(resolved)),
    }  # fmt: skip
    data = _h5_bytes(content) if job.format == "h5" else _parquet_bytes(content)
    held = int(labels["held"].sum())
    return {
        "stem": job.stem,
        "bytes": data,
        "summary": {
            "grasps": len(poses),
            "held": held,
            "held_rate": round(held / len(poses), 4) if len(poses) else None,
            "blocked": int(labels["blocked"].sum()),
            "by_source": {
                s: {"grasps": int(sum(1 for x in source if x == s)),
                    "held": int(sum(int(h) for x, h in zip(source, labels["held"]) if x == s))}
                for s in dict.fromkeys(source)
            },
            "mass_kg": kg,
            "collision": shape.collision,
            "map_poses": int(m.rows),
            "map_ok": int((np.asarray(m["status"]) == "ok").sum()),
            "seconds": round(seconds, 3),
            "map_seconds": round(t_map, 3),
        },
    }


def _gripper_dict(gripper, force: float | None) -> dict:
    """The gripper as ``graspmap.gripper`` resolves it, with `force` when given."""
    from .. import gripper as resolve

    g = resolve(gripper)
    if force is not None:
        g["force"] = float(force)
    return g


def _spec_text(g: dict) -> str:
    """A resolved gripper as the library's spec (its keys as JSON): a jaw by its six keys,
    else its boxes, with its force."""
    keys = ("opening", "finger_width", "finger_thickness", "finger_length", "palm_depth", "palm_width")
    if all(k in g for k in keys):
        return json.dumps({**{k: g[k] for k in keys}, "force": g["force"]})
    return json.dumps({k: g[k] for k in ("pad", "palm", "finger", "force") if k in g})


def _text_array(values) -> np.ndarray:
    import h5py

    return np.array(list(values), dtype=h5py.string_dtype())


def _h5_bytes(c: dict) -> bytes:
    """The object's file in ACRONYM's layout, plus graspmap's own keys."""
    import h5py

    job: _Job = c["job"]
    buf = io.BytesIO()
    with h5py.File(buf, "w", libver="earliest", track_order=False) as f:
        g = f.create_group("grasps")
        g.create_dataset("transforms", data=_matrices(c["poses"]) @ c["offset"])
        g.create_dataset("qualities/flex/object_in_gripper", data=c["labels"]["held"].astype(np.int8))
        mj = g.create_group("qualities/mujoco")
        for k in ("held", "stable", "blocked"):
            mj.create_dataset(k, data=c["labels"][k].astype(np.int8))
        for k in ("slip", "rotation"):
            mj.create_dataset(k, data=c["labels"][k].astype(np.float64))
        gm = g.create_group("graspmap")
        gm.create_dataset("poses", data=c["poses"])
        gm.create_dataset("source", data=_text_array(c["source"]))
        gm.create_dataset("map_pose", data=c["base"].astype(np.int64))
        for name, v in c["columns"].items():
            if name == "status" or v.dtype.kind in "OUS":
                gm.create_dataset(name, data=_text_array(v))
            elif name in _INT_COLUMNS:
                gm.create_dataset(name, data=v.astype(np.int64))
            else:
                gm.create_dataset(name, data=v.astype(np.float32))
        o = f.create_group("object")
        o.create_dataset("file", data=job.path, dtype=h5py.string_dtype())
        for k in ("scale", "mass", "volume", "density"):
            o.create_dataset(k, data=np.float64(c["facts"][k]))
        o.create_dataset("com", data=c["facts"]["com"])
        o.create_dataset("friction", data=np.float64(job.mu))
        gr = f.create_group("gripper")
        gr.create_dataset("type", data=_gripper_type(job.gripper), dtype=h5py.string_dtype())
        gr.create_dataset("configuration", data=c["toml"], dtype=h5py.string_dtype())
        gr.create_dataset("offset", data=c["offset"])
        f.create_dataset("graspmap/settings", data=_settings_text(job), dtype=h5py.string_dtype())
        f.create_dataset("graspmap/version", data=_core.__version__, dtype=h5py.string_dtype())
    return buf.getvalue()


def _parquet_bytes(c: dict) -> bytes:
    """One row per grasp: the object, the ACRONYM transform's 16 entries, the labels, and
    graspmap's columns, as `map.parquet` types them (whole numbers int64, figures float32,
    text UTF-8)."""
    job: _Job = c["job"]
    n = len(c["poses"])
    t = (_matrices(c["poses"]) @ c["offset"]).reshape(n, 16)
    cols = [("object", [job.stem] * n), ("grasp", np.arange(n, dtype=np.int64))]
    cols += [(f"t{i}{k}", t[:, 4 * i + k].astype(np.float32)) for i in range(4) for k in range(4)]
    cols.append(("object_in_gripper", c["labels"]["held"].astype(np.int64)))
    for k in ("held", "stable", "blocked"):
        cols.append((k, c["labels"][k].astype(np.int64)))
    for k in ("slip", "rotation"):
        cols.append((k, c["labels"][k].astype(np.float32)))
    cols += [("source", list(c["source"])), ("map_pose", c["base"].astype(np.int64))]
    for name, v in c["columns"].items():
        if name == "status" or v.dtype.kind in "OUS":
            cols.append((name, [str(s) for s in v]))
        elif name in _INT_COLUMNS:
            cols.append((name, v.astype(np.int64)))
        else:
            cols.append((name, v.astype(np.float32)))
    return bytes(_core.parquet_bytes(cols))


def _gripper_type(gripper) -> str:
    if isinstance(gripper, str):
        if gripper in ACRONYM_TYPES:
            return ACRONYM_TYPES[gripper]
        return pathlib.Path(gripper).stem if gripper.endswith(".toml") else gripper
    return "custom"


def _settings(job: _Job) -> dict:
    """What decides an object's file (its rerun is skipped when these are the same)."""
    return {
        "mesh": job.path,
        "grasps": job.grasps,
        "sample": job.sample,
        "trial": job.trial,
        "gripper": _spec_text(_gripper_dict(job.gripper, job.force)),
        "mu": job.mu,
        "mass_kg": job.mass,
        "mass_source": job.mass_source,
        "density": job.density,
        "seed": job.seed,
        "units": job.units,
        "collision": job.collision,
        "directions": job.directions,
        "rolls": job.rolls,
        "points": POINTS,
        "format": job.format,
        "graspmap": _core.__version__,
    }


def _settings_text(job: _Job) -> str:
    return json.dumps(_settings(job), sort_keys=True)


def _finished(path: pathlib.Path, job: _Job) -> bool:
    """Whether `path` holds this job's object, made with the same settings."""
    if not path.is_file():
        return False
    want = _settings_text(job)
    try:
        if job.format == "h5":
            import h5py

            with h5py.File(path, "r") as f:
                have = f["graspmap/settings"][()]
                return (have.decode() if isinstance(have, bytes) else have) == want
        meta = path.with_suffix(".parquet.json")
        return meta.is_file() and json.loads(meta.read_text()).get("settings") == json.loads(want)
    except (OSError, KeyError, ValueError):
        return False  # a damaged or foreign file: made again


def _choice(name: str, v, choices: Sequence[str]) -> str:
    if v not in choices:
        raise ValueError(f"invalid {name} '{v}' ({' or '.join(choices)})")
    return v


def _shard_of(shard, shards) -> tuple[int, int]:
    if shard is None:
        return 0, 1
    if isinstance(shard, tuple):
        k, n = shard
        return _core.shard(f"{k}/{n}")
    return _core.shard(str(shard), shards)


def dataset(
    inputs: str | os.PathLike | Sequence[str | os.PathLike],
    out: str | os.PathLike,
    grasps: int = 2000,
    sample: str = "mix",
    trial: str = "floating",
    gripper="jaw-100",
    mu: float = 0.5,
    force: float | None = None,
    mass: float | None = None,
    masses: str | os.PathLike | None = None,
    density: float = 500.0,
    seed: int = 0,
    workers: int | None = None,
    format: str = "h5",
    shard=None,
    shards: int | None = None,
    ray: str | None = None,
    units: str = "m",
    collision: str = "auto",
    directions: int = 1024,
    rolls: int = 8,
    redo: bool = False,
    progress: Callable[[int, int], Any] | None = None,
) -> dict:
    """Makes a physics-labelled grasp dataset in `out`: one ``<stem>.h5`` (or ``.parquet``)
    per object and ``dataset.json`` (``dataset.K-of-N.json`` for a shard), whose content is
    returned.

    inputs: meshes (PLY, OBJ, STL; closed), folders of them, or manifest CSVs (a ``path``
        column, relative to the manifest), as ``graspmap batch`` lists its objects.
    grasps: poses per object; sample: ``mix`` [default], ``ok`` or ``all`` (``SAMPLES``);
        trial: ``floating`` (SPEC §13) or ``pick`` (on a table).
    gripper, mu, force: the gripper (a preset, a TOML file or a dict), friction, and each
        finger's closing force in newtons [the gripper's].
    mass, masses, density: one mass (kg) for every object, else a table (columns object =
        the mesh's stem, mass_kg), else density (kg/m³) × the mesh's volume [500].
    seed: every random draw; an object's grasps depend on it and the object alone, so 1 or
        many workers, shards and Ray give the same bytes.
    workers: processes [all cores]: objects in parallel, or one object's trials when there
        are fewer objects than workers. shard: ``"K/N"``, ``(K, N)`` or ``"auto"`` (Slurm,
        or a Kubernetes Indexed Job of `shards` completions). ray: a Ray cluster's address
        (``"auto"``, ``"ray://…"``) or ``"local"`` for a local one of `workers` CPUs: one
        Ray task per object (``pip install "graspmap[sim,ray]"``).
    directions, rolls: the map's grid (shells: ``radius="auto"``, approach depths from
        first contact inwards). redo: make finished objects again. progress: called with
        (grasps done, grasps in all) as objects finish.
    """
    from . import _positive, _workers
    from .picks import _whole_number, read_masses

    t0 = time.perf_counter()
    _core.quiet_window_system()
    n = _whole_number("grasps", grasps)
    _choice("sample", sample, SAMPLES)
    _choice("trial", trial, TRIALS)
    _choice("format", format, FORMATS)
    _choice("units", units, ("m", "mm"))
    _choice("collision", collision, _mesh.COLLISIONS)
    directions, rolls = _whole_number("directions", directions), _whole_number("rolls", rolls)
    mu = _positive("mu", mu)
    force = None if force is None else _positive("force", force, "newtons")
    mass = None if mass is None else _positive("mass", mass, "kilograms")
    density = _positive("density", density, "kg/m³")
    n_workers = _workers(workers)
    index, count = _shard_of(shard, shards)
    resolved = _gripper_dict(gripper, force)  # a bad gripper fails here, before any work
    if isinstance(gripper, os.PathLike):
        gripper = os.fspath(gripper)
    table = read_masses(masses) if masses is not None else None
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    paths = _core.gather_meshes([os.fspath(p) for p in inputs])
    if not paths:
        raise ValueError("no meshes: the inputs name no PLY, OBJ or STL file")
    jobs = []
    for i, p in enumerate(paths):
        path = os.fspath(p)
        stem = pathlib.Path(path).stem
        if i % count != index:
            continue
        _mesh.shape(path, collision, int(seed), units, parts=False)  # not a mesh, or open: stop
        if mass is not None:
            kg, source = float(mass), "mass"
        elif table is not None and stem in table:
            kg, source = table[stem], os.fspath(masses)
        else:
            kg, source = None, f"density {density:g} kg/m³"
        jobs.append(
            _Job(
                path=path, stem=stem, grasps=n, sample=sample, trial=trial, gripper=gripper,
                mu=mu, force=force, mass=kg,
                mass_source=source, density=density, seed=int(seed), units=units,
                collision=collision, directions=directions, rolls=rolls, format=format,
            )
        )
    folder = pathlib.Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    suffix = ".h5" if format == "h5" else ".parquet"
    report: dict = {}
    todo = []
    for job in jobs:
        target = folder / f"{job.stem}{suffix}"
        for stale in folder.glob(f".{target.name}.*"):  # a killed run's half-written file
            stale.unlink()
        if not redo and _finished(target, job):
            report[job.stem] = {"mesh": job.path, "file": target.name, "status": "skipped"}
        else:
            todo.append(job)
    total = n * len(todo)
    done = [0]
    t_run = time.perf_counter()

    def finish(result: dict) -> None:
        stem = result["stem"]
        job = next(j for j in todo if j.stem == stem)
        target = folder / f"{stem}{suffix}"
        if "error" in result:
            report[stem] = {"mesh": job.path, "file": target.name, "status": "failed", "error": result["error"]}
        else:
            _write_atomic(target, result["bytes"])
            if format == "parquet":
                meta = {"settings": _settings(job), "summary": result["summary"]}
                _write_atomic(target.with_suffix(".parquet.json"), (json.dumps(meta, indent=2) + "\n").encode())
            report[stem] = {"mesh": job.path, "file": target.name, "status": "done", **result["summary"]}
        done[0] += n
        if progress:
            progress(done[0], total)

    if ray is not None:
        _run_ray(todo, ray, n_workers, finish)
    elif len(todo) < n_workers:
        inner = max(1, n_workers // max(1, len(todo)))
        for job in todo:
            finish(_guarded(_replace(job, workers=inner)))
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=n_workers, mp_context=ctx) as pool:
            futures = [pool.submit(_guarded, job) for job in todo]
            for f in as_completed(futures):
                finish(f.result())
    t_labels = time.perf_counter() - t_run
    labelled = sum(r.get("grasps", 0) for r in report.values() if r["status"] == "done")
    held = sum(r.get("held", 0) for r in report.values() if r["status"] == "done")
    info = {
        "graspmap": _core.__version__,
        "settings": {
            "grasps": n, "sample": sample, "trial": trial, "gripper": gripper if isinstance(gripper, str) else resolved,
            "mu": mu, "force_n": resolved["force"], "mass": mass, "masses": None if masses is None else os.fspath(masses),
            "density": density, "seed": int(seed), "units": units, "collision": collision,
            "directions": directions, "rolls": rolls, "radius": "auto", "points": POINTS, "format": format,
            "mix": MIX if sample == "mix" else None,
        },
        "shard": {"index": index + 1, "count": count},
        "workers": n_workers,
        "ray": ray,
        "offset": mount_offset(gripper).tolist(),
        "gripper_type": _gripper_type(gripper),
        "objects": {j.stem: report[j.stem] for j in jobs},
        "counts": {
            "objects": len(jobs),
            "done": sum(1 for r in report.values() if r["status"] == "done"),
            "skipped": sum(1 for r in report.values() if r["status"] == "skipped"),
            "failed": sum(1 for r in report.values() if r["status"] == "failed"),
            "grasps": labelled,
            "held": held,
        },
        "seconds": round(time.perf_counter() - t0, 3),
        "grasps_per_s": round(labelled / t_labels, 2) if labelled and t_labels > 0 else None,
    }
    name = "dataset.json" if count == 1 else f"dataset.{index + 1}-of-{count}.json"
    _write_atomic(folder / name, (json.dumps(info, indent=2) + "\n").encode())
    return info


def _replace(job: _Job, **changes) -> _Job:
    from dataclasses import replace

    return replace(job, **changes)


def _guarded(job: _Job) -> dict:
    """`_label`, with an object's failure as its result (the others go on)."""
    try:
        return _label(job)
    except (ValueError, RuntimeError, OSError) as e:
        return {"stem": job.stem, "error": str(e)}


def _run_ray(todo: list, address: str, workers: int, finish) -> None:
    try:
        import ray
    except ImportError:
        raise ImportError(
            "ray is not installed: pip install \"graspmap[sim,ray]\" (or pip install ray)"
        ) from None
    started = not ray.is_initialized()
    if started:
        if address == "local":
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(address=address, log_to_driver=False)
    try:
        task = ray.remote(num_cpus=1)(_guarded)
        pending = [task.remote(job) for job in todo]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            finish(ray.get(ready[0]))
    finally:
        if started:
            ray.shutdown()
