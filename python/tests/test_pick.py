"""Pick trials (SPEC §13, "Pick trials"): objects on a table, seen, planned and the planned
grasps executed — against what must happen physically, and the files."""

import csv
import io
import json
import math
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

from shapes import box, write_obj
from test_sim import quat_xyzw

import graspmap.sim as gs
from graspmap.sim import picks as gpick

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("GRASPMAP_BIN", ROOT / "target" / "release" / "graspmap"))
MU = 0.5


@pytest.fixture(autouse=True)
def graspmap_bin(monkeypatch, tmp_path_factory):
    monkeypatch.setenv("GRASPMAP_BIN", str(BIN))
    monkeypatch.setenv("GRASPMAP_CACHE", str(tmp_path_factory.mktemp("cache")))


def frame(a, c, origin):
    """A pose (px..qw) of approach `a` and closing axis `c` at `origin` (SPEC §2)."""
    a, c = np.asarray(a, float), np.asarray(c, float)
    return [*origin, *quat_xyzw(np.column_stack([c, np.cross(a, c), a]))]


# A block of wood's size and weight (8 × 8 × 20 cm, 0.7 kg) standing on the table.
BLOCK = box([-0.04, -0.04, 0.0], [0.04, 0.04, 0.2])


def test_a_block_held_across_its_middle_and_dropped_by_its_top_3_mm():
    # From the side, the fingers across the middle (the centre of mass on the contact line);
    # from above, the fingertips 3 mm down its sides: the shake swings it about the contact
    # line, which only the pads' torsional friction resists.
    side = frame((-1, 0, 0), (0, 1, 0), (0.04 + 0.06 - 0.05, 0.0, 0.1))
    pinch = frame((0, 0, -1), (1, 0, 0), (0.0, 0.0, 0.2 + 0.06 - 0.003))
    t = gs.simulate(BLOCK, np.array([side, pinch]), mu=MU, mass=0.7, workers=1, table=0.0)
    assert t["blocked"].tolist() == [0, 0]
    assert t["held"].tolist() == [1, 0], (t["slip"], t["rotation"])
    assert t["slip"][0] < 0.005 and t["slip"][1] > 0.02
    assert t.info["settings"]["table"] == 0.0 and t.info["protocol"]["settle_s"] == 0.5


def test_a_finger_in_the_table_is_blocked_and_a_cube_settles_where_placed():
    cube = box([-0.025, -0.025, 0.0], [0.025, 0.025, 0.05])
    # The palm 6 mm over the cube, the fingertips 4 mm into the table beside it.
    into_table = frame((0, 0, -1), (1, 0, 0), (0.0, 0.0, 0.06 - 0.004))
    above = frame((0, 0, -1), (1, 0, 0), (0.0, 0.0, 0.05 + 0.06 - 0.03))
    t = gs.simulate(cube, np.array([into_table, above]), mu=MU, mass=0.2, workers=1, table=0.0)
    assert t["blocked"].tolist() == [1, 0] and t["held"].tolist() == [0, 1]
    # Floating, the same pose is not blocked (nothing but the table is under the fingers).
    assert gs.simulate(cube, np.array([into_table]), mu=MU, mass=0.2, workers=1)["blocked"][0] == 0
    p, q = t.info["settled"]["position"], t.info["settled"]["quaternion_wxyz"]
    assert np.linalg.norm(p) < 0.001, p
    assert abs(q[0]) > 1 - 1e-6, q
    with pytest.raises(ValueError, match="below the table"):
        gs.simulate(cube, np.array([above]), mu=MU, mass=0.2, table=0.01)


