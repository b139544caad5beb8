"""graspmap: graspability maps of two-finger parallel-jaw grasps from 3D point clouds.

The measures, frames and file contract are those of the project's SPEC. Every option is a
long flag of the CLI's ``graspmap map`` with ``_`` for ``-`` and the CLI's default.
Errors raise ``ValueError`` (bad input) or ``RuntimeError`` (the device) with the CLI's
message. The GIL is released while scoring.
"""

from collections.abc import Iterator, Mapping, Sequence
from os import PathLike
from typing import Any, Literal

import numpy as np
import numpy.typing as npt
from typing_extensions import TypeAlias

__version__: str

Vec3: TypeAlias = str | Sequence[float] | npt.ArrayLike
"""Three numbers X,Y,Z, as a sequence, an array or the text "X,Y,Z"."""

class Cloud:
    """A point cloud with unit normals, as ``graspmap.load`` reads it."""

    @property
    def points(self) -> npt.NDArray[np.float32]:
        """The points, (N, 3), metres."""
    @property
    def normals(self) -> npt.NDArray[np.float32]:
        """The unit outward normals, (N, 3); estimated on first use when the file has none."""
    @property
    def com(self) -> npt.NDArray[np.float32]:
        """The centre of mass c_m, (3,)."""
    @property
    def r_max(self) -> float:
        """R_max: the largest distance of a point from the centre of mass."""
    @property
    def path(self) -> str:
        """The file it was read from."""
    def __len__(self) -> int: ...

def load(
    path: str | PathLike[str],
    sample: int | None = None,
    seed: int = 0,
    units: Literal["m", "mm"] = "m",
) -> Cloud:
    """Reads a cloud or mesh (.ply, .xyz/.txt/.csv, .pcd, .obj, .stl) as the CLI does:
    ``sample`` area-weighted surface points of a mesh (seeded by ``seed``), normals from the
    file when it has them, else estimated (SPEC §6) when first needed: ``Scorer.plan``
    estimates only its objects' (a view's table, most of its points, needs none), a map or
    ``Cloud.normals`` all of them, the same normals either way."""

class Map(Mapping[str, npt.NDArray[Any]]):
    """A scored map: each ``map.csv`` column name to a numpy array (``status`` as str,
    ``pose``, ``shell``, ``dir``, ``roll`` as int64, every figure as float32), so that
    ``pandas.DataFrame(dict(m))`` is the table."""

    def __getitem__(self, key: str) -> npt.NDArray[Any]: ...
    def __iter__(self) -> Iterator[str]: ...
    def __len__(self) -> int:
        """The number of columns."""
    def keys(self) -> list[str]: ...  # type: ignore[override]
    @property
    def rows(self) -> int:
        """The number of rows (poses)."""
    @property
    def info(self) -> dict[str, Any]:
        """``map.json``'s content: inputs, engine, timings, summary."""
    def write(self, dir: str | PathLike[str], format: Literal["csv", "parquet"] = "csv") -> None:
        """Writes ``dir/map.csv`` and ``dir/map.json`` as the CLI does, and
        ``dir/map.parquet`` (typed columns, zstd) with ``format="parquet"``."""
    def to_html(
        self,
        path: str | PathLike[str],
        cloud: None | Cloud | str | PathLike[str] = None,
        *,
        measure: str = "q_fs",
        aggregate: str = "max",
        shell: int = 0,
        view: str | Sequence[float] = "30,20",
        cut: bool = False,
        colormap: Literal["viridis", "turbo", "gray"] = "viridis",
        background: str = "white",
    ) -> None:
        """Writes the map as one self-contained interactive HTML page (``graspmap view``):
        the sphere coloured by any measure, the object, the gripper at a clicked
        direction's best roll and its row. ``cloud``: the object when not the file
        ``info["cloud"]`` names; the options are the page's first look."""
    def show(
        self,
        cloud: None | Cloud | str | PathLike[str] = None,
        *,
        measure: str = "q_fs",
        aggregate: str = "max",
        shell: int = 0,
        view: str | Sequence[float] = "30,20",
        cut: bool = False,
        colormap: Literal["viridis", "turbo", "gray"] = "viridis",
        background: str = "white",
    ) -> str | None:
        """Shows the page of ``to_html``: inline in Jupyter (returns None), else written
        to a temporary file opened in the web browser (returns its path)."""

