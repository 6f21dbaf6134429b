"""levelsets.sample_sdf against mesh_to_sdf.sample_sdf_near_surface (its defaults: 500,000
points, 100 scans at 400², normal signs) on armadillo and bunny, same run, same point count:
time, and how many of mesh_to_sdf's samples carry a wrong sign or distance against the exact
signed distance at the same points (levelsets' BVH, on mesh_to_sdf's own normalised mesh).

    PYOPENGL_PLATFORM=osmesa python benches/peers/mesh_to_sdf_compare.py [--json OUT.json]
"""

import argparse
import json
import os
import platform
import time
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

import mesh_to_sdf  # noqa: E402
import numpy as np  # noqa: E402
import trimesh  # noqa: E402

import levelsets as ls  # noqa: E402

REPO = Path(__file__).resolve().parents[2]


def unit_sphere(m):
    """mesh_to_sdf.utils.scale_to_unit_sphere: box centre to the origin, farthest vertex at 1."""
    v = m.vertices - m.bounding_box.centroid
    return v / np.max(np.linalg.norm(v, axis=1))


def compare(name, n, rounds):
    tm = trimesh.load(REPO / "assets" / name, process=False)
    mesh = ls.Mesh(np.asarray(tm.vertices), np.asarray(tm.faces))
    theirs_s, ours_s = [], []
    for _ in range(rounds):
        t = time.perf_counter()
        pts, sdf = mesh_to_sdf.sample_sdf_near_surface(tm, number_of_points=n)
        theirs_s.append(time.perf_counter() - t)
        t = time.perf_counter()
        ours = ls.sample_sdf(mesh, n=n)
        ours_s.append(time.perf_counter() - t)
    # The exact φ at mesh_to_sdf's points, on its normalised mesh.
    exact = ls.MeshDistance(ls.Mesh(unit_sphere(tm), np.asarray(tm.faces))).signed_distance(pts.astype(np.float32))
    err = np.abs(sdf - exact)
    off_surface = np.abs(exact) > 1e-6
    wrong_sign = off_surface & (np.sign(sdf) != np.sign(exact))
    k = len(ours["pos"]) + len(ours["neg"])
    return {
        "mesh": name,
        "points": n,
        "mesh_to_sdf_s": theirs_s,
        "levelsets_s": ours_s,
        "speedup": float(np.median(theirs_s) / np.median(ours_s)),
        "levelsets_points": k,
        "mesh_to_sdf_wrong_sign": int(wrong_sign.sum()),
        "mesh_to_sdf_wrong_sign_fraction": float(wrong_sign.mean()),
        "mesh_to_sdf_wrong_sign_beyond_1e-3": float(wrong_sign[np.abs(exact) > 1e-3].mean()),
        "mesh_to_sdf_inside_fraction": float((sdf < 0).mean()),
        "exact_inside_fraction": float((exact < 0).mean()),
        "mesh_to_sdf_dist_err_gt_1e-3": float((err > 1e-3).mean()),
        "mesh_to_sdf_dist_err_gt_1e-2": float((err > 1e-2).mean()),
        "mesh_to_sdf_dist_err_median": float(np.median(err)),
        "mesh_to_sdf_dist_err_max": float(err.max()),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("-n", type=int, default=500_000, help="points (mesh_to_sdf's default)")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    rows = [compare(m, a.n, a.rounds) for m in ("armadillo.off", "bunny.off")]
    meta = {"machine": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
            "mesh_to_sdf": "0.0.15", "levelsets": ls.__version__, "date": time.strftime("%Y-%m-%d")}
    for r in rows:
        print(
            f"{r['mesh']}: mesh_to_sdf {np.median(r['mesh_to_sdf_s']):.2f} s, levelsets {np.median(r['levelsets_s']):.3f} s "
            f"({r['speedup']:.0f}x); mesh_to_sdf wrong signs {r['mesh_to_sdf_wrong_sign_fraction']:.2e} "
            f"({r['mesh_to_sdf_wrong_sign']}; {r['mesh_to_sdf_wrong_sign_beyond_1e-3']:.2e} of those 1e-3 or more from the surface; "
            f"inside {r['mesh_to_sdf_inside_fraction']:.3f} vs exact {r['exact_inside_fraction']:.3f}), |error| > 1e-3: {r['mesh_to_sdf_dist_err_gt_1e-3']:.3f}, "
            f"> 1e-2: {r['mesh_to_sdf_dist_err_gt_1e-2']:.4f}, median {r['mesh_to_sdf_dist_err_median']:.1e}, "
            f"max {r['mesh_to_sdf_dist_err_max']:.3f} (unit-sphere units)"
        )
    if a.json:
        a.json.write_text(json.dumps({"meta": meta, "rows": rows}, indent=2))


if __name__ == "__main__":
    main()
