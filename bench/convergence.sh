#!/usr/bin/env bash
# Mesh convergence of F_s and F_n over the paper's grid: one sweep through
# `spp serve --cores 2` (l_x x H_c x mesh size, mu 0.4, the default
# substrate, each job stopped at the onset of the snap), its sweep file
# downloaded and read by bench/convergence.py, which prints the table of
# BENCHMARKS.md (B, C, RMS differences between successive meshes, the
# largest F_n jump). Also prints the sweep's wall time and each job's solve
# time.
# Usage: bench/convergence.sh [MESH_SIZES (0.5,0.4,0.3)] [LX (1,0.75,0.5,0.25)]
#                             [HC (4.8,3.8,2.8,1.8,0.8)] [MAX_INCREMENTS (0.2)]
# (several largest increments, e.g. 0.2,0.1: the increment-halving check).
# KEEP=FILE keeps the sweep file (every job's /history) as FILE.
# The whole default grid is 60 jobs, hours on 2 cores (s = 0.3 alone about
# 3 minutes per job); a row, e.g. `bench/convergence.sh 0.5,0.4,0.3 1,0.75,0.5,0.25 2.8`,
# about 20 minutes.
set -euo pipefail
# The body is one function, read whole before it runs: editing this file
# during a run (hours for the whole grid) cannot change what the run does.
main() {
cd "$(dirname "$0")/.."
meshes=${1:-0.5,0.4,0.3}
lxs=${2:-1,0.75,0.5,0.25}
hcs=${3:-4.8,3.8,2.8,1.8,0.8}
steps=${4:-0.2}
scripts/setup-python.sh
python=target/python-tests/bin/python
source bench/common.sh
start_server
spec="{\"name\": \"convergence\", \"base\": {\"mu\": 0.4, \"stop_at_snap\": true},
       \"grid\": {\"lx\": [$lxs], \"hc\": [$hcs], \"mesh_size\": [$meshes],
       \"max_increment\": [$steps]}}"
load0=$(load)
t0=$(date +%s.%N)
id=$(curl -sf -X POST "$url/v1/sweeps" -H 'Content-Type: application/json' -d "$spec" |
  sed -E 's/.*"id": ?([0-9]+).*/\1/')
until curl -sf "$url/v1/sweeps/$id" | grep -q '"done":true'; do sleep 5; done
t1=$(date +%s.%N)
curl -sf "$url/v1/sweeps/$id" | grep -o '"counts":{[^}]*}'
curl -sf "$url/v1/sweeps/$id/jobs" > "$work/jobs.json"
python3 - "$work/jobs.json" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
for j in d["jobs"] if isinstance(d, dict) else d:
    p, t = j["params"], j["timings"]
    print(f'l_x {p["lx"]:<5} H_c {p["hc"]:<4} s {p["mesh_size"]:<4} '
          f'increment {p.get("max_increment", 0.2):<5} {j["state"]:<10} '
          f'increments {j["progress"]["increment"]:>4}  solve {t.get("solve_seconds") or 0:7.1f} s')
EOF
awk -v a="$t0" -v b="$t1" -v l0="$load0" -v l1="$(load)" \
  'BEGIN { printf "sweep wall time %.0f s; load average %s before, %s after\n", b - a, l0, l1 }'
curl -sf -o "$work/sweep.h5" "$url/v1/sweeps/$id/results.h5"
"$python" bench/convergence.py "$work/sweep.h5"
if [ -n "${KEEP:-}" ]; then cp "$work/sweep.h5" "$KEEP"; fi
}
main "$@"