def map(
    cloud: Cloud | str | PathLike[str] | npt.ArrayLike,
    normals: None | npt.ArrayLike | Literal["auto", "file", "estimate"] = None,
    *,
    gripper: str | PathLike[str] | dict[str, Any] = "jaw-100",
    mu: float = 0.5,
    contact_depth: float = 0.001,
    com: Vec3 | None = None,
    peduncle: Vec3 = (0.0, 0.0, 1.0),
    largest_feature: float | None = None,
    mass: float | None = None,
    density: float = 500.0,
    gravity: Vec3 | None = None,
    hold_model: None | str | PathLike[str] = None,
    backend: Literal["auto", "cpu", "gpu"] = "auto",
    adapter: str | None = None,
    reach_cone: None | str | Sequence[float] = None,
    obstacles: None | str | PathLike[str] = None,
    camera: None | Vec3 | Literal["file"] | Sequence[Vec3 | Literal["file"]] = None,
    camera_pixel: float | None = None,
    occlusion_margin: float = 0.002,
    occlusion: Literal["bodies", "strict"] = "bodies",
    complete: Literal["none", "mirror", "symmetry", "box", "cylinder", "prism", "auto"] | None = None,
    pose_noise: None | str | Sequence[float] = None,
    noise_samples: int = 32,
    seed: int = 0,
    directions: int = 4096,
    grid: str | None = None,
    rolls: int = 16,
    radius: None | float | Sequence[float] | str = None,
    units: Literal["m", "mm"] = "m",
    sample: int | None = None,
    knn: int = 20,
    viewpoint: Vec3 | None = None,
    normals_out: None | str | PathLike[str] = None,
    completed_out: None | str | PathLike[str] = None,
    pcd_data: Literal["ascii", "binary", "binary_compressed"] = "binary",
    out: None | str | PathLike[str] = None,
    no_render: bool = False,
    quiet: bool = False,
    measure: str = "q_fs",
    aggregate: str = "max",
    shell: int = 0,
    view: str | Sequence[float] = "30,20",
    views: str | None = None,
    cut: bool = False,
    colormap: Literal["viridis", "turbo", "gray"] = "viridis",
    size: str | Sequence[int] = "1024,768",
    background: str = "white",
    projection: Literal["sphere", "equirect", "mollweide"] = "sphere",
    ply: None | str | PathLike[str] = None,
    glb: None | str | PathLike[str] = None,
    html: None | str | PathLike[str] = None,
) -> Map:
    """Scores every pose on shells about the object (``graspmap map``).

    cloud: a ``Cloud``, a file path, or an (N, 3) array of points (float32 or float64, C- or
    Fortran-ordered) with ``normals`` (N, 3) beside it (estimated when None).
    gripper: a preset name, a TOML file, or a dict of the TOML's keys. mu: friction coefficient.
    contact_depth: the contact patch depth δ (metres). com: centre of mass [mesh volume
    centroid, else point centroid]. peduncle: u_p (PAO and the roll reference).
    largest_feature: L [2 R_max]. mass (kg), density (kg/m³), gravity (its direction) and
    hold_model (a model file): SPEC §16's holding, which adds tau_g, grip_ratio, tip_depth,
    opposition, torque_ratio and p_hold. backend/adapter: the engine. reach_cone: "X,Y,Z,DEG",
    poses outside are unreachable. obstacles: a cloud file whose points collide, never
    contact. camera: the camera(s) of a single view; poses reaching unseen space are
    occluded (SPEC §10). camera_pixel, occlusion_margin, occlusion: as the CLI. complete:
    predict the unseen side of an object on ``plane`` (none, mirror, symmetry, box, cylinder,
    prism, auto; plan: auto), adding the ``predicted`` column; completed_out: write the points with
    the predicted ones (label 0 seen, 1 predicted).
    pose_noise: (T metres, DEG degrees) of robot pose error, with noise_samples samples per
    pose and seed: adds p_ok, p_fc, fca_mean, q_fs_mean, q_fsp_mean (SPEC §11).
    directions, grid, rolls, radius: the pose grid (radius "auto[:STEP]" approaches until
    contact). units, sample, knn, viewpoint: how a file is read. normals_out: write the
    points with the normals used (pcd_data: a .pcd's DATA). out: write map.csv, map.json and
    map.png there as the CLI does (no_render: no map.png). measure, aggregate, shell, view,
    views, cut, colormap, size, background, projection, ply, glb: map.png's picture (and the
    sphere as PLY or glTF), as the CLI's ``render`` options. html: also write the map's
    interactive page there (``Map.to_html``). quiet: accepted.
    """

