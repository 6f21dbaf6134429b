"""Peers measured next to levelsets on the same machine, points and threads.

Usage (after `cargo build --release`):
    python benches/peers/peers.py --levelsets target/release/levelsets --out peers.json

It needs numpy, scipy, trimesh, open3d-cpu (0.20) and libigl (2.6): see benches/peers/requirements.txt.
Every figure is the median of several runs. Outputs one JSON object with the figures and the
accuracy of levelsets' grids against libigl's exact signed distance (pseudonormal signs);
`--only pairs` times levelsets' bake and pysdf back to back, three rounds, for their ratio;
`--only points` times exact SDF at 10^5 random points (`sdf --points`) against the peers.
"""
import argparse, json, os, subprocess, sys, tempfile, time
import numpy as np

ASSETS = os.path.join(os.path.dirname(__file__), "..", "..", "assets")


def median_time(f, runs=3):
    ts = []
    for _ in range(runs):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def load(name):
    import trimesh
    m = trimesh.load(os.path.join(ASSETS, name), process=False, force="mesh")
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)


def taubin(results):
    import trimesh, open3d as o3d
    for name in ["armadillo.off", "bunny.off"]:
        v, f = load(name)
        r = {}
        def tm():
            m = trimesh.Trimesh(v.copy(), f, process=False)
            trimesh.smoothing.filter_taubin(m, lamb=0.5, nu=0.53, iterations=20)  # 20 passes = 10 lambda|mu
        r["trimesh_filter_taubin_ms_per_iteration"] = median_time(tm) * 1e3 / 10
        om = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(v), o3d.utility.Vector3iVector(f.astype(np.int32)))
        r["open3d_filter_smooth_taubin_ms_per_iteration"] = median_time(lambda: om.filter_smooth_taubin(number_of_iterations=10, lambda_filter=0.5, mu=-0.53)) * 1e3 / 10
        results["taubin"][name] = r


def grid_points(meta):
    o, h, d = np.array(meta["origin"]), meta["spacing"], meta["dims"]
    i, j, k = np.meshgrid(np.arange(d[0]), np.arange(d[1]), np.arange(d[2]), indexing="ij")
    return (o + h * np.stack([i, j, k], -1).reshape(-1, 3)).astype(np.float64)


def sdf(results, exe, tmp):
    import open3d as o3d, igl
    for name in ["armadillo.off", "bunny.off"]:
        v, f = load(name)
        diag = float(np.linalg.norm(v.max(0) - v.min(0)))
        for n in [64, 128]:
            out = os.path.join(tmp, f"{name}_{n}.npy")
            r = {}
            t = time.perf_counter()
            subprocess.run([exe, "sdf", os.path.join(ASSETS, name), "-o", out, "--samples-x", str(n), "--backend", "cpu", "-q"], check=True)
            r["levelsets_exact_cli_s"] = time.perf_counter() - t
            ours = np.load(out).reshape(-1).astype(np.float64)
            meta = json.load(open(out[:-4] + ".json"))
            nv_out = os.path.join(tmp, f"{name}_{n}_nv.npy")
            subprocess.run([exe, "sdf", os.path.join(ASSETS, name), "-o", nv_out, "--samples-x", str(n), "--method", "nearest-vertex", "-q"], check=True)
            nv = np.load(nv_out).reshape(-1).astype(np.float64)
            pts = grid_points(meta)
            r["samples"] = len(pts)
            scene = o3d.t.geometry.RaycastingScene()
            scene.add_triangles(o3d.core.Tensor(v.astype(np.float32)), o3d.core.Tensor(f.astype(np.uint32)))
            q = o3d.core.Tensor(pts.astype(np.float32))
            o3d_d = None
            def o3d_run():
                nonlocal o3d_d
                o3d_d = scene.compute_signed_distance(q, nsamples=3).numpy().astype(np.float64)
            r["open3d_signed_distance_nsamples3_s"] = median_time(o3d_run, 3 if n == 64 else 1)
            ref = None
            def igl_run():
                nonlocal ref
                ref = igl.signed_distance(pts, v, f, sign_type=igl.SIGNED_DISTANCE_TYPE_PSEUDONORMAL)[0]
            r["libigl_pseudonormal_s"] = median_time(igl_run, 3 if n == 64 else 1)
            # pysdf (robust mode, its default; + inside, so negated), build time excluded.
            from pysdf import SDF
            ps_sdf = SDF(v.astype(np.float32), f.astype(np.uint32))
            ps = None
            def ps_run():
                nonlocal ps
                ps = -ps_sdf(pts.astype(np.float32)).astype(np.float64)
            r["pysdf_robust_s"] = median_time(ps_run, 3)
            tiny = 1e-7 * diag
            for label, d in [("levelsets_exact", ours), ("levelsets_nearest_vertex", nv), ("open3d_nsamples3", o3d_d), ("pysdf_robust", ps)]:
                far = np.abs(ref) > tiny
                r[f"{label}_max_abs_error_over_diag"] = float(np.max(np.abs(np.abs(d) - np.abs(ref))) / diag)
                r[f"{label}_sign_errors"] = int(np.sum((d[far] < 0) != (ref[far] < 0)))
            results["sdf"][f"{name}/{n}"] = r


