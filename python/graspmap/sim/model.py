"""SPEC §13's world in MuJoCo: the object, the gripper's boxes (SPEC §2 or §14) welded to a
kinematic target, and one trial (close, lift, shake) with its outcome."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .mesh import Shape, mesh_xml

DT = 0.001  # s
CLOSE_S = 0.4  # closing, gravity off
CLOSE_RAMP_S = 0.25  # the fingers' position targets move from open to past closed
LIFT_S = 0.5
LIFT_M = 0.10
SHAKE_S = 1.0
SHAKE_HZ = 3.0
SHAKE_M = 0.02
SHAKE_DEG = 10.0
SHAKE_DIRECTION = np.array([1.0, 0.5, 0.7]) / np.linalg.norm([1.0, 0.5, 0.7])
TORSION_M = 0.005  # torsional friction (soft finger, condim 4)
# Contacts as stiff as the 1 ms step allows (MuJoCo's smallest stable time constant is two
# steps): softer contacts creep by millimetres under the shake.
CONTACT_SOLREF = "0.002 1"
HELD_SLIP_M = 0.02
STABLE_SLIP_M = 0.005
STABLE_DEG = 10.0
HAND_KG = 0.5
FINGER_KG = 0.05
# Past this the object has left the hand for good: the trial ends early (not held).
DROPPED_M = 0.05
GRIP_TRAVEL_M = 0.005  # the position error at which a finger's force reaches `force`


SHAKE_RAMP_S = 0.25  # the shake's amplitude rises as ½(1 − cos(π t / 0.25)) over this
SETTLE_S = 0.5  # pick trials: the objects settle on the table this long before the hand comes
TABLE_SIZE_M = 1.0  # the table box's top face is 1 m square
TABLE_THICKNESS_M = 0.05
# The hand waits here, far from everything, while objects settle (pick trials).
HAND_AWAY = np.array([0.0, 0.0, 10.0])


@dataclass(frozen=True)
class Settings:
    """The physics settings of a run (what `sim.json` records). ``table``: the height of a
    static table's top face (pick trials, SPEC §13: gravity on from the start), or None for
    a floating object (gravity off while closing)."""

    gripper: dict
    mu: float
    force: float
    mass: float
    shake: bool
    table: float | None = None


def _f(x) -> str:
    return " ".join(f"{float(v):.9g}" for v in np.atleast_1d(x))


# Collision classes: the gripper's geoms (contype 1, conaffinity 2) touch objects and the
# table, never each other; objects (2, 3) touch the gripper, the table and each other; the
# table (4, 3) touches the gripper and the objects.
_GRIPPER_CLASS = 'contype="1" conaffinity="2"'
_OBJECT_CLASS = 'contype="2" conaffinity="3"'
_TABLE_CLASS = 'contype="4" conaffinity="3"'


def _object_body(i: int, shape: Shape, mass: float, fr: str, pos=None, quat=None) -> tuple[list, str]:
    """The assets and the free body of object `i` (body ``object`` for the first, else
    ``object{i}``), its frame the mesh's; placed at `pos`/`quat` (w, x, y, z) when given."""
    name = object_name(i)
    col = f'{_OBJECT_CLASS} condim="4" friction="{fr}"'
    inertia = "exact" if shape.closed else "convex"
    assets = [mesh_xml(name, shape.vertices, shape.faces, inertia)]
    if shape.collision == "hull":
        geoms = [f'<geom name="{name}" type="mesh" mesh="{name}" mass="{mass:.9g}" {col}/>']
    else:
        geoms = [
            (f'<geom name="{name}" type="mesh" mesh="{name}" mass="{mass:.9g}" '
            'contype="0" conaffinity="0" group="3"/>')
        ]
        for k, (pv, pf) in enumerate(shape.parts):
            assets.append(mesh_xml(f"{name}_part{k}", pv, pf, "convex"))
            geoms.append(
                f'<geom name="{name}_part{k}" type="mesh" mesh="{name}_part{k}" density="0" {col}/>'
            )
    at = "" if pos is None else f' pos="{_f(pos)}" quat="{_f(quat)}"'
    return assets, f'<body name="{name}"{at}><freejoint name="{name}"/>{"".join(geoms)}</body>'


