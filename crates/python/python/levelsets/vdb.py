"""OpenVDB export of a sparse grid: ``to_openvdb(sparse, path=None)`` builds an
``openvdb.FloatGrid`` level set and, given a path, writes the ``.vdb`` Blender and Houdini read.

It needs the OpenVDB Python bindings: Debian/Ubuntu's ``python3-openvdb`` (module ``pyopenvdb``,
for the system Python) or a PyPI build (module ``openvdb``).
"""

from typing import Any, Optional, Union
import os

import numpy as np

from ._levelsets import SparseSdf


def _openvdb() -> Any:
    try:
        import openvdb  # type: ignore[import-not-found]

        return openvdb
    except ImportError:
        pass
    try:
        import pyopenvdb  # type: ignore[import-not-found]

        return pyopenvdb
    except ImportError as e:
        raise ImportError(
            "to_openvdb needs the OpenVDB Python bindings (Debian: apt install python3-openvdb, "
            "for the system python3)"
        ) from e


def to_openvdb(
    sparse: Union[SparseSdf, str, "os.PathLike[str]"],
    path: Optional[Union[str, "os.PathLike[str]"]] = None,
    name: str = "sdf",
) -> Any:
    """The sparse grid (or the ``.npz`` at that path) as an OpenVDB level set: a ``FloatGrid`` of
    class LEVEL_SET, background ``band``, voxel (i, j, k) at ``origin + spacing·(i, j, k)`` (the
    transform: voxel size ``spacing``, translated to ``origin``), the stored bricks' samples as
    active voxels (those at +band, the background, inactive), the bricks wholly inside as
    inactive voxels at −band. Written to ``path`` (``.vdb``) when given. Returns the grid."""
    vdb = _openvdb()
    if not isinstance(sparse, SparseSdf):
        sparse = SparseSdf.load(sparse)
    band = float(sparse.band)
    h = float(sparse.spacing)
    o = [float(v) for v in sparse.origin]
    grid = vdb.FloatGrid(background=band)
    grid.name = name
    grid.gridClass = vdb.GridClass.LEVEL_SET
    # OpenVDB's matrices act on row vectors: the translation is the last row.
    grid.transform = vdb.createLinearTransform(
        [[h, 0.0, 0.0, 0.0], [0.0, h, 0.0, 0.0], [0.0, 0.0, h, 0.0], [o[0], o[1], o[2], 1.0]]
    )
    b = int(sparse.brick)
    dims = np.asarray(sparse.dims, dtype=np.int64)
    coords = np.asarray(sparse.coords, dtype=np.int64)
    values = np.asarray(sparse.values, dtype=np.float32)
    signs = np.asarray(sparse.tile_sign)
    for inside in np.argwhere(signs < 0):
        lo = inside * b
        hi = np.minimum(lo + b, dims) - 1
        grid.fill(tuple(int(v) for v in lo), tuple(int(v) for v in hi), -band, False)
    # Padding past the grid's dims is left out; samples at +band equal the background and stay
    # inactive.
    for c, v in zip(coords, values):
        lo = c * b
        ext = np.minimum(lo + b, dims) - lo
        block = np.ascontiguousarray(v[: ext[0], : ext[1], : ext[2]])
        grid.copyFromArray(block, ijk=tuple(int(x) for x in lo), tolerance=0.0)
    if path is not None:
        # Written beside and renamed into place: no reader sees a partial file.
        final = os.fspath(path)
        tmp = os.path.join(os.path.dirname(final) or ".", "." + os.path.basename(final) + ".tmp")
        try:
            vdb.write(tmp, grids=[grid])
            os.replace(tmp, final)
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
    return grid
