"""NVIDIA Warp's signed distance with winding-number signs (`mesh_query_point_sign_winding_number`,
the fast winding number of Barill et al. with Warp's default accuracy 2 and threshold 1/2), on
Warp's CPU device: the peer of our open-mesh per-point query in benches/report.py.

    signed_distance(v, f, pts) -> (seconds, values negative inside)

Warp's CPU kernels run on one thread; the time excludes building Warp's mesh and compiling the
kernel (one warm-up launch), as ours excludes building the BVH.
"""

import time

import numpy as np
import warp as wp

wp.config.quiet = True


@wp.kernel
def _signed(mesh: wp.uint64, pts: wp.array(dtype=wp.vec3), out: wp.array(dtype=float)):
    tid = wp.tid()
    p = pts[tid]
    q = wp.mesh_query_point_sign_winding_number(mesh, p, 1.0e30)
    d = float(0.0)
    if q.result:
        c = wp.mesh_eval_position(mesh, q.face, q.u, q.v)
        d = q.sign * wp.length(c - p)
    out[tid] = d


def signed_distance(v, f, pts, runs=1):
    wp.init()
    dev = "cpu"
    mesh = wp.Mesh(points=wp.array(v.astype(np.float32), dtype=wp.vec3, device=dev),
                   indices=wp.array(f.astype(np.int32).reshape(-1), dtype=int, device=dev),
                   support_winding_number=True)
    p = wp.array(pts.astype(np.float32), dtype=wp.vec3, device=dev)
    out = wp.zeros(len(pts), dtype=float, device=dev)
    wp.launch(_signed, dim=1, inputs=[mesh.id, p, out], device=dev)  # compiles the kernel
    best = float("inf")
    for _ in range(runs):
        t = time.perf_counter()
        wp.launch(_signed, dim=len(pts), inputs=[mesh.id, p, out], device=dev)
        wp.synchronize_device(dev)
        best = min(best, time.perf_counter() - t)
    return best, out.numpy().astype(np.float64)
