"""The Python package against the CLI: the same maps, the same files, the same errors."""

import csv
import os
import pathlib
import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import graspmap

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("GRASPMAP_BIN", ROOT / "target" / "release" / "graspmap"))
GRID = ["--directions", "96", "--rolls", "4", "--backend", "cpu"]
OPTIONS = {"directions": 96, "rolls": 4, "backend": "cpu"}
INT = {"pose", "shell", "dir", "roll"}


def cli(*args):
    """Runs the graspmap binary; its stdout."""
    done = subprocess.run([str(BIN), *map(str, args)], capture_output=True, check=False, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout


def read_csv(path):
    """A map.csv as columns of text."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return {name: [r[i] for r in rows[1:]] for i, name in enumerate(rows[0])}


@pytest.fixture(scope="module")
def apple(tmp_path_factory):
    path = tmp_path_factory.mktemp("cloud") / "apple.ply"
    cli("gen", "apple", "--points", "2500", "--out", path, "--quiet")
    return path


def assert_same(m, columns):
    """Every column of the Map equals the CLI's text, value for value."""
    assert list(m.keys()) == list(columns.keys())
    for name, text in columns.items():
        got = m[name]
        if name == "status":
            assert list(got) == text
        elif name in INT:
            assert got.dtype == np.int64
            assert got.tolist() == [int(t) for t in text], name
        else:
            assert got.dtype == np.float32
            np.testing.assert_array_equal(got, np.array(text, dtype=np.float32), err_msg=name)


def test_map_equals_the_cli_map(apple, tmp_path):
    flags = ["--mu", "0.4", "--peduncle", "0,1,0", "--pose-noise", "0.004,2", "--noise-samples", "8"]
    cli("map", apple, *GRID, *flags, "--no-render", "--quiet", "--out", tmp_path / "cli")
    m = graspmap.map(
        str(apple), **OPTIONS, mu=0.4, peduncle=(0, 1, 0), pose_noise=(0.004, 2), noise_samples=8
    )
    columns = read_csv(tmp_path / "cli" / "map.csv")
    assert "p_ok" in columns and len(columns["pose"]) == 384
    assert_same(m, columns)
    assert m.info["summary"]["counts"]["ok"] == columns["status"].count("ok")
    # A Cloud from load and its arrays give the same map.
    c = graspmap.load(apple)
    assert c.points.shape == (2500, 3) and c.points.dtype == np.float32
    assert_same(graspmap.map(c, **OPTIONS, mu=0.4, peduncle=(0, 1, 0), pose_noise=(0.004, 2), noise_samples=8), columns)


def test_scorer_scores_a_maps_own_poses_as_the_map_twice(apple):
    m = graspmap.map(str(apple), **OPTIONS)
    poses = np.stack([m[k] for k in ["px", "py", "pz", "qx", "qy", "qz", "qw"]], axis=1)
    scorer = graspmap.Scorer("cpu")
    for _ in range(2):
        s = scorer.score(str(apple), poses)
        assert list(s.keys()) == list(m.keys())
        for k in m:
            if k in ("shell", "dir", "roll"):
                assert (s[k] == -1).all()
            else:
                np.testing.assert_array_equal(s[k], m[k], err_msg=k)
    assert scorer.backend[0] == "cpu"


def test_float64_and_fortran_ordered_points(apple):
    c = graspmap.load(apple)
    reference = graspmap.map(c.points, c.normals, **OPTIONS, com=c.com)
    for points, normals in [
        (c.points.astype(np.float64), c.normals.astype(np.float64)),
        (np.asfortranarray(c.points), np.asfortranarray(c.normals)),
        (np.asfortranarray(c.points.astype(np.float64)), c.normals.tolist()),
    ]:
        m = graspmap.map(points, normals, **OPTIONS, com=c.com)
        for k in reference:
            np.testing.assert_array_equal(m[k], reference[k], err_msg=k)
    # The arrays of a file's points give that file's map (normals normalised once more:
    # a last bit may differ).
    from_file = graspmap.map(str(apple), **OPTIONS)
    assert (reference["status"] == from_file["status"]).all()
    np.testing.assert_allclose(reference["q_fs"], from_file["q_fs"], atol=1e-6)


@pytest.mark.parametrize(
    "points, message",
    [
        (np.zeros((0, 3)), "no points"),
        (np.array([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0], [0.01, 0.0, 0.0]]), "not finite"),
        (np.array([[0.0, 0.0, 0.0]]), "single point"),
        (np.zeros((5, 2)), "(N, 3)"),
    ],
)
def test_bad_clouds_raise_value_error(points, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        graspmap.map(points, **OPTIONS)


@pytest.mark.parametrize(
    "option, message",
    [({"directions": 0}, "invalid directions"), ({"mu": -1}, "invalid mu"), ({"pose_noise": "1"}, "T,DEG")],
)
def test_bad_options_raise_value_error(apple, option, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        graspmap.map(str(apple), **{**OPTIONS, **option})


def test_unknown_options_raise_type_error(apple):
    with pytest.raises(TypeError, match="unknown option 'directionz'"):
        graspmap.map(str(apple), directionz=4)


def test_map_is_a_mapping_and_a_dataframe(apple):
    m = graspmap.map(str(apple), **OPTIONS)
    from collections.abc import Mapping

    assert isinstance(m, Mapping)
    df = pd.DataFrame(dict(m))
    assert df.shape == (384, 49)  # SPEC §9 and q_fw, then SPEC §16's six holding columns
    assert list(df.columns[:4]) == ["pose", "shell", "dir", "roll"]
    assert set(df["status"]) <= {"ok", "collision", "empty", "degenerate"}
    assert m.rows == 384 and len(m) == 49 and "q_fs" in m and "p_hold" in m


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_write_then_load_map_round_trips(apple, tmp_path, fmt):
    m = graspmap.map(str(apple), **OPTIONS, radius="auto")
    m.write(tmp_path / "m", format=fmt)
    # The CLI's files, and parquet beside them when asked.
    assert (tmp_path / "m" / "map.json").is_file()
    assert (tmp_path / "m" / "map.parquet").is_file() == (fmt == "parquet")
    if fmt == "parquet":
        (tmp_path / "m" / "map.csv").unlink()
        frame = pd.read_parquet(tmp_path / "m" / "map.parquet")
        assert pd.api.types.is_string_dtype(frame["status"]) and frame["q_fs"].dtype == np.float32
        assert frame["pose"].dtype == np.int64
    back = graspmap.load_map(tmp_path / "m")
    assert list(back.keys()) == list(m.keys())
    for k in m:
        np.testing.assert_array_equal(back[k], m[k], err_msg=k)
    assert back.info["summary"] == m.info["summary"]
    # A loaded map writes the same map.csv again.
    back.write(tmp_path / "again")
    if fmt == "csv":
        assert (tmp_path / "again" / "map.csv").read_bytes() == (tmp_path / "m" / "map.csv").read_bytes()


def test_best_ranks_like_the_cli(apple, tmp_path):
    cli("map", apple, *GRID, "--no-render", "--quiet", "--out", tmp_path / "m")
    cli("best", tmp_path / "m", "--measure", "q_fsp", "--top", "5", "--out", tmp_path / "b")
    ranked = read_csv(tmp_path / "b" / "best.csv")
    b = graspmap.best(graspmap.load_map(tmp_path / "m"), measure="q_fsp", top=5)
    assert b["pose"].tolist() == [int(p) for p in ranked["pose"]]


def test_help_lists_every_option_of_the_cli_map():
    text = cli("map", "--help")
    flags = set(re.findall(r"--([a-z][a-z-]+)", text))
    doc = graspmap.map.__doc__
    missing = [f for f in sorted(flags - {"help", "version"}) if f.replace("-", "_") + "=" not in doc]
    assert not missing, f"graspmap.map's docstring lacks {missing}"


def test_the_ray_example_writes_what_batch_writes(tmp_path):
    ray = pytest.importorskip("ray")
    objects = tmp_path / "objects"
    objects.mkdir()
    for shape in ["apple", "cube", "sphere"]:
        cli("gen", shape, "--points", "1500", "--out", objects / f"{shape}.ply", "--quiet")
    cli("batch", objects, *GRID, "--format", "parquet", "--quiet", "--out", tmp_path / "batch")
    sys.path.insert(0, str(ROOT / "python" / "examples"))
    import ray_batch

    ray.init(num_cpus=2, include_dashboard=False)
    try:
        reports = ray_batch.run(objects, tmp_path / "ray", OPTIONS)
    finally:
        ray.shutdown()
    assert [r["status"] for r in reports] == ["done"] * 3
    for shape in ["apple", "cube", "sphere"]:
        a = pd.read_parquet(tmp_path / "ray" / shape / "map.parquet")
        b = pd.read_parquet(tmp_path / "batch" / shape / "map.parquet")
        pd.testing.assert_frame_equal(a, b)


def test_out_writes_the_cli_files_and_the_picture(apple, tmp_path):
    graspmap.map(str(apple), **OPTIONS, out=tmp_path / "m", measure="q_fsp", size="320,240")
    for name in ["map.csv", "map.json", "map.png"]:
        assert (tmp_path / "m" / name).is_file(), name
    assert (tmp_path / "m" / "map.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    cli("map", apple, *GRID, "--quiet", "--no-render", "--out", tmp_path / "cli")
    assert read_csv(tmp_path / "m" / "map.csv") == read_csv(tmp_path / "cli" / "map.csv")
    graspmap.map(str(apple), **OPTIONS, out=tmp_path / "n", no_render=True)
    assert not (tmp_path / "n" / "map.png").exists()
    with pytest.raises(ValueError, match="invalid size"):
        graspmap.map(str(apple), **OPTIONS, out=tmp_path / "bad", size="big")


def test_the_package_gives_the_graspmap_command(tmp_path):
    # `graspmap` as pip installs it (python -m graspmap runs the same entry point): the
    # binary's command line, the same files, exit codes and messages.
    mine, theirs = tmp_path / "py.ply", tmp_path / "bin.ply"
    run = lambda *a: subprocess.run([sys.executable, "-m", "graspmap", *map(str, a)], capture_output=True,
                                    check=False, text=True)  # fmt: skip
    done = run("gen", "apple", "--points", "1000", "--out", mine)
    assert done.returncode == 0, done.stderr
    cli("gen", "apple", "--points", "1000", "--out", theirs, "--quiet")
    assert mine.read_bytes() == theirs.read_bytes()
    assert run("--version").stdout.strip() == cli("--version").strip()
    bad = run("map", tmp_path / "missing.ply", "--out", tmp_path / "m")
    assert bad.returncode == 1 and "missing.ply" in bad.stderr
    assert run("map").returncode == 2
    # The console script itself, beside this Python.
    script = pathlib.Path(sys.executable).with_name("graspmap")
    if script.exists():
        assert subprocess.run([script, "--version"], capture_output=True, check=False, text=True).returncode == 0