def test_pick_a_box_the_rows_and_the_figures(tmp_path):
    mesh = write_obj(tmp_path / "box.obj", *box([-0.02, -0.02, 0.0], [0.02, 0.02, 0.08]))
    p = gs.pick([mesh], cameras=2, top=3, mass=0.1, workers=1)
    assert p.rows == 6
    assert list(p["rank"]) == [1, 2, 3, 1, 2, 3] and list(p["camera"]) == [0, 0, 0, 1, 1, 1]
    assert set(p["outcome"]) <= set(gpick.OUTCOMES)
    # Two cameras at 0.55 m and 35° about the box's centre, half a turn apart.
    centre = np.array([0.0, 0.0, 0.04])
    cams = np.stack([p["cx"], p["cy"], p["cz"]], axis=1)[::3]
    assert np.allclose(np.linalg.norm(cams - centre, axis=1), 0.55, atol=1e-5)
    assert np.allclose(np.degrees(np.arcsin((cams[:, 2] - 0.04) / 0.55)), 35, atol=1e-3)
    assert np.allclose(cams[0, :2], -cams[1, :2], atol=1e-5)
    # The box stands where it was placed: its centroid over the table's centre, on the table.
    assert np.allclose(np.c_[p["ox"], p["oy"], p["oz"]], 0, atol=1e-3)
    # The figures are those of the rows.
    t = p.info["total"]
    first = p["outcome"][p["rank"] == 1]
    assert t["views"] == 2 and t["top1_held_rate"] == pytest.approx(np.mean(first == "held"))
    within = [np.any(p["outcome"][(p["camera"] == c)] == "held") for c in (0, 1)]
    assert t["held_within_top5"] == pytest.approx(np.mean(within))
    assert p.info["masses_kg"] == {os.fspath(mesh): 0.1}
    # A held grasp is one the fingers hold: its trial again, alone, gives the same outcome.
    held = np.flatnonzero(p["outcome"] == "held")
    assert len(held) > 0
    poses = np.stack([p[c][held[:1]] for c in gs.POSE_COLUMNS], axis=1)
    v, f = box([-0.02, -0.02, 0.0], [0.02, 0.02, 0.08])
    again = gs.simulate((v, f), poses, mu=MU, mass=0.1, workers=1, table=0.0)
    assert again["held"][0] == 1


def without_plan_ms(text):
    rows = list(csv.reader(io.StringIO(text)))
    k = rows[0].index("plan_ms")
    return [r[:k] + r[k + 1:] for r in rows]


def test_the_same_picks_for_one_and_two_workers(tmp_path):
    a = write_obj(tmp_path / "a.obj", *box([-0.02, -0.03, 0.0], [0.02, 0.03, 0.06]))
    b = write_obj(tmp_path / "b.obj", *box([-0.025, -0.025, 0.0], [0.025, 0.025, 0.04]))
    one = gs.pick([a, b], cameras=2, top=2, noise="kinect", mass=0.15, workers=1)
    two = gs.pick([a, b], cameras=2, top=2, noise="kinect", mass=0.15, workers=2)
    # Every column but the measured planning time.
    assert without_plan_ms(one.to_csv()) == without_plan_ms(two.to_csv())
    # The second object's cameras are turned by the golden ratio's share of their spacing.
    az = np.degrees(np.arctan2(one["cy"], one["cx"]))[one["rank"] == 1]
    assert az[0] == pytest.approx(0, abs=1e-4) and az[2] == pytest.approx(180 * 0.6180339887, abs=1e-3)


def test_a_scene_judges_each_grasp_on_its_object(tmp_path):
    # Two equal boxes; one too heavy for the grip (5 kg against 2 μ F = 20 N).
    for name in ("light", "heavy"):
        write_obj(tmp_path / f"{name}.obj", *box([-0.02, -0.02, 0.0], [0.02, 0.02, 0.08]))
    (tmp_path / "scene.toml").write_text(
        '[table]\nheight = 0.0\nsize = [1.0, 1.0]\n\n'
        '[[object]]\nmesh = "light.obj"\nposition = [-0.08, 0.0, 0.0]\n\n'
        '[[object]]\nmesh = "heavy.obj"\nposition = [0.08, 0.0, 0.0]\nrpy = [0, 0, 30]\n'
    )
    (tmp_path / "masses.csv").write_text("object,mass_kg\nlight,0.1\nheavy,5\n")
    p = gs.pick(scene=tmp_path / "scene.toml", cameras=3, masses=tmp_path / "masses.csv", workers=1)
    executed = p["outcome"] != "none"
    objs = set(p["object"][executed])
    assert objs == {"light.obj", "heavy.obj"}, objs
    # Each row names the object nearest its closing region, in that object's settled pose.
    for i in np.flatnonzero(executed):
        q = [p["qx"][i], p["qy"][i], p["qz"][i], p["qw"][i]]
        r = gpick._rotation(gs.model.quat_wxyz(np.array(q)))
        centre = np.array([p["px"][i], p["py"][i], p["pz"][i]]) + r[:, 2] * 0.03
        near = "light.obj" if np.linalg.norm(centre[:2] - (-0.08, 0)) < np.linalg.norm(centre[:2] - (0.08, 0)) else "heavy.obj"
        assert p["object"][i] == near
        assert p["ox"][i] == pytest.approx(-0.08 if near == "light.obj" else 0.08, abs=1e-3)
    assert not np.any(p["outcome"][p["object"] == "heavy.obj"] == "held")
    assert np.any(p["outcome"][p["object"] == "light.obj"] == "held")
    assert p.info["scenes"][os.fspath(tmp_path / "scene.toml")]["objects"][1]["mass_kg"] == 5


