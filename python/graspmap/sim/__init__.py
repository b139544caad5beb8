"""Grasps executed in a physics engine (SPEC §13): every pose of a map closed on the object's
mesh in MuJoCo, lifted and shaken, with the outcome of each and how well each measure
ranked them.

>>> import graspmap, graspmap.sim
>>> m = graspmap.map("apple.ply", directions=1024, rolls=8)
>>> trials = graspmap.sim.simulate("apple.ply", m)              # its `ok` poses
>>> trials.info["measures"]["q_fs"]["top"][10]                 # held rate of its top 10
>>> trials.write("sim")                                         # trials.csv, sim.json

Needs ``pip install "graspmap[sim]"`` (the ``mujoco`` and ``coacd`` packages).
"""

from __future__ import annotations

import csv
import io
import json
import os
import pathlib
import tempfile
import time
from collections.abc import Mapping
from typing import Any, Callable

import numpy as np

from .. import _core
from . import mesh as _mesh
from . import model as _model

__all__ = ["OUTCOME_COLUMNS", "POSE_COLUMNS", "Clutter", "Picks", "Trials", "clutter", "dataset", "pick", "simulate"]

POSE_COLUMNS = ("px", "py", "pz", "qx", "qy", "qz", "qw")
#: The outcome columns of `trials.csv`, after `pose` and the pose columns.
OUTCOME_COLUMNS = ("held", "stable", "blocked", "slip", "rotation", "Q_B", "Q_S")
#: The map columns ranked against `held` in `sim.json` (those the map has), as
#: `graspmap validate` ranks them; a lower `mu_min` is the better grasp.
LOWER_IS_BETTER = frozenset(n for n, lower in _core.RANKED_MEASURES if lower)
RANKED = tuple(n for n, _ in _core.RANKED_MEASURES)
#: The map columns carried into `trials.csv` after the outcome (those the map has).
CARRIED = ("status", "sd") + RANKED



class Trials(Mapping):
    """The trials of a run: a mapping from each `trials.csv` column to a numpy array, so
    that ``pandas.DataFrame(dict(t))`` is the table; ``.info`` holds `sim.json`'s content
    and ``.write(dir)`` writes both (and ``empirical/`` for a run of every map pose)."""

    def __init__(self, columns: dict, info: dict, empirical: tuple | None = None):
        self._columns = columns
        self.info = info
        self._empirical = empirical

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
        """The number of trials."""
        return len(self._columns["pose"])

    def __repr__(self) -> str:
        c = self.info["counts"]
        return (
            f"graspmap.sim.Trials({c['trials']} trials, held {c['held']}, "
            f"blocked {c['blocked']})"
        )

    def to_csv(self) -> str:
        """`trials.csv`'s text."""
        out = io.StringIO()
        w = csv.writer(out, lineterminator="\n")
        names = list(self._columns)
        w.writerow(names)
        cols = [_texts(n, self._columns[n]) for n in names]
        for row in zip(*cols):
            w.writerow(row)
        return out.getvalue()

    def write(self, dir: str | os.PathLike) -> None:
        """Writes `dir/trials.csv` and `dir/sim.json` (and `dir/empirical/`, a map folder
        whose `map.csv` adds `held` and `stable`, when every pose of a map was executed);
        each file appears whole or not at all."""
        d = pathlib.Path(dir)
        d.mkdir(parents=True, exist_ok=True)
        _write_atomic(d / "trials.csv", self.to_csv())
        _write_atomic(d / "sim.json", json.dumps(self.info, indent=2) + "\n")
        if self._empirical is not None:
            source, held, stable = self._empirical
            e = d / "empirical"
            source.write(e)
            lines = (e / "map.csv").read_text().splitlines()
            body = [f"{line},{h},{s}" for line, h, s in zip(lines[1:], held, stable)]
            _write_atomic(e / "map.csv", "\n".join([lines[0] + ",held,stable", *body]) + "\n")


