"""levelsets for Python: exact signed distances, SDF grids, Taubin smoothing, collision and
DeepSDF-style training samples for triangle meshes, computed by levelsets' Rust geometry crate.

Conventions (as the CLI's): float32 positions in the mesh's own units, triangles counter-clockwise
seen from outside, signed distances negative inside. Arrays go in as numpy float32/float64
(n, 3) (float32 C-contiguous points are read in place) and come back as numpy arrays. Long calls
release the GIL and use every core; set ``RAYON_NUM_THREADS`` before the first call to cap them.

The dataset pipeline (one mesh a task, on Ray or a local process pool) is ``levelsets.dataset``.
"""

from ._levelsets import (
    Mesh,
    MeshCollider,
    MeshDistance,
    MeshPair,
    Scene,
    SdfCollider,
    SdfGrid,
    SparseSdf,
    __version__,
    diffcoords,
    mesh_distance,
    sample_points,
    sample_sdf,
    sdf_grid,
    smooth,
    sparse_sdf,
)
from .vdb import to_openvdb

__all__ = [
    "Mesh",
    "MeshCollider",
    "MeshDistance",
    "MeshPair",
    "Scene",
    "SdfCollider",
    "SdfGrid",
    "SparseSdf",
    "__version__",
    "diffcoords",
    "mesh_distance",
    "sample_points",
    "sample_sdf",
    "sdf_grid",
    "smooth",
    "sparse_sdf",
    "to_openvdb",
]
