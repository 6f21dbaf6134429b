"""levelsets.mesh_distance gives the record `levelsets distance --json` prints."""

import levelsets as ls


def test_mesh_distance_equals_cli(cli, assets, tmp_path):
    a, b = assets / "armadillo.off", assets / "sphere_162.off"
    for t in ([60.0, 30.0, 0.0], [-2.0, 30.0, 0.0]):
        want = cli("distance", a, b, f"--translate={t[0]},{t[1]},{t[2]}", "--scale", 20, "--json", "--quiet")
        got = ls.mesh_distance(ls.Mesh.load(a), ls.Mesh.load(b), scale=20.0, translate=t)
        for k in ("distance", "intersecting", "closest", "depth", "deepest", "contacts", "tolerance", "sign"):
            assert got[k] == want[k], k
    swept = ls.mesh_distance(ls.Mesh.load(a), ls.Mesh.load(b), scale=20.0, translate=[60.0, 30.0, 0.0], sweep=[-40.0, 0.0, 0.0])
    assert 0.0 < swept["toi"] < 1.0
    away = ls.mesh_distance(ls.Mesh.load(a), ls.Mesh.load(b), scale=20.0, translate=[60.0, 30.0, 0.0], sweep=[40.0, 0.0, 0.0])
    assert away["toi"] is None


def test_mesh_pair_reuses_its_trees_and_agrees(assets):
    a, b = ls.Mesh.load(assets / "armadillo.off"), ls.Mesh.load(assets / "sphere_162.off")
    pair = ls.MeshPair(a, b)
    assert pair.build_ms >= 0.0
    # B approaching A in small steps, as a physics loop moves it: each warm answer is the
    # fresh one's, apart and crossing.
    for x in [60.0, 50.0, 40.0, 30.0, 20.0, 10.0, 0.0, -2.0]:
        t = [x, 30.0, 0.0]
        fresh = ls.mesh_distance(a, b, scale=20.0, translate=t)
        assert pair.distance(scale=20.0, translate=t) == fresh["distance"]
        got = pair.query(scale=20.0, translate=t)
        for k in ("distance", "intersecting", "depth", "tolerance", "sign"):
            assert got[k] == fresh[k], (x, k)
        cells = ls.MeshPair(a, b, occupancy=True).query(scale=20.0, translate=t)
        for k in ("distance", "intersecting", "depth", "deepest", "contacts"):
            assert cells[k] == fresh[k], (x, k)


def test_sweep_turn_gives_the_time_of_impact_of_a_turning_b(cli, tmp_path):
    # A rod beside a block it reaches only by turning a quarter turn about z: the same toi as
    # `distance --sweep-turn`, for the function and the pair; a bad turn is refused by name.
    import numpy as np
    import pytest

    def cuboid(name, lo, hi):
        v = np.array([[hi[a] if k >> a & 1 else lo[a] for a in range(3)] for k in range(8)], dtype=np.float32)
        quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
        f = np.array([t for q in quads for t in ([q[0], q[1], q[2]], [q[0], q[2], q[3]])], dtype=np.uint32)
        path = tmp_path / name
        path.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in v) + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f))
        return path

    block_path = cuboid("block.obj", [-0.1, 0.8, -0.1], [0.1, 1.2, 0.1])
    rod_path = cuboid("rod.obj", [-1.0, -0.02, -0.02], [1.0, 0.02, 0.02])
    block, rod = ls.Mesh.load(block_path), ls.Mesh.load(rod_path)
    want = cli("distance", block_path, rod_path, "--sweep-turn", "0,0,90", "--json", "--quiet")
    got = ls.mesh_distance(block, rod, sweep_turn=[0.0, 0.0, 90.0])
    assert 0.85 < got["toi"] < 0.95
    assert got["toi"] == want["toi"]
    assert ls.MeshPair(block, rod).query(sweep_turn=[0.0, 0.0, 90.0])["toi"] == want["toi"]
    assert ls.mesh_distance(block, rod, sweep=[0.0, -3.0, 0.0], sweep_turn=[0.0, 0.0, 90.0])["toi"] is None
    with pytest.raises(ValueError, match="sweep_turn"):
        ls.mesh_distance(block, rod, sweep_turn=[0.0, float("inf"), 0.0])
