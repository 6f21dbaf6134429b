"""The dataset pipeline: 6 meshes, one corrupt, in a temporary folder: 5 outputs equal to the
direct calls, the corrupt one recorded, and a rerun that does nothing; on Ray, on the process
pool, and through `python -m levelsets.dataset`."""

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

import levelsets as ls
from levelsets import dataset

GOOD = ["bunny.off", "spot.ply", "sub/knot.off", "sub/deeper/suzanne.obj", "teapot_open.obj"]


@pytest.fixture
def folder(tmp_path, assets):
    src = tmp_path / "in"
    for rel in GOOD:
        (src / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(assets / os.path.basename(rel), src / rel)
    (src / "sub" / "corrupt.ply").write_bytes(b"ply\nformat ascii 1.0\nelement vertex 3\nend_header\n0 0\n")
    (src / "notes.txt").write_text("not a mesh")
    return src, tmp_path / "out"


def mtimes(out):
    return {p: p.stat().st_mtime_ns for p in out.rglob("*.npz")}


def check_first_run(src, out, s):
    assert (s["meshes"], s["done"], s["failed"], s["skipped"]) == (6, 5, 1, 0)
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*.npz")) == sorted(
        os.path.splitext(r)[0] + ".npz" for r in GOOD
    )
    lines = (out / "failures.jsonl").read_text().splitlines()
    assert len(lines) == 1
    rec = json.loads(lines[0])
    assert rec["mesh"] == "sub/corrupt.ply" and "sub/corrupt.ply" in rec["error"]
    assert json.loads((out / "summary.json").read_text())["done"] == 5
    assert not list(out.rglob("*.tmp"))


def check_rerun(out, s, before):
    assert (s["done"], s["failed"], s["skipped"], s["skipped_failed"]) == (0, 0, 5, 1)
    assert mtimes(out) == before
    assert len((out / "failures.jsonl").read_text().splitlines()) == 1


def test_process_pool_sdf_grid(folder, assets):
    src, out = folder
    s = dataset.build(src, out, "sdf-grid", executor="process", workers=2, samples_x=24, progress=False)
    check_first_run(src, out, s)
    z = np.load(out / "sub" / "knot.npz")
    g = ls.sdf_grid(ls.Mesh.load(assets / "knot.off"), samples_x=24)
    assert np.array_equal(z["sdf"], g.values) and np.array_equal(z["origin"], g.origin)
    assert z["spacing"] == np.float32(g.spacing)
    before = mtimes(out)
    check_rerun(out, dataset.build(src, out, "sdf-grid", executor="process", samples_x=24, progress=False), before)
    # A mended file is tried again; a lost output is made again.
    (src / "sub" / "corrupt.ply").write_bytes((assets / "spot.ply").read_bytes())
    (out / "bunny.npz").unlink()
    s = dataset.build(src, out, "sdf-grid", executor="serial", samples_x=24, progress=False)
    assert (s["done"], s["failed"], s["skipped"]) == (2, 0, 4)
    assert (out / "failures.jsonl").read_text() == ""


def test_ray_sample_sdf(folder, assets):
    if not dataset._have_ray():
        if os.environ.get("LEVELSETS_REQUIRE_RAY") == "1":
            pytest.fail("Ray is not installed and LEVELSETS_REQUIRE_RAY=1")
        pytest.skip("Ray is not installed (pip install './crates/python[ray]')")
    import ray

    src, out = folder
    try:
        s = dataset.build(src, out, "sample-sdf", executor="ray", workers=2, n=4000, seed=3, progress=False)
        assert s["executor"] == "ray"
        check_first_run(src, out, s)
        z = np.load(out / "bunny.npz")
        want = ls.sample_sdf(ls.Mesh.load(assets / "bunny.off"), n=4000, seed=3)
        assert all(np.array_equal(z[k], want[k]) for k in want)
        before = mtimes(out)
        check_rerun(out, dataset.build(src, out, "sample-sdf", executor="ray", n=4000, seed=3, progress=False), before)
    finally:
        ray.shutdown()


def test_command_line(folder):
    src, out = folder
    cmd = [sys.executable, "-m", "levelsets.dataset", str(src), str(out), "--task", "sdf-grid", "--samples-x", "16"]
    r = subprocess.run([*cmd, "--executor", "process", "--workers", "2"], capture_output=True, text=True)
    assert r.returncode == 1, r.stderr  # one mesh has no output
    s = json.loads(r.stdout)
    assert (s["done"], s["failed"]) == (5, 1)
    assert "[6/6]" in r.stderr and "FAILED" in r.stderr and "sub/corrupt.ply" in r.stderr
    r = subprocess.run([*cmd, "--quiet"], capture_output=True, text=True)
    assert json.loads(r.stdout)["skipped"] == 5 and r.stderr.strip() == ""
    bad = subprocess.run([*cmd, "--samples-x", "1"], capture_output=True, text=True)
    assert bad.returncode == 1 and "samples_x: must be at least 2" in bad.stderr
    missing = subprocess.run([*cmd[:3], str(src / "nope"), str(out), "--task", "sdf-grid"], capture_output=True, text=True)
    assert missing.returncode == 1 and "not a directory" in missing.stderr
