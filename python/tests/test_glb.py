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


def glb_of_a_plan(tmp_path):
    """`plan --glb` of a table scene with three generated objects (test_plan's scene)."""
    from test_plan import scene

    view = scene(tmp_path)
    glb = tmp_path / "plan.glb"
    subprocess.run([BIN, "-q", "plan", view, "--camera", "file", "--backend", "cpu", "--no-render", "--glb", glb,
                    "--out", tmp_path / "p"], check=True)  # fmt: skip
    return glb, tmp_path / "p"


def test_the_plan_glb_passes_the_khronos_validator(tmp_path):
    modules = os.environ.get("GRASPMAP_GLTF_VALIDATOR")
    if not modules:
        if os.environ.get("GRASPMAP_REQUIRE_GLTF_VALIDATOR") == "1":
            pytest.fail("GRASPMAP_GLTF_VALIDATOR (a node_modules folder with gltf-validator) is not set")
        pytest.skip("no glTF validator: set GRASPMAP_GLTF_VALIDATOR to a node_modules with gltf-validator")
    glb, _ = glb_of_a_plan(tmp_path)
    done = subprocess.run([shutil.which("node") or "node", HERE / "validate_glb.js", glb],
                          env={**os.environ, "NODE_PATH": modules}, capture_output=True, check=False, text=True)
    report = json.loads(done.stdout)
    assert done.returncode == 0 and report["numErrors"] == 0, report
    assert report["numWarnings"] == 0, report


def test_trimesh_reads_each_grasp_at_its_plan_csv_pose(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    import csv

    glb, p = glb_of_a_plan(tmp_path)
    scene = trimesh.load(glb, process=False)
    with open(p / "plan.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 5
    assert set(scene.geometry) == {"points", *(f"grasp_{k}" for k in range(5))}
    for k, r in enumerate(rows):
        world, _ = scene.graph.get(f"grasp_{k}")
        q = [float(r[c]) for c in ("qx", "qy", "qz", "qw")]
        x, y, z, w = q
        rotation = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ])  # fmt: skip
        assert np.allclose(world[:3, :3], rotation, atol=1e-4), k
        assert np.allclose(world[:3, 3], [float(r[c]) for c in ("px", "py", "pz")], atol=1e-4), k
        # The jaw's palm and two fingers, 8 corners and 12 triangles each.
        mesh = scene.geometry[f"grasp_{k}"]
        assert len(mesh.vertices) == 24 and len(mesh.faces) == 36
