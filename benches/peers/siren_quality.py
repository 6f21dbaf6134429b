"""Quality of a fitted SIREN against its mesh, through the levelsets CLI alone:
inside IoU and sign agreement on 100k uniform points in the mesh's padded box (5 %, as `sdf`),
against the mesh's exact sign; and the Chamfer distance (mean of both one-sided mean distances)
between the reconstruction and the mesh, as a fraction of the box diagonal.

  python siren_quality.py --levelsets BIN --mesh M.off [--model M.siren | --values V.npy] --work DIR
"""
import argparse, json, os, subprocess
import numpy as np


def run(*args):
    subprocess.run([str(a) for a in args], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def mesh_box(path):
    # The box from `info --json`.
    out = subprocess.run([ARGS.levelsets, "info", path, "--json"], check=True, capture_output=True, text=True).stdout
    b = json.loads(out)["bbox"]
    return np.array(b["min"]), np.array(b["max"])


def main():
    global ARGS
    ap = argparse.ArgumentParser()
    ap.add_argument("--levelsets", required=True)
    ap.add_argument("--mesh", required=True)
    ap.add_argument("--model")
    ap.add_argument("--values", help="predicted values at the points written by --write-points")
    ap.add_argument("--work", required=True)
    ap.add_argument("--samples-x", type=int, default=256)
    ap.add_argument("--points", type=int, default=100_000)
    a = ARGS = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    lo, hi = mesh_box(a.mesh)
    pad = 0.05 * (hi - lo).max()
    lo, hi = lo - pad, hi + pad
    rng = np.random.default_rng(0)
    pts = (lo + rng.random((a.points, 3)) * (hi - lo)).astype(np.float32)
    P = os.path.join(a.work, "uniform.npy")
    np.save(P, pts)
    T = os.path.join(a.work, "truth.npy")
    run(a.levelsets, "sdf", a.mesh, "--points", P, "-o", T, "-q")
    truth = np.load(T)
    res = {"mesh": os.path.basename(a.mesh), "points": a.points}
    if a.model:
        V = os.path.join(a.work, "pred.npy")
        run(a.levelsets, "siren", "query", a.model, P, "-o", V, "-q")
    else:
        V = a.values
    pred = np.load(V)
    ti, pi = truth < 0, pred < 0
    res["inside_iou"] = float((ti & pi).sum() / max((ti | pi).sum(), 1))
    res["sign_agreement"] = float((ti == pi).mean())
    res["all_outside_agreement"] = float((~ti).mean())
    if a.model:
        R = os.path.join(a.work, "recon.obj")
        run(a.levelsets, "siren", "mesh", a.model, "--samples-x", a.samples_x, "-o", R, "-q")
        verts = np.array([[float(t) for t in l.split()[1:4]] for l in open(R) if l.startswith("v ")], dtype=np.float32)
        RV = os.path.join(a.work, "recon_vertices.npy")
        np.save(RV, verts)
        D1 = os.path.join(a.work, "d1.npy")
        run(a.levelsets, "sdf", a.mesh, "--points", RV, "-o", D1, "-q")
        S = os.path.join(a.work, "mesh_samples.xyz")
        run(a.levelsets, "sample-points", a.mesh, "-n", 100_000, "-o", S)
        ms = np.loadtxt(S)[:, :3].astype(np.float32)
        MS = os.path.join(a.work, "mesh_samples.npy")
        np.save(MS, ms)
        D2 = os.path.join(a.work, "d2.npy")
        run(a.levelsets, "sdf", R, "--points", MS, "-o", D2, "-q", "--sign", "winding")
        diag = float(np.linalg.norm(hi - lo - 2 * pad))
        d1, d2 = np.abs(np.load(D1)).mean(), np.abs(np.load(D2)).mean()
        res["chamfer"] = float(0.5 * (d1 + d2))
        res["chamfer_over_diagonal"] = float(0.5 * (d1 + d2) / diag)
        res["recon_vertices"] = int(len(verts))
    print(json.dumps(res))


if __name__ == "__main__":
    main()
