"""Type stubs of the extension module (see each function's docstring for units and conventions)."""

from os import PathLike
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
F32 = npt.NDArray[np.float32]
Path = Union[str, "PathLike[str]"]

class Mesh:
    """A triangle mesh: float32 vertices (n, 3) and counter-clockwise triangles (m, 3)."""

    def __init__(self, vertices: ArrayLike, faces: ArrayLike) -> None:
        """From float32/float64 (n, 3) vertices and integer (m, 3) faces; ValueError names the
        argument that is wrong (shape, dtype, a NaN, an index out of range)."""
    @staticmethod
    def load(path: Path, merge: bool = False, orient: bool = False) -> "Mesh":
        """Reads .obj, .off, .ply or .stl; ``merge`` joins bit-identical vertices, ``orient``
        makes the orientation consistent and outward (the CLI's --merge, --orient)."""
    @staticmethod
    def from_bytes(data: bytes, name: str, merge: bool = False, orient: bool = False) -> "Mesh":
        """Parses a mesh file's bytes; ``name``'s extension gives the format."""
    def save(self, path: Path) -> None:
        """Writes .obj, .ply or .stl (by the extension)."""
    @property
    def vertices(self) -> F32:
        """float32 (n, 3), a copy."""
    @property
    def faces(self) -> npt.NDArray[np.uint32]:
        """uint32 (m, 3), a copy."""
    @property
    def vertex_count(self) -> int: ...
    @property
    def face_count(self) -> int: ...
    def info(self) -> Dict[str, Any]:
        """The keys of ``levelsets info --json`` (without ``mesh`` and ``ms``)."""

class MeshDistance:
    """A mesh prepared for exact queries (BVH; sign by ray parity or winding number)."""

    def __init__(self, mesh: Mesh, sign: str = "auto") -> None:
        """``sign``: "auto" (parity on a closed, consistently oriented, non-self-intersecting
        mesh, else winding), "parity" or "winding"."""
    @property
    def sign(self) -> str:
        """The method in use: "parity" or "winding"."""
    @property
    def reason(self) -> str:
        """Why "auto" chose it."""
    def signed_distance(self, points: ArrayLike) -> F32:
        """float32 (n,): exact signed distance, mesh units, negative inside."""
    def closest_points(self, points: ArrayLike) -> Tuple[F32, npt.NDArray[np.int64], npt.NDArray[np.uint8]]:
        """(closest (n, 3), triangle (n,), feature (n,): 0 face, 1-3 edges ab/bc/ca, 4-6 corners a/b/c)."""
    def contains(self, points: ArrayLike) -> npt.NDArray[np.bool_]:
        """bool (n,): inside the mesh."""
    def query(self, points: ArrayLike, fields: Optional[List[str]] = None) -> Dict[str, npt.NDArray[Any]]:
        """Per-point records as ``levelsets query`` writes them: distance float32 (n,), closest,
        barycentric, normal float32 (n, 3), triangle, mesh int32 (n,); ``fields`` picks some."""
    def refit(self, vertices: ArrayLike) -> Dict[str, Any]:
        """New positions of the same mesh's vertices: the tree refit (rebuilt past twice a fresh
        build's cost). Returns {"cost", "fresh_cost", "rebuilt"}."""

class Scene:
    """Meshes placed as instances; records name the nearest instance (``mesh``), distances are
    negative inside any instance."""

    def __init__(self) -> None: ...
    @staticmethod
    def load(path: Path, sign: str = "auto") -> "Scene":
        """A scene file: {"instances": [{"mesh": PATH, "translate", "rotate", "scale"}, ...]}."""
    def add(
        self,
        mesh: Mesh,
        transform: Optional[ArrayLike] = None,
        translate: Sequence[float] = (0.0, 0.0, 0.0),
        rotate: Sequence[float] = (0.0, 0.0, 0.0),
        scale: float = 1.0,
        sign: str = "auto",
    ) -> int:
        """Places ``mesh`` (collide's placement about its box centre, or ``transform``, a 4x4
        uniform-scale-rotation-translation matrix); the instance's index."""
    def set_placement(
        self,
        index: int,
        translate: Sequence[float] = (0.0, 0.0, 0.0),
        rotate: Sequence[float] = (0.0, 0.0, 0.0),
        scale: float = 1.0,
    ) -> None:
        """Moves an instance (only the scene's top level is updated)."""
    def __len__(self) -> int: ...
    @property
    def sign(self) -> List[str]:
        """Each mesh's sign method."""
    def query(self, points: ArrayLike, fields: Optional[List[str]] = None) -> Dict[str, npt.NDArray[Any]]:
        """Per-point records against the nearest instance, as MeshDistance.query."""