def _texts(name: str, values: np.ndarray) -> list:
    if name in ("slip", "rotation"):
        return [f"{v:.6g}" for v in values]
    return [str(v) for v in values]


def _write_atomic(path: pathlib.Path, data: str | bytes) -> None:
    """Writes `data` (text or bytes) to `path` whole or not at all: a temporary file beside
    it, given an ordinary file's mode (not mkstemp's 0600), renamed into place."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


class _Source:
    """The poses to execute and what came with them (a map's columns and settings)."""

    def __init__(self, name: str, poses: dict, index: np.ndarray, map_=None, carried=None):
        self.name, self.poses, self.index, self.map, self.carried = name, poses, index, map_, carried or {}


def _poses_of(poses) -> _Source:
    """A `Map`, a map folder, a poses CSV or a (P, 7) array, as columns."""
    if isinstance(poses, _core.Map):
        return _from_map(poses, "(Map)")
    if isinstance(poses, (str, os.PathLike)):
        p = pathlib.Path(poses)
        if p.is_dir():
            if not (p / "map.csv").is_file() and not (p / "map.parquet").is_file():
                raise ValueError(f"{p}: not a map folder (no map.csv) nor a poses CSV")
            return _from_map(_core.load_map(p), os.fspath(p))
        if p.is_file() and p.name == "map.csv" and (p.parent / "map.json").is_file():
            return _from_map(_core.load_map(p.parent), os.fspath(p.parent))
        return _from_csv(p)
    try:
        a = np.asarray(poses, dtype=np.float64)
    except (TypeError, ValueError):
        a = None
    if a is None or a.ndim != 2 or a.shape[1] != 7:
        raise ValueError(
            "poses must be a graspmap.Map, a map folder, a poses CSV "
            "(px,py,pz,qx,qy,qz,qw) or a (P, 7) array"
            + ("" if a is None else f", got an array of shape {a.shape}")
        )
    cols = {c: a[:, i] for i, c in enumerate(POSE_COLUMNS)}
    return _Source("(array)", cols, np.arange(len(a), dtype=np.int64))


def _from_map(m, name: str) -> _Source:
    cols = {c: np.asarray(m[c]) for c in POSE_COLUMNS}
    index = np.asarray(m["pose"], dtype=np.int64) if "pose" in m else np.arange(m.rows)
    carried = {c: np.asarray(m[c]) for c in CARRIED if c in m}
    return _Source(name, cols, index, m, carried)


def _from_csv(p: pathlib.Path) -> _Source:
    try:
        text = p.read_text()
    except OSError as e:
        raise ValueError(f"{p}: {e.strerror or e}") from None
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        raise ValueError(f"{p}: empty; a poses CSV has the header px,py,pz,qx,qy,qz,qw")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in POSE_COLUMNS if c not in header]
    if missing:
        raise ValueError(
            f"{p}: header: not a map or a poses CSV: missing column(s) {', '.join(missing)} "
            "(needs px,py,pz,qx,qy,qz,qw)"
        )
    at = [header.index(c) for c in POSE_COLUMNS]
    values = np.empty((len(rows) - 1, 7))
    for i, row in enumerate(rows[1:]):
        try:
            values[i] = [float(row[k]) for k in at]
        except (ValueError, IndexError):
            raise ValueError(f"{p}: line {i + 2}: a pose needs 7 numbers") from None
    if not np.isfinite(values).all():
        raise ValueError(f"{p}: a pose coordinate is not finite")
    index = np.arange(len(values), dtype=np.int64)
    if "pose" in header:
        try:
            index = np.array([int(r[header.index("pose")]) for r in rows[1:]], dtype=np.int64)
        except ValueError:
            raise ValueError(f"{p}: the pose column must hold whole numbers") from None
    cols = {c: values[:, i] for i, c in enumerate(POSE_COLUMNS)}
    return _Source(os.fspath(p), cols, index)


