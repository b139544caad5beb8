"""The object of a physics trial (SPEC §13): its mesh, volume, hull and collision shape."""

from __future__ import annotations

import hashlib
import os
import pathlib
import tempfile
from dataclasses import dataclass, field

import numpy as np

from .. import _core

#: A mesh fills at least this share of its convex hull's volume for `collision="auto"` to
#: take the hull; below it the mesh is decomposed (SPEC §13).
HULL_FILL = 0.95

COLLISIONS = ("auto", "hull", "decompose")


def load(mesh, units: str = "m") -> tuple[np.ndarray, np.ndarray, str]:
    """`(vertices, faces, name)` of a mesh path or a `(vertices, faces)` pair."""
    if isinstance(mesh, (str, os.PathLike)):
        v, f = _core.load_mesh(mesh, units=units)
        return v, f, os.fspath(mesh)
    try:
        v, f = mesh
    except (TypeError, ValueError):
        raise ValueError(
            "mesh must be a mesh file (PLY, OBJ, STL) or a (vertices, faces) pair"
        ) from None
    v = np.ascontiguousarray(v, dtype=np.float64)
    f = np.ascontiguousarray(f, dtype=np.int64)
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(
            f"mesh must be (V, 3) vertices and (F, 3) faces, got shapes {v.shape} and {f.shape}"
        )
    if len(f) == 0 or f.min() < 0 or f.max() >= len(v):
        raise ValueError(f"mesh faces must name vertices 0..{len(v) - 1}")
    if not np.isfinite(v).all():
        raise ValueError("mesh vertices must be finite")
    return v, f, "(vertices, faces)"


