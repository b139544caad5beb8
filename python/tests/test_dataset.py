"""Physics-labelled datasets (issue 31, graspmap.sim.dataset): the files read back by
ACRONYM's key names, the transforms against an independent rotation of each pose, the
labels against graspmap.sim.simulate of the same poses, both outcomes, the same bytes for
any number of workers, for shards merged, after a killed run and through Ray, Parquet, and
bad input with nothing written."""

import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

if os.environ.get("CI"):
    import h5py  # CI installs graspmap[sim]: a missing h5py or mujoco fails here
    import mujoco  # noqa: F401
else:
    pytest.importorskip("mujoco")
    h5py = pytest.importorskip("h5py")

from shapes import box, icosphere, write_obj

import graspmap
import graspmap.sim as gs
from graspmap.sim import datasets

#: Small runs: a coarse map and few grasps per object (the full sizes are benchmarks).
SMALL = {"grasps": 40, "directions": 256, "rolls": 4, "seed": 3}


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    d = tmp_path_factory.mktemp("meshes")
    write_obj(d / "brick.obj", *box((-0.025, -0.035, 0.0), (0.025, 0.035, 0.09)))
    v, f = icosphere(0.035, 2)
    write_obj(d / "ball.obj", v + [0.0, 0.0, 0.035], f)
    write_obj(d / "slab.obj", *box((-0.04, -0.03, 0.0), (0.04, 0.03, 0.03)))
    return d


@pytest.fixture(scope="module")
def plain(meshes, tmp_path_factory):
    """The reference run: two objects, one worker."""
    out = tmp_path_factory.mktemp("plain")
    info = gs.dataset([meshes / "brick.obj", meshes / "ball.obj"], out, workers=1, **SMALL)
    return out, info


def files(folder):
    return {p.name: p.read_bytes() for p in sorted(pathlib.Path(folder).glob("*.h5"))}


def rotate(q, v):
    """v turned by the unit quaternion q = (x, y, z, w): v + 2w(u×v) + 2u×(u×v)."""
    u, w = np.asarray(q[:3]), q[3]
    return v + 2 * w * np.cross(u, v) + 2 * np.cross(u, np.cross(u, v))


def test_acronym_keys_transforms_and_object(plain, meshes):
    out, _info = plain
    assert sorted(files(out)) == ["ball.h5", "brick.h5"]
    with h5py.File(out / "brick.h5", "r") as f:
        # ACRONYM's loader (acronym_tools.load_grasps / load_mesh) reads these keys.
        T = np.array(f["grasps/transforms"])
        success = np.array(f["grasps/qualities/flex/object_in_gripper"])
        assert T.shape == (40, 4, 4) and success.shape == (40,)
        assert f["object/file"][()].decode() == os.fspath(meshes / "brick.obj")
        assert f["object/scale"][()] == 1.0
        # The box's closed forms (its vertices read as float32): volume, density 500 ×
        # volume, its centre.
        assert f["object/volume"][()] == pytest.approx(0.05 * 0.07 * 0.09, rel=1e-6)
        assert f["object/mass"][()] == pytest.approx(500 * 0.05 * 0.07 * 0.09, rel=1e-6)
        assert f["object/density"][()] == pytest.approx(500, rel=1e-9)
        assert np.allclose(f["object/com"][()], [0, 0, 0.045], atol=1e-7)
        assert f["object/friction"][()] == 0.5
        assert f["gripper/type"][()].decode() == "jaw-100"
        toml = f["gripper/configuration"][()].decode()
        poses = np.array(f["grasps/graspmap/poses"])
        held = np.array(f["grasps/qualities/mujoco/held"])
        status = np.array(f["grasps/graspmap/status"]).astype(str)
        p_hold = np.array(f["grasps/graspmap/p_hold"])
    assert (success == held).all()
    # The gripper's TOML reads back as the same gripper.
    (out / "g.toml").write_text(toml)
    assert graspmap.gripper(os.fspath(out / "g.toml")) == graspmap.gripper("jaw-100")
    # transforms = pose × one fixed offset: the rotation is the pose's, and the origin lies
    # palm_depth (0.03 m, the back of jaw-100's palm) behind SPEC §2's origin along the
    # approach.
    for t, p in zip(T, poses):
        for axis in range(3):
            e = np.eye(3)[axis]
            assert np.allclose(t[:3, axis], rotate(p[3:], e), atol=1e-12)
        assert np.allclose(t[:3, 3], p[:3] - 0.03 * rotate(p[3:], np.eye(3)[2]), atol=1e-12)
        assert np.array_equal(t[3], [0, 0, 0, 1])
    # Every map column is there, by the scorer: ok poses have p_hold, the others 0.
    assert set(status) <= {"ok", "collision", "empty", "degenerate"}
    assert (p_hold[status != "ok"] == 0).all() and (p_hold[status == "ok"] > 0).any()


