#!/usr/bin/env bash
# The GPU section of the report: on a machine with a real GPU, the gpu criterion bench (the bake
# at samples-x 64, 128 and 256, per-point records at 10^6 and 10^7 points, narrow-band sparse
# grids' bricks at samples-x 512, 1024 and 2048, collision of 1M vertices, 20 Taubin iterations on 1M vertices,
# SIREN training steps at widths 64/128/256, each beside the CPU on the same machine), then
# benches/RESULTS-gpu.md with the card and driver named. A few minutes on an H100.
# A software adapter (lavapipe) is refused unless ALLOW_SOFTWARE=1: its figures are no GPU's.
set -euo pipefail
cd "$(dirname "$0")/.."
export LEVELSETS_BENCH_GPU_SAMPLES=256
LOG=target/gpu-bench.log
mkdir -p target
cargo bench -p levelsets-bench --bench gpu -- --warm-up-time 0.5 --measurement-time 2 2>&1 | tee "$LOG"
python3 - "$LOG" <<'PY'
import json, sys, time, pathlib, subprocess
log = open(sys.argv[1]).read().splitlines()
ad = next((l.split("\t") for l in log if l.startswith("ADAPTER\t")), None)
if ad is None:
    sys.exit("gpu.sh: the bench found no GPU adapter (see target/gpu-bench.log)")
_, name, backend, dtype, driver, info = (ad + [""] * 6)[:6]
import os
if dtype == "Cpu" and os.environ.get("ALLOW_SOFTWARE") != "1":
    sys.exit(f"gpu.sh: {name} is a software adapter; no GPU figures written (ALLOW_SOFTWARE=1 to write them labelled)")
crit = pathlib.Path("target/criterion")
def med(group, fn):
    # criterion writes group "gpu/<adapter>/<group>" as one folder with its odd characters
    # replaced: take this run's (the newest) folder of that group.
    dirs = sorted(crit.glob(f"gpu_*_{group}"), key=lambda d: d.stat().st_mtime)
    p = dirs[-1] / fn / "new" / "estimates.json" if dirs else None
    return json.loads(p.read_text())["median"]["point_estimate"] / 1e9 if p and p.exists() else None
rows = []
for n in (64, 128, 256):
    rows.append((f"bake armadillo, samples-x {n}", med("bake_armadillo", f"gpu_{n}"), med("bake_armadillo", f"cpu_{n}")))
for n in (1_000_000, 10_000_000):
    rows.append((f"per-point records, armadillo, {n:,} points", med("query_armadillo", f"gpu_{n}"), med("query_armadillo", f"cpu_{n}")))
for n in (512, 1024, 2048):
    rows.append((f"sparse grid's bricks, armadillo, samples-x {n}, band 3", med("sparse_armadillo", f"gpu_{n}"), med("sparse_armadillo", f"cpu_{n}")))
for st in ("Buffer", "Texture"):
    rows.append((f"SDF collision, 1M vertices ({st.lower()} grid)", med("collide_1M_vertices", f"gpu_{st}_totals"), med("collide_1M_vertices", "cpu")))
rows.append(("20 Taubin iterations, 1M vertices", med("taubin_1M_vertices_x20", "gpu"), med("taubin_1M_vertices_x20", "cpu")))
for w in (64, 128, 256):
    rows.append((f"SIREN training step, width {w}, batch 10,000", med("siren_train_step", f"gpu_width_{w}"), med("siren_train_step", f"cpu_width_{w}")))
try:
    smi = subprocess.run(["nvidia-smi", "--query-gpu=name,driver_version,memory.total", "--format=csv,noheader"], capture_output=True, text=True).stdout.strip()
except FileNotFoundError:
    smi = ""
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
L = ["# GPU benchmark results", "",
     f"`benches/gpu.sh` on {time.strftime('%Y-%m-%d', time.gmtime())}: **{name}** ({backend}, {dtype}; driver {driver} {info})"
     + (f"; nvidia-smi: {smi}" if smi else "") + f"; CPU beside it: {cpu}, {os.cpu_count()} threads. Criterion medians.", ""]
if dtype == "Cpu":
    L += ["**A software driver**: these figures show that the passes run, not a GPU's speed.", ""]
L += ["| operation | GPU | CPU (same machine) | CPU / GPU |", "|---|---|---|---|"]
fmt = lambda t: "—" if t is None else (f"{t:.3g} s" if t >= 1 else f"{t * 1e3:.3g} ms" if t >= 1e-3 else f"{t * 1e6:.3g} µs")
for what, g, c in rows:
    L.append(f"| {what} | {fmt(g)} | {fmt(c)} | {'—' if not (g and c) else f'{c / g:.1f}×'} |")
pathlib.Path("benches/RESULTS-gpu.md").write_text("\n".join(L) + "\n")
print("\n".join(L))
PY