def object_name(i: int) -> str:
    """The MuJoCo body (and free joint) of object `i`."""
    return "object" if i == 0 else f"object{i}"


def build_xml(
    shape: Shape | Sequence[tuple[Shape, float]],
    s: Settings,
    hand: bool = True,
    placed: Sequence[tuple[np.ndarray, np.ndarray]] | None = None,
) -> str:
    """The MJCF model: world frame = object frame (or the table's), +z up (gravity switched
    on per phase). ``shape``: the object, of mass ``s.mass``, or several objects with their
    masses (a scene on a table); ``hand``: whether the gripper is in the world (not while
    objects settle); ``placed``: each object's pose (position, quaternion w, x, y, z)."""
    objects = [(shape, s.mass)] if isinstance(shape, Shape) else list(shape)
    fr = f"{s.mu:.9g} {TORSION_M} 0.0001"
    assets, bodies = [], []
    for i, (sh, mass) in enumerate(objects):
        pos, quat = placed[i] if placed is not None else (None, None)
        a, b = _object_body(i, sh, mass, fr, pos, quat)
        assets += a
        bodies.append(b)
    table = ""
    if s.table is not None:
        half = (TABLE_SIZE_M / 2, TABLE_SIZE_M / 2, TABLE_THICKNESS_M / 2)
        table = (
            f'<geom name="table" type="box" pos="0 0 {s.table - TABLE_THICKNESS_M / 2:.9g}" '
            f'size="{_f(half)}" {_TABLE_CLASS} condim="4" friction="{fr}"/>'
        )
    gravity = "0 0 -9.81" if s.table is not None else "0 0 0"
    hand_xml, equality, actuators = _hand_xml(s, fr) if hand else ("", "", "")
    return f"""<mujoco model="graspmap-trial">
<compiler angle="radian" autolimits="true"/>
<default><geom solref="{CONTACT_SOLREF}"/></default>
<option timestep="{DT}" integrator="implicitfast" cone="elliptic" impratio="10" gravity="{gravity}">
<flag multiccd="enable"/></option>
<asset>{"".join(assets)}</asset>
<worldbody>
{table}{"".join(bodies)}
{hand_xml}
</worldbody>
{equality}
{actuators}
</mujoco>"""


def _hand_xml(s: Settings, fr: str) -> tuple[str, str, str]:
    """The mocap target and the hand (palm boxes, two fingers on prismatic joints), their
    weld and coupling, and the fingers' servos."""
    g = s.gripper
    h = g["pad"]["opening"] / 2
    col_grip = f'{_GRIPPER_CLASS} condim="4" friction="{fr}"'
    kp = s.force / GRIP_TRAVEL_M
    kv = 2.0 * math.sqrt(kp * FINGER_KG)
    travel = h + GRIP_TRAVEL_M * 2
    fingers = []
    for name, sign in (("finger_plus", 1.0), ("finger_minus", -1.0)):
        boxes = [_box(b, sign) for b in g["finger"]]
        geoms = "".join(
            f'<geom name="{name}_{i}" type="box" pos="{_f(c)}" quat="{_f(q)}" size="{_f(hs)}" {col_grip}/>'
            for i, (c, q, hs) in enumerate(boxes)
        )
        fingers.append(
            f'<body name="{name}" gravcomp="1">'
            f'<joint name="{name}" type="slide" axis="{-sign:g} 0 0" range="0 {h:.9g}" '
            'damping="1" armature="0.01"/>'
            f'<inertial pos="{_f(boxes[0][0])}" mass="{FINGER_KG}" '
            'diaginertia="1e-5 1e-5 1e-5"/>'
            f"{geoms}</body>"
        )
    palm = [_box(b, 1.0) for b in g.get("palm", [])]
    palm_geoms = "".join(
        f'<geom name="palm_{i}" type="box" pos="{_f(c)}" quat="{_f(q)}" size="{_f(hs)}" {col_grip}/>'
        for i, (c, q, hs) in enumerate(palm)
    )
    hand_com = palm[0][0] if palm else (0.0, 0.0, 0.0)
    actuators = "".join(
        f'<position name="{n}" joint="{n}" kp="{kp:.9g}" kv="{kv:.9g}" '
        f'ctrlrange="0 {travel:.9g}" forcerange="{-s.force:.9g} {s.force:.9g}"/>'
        for n in ("finger_plus", "finger_minus")
    )
    hand = f"""<body name="target" mocap="true"/>
<body name="hand" gravcomp="1"><freejoint name="hand"/>
<inertial pos="{_f(hand_com)}" mass="{HAND_KG}" diaginertia="1e-3 1e-3 1e-3"/>
{palm_geoms}
{"".join(fingers)}
</body>"""
    equality = """<equality><weld body1="hand" body2="target" relpose="0 0 0 1 0 0 0" solref="0.01 1"/>
<joint joint1="finger_minus" joint2="finger_plus" polycoef="0 1 0 0 0"/></equality>"""
    return hand, equality, f"<actuator>{actuators}</actuator>"