def load_map(dir: str | PathLike[str]) -> Map:
    """Reads a map folder (``map.csv``, else ``map.parquet``, and ``map.json``)."""

def best(map: Map, measure: str = "q_fs", top: int = 10, min_distance: float | None = None) -> Map:
    """The ``top`` best ``ok`` poses by ``measure``, best first, as a Map of those rows; with
    ``min_distance`` (metres), a pose that close to a better one and within 15° of it is
    left out."""

def colormap(name: Literal["viridis", "turbo", "gray"]) -> npt.NDArray[np.uint8]:
    """The colormap as ``render`` and the page draw it: (256, 3) uint8, row k the colour of
    the value k / 255."""

def command_line(argv: Sequence[str]) -> int:
    """The ``graspmap`` command line run in this process (``argv`` as ``sys.argv``, the
    program's name first): its exit code. A usage error prints clap's message and exits."""

def draw_grasps(
    points: npt.ArrayLike,
    grasps: npt.ArrayLike | None = None,
    widths: Sequence[float] | None = None,
    values: Sequence[float] | None = None,
    segments: Sequence[int] | None = None,
    normals: npt.ArrayLike | None = None,
    gripper: str = "jaw-100",
    camera: tuple[float, float, float] | None = None,
    up: tuple[float, float, float] | None = None,
    title: str = "",
    measure: str = "p_hold",
    size: tuple[int, int] = (1024, 768),
    backend: Literal["auto", "cpu", "gpu"] = "auto",
    out: str | PathLike[str] | None = None,
    side_out: str | PathLike[str] | None = None,
) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]:
    """The pictures ``graspmap plan`` draws, for any ``points`` and ``grasps`` ((K, 7) wrist
    poses px,py,pz,qx,qy,qz,qw, best first): the points by ``segments`` (0 the table, k ≥ 1
    object k, −1 none), each grasp as the gripper's boxes with the fingers at its width,
    coloured by its value in [0, 1] and numbered; from ``camera`` and from the side, as
    (H, W, 4) uint8 arrays, written to ``out`` and ``side_out`` as PNG when given."""

def write_png(image: npt.ArrayLike, path: str | PathLike[str]) -> None:
    """Writes an (H, W, 4) or (H, W, 3) uint8 array as a PNG file (whole or not at all)."""

class Scorer:
    """A scoring engine kept across calls (its GPU device, pipelines and buffers stay open)."""

    def __init__(self, backend: Literal["auto", "cpu", "gpu"] = "auto", adapter: str | None = None) -> None: ...
    @property
    def backend(self) -> tuple[str, str]:
        """("cpu" or "gpu", the adapter's name or the CPU threads)."""
    def score(
        self,
        cloud: Cloud | str | PathLike[str] | npt.ArrayLike,
        poses: npt.ArrayLike,
        normals: npt.ArrayLike | None = None,
        **options: Any,
    ) -> Map:
        """Scores ``poses`` (P, 7): px, py, pz, qx, qy, qz, qw on ``cloud``; takes every option
        of ``map`` but the pose grid (directions, grid, rolls, radius), the picture and the
        engine."""
    def plan(
        self,
        cloud: Cloud | str | PathLike[str] | npt.ArrayLike,
        camera: None | str | tuple[float, float, float] | list[Any] = None,
        segment: Literal["plane", "labels"] = "plane",
        top: int = 5,
        measure: str = "p_hold",
        normals: npt.ArrayLike | None = None,
        coarse: tuple[int, int] = (256, 8),
        rounds: int = 2,
        keep: int = 16,
        min_distance: float = 0.02,
        clearance: float = 0.003,
        plane_tolerance: float = 0.005,
        cluster_tolerance: float = 0.01,
        min_cluster: int = 50,
        table_clearance: float = 0.002,
        support: float = 0.0,
        depth_scale: float = 0.03,
        **options: Any,
    ) -> dict[str, Any]:
        """The best grasps of a scene (SPEC §15), as ``graspmap plan`` finds them (ranked by
        ``p_hold``, contact midpoints ``min_distance`` apart, ``clearance`` metres kept from
        the palm face, fingertips and open pads, ``table_clearance`` from the table; ``support`` > 0: by ``logit(p_hold)`` plus
        ``support · ln(1 + n)``, ``n`` the grasp's ``ok`` neighbours; ``depth_scale``: the best
        64 by ``p_hold`` averaged over the view as seen and that fraction nearer and farther,
        each grasp moved in until it touches, 0 for not): ``object``, ``score``, ``poses``
        (K, 7), each measure, the contacts and holding's columns, ``predicted`` (a contact
        on a point the completion of the unseen side predicted; ``complete="none"`` turns
        it off), ``timings_s``, ``objects`` (each with ``complete_candidates`` and ``complete_note``),
        ``plane`` and ``note`` (why there is no grasp). ``com=[x, y, z]`` is the centre of
        mass of the object whose points come nearest to it (``centre`` in ``objects``); the
        others keep the hull of their points and its shadow's. Safe to call from several
        threads at once."""

