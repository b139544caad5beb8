"""Clutter removal (SPEC §18): VGN-layout objects read (and bad ones named), VGN's grasp
execution against what must happen physically, and a small run's files, its seed and its
command."""

import csv
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

if os.environ.get("CI"):
    import mujoco  # noqa: F401  CI installs graspmap[sim]: a missing mujoco fails here
else:
    pytest.importorskip("mujoco")

from shapes import box

import graspmap.sim as gs
from graspmap.sim import clutters as gc
from graspmap.sim.picks import _core_gripper

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("GRASPMAP_BIN", ROOT / "target" / "release" / "graspmap"))


@pytest.fixture(autouse=True)
def graspmap_bin(monkeypatch):
    monkeypatch.setenv("GRASPMAP_BIN", str(BIN))


def write_vgn(folder, name, v, f, mass=0.1, friction=1.0, urdf_mass=True):
    """One object in VGN's layout: NAME.urdf, NAME_collision.obj (one convex piece) and
    NAME_visual.obj."""
    folder.mkdir(parents=True, exist_ok=True)
    text = "".join(f"v {x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in v)
    faces = "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f)
    (folder / f"{name}_visual.obj").write_text(text + faces)
    (folder / f"{name}_collision.obj").write_text("o piece0\n" + text + faces)
    inertial = f'<inertial><mass value="{mass}"/></inertial>' if urdf_mass else ""
    (folder / f"{name}.urdf").write_text(
        f'<?xml version="1.0"?><robot name="{name}"><link name="base_link">'
        f'<contact><lateral_friction value="{friction}"/></contact>{inertial}'
        f'<visual><geometry><mesh filename="{name}_visual.obj"/></geometry></visual>'
        f'<collision><geometry><mesh filename="{name}_collision.obj"/></geometry></collision>'
        "</link></robot>"
    )


def boxes(folder):
    """Two upright boxes a hand can hold (5 × 4 × 8 cm and 4 × 4 × 6 cm)."""
    write_vgn(folder, "tall", *box([-0.025, -0.02, -0.04], [0.025, 0.02, 0.04]))
    write_vgn(folder, "short", *box([-0.02, -0.02, -0.03], [0.02, 0.02, 0.03]), mass=0.08)


def test_a_folder_is_read_and_bad_objects_are_named_and_left_out(tmp_path):
    boxes(tmp_path / "ok")
    objs, bad = gc.read_folder(tmp_path / "ok")
    assert [o.name for o in objs] == ["short", "tall"] and bad == []
    assert objs[1].mass == 0.1 and objs[1].friction == 1.0 and len(objs[1].pieces) == 1
    with pytest.raises(ValueError, match="no .urdf files"):
        gc.read_folder(tmp_path)
    mixed = tmp_path / "mixed"
    boxes(mixed)
    write_vgn(mixed, "massless", *box([-0.02] * 3, [0.02] * 3), urdf_mass=False)
    write_vgn(mixed, "broken", *box([-0.02] * 3, [0.02] * 3))
    (mixed / "broken_visual.obj").write_text("v 0 0 zero\n")
    objs, bad = gc.read_folder(mixed)
    assert sorted(o.name for o in objs) == ["short", "tall"]
    errors = dict(bad)
    assert "no <mass" in errors[os.fspath(mixed / "massless.urdf")]
    assert "broken_visual.obj" in errors[os.fspath(mixed / "broken.urdf")]


def world_with(o, at):
    g = _core_gripper("franka-hand")
    w = gc.World([o], g, g["force"], walls=False)
    w.place(0, at, [1.0, 0.0, 0.0, 0.0])
    w.rest()
    return w


def test_vgns_execution_lifts_a_box_held_across_and_finds_nothing_beside_it(tmp_path):
    boxes(tmp_path)
    objs, _ = gc.read_folder(tmp_path)
    tall = objs[1]
    # A grasp from straight above: a = −z, c = x, b = a × c = −y; R = [c | b | a] is half a
    # turn about x, the quaternion (x, y, z, w) = (1, 0, 0, 0).
    q = np.array([1.0, 0.0, 0.0, 0.0])
    w = world_with(tall, [0.15, 0.15, 0.04])
    top = w.centre(0)[2] + 0.04
    # The palm face 3 cm above the top: the 5.4 cm fingers reach 2.4 cm down its sides.
    held = w.attempt(np.array([0.15, 0.15, top + 0.03]), q)
    assert held["outcome"] == "success" and held["lifted"] == "tall", held
    assert w.centre(0)[2] > 0.04 + gc.LIFTED_M
    # Beside it (10 cm away, at the same height): the hand closes on nothing.
    w = world_with(tall, [0.15, 0.15, 0.04])
    assert w.attempt(np.array([0.25, 0.15, top + 0.03]), q)["outcome"] == "empty"
    # The hand's start 5 cm back inside the box: blocked, and by what.
    w = world_with(tall, [0.15, 0.15, 0.04])
    blocked = w.attempt(np.array([0.15, 0.15, top - 0.06]), q)
    assert blocked == {"outcome": "blocked", "blocked_by": "tall", "lifted": ""}


def test_a_small_run_its_files_its_seed_and_its_command(tmp_path):
    folder = tmp_path / "objects"
    boxes(folder)
    plan = "--coarse 64,4 --rounds 1"
    run = gs.clutter(folder, scene="packed", rounds=2, count=2, plan_args=plan, workers=1, seed=3)
    assert run.info["rounds"] == 2 and run.info["attempts"] == len(run["round"]) > 0
    assert set(run.info["counts"]) == {"success", "dropped", "empty", "blocked"}
    assert sum(run.info["counts"].values()) == run.info["attempts"]
    assert run.info["gsr"] == run.info["counts"]["success"] / run.info["attempts"]
    assert run.info["dr"] == run.info["objects_removed"] / run.info["objects_placed"]
    assert set(run.info["per_object"]) <= {"tall", "short"}
    # The same seed, the same rounds (on two workers too); another seed, other scenes.
    again = gs.clutter(folder, scene="packed", rounds=2, count=2, plan_args=plan, workers=2, seed=3)
    for c in ("round", "attempt", "px", "py", "pz", "outcome", "lifted"):
        assert list(run[c]) == list(again[c]), c
    # The command: attempts.csv's columns, clutter.json's keys, a picture per failure.
    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-m", "graspmap.sim", "clutter", folder, "--scene", "pile", "--rounds", "1",
         "--objects", "2", "--noise", "dex", "--plan-args", plan, "--views", "--pictures", "--out", out],
        capture_output=True, check=False, text=True,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "GSR" in done.stdout
    with open(out / "attempts.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == list(gc.ATTEMPT_COLUMNS)
    for r in rows:
        assert (out / "views" / os.path.basename(r["view"])).is_file()
    info = json.loads((out / "clutter.json").read_text())
    assert {"gsr", "dr", "counts", "per_object", "per_round", "settings", "plan_ms"} <= set(info)
    assert info["settings"]["noise"] == "dex" and info["settings"]["scene"] == "pile"
    failed = {f"r{int(r['round']):04d}_a{int(r['attempt']):02d}.png" for r in rows if r["outcome"] != "success"}
    pictures = {p.name for p in (out / "pictures").iterdir()} if (out / "pictures").exists() else set()
    assert pictures == failed
    # Bad input: a folder without URDFs, a bad scene name.
    bad = subprocess.run([sys.executable, "-m", "graspmap.sim", "clutter", tmp_path / "none", "--out", tmp_path / "x"],
                         capture_output=True, check=False, text=True)  # fmt: skip
    assert bad.returncode == 2 and "none" in bad.stderr, bad.stderr


def test_labelled_candidates_start_from_the_same_world(tmp_path):
    # A box held from above and one beside it, from one saved world: each candidate is
    # labelled as if it were the only attempt, and the world is put back after each.
    boxes(tmp_path)
    objs, _ = gc.read_folder(tmp_path)
    tall = objs[1]
    q = {"qx": 1.0, "qy": 0.0, "qz": 0.0, "qw": 0.0}
    w = world_with(tall, [0.15, 0.15, 0.04])
    top = w.centre(0)[2] + 0.04
    at = lambda x, z: {"px": x, "py": 0.15, "pz": z, **q, "p1x": x - 0.025, "p1y": 0.15, "p1z": 0.04,
                       "p2x": x + 0.025, "p2y": 0.15, "p2z": 0.04, "score": 1.0}  # fmt: skip
    grasps = [at(0.25, top + 0.03), at(0.15, top + 0.03), at(0.15, top + 0.03)]
    before = w.centre(0)
    rows = gc._label(w, grasps, {"round": 0, "attempt": 0, "view": "", "objects_left": 1})
    assert [r["outcome"] for r in rows] == ["empty", "success", "success"], rows
    assert [r["rank"] for r in rows] == [0, 1, 2] and rows[1]["lifted"] == "tall"
    # The contacts' midpoint at the box's centre: its nearest vertex is a corner, 5.1 cm away.
    assert all(r["target"] == "tall" for r in rows)
    assert rows[1]["target_distance_m"] == pytest.approx(0.0512, abs=0.002)
    assert rows[0]["target_distance_m"] > rows[1]["target_distance_m"]
    np.testing.assert_allclose(w.centre(0), before, atol=1e-9)
    # A run that labels its plans' first three grasps: the first is the attempt itself.
    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-m", "graspmap.sim", "clutter", tmp_path, "--scene", "packed", "--rounds", "1",
         "--objects", "2", "--plan-args", "--coarse 64,4 --rounds 1", "--candidates", "3", "--out", out],
        capture_output=True, check=False, text=True,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    with open(out / "attempts.csv", newline="") as f:
        attempts = list(csv.DictReader(f))
    with open(out / "candidates.csv", newline="") as f:
        labelled = list(csv.DictReader(f))
    assert list(labelled[0])[: len(gc.CANDIDATE_COLUMNS)] == list(gc.CANDIDATE_COLUMNS)
    assert {"px", "p_hold", "tip_depth"} <= set(labelled[0])
    first = {(r["round"], r["attempt"]): r for r in labelled if r["rank"] == "0"}
    assert len(first) == len(attempts) > 0
    for a in attempts:
        c = first[(a["round"], a["attempt"])]
        assert (c["outcome"], c["lifted"]) == (a["outcome"], a["lifted"]), (a, c)
        assert abs(float(c["px"]) - float(a["px"])) < 1e-5, (a, c)
    info = json.loads((out / "clutter.json").read_text())
    assert info["candidates"]["labelled"] == len(labelled) and info["settings"]["candidates"] == 3