class SdfGrid:
    """φ on a regular grid: sample (i, j, k) at origin + spacing·(i, j, k). Unpacks as
    ``values, origin, spacing``."""

    @property
    def values(self) -> F32:
        """float32 (nx, ny, nz), negative inside."""
    @property
    def vff(self) -> Optional[F32]:
        """float32 (nx, ny, nz, 3): unit vector to the nearest surface point, or None."""
    @property
    def origin(self) -> F32:
        """float32 (3,)."""
    @property
    def spacing(self) -> float: ...
    @property
    def dims(self) -> Tuple[int, int, int]: ...
    @property
    def sign(self) -> str: ...
    def sample(self, points: ArrayLike, interp: str = "trilinear") -> F32:
        """float32 (n,): interpolated φ ("trilinear" or "idw"), NaN outside the grid."""
    def __iter__(self) -> Iterator[Any]: ...

def sdf_grid(
    mesh: Mesh,
    samples_x: int = 64,
    padding: Optional[float] = None,
    vff: bool = False,
    sign: str = "auto",
    max_memory: Optional[int] = None,
) -> SdfGrid:
    """The exact grid of ``levelsets sdf --samples-x N`` on the box padded by ``padding`` mesh
    units (default 5 % of the largest side); MemoryError above ``max_memory`` bytes (default a
    quarter of physical memory)."""

class SparseSdf:
    """A narrow-band sparse grid (SPEC's layout): bricks of ``brick`` samples near the surface
    stored, every other brick one sign. Stored samples within ``band`` of the surface are exact,
    farther ones ±band."""

    @staticmethod
    def load(path: Path) -> "SparseSdf":
        """Reads ``levelsets sdf --narrow-band``'s ``.npz``."""
    def save(self, path: Path) -> None: ...
    def sample(self, points: ArrayLike) -> F32:
        """float32 (n,): trilinear φ, NaN outside the grid (the dense grid's bits in the band)."""
    def to_dense(
        self,
        region: Optional[Tuple[Tuple[int, int, int], Tuple[int, int, int]]] = None,
        max_memory: Optional[int] = None,
    ) -> F32:
        """float32 samples ``lo ..= hi`` (inclusive; all by default): exact in the band, ±band elsewhere."""
    def zero_level_set(self) -> Mesh:
        """Marching cubes over the stored bricks, welded (the dense grid's ``--mesh-out``)."""
    @property
    def origin(self) -> F32: ...
    @property
    def spacing(self) -> float: ...
    @property
    def dims(self) -> Tuple[int, int, int]: ...
    @property
    def brick(self) -> int: ...
    @property
    def band(self) -> float: ...
    @property
    def coords(self) -> npt.NDArray[np.int32]: ...
    @property
    def values(self) -> F32: ...
    @property
    def tile_sign(self) -> npt.NDArray[np.int8]: ...

def sparse_sdf(
    mesh: Mesh,
    samples_x: int = 256,
    narrow_band: float = 3.0,
    padding: Optional[float] = None,
    sign: str = "auto",
    brick: int = 8,
    max_memory: Optional[int] = None,
) -> SparseSdf:
    """The grid of ``levelsets sdf --samples-x N --narrow-band K``: exact within ``narrow_band``
    samples of the surface; MemoryError above ``max_memory`` bytes."""

class MeshPair:
    """Two meshes prepared once (trees and sign structures) for many placements of B; each
    distance starts from the last query's witness triangles, as physics steps need."""

    def __init__(self, a: Mesh, b: Mesh, sign: str = "auto", occupancy: bool = False) -> None:
        """``occupancy=True`` also builds both meshes' occupancy cells: a slower build, after
        which queries of crossing meshes are faster (the same answers)."""
    @property
    def build_ms(self) -> float:
        """Milliseconds the trees took to build."""
    def query(
        self,
        scale: float = 1.0,
        rotate: Sequence[float] = (0.0, 0.0, 0.0),
        translate: Sequence[float] = (0.0, 0.0, 0.0),
        sweep: Optional[Sequence[float]] = None,
        sweep_turn: Optional[Sequence[float]] = None,
    ) -> Dict[str, Any]:
        """The record of ``distance A B --json`` for B placed so (``ms`` holds ``query``);
        ``toi`` with ``sweep`` and/or ``sweep_turn`` (degrees, a rotation vector about B's centre)."""
    def distance(
        self,
        scale: float = 1.0,
        rotate: Sequence[float] = (0.0, 0.0, 0.0),
        translate: Sequence[float] = (0.0, 0.0, 0.0),
        warm: bool = True,
    ) -> float:
        """The surfaces' exact distance alone (no depth or contacts); ``warm=False`` searches
        without the last query's witnesses, as a first query does."""

