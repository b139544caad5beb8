#!/usr/bin/env bash
# Runs every fuzz target (or those named) for SECONDS each (-max_total_time=S, default 20)
# or N executions (-runs=N), from the seeds in fuzz/seeds/<target> in a fresh corpus and
# with a fixed seed, so that a shorter run (CI's) explores a prefix of a longer one; a
# finding is written to fuzz/artifacts/<target>/ and fails the run.
# Usage: fuzz/run.sh [-runs=N|-max_total_time=S] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")"
limit=${1:--max_total_time=20}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  targets=(ply pcd xyz obj stl gripper_toml gripper_xml poses_csv trials_csv map_folder hold_model)
fi
for t in "${targets[@]}"; do
  rm -rf "corpus/$t"
  mkdir -p "corpus/$t"
  cargo +nightly fuzz run -O "$t" "corpus/$t" "seeds/$t" -- "$limit" -seed=1 -max_len=4096 -timeout=5 -rss_limit_mb=2048 -print_final_stats=1 2>&1 \
    | grep -E "^stat::number_of_executed_units|^Done|panicked|ERROR|crash-" || true
  test "${PIPESTATUS[0]}" -eq 0
done