def shake_envelope(t: float) -> float:
    """The shake's amplitude factor `e(t)` (SPEC §13): ½(1 − cos(π t / 0.25)) for its first
    0.25 s, then 1, so that neither position nor speed jumps when the shake starts."""
    if t >= SHAKE_RAMP_S:
        return 1.0
    return 0.5 * (1.0 - math.cos(math.pi * t / SHAKE_RAMP_S))


def _box(b: dict, sign: float):
    """A gripper box (SPEC §14; ``sign`` −1 mirrors it to the "−" finger) as MuJoCo's
    centre, quaternion (w, x, y, z) and half sizes; rpy in degrees, R = Rz(y) Ry(p) Rx(r)."""
    cx, cy, cz = (float(v) for v in b["center"])
    r, p, y = (math.radians(float(v)) for v in b.get("rpy", (0.0, 0.0, 0.0)))
    if sign < 0:
        cx, p, y = -cx, -p, -y
    qx = (math.cos(r / 2), math.sin(r / 2), 0.0, 0.0)
    qy = (math.cos(p / 2), 0.0, math.sin(p / 2), 0.0)
    qz = (math.cos(y / 2), 0.0, 0.0, math.sin(y / 2))
    q = _qmul(qz, _qmul(qy, qx))
    return (cx, cy, cz), q, tuple(float(v) / 2 for v in b["size"])


def quat_wxyz(q_xyzw: np.ndarray) -> np.ndarray:
    """A unit quaternion x,y,z,w as MuJoCo's w,x,y,z."""
    q = np.array([q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]], dtype=np.float64)
    n = np.linalg.norm(q)
    if not (n > 0 and np.isfinite(n)):
        raise ValueError("a pose quaternion is zero or not finite")
    return q / n


def _axis_angle_wxyz(axis: np.ndarray, angle: float) -> np.ndarray:
    s = math.sin(angle / 2)
    return np.array([math.cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s])


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