def mesh_distance(
    a: Mesh,
    b: Mesh,
    scale: float = 1.0,
    rotate: Sequence[float] = (0.0, 0.0, 0.0),
    translate: Sequence[float] = (0.0, 0.0, 0.0),
    sweep: Optional[Sequence[float]] = None,
    sign: str = "auto",
    sweep_turn: Optional[Sequence[float]] = None,
) -> Dict[str, Any]:
    """The record of ``levelsets distance A B --json``: the exact distance between the surfaces
    (B placed as ``collide`` places it) with its witnesses, and where the solids overlap the
    certified depth, the deepest point and contacts; ``toi`` with ``sweep`` (B moving by it)
    and/or ``sweep_turn`` (B turning by that rotation vector in degrees about its box centre)."""

def diffcoords(mesh: Mesh) -> F32:
    """float32 (n, 3): δ_i = v_i − the mean of its one-ring."""

def smooth(
    mesh: Mesh,
    mode: str = "taubin",
    lam: Optional[float] = None,
    mu: Optional[float] = None,
    iterations: int = 10,
    schedule: Optional[str] = None,
) -> Mesh:
    """"shrink" (v − λδ), "inflate" (v + μδ, − λδ) or "taubin" (− λδ, + μδ), ``iterations``
    times; defaults as the CLI's; ``schedule`` such as "10x0.1,0.5" sets λ per iteration."""

class MeshCollider:
    """Contact of B with A by the meshes (containment both ways, surface crossings)."""

    def __init__(self, a: Mesh, b: Mesh, sign: str = "auto") -> None: ...
    def query(
        self,
        scale: float = 1.0,
        rotate: Tuple[float, float, float] = (0.0, 0.0, 0.0),
        translate: Tuple[float, float, float] = (0.0, 0.0, 0.0),
        k: float = 1.0,
        indices: bool = False,
    ) -> Dict[str, Any]:
        """The dict of ``collide --method mesh --json``: ``mesh``, ``aabb_overlap``, ``distance`` (the surfaces' exact distance and witnesses), ``force``, ``ms``."""

class SdfCollider:
    """Contact of B with A by A's baked grid and force field; with ``narrow_band`` a sparse grid
    (``collide --narrow-band``), the force along φ's gradient."""

    def __init__(
        self,
        a: Mesh,
        b: Mesh,
        samples_x: int = 64,
        padding: Optional[float] = None,
        sign: str = "auto",
        max_memory: Optional[int] = None,
        narrow_band: Optional[float] = None,
    ) -> None: ...
    def query(
        self,
        scale: float = 1.0,
        rotate: Tuple[float, float, float] = (0.0, 0.0, 0.0),
        translate: Tuple[float, float, float] = (0.0, 0.0, 0.0),
        interp: str = "trilinear",
        k: float = 1.0,
        indices: bool = False,
    ) -> Dict[str, Any]:
        """The dict of ``collide --method sdf --json --backend cpu``: ``sdf``, ``aabb_overlap``, ``force``, ``ms``."""

def sample_points(mesh: Mesh, n: int, seed: int = 0) -> Tuple[F32, F32]:
    """(points, normals), float32 (n, 3): uniform on the surface, as ``sample-points``."""

def sample_sdf(
    mesh: Mesh,
    n: int = 250000,
    near: float = 0.95,
    sigma: Tuple[float, float] = (0.05, 0.0158),
    normalize: str = "sphere",
    seed: int = 0,
    closest: bool = False,
) -> Dict[str, F32]:
    """DeepSDF samples with exact signed distances, the arrays of ``sample-sdf``'s .npz:
    ``pos``/``neg`` (k, 4) = x, y, z, sdf in the normalised frame x_n = (x + offset)·scale,
    ``scale``, ``offset``; with ``closest``, ``{pos,neg}_{closest,normals}`` (k, 3)."""
