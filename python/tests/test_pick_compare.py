"""`python/benches/pick_compare.py`: two pick runs compared view by view, against counts made
by hand and a sign test enumerated pattern by pattern."""

import csv
import importlib.util
import itertools
import pathlib

import pytest

SCRIPT = pathlib.Path(__file__).resolve().parents[1] / "benches" / "pick_compare.py"
spec = importlib.util.spec_from_file_location("pick_compare", SCRIPT)
pick_compare = importlib.util.module_from_spec(spec)
spec.loader.exec_module(pick_compare)


def write_run(folder: pathlib.Path, run: str, views: dict, meshes: str) -> None:
    """A picks.csv of `views`: (object, camera) → outcomes by rank; generated meshes under
    `meshes`, as each pick.py run writes its own."""
    (folder / run).mkdir(parents=True)
    with open(folder / run / "picks.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["object", "camera", "rank", "outcome", "scene", "plan_ms"])
        for (obj, cam), outcomes in views.items():
            # Rows out of rank order: the comparison sorts them.
            for rank, outcome in reversed(list(enumerate(outcomes, start=1))):
                w.writerow([f"{meshes}/{obj}", cam, rank, outcome, "", 50.0])


def test_runs_are_compared_view_by_view(tmp_path, capsys):
    base = {
        ("box.ply", 0): ["held", "held"],
        ("box.ply", 1): ["dropped", "held"],
        ("can.ply", 0): ["dropped", "dropped"],
        ("can.ply", 1): ["held", "blocked"],
        ("mug.ply", 0): ["none", "none"],
    }
    new = {
        ("box.ply", 0): ["dropped", "dropped"],  # lost
        ("box.ply", 1): ["held", "held"],  # gained
        ("can.ply", 0): ["held", "dropped"],  # gained
        ("can.ply", 1): ["held", "held"],  # the same
        ("mug.ply", 0): ["blocked", "none"],  # neither held: the same
    }
    write_run(tmp_path / "a", "view-jaw-100", base, "/tmp/a/meshes")
    write_run(tmp_path / "b", "view-jaw-100", new, "/tmp/b/meshes")
    a = pick_compare.views(tmp_path / "a" / "view-jaw-100")
    b = pick_compare.views(tmp_path / "b" / "view-jaw-100")
    assert pick_compare.gained_lost(a, b) == (2, 1)
    # Base: 2 of 5 first grasps held, 3 of 5 views hold within 5, 1 of 8 executed blocked.
    assert pick_compare.figures(a) == pytest.approx((2 / 5, 3 / 5, 1 / 8))
    assert pick_compare.figures(b) == pytest.approx((3 / 5, 3 / 5, 1 / 9))
    assert pick_compare.main([str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    out = capsys.readouterr().out
    assert "| view-jaw-100 | 40.0 → 60.0 % | 60.0 → 60.0 % | 12.50 → 11.11 % | +2 / −1 |" in out
    assert "all runs: +2 / −1, sign test p = 1.000" in out
    # Runs of other views are refused, not paired wrongly.
    del new[("mug.ply", 0)]
    write_run(tmp_path / "c", "view-jaw-100", new, "/tmp/c/meshes")
    assert pick_compare.main([str(tmp_path / "a"), str(tmp_path / "c")]) == 1
    assert "different views" in capsys.readouterr().err


@pytest.mark.parametrize("up,down", [(0, 0), (3, 0), (13, 4), (5, 5), (2, 9), (12, 1)])
def test_sign_test_is_the_enumerated_one(up, down):
    n = up + down
    if n == 0:
        assert pick_compare.sign_test(0, 0) == 1.0
        return
    # Every pattern of n fair signs; those at least as lopsided as the one seen.
    extreme = sum(
        abs(2 * sum(signs) - n) >= abs(up - down) for signs in itertools.product((0, 1), repeat=n)
    )
    assert pick_compare.sign_test(up, down) == pytest.approx(extreme / 2**n, rel=1e-12)
