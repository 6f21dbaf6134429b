"""DeepSDF samples against brute force in numpy: every distance against the closest point over
all triangles, every sign against the winding number, and the counts the options ask for."""

import numpy as np
import pytest

import levelsets as ls
from brute import point_triangle_distance, winding_number


@pytest.mark.parametrize("name,normalize", [("sphere_162.off", "sphere"), ("knot.off", "box"), ("teapot_open.obj", "sphere")])
def test_against_brute_force(assets, name, normalize):
    mesh = ls.Mesh.load(assets / name)
    n = 3000
    s = ls.sample_sdf(mesh, n=n, seed=11, normalize=normalize, closest=True)
    rows = np.concatenate([s["pos"], s["neg"]]).astype(np.float64)
    assert len(rows) == n and np.all(s["pos"][:, 3] >= 0) and np.all(s["neg"][:, 3] < 0)
    v = (mesh.vertices.astype(np.float64) + s["offset"]) * s["scale"]
    if normalize == "sphere":
        assert abs(np.max(np.linalg.norm(v - (v.min(0) + v.max(0)) / 2, axis=1)) - 1) < 1e-5
    else:
        assert abs(np.max(v.max(0) - v.min(0)) - 2) < 1e-5
    f = mesh.faces
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    brute = np.min(point_triangle_distance(rows[:, :3], a, b, c), axis=1)
    np.testing.assert_allclose(np.abs(rows[:, 3]), brute, rtol=1e-4, atol=2e-6)
    w = winding_number(rows[:, :3], a, b, c)
    far = brute > 1e-3  # the sign of a point on the surface is either
    inside = w > 0.5
    assert np.array_equal((rows[:, 3] < 0)[far], inside[far])
    # Closest points lie at |φ| from their sample.
    closest = np.concatenate([s["pos_closest"], s["neg_closest"]])
    np.testing.assert_allclose(np.linalg.norm(closest - rows[:, :3], axis=1), np.abs(rows[:, 3]), rtol=1e-4, atol=2e-6)
    normals = np.concatenate([s["pos_normals"], s["neg_normals"]])
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1, atol=1e-5)


def test_near_and_uniform_split(assets):
    mesh = ls.Mesh.load(assets / "bunny.off")
    s = ls.sample_sdf(mesh, n=20_000, near=0.5, sigma=(0.0, 0.0), seed=2)
    d = np.concatenate([s["pos"][:, 3], s["neg"][:, 3]])
    # σ = 0: the near half lies on the surface; the uniform half mostly does not.
    assert np.sum(np.abs(d) < 1e-5) >= 10_000
    assert np.sum(np.abs(d) > 1e-3) >= 9_000
    xyz = np.concatenate([s["pos"][:, :3], s["neg"][:, :3]])
    assert xyz.min() >= -1 and xyz.max() <= 1
    # Two noise scales: the median |φ| of the near samples follows σ.
    s1 = ls.sample_sdf(mesh, n=20_000, near=1.0, sigma=(0.02, 0.02), seed=2)
    s2 = ls.sample_sdf(mesh, n=20_000, near=1.0, sigma=(0.002, 0.002), seed=2)
    m1 = np.median(np.abs(np.concatenate([s1["pos"][:, 3], s1["neg"][:, 3]])))
    m2 = np.median(np.abs(np.concatenate([s2["pos"][:, 3], s2["neg"][:, 3]])))
    assert 5 < m1 / m2 < 15


def test_deterministic(assets):
    mesh = ls.Mesh.load(assets / "bunny.off")
    a, b = ls.sample_sdf(mesh, n=5000, seed=4), ls.sample_sdf(mesh, n=5000, seed=4)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    c = ls.sample_sdf(mesh, n=5000, seed=5)
    assert not np.array_equal(a["pos"], c["pos"])