class Runner:
    """One compiled model and its data: runs trials one after another, each from a reset
    (on a table: from the objects' settled poses, where the model places them)."""

    def __init__(self, xml: str, settings: Settings):
        import mujoco

        self.mj = mujoco
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        self.settings = settings
        m = self.model
        bid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)
        jid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)
        self.objects = []
        while bid(object_name(len(self.objects))) >= 0:
            self.objects.append(bid(object_name(len(self.objects))))
        self.hand_body = bid("hand")
        body_geoms = lambda b: [g for g in range(m.ngeom) if m.geom_bodyid[g] == bid(b)]
        self.plus = body_geoms("finger_plus")
        self.minus = body_geoms("finger_minus")
        self.gripper_geoms = np.array(body_geoms("hand") + self.plus + self.minus)
        self.hand_qpos = m.jnt_qposadr[jid("hand")]
        self.travel = float(m.actuator_ctrlrange[0, 1])
        self.opening = float(settings.gripper["pad"]["opening"])
        self.finger_qpos = m.jnt_qposadr[jid("finger_plus")]

    def _touching(self, target: int) -> tuple[bool, bool, bool]:
        """(any gripper geom touches anything, the + finger touches the target, the − finger
        touches the target)."""
        d = self.data
        n = d.ncon
        if n == 0:
            return False, False, False
        g = d.contact.geom[:n]
        grip0 = np.isin(g[:, 0], self.gripper_geoms)
        grip1 = np.isin(g[:, 1], self.gripper_geoms)
        with_grip = grip0 ^ grip1
        other = np.where(grip0, g[:, 1], g[:, 0])[with_grip]
        mine = np.where(grip0, g[:, 0], g[:, 1])[with_grip]
        on_target = self.model.geom_bodyid[other] == self.objects[target]
        return (
            bool(with_grip.any()),
            bool(np.isin(mine[on_target], self.plus).any()),
            bool(np.isin(mine[on_target], self.minus).any()),
        )

    def _object_in_hand(self, target: int) -> tuple[np.ndarray, np.ndarray]:
        d = self.data
        body = self.objects[target]
        rh = d.xmat[self.hand_body].reshape(3, 3)
        ph = d.xpos[self.hand_body]
        ro = d.xmat[body].reshape(3, 3)
        com = d.xipos[body]
        return rh.T @ (com - ph), rh.T @ ro

    def state(self) -> dict:
        """Where everything is now (after a trial: where it left them): each object's
        position and quaternion (w, x, y, z) of its mesh frame, the hand's (the gripper
        frame's), and the distance between the pads' inner faces."""
        d = self.data
        return {
            "objects": [(d.xpos[b].copy(), d.xquat[b].copy()) for b in self.objects],
            "hand": (d.xpos[self.hand_body].copy(), d.xquat[self.hand_body].copy()),
            "gap": self.opening - 2.0 * float(d.qpos[self.finger_qpos]),
        }

    def run(self, origin: np.ndarray, q_xyzw: np.ndarray, target: int = 0) -> dict:
        """One trial of the pose `(origin, q)` on object `target`: SPEC §13's motion and
        outcome (a floating object, or a pick from the table when the world has one)."""
        mj, m, d = self.mj, self.model, self.data
        on_table = self.settings.table is not None
        # The objects start where the model places them (on a table: where they settled).
        mj.mj_resetData(m, d)
        m.opt.gravity[:] = (0.0, 0.0, -9.81) if on_table else 0.0
        q0 = quat_wxyz(q_xyzw)
        o = np.asarray(origin, dtype=np.float64)
        a = self.hand_qpos
        d.qpos[a : a + 3] = o
        d.qpos[a + 3 : a + 7] = q0
        d.mocap_pos[0] = o
        d.mocap_quat[0] = q0
        d.ctrl[:] = 0.0
        mj.mj_forward(m, d)
        if self._touching(target)[0]:
            return {"blocked": 1, "held": 0, "stable": 0, "slip": 0.0, "rotation": 0.0, "gap_closed": self.opening}
        sched = _schedule(bool(self.settings.shake))
        ctrl = d.ctrl
        for fraction in sched.close:
            ctrl[:] = self.travel * fraction
            mj.mj_step(m, d)
        p_close, r_close = self._object_in_hand(target)
        # The distance between the pads' inner faces once closed (the joints are coupled).
        gap_closed = self.opening - 2.0 * float(d.qpos[self.finger_qpos])
        m.opt.gravity[:] = (0.0, 0.0, -9.81)
        rot0 = np.zeros(9)
        mj.mju_quat2Mat(rot0, q0)
        b_axis = rot0.reshape(3, 3)[:, 1]
        positions, quaternions = sched.motion(o, q0, b_axis)
        mocap_pos, mocap_quat = d.mocap_pos[0], d.mocap_quat[0]
        slip = 0.0
        for k in range(len(positions)):
            mocap_pos[:] = positions[k]
            if k >= sched.lift_steps:
                mocap_quat[:] = quaternions[k]
            mj.mj_step(m, d)
            if k % 50 == 49:
                p, _ = self._object_in_hand(target)
                slip = float(np.linalg.norm(p - p_close))
                if slip > DROPPED_M:
                    break
        p_end, r_end = self._object_in_hand(target)
        slip = float(np.linalg.norm(p_end - p_close))
        turned = r_close.T @ r_end
        rotation = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(turned) - 1) / 2))))
        _, plus, minus = self._touching(target)
        held = int(plus and minus and slip < HELD_SLIP_M)
        stable = int(held and slip < STABLE_SLIP_M and rotation < STABLE_DEG)
        return {
            "blocked": 0,
            "held": held,
            "stable": stable,
            "slip": slip,
            "rotation": rotation,
            "gap_closed": gap_closed,
        }


