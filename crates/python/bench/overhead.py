"""What the Python call adds to the Rust figure, on the same inputs, back to back:

- ``MeshDistance.signed_distance`` at the 10^5 random points of criterion's
  ``sdf/armadillo.off/points_1e5_random`` (the same generator, reimplemented here), parity signs;
- ``sdf_grid(mesh, 128)`` against ``sdf/armadillo.off/grid_from_mesh/128`` (topology, BVH with
  auto signs, bake: what the call does).

Runs the criterion benches first (unless --no-cargo), then the Python calls, several rounds
alternating, and prints the medians and the ratio; ``--json`` writes them.

    python crates/python/bench/overhead.py [--rounds 3] [--json OUT.json]
"""

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import levelsets as ls

REPO = Path(__file__).resolve().parents[3]
CRITERION = REPO / "target" / "criterion"
BENCHES = {
    "signed_distance_1e5": "sdf_armadillo.off/points_1e5_random",
    "sdf_grid_128": "sdf_armadillo.off/grid_from_mesh_128",
}


class SplitMix64:
    """geometry::mesh::sample::SplitMix64, so the points are criterion's."""

    M = (1 << 64) - 1

    def __init__(self, seed):
        self.s = seed

    def next_f64(self):
        self.s = (self.s + 0x9E3779B97F4A7C15) & self.M
        z = self.s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & self.M
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & self.M
        z ^= z >> 31
        return (z >> 11) / float(1 << 53)


def bench_points(mesh):
    v = mesh.vertices
    lo, hi = v.min(0), v.max(0)
    size = hi - lo
    diag = np.float32(np.sqrt(np.float32(size[0] * size[0] + size[1] * size[1] + size[2] * size[2])))
    pad = np.float32(0.1) * diag
    lo, hi = lo - pad, hi + pad
    size = hi - lo
    rng = SplitMix64(7)
    r = np.array([rng.next_f64() for _ in range(300_000)], np.float64).astype(np.float32).reshape(-1, 3)
    return (lo + size * r).astype(np.float32)


def criterion_s(name):
    """(median, fastest) seconds per iteration of criterion's last run of `name`."""
    est = json.loads((CRITERION / name / "new" / "estimates.json").read_text())
    sample = json.loads((CRITERION / name / "new" / "sample.json").read_text())
    fastest = min(t / i for t, i in zip(sample["times"], sample["iters"]))
    return est["median"]["point_estimate"] / 1e9, fastest / 1e9


def time_s(f, samples):
    """(median, fastest) seconds of `samples` calls after a warm-up."""
    f()
    ts = []
    for _ in range(samples):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), min(ts)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--samples", type=int, default=10)
    ap.add_argument("--no-cargo", action="store_true", help="read criterion's last results only")
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()

    mesh = ls.Mesh.load(REPO / "assets" / "armadillo.off")
    pts = bench_points(mesh)
    md = ls.MeshDistance(mesh, sign="parity")
    calls = {
        "signed_distance_1e5": lambda: md.signed_distance(pts),
        "sdf_grid_128": lambda: ls.sdf_grid(mesh, 128),
    }
    rows = {k: {"rust_s": [], "python_s": [], "rust_fastest_s": [], "python_fastest_s": []} for k in calls}
    for r in range(a.rounds):
        if not a.no_cargo:
            flt = "sdf/armadillo.off/(points_1e5_random|grid_from_mesh/128)$"
            subprocess.run(
                ["cargo", "bench", "-q", "-p", "levelsets-bench", "--bench", "sdf", "--", flt],
                cwd=REPO, check=True, stdout=subprocess.DEVNULL,
            )
        for k, f in calls.items():
            for side, (med, fast) in (("rust", criterion_s(BENCHES[k])), ("python", time_s(f, a.samples))):
                rows[k][f"{side}_s"].append(med)
                rows[k][f"{side}_fastest_s"].append(fast)
        print(f"round {r + 1}: " + ", ".join(
            f"{k} rust {rows[k]['rust_s'][-1] * 1e3:.2f} ms python {rows[k]['python_s'][-1] * 1e3:.2f} ms" for k in calls
        ), file=sys.stderr)
    out = {}
    for k, v in rows.items():
        ratios = [p / q for p, q in zip(v["python_s"], v["rust_s"])]
        fastest = min(v["python_fastest_s"]) / min(v["rust_fastest_s"])
        out[k] = {**v, "ratio": ratios, "median_ratio": statistics.median(ratios), "fastest_ratio": fastest}
        print(
            f"{k}: Python / Rust: medians {statistics.median(ratios):.3f} (rounds {', '.join(f'{x:.3f}' for x in ratios)}), "
            f"fastest calls {fastest:.3f} ({min(v['python_fastest_s']) * 1e3:.2f} / {min(v['rust_fastest_s']) * 1e3:.2f} ms)"
        )
    # The fixed cost of a call: one point (argument checks, the GIL released and taken back, the result array).
    one = pts[:1]
    fixed = time_s(lambda: md.signed_distance(one), 2000)[1]
    out["one_point_call_s"] = fixed
    print(f"a one-point signed_distance call: {fixed * 1e6:.1f} us")
    if a.json:
        a.json.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
