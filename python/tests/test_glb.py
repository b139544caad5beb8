"""`render --glb` (issue 22): the map sphere, the object's points and the gripper as glTF 2.0
binary that the Khronos validator accepts and trimesh reads back vertex for vertex."""

import json
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("GRASPMAP_BIN", ROOT / "target" / "release" / "graspmap"))
HERE = pathlib.Path(__file__).resolve().parent


def glb_of_a_map(tmp_path, *extra):
    """A single view's map of the generated apple (its camera applied) and its .glb."""
    whole, cloud = tmp_path / "apple.ply", tmp_path / "view.ply"
    subprocess.run([BIN, "-q", "gen", "apple", "--points", "3000", "--out", whole], check=True)
    subprocess.run([BIN, "-q", "scan", whole, "--camera", "0.3,0,0.1", "--out", cloud], check=True)
    subprocess.run([BIN, "-q", "map", cloud, "--camera", "file", "--directions", "512", "--rolls", "8",
                    "--no-render", "--out", tmp_path / "m"], check=True)
    glb = tmp_path / "map.glb"
    subprocess.run([BIN, "-q", "render", tmp_path / "m", "--glb", glb, *extra,
                    "--out", tmp_path / "m" / "r.png"], check=True)
    return glb, tmp_path / "m"


def test_the_glb_passes_the_khronos_validator(tmp_path):
    modules = os.environ.get("GRASPMAP_GLTF_VALIDATOR")
    if not modules:
        if os.environ.get("GRASPMAP_REQUIRE_GLTF_VALIDATOR") == "1":
            pytest.fail("GRASPMAP_GLTF_VALIDATOR (a node_modules folder with gltf-validator) is not set")
        pytest.skip("no glTF validator: set GRASPMAP_GLTF_VALIDATOR to a node_modules with gltf-validator")
    glb, _ = glb_of_a_map(tmp_path)
    done = subprocess.run([shutil.which("node") or "node", HERE / "validate_glb.js", glb],
                          env={**os.environ, "NODE_PATH": modules}, capture_output=True, check=False, text=True)
    report = json.loads(done.stdout)
    assert done.returncode == 0 and report["numErrors"] == 0, report
    assert report["numWarnings"] == 0, report


def test_trimesh_reads_the_sphere_points_and_gripper(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    glb, m = glb_of_a_map(tmp_path)
    scene = trimesh.load(glb, process=False)
    parts = {name: g for name, g in scene.geometry.items()}
    assert set(parts) == {"sphere", "points", "gripper"}
    # The sphere: 65 latitude rows of 128 vertices; the points: the map's cloud, in order.
    assert len(parts["sphere"].vertices) == 65 * 128
    assert len(parts["sphere"].faces) == 2 * 64 * 128
    with open(m / "map.json") as f:
        info = json.load(f)
    assert len(parts["points"].vertices) == info["points"] > 1000
    # The jaw's three boxes at the best pose: 8 corners and 12 triangles each.
    assert len(parts["gripper"].vertices) == 24 and len(parts["gripper"].faces) == 36
    # Coloured as the PLY colours it (the same sphere, the same colour scale), and by the
    # measure: a map of a single view's apple, whose hidden side has no ok pose, is not one
    # colour.
    colors = np.asarray(parts["sphere"].visual.vertex_colors)[:, :3]
    ply = tmp_path / "map.ply"
    subprocess.run([BIN, "-q", "render", m, "--ply", ply, "--out", m / "r.png"], check=True)
    with open(ply) as f:
        lines = f.read().splitlines()
    start = lines.index("end_header") + 1
    ply_colors = np.array([[int(v) for v in l.split()[3:6]] for l in lines[start:start + 65 * 128]])
    assert np.array_equal(colors, ply_colors)
    assert len(np.unique(colors, axis=0)) > 10, "the sphere is coloured by the measure"
    assert np.allclose(parts["sphere"].vertices, [[float(v) for v in l.split()[:3]] for l in lines[start:start + 65 * 128]], atol=1e-6)
    # At a named pose the boxes move there: pose 0 and the best differ.
    (tmp_path / "at0").mkdir()
    glb0, _ = glb_of_a_map(tmp_path / "at0", "--gripper-at", "0")
    at0 = trimesh.load(glb0, process=False).geometry["gripper"].vertices
    assert not np.allclose(at0, parts["gripper"].vertices)