def _count(text: str) -> int | None:
    """`text` as a whole number ≥ 1, else None."""
    return int(text) if text.isdigit() and int(text) >= 1 else None


def _select(src: _Source, which: str, seed: int) -> np.ndarray:
    """The rows of `src` to execute, in pose order."""
    n = len(src.index)
    status = src.carried.get("status")
    ok = np.arange(n) if status is None else np.flatnonzero(status == "ok")
    parts = which.split(":")
    k = _count(parts[1]) if len(parts) in (2, 3) else None
    if which == "ok":
        return ok
    if which == "all":
        return np.arange(n)
    if parts[0] == "sample" and len(parts) == 2 and k:
        rng = np.random.default_rng(seed)
        return np.sort(rng.choice(ok, size=min(k, len(ok)), replace=False))
    if parts[0] == "top" and len(parts) == 3 and k:
        measure = parts[2]
        if measure not in src.carried or measure == "status":
            have = [c for c in RANKED if c in src.carried]
            raise ValueError(
                f"poses top:{k}:{measure}: the poses have no measure '{measure}'"
                + (f" (measures: {', '.join(have)})" if have else " (not a map)")
            )
        v = src.carried[measure][ok].astype(np.float64)
        if measure in LOWER_IS_BETTER:
            v = -v
        order = np.lexsort((src.index[ok], -v))
        return np.sort(ok[order[:k]])
    raise ValueError(
        f"invalid poses selection '{which}' (ok, all, sample:N or top:K:MEASURE, N and K ≥ 1)"
    )


def _gripper_of(gripper, src: _Source) -> dict:
    """The gripper as boxes (``graspmap.gripper``): the map's when none is given."""
    import json

    from .. import gripper as resolve

    if gripper is None and src.map is not None:
        g = src.map.info.get("gripper")
        if not isinstance(g, dict):
            raise ValueError(
                f"{src.name}: the map's gripper is unknown (map.json has no gripper); "
                "pass gripper= (--gripper)"
            )
        try:
            return json.loads(_core.gripper_json(json.dumps(g)))
        except ValueError as e:
            raise ValueError(f"{src.name}: the map's gripper: {e}") from None
    return resolve(gripper if gripper is not None else "jaw-100")


def _positive(name: str, v, unit: str = "") -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        f = float("nan")
    if not (np.isfinite(f) and f > 0):
        of = f" of {unit}" if unit else ""
        raise ValueError(f"{name} must be a finite number{of} > 0, got {v}")
    return f


def _workers(workers) -> int:
    if workers is None:
        return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1)
    w = int(workers)
    if w < 1:
        raise ValueError(f"workers must be ≥ 1, got {workers}")
    return w


_RUNNER = None


def _init_worker(xml: str, settings) -> None:
    global _RUNNER
    _RUNNER = _model.Runner(xml, settings)


def _run_chunk(poses: np.ndarray) -> list:
    return [_RUNNER.run(p[:3], p[3:]) for p in poses]