def contains(results):
    import open3d as o3d
    v, f = load("armadillo.off")
    pv, _ = load("sphere_642.obj")
    lo, hi = v.min(0), v.max(0)
    c, size = (lo + hi) / 2, hi - lo
    i = np.arange(10242)
    pts = c + pv[i % len(pv)] * (0.3 + 0.1 * (i / 10242.0))[:, None] * size
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(v.astype(np.float32)), o3d.core.Tensor(f.astype(np.uint32)))
    q = o3d.core.Tensor(pts.astype(np.float32))
    t = median_time(lambda: scene.compute_occupancy(q), 5)
    t3 = median_time(lambda: scene.compute_occupancy(q, nsamples=3), 5)
    results["contains"] = {"points": len(pts), "open3d_compute_occupancy_us_per_point": t / len(pts) * 1e6,
                           "open3d_compute_occupancy_nsamples3_us_per_point": t3 / len(pts) * 1e6}


def interp(results, tmp, exe):
    from scipy.ndimage import map_coordinates
    if not os.path.exists(os.path.join(tmp, "armadillo.off_128.npy")):  # --only without sdf
        subprocess.run([exe, "sdf", os.path.join(ASSETS, "armadillo.off"), "-o", os.path.join(tmp, "armadillo.off_128.npy"),
                        "--samples-x", "128", "--backend", "cpu", "-q"], check=True)
    grid = np.load(os.path.join(tmp, "armadillo.off_128.npy")).astype(np.float64)
    rng = np.random.default_rng(0)
    coords = rng.random((3, 1_000_000)) * (np.array(grid.shape)[:, None] - 1)
    t = median_time(lambda: map_coordinates(grid, coords, order=1), 3)
    # The same 1e6 points in mesh order as the Rust bench (trilinear_phi_1e6_mesh_order_one_core):
    # a 1000x1000 torus (radii 1, 0.35) scaled by 0.3 of the grid's size about its centre.
    meta = json.load(open(os.path.join(tmp, "armadillo.off_128.json")))
    o, h, d = np.array(meta["origin"]), meta["spacing"], np.array(meta["dims"])
    u, v = np.meshgrid(np.arange(1000) / 1000 * 2 * np.pi, np.arange(1000) / 1000 * 2 * np.pi, indexing="ij")
    torus = np.stack([(1 + 0.35 * np.cos(v)) * np.cos(u), (1 + 0.35 * np.cos(v)) * np.sin(u), 0.35 * np.sin(v)], -1).reshape(-1, 3)
    size = (d - 1) * h
    pts = o + size / 2 + torus * 0.3 * size
    mesh_coords = ((pts - o) / h).T
    tm = median_time(lambda: map_coordinates(grid, mesh_coords, order=1), 3)
    results["interp"] = {"scipy_map_coordinates_order1_ns_per_point": t / 1e6 * 1e9,
                         "scipy_map_coordinates_order1_mesh_order_ns_per_point": tm / 1e6 * 1e9, "grid": list(grid.shape)}
    results["interp"]["seed_table_us"] = seed_table(tmp, exe)