def cli(*args, check=True):
    done = subprocess.run([str(a) for a in args], capture_output=True, check=False, text=True)
    if check:
        assert done.returncode == 0, done.stderr
    return done


def test_the_command_whole_objects_and_bad_input(tmp_path):
    mesh = write_obj(tmp_path / "box.obj", *box([-0.02, -0.02, 0.0], [0.02, 0.02, 0.08]))
    out = tmp_path / "out"
    done = cli(sys.executable, "-m", "graspmap.sim", "pick", mesh, "--whole", "--top", "2",
               "--plan-args", "--coarse 64,4 --rounds 1", "--out", out)
    assert "views: first grasp held" in done.stdout, done.stdout
    rows = list(csv.DictReader((out / "picks.csv").open()))
    assert list(rows[0]) == [*gpick.PICK_COLUMNS, *gpick.PLAN_COLUMNS]
    assert [r["camera"] for r in rows] == ["-1", "-1"] and rows[0]["cx"] == ""
    info = json.loads((out / "pick.json").read_text())
    assert info["settings"]["whole"] is True and info["settings"]["plan_args"] == ["--coarse", "64,4", "--rounds", "1"]
    assert info["command"].startswith("graspmap-sim pick")
    assert info["masses_kg"][os.fspath(mesh)] == pytest.approx(500 * 0.04 * 0.04 * 0.08)

    bad = tmp_path / "bad"

    def refused(*args, match):
        done = cli(sys.executable, "-m", "graspmap.sim", "pick", *args, "--out", bad, check=False)
        assert done.returncode == 2, done.stderr
        assert match in done.stderr, done.stderr
        assert not bad.exists()

    v, f = box([-0.02, -0.02, 0.0], [0.02, 0.02, 0.08])
    refused(write_obj(tmp_path / "open.obj", v, f[:-1]), match="not closed")
    (tmp_path / "masses.csv").write_text("object,mass_kg\nother,0.2\n")
    refused(mesh, "--masses", tmp_path / "masses.csv", match="'box' is not in")
    (tmp_path / "broken.csv").write_text("object,mass_kg\nbox,heavy\n")
    refused(mesh, "--masses", tmp_path / "broken.csv", match="line 2: mass_kg")
    refused(mesh, "--camera", "0.5,0,-0.1", match="below the table")
    refused(mesh, "--camera", "0.005,0,0.04", match="inside the object")
    refused(mesh, "--plan-args", "--no-such-flag 3", match="--no-such-flag")
    refused(mesh, "--top", "0", match="top must be")
    refused(mesh, "--noise", "loud", match="noise must be")
    refused(mesh, "--tell", "mass,weight", match="tell: 'weight' is not one of mass, com")
    refused(mesh, "--tell", "com", "--plan-args", "--com 0,0,0.04", match="plan_args gives --com too")
    # With --density the object missing from the table gets density × volume.
    ok = gs.pick([mesh], camera=[(0.5, 0.0, 0.3)], top=1, masses=tmp_path / "masses.csv",
                 density=800, workers=1)
    assert ok.info["masses_kg"][os.fspath(mesh)] == pytest.approx(800 * 0.04 * 0.04 * 0.08)
    assert ok.info["objects"][os.fspath(mesh)]["objects"][0]["mass_source"].startswith("density")
    assert math.isclose(ok["cx"][0], 0.5) and ok["camera"][0] == 0


