"""graspmap: graspability maps of two-finger parallel-jaw grasps from 3D point clouds.

The measures, frames and file contract are those of the project's SPEC. Every option is a
long flag of the CLI's ``graspmap map`` with ``_`` for ``-`` and the CLI's default.
Errors raise ``ValueError`` (bad input) or ``RuntimeError`` (the device) with the CLI's
message. The GIL is released while scoring.

``graspmap.sim`` (``pip install "graspmap[sim]"``) executes the poses of a map in MuJoCo
(SPEC §13).
"""

from ._core import (
    RANKED_MEASURES,
    Cloud,
    Map,
    Scorer,
    __version__,
    best,
    calibrate,
    colormap,
    draw_grasps,
    gripper_json,
    load,
    load_map,
    load_mesh,
    options_table,
    ranking,
    write_png,
)
from ._core import map as _map

__all__ = [
    "RANKED_MEASURES",
    "Cloud",
    "Map",
    "Scorer",
    "__version__",
    "best",
    "calibrate",
    "colormap",
    "draw_grasps",
    "gripper",
    "load",
    "load_map",
    "load_mesh",
    "map",
    "options_table",
    "ranking",
    "write_png",
]


def gripper(spec="jaw-100") -> dict:
    """A gripper as ``gripper=`` takes it — a preset name, a TOML file (path) or a dict of the
    TOML's keys — as a dict: SPEC §14's boxes (``pad``, ``palm``, ``finger``; a jaw
    converted), ``force`` (newtons; 20 when the TOML has none) and, for SPEC §2's jaw, its
    six keys. Raises ``ValueError`` with the CLI's message for a bad gripper."""
    import json
    import os

    text = json.dumps(spec) if isinstance(spec, dict) else os.fspath(spec)
    return json.loads(gripper_json(text))


def _options_doc(groups) -> str:
    """The options of `groups` from the library's table: name=default, help, choices."""
    lines = []
    for o in options_table():
        if o["group"] not in groups:
            continue
        if o["value"] is None:
            default = "False"
        elif o["default"] is None:
            default = "None"
        else:
            default = o["default"]
        choices = f" ({', '.join(o['choices'])})" if o["choices"] else ""
        lines.append(f"    {o['name']}={default}: {o['help']}{choices}")
    return "\n".join(lines)


def map(cloud, normals=None, **options):
    return _map(cloud, normals, **options)


map.__doc__ = (
    (_map.__doc__ or "")
    + "\n\nOptions (from the library's table, the CLI's flags with _ for -):\n"
    + _options_doc(("load", "scoring", "grid", "picture"))
    + "\n    out=None: a folder for map.csv, map.json and map.png\n"
    + "    no_render=False: write no map.png\n    quiet=False: the CLI's quiet (Python prints nothing)"
)
