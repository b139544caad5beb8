"""Clutter removal (SPEC §18; VGN, Breyer et al. 2020; GIGA, Jiang et al. 2021): a robot
clears a table of unknown objects, one grasp at a time, each planned by ``graspmap plan``
from one depth view.

A round: objects of a VGN-layout folder dropped in a pile or packed upright on a 0.30 m
square of the table, settled; then, until the table is clear, two attempts in a row fail,
``plan`` finds no grasp or ten attempts are made: one view (640 × 480, fx = fy = 540, near
0.1 m, far 2.0 m, on the sphere of radius 0.6 m about the workspace's centre 0.10 m above
the table, 60° from vertical; noise as asked), ``plan VIEW --camera file``, and its first
grasp executed as VGN executes one: the open hand 5 cm back along the approach (blocked if
it touches anything there), towards the pose at 0.1 m/s until the first contact, closed,
and 0.10 m back (straight up for a side grasp). An object risen 5 cm and touching both
fingers is removed; the rest settle from where the attempt left them.

Where SPEC §18 is silent this follows VGN's code: each object is scaled by a factor drawn
uniformly from 0.8–1.0 (pile) or 0.7–0.9 (packed); a pile is dropped from 0.2 m above the
table at x, y uniform in 0.10–0.20 m with a uniform random rotation, one object at a time,
into a box whose inner walls stand at 0.02 and 0.28 m; a packed scene takes up to 12 tries,
each a random object upright at a random yaw, its x, y uniform in 0.08–0.22 m and its
lowest point 2 mm above the table, kept when it touches no other object; objects rest when
their speed is under 0.01 m/s (checked every 0.25 s, for at most 1 s after a drop and 2 s
otherwise); an object whose centre leaves [0, 0.30]³ is taken away.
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
import tempfile
import time
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from . import mesh as _mesh
from . import model as _model

#: The workspace: x, y, z in [0, SIZE] (metres), the table top at z = 0.
SIZE = 0.30
#: The camera: image size, focal length in pixels, clipping planes, its sphere's radius,
#: centre and angle from vertical.
IMAGE = (640, 480)
FOCAL_PX = 540.0
RANGE_M = (0.1, 2.0)
CAMERA_RADIUS_M = 0.6
CAMERA_TARGET = np.array([SIZE / 2, SIZE / 2, 0.10])
CAMERA_THETA_DEG = 60.0
#: The motion: how far back the hand appears, its speed, the retreat, the closing time, and
#: the approach's angle from straight down past which a grasp is a side grasp.
PREGRASP_M = 0.05
SPEED_M_S = 0.10
RETREAT_M = 0.10
CLOSE_S = 0.5
SIDE_GRASP_DEG = 60.0
#: Success: an object risen this far and touching both fingers after the retreat.
LIFTED_M = 0.05
#: A round's limits: attempts, failures in a row.
MAX_ATTEMPTS = 10
MAX_FAILURES = 2
#: Friction of objects on the table (object–finger friction is the URDF's).
TABLE_MU = 0.5
#: Resting: speed under this (m/s), checked every `REST_CHECK_S`.
REST_SPEED = 0.01
REST_CHECK_S = 0.25
#: VGN's scene generation: the pile's drop height and box, packed tries, scale ranges.
DROP_M = 0.2
BOX_INNER = (0.02, 0.28)
BOX_WALL = (0.01, 0.15)  # thickness, height
PACKED_TRIES = 12
SCALES = {"pile": (0.8, 1.0), "packed": (0.7, 0.9)}
#: Outcomes of an attempt.
OUTCOMES = ("success", "dropped", "empty", "blocked")
#: The columns of ``attempts.csv``.
ATTEMPT_COLUMNS = (
    "round", "attempt", "view", "objects_left", "px", "py", "pz", "qx", "qy", "qz", "qw",
    "object", "score", "p_hold", "width", "predicted", "outcome", "blocked_by", "lifted",
    "plan_ms", "plan_process_ms",
)  # fmt: skip
#: The leading columns of ``candidates.csv`` (``candidates=K``); every column of the
#: attempt's ``plan.csv`` but its ``rank`` follows them, in ``plan.csv``'s order.
CANDIDATE_COLUMNS = (
    "round", "attempt", "view", "objects_left", "rank", "target", "target_distance_m",
    "outcome", "blocked_by", "lifted",
)  # fmt: skip
#: A parked object or hand is this far from the workspace, its collisions off.
PARK = np.array([20.0, 0.0, 5.0])


@dataclass
class VgnObject:
    """An object of a VGN-layout folder: ``NAME.urdf``, its collision's convex pieces and its
    visual mesh, in metres."""

    name: str
    urdf: str
    mass: float
    friction: float
    scale: float
    visual: str
    visual_vertices: np.ndarray
    visual_faces: np.ndarray
    pieces: list


def _obj(path: pathlib.Path) -> tuple[np.ndarray, list]:
    """An OBJ's vertices and its faces grouped by ``o`` (one group for a file without any);
    polygons are fanned, negative indices count from the end."""
    verts, groups = [], [[]]
    with open(path) as f:
        for number, line in enumerate(f, 1):
            t = line.split()
            if not t:
                continue
            if t[0] == "v":
                try:
                    verts.append([float(x) for x in t[1:4]])
                except ValueError:
                    raise ValueError(f"{path}: line {number}: a vertex of three numbers") from None
            elif t[0] == "o" and groups[-1]:
                groups.append([])
            elif t[0] == "f":
                try:
                    idx = [int(x.split("/")[0]) for x in t[1:]]
                except ValueError:
                    raise ValueError(f"{path}: line {number}: a face of vertex numbers") from None
                idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
                groups[-1] += [(idx[0], idx[k], idx[k + 1]) for k in range(1, len(idx) - 1)]
    v = np.array(verts, dtype=np.float64).reshape(-1, 3)
    groups = [np.array(g, dtype=np.int64) for g in groups if g]
    if not len(v) or not groups:
        raise ValueError(f"{path}: no faces")
    for g in groups:
        if g.min() < 0 or g.max() >= len(v):
            raise ValueError(f"{path}: a face names a vertex it does not have")
    return v, groups


def _piece(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A collision group as its own vertices and faces."""
    used, inverse = np.unique(f, return_inverse=True)
    return v[used], inverse.reshape(f.shape)


