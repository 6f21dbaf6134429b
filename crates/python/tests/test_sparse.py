"""Narrow-band sparse grids: `sparse_sdf` equals `levelsets sdf --narrow-band` and, in the band,
the dense `sdf_grid` bit for bit; lookups, dense regions, the zero level set; OpenVDB export."""

import os

import numpy as np
import pytest

import levelsets as ls
from test_cli_equal import same_bits


def dense_of(sparse):
    """Every sample of the sparse grid as a dense array, built from its arrays alone."""
    b = sparse.brick
    nx, ny, nz = sparse.dims
    tx, ty, tz = sparse.tile_sign.shape
    full = np.repeat(np.repeat(np.repeat(sparse.tile_sign.astype(np.float32), b, 0), b, 1), b, 2) * sparse.band
    for c, v in zip(sparse.coords, sparse.values):
        i, j, k = c * b
        full[i : i + b, j : j + b, k : k + b] = v
    return full[:nx, :ny, :nz]


@pytest.mark.parametrize("name", ["armadillo.off", "teapot_open.obj"])
def test_sparse_equals_cli_and_dense(cli, assets, tmp_path, name):
    path = assets / name
    mesh = ls.Mesh.load(path)
    s = ls.sparse_sdf(mesh, samples_x=72, narrow_band=3.0)
    out = cli("sdf", path, "--samples-x", 72, "--narrow-band", 3, "-o", tmp_path / "s.npz", "--json", "--quiet")
    assert out["bricks_stored"] == len(s.coords) and out["band"] == pytest.approx(s.band)
    f = np.load(tmp_path / "s.npz")
    assert sorted(f.files) == sorted(["origin", "spacing", "dims", "brick", "coords", "values", "band", "tile_sign"])
    assert f["coords"].dtype == np.int32 and f["values"].dtype == np.float32 and f["tile_sign"].dtype == np.int8
    np.testing.assert_array_equal(f["coords"], s.coords)
    same_bits(f["values"], s.values)
    np.testing.assert_array_equal(f["tile_sign"], s.tile_sign)
    assert tuple(f["dims"]) == s.dims and int(f["brick"]) == s.brick
    loaded = ls.SparseSdf.load(tmp_path / "s.npz")
    same_bits(loaded.values, s.values)
    dense = ls.sdf_grid(mesh, samples_x=72)
    assert dense.values.shape == s.dims
    mine = dense_of(s)
    band = np.abs(dense.values) <= s.band
    same_bits(mine[band], dense.values[band])
    assert np.array_equal(np.signbit(mine), np.signbit(dense.values))
    same_bits(s.to_dense(), mine)
    same_bits(s.to_dense(((3, 4, 5), (20, 30, 40))), mine[3:21, 4:31, 5:41])
    # Trilinear lookups: the dense grid's where all eight corners lie in the band.
    rng = np.random.default_rng(2)
    lo, hi = np.asarray(dense.origin), np.asarray(dense.origin) + dense.spacing * (np.asarray(dense.dims) - 1)
    pts = (lo + (hi - lo) * rng.random((20000, 3))).astype(np.float32)
    want, got = dense.sample(pts), s.sample(pts)
    near = np.abs(want) < s.band - 1.8 * dense.spacing
    assert near.sum() > 100
    same_bits(got[near], want[near])
    assert np.array_equal(got < 0, want < 0)


def test_zero_level_set_and_errors(tmp_path, assets):
    mesh = ls.Mesh.load(assets / "sphere_642.obj")
    s = ls.sparse_sdf(mesh, samples_x=48, narrow_band=1.5)
    m = s.zero_level_set()
    r = np.linalg.norm(m.vertices - m.vertices.mean(0), axis=1)
    assert len(m.faces) > 1000 and np.abs(r - r.mean()).max() < 0.05 * r.mean()
    with pytest.raises(FileNotFoundError):
        ls.SparseSdf.load(tmp_path / "missing.npz")
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="bad.npz"):
        ls.SparseSdf.load(tmp_path / "bad.npz")
    np.savez(tmp_path / "dense.npz", values=np.zeros((2, 2, 2), np.float32))
    with pytest.raises(ValueError, match="origin"):
        ls.SparseSdf.load(tmp_path / "dense.npz")
    with pytest.raises(ValueError, match="narrow_band"):
        ls.sparse_sdf(mesh, narrow_band=0.5)
    with pytest.raises(MemoryError):
        ls.sparse_sdf(mesh, samples_x=512, max_memory=1000)
    s.save(tmp_path / "again.npz")
    same_bits(ls.SparseSdf.load(tmp_path / "again.npz").values, s.values)


def test_sdf_collider_on_a_sparse_grid_equals_the_cli(cli, assets):
    a, b = assets / "armadillo.off", assets / "sphere_642.obj"
    place = dict(scale=30.0, translate=[0.0, 20.0, 0.0])
    sc = ls.SdfCollider(ls.Mesh.load(a), ls.Mesh.load(b), samples_x=80, narrow_band=3.0)
    got = sc.query(**place, indices=True)
    want = cli("collide", a, b, "--scale", 30, "--translate", "0,20,0", "--method", "sdf", "--samples-x", 80,
               "--narrow-band", 3, "--backend", "cpu", "--indices", "--json", "--quiet")
    assert got["sdf"]["b_in_a_indices"] == want["sdf"]["b_in_a_indices"] and got["sdf"]["b_in_a"] > 10
    assert got["force"]["total"] == pytest.approx(want["force"]["total"], rel=1e-5)
    assert got["sdf"]["narrow_band"] == 3.0
    with pytest.raises(ValueError, match="trilinear"):
        sc.query(**place, interp="idw")


def _openvdb():
    for name in ("openvdb", "pyopenvdb"):
        try:
            return __import__(name)
        except ImportError:
            pass
    if os.environ.get("LEVELSETS_REQUIRE_OPENVDB"):
        raise AssertionError("LEVELSETS_REQUIRE_OPENVDB is set but no OpenVDB bindings import")
    pytest.skip("no OpenVDB Python bindings (Debian: python3-openvdb)")


def test_openvdb_round_trip(tmp_path, assets):
    vdb = _openvdb()
    s = ls.sparse_sdf(ls.Mesh.load(assets / "armadillo.off"), samples_x=64, narrow_band=3.0)
    grid = ls.to_openvdb(s, tmp_path / "a.vdb")
    back = vdb.read(str(tmp_path / "a.vdb"), "sdf")
    assert back.gridClass == vdb.GridClass.LEVEL_SET
    assert back.background == pytest.approx(s.band)
    dense = dense_of(s)
    lo = np.zeros(3, int)
    hi = np.asarray(s.dims) - 1
    out = np.zeros(s.dims, np.float32)
    back.copyToArray(out, ijk=tuple(int(v) for v in lo))
    # Every sample: stored ones as stored, the rest ±band by their brick's sign.
    np.testing.assert_array_equal(out, dense)
    # The transform puts voxel (i, j, k) at origin + spacing·(i, j, k).
    for ijk in [(0, 0, 0), tuple(int(v) for v in hi), (5, 7, 11)]:
        w = np.asarray(back.transform.indexToWorld(ijk))
        assert np.allclose(w, np.asarray(s.origin) + s.spacing * np.asarray(ijk), atol=1e-4)
    # Active voxels: every sample within the band is active.
    assert grid.activeVoxelCount() >= int((np.abs(dense) < s.band).sum())