def simulate(
    mesh,
    poses,
    gripper=None,
    mu: float | None = None,
    force: float | None = None,
    mass: float | None = None,
    density: float = 500.0,
    collision: str = "auto",
    shake: bool = True,
    workers: int | None = None,
    seed: int = 0,
    which: str = "ok",
    units: str = "m",
    progress: Callable[[int, int], Any] | None = None,
    table: float | None = None,
) -> Trials:
    """Executes poses on the object's mesh in MuJoCo (SPEC §13) and returns their `Trials`.

    mesh: a PLY, OBJ or STL file (``units`` "m" or "mm") or a ``(vertices, faces)`` pair, in
        the frame of the cloud the poses were computed on (the world frame, +z up).
    poses: a ``graspmap.Map``, a map folder, a poses CSV or a (P, 7) array
        ``px,py,pz,qx,qy,qz,qw``.
    which: of a map's poses: ``"ok"`` (default), ``"all"``, ``"sample:N"`` (N random ``ok``
        poses, by ``seed``) or ``"top:K:MEASURE"`` (the best K ``ok`` poses by MEASURE).
    gripper, mu: a preset, a TOML file or a dict of the TOML's keys, and the friction
        coefficient; default the map's (``map.json``), else ``jaw-100`` and 0.5.
    force: each finger's closing force, newtons; default the gripper's ``force`` (20).
    mass, density: the object's mass in kg, else ``density`` (kg/m³) × the mesh volume.
    collision: ``"auto"`` (the hull when the mesh fills ≥ 95 % of it, else a CoACD
        decomposition), ``"hull"`` or ``"decompose"``.
    shake: whether the lift is followed by the shake. workers: processes [all cores];
        the trials are the same for any number. progress: called with (done, total).
    table: the height of a table's top in the mesh frame, for pick trials (SPEC §13): the
        object stands on it as its mesh frame places it, settles for 0.5 s under gravity,
        and every trial starts from there with gravity on; a gripper touching the table is
        blocked too. None (default): the object floats.
    """
    src = _poses_of(poses)
    if not isinstance(which, str):
        raise ValueError(f"which must be a string (ok, all, sample:N, top:K:MEASURE), got {which!r}")  # noqa: TRY004 (SPEC §12: bad input raises ValueError)
    rows = _select(src, which, int(seed))
    g = _gripper_of(gripper, src)
    if mu is None:
        mu = src.map.info.get("mu", 0.5) if src.map is not None else 0.5
    mu = _positive("mu", mu)
    f = _positive("force", g["force"] if force is None else force, "newtons")
    g["force"] = f
    n_workers = _workers(workers)
    t0 = time.perf_counter()
    shape = _mesh.shape(mesh, collision, int(seed), units)
    m_kg = _mesh.mass_of(shape, None if mass is None else _positive("mass", mass, "kilograms"), density)
    if table is not None:
        table = float(table)
        if not np.isfinite(table):
            raise ValueError(f"table must be a finite height, got {table}")
    settings = _model.Settings(gripper=g, mu=mu, force=f, mass=m_kg, shake=bool(shake), table=table)
    settled = None
    if table is None:
        xml = _model.build_xml(shape, settings)
    else:
        settled = _settle_on(shape, m_kg, settings, table)
        xml = _model.build_xml([(shape, m_kg)], settings, placed=settled)
    _init_worker(xml, settings)  # compile errors surface here; one worker runs in this process
    t_model = time.perf_counter() - t0
    pose_array = np.stack([src.poses[c][rows].astype(np.float64) for c in POSE_COLUMNS], axis=1)
    results = _execute(xml, settings, pose_array, n_workers, progress)
    t_trials = time.perf_counter() - t0 - t_model

    cols = {"pose": src.index[rows]}
    for c in POSE_COLUMNS:
        cols[c] = src.poses[c][rows]
    for k in ("held", "stable", "blocked"):
        cols[k] = np.array([r[k] for r in results], dtype=np.int64)
    for k in ("slip", "rotation"):
        cols[k] = np.array([r[k] for r in results], dtype=np.float64)
    cols["Q_B"] = cols["held"].copy()
    cols["Q_S"] = cols["stable"].copy()
    for c, v in src.carried.items():
        cols[c] = v[rows]

    info = _info(src, which, shape, settings, density, seed, cols, t_model, t_trials, n_workers)
    if settled is not None:
        p, q = settled[0]
        info["settled"] = {"position": p.tolist(), "quaternion_wxyz": q.tolist()}
    empirical = None
    if which == "all" and src.map is not None:
        empirical = (src.map, cols["held"], cols["stable"])
    return Trials(cols, info, empirical)


#: How far a mesh may reach below the table it stands on (contact softness), metres.
TABLE_TOLERANCE_M = 0.001


