"""Per-point records (MeshDistance.query, Scene) equal `levelsets query`'s arrays bit for bit and
brute force; refit answers as a fresh structure."""

import json

import numpy as np
import pytest

import levelsets as ls
from brute import point_triangle_distance
from test_cli_equal import random_points, same_bits

FIELDS = ["distance", "closest", "triangle", "barycentric", "normal", "mesh"]


def test_query_equals_cli_and_brute_force(cli, assets, tmp_path):
    path = assets / "teapot_open.obj"
    mesh = ls.Mesh.load(path)
    md = ls.MeshDistance(mesh)
    pts = random_points(mesh, 3000, 4)
    np.save(tmp_path / "p.npy", pts)
    cli("query", path, "--points", tmp_path / "p.npy", "-o", tmp_path / "q.npz", "--json", "--quiet")
    want = np.load(tmp_path / "q.npz")
    got = md.query(pts)
    assert sorted(got) == sorted(FIELDS) == sorted(want.files)
    for k in FIELDS:
        if got[k].dtype == np.float32:
            same_bits(got[k], want[k])
        else:
            assert got[k].dtype == want[k].dtype == np.int32 and np.array_equal(got[k], want[k]), k
    same_bits(got["distance"], md.signed_distance(pts))
    # Every field against brute force over all triangles.
    v, f = mesh.vertices.astype(np.float64), mesh.faces
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    d = point_triangle_distance(pts.astype(np.float64), a, b, c)
    nearest = d.min(1)
    assert np.allclose(np.abs(got["distance"]), nearest, atol=1e-5)
    t = got["triangle"]
    assert np.allclose(d[np.arange(len(pts)), t], nearest, atol=1e-5)
    w = got["barycentric"].astype(np.float64)
    assert np.all(w >= 0) and np.allclose(w.sum(1), 1, atol=1e-5)
    rebuilt = w[:, :1] * a[t] + w[:, 1:2] * b[t] + w[:, 2:] * c[t]
    assert np.allclose(rebuilt, got["closest"], atol=1e-4)
    n = np.cross(b[t] - a[t], c[t] - a[t])
    assert np.allclose(got["normal"], n / np.linalg.norm(n, axis=1, keepdims=True), atol=1e-5)
    assert np.all(got["mesh"] == 0)
    only = md.query(pts, fields=["normal", "distance"])
    assert list(only) == ["normal", "distance"]
    with pytest.raises(ValueError, match="unknown field 'normals'"):
        md.query(pts, fields=["normals"])


def test_scene_equals_cli_scene_file(cli, assets, tmp_path):
    spot, ball = ls.Mesh.load(assets / "spot.ply"), ls.Mesh.load(assets / "sphere_642.obj")
    scene = ls.Scene()
    assert scene.add(spot) == 0
    assert scene.add(ball, translate=[0.9, 0.2, 0.0], rotate=[0, 0, 30], scale=0.3) == 1
    assert scene.add(ball, translate=[-0.8, -0.3, 0.1], scale=0.2) == 2
    assert len(scene) == 3 and scene.sign == ["parity", "parity"]
    file = {"instances": [{"mesh": str(assets / "spot.ply")},
                          {"mesh": str(assets / "sphere_642.obj"), "scale": 0.3, "rotate": [0, 0, 30], "translate": [0.9, 0.2, 0]},
                          {"mesh": str(assets / "sphere_642.obj"), "scale": 0.2, "translate": [-0.8, -0.3, 0.1]}]}
    (tmp_path / "s.json").write_text(json.dumps(file))
    pts = random_points(spot, 5000, 8)
    np.save(tmp_path / "p.npy", pts)
    cli("query", tmp_path / "s.json", "--points", tmp_path / "p.npy", "-o", tmp_path / "q.npz", "--json", "--quiet")
    want = np.load(tmp_path / "q.npz")
    for got in (scene.query(pts), ls.Scene.load(tmp_path / "s.json").query(pts)):
        for k in FIELDS:
            assert np.array_equal(got[k].view(np.uint32) if got[k].dtype == np.float32 else got[k],
                                  want[k].view(np.uint32) if want[k].dtype == np.float32 else want[k]), k
    assert set(np.unique(want["mesh"])) == {0, 1, 2}
    # Moving an instance: as a scene built with it there.
    scene.set_placement(2, translate=[0.0, 0.9, 0.0], scale=0.25)
    fresh = ls.Scene()
    fresh.add(spot)
    fresh.add(ball, translate=[0.9, 0.2, 0.0], rotate=[0, 0, 30], scale=0.3)
    fresh.add(ball, translate=[0.0, 0.9, 0.0], scale=0.25)
    same_bits(scene.query(pts)["distance"], fresh.query(pts)["distance"])
    # The same placement as a 4x4 matrix (column vectors): M p = c + s R (p - c) + t.
    v = ball.vertices.astype(np.float64)
    c = (v.min(0) + v.max(0)) / 2
    a = np.radians(30.0)
    sr = 0.3 * np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = sr, c + np.array([0.9, 0.2, 0.0]) - sr @ c
    by_matrix = ls.Scene()
    by_matrix.add(spot)
    by_matrix.add(ball, transform=m)
    keyword = ls.Scene()
    keyword.add(spot)
    keyword.add(ball, translate=[0.9, 0.2, 0.0], rotate=[0, 0, 30], scale=0.3)
    assert np.allclose(by_matrix.query(pts)["distance"], keyword.query(pts)["distance"], atol=1e-5)
    m[0, 1] += 0.2
    with pytest.raises(ValueError, match="shear"):
        by_matrix.add(ball, transform=m)
    with pytest.raises(ValueError, match="scale"):
        scene.add(ball, scale=-1.0)
    with pytest.raises(ValueError, match="no instance 7"):
        scene.set_placement(7)
    (tmp_path / "bad.json").write_text('{"instances": [{"mesh": "x.obj", "scal": 2}]}')
    with pytest.raises(ValueError, match=r"bad.json: instances\[0\].scal"):
        ls.Scene.load(tmp_path / "bad.json")
    with pytest.raises(ValueError, match="no instances"):
        ls.Scene().query(pts)


def test_refit_answers_as_a_fresh_structure(assets):
    mesh = ls.Mesh.load(assets / "spot.ply")
    md = ls.MeshDistance(mesh)
    moved = ls.smooth(mesh, mode="taubin", iterations=5)
    report = md.refit(moved.vertices)
    assert set(report) == {"cost", "fresh_cost", "rebuilt"} and not report["rebuilt"]
    pts = random_points(mesh, 4000, 2)
    same_bits(md.signed_distance(pts), ls.MeshDistance(moved).signed_distance(pts))
    with pytest.raises(ValueError, match="vertices"):
        md.refit(mesh.vertices[:10])