def test_plan_is_told_the_true_mass_and_centre_of_mass(tmp_path):
    # A box whose mass (0.3 kg) is not 500 kg/m³ of its volume (0.064 kg), seen from one side.
    mesh = write_obj(tmp_path / "box.obj", *box([-0.02, -0.02, 0.0], [0.02, 0.02, 0.08]))
    kw = {"camera": [(0.45, 0.1, 0.3)], "top": 3, "mass": 0.3, "workers": 1}
    guessed = gs.pick([mesh], **kw)
    told = gs.pick([mesh], tell="mass,com", **kw)
    assert told.info["settings"]["tell"] == ["mass", "com"]
    ok = told["outcome"] != "none"
    assert ok.any()
    # grip_ratio = 2 μ F / (m g) with the true mass; plan's own guess is the hull's 500 kg/m³.
    force = told.info["settings"]["force"]
    assert np.allclose(told["grip_ratio"][ok], 2 * MU * force / (0.3 * 9.81), rtol=1e-4)
    assert not np.allclose(guessed["grip_ratio"][guessed["outcome"] != "none"], 2 * MU * force / (0.3 * 9.81), rtol=0.05)
    # tau_g = |((c_m − c̄) × ĝ) · u| about the settled centre of mass (the box's centroid
    # where it rests); plan's own guess (the completed view's hull) is a little off it.
    def lever(p):
        ok = p["outcome"] != "none"
        com = np.array([p["ox"][0], p["oy"][0], p["oz"][0]]) + [0.0, 0.0, 0.04]
        p1 = np.stack([p[c] for c in ("p1x", "p1y", "p1z")], axis=1)[ok]
        p2 = np.stack([p[c] for c in ("p2x", "p2y", "p2z")], axis=1)[ok]
        u = (p2 - p1) / np.linalg.norm(p2 - p1, axis=1, keepdims=True)
        return p["tau_g"][ok], np.abs(np.einsum("ij,ij->i", np.cross(com - 0.5 * (p1 + p2), [0.0, 0.0, -1.0]), u))

    assert np.allclose(*lever(told), atol=2e-5), lever(told)
    assert not np.allclose(*lever(guessed), atol=2e-5), lever(guessed)
    with pytest.raises(ValueError, match="'weight' is not one of mass, com"):
        gs.pick([mesh], tell="weight", **kw)
    with pytest.raises(ValueError, match="plan_args gives --mass too"):
        gs.pick([mesh], tell="mass", plan_args="--mass 0.2", **kw)
    (tmp_path / "scene.toml").write_text('[table]\nheight = 0.0\n\n[[object]]\nmesh = "box.obj"\nposition = [0, 0, 0]\n')
    with pytest.raises(ValueError, match="only for objects alone"):
        gs.pick(scene=tmp_path / "scene.toml", tell="com", camera=[(0.45, 0.1, 0.3)], workers=1)


def test_pictures_of_every_row_that_did_not_hold(tmp_path):
    # A heavy block (3 kg for 20 N a finger: its grasps drop) and a light one (held), from
    # one camera: a picture for each row that did not hold, named by its row, none else.
    heavy = write_obj(tmp_path / "heavy.obj", *box([-0.02, -0.02, 0.0], [0.02, 0.02, 0.08]))
    out = tmp_path / "out"
    cli(sys.executable, "-m", "graspmap.sim", "pick", heavy, "--camera", "0.4,0,0.3", "--top", "3",
        "--mass", "3", "--plan-args", "--coarse 64,4 --rounds 1", "--pictures", "--quiet", "--out", out)  # fmt: skip
    rows = list(csv.DictReader((out / "picks.csv").open()))
    failed = {f"{i}.png" for i, r in enumerate(rows) if r["outcome"] != "held"}
    assert failed, [r["outcome"] for r in rows]
    assert {p.name for p in (out / "pictures").iterdir()} == failed
    png = (out / "pictures" / min(failed)).read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    # Two pictures side by side: the planned grasp on the view, and the scene after.
    width, height = int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")
    assert (width, height) == (2048, 768)
