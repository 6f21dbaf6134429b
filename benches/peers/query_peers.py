"""Per-point records against the peers, one process, the same points: ours
(`levelsets.MeshDistance.query` / `levelsets.Scene.query`: signed distance, closest point,
triangle, barycentrics, normal, mesh; the Python call runs at the Rust library's speed) against
Open3D's `RaycastingScene.compute_closest_points` (closest point, geometry and primitive ids,
uvs, normals; no sign), fcpw's `find_closest_points` (closest point, distance, primitive and
object ids; no sign) and NVIDIA Warp's CPU `mesh_query_point_no_sign` (one mesh, one thread).
Rounds alternate the order; the best of each is kept. Distances are checked against ours.

    python benches/peers/query_peers.py [--points N] [--rounds R] [--json OUT]

Needs levelsets (the wheel), open3d-cpu, fcpw and warp-lang (benches/peers/requirements.txt).
"""

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

import levelsets as ls

ASSETS = Path(__file__).resolve().parents[2] / "assets"


def best(f, runs):
    ts, out = [], None
    for _ in range(runs):
        t = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t)
    return min(ts), out


def rot_z(deg):
    a = np.radians(deg)
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])


def placed(v, scale, deg_z, t):
    """`collide`'s placement about the box centre (rotation about z only)."""
    c = (v.min(0) + v.max(0)) / 2
    return c + ((v - c) * scale) @ rot_z(deg_z).T + t


def scene_case():
    """Armadillo with eight spheres around it: (meshes (v, f) placed, ours as a Scene)."""
    arm, ball = ls.Mesh.load(ASSETS / "armadillo.off"), ls.Mesh.load(ASSETS / "sphere_642.obj")
    av, bv = arm.vertices.astype(np.float64), ball.vertices.astype(np.float64)
    lo, hi = av.min(0), av.max(0)
    diag = np.linalg.norm(hi - lo)
    s = ls.Scene()
    s.add(arm)
    meshes = [(av, arm.faces)]
    scale = 0.15 * diag / np.linalg.norm(bv.max(0) - bv.min(0))
    for k in range(8):
        t = (lo + hi) / 2 - (bv.min(0) + bv.max(0)) / 2 + 0.6 * diag * np.array([np.cos(k * np.pi / 4), np.sin(k * np.pi / 4), 0.0])
        s.add(ball, translate=t.tolist(), rotate=[0.0, 0.0, 10.0 * k], scale=float(scale))
        meshes.append((placed(bv, scale, 10.0 * k, t), ball.faces))
    return meshes, s


def open3d_query(meshes, pts):
    import open3d as o3d

    sc = o3d.t.geometry.RaycastingScene()
    for v, f in meshes:
        sc.add_triangles(o3d.core.Tensor(v.astype(np.float32)), o3d.core.Tensor(f.astype(np.uint32)))
    q = o3d.core.Tensor(pts)
    sc.compute_closest_points(q)  # warm (builds Embree's tree)

    def run():
        r = sc.compute_closest_points(q)
        return np.linalg.norm(r["points"].numpy() - pts, axis=1), r["geometry_ids"].numpy()

    return run


def fcpw_query(meshes, pts):
    import fcpw

    sc = fcpw.scene_3D()
    sc.set_object_count(len(meshes))
    for k, (v, f) in enumerate(meshes):
        sc.set_object_vertices(np.asfortranarray(v.astype(np.float32)), k)
        sc.set_object_triangles(np.asfortranarray(f.astype(np.int32)), k)
    sc.build(fcpw.aggregate_type.bvh_surface_area, True)
    q, r2 = np.asfortranarray(pts), np.full(len(pts), np.inf, np.float32)

    def run():
        hits = fcpw.interaction_3D_list()
        sc.find_closest_points(q, r2, hits)
        return np.array([h.d for h in hits]), np.array([h.object_index for h in hits])

    return run