def test_offsets_per_gripper(tmp_path):
    assert datasets.mount_offset("franka-hand")[2, 3] == -0.07
    assert datasets._gripper_type("franka-hand") == "franka_panda"
    assert datasets.mount_offset("jaw-100")[2, 3] == pytest.approx(-0.03)
    # A gripper file: the back face of its palm boxes, a turned box by its corners.
    g = tmp_path / "tilted.toml"
    g.write_text(
        "[pad]\nopening = 0.08\nwidth = 0.02\nlength = 0.04\nz0 = 0.0\n"
        "[[palm]]\ncenter = [0.0, 0.0, -0.02]\nsize = [0.12, 0.04, 0.04]\nrpy = [90.0, 0.0, 0.0]\n"
        "[[finger]]\ncenter = [0.045, 0.0, 0.02]\nsize = [0.01, 0.02, 0.04]\n"
    )
    # Turned 90° about x, the box's 0.04 y-extent becomes its z-extent: back face at −0.04.
    assert datasets.mount_offset(os.fspath(g))[2, 3] == pytest.approx(-0.04)


def test_labels_are_the_trials_of_those_poses(plain, meshes):
    out, _ = plain
    with h5py.File(out / "brick.h5", "r") as f:
        poses = np.array(f["grasps/graspmap/poses"])
        labels = {k: np.array(f[f"grasps/qualities/mujoco/{k}"]) for k in ("held", "stable", "blocked", "slip")}
        source = np.array(f["grasps/graspmap/source"]).astype(str)
        mass = f["object/mass"][()]
    t = gs.simulate(meshes / "brick.obj", poses, gripper="jaw-100", mu=0.5, mass=mass, which="all", workers=1)
    for k in ("held", "stable", "blocked"):
        assert np.array_equal(t[k], labels[k]), k
    assert np.allclose(t["slip"], labels["slip"])
    # Both outcomes where the object can be dropped, and every part of the mix.
    assert 0 < labels["held"].sum() < len(poses)
    counts = {s: int((source == s).sum()) for s in datasets.MIX}
    assert counts == {"top": 8, "ok": 12, "perturbed": 12, "outside": 8}


def test_same_bytes_for_workers_and_shards(plain, meshes, tmp_path):
    out, _info = plain
    two = tmp_path / "two"
    gs.dataset([meshes / "ball.obj", meshes / "brick.obj"], two, workers=2, **SMALL)
    assert files(two) == files(out)
    merged = tmp_path / "merged"
    both = [meshes / "brick.obj", meshes / "ball.obj"]
    for k in (1, 2):
        part = gs.dataset(both, merged, shard=f"{k}/2", workers=1, **SMALL)
        assert part["shard"] == {"index": k, "count": 2} and part["counts"]["done"] == 1
        assert (merged / f"dataset.{k}-of-2.json").is_file()
    # The sorted list is ball, brick: shard 1/2 takes ball, 2/2 brick.
    assert list(json.loads((merged / "dataset.1-of-2.json").read_text())["objects"]) == ["ball"]
    assert files(merged) == files(out)
    # A rerun skips what is finished; another seed is another file.
    again = gs.dataset([meshes / "ball.obj", meshes / "brick.obj"], out, workers=1, **SMALL)
    assert again["counts"]["skipped"] == 2 and again["counts"]["done"] == 0
    other = gs.dataset(meshes / "ball.obj", tmp_path / "other", workers=1, **{**SMALL, "seed": 4})
    assert other["counts"]["done"] == 1
    assert (tmp_path / "other" / "ball.h5").read_bytes() != (out / "ball.h5").read_bytes()


def test_resume_after_a_killed_run(plain, meshes, tmp_path):
    out, _ = plain
    folder = tmp_path / "killed"
    args = [sys.executable, "-m", "graspmap.sim", "dataset", os.fspath(meshes), "--out", os.fspath(folder),
            "--grasps", "40", "--directions", "256", "--rolls", "4", "--seed", "3", "--workers", "1", "--quiet"]  # fmt: skip
    proc = subprocess.Popen(args, start_new_session=True, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and not list(folder.glob("*.h5")):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    written = sorted(p.name for p in folder.glob("*.h5"))
    assert 1 <= len(written) < 3 and not (folder / "dataset.json").exists()
    for name in written:  # whole, or not there at all
        with h5py.File(folder / name, "r") as f:
            assert f["grasps/transforms"].shape == (40, 4, 4)
    rerun = subprocess.run(args, capture_output=True, check=False, text=True)
    assert rerun.returncode == 0, rerun.stderr
    info = json.loads((folder / "dataset.json").read_text())
    assert info["counts"]["skipped"] == len(written) and info["counts"]["done"] == 3 - len(written)
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]
    got = files(folder)
    assert sorted(got) == ["ball.h5", "brick.h5", "slab.h5"]
    assert {k: got[k] for k in ("ball.h5", "brick.h5")} == files(out)


