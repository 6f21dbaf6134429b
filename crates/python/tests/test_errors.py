"""Bad input raises ValueError naming the argument (or the file), and never crashes."""

import numpy as np
import pytest

import levelsets as ls

TRI = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], np.float32)
FACES = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


@pytest.fixture(scope="module")
def tet():
    return ls.Mesh(TRI, FACES)


@pytest.mark.parametrize(
    "vertices,faces,match",
    [
        (TRI[:, :2], FACES, r"^vertices: expected an array of shape \(n, 3\), got shape \(4, 2\)"),
        (TRI.ravel(), FACES, r"^vertices: expected an array of shape \(n, 3\), got shape \(12,\)"),
        (TRI.astype(np.int32), FACES, r"^vertices: expected float32 or float64 values, got dtype int32"),
        (TRI.astype(np.complex64), FACES, r"^vertices: expected float32 or float64"),
        (np.where(TRI == 1, np.nan, TRI), FACES, r"^vertices: row 1 is not finite"),
        (np.where(TRI == 1, np.inf, TRI), FACES, r"^vertices: row 1 is not finite"),
        (TRI, FACES[:, :2], r"^faces: expected an array of shape \(n, 3\)"),
        (TRI, FACES.astype(np.float64), r"^faces: expected integer vertex indices, got dtype float64"),
        (TRI, np.array([[0, 1, 4]]), r"^faces: row 0 refers to vertex 4, but there are 4 vertices"),
        (TRI, np.array([[0, 1, 2], [0, -1, 2]]), r"^faces: row 1 refers to vertex -1"),
        (TRI, np.array([[0, 1, 2**40]]), r"^faces: row 0 refers to vertex 1099511627776"),
        (TRI, np.array([[0, 1, 2]], np.uint64), None),
        (TRI, np.zeros((0, 3), np.int64), r"^Mesh: the mesh is empty"),
        ("not an array", FACES, r"^vertices: not convertible"),
    ],
)
def test_mesh_arrays(vertices, faces, match):
    if match is None:
        assert ls.Mesh(vertices, faces).face_count == 1
        return
    with pytest.raises(ValueError, match=match):
        ls.Mesh(vertices, faces)


def test_lists_are_taken(tet):
    m = ls.Mesh(TRI.tolist(), FACES.tolist())
    assert np.array_equal(m.vertices, tet.vertices) and np.array_equal(m.faces, tet.faces)


@pytest.mark.parametrize(
    "points,match",
    [
        (np.zeros((5, 2)), r"^points: expected an array of shape \(n, 3\)"),
        (np.zeros((2, 3, 3)), r"^points: expected an array of shape \(n, 3\), got shape \(2, 3, 3\)"),
        (np.zeros((5, 3), np.int64), r"^points: expected float32 or float64 values, got dtype int64"),
        (np.array([[0, 0, 0], [0, np.nan, 0]], np.float32), r"^points: row 1 is not finite"),
        ([[0, 0, "x"]], r"^points: not convertible"),
    ],
)
def test_query_arrays(tet, points, match):
    md = ls.MeshDistance(tet)
    for f in (md.signed_distance, md.closest_points, md.contains, ls.sdf_grid(tet, 8).sample):
        with pytest.raises(ValueError, match=match):
            f(points)


def test_empty_query(tet):
    assert ls.MeshDistance(tet).signed_distance(np.zeros((0, 3), np.float32)).shape == (0,)


def test_options(tet):
    with pytest.raises(ValueError, match="^sign: "):
        ls.MeshDistance(tet, sign="guess")
    with pytest.raises(ValueError, match="^samples_x: "):
        ls.sdf_grid(tet, samples_x=1)
    with pytest.raises(ValueError, match="^padding: "):
        ls.sdf_grid(tet, padding=-1.0)
    with pytest.raises(MemoryError, match="max_memory"):
        ls.sdf_grid(tet, samples_x=4096, max_memory=1 << 20)
    with pytest.raises(ValueError, match="^mode: "):
        ls.smooth(tet, mode="blur")
    with pytest.raises(ValueError, match="^lam/mu: shrink needs 0 < lambda < 1"):
        ls.smooth(tet, mode="shrink", lam=1.5)
    with pytest.raises(ValueError, match="^schedule: "):
        ls.smooth(tet, schedule="3x")
    with pytest.raises(ValueError, match="^near: "):
        ls.sample_sdf(tet, near=1.5)
    with pytest.raises(ValueError, match="^n: "):
        ls.sample_sdf(tet, n=0)
    with pytest.raises(ValueError, match="^sigma: "):
        ls.sample_sdf(tet, sigma=(0.1, float("nan")))
    with pytest.raises(ValueError, match="^normalize: "):
        ls.sample_sdf(tet, normalize="cube")
    with pytest.raises(ValueError, match="^n: "):
        ls.sample_points(tet, 0)
    with pytest.raises(ValueError, match="^scale: "):
        ls.MeshCollider(tet, tet).query(scale=-1.0)
    with pytest.raises(ValueError, match="^translate: "):
        ls.MeshCollider(tet, tet).query(translate=(0, float("inf"), 0))
    with pytest.raises(ValueError, match="^interp: "):
        ls.SdfCollider(tet, tet, samples_x=8).query(interp="cubic")


def test_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.obj: no such file"):
        ls.Mesh.load(tmp_path / "nope.obj")
    bad = tmp_path / "bad.off"
    bad.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")
    with pytest.raises(ValueError, match="bad.off: "):
        ls.Mesh.load(bad)
    with pytest.raises(ValueError, match="x.txt: unknown mesh extension"):
        ls.Mesh.from_bytes(b"", "x.txt")
    with pytest.raises(ValueError, match="^in.obj: "):
        ls.Mesh.from_bytes(b"v 0 0 0\nf 1 2 3\n", "in.obj")
