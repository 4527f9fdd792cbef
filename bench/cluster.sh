#!/usr/bin/env bash
# Cost of the Slurm executor: the README walk-through sweep (l_x 1, five H_c,
# mesh_size 1, u_max 0.5) through `spp serve --cores 2` and through
# `spp serve --executor slurm --slurm-max-workers 2` on a single-node Slurm
# cluster with 2 CPUs (scripts/slurm-cluster.sh), REPEAT times each,
# interleaved; wall time from the POST to the sweep done. Prints every run,
# the medians, the ratio Slurm / local (the acceptance bar: <= 1.15) and the
# load average before and after. A warm-up job runs first: the very first
# job after slurmctld starts waits for its first scheduling pass (~3 s),
# which a long-running cluster does not pay.
# Usage: bench/cluster.sh [REPEAT (3)]
set -euo pipefail
cd "$(dirname "$0")/.."
repeat=${1:-3}
scripts/slurm-cluster.sh available
source bench/common.sh
cluster=$work/slurm
trap '[ -n "$server" ] && kill "$server" 2>/dev/null; scripts/slurm-cluster.sh stop "$cluster" >/dev/null; rm -rf "$work"' EXIT
eval "export $(scripts/slurm-cluster.sh start "$cluster" 2)"
sweep='{"name": "lx1-hc", "base": {"lx": 1.0, "mu": 0.4, "mesh_size": 1.0, "u_max": 0.5},
        "grid": {"hc": [4.8, 3.8, 2.8, 1.8, 0.8]}}'

warm=$(sbatch --parsable --output=/dev/null --wrap true)
until [ -z "$(squeue -h -j "$warm" 2>/dev/null)" ]; do sleep 0.2; done

# serve DIR ARGS...: starts spp serve on a fresh DIR; sets $server and $url.
serve() {
  local dir=$1; shift
  $bin serve --data-dir "$dir" --bind 127.0.0.1:0 "$@" > "$dir.out" 2> "$dir.log" &
  server=$!
  until grep -q listening "$dir.out" 2>/dev/null; do sleep 0.1; done
  url=$(sed -n 's/.*listening on //p' "$dir.out")
}
# run: POSTs the sweep, waits for it, prints the wall time.
run() {
  local t0 t1
  t0=$(date +%s.%N)
  curl -sf -X POST "$url/v1/sweeps" -H 'Content-Type: application/json' -d "$sweep" > /dev/null
  until curl -sf "$url/v1/sweeps/1" | grep -q '"done":true'; do sleep 0.1; done
  t1=$(date +%s.%N)
  curl -sf "$url/v1/sweeps/1" | grep -q '"succeeded":5' || { echo "not all jobs succeeded" >&2; exit 1; }
  awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }'
}
stop() { kill "$server"; wait "$server" 2>/dev/null || true; server=; }

load0=$(load)
local_times=() slurm_times=()
for i in $(seq "$repeat"); do
  serve "$work/local-$i" --cores 2
  local_times+=("$(run)")
  stop
  serve "$work/slurm-$i" --executor slurm --slurm-max-workers 2 --slurm-worker-idle 1 \
    --slurm-sbatch-arg=--output=/dev/null
  slurm_times+=("$(run)")
  stop
  # The next round starts with the node's CPUs free again.
  until [ -z "$(squeue -h)" ]; do sleep 0.2; done
  printf 'round %d: local --cores 2 %6.2f s, slurm 2 workers %6.2f s\n' "$i" "${local_times[-1]}" "${slurm_times[-1]}"
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }
ml=$(median "${local_times[@]}")
ms=$(median "${slurm_times[@]}")
printf 'README sweep (5 jobs, mesh_size 1, u_max 0.5), median of %d: local %.2f s, slurm %.2f s, slurm / local = %.3f\n' \
  "$repeat" "$ml" "$ms" "$(awk -v a="$ms" -v b="$ml" 'BEGIN { print a / b }')"
printf 'load average (1, 5, 15 min): %s before, %s after\n' "$load0" "$(load)"
