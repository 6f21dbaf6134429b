"""Mesh-to-mesh distance: levelsets' MeshPair against coal's OBBRSS distance, in one process on
the same placements (those of benches/distance.rs: B scaled to a fifth of armadillo's diagonal,
rotated 20°, 30°, 40°, 2 % of A's diagonal from its surface near vertex 1000; then a walk of
128 steps of 0.1 % of the diagonal, as a physics loop moves B).

Usage (the module installed, e.g. ``pip install ./crates/python`` and ``pip install coal==3.0.3``):
    python benches/peers/distance_coal.py --out distance_coal.json

Prints and writes one JSON object: per B mesh the median seconds per query of each library,
cold (one placement; coal keeps nothing between queries) and along the walk (levelsets starts
each from the last witnesses), their ratios, and the largest difference of the two distances.
"""
import argparse, json, os, sys, time
import numpy as np

ASSETS = os.path.join(os.path.dirname(__file__), "..", "..", "assets")


def rotation(deg):
    """R = Rz·Ry·Rx, angles in degrees (levelsets' Placement)."""
    x, y, z = np.radians(deg)
    rx = np.array([[1, 0, 0], [0, np.cos(x), -np.sin(x)], [0, np.sin(x), np.cos(x)]])
    ry = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
    rz = np.array([[np.cos(z), -np.sin(z), 0], [np.sin(z), np.cos(z), 0], [0, 0, 1]])
    return rz @ ry @ rx


def bvh(coal, v, f):
    m = coal.BVHModelOBBRSS()
    m.beginModel(len(f), len(v))
    m.addVertices(np.ascontiguousarray(v, np.float64))
    m.addTriangles(np.ascontiguousarray(f, np.int64))
    m.endModel()
    return m


def per_call(f, n):
    """Median over 5 rounds of the mean seconds per call of n calls."""
    ts = []
    for _ in range(5):
        t = time.perf_counter()
        for i in range(n):
            f(i)
        ts.append((time.perf_counter() - t) / n)
    return float(np.median(ts))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="distance_coal.json")
    a = ap.parse_args()
    import coal
    import levelsets as ls
    from importlib.metadata import version

    ma = ls.Mesh.load(os.path.join(ASSETS, "armadillo.off"))
    va, fa = ma.vertices.astype(np.float64), ma.faces.astype(np.int64)
    lo, hi = va.min(0), va.max(0)
    diag = float(np.linalg.norm(hi - lo))
    coal_a = bvh(coal, va, fa)
    eye = coal.Transform3s()
    out = {"versions": {"coal": version("coal"), "levelsets": ls.__version__}, "cpu_count": os.cpu_count(), "a": "armadillo.off", "b": {}}
    for name in ["sphere_642.obj", "suzanne.obj", "bunny.off"]:
        mb = ls.Mesh.load(os.path.join(ASSETS, name))
        vb, fb = mb.vertices.astype(np.float64), mb.faces.astype(np.int64)
        c = 0.5 * (vb.min(0) + vb.max(0))
        scale = 0.2 * diag / float(np.linalg.norm(vb.max(0) - vb.min(0)))
        rot = [20.0, 30.0, 40.0]
        pair = ls.MeshPair(ma, mb)
        # B's box centre at A's vertex 1000 moved out along the ray from A's centre until the
        # surfaces are 2 % of the diagonal apart (bisection, as benches/distance.rs).
        v = ma.vertices[1000].astype(np.float32)
        d = v - 0.5 * (lo + hi).astype(np.float32)
        d = (d / np.linalg.norm(d)).astype(np.float32)
        at = lambda off: (v + d * np.float32(off) - c.astype(np.float32)).astype(np.float32)
        left, right = 0.0, diag
        for _ in range(40):
            mid = 0.5 * (left + right)
            if pair.distance(scale=scale, rotate=rot, translate=at(mid).tolist()) < 0.02 * diag:
                left = mid
            else:
                right = mid
        t0 = at(right)
        step = np.array([1.0, -1.0, 0.5], np.float32)
        step = step / np.linalg.norm(step) * np.float32(1e-3 * diag)
        walk = [t0 + step * np.float32(k if k < 64 else 127 - k) for k in range(128)]
        # coal: B scaled about its centre into its own frame, placed by R and centre + t.
        coal_b = bvh(coal, (vb - c) * scale, fb)
        R = rotation(rot)
        tfs = [coal.Transform3s(R, (c + t.astype(np.float64))) for t in walk]
        req = coal.DistanceRequest()

        def coal_dist(i):
            res = coal.DistanceResult()
            return coal.distance(coal_a, eye, coal_b, tfs[i % len(tfs)], req, res)

        ours = [pair.distance(scale=scale, rotate=rot, translate=t.tolist()) for t in walk]
        theirs = [coal_dist(i) for i in range(len(walk))]
        n = 64
        r = {
            "b_triangles": int(len(fb)),
            "a_triangles": int(len(fa)),
            "distance": ours[0],
            "max_abs_difference": float(np.max(np.abs(np.array(ours) - np.array(theirs)))),
            "coal_s_cold": per_call(lambda i: coal_dist(0), n),
            "levelsets_s_cold": per_call(lambda i: pair.distance(scale=scale, rotate=rot, translate=walk[0].tolist(), warm=False), n),
            "coal_s_walk": per_call(coal_dist, len(walk)),
            "levelsets_s_walk": per_call(lambda i: pair.distance(scale=scale, rotate=rot, translate=walk[i % len(walk)].tolist()), len(walk)),
        }
        r["ratio_cold"] = r["coal_s_cold"] / r["levelsets_s_cold"]
        r["ratio_walk"] = r["coal_s_walk"] / r["levelsets_s_walk"]
        out["b"][name] = r
    json.dump(out, open(a.out, "w"), indent=2)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    sys.exit(main())
