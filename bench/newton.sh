#!/usr/bin/env bash
# One Newton iteration on the two-body SPP mesh, 1 and 2 threads, median of
# 3 repetitions per phase. Usage: bench/newton.sh [mesh sizes...]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
sizes=("${@:-0.5 0.3}")
for s in ${sizes[@]}; do
  for t in 1 2; do
    ./target/release/spp bench-newton --mesh-size "$s" --threads "$t" --repeat 3 --lu
    echo
  done
done