def warp_query(v, f, pts):
    import warp as wp

    wp.config.quiet = True
    wp.init()

    @wp.kernel
    def closest(mesh: wp.uint64, p: wp.array(dtype=wp.vec3), d: wp.array(dtype=float), tri: wp.array(dtype=int)):
        i = wp.tid()
        q = wp.mesh_query_point_no_sign(mesh, p[i], 1.0e30)
        if q.result:
            d[i] = wp.length(wp.mesh_eval_position(mesh, q.face, q.u, q.v) - p[i])
            tri[i] = q.face

    dev = "cpu"
    mesh = wp.Mesh(points=wp.array(v.astype(np.float32), dtype=wp.vec3, device=dev),
                   indices=wp.array(f.astype(np.int32).reshape(-1), dtype=int, device=dev))
    p = wp.array(pts, dtype=wp.vec3, device=dev)
    d, tri = wp.zeros(len(pts), dtype=float, device=dev), wp.zeros(len(pts), dtype=int, device=dev)
    wp.launch(closest, dim=1, inputs=[mesh.id, p, d, tri], device=dev)  # compiles

    def run():
        wp.launch(closest, dim=len(pts), inputs=[mesh.id, p, d, tri], device=dev)
        wp.synchronize_device(dev)
        return d.numpy(), None

    return run


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    rng = np.random.default_rng(7)
    cases = {}
    for name in ["armadillo.off", "bunny_scan_res4_open.ply"]:
        m = ls.Mesh.load(ASSETS / name)
        cases[name] = ([(m.vertices.astype(np.float64), m.faces)], ls.MeshDistance(m))
    cases["scene: armadillo + 8 spheres"] = scene_case()
    rows = {}
    for name, (meshes, ours) in cases.items():
        allv = np.concatenate([v for v, _ in meshes])
        lo, hi = allv.min(0), allv.max(0)
        pad = 0.1 * np.linalg.norm(hi - lo)
        pts = (lo - pad + (hi - lo + 2 * pad) * rng.random((a.points, 3))).astype(np.float32)
        runs = {"ours_records": lambda: (np.abs(ours.query(pts)["distance"]), None)}
        if isinstance(ours, ls.MeshDistance):
            runs["ours_signed_distance"] = lambda: (np.abs(ours.signed_distance(pts)), None)
        runs["open3d"] = open3d_query(meshes, pts)
        runs["fcpw"] = fcpw_query(meshes, pts)
        if len(meshes) == 1:
            few = pts[: min(len(pts), 200_000)]
            w = warp_query(*meshes[0], few)
            runs["warp_1_thread"] = lambda w=w, n=len(few): (lambda t_out: t_out)(w())
        r = rows.setdefault(name, {"triangles": int(sum(len(f) for _, f in meshes)), "points": a.points})
        ref = None
        for k in range(a.rounds):
            order = list(runs) if k % 2 == 0 else list(runs)[::-1]
            for key in order:
                t, (d, _) = best(runs[key], 1)
                if key == "warp_1_thread":
                    t *= len(pts) / min(len(pts), 200_000)  # timed on 2·10^5 points, scaled
                r[f"{key}_s"] = min(r.get(f"{key}_s", np.inf), t)
                if key == "ours_records":
                    ref = d
                elif ref is not None and len(d) == len(ref):
                    r[f"{key}_max_diff_over_diag"] = float(np.max(np.abs(d - ref)) / np.linalg.norm(hi - lo))
        print(name, {k: (float(f"{v:.3g}") if isinstance(v, float) else v) for k, v in r.items()}, flush=True)
    print()
    print(f"10^{int(np.log10(a.points))} points, best of {a.rounds} rounds, {os.cpu_count()} threads (Warp: one)")
    print("| mesh | triangles | ours: records | ours: signed distance only | Open3D closest points | fcpw closest points | Warp (1 thread) |")
    print("|---|---|---|---|---|---|---|")
    for name, r in rows.items():
        o = r["ours_records_s"]
        cell = lambda k: "—" if f"{k}_s" not in r else f"{r[f'{k}_s']:.3f} s ({r[f'{k}_s'] / o:.1f}×)"
        print(f"| {name} | {r['triangles']:,} | {o:.3f} s | {cell('ours_signed_distance')} | {cell('open3d')} | {cell('fcpw')} | {cell('warp_1_thread')} |")
    if a.json:
        a.json.write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
