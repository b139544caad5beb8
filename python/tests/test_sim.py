"""Physics trials (SPEC §13) against closed forms: the friction cone, the force that holds a
weight, a sphere through its centre, blocked poses, a concave tray, and the files."""

import json
import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import graspmap

if os.environ.get("CI"):
    import mujoco  # noqa: F401  CI installs graspmap[sim]: a missing mujoco fails here
else:
    pytest.importorskip("mujoco")

from shapes import box, icosphere, prism, tray, write_obj

import graspmap.sim as gs
from graspmap.sim import mesh as gmesh
from graspmap.sim import model as gmodel

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("GRASPMAP_BIN", ROOT / "target" / "release" / "graspmap"))
MU = 0.5
# Approach from above (a = −z), closing along x: R = [c|b|a] is a half turn about x.
FROM_ABOVE = (1.0, 0.0, 0.0, 0.0)


def quat_xyzw(R):
    """The unit quaternion (x, y, z, w ≥ 0) of a rotation matrix."""
    w = math.sqrt(max(0.0, 1 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    return x, y, z, w


def equator_poses(distance, directions, rolls):
    """Poses about the origin, approaching along the equator: SPEC §3's frame and rolls."""
    out = []
    for k in range(directions):
        phi = 2 * math.pi * k / directions
        d = np.array([math.cos(phi), math.sin(phi), 0.0])
        a = -d
        e1 = np.cross(a, [0, 0, 1.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(a, e1)
        for m in range(rolls):
            psi = math.pi * m / rolls
            c = math.cos(psi) * e1 + math.sin(psi) * e2
            b = np.cross(a, c)
            out.append([*(distance * d), *quat_xyzw(np.column_stack([c, b, a]))])
    return np.array(out)


def wedge(alpha):
    """A prism narrowing towards the palm: its gripped faces make `alpha` with the closing
    line's normal plane, so the fingertips squeeze it out unless tan α ≤ μ."""
    top, height = 0.015, 0.03
    bottom = top + height * math.tan(alpha)
    return prism([(-bottom, 0), (bottom, 0), (top, height), (-top, height)], 0.015)


def fca_of(tmp_path, name, mesh, pose):
    """The scorer's FCA of `pose` on points sampled from `mesh`."""
    path = write_obj(tmp_path / f"{name}.obj", *mesh)
    cloud = graspmap.load(path, sample=20000)
    m = graspmap.Scorer(backend="cpu").score(cloud, np.array([pose]), mu=MU)
    assert m["status"][0] == "ok", m["status"][0]
    return float(m["fca"][0])


def outcome(t):
    return {k: t[k].tolist() for k in ("held", "stable", "blocked")}


def test_friction_cone_wedge(tmp_path):
    # Fingertips at z = 0.015, halfway up the wedge; the palm clears its top by 4.5 cm.
    pose = [0.0, 0.0, 0.075, *FROM_ABOVE]
    for delta, held in ((-5, 1), (5, 0)):
        alpha = math.atan(MU) + math.radians(delta)
        mesh = wedge(alpha)
        t = gs.simulate(mesh, np.array([pose]), mu=MU, mass=0.02, workers=1)
        assert t["blocked"][0] == 0
        assert t["held"][0] == held, (delta, outcome(t), t["slip"])
        fca = fca_of(tmp_path, f"wedge{delta}", mesh, pose)
        assert (fca > 0) == bool(held), (delta, fca)


def test_force_threshold_without_shake():
    # A 4 cm block pinched across x from above: friction 2 μ F against the weight m g.
    force, mesh = 5.0, box([-0.02, -0.02, 0.0], [0.02, 0.02, 0.04])
    poses = np.array([[0.0, 0.0, 0.07, *FROM_ABOVE]])
    for ratio, held in ((1.15, 1), (0.85, 0)):
        mass = 2 * MU * force / (ratio * 9.81)
        t = gs.simulate(mesh, poses, mu=MU, force=force, mass=mass, shake=False, workers=1)
        assert t["held"][0] == held, (ratio, outcome(t), t["slip"])
        assert t.info["settings"]["shake"] is False and t.info["protocol"]["shake_s"] == 0


@pytest.fixture(scope="module")
def sphere():
    return icosphere(0.03)


def test_sphere_through_its_centre(sphere):
    poses = equator_poses(0.035, 25, 4)
    t = gs.simulate(sphere, poses, mu=MU, workers=2)
    assert t.rows == 100
    share = float(np.mean((t["held"] == 1) & (t["stable"] == 1)))
    assert share >= 0.95, (share, t["slip"].max(), t["rotation"].max())
    assert t.info["counts"]["blocked"] == 0
    assert t.info["object"]["collision"] == "hull"
    # The mass is the density times the mesh's volume, which is close to the ball's.
    assert abs(t.info["settings"]["mass_kg"] / (500 * 4 / 3 * math.pi * 0.03**3) - 1) < 0.03


def test_an_open_gripper_that_touches_is_blocked(sphere):
    # The palm face 5 mm inside the ball, and a finger body through it.
    poses = np.array([[0.0, 0.0, 0.025, *FROM_ABOVE], [0.07, 0.0, 0.03, *FROM_ABOVE]])
    t = gs.simulate(sphere, poses, mu=MU, workers=1)
    assert t["blocked"].tolist() == [1, 1] and t["held"].tolist() == [0, 0]


@pytest.fixture(autouse=True)
def cache(tmp_path_factory, monkeypatch):
    """Each test keeps its decompositions in a folder of its own."""
    folder = tmp_path_factory.mktemp("cache")
    monkeypatch.setenv("GRASPMAP_CACHE", str(folder))
    return folder


def test_a_concave_tray_is_decomposed_and_walls_stop_fingers(cache, monkeypatch):
    mesh = tray(0.04, 0.035, 0.005, 0.04)
    gmesh._PARTS.clear()
    shape = gmesh.shape(mesh)
    # The parts are kept on disk: a new process reads them back without running CoACD.
    assert len(list(cache.glob("coacd-*.npz"))) == 1
    gmesh._PARTS.clear()
    import coacd

    monkeypatch.setattr(coacd, "run_coacd", lambda *a, **k: pytest.fail("decomposed again"))
    again = gmesh.shape(mesh)
    assert len(again.parts) == len(shape.parts)
    assert all(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
               for a, b in zip(again.parts, shape.parts))
    assert shape.collision == "decompose" and len(shape.parts) > 1, shape.info()
    # Fingers straddling the +x wall (5 mm thick) from above: one inside, one outside.
    poses = np.array([[0.0375, y, 0.07, *FROM_ABOVE] for y in (0.0, 0.015)])
    settings = gmodel.Settings(gripper=graspmap.gripper("jaw-100"), mu=MU, force=20.0, mass=0.05, shake=True)
    runner = gmodel.Runner(gmodel.build_xml(shape, settings), settings)
    for p in poses:
        r = runner.run(p[:3], p[3:])
        assert r["blocked"] == 0 and r["held"] == 1, r
        # Closed on the wall, not through it: the gap is the wall, less contact softness.
        assert 0.004 < r["gap_closed"] < 0.0055, r
    # The tray's hull has no room for the inner finger: the same poses are blocked.
    hull = gs.simulate(mesh, poses, mu=MU, mass=0.05, collision="hull", workers=1)
    assert hull["blocked"].tolist() == [1, 1]


def test_same_seed_same_bytes_for_any_workers(tmp_path, sphere):
    poses = equator_poses(0.035, 6, 2)
    a = gs.simulate(sphere, poses, mu=MU, workers=1, which="sample:8", seed=3)
    b = gs.simulate(sphere, poses, mu=MU, workers=2, which="sample:8", seed=3)
    assert a.rows == 8 and a.to_csv() == b.to_csv()
    a.write(tmp_path / "a")
    b.write(tmp_path / "b")
    assert (tmp_path / "a" / "trials.csv").read_bytes() == (tmp_path / "b" / "trials.csv").read_bytes()
    c = gs.simulate(sphere, poses, mu=MU, workers=1, which="sample:8", seed=4)
    assert c["pose"].tolist() != a["pose"].tolist()


def cli(*args, check=True):
    done = subprocess.run([str(a) for a in args], capture_output=True, check=False, text=True)
    if check:
        assert done.returncode == 0, done.stderr
    return done


def test_the_command_a_map_its_trials_and_validate(tmp_path, sphere):
    mesh = write_obj(tmp_path / "ball.obj", *sphere)
    cli(BIN, "map", mesh, "--directions", "24", "--rolls", "2", "--backend", "cpu",
        "--out", tmp_path / "m", "--quiet", "--no-render")
    out = tmp_path / "s"
    cli(sys.executable, "-m", "graspmap.sim", tmp_path / "m", "--poses", "all", "--out", out,
        "--workers", "2", "--quiet")
    rows = (out / "trials.csv").read_text().splitlines()
    header = rows[0].split(",")
    assert header[:15] == ["pose", "px", "py", "pz", "qx", "qy", "qz", "qw", "held", "stable",
                           "blocked", "slip", "rotation", "Q_B", "Q_S"], header
    assert "q_fs" in header and "fca" in header and "status" in header
    assert len(rows) == 1 + 48
    info = json.loads((out / "sim.json").read_text())
    m = graspmap.load_map(tmp_path / "m")
    assert info["settings"]["mu"] == m.info["mu"] and info["settings"]["force_n"] == 20.0
    assert info["counts"]["trials"] == 48 and info["mujoco"]
    # top:K:MEASURE takes the best K ok poses (lowest first for mu_min), ties by pose index.
    ok = np.flatnonzero(m["status"] == "ok")
    for measure, sign in (("q_fs", -1.0), ("mu_min", 1.0)):
        want = sorted(ok[np.lexsort((ok, sign * m[measure][ok].astype(np.float64)))][:3].tolist())
        t = gs.simulate(mesh, m, which=f"top:3:{measure}", workers=1)
        assert t["pose"].tolist() == want, measure
    assert set(info["measures"]) >= {"fca", "q_fs", "q_fsp", "sdl", "width"}
    # The empirical map: the map's columns and the outcome, drawn by `render`.
    emp = graspmap.load_map(out / "empirical")
    assert emp["held"].tolist() == [int(v) for v in np.loadtxt(out / "trials.csv", delimiter=",",
                                                                 skiprows=1, usecols=8)]
    assert emp["q_fs"].tolist() == m["q_fs"].tolist()
    cli(BIN, "render", out / "empirical", "--measure", "held", "--out", tmp_path / "held.png")
    assert (tmp_path / "held.png").stat().st_size > 0
    # Its page offers the outcomes beside the measures, held drawn first.
    cli(BIN, "view", out / "empirical", "--measure", "held", "--out", tmp_path / "held.html")
    page = (tmp_path / "held.html").read_text()
    meta = json.loads(page[page.index('id="meta">') + len('id="meta">'): page.index("</script>")])
    assert {"held", "stable", "q_fs", "fca"} <= set(meta["measures"]) and meta["measure"] == "held"
    done = cli(BIN, "compare", tmp_path / "m", out / "empirical", "--measure", "q_fs",
               "--measure-b", "held", "--out", tmp_path / "c")
    assert "48 poses compared on q_fs against held" in done.stdout, done.stdout
    assert json.loads((tmp_path / "c" / "comparison.json").read_text())["measure_b"] == "held"
    # `validate` rescoring the trials' poses gives the same figures as sim.json.
    cli(BIN, "validate", mesh, "--trials", out / "trials.csv", "--out", tmp_path / "v", "--backend", "cpu")
    v = json.loads((tmp_path / "v" / "validation.json").read_text())["outcomes"]
    assert v["executed_ok"] == info["counts"]["executed_ok"]
    assert v["random_ok"] == pytest.approx(info["random_ok"])
    for name in ("fca", "q_fs", "sdl", "mu_min"):
        assert v["held"][name]["auc"] == pytest.approx(info["measures"][name]["auc"]), name
        assert v["held"][name]["top"] == pytest.approx(info["measures"][name]["top"]), name


def test_bad_input_is_named_and_writes_nothing(tmp_path, sphere):
    poses = np.array([[0.0, 0.0, 0.07, *FROM_ABOVE]])
    v, f = sphere
    with pytest.raises(ValueError, match="not closed.*collision='hull'"):
        gs.simulate((v, f[:-1]), poses)
    # A tetrahedron's faces on four points of one plane: closed, and flat.
    flat = (np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0.02, 0.02, 0.0]]),
            np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]]))
    with pytest.raises(ValueError, match="zero volume"):
        gs.simulate(flat, poses)
    with pytest.raises(ValueError, match="mass must be"):
        gs.simulate(sphere, poses, mass=0)
    with pytest.raises(ValueError, match="force must be"):
        gs.simulate(sphere, poses, force=-1)
    with pytest.raises(ValueError, match="poses must be"):
        gs.simulate(sphere, np.zeros((3, 6)))
    with pytest.raises(ValueError, match="invalid poses selection"):
        gs.simulate(sphere, poses, which="best")
    # Through the command: a CSV that is not poses, a map whose gripper is unknown.
    mesh = write_obj(tmp_path / "ball.obj", v, f)
    (tmp_path / "notes.csv").write_text("a,b\n1,2\n")
    done = cli(sys.executable, "-m", "graspmap.sim", tmp_path / "notes.csv", "--mesh", mesh,
               "--out", tmp_path / "out", check=False)
    assert done.returncode == 2 and "not a map or a poses CSV" in done.stderr, done.stderr
    cli(BIN, "map", mesh, "--directions", "8", "--rolls", "1", "--backend", "cpu",
        "--out", tmp_path / "m", "--quiet", "--no-render")
    info = json.loads((tmp_path / "m" / "map.json").read_text())
    del info["gripper"]
    (tmp_path / "m" / "map.json").write_text(json.dumps(info))
    done = cli(sys.executable, "-m", "graspmap.sim", tmp_path / "m", "--out", tmp_path / "out", check=False)
    assert done.returncode == 2 and "gripper is unknown" in done.stderr, done.stderr
    open_mesh = write_obj(tmp_path / "open.obj", v, f[:-1])
    done = cli(sys.executable, "-m", "graspmap.sim", tmp_path / "m", "--mesh", open_mesh,
               "--gripper", "jaw-100", "--out", tmp_path / "out", check=False)
    assert done.returncode == 2 and "--collision hull" in done.stderr, done.stderr
    assert not (tmp_path / "out").exists()