def read_object(urdf: str | os.PathLike) -> VgnObject:
    """One object of a VGN-layout folder, its mass, friction and meshes checked; a
    ``ValueError`` names the file and what is wrong."""
    urdf = pathlib.Path(urdf)
    try:
        root = ET.parse(urdf).getroot()
    except (ET.ParseError, OSError) as e:
        raise ValueError(f"{urdf}: not a readable URDF ({e})") from None
    mass = root.find(".//inertial/mass")
    if mass is None or mass.get("value") is None:
        raise ValueError(f"{urdf}: no <mass value=...> in its <inertial>")
    try:
        kg = float(mass.get("value"))
    except ValueError:
        raise ValueError(f"{urdf}: <mass value={mass.get('value')!r}> is not a number") from None
    if not (math.isfinite(kg) and kg > 0):
        raise ValueError(f"{urdf}: <mass> must be > 0 kg, got {kg}")
    fr = root.find(".//contact/lateral_friction")
    friction = float(fr.get("value", "1.0")) if fr is not None else 1.0
    meshes = {}
    for kind in ("visual", "collision"):
        m = root.find(f".//{kind}/geometry/mesh")
        if m is None or not m.get("filename"):
            raise ValueError(f"{urdf}: no <{kind}><geometry><mesh filename=...>")
        scale = [float(x) for x in (m.get("scale") or "1 1 1").split()]
        meshes[kind] = (urdf.parent / m.get("filename"), scale)
    (vpath, vscale), (cpath, cscale) = meshes["visual"], meshes["collision"]
    vv, vgroups = _obj(vpath)
    cv, cgroups = _obj(cpath)
    vv = vv * np.array(vscale)
    cv = cv * np.array(cscale)
    pieces = [_piece(cv, g) for g in cgroups]
    return VgnObject(
        name=urdf.stem, urdf=os.fspath(urdf), mass=kg, friction=friction, scale=1.0,
        visual=os.fspath(vpath), visual_vertices=vv, visual_faces=np.vstack(vgroups), pieces=pieces,
    )  # fmt: skip


def read_folder(folder: str | os.PathLike) -> tuple[list, list]:
    """Every object of a VGN-layout folder (its ``*.urdf``), and the ones that could not be
    read as ``(file, error)``; a folder without URDFs is a ``ValueError``."""
    folder = pathlib.Path(folder)
    if not folder.is_dir():
        raise ValueError(f"{folder}: not a folder (give a folder of VGN's layout: NAME.urdf, NAME_collision.obj, NAME_visual.obj)")
    urdfs = sorted(folder.glob("*.urdf"))
    if not urdfs:
        raise ValueError(f"{folder}: no .urdf files (VGN's layout: NAME.urdf, NAME_collision.obj, NAME_visual.obj)")
    good, bad = [], []
    for u in urdfs:
        try:
            good.append(read_object(u))
        except ValueError as e:
            bad.append((os.fspath(u), str(e)))
    if not good:
        raise ValueError(f"{folder}: no object could be read; the first: {bad[0][1]}")
    return good, bad


def _scaled(o: VgnObject, s: float) -> VgnObject:
    return VgnObject(
        o.name, o.urdf, o.mass, o.friction, s, o.visual, o.visual_vertices * s, o.visual_faces,
        [(pv * s, pf) for pv, pf in o.pieces],
    )  # fmt: skip


def _shape(o: VgnObject) -> _mesh.Shape:
    """The simulator's shape of a (scaled) object: its visual mesh carries the mass (convex
    inertia), its collision pieces touch."""
    return _mesh.Shape(
        o.name, o.visual_vertices, o.visual_faces, closed=False, volume=0.0, hull_volume=0.0,
        collision="decompose", parts=list(o.pieces),
    )  # fmt: skip


def _rotation(q_wxyz) -> np.ndarray:
    w, x, y, z = q_wxyz
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


def _random_quat(rng: np.random.Generator) -> np.ndarray:
    """A rotation drawn uniformly (Shoemake), w, x, y, z."""
    u1, u2, u3 = rng.random(3)
    a, b = math.sqrt(1 - u1), math.sqrt(u1)
    return np.array([b * math.cos(2 * math.pi * u3), a * math.sin(2 * math.pi * u2),
                     a * math.cos(2 * math.pi * u2), b * math.sin(2 * math.pi * u3)])  # fmt: skip


def _yaw_quat(angle: float) -> np.ndarray:
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


def camera_position(phi_deg: float) -> np.ndarray:
    """The camera on its sphere at azimuth `phi_deg` (−90°: on the −y side, GIGA's)."""
    th, ph = math.radians(CAMERA_THETA_DEG), math.radians(phi_deg)
    return CAMERA_TARGET + CAMERA_RADIUS_M * np.array(
        [math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)]
    )