def placed(a, b):
    """B's vertices placed as benches/collide.rs places them: scaled to a fifth of A's diagonal,
    rotated (20, 30, 40) degrees (R = Rz Ry Rx) about its box centre, centred on A's vertex 1000."""
    lo, hi = b.min(0), b.max(0)
    c = (lo + hi) / 2
    s = 0.2 * np.linalg.norm(a.max(0) - a.min(0)) / np.linalg.norm(hi - lo)
    x, y, z = np.radians([20.0, 30.0, 40.0])
    rx = np.array([[1, 0, 0], [0, np.cos(x), -np.sin(x)], [0, np.sin(x), np.cos(x)]])
    ry = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
    rz = np.array([[np.cos(z), -np.sin(z), 0], [np.sin(z), np.cos(z), 0], [0, 0, 1]])
    r = rz @ ry @ rx
    return c + (s * (b - c)) @ r.T + (a[1000] - c)


def seed_table(tmp, exe):
    """scipy's map_coordinates (order 1) on the seed table's own points: each B's vertices, placed
    as in the collision bench, in armadillo's samples-x 64 grid (the bench's); microseconds per
    call, the points handed over already moved (levelsets' figure moves them too). Two figures a
    mesh: φ alone at every vertex, and the whole SDF method done with scipy and numpy (φ at every
    vertex; at the vertices with φ < 0 the VFF's three components, the penalty forces, their sum,
    the moved box's centre and the torque about it), the work levelsets' `sdf` row does."""
    from scipy.ndimage import map_coordinates
    path = os.path.join(tmp, "armadillo.off_64.npy")
    vff_path = os.path.join(tmp, "armadillo.off_64_vff.npy")
    if not os.path.exists(vff_path):
        subprocess.run([exe, "sdf", os.path.join(ASSETS, "armadillo.off"), "-o", path, "--samples-x", "64",
                        "--vff", vff_path, "--backend", "cpu", "-q"], check=True)
    grid = np.load(path).astype(np.float64)
    vff = [np.ascontiguousarray(np.load(vff_path)[..., d], dtype=np.float64) for d in range(3)]
    meta = json.load(open(os.path.join(tmp, "armadillo.off_64.json")))
    o, h = np.array(meta["origin"]), meta["spacing"]
    a, _ = load("armadillo.off")
    out, whole = {}, {}
    for name in ["sphere_162.off", "cube_7526.off", "cube.off", "suzanne.obj"]:
        b, _ = load(name)
        moved = placed(a, b)
        coords = ((moved - o) / h).T.copy()
        reps = 200
        def many():
            for _ in range(reps):
                map_coordinates(grid, coords, order=1)
        out[name] = median_time(many, 5) / reps * 1e6
        def method():
            for _ in range(reps):
                phi = map_coordinates(grid, coords, order=1)
                inside = np.nonzero(phi < 0)[0]
                c = coords[:, inside]
                v = np.stack([map_coordinates(g, c, order=1) for g in vff], -1)
                f = -phi[inside, None] * v
                centre = (moved.min(0) + moved.max(0)) / 2
                total, torque = f.sum(0), np.cross(moved[inside] - centre, f).sum(0)
        whole[name] = median_time(method, 5) / reps * 1e6
    return {"phi": out, "sdf_method": whole}


def pairs(results, exe, tmp, rounds=3):
    """levelsets' bake (the CLI's own `ms.bake`: BVH build and file writing apart) and pysdf on
    the same grid points, back to back, `rounds` times: on a VM whose speed drifts by up to 2x
    within minutes, only ratios taken this close together mean much."""
    from pysdf import SDF
    out = {}
    for rnd in range(rounds):
        for name in ["armadillo.off", "bunny.off"]:
            v, f = load(name)
            ps_sdf = SDF(v.astype(np.float32), f.astype(np.uint32))
            for n in [64, 128]:
                path = os.path.join(tmp, f"pairs_{name}_{n}.npy")
                subprocess.run([exe, "sdf", os.path.join(ASSETS, name), "-o", path, "--samples-x", str(n),
                                "--backend", "cpu", "-q"], check=True)
                meta = json.load(open(path[:-4] + ".json"))
                ours = meta["ms"]["bake"] / 1e3
                pts = grid_points(meta).astype(np.float32)
                ps = median_time(lambda: ps_sdf(pts), 3)
                out.setdefault(f"{name}/{n}", []).append({"levelsets_bake_s": ours, "pysdf_robust_s": ps, "ratio": ps / ours})
    results["sdf_pairs"] = out


