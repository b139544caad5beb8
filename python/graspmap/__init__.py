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
    gripper,
    load,
    load_map,
    load_mesh,
    map,
    ranking,
)

__all__ = [
    "RANKED_MEASURES",
    "Cloud",
    "Map",
    "Scorer",
    "__version__",
    "best",
    "gripper",
    "load",
    "load_map",
    "load_mesh",
    "map",
    "ranking",
]
