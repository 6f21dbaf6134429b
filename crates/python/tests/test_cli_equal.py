"""Every binding's values equal the CLI's bit for bit on the repository's meshes (copies of the
shared test shapes): the module adds no arithmetic of its own."""

import json

import numpy as np
import pytest

import levelsets as ls

# Closed (parity signs), closed and knotted, an open teapot (winding numbers), a scan with holes.
MESHES = ["armadillo.off", "bunny.off", "knot.off", "teapot_open.obj", "spot.ply"]


def same_bits(a, b):
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype
    assert np.array_equal(a.view(np.uint32), b.view(np.uint32)), f"{np.sum(a != b)} values differ"


def random_points(mesh, n, seed):
    rng = np.random.default_rng(seed)
    v = mesh.vertices
    lo, hi = v.min(0), v.max(0)
    pad = 0.1 * (hi - lo)
    return (lo - pad + (hi - lo + 2 * pad) * rng.random((n, 3))).astype(np.float32)


@pytest.mark.parametrize("name", MESHES)
def test_sdf_grid_and_points(cli, assets, tmp_path, name):
    path = assets / name
    mesh = ls.Mesh.load(path)
    out = tmp_path / "g.npy"
    cli("sdf", path, "-o", out, "--samples-x", 40, "--backend", "cpu", "--vff", tmp_path / "v.npy", "--json", "--quiet")
    g = ls.sdf_grid(mesh, samples_x=40, vff=True)
    same_bits(g.values, np.load(out))
    same_bits(g.vff, np.load(tmp_path / "v.npy"))
    info = json.loads(out.with_suffix(".json").read_text())
    assert g.origin.tolist() == info["origin"] and g.spacing == np.float32(info["spacing"])
    assert list(g.dims) == info["dims"] and g.sign == info["sign"]
    values, origin, spacing = g
    assert values is not None and origin.shape == (3,) and spacing == g.spacing

    pts = random_points(mesh, 20_000, 1)
    np.save(tmp_path / "p.npy", pts)
    cli("sdf", path, "--points", tmp_path / "p.npy", "-o", tmp_path / "d.npy", "--json", "--quiet")
    md = ls.MeshDistance(mesh)
    d = md.signed_distance(pts)
    same_bits(d, np.load(tmp_path / "d.npy"))
    # float64 input and a strided float32 view give the same answers as the borrowed array.
    same_bits(md.signed_distance(pts.astype(np.float64)), d)
    wide = np.zeros((len(pts), 6), np.float32)
    wide[:, ::2] = pts
    same_bits(md.signed_distance(wide[:, ::2]), d)
    assert np.array_equal(md.contains(pts), d < 0)
    # Closest points: at the distance |φ| from each point.
    c, tri, feat = md.closest_points(pts[:2000])
    np.testing.assert_allclose(np.linalg.norm(c - pts[:2000], axis=1), np.abs(d[:2000]), rtol=1e-5, atol=1e-6)
    assert tri.max() < mesh.face_count and feat.max() <= 6


@pytest.mark.parametrize("name", ["bunny.off", "spot.ply"])
def test_diffcoords_and_smooth(cli, assets, tmp_path, name):
    path = assets / name
    mesh = ls.Mesh.load(path)
    cli("diffcoords", path, "-o", tmp_path / "c.ply", "--values", tmp_path / "d.npy", "--json", "--quiet")
    same_bits(ls.diffcoords(mesh), np.load(tmp_path / "d.npy"))
    for mode, extra, kw in [
        ("taubin", [], {}),
        ("shrink", ["--lambda", "0.3"], {"lam": 0.3}),
        ("inflate", ["--schedule", "3x0.1,0.2"], {"schedule": "3x0.1,0.2"}),
    ]:
        out = tmp_path / f"{mode}.ply"
        cli("smooth", path, "-o", out, "--mode", mode, *extra, "--iterations", 7, "--backend", "cpu", "--json", "--quiet")
        s = ls.smooth(mesh, mode, iterations=7, **kw)
        same_bits(s.vertices, ls.Mesh.load(out).vertices)
        assert np.array_equal(s.faces, mesh.faces)


@pytest.mark.parametrize("name", ["armadillo.off", "teapot_open.obj"])
def test_info(cli, assets, name):
    want = cli("info", assets / name, "--json")
    got = ls.Mesh.load(assets / name).info()
    for k in ("mesh", "ms"):
        want.pop(k)
    assert got == want


def test_samples(cli, assets, tmp_path):
    path = assets / "bunny.off"
    mesh = ls.Mesh.load(path)
    cli("sample-sdf", path, "-o", tmp_path / "s.npz", "-n", 30_000, "--seed", 7, "--closest", "--normalize", "box", "--json", "--quiet")
    want = np.load(tmp_path / "s.npz")
    got = ls.sample_sdf(mesh, n=30_000, seed=7, closest=True, normalize="box")
    assert sorted(got) == sorted(want.files)
    for k in want.files:
        same_bits(got[k], want[k])
    cli("sample-points", path, "-n", 5000, "-o", tmp_path / "c.xyz", "--seed", 3)
    text = np.loadtxt(tmp_path / "c.xyz").astype(np.float32)
    p, n = ls.sample_points(mesh, 5000, seed=3)
    same_bits(p, np.ascontiguousarray(text[:, :3]))
    same_bits(n, np.ascontiguousarray(text[:, 3:]))


def strip_ms(v):
    if isinstance(v, dict):
        return {k: strip_ms(x) for k, x in v.items() if not k.endswith("ms")}
    return v


@pytest.mark.parametrize("scale,rotate,translate", [(20.0, (0, 0, 0), (0, 0, 0)), (15.0, (10, 20, 30), (30, -5, 2)), (5.0, (0, 0, 0), (500, 0, 0))])
def test_colliders(cli, assets, scale, rotate, translate):
    a, b = assets / "armadillo.off", assets / "sphere_642.obj"
    flags = ["--scale", scale, "--rotate", ",".join(map(str, rotate)), "--translate", ",".join(map(str, translate))]
    ma, mb = ls.Mesh.load(a), ls.Mesh.load(b)
    want = cli("collide", a, b, "--method", "mesh", *flags, "--indices", "--json", "--quiet")
    got = ls.MeshCollider(ma, mb).query(scale=scale, rotate=rotate, translate=translate, indices=True)
    assert strip_ms(got) == strip_ms(want)
    want = cli("collide", a, b, "--method", "sdf", *flags, "--samples-x", 48, "--backend", "cpu", "--no-cache", "--indices", "--json", "--quiet")
    got = ls.SdfCollider(ma, mb, samples_x=48).query(scale=scale, rotate=rotate, translate=translate, indices=True)
    assert strip_ms(got) == strip_ms(want)
