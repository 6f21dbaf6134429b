#!/usr/bin/env bash
# Runs every fuzz target for SECONDS (default 600) one after another, with the corpus seeded from
# the bad-input corpus and the assets; findings land in artifacts/<target>/.
set -u
cd "$(dirname "$0")"
secs=${1:-600}
for t in read_obj read_off read_ply read_stl read_xyz read_npy read_model read_trajectory; do
  mkdir -p "corpus/$t" "artifacts/$t"
  echo "== $t for ${secs}s"
  cargo +nightly fuzz run -O "$t" "corpus/$t" -- -max_total_time="$secs" -max_len=16384 \
    -artifact_prefix="artifacts/$t/" -print_final_stats=1 2>&1 | tail -n 25
done
