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
