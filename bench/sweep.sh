#!/usr/bin/env bash
# The paper's sweep (SPEC section 1: l_x in {1, 0.75, 0.5, 0.25, 0} x H_c in
# {4.8, 3.8, 2.8, 1.8, 0.8}, mu 0.4) through `spp serve --cores 2`, each job
# run to separation (or u_max) at one mesh size. The l_x = 0 cases are
# submitted too: the service refuses them (the pillars never touch), so the
# sweep holds the 20 configurations that make contact.
# Prints the wall time from submission to the last job done, the server's CPU
# time, and per job: configuration, increments, Newton iterations, solve time
# (from the job's status) and the load average before and after.
# Usage: bench/sweep.sh [MESH_SIZE (0.5)] [SUBSTRATE_ELEMENT (2)]
set -euo pipefail
cd "$(dirname "$0")/.."
s=${1:-0.5}
se=${2:-2}
source bench/common.sh
start_server

echo "l_x = 0 (refused by design):"
curl -s -X POST "$url/v1/sweeps" -H 'Content-Type: application/json' \
  -d "{\"name\": \"lx0\", \"base\": {\"mesh_size\": $s}, \"cases\": [{\"lx\": 0, \"hc\": 2.8}]}"
echo
cases=
for lx in 1 0.75 0.5 0.25; do
  for hc in 4.8 3.8 2.8 1.8 0.8; do
    cases="$cases${cases:+,}{\"lx\": $lx, \"hc\": $hc}"
  done
done
load0=$(load)
c0=$(cpu "$server")
t0=$(date +%s.%N)
id=$(curl -sf -X POST "$url/v1/sweeps" -H 'Content-Type: application/json' \
  -d "{\"name\": \"paper\", \"base\": {\"mesh_size\": $s, \"substrate_element\": $se, \"mu\": 0.4}, \"cases\": [$cases]}" |
  sed -E 's/.*"id": ?([0-9]+).*/\1/')
until curl -sf "$url/v1/sweeps/$id" | grep -q '"done":true'; do sleep 1; done
t1=$(date +%s.%N)
printf 'mesh_size %s, substrate_element %s, 2 cores; load average %s before, %s after\n' \
  "$s" "$se" "$load0" "$(load)"
curl -sf "$url/v1/sweeps/$id" | grep -o '"counts":{[^}]*}'
curl -sf "$url/v1/sweeps/$id/jobs" > "$work/jobs.json"
python3 - "$work/jobs.json" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
jobs = d["jobs"] if isinstance(d, dict) else d
total = 0.0
for j in jobs:
    p, t = j["params"], j["timings"]
    total += t.get("solve_seconds") or 0.0
    print(f'l_x {p["lx"]:<5} H_c {p["hc"]:<4} {j["state"]:<10} increments {j["progress"]["increment"]:>4} '
          f'u {j["progress"]["u"]:7.3f} mm  solve {t.get("solve_seconds") or 0:7.1f} s')
print(f"sum of solve times {total:.1f} s")
EOF
awk -v a="$t0" -v b="$t1" -v c="$(cpu "$server")" -v c0="$c0" \
  'BEGIN { printf "sweep wall time %.1f s, server CPU %.1f s\n", b - a, c - c0 }'
