"""Mesh-to-mesh distance: levelsets' MeshPair against coal's and python-fcl's OBBRSS distance, in
one process on the same placements (those of benches/distance.rs: A is armadillo, B scaled to a
fifth of A's diagonal and rotated 20°, 30°, 40°, its box centre on the ray from A's centre
through A's vertex 1000):

- apart: the surfaces 2 % of A's diagonal apart, queried cold (ours told to forget its last
  witnesses each time; the peers keep nothing), and along a walk of 128 steps of 0.1 % of the
  diagonal, as a physics loop moves B (ours starting each query from the last one's witnesses);
- touching: 10⁻⁵ of the diagonal apart (grazing, where box bounds prune least), cold;
- crossing: B's centre on that vertex, cold: the distance (0; every library stops at a crossing
  pair) and our full query with the depth, deepest point and contacts, which the peers lack.

Usage (the module installed, e.g. ``pip install ./crates/python``, and the pinned peers of
benches/peers/requirements.txt):
    python benches/peers/distance_peers.py --json distance_peers.json

Writes one JSON object: per B mesh and placement the median seconds per query of each library
(median over rounds of the mean of n calls, Python calls included), the distances each returned
and their largest difference from ours.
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


def coal_model(coal, v, f):
    m = coal.BVHModelOBBRSS()
    m.beginModel(len(f), len(v))
    m.addVertices(np.ascontiguousarray(v, np.float64))
    m.addTriangles(np.ascontiguousarray(f, np.int64))
    m.endModel()
    return m


def fcl_model(fcl, v, f):
    m = fcl.BVHModel()
    m.beginModel(len(v), len(f))
    m.addSubModel(np.ascontiguousarray(v, np.float64), np.ascontiguousarray(f, np.int64))
    m.endModel()
    return m


def per_call(f, n, rounds):
    """Median over `rounds` of the mean seconds per call of n calls f(0), …, f(n − 1)."""
    ts = []
    for _ in range(rounds):
        t = time.perf_counter()
        for i in range(n):
            f(i)
        ts.append((time.perf_counter() - t) / n)
    return float(np.median(ts))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", default="distance_peers.json")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="fewer calls per round")
    a = ap.parse_args()
    import coal
    import fcl
    import levelsets as ls
    from importlib.metadata import version

    n_cold = 16 if a.quick else 64
    ma = ls.Mesh.load(os.path.join(ASSETS, "armadillo.off"))
    va, fa = ma.vertices.astype(np.float64), ma.faces.astype(np.int64)
    lo, hi = va.min(0), va.max(0)
    diag = float(np.linalg.norm(hi - lo))
    coal_a, fcl_a = coal_model(coal, va, fa), fcl.CollisionObject(fcl_model(fcl, va, fa), fcl.Transform())
    eye = coal.Transform3s()
    out = {"versions": {"coal": version("coal"), "python-fcl": version("python-fcl"), "levelsets": ls.__version__},
           "cpu_count": os.cpu_count(), "rounds": a.rounds, "a": "armadillo.off", "b": {}}
    for name in ["sphere_642.obj", "suzanne.obj", "bunny.off"]:
        mb = ls.Mesh.load(os.path.join(ASSETS, name))
        vb, fb = mb.vertices.astype(np.float64), mb.faces.astype(np.int64)
        c = 0.5 * (vb.min(0) + vb.max(0))
        scale = 0.2 * diag / float(np.linalg.norm(vb.max(0) - vb.min(0)))
        rot = [20.0, 30.0, 40.0]
        pair = ls.MeshPair(ma, mb)
        v = ma.vertices[1000].astype(np.float32)
        d = v - 0.5 * (lo + hi).astype(np.float32)
        d = (d / np.linalg.norm(d)).astype(np.float32)
        at = lambda off: (v + d * np.float32(off) - c.astype(np.float32)).astype(np.float32)

        def gap_placement(gap):
            # Bisection on the offset along the ray until the surfaces are `gap` apart.
            left, right = 0.0, diag
            for _ in range(40):
                mid = 0.5 * (left + right)
                if pair.distance(scale=scale, rotate=rot, translate=at(mid).tolist()) < gap * diag:
                    left = mid
                else:
                    right = mid
            return at(right)

        t_apart, t_touch, t_cross = gap_placement(0.02), gap_placement(1e-5), at(0.0)
        step = np.array([1.0, -1.0, 0.5], np.float32)
        step = step / np.linalg.norm(step) * np.float32(1e-3 * diag)
        walk = [t_apart + step * np.float32(k if k < 64 else 127 - k) for k in range(128)]
        # The peers: B scaled about its centre into its own frame, placed by R and centre + t.
        vb_local = (vb - c) * scale
        coal_b = coal_model(coal, vb_local, fb)
        fcl_b = fcl.CollisionObject(fcl_model(fcl, vb_local, fb), fcl.Transform())
        R = rotation(rot)

        def peers_at(ts):
            ct = [coal.Transform3s(R, c + t.astype(np.float64)) for t in ts]
            ft = [fcl.Transform(R, c + t.astype(np.float64)) for t in ts]
            creq, freq = coal.DistanceRequest(), fcl.DistanceRequest()

            def coal_d(i):
                return coal.distance(coal_a, eye, coal_b, ct[i % len(ct)], creq, coal.DistanceResult())

            def fcl_d(i):
                fcl_b.setTransform(ft[i % len(ft)])
                return fcl.distance(fcl_a, fcl_b, freq, fcl.DistanceResult())

            return coal_d, fcl_d

        r = {"b_triangles": int(len(fb)), "a_triangles": int(len(fa)), "placements": {}}
        for place, ts, warm in [("apart_cold", [t_apart], False), ("apart_walk", walk, True),
                                ("touching", [t_touch], False), ("crossing", [t_cross], False)]:
            coal_d, fcl_d = peers_at(ts)
            ours_d = lambda i: pair.distance(scale=scale, rotate=rot, translate=ts[i % len(ts)].tolist(), warm=warm)
            n = len(ts) if warm else n_cold
            ours = [ours_d(i) for i in range(len(ts))]
            p = {
                "distance": ours[0],
                "coal_distance": coal_d(0),
                "fcl_distance": fcl_d(0),
                "coal_max_abs_difference": float(max(abs(coal_d(i) - ours[i]) for i in range(len(ts)))),
                "fcl_max_abs_difference": float(max(abs(fcl_d(i) - ours[i]) for i in range(len(ts)))),
                "levelsets_s": per_call(ours_d, n, a.rounds),
                "coal_s": per_call(coal_d, n, a.rounds),
                "fcl_s": per_call(fcl_d, n, a.rounds),
            }
            p["coal_ratio"] = p["coal_s"] / p["levelsets_s"]
            p["fcl_ratio"] = p["fcl_s"] / p["levelsets_s"]
            if place == "crossing":
                q = pair.query(scale=scale, rotate=rot, translate=t_cross.tolist())
                p["levelsets_query_s"] = per_call(
                    lambda i: pair.query(scale=scale, rotate=rot, translate=t_cross.tolist()), max(n // 8, 2), a.rounds)
                p["depth"] = q["depth"]
                p["contacts"] = len(q["contacts"])
            r["placements"][place] = p
        out["b"][name] = r
    json.dump(out, open(a.json, "w"), indent=2)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    sys.exit(main())