@dataclass(frozen=True)
class _Schedule:
    """The parts of a trial's motion that do not depend on its pose, per step, computed
    once: the fingers' closing fraction, the lift's height (minimum jerk) and the shake's
    wave with the cosine and sine of its half turn."""

    close: tuple
    lift_steps: int
    lift: np.ndarray  # (lift + shake steps, 3): (0, 0, height) during the lift, else 0
    wave: np.ndarray  # the shake's e(t) sin(2π f t), 0 during the lift
    half_cos: np.ndarray
    half_sin: np.ndarray

    def motion(self, o: np.ndarray, q0: np.ndarray, b_axis: np.ndarray):
        """The hand target's position and quaternion (w, x, y, z) at every step after the
        close: the lift along +z, then the shake about ``b_axis``. Each element is computed
        with the same operations, in the same order, as one step at a time would."""
        n = len(self.wave)
        pos = o + self.lift
        shaking = slice(self.lift_steps, n)
        amp = SHAKE_M * self.wave[shaking]
        pos[shaking] = (o + (0, 0, LIFT_M)) + amp[:, None] * SHAKE_DIRECTION
        c, s = self.half_cos, self.half_sin
        w1, x1, y1, z1 = c, b_axis[0] * s, b_axis[1] * s, b_axis[2] * s
        w2, x2, y2, z2 = q0
        quat = np.stack(
            [
                w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            ],
            axis=1,
        )
        return pos, quat


_SCHEDULES: dict = {}


def _schedule(shake: bool) -> _Schedule:
    if shake in _SCHEDULES:
        return _SCHEDULES[shake]
    close_steps = round(CLOSE_S / DT)
    ramp = round(CLOSE_RAMP_S / DT)
    lift_steps = round(LIFT_S / DT)
    shake_steps = round(SHAKE_S / DT) if shake else 0
    n = lift_steps + shake_steps
    lift = np.zeros((n, 3))
    wave = np.zeros(n)
    for k in range(lift_steps):
        tau = (k + 1) / lift_steps
        # Minimum-jerk lift: no jump in position, velocity or acceleration.
        lift[k, 2] = LIFT_M * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)
    for k in range(lift_steps, n):
        ts = (k + 1 - lift_steps) * DT
        wave[k] = shake_envelope(ts) * math.sin(2 * math.pi * SHAKE_HZ * ts)
    half = [math.radians(SHAKE_DEG) * w / 2 for w in wave]
    s = _Schedule(
        close=tuple(min(1.0, (k + 1) / ramp) for k in range(close_steps)),
        lift_steps=lift_steps,
        lift=lift,
        wave=wave,
        half_cos=np.array([math.cos(h) for h in half]),
        half_sin=np.array([math.sin(h) for h in half]),
    )
    _SCHEDULES[shake] = s
    return s


def settle(xml: str, count: int, seconds: float = SETTLE_S) -> list:
    """The objects of a world without a hand (``build_xml(..., hand=False)``, on a table)
    after `seconds` under gravity: each one's (position, quaternion w, x, y, z)."""
    import mujoco

    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    for _ in range(round(seconds / DT)):
        mujoco.mj_step(m, d)
    out = []
    for i in range(count):
        a = m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, object_name(i))]
        q = np.array(d.qpos[a + 3 : a + 7])
        out.append((np.array(d.qpos[a : a + 3]), q / np.linalg.norm(q)))
    return out