def test_load_mesh_reads_what_the_cli_reads(tmp_path, sphere):
    path = write_obj(tmp_path / "ball.obj", *sphere)
    v, f = graspmap.load_mesh(path)
    assert v.shape == sphere[0].shape and f.tolist() == sphere[1].tolist()
    assert np.allclose(v, sphere[0], atol=1e-7)
    mm, _ = graspmap.load_mesh(path, units="mm")
    assert np.allclose(mm * 1000, v)
    (tmp_path / "pts.xyz").write_text("0 0 0\n1 0 0\n0 1 0\n")
    with pytest.raises(ValueError, match="no faces"):
        graspmap.load_mesh(tmp_path / "pts.xyz")
    g = graspmap.gripper("jaw-100")
    assert g["opening"] == 0.1 and g["force"] == 20.0
    (tmp_path / "g.toml").write_text(
        "opening = 0.08\nfinger_width = 0.02\nfinger_thickness = 0.01\nfinger_length = 0.05\n"
        "palm_depth = 0.03\npalm_width = 0.04\nforce = 35\n"
    )
    assert graspmap.gripper(str(tmp_path / "g.toml"))["force"] == 35.0


def test_a_mesh_split_at_its_edges_is_one_closed_surface():
    # Each face of a box with vertices of its own (as per-face normals or STL give).
    v, f = box([-0.02, -0.02, 0.0], [0.02, 0.02, 0.04])
    split_v = v[f.reshape(-1)]
    split_f = np.arange(len(split_v)).reshape(-1, 3)
    assert gmesh.open_edges(split_f) > 0
    s = gmesh.shape((split_v, split_f))
    assert s.closed and s.collision == "hull"
    assert s.volume == pytest.approx(0.04**3) and len(s.vertices) == 8