def points(results, exe, tmp):
    """Signed distance at 10^5 random points in the padded box (not a grid: no row coherence),
    levelsets' `sdf --points` (its own `ms.query`: BVH build and files apart) against pysdf,
    Open3D (nsamples=3) and libigl on the same float32 points, with the accuracy against libigl."""
    import open3d as o3d, igl
    from pysdf import SDF
    out = {}
    for name in ["armadillo.off", "bunny.off"]:
        v, f = load(name)
        lo, hi = v.min(0), v.max(0)
        diag = float(np.linalg.norm(hi - lo))
        rng = np.random.default_rng(7)
        pts = (lo - 0.1 * diag + rng.random((100000, 3)) * (hi - lo + 0.2 * diag)).astype(np.float32)
        p_path, v_path = os.path.join(tmp, f"pts_{name}.npy"), os.path.join(tmp, f"vals_{name}.npy")
        np.save(p_path, pts)
        r = {"points": len(pts)}
        qs = []
        for _ in range(3):
            subprocess.run([exe, "sdf", os.path.join(ASSETS, name), "--points", p_path, "-o", v_path, "-q"], check=True)
            qs.append(json.load(open(v_path[:-4] + ".json"))["ms"]["query"] / 1e3)
        r["levelsets_query_s"] = float(np.median(qs))
        ours = np.load(v_path).astype(np.float64)
        ps_sdf = SDF(v.astype(np.float32), f.astype(np.uint32))
        ps = None
        def ps_run():
            nonlocal ps
            ps = -ps_sdf(pts).astype(np.float64)
        r["pysdf_robust_s"] = median_time(ps_run, 3)
        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(o3d.core.Tensor(v.astype(np.float32)), o3d.core.Tensor(f.astype(np.uint32)))
        q = o3d.core.Tensor(pts)
        o3d_d = None
        def o3d_run():
            nonlocal o3d_d
            o3d_d = scene.compute_signed_distance(q, nsamples=3).numpy().astype(np.float64)
        r["open3d_signed_distance_nsamples3_s"] = median_time(o3d_run, 3)
        ref = None
        p64 = pts.astype(np.float64)
        def igl_run():
            nonlocal ref
            ref = igl.signed_distance(p64, v, f, sign_type=igl.SIGNED_DISTANCE_TYPE_PSEUDONORMAL)[0]
        r["libigl_pseudonormal_s"] = median_time(igl_run, 3)
        far = np.abs(ref) > 1e-7 * diag
        for label, d in [("levelsets", ours), ("pysdf_robust", ps), ("open3d_nsamples3", o3d_d)]:
            r[f"{label}_max_abs_error_over_diag"] = float(np.max(np.abs(np.abs(d) - np.abs(ref))) / diag)
            r[f"{label}_sign_errors"] = int(np.sum((d[far] < 0) != (ref[far] < 0)))
        out[name] = r
    results["points"] = out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--levelsets", default="target/release/levelsets")
    ap.add_argument("--out", default="peers.json")
    ap.add_argument("--only", default="taubin,sdf,contains,interp,pairs,points", help="comma-separated parts to run")
    a = ap.parse_args()
    parts = set(a.only.split(","))
    import numpy, scipy, trimesh, open3d
    from importlib.metadata import version
    results = {"versions": {"numpy": numpy.__version__, "scipy": scipy.__version__, "trimesh": trimesh.__version__, "open3d": open3d.__version__, "pysdf": version("pysdf")},
               "cpu_count": os.cpu_count(), "taubin": {}, "sdf": {}}
    with tempfile.TemporaryDirectory() as tmp:
        if "taubin" in parts:
            taubin(results)
        if "sdf" in parts:
            sdf(results, a.levelsets, tmp)
        if "contains" in parts:
            contains(results)
        if "interp" in parts:
            interp(results, tmp, a.levelsets)
        if "pairs" in parts:
            pairs(results, a.levelsets, tmp)
        if "points" in parts:
            points(results, a.levelsets, tmp)
    json.dump(results, open(a.out, "w"), indent=2)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    sys.exit(main())
