"""Scenes from Python (SPEC §15): ``Scorer.plan`` gives what ``graspmap plan`` gives, and
one Scorer serves several threads at once."""

import csv
import json
import os
import pathlib
import subprocess
import threading

import numpy as np

import graspmap

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("GRASPMAP_BIN", ROOT / "target" / "release" / "graspmap"))


SCENE = (("apple", (-0.1, -0.05)), ("sphere", (0.02, -0.12)), ("box", (0.08, 0.06)))


def scene(tmp_path, objects=SCENE):
    """A 40 cm table every 5 mm and three generated objects on it (or `objects`), as a PLY
    with a camera."""
    pts, nrm = [], []
    g = np.stack(np.meshgrid(np.arange(80) * 0.005 - 0.2, np.arange(80) * 0.005 - 0.2), -1).reshape(-1, 2)
    pts.append(np.c_[g, np.zeros(len(g))])
    nrm.append(np.tile([0.0, 0.0, 1.0], (len(g), 1)))
    for name, at in objects:
        path = tmp_path / f"{name}.ply"
        points = os.environ.get("GRASPMAP_SCENE_POINTS", "4000")
        subprocess.run([BIN, "-q", "gen", name, "--points", points, "--out", path], check=True)
        c = graspmap.load(path)
        p = np.asarray(c.points)
        pts.append(p + [at[0], at[1], 0.003 - p[:, 2].min()])
        nrm.append(np.asarray(c.normals))
    P, N = np.vstack(pts), np.vstack(nrm)
    out = tmp_path / "scene.ply"
    with open(out, "w") as f:
        f.write("ply\nformat ascii 1.0\ncomment camera 0.3 0 0.6\n")
        f.write(f"element vertex {len(P)}\n")
        f.write("".join(f"property float {k}\n" for k in ("x", "y", "z", "nx", "ny", "nz")))
        f.write("end_header\n")
        f.writelines(" ".join(f"{v:.6f}" for v in (*a, *b)) + "\n" for a, b in zip(P, N))
    return out


