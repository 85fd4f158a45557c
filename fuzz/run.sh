#!/usr/bin/env bash
# Runs every fuzz target for SECONDS (default 30) each, on stable Rust through
# RUSTC_BOOTSTRAP (cargo-fuzz needs -Z flags). Corpora live in fuzz/corpus/<target>.
# Usage: fuzz/run.sh [SECONDS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")"
secs=${1:-30}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(robot_toml errors_toml plan_csv measurements_csv identify_pipeline urdf_chain urdf_nesting spatial_robot)
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
export RUSTC_BOOTSTRAP=1
# A harness that does not build is a failure, not a skipped run.
cargo fuzz build
for t in "${targets[@]}"; do
  echo "== fuzz $t for ${secs}s"
  cargo fuzz run "$t" "corpus/$t" -- -max_total_time="$secs" -rss_limit_mb=2048 -max_len=4096 2>&1 | grep -E "^#[0-9]+.*DONE|Done [0-9]+ runs|ERROR|panicked|SUMMARY" || true
  if ls artifacts/"$t"/crash-* >/dev/null 2>&1; then echo "crash found in $t"; exit 1; fi
done