class World:
    """A round's MuJoCo world: the table, the pile's box, its objects (parked away until
    placed) and the hand (parked away between attempts)."""

    def __init__(self, objects: list, gripper: dict, force: float, walls: bool):
        import mujoco

        self.mj = mujoco
        self.objects = objects
        s = _model.Settings(gripper=gripper, mu=1.0, force=force, mass=1.0, shake=False, table=0.0)
        assets, bodies = [], []
        for i, o in enumerate(objects):
            fr = f"{o.friction:.9g} {_model.TORSION_M} 0.0001"
            a, b = _model._object_body(i, _shape(o), o.mass, fr, PARK + [2.0 * i, 0, 0], [1, 0, 0, 0])
            assets += a
            bodies.append(b)
        half = (_model.TABLE_SIZE_M / 2, _model.TABLE_SIZE_M / 2, _model.TABLE_THICKNESS_M / 2)
        table = (
            f'<geom name="table" type="box" pos="{SIZE / 2} {SIZE / 2} {-_model.TABLE_THICKNESS_M / 2:.9g}" '
            f'size="{_model._f(half)}" {_model._TABLE_CLASS} priority="1" condim="4" '
            f'friction="{TABLE_MU} {_model.TORSION_M} 0.0001"/>'
        )
        wall_xml = ""
        if walls:
            lo, hi = BOX_INNER
            t, h = BOX_WALL
            mid, length = (lo + hi) / 2, hi - lo + 2 * t
            for k, (x, y, sx, sy) in enumerate([
                (lo - t / 2, mid, t / 2, length / 2), (hi + t / 2, mid, t / 2, length / 2),
                (mid, lo - t / 2, length / 2, t / 2), (mid, hi + t / 2, length / 2, t / 2),
            ]):  # fmt: skip
                wall_xml += (
                    f'<geom name="wall{k}" type="box" pos="{x:.9g} {y:.9g} {h / 2:.9g}" '
                    f'size="{sx:.9g} {sy:.9g} {h / 2:.9g}" {_model._TABLE_CLASS} priority="1" '
                    f'friction="{TABLE_MU} {_model.TORSION_M} 0.0001"/>'
                )
        # The fingers' own friction is low: a contact takes the object's (MuJoCo's maximum).
        hand, equality, actuators = _model._hand_xml(s, f"0.001 {_model.TORSION_M} 0.0001")
        xml = f"""<mujoco model="graspmap-clutter">
<compiler angle="radian" autolimits="true"/>
<default><geom solref="{_model.CONTACT_SOLREF}"/></default>
<option timestep="{_model.DT}" integrator="implicitfast" cone="elliptic" impratio="10" gravity="0 0 -9.81">
<flag multiccd="enable"/></option>
<asset>{"".join(assets)}</asset>
<worldbody>
{table}{wall_xml}{"".join(bodies)}
{hand}
</worldbody>
{equality}
{actuators}
</mujoco>"""
        m = mujoco.MjModel.from_xml_string(xml)
        self.model, self.data = m, mujoco.MjData(m)
        bid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)
        jid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)
        self.bodies = [bid(_model.object_name(i)) for i in range(len(objects))]
        self.qpos = [m.jnt_qposadr[jid(_model.object_name(i))] for i in range(len(objects))]
        self.qvel = [m.jnt_dofadr[jid(_model.object_name(i))] for i in range(len(objects))]
        self.geoms = [np.flatnonzero(m.geom_bodyid == b) for b in self.bodies]
        self.walls = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"wall{k}") for k in range(4)] if walls else []
        self.table = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "table")
        self.contype = m.geom_contype.copy()
        self.conaffinity = m.geom_conaffinity.copy()
        self.hand_body = bid("hand")
        self.hand_qpos = m.jnt_qposadr[jid("hand")]
        self.hand_qvel = m.jnt_dofadr[jid("hand")]
        self.finger_qpos = m.jnt_qposadr[jid("finger_plus")]
        hand_bodies = [bid("hand"), bid("finger_plus"), bid("finger_minus")]
        self.plus = set(np.flatnonzero(m.geom_bodyid == bid("finger_plus")).tolist())
        self.minus = set(np.flatnonzero(m.geom_bodyid == bid("finger_minus")).tolist())
        self.hand_geoms = set(np.flatnonzero(np.isin(m.geom_bodyid, hand_bodies)).tolist())
        self.hand_all = np.array(sorted(self.hand_geoms))
        self.travel = float(m.actuator_ctrlrange[0, 1])
        self.opening = float(gripper["pad"]["opening"])
        self.active = [False] * len(objects)
        for i in range(len(objects)):
            self.park(i)
        self.park_hand()
        mujoco.mj_forward(m, self.data)

    # Objects and the hand in and out of the world.

    def _collisions(self, geoms, on: bool) -> None:
        m = self.model
        for g in geoms:
            m.geom_contype[g] = self.contype[g] if on else 0
            m.geom_conaffinity[g] = self.conaffinity[g] if on else 0

    def set_pose(self, i: int, pos, quat) -> None:
        a, v = self.qpos[i], self.qvel[i]
        self.data.qpos[a : a + 3] = pos
        self.data.qpos[a + 3 : a + 7] = quat
        self.data.qvel[v : v + 6] = 0.0

    def pose(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        a = self.qpos[i]
        return self.data.qpos[a : a + 3].copy(), self.data.qpos[a + 3 : a + 7].copy()

    def centre(self, i: int) -> np.ndarray:
        """The object's centre of mass in the world."""
        return self.data.xipos[self.bodies[i]].copy()

    def place(self, i: int, pos, quat) -> None:
        self.set_pose(i, pos, quat)
        self._collisions(self.geoms[i], True)
        self.model.body_gravcomp[self.bodies[i]] = 0.0
        self.active[i] = True
        self.mj.mj_forward(self.model, self.data)

    def park(self, i: int) -> None:
        """Takes object `i` out of the world: far away, touching nothing, weightless."""
        self._collisions(self.geoms[i], False)
        self.model.body_gravcomp[self.bodies[i]] = 1.0
        self.set_pose(i, PARK + [2.0 * i, 0, 0], [1, 0, 0, 0])
        self.active[i] = False

    def walls_off(self) -> None:
        self._collisions(self.walls, False)

    def park_hand(self) -> None:
        d = self.data
        a, v = self.hand_qpos, self.hand_qvel
        d.qpos[a : a + 3] = _model.HAND_AWAY
        d.qpos[a + 3 : a + 7] = [1, 0, 0, 0]
        d.qvel[v : v + 6] = 0.0
        d.mocap_pos[0] = _model.HAND_AWAY
        d.mocap_quat[0] = [1, 0, 0, 0]
        d.ctrl[:] = 0.0
        d.qpos[self.finger_qpos] = 0.0

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.mj.mj_step(self.model, self.data)

    def snapshot(self) -> np.ndarray:
        """The world's whole integration state (MuJoCo's ``mjSTATE_INTEGRATION``)."""
        mj = self.mj
        spec = mj.mjtState.mjSTATE_INTEGRATION
        state = np.empty(mj.mj_stateSize(self.model, spec))
        mj.mj_getState(self.model, self.data, state, spec)
        return state

    def restore(self, state: np.ndarray) -> None:
        """Back to a :meth:`snapshot`: the next attempt starts as that one did."""
        mj = self.mj
        mj.mj_setState(self.model, self.data, state, mj.mjtState.mjSTATE_INTEGRATION)
        mj.mj_forward(self.model, self.data)

    def nearest(self, point: np.ndarray) -> tuple[str, float]:
        """The placed object whose visual mesh has the vertex nearest `point`, and how far
        that vertex is (metres); ``("", nan)`` when none is placed."""
        best, far = "", math.inf
        for i, o in enumerate(self.objects):
            if not self.active[i]:
                continue
            b = self.bodies[i]
            v = o.visual_vertices @ self.data.xmat[b].reshape(3, 3).T + self.data.xpos[b]
            dist = float(np.sqrt(((v - point) ** 2).sum(axis=1).min()))
            if dist < far:
                best, far = o.name, dist
        return best, far if best else math.nan

    # What touches what.

    def _body_of(self, g: int) -> str:
        if g == self.table:
            return "table"
        if g in self.walls:
            return "wall"
        if g in self.hand_geoms:
            return "hand"
        b = self.model.geom_bodyid[g]
        return self.objects[self.bodies.index(b)].name if b in self.bodies else "world"

    def object_of(self, g: int) -> int | None:
        b = self.model.geom_bodyid[g]
        return self.bodies.index(b) if b in self.bodies else None

    def hand_contacts(self) -> list:
        """(hand geom, other geom) of every contact of the hand."""
        d = self.data
        out = []
        for c in d.contact[: d.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            if (g1 in self.hand_geoms) != (g2 in self.hand_geoms):
                out.append((g1, g2) if g1 in self.hand_geoms else (g2, g1))
        return out

    def touching(self, i: int) -> bool:
        """Whether object `i` touches another object."""
        d = self.data
        mine = set(self.geoms[i].tolist())
        for c in d.contact[: d.ncon]:
            g1, g2 = int(c.geom1), int(c.geom2)
            if (g1 in mine) != (g2 in mine):
                other = g2 if g1 in mine else g1
                if self.object_of(other) is not None:
                    return True
        return False

    def fingers_on(self) -> dict:
        """Per object touched by a finger: which fingers ({'+', '-'})."""
        out: dict = {}
        for h, o in self.hand_contacts():
            i = self.object_of(o)
            if i is None:
                continue
            if h in self.plus:
                out.setdefault(i, set()).add("+")
            elif h in self.minus:
                out.setdefault(i, set()).add("-")
        return out

    # Settling.

    def rest(self, timeout: float = 2.0) -> None:
        """Steps until every placed object is slower than `REST_SPEED`, at most `timeout` s."""
        every = round(REST_CHECK_S / _model.DT)
        for _ in range(round(timeout / REST_CHECK_S)):
            self.step(every)
            if all(
                np.linalg.norm(self.data.qvel[self.qvel[i] : self.qvel[i] + 3]) < REST_SPEED
                for i in range(len(self.objects))
                if self.active[i]
            ):
                return

    def outside(self) -> list:
        """Placed objects whose centre has left the workspace [0, SIZE]³."""
        return [
            i for i in range(len(self.objects))
            if self.active[i] and (np.any(self.centre(i) < 0.0) or np.any(self.centre(i) > SIZE))
        ]  # fmt: skip

    def rest_and_clear(self) -> list:
        """Lets the objects rest, taking away (and returning) those that leave the workspace."""
        gone = []
        while True:
            self.rest()
            out = self.outside()
            if not out:
                return gone
            for i in out:
                self.park(i)
                gone.append(i)

    # The attempt.

    def attempt(self, origin: np.ndarray, q_xyzw: np.ndarray) -> dict:
        """VGN's execution of a grasp at `origin`, `q` (the gripper frame, SPEC §2)."""
        mj, m, d = self.mj, self.model, self.data
        q = _model.quat_wxyz(q_xyzw)
        r = _rotation(q)
        a = r[:, 2]
        start = origin - PREGRASP_M * a
        before = {i: self.centre(i) for i in range(len(self.objects)) if self.active[i]}
        ha, hv = self.hand_qpos, self.hand_qvel
        d.qpos[ha : ha + 3] = start
        d.qpos[ha + 3 : ha + 7] = q
        d.qvel[hv : hv + 6] = 0.0
        d.qpos[self.finger_qpos] = 0.0
        d.mocap_pos[0] = start
        d.mocap_quat[0] = q
        d.ctrl[:] = 0.0
        mj.mj_forward(m, d)
        touched = sorted({self._body_of(o) for _, o in self.hand_contacts()})
        if touched:
            return {"outcome": "blocked", "blocked_by": "+".join(touched), "lifted": ""}
        # Towards the pose until the first contact.
        steps = round(PREGRASP_M / SPEED_M_S / _model.DT)
        for k in range(1, steps + 1):
            d.mocap_pos[0] = start + a * (PREGRASP_M * k / steps)
            mj.mj_step(m, d)
            if k % 10 == 0 and self.hand_contacts():
                break
        # Close.
        ramp = round(_model.CLOSE_RAMP_S / _model.DT)
        for k in range(round(CLOSE_S / _model.DT)):
            d.ctrl[:] = self.travel * min(1.0, (k + 1) / ramp)
            mj.mj_step(m, d)
        if not self.fingers_on():
            return {"outcome": "empty", "blocked_by": "", "lifted": ""}
        # Back along the approach, or straight up for a side grasp.
        side = math.degrees(math.acos(max(-1.0, min(1.0, float(-a[2]))))) > SIDE_GRASP_DEG
        back = np.array([0.0, 0.0, 1.0]) if side else -a
        held = d.mocap_pos[0].copy()
        steps = round(RETREAT_M / SPEED_M_S / _model.DT)
        for k in range(1, steps + 1):
            d.mocap_pos[0] = held + back * (RETREAT_M * k / steps)
            mj.mj_step(m, d)
        on = self.fingers_on()
        risen = [
            (self.centre(i)[2] - before[i][2], i)
            for i, f in on.items()
            if f == {"+", "-"} and i in before and self.centre(i)[2] - before[i][2] >= LIFTED_M
        ]
        if risen:
            _, i = max(risen)
            return {"outcome": "success", "blocked_by": "", "lifted": self.objects[i].name, "index": i}
        return {"outcome": "dropped", "blocked_by": "", "lifted": ""}


def _scene_objects(objects: list, scene: str, count: int, rng: np.random.Generator) -> list:
    """The round's objects, each scaled: ``count`` of them for a pile, the ``PACKED_TRIES``
    tries of a packed scene, drawn from the set with replacement."""
    n = count if scene == "pile" else PACKED_TRIES
    lo, hi = SCALES[scene]
    picks = rng.integers(0, len(objects), n)
    return [_scaled(objects[k], float(rng.uniform(lo, hi))) for k in picks]


def _lowest(o: VgnObject, quat) -> float:
    r = _rotation(quat)
    return float(min((pv @ r.T)[:, 2].min() for pv, _ in o.pieces))


def _centre_offset(o: VgnObject, quat) -> np.ndarray:
    """The rotated centre of the object's collision box, from its mesh frame."""
    v = np.vstack([pv for pv, _ in o.pieces])
    return _rotation(quat) @ ((v.min(axis=0) + v.max(axis=0)) / 2)


def build_scene(world: World, scene: str, count: int, rng: np.random.Generator) -> list:
    """Places a pile or a packed scene (VGN's way, see the module's text) and returns the
    indices of the objects on the table once it has settled."""
    if scene == "pile":
        for i in range(len(world.objects)):
            q = _random_quat(rng)
            xy = rng.uniform(SIZE / 3, 2 * SIZE / 3, 2)
            at = np.array([xy[0], xy[1], DROP_M]) - _centre_offset(world.objects[i], q)
            world.place(i, at, q)
            world.rest(timeout=1.0)
        world.walls_off()
        world.rest_and_clear()
    else:
        for i in range(len(world.objects)):
            if sum(world.active) >= count:
                break
            q = _yaw_quat(float(rng.uniform(0.0, 2 * math.pi)))
            xy = rng.uniform(0.08, 0.22, 2)
            z = 0.002 - _lowest(world.objects[i], q)
            # Placed and its contacts found without a step, which would push the others.
            world.place(i, [xy[0], xy[1], z], q)
            if world.touching(i):
                world.park(i)
            else:
                world.rest_and_clear()
    return [i for i in range(len(world.objects)) if world.active[i]]


def _fmt(v) -> str:
    return ",".join(f"{float(x):.9g}" for x in v)


def _view_toml(world: World, folder: pathlib.Path) -> pathlib.Path:
    """The scene file of what is on the table now (``graspmap scan --scene``)."""
    lines = [f"[table]\nheight = 0.0\nsize = [1.0, 1.0]\ncenter = [{SIZE / 2}, {SIZE / 2}]\n"]
    for i, o in enumerate(world.objects):
        if not world.active[i]:
            continue
        p, q = world.pose(i)
        mesh = os.path.relpath(o.visual, folder)
        lines.append(
            f'[[object]]\nmesh = {json.dumps(mesh)}\nposition = [{_fmt(p).replace(",", ", ")}]\n'
            f"quaternion = [{q[1]:.9g}, {q[2]:.9g}, {q[3]:.9g}, {q[0]:.9g}]\nscale = {o.scale:.9g}\n"
        )
    path = folder / "scene.toml"
    path.write_text("\n".join(lines))
    return path


def _noise(noise) -> str:
    if noise is None or noise == "none":
        return "0"
    if isinstance(noise, str) and noise.lower() == "dex":
        return "dex"
    try:
        v = float(noise)
    except (TypeError, ValueError):
        raise ValueError(f"noise must be none, a standard deviation in metres or dex, got {noise!r}") from None
    if not (math.isfinite(v) and v >= 0):
        raise ValueError(f"noise must be ≥ 0 metres, got {noise!r}")
    return repr(v)


def _run(binary: str, *args) -> subprocess.CompletedProcess:
    return subprocess.run([binary, "-q", *[os.fspath(a) for a in args]], capture_output=True, check=False, text=True)


def _round(job) -> dict:
    """One round: a scene built and cleared, attempt by attempt."""
    from .. import _core

    _core.quiet_window_system()
    (index, objects, opts) = job
    rng = np.random.default_rng([opts["seed"], index])
    chosen = _scene_objects(objects, opts["scene"], opts["objects"], rng)
    world = World(chosen, opts["gripper"], opts["force"], walls=opts["scene"] == "pile")
    placed = build_scene(world, opts["scene"], opts["objects"], rng)
    phi = float(rng.uniform(0.0, 360.0)) if opts["random_view"] else opts["phi"]
    rows, failures, end = [], 0, "clear"
    removed, candidates = [], []
    with tempfile.TemporaryDirectory(prefix="graspmap-clutter-") as tmp:
        folder = pathlib.Path(tmp)
        for attempt in range(MAX_ATTEMPTS):
            left = sum(world.active)
            if left == 0:
                end = "clear"
                break
            if failures >= MAX_FAILURES:
                end = "failures"
                break
            camera = camera_position(phi if not opts["random_view"] or attempt == 0 else float(rng.uniform(0.0, 360.0)))
            view = folder / "view.pcd"
            seed = int(rng.integers(0, 2**31))
            done = _run(
                opts["binary"], "scan", "--scene", _view_toml(world, folder), "--camera", _fmt(camera),
                "--look-at", _fmt(CAMERA_TARGET), "--size", f"{IMAGE[0]},{IMAGE[1]}",
                "--fov", repr(math.degrees(2 * math.atan(IMAGE[0] / 2 / FOCAL_PX))),
                "--range", _fmt(RANGE_M), "--noise", opts["noise"], "--seed", str(seed),
                "--points-only", "--out", view,
            )  # fmt: skip
            if done.returncode != 0:
                raise RuntimeError(f"round {index}: graspmap scan failed: {done.stderr.strip()}")
            t = time.perf_counter()
            done = _run(opts["binary"], "plan", view, "--camera", "file", "--gripper", opts["gripper_arg"],
                        *opts["render"], *opts["plan_args"], *opts["top"], "--out", folder / "plan")  # fmt: skip
            process_ms = 1000.0 * (time.perf_counter() - t)
            if done.returncode != 0:
                raise RuntimeError(f"round {index}: graspmap plan failed: {done.stderr.strip()}")
            with open(folder / "plan" / "plan.csv", newline="") as f:
                grasps = list(csv.DictReader(f))
            plan = json.loads((folder / "plan" / "plan.json").read_text())
            timing = plan["timings_s"]
            plan_ms = 1000.0 * sum(timing.get(k, 0.0) for k in ("segment", "coarse", "refine"))
            if not grasps:
                end = "no grasp"
                break
            g = grasps[0]
            pose = np.array([float(g[c]) for c in ("px", "py", "pz", "qx", "qy", "qz", "qw")])
            kept = ""
            if opts["views"] is not None:
                kept = os.path.join(opts["views"], f"r{index:04d}_a{attempt:02d}.pcd")
                shutil.copyfile(view, kept)
            if opts["candidates"]:
                candidates += _label(world, grasps[: opts["candidates"]], {
                    "round": index, "attempt": attempt, "view": kept, "objects_left": left,
                })  # fmt: skip
            result = world.attempt(pose[:3], pose[3:])
            row = {
                "round": index, "attempt": attempt, "view": kept, "objects_left": left,
                **{c: float(g[c]) for c in ("px", "py", "pz", "qx", "qy", "qz", "qw")},
                "object": int(g["object"]), "score": float(g["score"]), "p_hold": float(g.get("p_hold", "nan")),
                "width": float(g.get("width", "nan")), "predicted": int(g.get("predicted", "0")),
                "outcome": result["outcome"], "blocked_by": result["blocked_by"], "lifted": result["lifted"],
                "plan_ms": plan_ms, "plan_process_ms": process_ms,
            }  # fmt: skip
            if opts["pictures"] is not None and result["outcome"] != "success":
                path = os.path.join(opts["pictures"], f"r{index:04d}_a{attempt:02d}.png")
                _picture(world, camera, view, pose, g, result, path, opts, f"round {index}, attempt {attempt}")
                row["picture"] = path
            world.park_hand()
            if result["outcome"] == "success":
                world.park(result["index"])
                removed.append(chosen[result["index"]].name)
                failures = 0
            else:
                failures += 1
            world.rest_and_clear()
            rows.append(row)
        else:
            end = "attempts"
    return {
        "round": index, "rows": rows, "placed": [chosen[i].name for i in placed], "removed": removed,
        "end": end, "phi": phi, "candidates": candidates,
    }  # fmt: skip


def _label(world: World, grasps: list, where: dict) -> list:
    """Each of `grasps` (``plan.csv`` rows) executed from the world as it stands, the world
    put back after each: ``candidates.csv``'s rows, the object nearest the midpoint of each
    grasp's contacts as its target."""
    start = world.snapshot()
    rows = []
    for k, g in enumerate(grasps):
        pose = np.array([float(g[c]) for c in ("px", "py", "pz", "qx", "qy", "qz", "qw")])
        p1 = np.array([float(g[c]) for c in ("p1x", "p1y", "p1z")])
        p2 = np.array([float(g[c]) for c in ("p2x", "p2y", "p2z")])
        target, dist = world.nearest((p1 + p2) / 2)
        result = world.attempt(pose[:3], pose[3:])
        world.restore(start)
        rows.append({
            **where, "rank": k, "target": target, "target_distance_m": dist, "outcome": result["outcome"],
            "blocked_by": result["blocked_by"], "lifted": result["lifted"],
            **{c: v for c, v in g.items() if c != "rank"},
        })  # fmt: skip
    return rows


def _picture(world: World, camera, view, pose, g, result, path, opts, what: str) -> None:
    """The attempt's grasp as planned on the view (left) and the scene after it (right)."""
    import graspmap

    c = graspmap.load(view)
    pts = np.asarray(c.points)
    segments = np.where(pts[:, 2] <= 0.004, 0, 1)
    value = [min(1.0, max(0.0, float(g.get("p_hold", g["score"]))))]
    common = {"gripper": opts["gripper_arg"], "camera": tuple(camera)}
    planned, _ = graspmap.draw_grasps(
        pts, grasps=pose[None, :], widths=[float(g["width"])], values=value, segments=segments.tolist(),
        title=f"{what}: as planned", **common,
    )  # fmt: skip
    parts, segs = [], []
    for i, o in enumerate(world.objects):
        if not world.active[i]:
            continue
        p, q = world.pose(i)
        v = o.visual_vertices @ _rotation(q).T + p
        parts.append(v)
        segs.append(np.full(len(v), len(parts)))
    g0 = np.arange(0.0, SIZE, 0.004)
    table = np.c_[np.stack(np.meshgrid(g0, g0), -1).reshape(-1, 2), np.zeros(len(g0) ** 2)]
    points = np.vstack([table, *parts])
    segments = np.concatenate([np.zeros(len(table), int), *segs])
    d = world.data
    hand = np.array([[*d.xpos[world.hand_body], *np.roll(d.xquat[world.hand_body], -1)]])
    gap = world.opening - 2.0 * float(d.qpos[world.finger_qpos])
    after, _ = graspmap.draw_grasps(
        points, grasps=hand, widths=[gap], values=value, segments=segments.tolist(),
        title=f"after: {result['outcome']}", **common,
    )  # fmt: skip
    graspmap.write_png(np.concatenate([planned, after], axis=1), path)


class Clutter(Mapping):
    """A clutter-removal run: ``attempts.csv``'s columns (a numpy array each) and, in
    ``.info``, ``clutter.json`` (GSR, DR, outcome counts, per object, settings)."""

    def __init__(self, columns: dict, info: dict, candidates: list | None = None):
        self._columns = columns
        self.info = info
        #: ``candidates.csv``'s rows (dicts), when the run labelled candidates; else ``None``.
        self.candidates = candidates

    def __getitem__(self, key: str) -> np.ndarray:
        return self._columns[key]

    def __iter__(self):
        return iter(self._columns)

    def __len__(self) -> int:
        return len(self._columns)

    def write(self, dir: str | os.PathLike) -> None:
        """Writes ``attempts.csv``, ``clutter.json`` and, when candidates were labelled,
        ``candidates.csv`` into `dir` (each whole or not at all)."""
        from .picks import _text

        out = pathlib.Path(dir)
        out.mkdir(parents=True, exist_ok=True)
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(ATTEMPT_COLUMNS)
        n = len(self._columns["round"])
        for k in range(n):
            w.writerow([_text(self._columns[c][k]) for c in ATTEMPT_COLUMNS])
        files = [("attempts.csv", buf.getvalue()), ("clutter.json", json.dumps(self.info, indent=2))]
        if self.candidates is not None:
            files.append(("candidates.csv", _candidates_text(self.candidates)))
        for name, text in files:
            tmp = out / f".{name}.tmp"
            tmp.write_text(text)
            os.replace(tmp, out / name)

    def __repr__(self) -> str:
        i = self.info
        return f"<Clutter {i['settings']['scene']}: {i['attempts']} attempts, GSR {i['gsr']}, DR {i['dr']}>"


def _candidates_text(rows: list) -> str:
    """``candidates.csv``: `CANDIDATE_COLUMNS`, then the plan's columns in its order."""
    from .picks import _text

    extra = []
    for r in rows:
        extra += [c for c in r if c not in CANDIDATE_COLUMNS and c not in extra]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*CANDIDATE_COLUMNS, *extra])
    for r in rows:
        w.writerow([_text(r.get(c, "")) for c in CANDIDATE_COLUMNS] + [r.get(c, "") for c in extra])
    return buf.getvalue()