def test_scorer_plan_is_the_cli_and_serves_four_threads(tmp_path):
    path = scene(tmp_path)
    scorer = graspmap.Scorer(backend="cpu")
    alone = scorer.plan(path, top=5)
    assert len(alone["object"]) == 5 and alone["note"] is None
    assert len(alone["objects"]) == 3 and alone["plane"] is not None
    assert set(alone["timings_s"]) >= {"segment", "coarse", "refine"}
    assert np.all(np.diff(alone["score"]) <= 0)
    subprocess.run([BIN, "-q", "plan", path, "--backend", "cpu", "--out", tmp_path / "p"], check=True)
    with open(tmp_path / "p" / "plan.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["object"]) for r in rows] == alone["object"].tolist()
    cli = np.array([[float(r[k]) for k in ("px", "py", "pz", "qx", "qy", "qz", "qw")] for r in rows])
    assert np.allclose(cli, alone["poses"], atol=1e-6)
    assert np.allclose([float(r["score"]) for r in rows], alone["score"], atol=1e-6)
    # Each object's assumed mass is plan.json's (SPEC §16: 500 kg/m³ of its hull and shadow).
    recorded = json.loads((tmp_path / "p" / "plan.json").read_text())["objects"]
    assert [o["mass_kg"] for o in alone["objects"]] == [o["mass_kg"] for o in recorded]
    assert all(o["mass_kg"] > 0 and "density" in o["mass_source"] for o in alone["objects"])
    # Four threads on one Scorer: each gets what a call alone gets.
    got = [None] * 4

    def call(i):
        got[i] = scorer.plan(path, top=5)

    threads = [threading.Thread(target=call, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for g in got:
        assert np.array_equal(g["poses"], alone["poses"]) and np.array_equal(g["object"], alone["object"])


def test_scorer_plan_camera_is_the_cli_camera(tmp_path):
    # camera= applies occlusion as --camera does: from the file's camera, or a position.
    path = scene(tmp_path)
    scorer = graspmap.Scorer(backend="cpu")
    for camera, flag in (("file", "file"), ((0.3, 0.0, 0.6), "0.3,0,0.6")):
        got = scorer.plan(path, camera=camera, top=5)
        out = tmp_path / f"p_{flag}"
        subprocess.run([BIN, "-q", "plan", path, "--camera", flag, "--backend", "cpu", "--out", out],
                       check=True)
        with open(out / "plan.csv") as f:
            rows = list(csv.DictReader(f))
        cli = np.array([[float(r[k]) for k in ("px", "py", "pz", "qx", "qy", "qz", "qw")] for r in rows])
        assert np.allclose(cli, got["poses"], atol=1e-6)
    # Occlusion alone (no completion of the unseen side) keeps fewer poses ok.
    seen = scorer.plan(path, camera="file", top=5, complete="none")
    blind = scorer.plan(path, top=5)
    assert sum(o["ok"] for o in seen["objects"]) < sum(o["ok"] for o in blind["objects"]), \
        "occlusion leaves fewer poses ok"


def test_plan_completes_the_unseen_side_by_default_and_python_says_so(tmp_path):
    # SPEC §10's completion: plan completes each object on the table it finds (auto); the
    # dict says which grasps hold a predicted point, as plan.csv does; complete="none" turns
    # it off; a bad method gets the library's message.
    path = scene(tmp_path)
    scorer = graspmap.Scorer(backend="cpu")
    done = scorer.plan(path, camera="file", top=5, completed_out=tmp_path / "completed.ply")
    assert done["predicted"].dtype == bool and len(done["predicted"]) == len(done["object"])
    assert any(o["predicted_points"] > 0 for o in done["objects"])
    assert {o["complete"] for o in done["objects"]} <= {"none", "box", "cylinder", "prism", "symmetry"}
    # What was tried, per object: the method used is the accepted candidate nearest the
    # points; one not taken says why; an object completed by nothing says why too.
    for o in done["objects"]:
        taken = [c for c in o["complete_candidates"] if c["accepted"]]
        assert all(c["note"] for c in o["complete_candidates"] if not c["accepted"])
        if o["complete"] == "none":
            assert not taken and o["complete_note"], o
        else:
            assert min(taken, key=lambda c: c["residual"])["method"] == o["complete"], o
            assert o["complete_note"] is None
    off = scorer.plan(path, camera="file", top=5, complete="none")
    assert not off["predicted"].any() and all(o["predicted_points"] == 0 for o in off["objects"])
    assert all(o["complete_candidates"] == [] for o in off["objects"])
    subprocess.run([BIN, "-q", "plan", path, "--camera", "file", "--backend", "cpu", "--out", tmp_path / "c",
                    "--completed-out", tmp_path / "cli.ply"], check=True)  # fmt: skip
    cli = json.loads((tmp_path / "c" / "plan.json").read_text())["objects"]
    assert [o["complete_candidates"] for o in cli] == [o["complete_candidates"] for o in done["objects"]]
    assert [o["complete_note"] for o in cli] == [o["complete_note"] for o in done["objects"]]
    with open(tmp_path / "c" / "plan.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["predicted"] == "1" for r in rows] == done["predicted"].tolist()
    # completed_out: every object's seen and predicted points, as the CLI writes them.
    written = (tmp_path / "completed.ply").read_bytes()
    assert written == (tmp_path / "cli.ply").read_bytes()
    count = sum(o["points"] + o["predicted_points"] for o in done["objects"])
    assert f"element vertex {count}\n".encode() in written[:2000]
    try:
        scorer.plan(path, camera="file", complete="sphere")
        raise AssertionError("an unknown method is refused")
    except ValueError as e:
        assert "complete" in str(e) and "auto" in str(e)


def test_plan_refuses_bad_clearances_and_output_files_from_python_and_the_cli(tmp_path):
    # plan's clearances are lengths from 0 to 5 cm: the library names the one out of range,
    # for Python and the CLI alike, before anything is written; so are the files it cannot
    # write.
    path = scene(tmp_path)
    scorer = graspmap.Scorer(backend="cpu")
    for name, value in (("clearance", -0.001), ("table_clearance", 0.06), ("table_clearance", float("nan"))):
        try:
            scorer.plan(path, camera="file", **{name: value})
            raise AssertionError(f"{name}={value} is refused")
        except ValueError as e:
            assert name in str(e) and "0.05" in str(e), str(e)
    for value, measure, said in ((-1.0, "p_hold", "support"), (0.5, "fca", "p_hold")):
        try:
            scorer.plan(path, camera="file", support=value, measure=measure)
            raise AssertionError(f"support={value} with {measure} is refused")
        except ValueError as e:
            assert said in str(e), str(e)
    for name, file in (("completed_out", "c.xyz"), ("normals_out", "n.obj")):
        try:
            scorer.plan(path, camera="file", **{name: tmp_path / file})
            raise AssertionError(f"{name}={file} is refused")
        except ValueError as e:
            assert ".ply" in str(e), str(e)
        assert not (tmp_path / file).exists()
    out = tmp_path / "refused"
    done = subprocess.run([BIN, "plan", path, "--camera", "file", "--backend", "cpu", "--table-clearance=-0.001",
                           "--out", out], capture_output=True, check=False, text=True)  # fmt: skip
    assert done.returncode != 0 and "--table-clearance" in done.stderr and "0.05" in done.stderr, done.stderr
    assert not out.exists()


def test_plan_support_ranks_as_the_cli_does(tmp_path):
    # support weighs each grasp's ok neighbours against p_hold's logit: Python's grasps are
    # the CLI's, and with a heavy weight they differ from p_hold's own order on this view.
    path = scene(tmp_path)
    scorer = graspmap.Scorer(backend="cpu")
    heavy = scorer.plan(path, camera="file", support=3.0)
    plain = scorer.plan(path, camera="file")
    subprocess.run([BIN, "-q", "plan", path, "--camera", "file", "--backend", "cpu", "--support", "3",
                    "--out", tmp_path / "cli"], check=True)  # fmt: skip
    with open(tmp_path / "cli" / "plan.csv") as f:
        rows = list(csv.DictReader(f))
    cli = np.array([[float(r[c]) for c in ("px", "py", "pz", "qx", "qy", "qz", "qw")] for r in rows])
    assert np.allclose(heavy["poses"], cli, atol=1e-6)
    assert json.loads((tmp_path / "cli" / "plan.json").read_text())["support"] == 3.0
    assert heavy["poses"].shape == plain["poses"].shape
    assert not np.allclose(heavy["poses"], plain["poses"]), "the neighbours changed nothing"


def test_plan_takes_the_centre_of_mass_of_the_object_nearest_to_it(tmp_path):
    # `com` is one object's centre of mass: Python's plan takes it for a view's only object,
    # as the CLI does (tests/scenes.rs), and in a view of three for the nearest one alone.
    scorer = graspmap.Scorer(backend="cpu")
    one = scene(tmp_path, objects=SCENE[2:])
    estimated = scorer.plan(one, camera="file")["objects"][0]
    com = np.asarray(estimated["centre"]) + [0.01, 0.0, -0.005]
    given = scorer.plan(one, camera="file", com=com.tolist())["objects"][0]
    assert np.allclose(given["centre"], com, atol=1e-6), (given["centre"], com)
    assert abs(given["mass_kg"] / estimated["mass_kg"] - 1) < 1e-6
    three = scene(tmp_path / "three")
    before = [o["centre"] for o in scorer.plan(three, camera="file")["objects"]]
    com = np.asarray(before[1]) + [0.003, -0.002, 0.002]
    after = [o["centre"] for o in scorer.plan(three, camera="file", com=com.tolist())["objects"]]
    assert np.allclose(after[1], com, atol=1e-6)
    assert np.allclose([after[0], after[2]], [before[0], before[2]], atol=1e-6)


def test_a_clouds_pending_normals_plan_as_the_files_read_whole(tmp_path):
    # A view of points only: `graspmap.load` leaves its normals pending and `Scorer.plan`
    # estimates its objects' alone; planned from the path, the view is read with all of them.
    with_normals = scene(tmp_path)
    lines = with_normals.read_text().splitlines()
    body = lines.index("end_header") + 1
    header = [h for h in lines[:body] if not h.startswith("property float n")]
    view = tmp_path / "points.ply"
    view.write_text("\n".join(header + [" ".join(r.split()[:3]) for r in lines[body:]]) + "\n")
    scorer = graspmap.Scorer(backend="cpu")
    cloud = graspmap.load(view)
    held = scorer.plan(cloud, camera="file", top=5)
    read = scorer.plan(view, camera="file", top=5)
    assert len(held["object"]) == 5
    assert np.array_equal(held["poses"], read["poses"]) and np.array_equal(held["score"], read["score"])
    normals = np.asarray(cloud.normals)
    assert normals.shape == (len(cloud), 3) and np.allclose(np.linalg.norm(normals, axis=1), 1, atol=1e-5)
