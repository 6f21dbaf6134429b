#!/usr/bin/env bash
# SIREN training steps per second, ours (criterion, `siren` bench) against PyTorch
# (peers/siren_torch.py: same network, batch and loss), back to back for ROUNDS rounds (default 2)
# on this machine's CPU, and the quality run: width 128 for SECONDS (default 300) on
# armadillo_100k.xyz with each loss, its `siren eval --mesh` figures (inside IoU on 100k points,
# ghosts, Chamfer distance against the mesh).
#   benches/siren_compare.sh [ROUNDS] [SECONDS]      VENV=... to reuse a venv with torch
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-2}
secs=${2:-300}
venv=${VENV:-benches/peers/.venv-siren}
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q -r benches/peers/requirements-siren.txt
fi
py="$venv/bin/python"
out=$(mktemp -d)
cargo build --release -q -p levelsets
cloud=assets/pointclouds/armadillo_100k.xyz
for r in $(seq "$rounds"); do
  cargo bench -q -p levelsets-bench --bench siren -- train_step --warm-up-time 2 --measurement-time 10 >/dev/null 2>&1
  for w in 64 128 256; do
    cp target/criterion/siren_train_step/width_$w/new/estimates.json "$out/ours_${w}_$r.json"
  done
  "$py" benches/peers/siren_torch.py speed --cloud "$cloud" --steps 20 > "$out/torch_$r.jsonl"
done
"$py" - "$out" "$rounds" <<'PY'
import json, sys, statistics as st
out, rounds = sys.argv[1], int(sys.argv[2])
print("| width | ours steps/s (rounds) | PyTorch steps/s (rounds) | ratio (min–max) |")
print("|---|---|---|---|")
for w in (64, 128, 256):
    ours = [1e9 / json.load(open(f"{out}/ours_{w}_{r}.json"))["median"]["point_estimate"] for r in range(1, rounds + 1)]
    torch = [next(json.loads(l)["steps_per_second"] for l in open(f"{out}/torch_{r}.jsonl") if json.loads(l)["width"] == w)
             for r in range(1, rounds + 1)]
    ratios = [o / t for o, t in zip(ours, torch)]
    print(f"| {w} | {', '.join(f'{o:.1f}' for o in ours)} | {', '.join(f'{t:.1f}' for t in torch)} | "
          f"{st.median(ratios):.2f}× ({min(ratios):.2f}–{max(ratios):.2f}) |")
PY
if [ "$secs" != 0 ]; then
  # The quality figures come from `levelsets siren eval` (the same as `siren train --eval-mesh`).
  for loss in robust paper; do
    target/release/levelsets siren train "$cloud" -o "$out/arm128_$loss.siren" --width 128 --seconds "$secs" --loss "$loss" \
      --backend cpu --json -q > "$out/train_$loss.json"
    target/release/levelsets siren eval "$out/arm128_$loss.siren" --mesh assets/armadillo.off --json -q > "$out/quality_$loss.json"
    "$py" -c "import json; t=json.load(open('$out/train_$loss.json')); q=json.load(open('$out/quality_$loss.json')); print(f\"width 128, $loss loss, {t['steps']} steps in $secs s: inside IoU {q['inside_iou']:.4f}, ghosts {100*q['ghost_fraction']:.3f} %, Chamfer {100*q['chamfer_over_diagonal']:.3f} % of the diagonal\")"
  done
fi
