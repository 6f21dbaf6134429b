"""Throughput of the dataset pipeline on a dataset of 20 meshes (five copies each of armadillo,
bunny, spot and knot), back to back on the same machine:

- ``serial``: one process, one mesh after another, one thread a task (the single-process baseline);
- ``serial-all-threads``: one process, one mesh after another, each call on every core;
- ``process``: the local process pool, one worker a core, one thread a task;
- ``ray``: a local Ray instance, one task a core, one thread a task (timed from a running
  instance: ``ray.init``, seconds on a laptop, is paid once per cluster, not per dataset).

Meshes per second for each, and the ratios to ``serial``, over ``--rounds`` rounds (outputs
removed between runs).

    python crates/python/bench/dataset_scaling.py [--task sdf-grid] [--rounds 2] [--json OUT.json]
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
MESHES = ["armadillo.off", "bunny.off", "spot.ply", "knot.off"]

RUNNER = """
import json, sys, time
from levelsets import dataset
a = json.loads(sys.argv[1])
init = 0.0
if a["executor"] == "ray":
    import ray
    t = time.perf_counter()
    ray.init(num_cpus=a["cpus"], include_dashboard=False, logging_level="warning")
    init = time.perf_counter() - t
s = dataset.build(a["src"], a["out"], a["task"], executor=a["executor"], threads_per_task=a["threads"],
                  progress=False, **a["settings"])
assert s["failed"] == 0 and s["done"] == s["meshes"], s
print(json.dumps({"seconds": s["seconds"], "done": s["done"], "workers": s["workers"], "init": init}))
"""


def run(src, out, task, executor, threads, settings):
    """One whole pipeline run in a fresh interpreter (so the thread pool is sized for it)."""
    shutil.rmtree(out, ignore_errors=True)
    env = dict(os.environ)
    if executor == "serial" and threads == 0:
        env.pop("RAYON_NUM_THREADS", None)
        executor, threads = "serial", max(1, os.cpu_count() or 1)
    arg = json.dumps({"src": str(src), "out": str(out), "task": task, "executor": executor, "threads": threads,
                      "settings": settings, "cpus": os.cpu_count()})
    r = subprocess.run([sys.executable, "-c", RUNNER, arg], capture_output=True, text=True, env=env, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="sdf-grid", choices=("sdf-grid", "sample-sdf"))
    ap.add_argument("--samples-x", type=int, default=128)
    ap.add_argument("-n", type=int, default=100_000)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args()
    settings = {"samples_x": a.samples_x} if a.task == "sdf-grid" else {"n": a.n}
    with tempfile.TemporaryDirectory() as tmp:
        src, out = Path(tmp) / "in", Path(tmp) / "out"
        for m in MESHES:
            for k in range(5):
                d = src / f"copy{k}"
                d.mkdir(parents=True, exist_ok=True)
                shutil.copy(REPO / "assets" / m, d / m)
        # threads 0 = the serial run with every core per call.
        configs = [("serial", "serial", 1), ("serial-all-threads", "serial", 0), ("process", "process", 1), ("ray", "ray", 1)]
        rates = {name: [] for name, _, _ in configs}
        for r in range(a.rounds):
            for name, ex, th in configs:
                res = run(src, out, a.task, ex, th, settings)
                rates[name].append(res["done"] / res["seconds"])
                init = f" (after ray.init, {res['init']:.1f} s, not counted)" if ex == "ray" else ""
                print(f"round {r + 1} {name}: {res['done']} meshes in {res['seconds']:.2f} s{init}", file=sys.stderr)
    base = statistics.median(rates["serial"])
    summary = {
        "task": a.task,
        "settings": settings,
        "cpus": os.cpu_count(),
        "meshes": 20,
        "meshes_per_second": rates,
        "ratio_to_serial": {k: statistics.median(v) / base for k, v in rates.items()},
    }
    for k, v in summary["ratio_to_serial"].items():
        print(f"{k}: {statistics.median(rates[k]):.2f} meshes/s, {v:.2f}x serial")
    if a.json:
        a.json.write_text(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