def weld(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mesh with vertices at the same position merged (a mesh split at its sharp edges
    for per-face normals, or an STL, is one surface again) and faces left without area by the
    merge dropped."""
    u, inverse = np.unique(v, axis=0, return_inverse=True)
    g = inverse.reshape(-1)[f]
    keep = (g[:, 0] != g[:, 1]) & (g[:, 1] != g[:, 2]) & (g[:, 2] != g[:, 0])
    return u, g[keep]


def open_edges(faces: np.ndarray) -> int:
    """Edges not shared by exactly two faces (0 for a closed mesh, SPEC §1)."""
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    e.sort(axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    return int((counts != 2).sum())


def signed_volume(v: np.ndarray, f: np.ndarray) -> float:
    """The mesh's volume by signed tetrahedra from the origin (negative: faces inward)."""
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def mesh_xml(name: str, v: np.ndarray, f: np.ndarray | None, inertia: str) -> str:
    """An MJCF `<mesh>` asset with the vertices (and faces) inline."""
    verts = " ".join(f"{x:.9g}" for x in v.ravel())
    faces = "" if f is None else ' face="' + " ".join(str(int(i)) for i in f.ravel()) + '"'
    return f'<mesh name="{name}" vertex="{verts}"{faces} inertia="{inertia}"/>'


def hull_volume(v: np.ndarray) -> float:
    """The convex hull's volume, as MuJoCo's compiler (qhull) builds it."""
    import mujoco

    xml = (
        "<mujoco><asset>" + mesh_xml("h", v, None, "convex") + "</asset><worldbody>"
        '<body><freejoint/><geom type="mesh" mesh="h" density="1"/></body>'
        "</worldbody></mujoco>"
    )
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except ValueError as e:
        raise ValueError(f"the mesh has no convex hull of positive volume ({e})") from None
    return float(model.body_mass[1])


@dataclass
class Shape:
    """The object as the simulator builds it."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    closed: bool
    volume: float
    hull_volume: float
    collision: str
    parts: list = field(default_factory=list)

    def collision_vertices(self) -> np.ndarray:
        """The vertices of the collision shape: its convex parts', else the mesh's (whose
        hull has the same vertices' extremes)."""
        if self.collision == "decompose" and self.parts:
            return np.vstack([pv for pv, _ in self.parts])
        return self.vertices

    @property
    def fill(self) -> float:
        """Mesh volume over hull volume (0 for an open mesh)."""
        return self.volume / self.hull_volume if self.closed else 0.0

    def info(self) -> dict:
        """What `sim.json` records of the object."""
        return {
            "mesh": self.name,
            "vertices": len(self.vertices),
            "faces": len(self.faces),
            "closed": self.closed,
            "volume_m3": self.volume if self.closed else None,
            "hull_volume_m3": self.hull_volume,
            "hull_fill": round(self.fill, 6) if self.closed else None,
            "collision": self.collision,
            "collision_parts": len(self.parts) if self.collision == "decompose" else 1,
        }


def shape(mesh, collision: str = "auto", seed: int = 0, units: str = "m", parts: bool = True) -> Shape:
    """Reads and checks the object, and chooses its collision shape (SPEC §13); with
    ``parts=False`` a decomposition is left for later (``decompose_parts``)."""
    if collision not in COLLISIONS:
        raise ValueError(f"collision must be one of {', '.join(COLLISIONS)}, got '{collision}'")
    v, f, name = load(mesh, units)
    holes = open_edges(f)
    if holes:
        welded = weld(v, f)
        if open_edges(welded[1]) < holes:
            v, f = welded
            holes = open_edges(f)
    closed = holes == 0
    if not closed and collision != "hull":
        raise ValueError(
            f"{name}: the mesh is not closed ({holes} edges not shared by exactly two faces), "
            "so it has no volume or inertia; close it (e.g. a hole-filling filter in MeshLab "
            "or trimesh.repair.fill_holes), or take collision='hull' (--collision hull), "
            "which uses its convex hull's volume and inertia"
        )
    volume = signed_volume(v, f)
    if volume < 0:
        f = f[:, ::-1].copy()
        volume = -volume
    if closed and not (volume > 1e-12):
        raise ValueError(f"{name}: the mesh has zero volume (a flat or degenerate surface)")
    hull = hull_volume(v)
    chosen = collision
    if collision == "auto":
        chosen = "hull" if volume >= HULL_FILL * hull else "decompose"
    s = Shape(name, v, f, closed, volume, hull, chosen)
    if parts:
        decompose_parts(s, seed)
    return s


def decompose_parts(s: Shape, seed: int) -> None:
    """Gives a shape whose collision is ``decompose`` its convex parts (once)."""
    if s.collision == "decompose" and not s.parts:
        s.parts = decompose(s.vertices, s.faces, seed)


_PARTS: dict = {}
#: CoACD's settings: its concavity threshold and the most parts it may make.
COACD_THRESHOLD = 0.05
COACD_MAX_PARTS = 32


def cache_dir() -> pathlib.Path | None:
    """Where decompositions are kept between runs: `GRASPMAP_CACHE`, else the user's cache
    folder (`XDG_CACHE_HOME` or `~/.cache`) `/graspmap`; `GRASPMAP_CACHE=""` keeps none."""
    env = os.environ.get("GRASPMAP_CACHE")
    if env is not None:
        return pathlib.Path(env) if env else None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return pathlib.Path(base) / "graspmap"


def decompose(v: np.ndarray, f: np.ndarray, seed: int) -> list:
    """Convex parts of the mesh by CoACD (fixed seed, quiet), remembered for the process
    and kept in `cache_dir()` (a decomposition of a 16 k-triangle scan takes about a minute)."""
    coacd = _coacd()
    version = getattr(coacd, "__version__", "") or _dist_version("coacd")
    key = hashlib.sha256(
        v.tobytes()
        + f.tobytes()
        + f"{seed}:{COACD_THRESHOLD}:{COACD_MAX_PARTS}:{version}".encode()
    ).hexdigest()
    if key in _PARTS:
        return _PARTS[key]
    folder = cache_dir()
    path = folder / f"coacd-{key[:32]}.npz" if folder else None
    if path is not None and path.is_file():
        try:
            with np.load(path) as z:
                n = int(z["parts"])
                parts = [(z[f"v{i}"], z[f"f{i}"]) for i in range(n)]
            _PARTS[key] = parts
            return parts
        except (OSError, KeyError, ValueError):
            pass  # a damaged cache file: decompose again and replace it
    coacd.set_log_level("error")
    raw = coacd.run_coacd(
        coacd.Mesh(np.asarray(v, dtype=np.float64), np.asarray(f, dtype=np.int32)),
        threshold=COACD_THRESHOLD,
        max_convex_hull=COACD_MAX_PARTS,
        seed=int(seed),
    )
    parts = [(np.asarray(pv, dtype=np.float64), np.asarray(pf, dtype=np.int64)) for pv, pf in raw]
    _PARTS[key] = parts
    if path is not None:
        _store(path, parts)
    return parts


def _coacd():
    try:
        import coacd
    except ImportError:
        raise ImportError(
            'a non-convex object needs CoACD: pip install "graspmap[sim]" (or coacd)'
        ) from None
    return coacd


def _dist_version(name: str) -> str:
    from importlib import metadata

    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return ""


def _store(path: pathlib.Path, parts: list) -> None:
    """Writes the parts whole (a temporary file renamed into place), or not at all."""
    arrays = {"parts": np.array(len(parts))}
    for i, (pv, pf) in enumerate(parts):
        arrays[f"v{i}"], arrays[f"f{i}"] = pv, pf
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz")
    except OSError:
        return  # an unwritable cache only costs the next run the decomposition
    try:
        with os.fdopen(fd, "wb") as out:
            np.savez(out, **arrays)
        os.replace(tmp, path)
    except OSError:
        os.unlink(tmp)
def mass_of(s: Shape, mass: float | None, density: float) -> float:
    """The object's mass: `mass`, else `density` × volume (the hull's for an open mesh)."""
    if mass is not None:
        if not (np.isfinite(mass) and mass > 0):
            raise ValueError(f"mass must be a finite number of kilograms > 0, got {mass}")
        return float(mass)
    if not (np.isfinite(density) and density > 0):
        raise ValueError(f"density must be a finite number of kg/m³ > 0, got {density}")
    return float(density) * (s.volume if s.closed else s.hull_volume)