def calibrate(
    trials: str | PathLike[str] | Sequence[str | PathLike[str]],
    out: None | str | PathLike[str] = None,
    features: Sequence[str] | None = None,
    l2: float = 1.0,
) -> dict[str, Any]:
    """Fits a ``p_hold`` model (SPEC §16) from executed trials (graspmap-sim's
    ``trials.csv`` or ``picks.csv``, each file or ``object`` an object), as ``graspmap
    calibrate`` does: a logistic regression on ``features`` [the shipped model's], with
    leave-one-object-out ROC AUC in ``validation``; written to ``out`` when given (``map``'s
    ``hold_model=`` reads it). Returns the model's JSON."""

def load_mesh(
    path: str | PathLike[str], units: Literal["m", "mm"] = "m"
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
    """Reads a triangle mesh (PLY, OBJ, STL) as the CLI's readers do: ``(vertices, faces)``,
    (V, 3) metres and (F, 3) vertex indices. A file without faces raises ``ValueError``."""

def gripper_json(spec: str) -> str:
    """A gripper (preset name, TOML file, or its keys as JSON) as JSON: SPEC §14's boxes
    (``pad``, ``palm``, ``finger``), ``force`` and, for SPEC §2's jaw, its six keys
    (``graspmap.gripper`` reads it)."""

def quiet_window_system() -> None:
    """Points an unset or invalid ``XDG_RUNTIME_DIR`` at a private empty folder, as the CLI
    does, so that Mesa's window-system probing prints nothing on a headless machine."""

def gather_meshes(inputs: Sequence[str | PathLike[str]]) -> list[PathLike[str]]:
    """The meshes ``inputs`` name, as ``graspmap batch`` lists its objects: files, each PLY,
    OBJ or STL file of a folder, each row of a manifest CSV; sorted, each once, stems
    distinct."""

def shard(spec: str, shards: int | None = None) -> tuple[int, int]:
    """``"K/N"`` or ``"auto"`` (Slurm job array, Kubernetes Indexed Job of ``shards``) as a
    0-based ``(index, count)``, as ``graspmap batch --shard`` reads it."""

def gripper_toml(spec: str) -> str:
    """A gripper (preset name, TOML file, or its keys as JSON) as TOML, in the form it was
    given."""

def parquet_bytes(columns: Sequence[tuple[str, Any]]) -> bytes:
    """A Parquet file's bytes of ``(name, values)`` columns (int64 or float32 arrays, or
    lists of str), as ``map.parquet`` is written."""

def ranking(values: Sequence[float], outcome: Sequence[bool]) -> dict[str, Any]:
    """How well ``values`` (higher is better, ties by position) rank ``outcome``:
    ``{"top": {k: success of the best k for k in 1, 5, 10, 20}, "auc": ROC AUC or None}``,
    as ``graspmap validate`` computes them."""

RANKED_MEASURES: list[tuple[str, bool]]
"""The measures ranked against physical outcomes: each map column and whether a lower value
is the better grasp."""

def options_table() -> list[dict[str, Any]]:
    """The library's table of options (what ``map`` and ``Scorer.score`` take): ``name``,
    ``group``, ``default``, ``help``, ``value``, ``choices``, ``repeated``, ``page`` (the
    page's ``Map.to_html`` takes it too)."""

DEFAULT_FORCE: float
"""Each finger's closing force, newtons, of a gripper whose TOML has no ``force`` (SPEC §13)."""

def outcomes(
    ok: Sequence[bool],
    blocked: Sequence[bool],
    held: Sequence[bool],
    stable: Sequence[bool] | None,
    columns: Sequence[tuple[str, Sequence[float]]],
) -> dict[str, Any]:
    """The measure ``columns`` ranked against ``held`` over the executed ``ok`` trials, as
    ``graspmap validate`` reports them: ``blocked``, ``executed_ok``, ``random_ok``,
    ``random_ok_stable`` and ``held`` (per measure, its ``ranking``)."""
