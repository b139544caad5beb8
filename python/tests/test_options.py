"""The table of options (issue 19): Python's keywords are the table's, documented from it,
and a bad value gets the same message from the CLI and from Python."""

import os
import pathlib
import re
import subprocess

import pytest

import graspmap

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("GRASPMAP_BIN", ROOT / "target" / "release" / "graspmap"))
TABLE = graspmap.options_table()
# Options whose every text reads (a name, a path, a measure checked once the map exists).
FREE_TEXT = {"adapter", "obstacles", "normals_out", "completed_out", "measure", "ply", "glb", "html"}


def test_the_table_is_what_map_documents_and_takes(tmp_path):
    doc = graspmap.map.__doc__
    for o in TABLE:
        assert f"{o['name']}=" in doc, o["name"]
        assert o["help"] in doc, o["name"]
    with pytest.raises(TypeError, match="unknown option 'thumb'") as e:
        graspmap.map(tmp_path / "none.ply", thumb=1)
    # No keyword outside the table but the three the CLI's map has as its own flags.
    taken = str(e.value).split("the options are ")[1].rstrip(")").split(", ")
    assert sorted(taken) == sorted([o["name"] for o in TABLE] + ["out", "quiet", "no_render"])
    # Scorer.score takes the load and scoring options, not the grid's or the picture's.
    scorer = graspmap.Scorer(backend="cpu")
    for o in TABLE:
        if o["group"] in ("grid", "picture"):
            with pytest.raises(TypeError, match="unknown option"):
                scorer.score(tmp_path / "none.ply", [[0, 0, 0.1, 0, 0, 0, 1]], **{o["name"]: o["default"]})


def cli_message(flag, value, tmp_path):
    done = subprocess.run(
        [str(BIN), "map", str(tmp_path / "none.ply"), "--out", str(tmp_path / "o"), flag, value],
        capture_output=True, check=False, text=True,
    )
    m = re.search(r"invalid value '.*' for '[^']*': (.*)", done.stderr)
    return done.returncode, (m.group(1).strip() if m else None)


@pytest.mark.parametrize("o", [o for o in TABLE if o["value"] is not None], ids=lambda o: o["name"])
def test_a_bad_value_says_the_same_in_both(o, tmp_path):
    flag = "--" + o["name"].replace("_", "-")
    code, cli = cli_message(flag, "bad!", tmp_path)
    try:
        graspmap.map(tmp_path / "none.ply", **{o["name"]: "bad!"})
        py = None
    except ValueError as e:
        prefix = f"invalid {o['name']}: "
        py = str(e)[len(prefix):] if str(e).startswith(prefix) else None
    if o["name"] in FREE_TEXT:
        assert cli is None and py is None, (cli, py)
        return
    assert code == 2, (code, cli)
    assert cli is not None and cli == py, (cli, py)