def test_ray_on_a_local_cluster(plain, meshes, tmp_path):
    if os.environ.get("CI"):
        import ray  # noqa: F401  CI installs ray: a missing one fails here
    else:
        pytest.importorskip("ray")
    out, _ = plain
    info = gs.dataset([meshes / "brick.obj", meshes / "ball.obj"], tmp_path / "ray", ray="local", workers=2, **SMALL)
    assert info["ray"] == "local" and info["counts"]["done"] == 2
    assert files(tmp_path / "ray") == files(out)


def test_parquet_has_the_same_grasps(plain, meshes, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    out, _ = plain
    info = gs.dataset(meshes / "brick.obj", tmp_path, format="parquet", workers=1, **SMALL)
    assert info["objects"]["brick"]["file"] == "brick.parquet"
    table = pq.read_table(tmp_path / "brick.parquet").to_pydict()
    with h5py.File(out / "brick.h5", "r") as f:
        T = np.array(f["grasps/transforms"])
        held = np.array(f["grasps/qualities/mujoco/held"])
        q_fs = np.array(f["grasps/graspmap/q_fs"])
        status = np.array(f["grasps/graspmap/status"]).astype(str).tolist()
    assert table["object"] == ["brick"] * 40 and table["grasp"] == list(range(40))
    assert np.allclose(np.array([table[f"t{i}{k}"] for i in range(4) for k in range(4)]).T, T.reshape(40, 16), atol=1e-6)
    assert table["object_in_gripper"] == held.tolist() == table["held"]
    assert table["status"] == status and np.array_equal(np.array(table["q_fs"], dtype=np.float32), q_fs)
    again = gs.dataset(meshes / "brick.obj", tmp_path, format="parquet", workers=1, **SMALL)
    assert again["counts"]["skipped"] == 1


def test_bad_input_writes_nothing(meshes, tmp_path):
    cloud = tmp_path / "cloud.xyz"
    cloud.write_text("0 0 0\n0.01 0 0\n0 0.01 0\n")
    v, f = box((0, 0, 0), (0.05, 0.05, 0.05))
    open_mesh = write_obj(tmp_path / "open.obj", v, f[:-1])
    empty = tmp_path / "empty"
    empty.mkdir()
    out = tmp_path / "out"
    cases = [
        ([cloud], {}, "cloud.xyz: has no faces"),
        ([empty], {}, "no PLY, OBJ or STL"),
        ([tmp_path / "nothing.ply"], {}, "nothing.ply"),
        ([open_mesh], {}, "not closed"),
        ([meshes / "brick.obj"], {"gripper": "no-such-hand"}, "unknown preset"),
        ([meshes / "brick.obj"], {"grasps": 0}, "grasps must be a whole number ≥ 1"),
        ([meshes / "brick.obj"], {"grasps": -5}, "grasps must be a whole number ≥ 1"),
        ([meshes / "brick.obj"], {"shard": "3/2"}, "invalid shard"),
    ]
    for inputs, kw, message in cases:
        with pytest.raises(ValueError, match=message):
            gs.dataset(inputs, out, **{**SMALL, **kw})
        assert not out.exists(), (inputs, kw)
    # An explicit file that is a cloud, not a mesh, is named.
    (tmp_path / "pts.ply").write_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                      "property float y\nproperty float z\nend_header\n0 0 0\n")  # fmt: skip
    with pytest.raises(ValueError, match="pts.ply"):
        gs.dataset(tmp_path / "pts.ply", out, **SMALL)
    assert not out.exists()
    r = subprocess.run([sys.executable, "-m", "graspmap.sim", "dataset", os.fspath(open_mesh), "--out", os.fspath(out)],
                       capture_output=True, check=False, text=True)  # fmt: skip
    assert r.returncode == 2 and "graspmap-sim dataset: error:" in r.stderr and "open.obj" in r.stderr
    assert not out.exists()


def test_pick_trials_on_a_table(meshes, tmp_path):
    info = gs.dataset(meshes / "brick.obj", tmp_path, trial="pick", workers=1, **SMALL)
    assert info["settings"]["trial"] == "pick"
    with h5py.File(tmp_path / "brick.h5", "r") as f:
        poses = np.array(f["grasps/graspmap/poses"])
        status = np.array(f["grasps/graspmap/status"]).astype(str)
        labels = {k: np.array(f[f"grasps/qualities/mujoco/{k}"]) for k in ("held", "blocked")}
        T = np.array(f["grasps/transforms"])
        mass = f["object/mass"][()]
    # The table (the brick's bottom, z = 0) is the map's plane: an ok pose's fingertips stay
    # above it. jaw-100's fingertips are at z = 0.06 in the gripper frame.
    tips = T[:, :3, 3] + (0.03 + 0.06) * T[:, :3, 2]
    assert (tips[status == "ok", 2] > 0).all()
    t = gs.simulate(meshes / "brick.obj", poses, gripper="jaw-100", mass=mass, which="all", workers=1, table=0.0)
    assert np.array_equal(t["held"], labels["held"]) and np.array_equal(t["blocked"], labels["blocked"])
    assert labels["held"].any()