def _settle_on(shape, mass: float, settings, table: float) -> list:
    """The object as it rests on the table after settling: [(position, quaternion w,x,y,z)]."""
    low = float(shape.collision_vertices()[:, 2].min())
    if low < table - TABLE_TOLERANCE_M:
        raise ValueError(
            f"{shape.name}: the object reaches {1000 * (table - low):.1f} mm below the table "
            f"(top at z = {table:g}); place it on the table, not through it"
        )
    start = [(np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]))]
    return _model.settle(_model.build_xml([(shape, mass)], settings, hand=False, placed=start), 1)


def _execute(xml, settings, poses: np.ndarray, workers: int, progress) -> list:
    total = len(poses)
    if total == 0:
        return []
    chunk = 8
    chunks = [poses[i : i + chunk] for i in range(0, total, chunk)]
    out = []
    if workers == 1 or len(chunks) == 1:
        for c in chunks:
            out.extend(_run_chunk(c))
            if progress:
                progress(len(out), total)
        return out
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(
        max_workers=min(workers, len(chunks)),
        mp_context=ctx,
        initializer=_init_worker,
        initargs=(xml, settings),
    ) as pool:
        for r in pool.map(_run_chunk, chunks):
            out.extend(r)
            if progress:
                progress(len(out), total)
    return out


def _info(src, which, shape, settings, density, seed, cols, t_model, t_trials, workers) -> dict:
    import mujoco

    blocked = cols["blocked"] == 1
    ok = cols["status"] == "ok" if "status" in cols else np.ones(len(blocked), dtype=bool)
    columns = [(n, cols[n].astype(np.float32).tolist()) for n in RANKED if n in cols]
    o = _core.outcomes(ok.tolist(), blocked.tolist(), (cols["held"] == 1).tolist(),
                       (cols["stable"] == 1).tolist(), columns)
    trials = len(cols["pose"])
    return {
        "graspmap": _core.__version__,
        "mujoco": mujoco.__version__,
        "poses": src.name,
        "selection": which,
        "object": shape.info(),
        "settings": {
            "gripper": settings.gripper,
            "mu": settings.mu,
            "force_n": settings.force,
            "mass_kg": settings.mass,
            "density_kg_m3": density,
            "collision": shape.collision,
            "shake": settings.shake,
            "seed": int(seed),
            "table": settings.table,
        },
        "protocol": {
            "timestep_s": _model.DT,
            "close_s": _model.CLOSE_S,
            "lift_m": _model.LIFT_M,
            "lift_s": _model.LIFT_S,
            "shake_s": _model.SHAKE_S if settings.shake else 0.0,
            "shake_hz": _model.SHAKE_HZ,
            "shake_m": _model.SHAKE_M,
            "shake_deg": _model.SHAKE_DEG,
            "shake_ramp_s": _model.SHAKE_RAMP_S,
            "settle_s": _model.SETTLE_S if settings.table is not None else 0.0,
            "held_slip_m": _model.HELD_SLIP_M,
            "stable_slip_m": _model.STABLE_SLIP_M,
            "stable_deg": _model.STABLE_DEG,
        },
        "counts": {
            "trials": trials,
            "blocked": int(blocked.sum()),
            "executed": int((~blocked).sum()),
            "executed_ok": o["executed_ok"],
            "held": int((cols["held"] == 1).sum()),
            "stable": int((cols["stable"] == 1).sum()),
        },
        "random_ok": o["random_ok"],
        "random_ok_stable": o["random_ok_stable"],
        "measures": o["held"],
        "timings_s": {"model": round(t_model, 3), "trials": round(t_trials, 3)},
        "trials_per_s": round(trials / t_trials, 2) if t_trials > 0 and trials else None,
        "workers": workers,
    }


from .clutters import Clutter, clutter
from .datasets import dataset
from .picks import Picks, pick
