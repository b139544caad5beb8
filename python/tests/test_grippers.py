"""Real grippers from Python (SPEC §14): presets, TOML paths and dicts as ``gripper=``, and
the simulator's MuJoCo model built from the same boxes the scorer tests."""

import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

import graspmap

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("GRASPMAP_BIN", ROOT / "target" / "release" / "graspmap"))

ROTATED = {
    "force": 30.0,
    "pad": {"opening": 0.07, "width": 0.02, "length": 0.04, "z0": 0.01},
    "palm": [{"center": [0.0, 0.0, -0.02], "size": [0.12, 0.05, 0.04], "rpy": [0.0, 0.0, 20.0]}],
    "finger": [
        {"center": [0.06, 0.0, 0.03], "size": [0.02, 0.02, 0.04], "rpy": [0.0, 25.0, 10.0]},
        {"center": [0.05, 0.0, 0.0], "size": [0.01, 0.03, 0.02]},
    ],
}


def toml_of(g: dict) -> str:
    lines = [f"force = {g['force']}", "[pad]"]
    lines += [f"{k} = {v}" for k, v in g["pad"].items()]
    for group in ("palm", "finger"):
        for b in g[group]:
            lines.append(f"[[{group}]]")
            lines += [f"{k} = {list(v)}" for k, v in b.items()]
    return "\n".join(lines) + "\n"


def test_presets_and_jaws_come_back_as_boxes():
    franka = graspmap.gripper("franka-hand")
    assert abs(franka["pad"]["opening"] - 0.07996) < 1e-9
    assert len(franka["palm"]) == 1 and len(franka["finger"]) == 4
    assert franka["force"] == 70.0 and "opening" not in franka
    jaw = graspmap.gripper("jaw-100")
    assert jaw["opening"] == 0.1 and jaw["force"] == 20.0
    # The jaw as boxes: one palm box spanning both fingers, one finger box outside the pad.
    assert jaw["palm"] == [{"center": [0.0, 0.0, -0.015], "size": [0.12, 0.04, 0.03]}]
    assert jaw["finger"] == [{"center": [0.055, 0.0, 0.03], "size": [0.01, 0.02, 0.06]}]
    # A dict of the TOML's keys reads back to itself.
    again = graspmap.gripper(ROTATED)
    assert again["pad"] == ROTATED["pad"] and again["force"] == 30.0
    assert again["finger"][0]["rpy"] == [0.0, 25.0, 10.0]
    with pytest.raises(ValueError, match="closing region"):
        graspmap.gripper({**ROTATED, "finger": [{"center": [0.04, 0, 0.03], "size": [0.02, 0.02, 0.04]}]})
    with pytest.raises(ValueError, match="unknown preset"):
        graspmap.gripper("robotiq-3f")


def test_a_dict_a_toml_path_and_the_cli_give_the_same_map(tmp_path):
    cloud = tmp_path / "apple.ply"
    subprocess.run([BIN, "-q", "gen", "apple", "--out", cloud], check=True)
    toml = tmp_path / "rotated.toml"
    toml.write_text(toml_of(ROTATED))
    kw = {"directions": 256, "rolls": 4, "radius": "0.03,0.05", "backend": "cpu", "no_render": True}
    by_dict = graspmap.map(cloud, gripper=ROTATED, **kw)
    by_path = graspmap.map(cloud, gripper=str(toml), **kw)
    subprocess.run(
        [BIN, "-q", "map", cloud, "--gripper", toml, "--directions", "256", "--rolls", "4",
         "--radius", "0.03,0.05", "--backend", "cpu", "--no-render", "--out", tmp_path / "cli"],
        check=True,
    )
    cli = graspmap.load_map(tmp_path / "cli")
    for m in (by_path, cli):
        assert list(m["status"]) == list(by_dict["status"])
        assert np.array_equal(m["q_fs"], by_dict["q_fs"])
    statuses = set(by_dict["status"])
    assert {"ok", "collision"} <= statuses, statuses
    # The same options with the jaw: the boxes and the pad change the map.
    jaw = graspmap.map(cloud, **kw)
    assert not np.array_equal(jaw["q_fs"], by_dict["q_fs"])


if os.environ.get("CI"):
    import mujoco
else:
    mujoco = pytest.importorskip("mujoco")

from shapes import icosphere

from graspmap.sim import model as gmodel


def rotation(rpy_deg):
    r, p, y = (math.radians(a) for a in rpy_deg)
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def corners(center, size, rot):
    """A box's 8 corners, rounded to 0.1 µm, in a fixed order (so that boxes compare)."""
    s = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)]) * np.asarray(size) / 2
    c = np.round((s @ np.asarray(rot).T + center) * 1e7).astype(np.int64)
    return c[np.lexsort(c.T[::-1])]


@pytest.mark.parametrize("name", ["franka-hand", "robotiq-2f-85", "rotated"])
def test_the_simulator_builds_the_boxes_the_scorer_tests(name):
    g = graspmap.gripper(ROTATED if name == "rotated" else name)
    v, f = icosphere(0.03)
    shape = gmodel.Shape(name="ball", vertices=v, faces=f, closed=True, volume=1.0,
                         hull_volume=1.0, collision="hull")
    settings = gmodel.Settings(gripper=g, mu=0.5, force=g["force"], mass=0.05, shake=True)
    m = mujoco.MjModel.from_xml_string(gmodel.build_xml(shape, settings))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    hand = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "hand")
    rh, ph = d.xmat[hand].reshape(3, 3), d.xpos[hand]
    got = []
    for k in range(m.ngeom):
        if m.geom_bodyid[k] == mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "object"):
            continue
        rot = rh.T @ d.geom_xmat[k].reshape(3, 3)
        got.append(corners(rh.T @ (d.geom_xpos[k] - ph), 2 * m.geom_size[k], rot))
    want = []
    for b in g["palm"] + g["finger"]:
        want.append(corners(b["center"], b["size"], rotation(b.get("rpy", [0, 0, 0]))))
    for b in g["finger"]:
        plus = corners(b["center"], b["size"], rotation(b.get("rpy", [0, 0, 0]))) * [-1, 1, 1]
        want.append(plus[np.lexsort(plus.T[::-1])])
    assert len(got) == len(want)
    for w in want:
        assert any(np.abs(w - x).max() <= 2 for x in got), (name, w)


def test_a_franka_hand_holds_a_ball_between_its_pads():
    # Pads 25.4–41.9 mm in front of the palm: a 3 cm ball centred 34 mm ahead sits between
    # them, 4 mm clear of the palm; 80 mm of opening closes on its 60 mm.
    from test_sim import quat_xyzw

    import graspmap.sim as gs

    v, f = icosphere(0.03)
    poses = []
    for k in range(6):
        phi = 2 * math.pi * k / 6
        d = np.array([math.cos(phi), math.sin(phi), 0.0])
        a, c = -d, np.array([0.0, 0.0, 1.0])
        b = np.cross(a, c)
        poses.append([*(0.034 * d), *quat_xyzw(np.column_stack([c, b, a]))])
    t = gs.simulate((v, f), np.array(poses), gripper="franka-hand", mu=0.5, workers=1)
    assert t.info["settings"]["force_n"] == 70.0 and len(t.info["settings"]["gripper"]["finger"]) == 4
    assert t["blocked"].sum() == 0 and t["held"].sum() == 6, dict(t)