def clutter(
    objects: str | os.PathLike,
    scene: str = "pile",
    rounds: int = 40,
    count: int = 5,
    noise: None | float | str = None,
    phi: float = -90.0,
    random_view: bool = False,
    gripper: str = "franka-hand",
    plan_args: str | Sequence[str] = "",
    force: float | None = None,
    seed: int = 0,
    workers: int | None = None,
    views: str | os.PathLike | None = None,
    pictures: str | os.PathLike | None = None,
    candidates: int = 0,
    progress: Callable[[int, int], Any] | None = None,
    binary: str | None = None,
    command: str | None = None,
) -> Clutter:
    """Clutter removal (SPEC §18): ``rounds`` rounds of ``count`` objects of the VGN-layout
    folder ``objects``, each cleared grasp by grasp as the module's text says; returns the
    attempts (``attempts.csv``'s columns) with ``clutter.json`` in ``.info``.

    scene: ``pile`` or ``packed``; noise: ``None``/``"none"``, a standard deviation in
    metres along each ray, or ``"dex"`` (GIGA's); phi: the camera's azimuth in degrees [−90,
    GIGA's side view], or ``random_view`` (a new azimuth for every attempt); gripper: a preset
    or a TOML file, for ``plan`` and the trials; plan_args: more ``graspmap plan`` flags;
    views: a folder to keep each attempt's view in (``r<round>_a<attempt>.pcd``); pictures: a
    folder for a picture of each attempt that failed (as planned, and after); candidates: label
    the first ``candidates`` grasps of every attempt's plan (``plan --top`` that many), each
    executed from the same start and the world put back (SPEC §17's scene datasets): the
    result's ``.candidates`` and ``candidates.csv``, with each grasp's target (the object
    nearest the midpoint of its contacts); the attempt itself is the first of them, as without. The same seed
    gives the same rounds, on any number of workers. Objects that cannot be read are left
    out and listed in ``.info["skipped"]``.
    """
    from . import _workers
    from .picks import _check_plan_args, _core_gripper, _draws, _map, find_binary

    if scene not in ("pile", "packed"):
        raise ValueError(f"scene must be pile or packed, got {scene!r}")
    if not (isinstance(candidates, (int, np.integer)) and candidates >= 0):
        raise ValueError(f"candidates must be a whole number ≥ 0, got {candidates!r}")
    for name, v in (("rounds", rounds), ("objects", count)):
        if not (isinstance(v, (int, np.integer)) and v >= 1):
            raise ValueError(f"{name} must be a whole number ≥ 1, got {v!r}")
    if not (isinstance(phi, (int, float)) and math.isfinite(phi)):
        raise ValueError(f"phi must be a finite angle in degrees, got {phi!r}")
    bin_ = find_binary(binary)
    found, skipped = read_folder(objects)
    g = _core_gripper(gripper)
    force = float(g["force"] if force is None else force)
    if not (math.isfinite(force) and force > 0):
        raise ValueError(f"force must be > 0 newtons, got {force}")
    g["force"] = force
    plan_list = shlex.split(plan_args) if isinstance(plan_args, str) else [str(a) for a in plan_args]
    _check_plan_args(bin_, plan_list, 1)
    n_workers = _workers(workers)
    for folder in (views, pictures):
        if folder is not None:
            os.makedirs(folder, exist_ok=True)
    opts = {
        "binary": bin_, "scene": scene, "objects": int(count), "noise": _noise(noise), "phi": float(phi),
        "random_view": bool(random_view), "gripper": g, "gripper_arg": os.fspath(gripper), "force": force,
        "plan_args": plan_list, "seed": int(seed),
        "render": ["--no-render"] if _draws(bin_) and "--no-render" not in plan_list else [],
        "views": None if views is None else os.fspath(views),
        "pictures": None if pictures is None else os.fspath(pictures),
        "candidates": int(candidates),
        "top": ["--top", str(int(candidates))] if candidates and "--top" not in plan_list else [],
    }  # fmt: skip
    t0 = time.perf_counter()
    results = _map(_round, [(r, found, opts) for r in range(int(rounds))], n_workers, progress)
    seconds = time.perf_counter() - t0
    rows = [row for res in results for row in res["rows"]]
    columns = {}
    for c in ATTEMPT_COLUMNS:
        v = [row.get(c) for row in rows]
        if c in ("round", "attempt", "objects_left", "object", "predicted"):
            columns[c] = np.array(v, dtype=np.int64)
        elif c in ("view", "outcome", "blocked_by", "lifted"):
            columns[c] = np.array(v, dtype=object)
        else:
            columns[c] = np.array(v, dtype=np.float64)
    counts = {o: sum(r["outcome"] == o for r in rows) for o in OUTCOMES}
    placed = sum(len(r["placed"]) for r in results)
    removed = sum(len(r["removed"]) for r in results)
    per_object: dict = {}
    for r in results:
        for name in r["placed"]:
            per_object.setdefault(name, {"placed": 0, "removed": 0})["placed"] += 1
        for name in r["removed"]:
            per_object[name]["removed"] += 1
    ms = np.array([r["plan_ms"] for r in rows]) if rows else np.array([np.nan])
    info = {
        "gsr": counts["success"] / len(rows) if rows else None,
        "dr": removed / placed if placed else None,
        "attempts": len(rows),
        "rounds": len(results),
        "objects_placed": placed,
        "objects_removed": removed,
        "counts": counts,
        "per_object": dict(sorted(per_object.items())),
        "per_round": [
            {k: r[k] for k in ("round", "phi", "end")} | {"placed": len(r["placed"]), "removed": len(r["removed"]),
                                                       "attempts": len(r["rows"])}
            for r in results
        ],
        "plan_ms": {"p50": float(np.nanpercentile(ms, 50)), "p95": float(np.nanpercentile(ms, 95))},
        "seconds": seconds,
        "skipped": [{"file": f, "error": e} for f, e in skipped],
        "settings": {
            "objects": os.fspath(objects), "scene": scene, "rounds": int(rounds), "count": int(count),
            "noise": opts["noise"], "phi": float(phi), "random_view": bool(random_view),
            "gripper": os.fspath(gripper), "gripper_boxes": g, "force": force, "plan_args": plan_list,
            "seed": int(seed), "workers": n_workers, "candidates": int(candidates),
        },
        "protocol": {
            "workspace_m": SIZE, "image": list(IMAGE), "focal_px": FOCAL_PX, "range_m": list(RANGE_M),
            "camera_radius_m": CAMERA_RADIUS_M, "camera_target": CAMERA_TARGET.tolist(),
            "camera_theta_deg": CAMERA_THETA_DEG, "pregrasp_m": PREGRASP_M, "speed_m_s": SPEED_M_S,
            "retreat_m": RETREAT_M, "lifted_m": LIFTED_M, "side_grasp_deg": SIDE_GRASP_DEG,
            "max_attempts": MAX_ATTEMPTS, "max_failures": MAX_FAILURES, "table_mu": TABLE_MU,
            "scales": SCALES[scene],
        },
        "command": command,
    }
    if pictures is not None:
        for row in rows:
            if "picture" in row:
                row["picture"] = os.path.basename(row["picture"])
    labelled = [c for res in results for c in res["candidates"]] if candidates else None
    if labelled is not None:
        info["candidates"] = {
            "labelled": len(labelled),
            "counts": {o: sum(c["outcome"] == o for c in labelled) for o in OUTCOMES},
        }
    return Clutter(columns, info, labelled)
