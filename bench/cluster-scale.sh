#!/usr/bin/env bash
# The queue under a cluster's load, simulated on this machine: WORKERS
# (50) `spp worker` processes against one `spp serve --cores 0` claim and
# complete JOBS (1000) tiny jobs (mesh_size 1, u_max 0.05: before first
# contact, a fraction of a second each; distinct mu, so no result is
# reused). Checks that every job succeeded on its first attempt with one
# claim (no job handed out twice under a live lease, none lost) and prints
# claims per second, the server's CPU time per job (utime + stime of the
# server process: the cost the queue and the uploads put on the service
# host, which sets how many nodes one server can feed) and the load average.
# On 2 cores the solves, not the queue, set the pace here.
# Usage: bench/cluster-scale.sh [WORKERS (50)] [JOBS (1000)]
set -euo pipefail
cd "$(dirname "$0")/.."
workers=${1:-50}
jobs=${2:-1000}
source bench/common.sh
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done; [ -n "$server" ] && kill "$server" 2>/dev/null; rm -rf "$work"' EXIT
$bin serve --data-dir "$work/data" --bind 127.0.0.1:0 --cores 0 --max-jobs "$jobs" \
  > "$work/serve.out" 2> "$work/serve.log" &
server=$!
until grep -q listening "$work/serve.out" 2>/dev/null; do sleep 0.1; done
url=$(sed -n 's/.*listening on //p' "$work/serve.out")
mus=$(awk -v n="$jobs" 'BEGIN { for (k = 1; k <= n; k++) printf "%s%.6f", (k > 1 ? "," : ""), k / n }')
curl -sf -X POST "$url/v1/sweeps" -H 'Content-Type: application/json' \
  -d "{\"name\": \"scale\", \"base\": {\"mesh_size\": 1.0, \"u_max\": 0.05}, \"grid\": {\"mu\": [$mus]}}" > /dev/null
load0=$(load)
c0=$(cpu "$server")
t0=$(date +%s.%N)
for i in $(seq "$workers"); do
  $bin worker --server "$url" --token-file "$work/data/worker.token" --exit-when-idle 5 \
    2> "$work/worker-$i.log" &
  pids+=($!)
done
until curl -sf "$url/v1/sweeps/1" | grep -q '"done":true'; do sleep 0.5; done
t1=$(date +%s.%N)
c1=$(cpu "$server")
curl -sf "$url/v1/sweeps/1" > "$work/sweep.json"
curl -sf "$url/v1/sweeps/1/jobs" > "$work/jobs.json"
python3 - "$work/jobs.json" "$work/serve.log" "$jobs" <<'PY'
import collections, json, re, sys
jobs = json.load(open(sys.argv[1]))
n = int(sys.argv[3])
states = collections.Counter(j["state"] for j in jobs)
attempts = collections.Counter(j["attempts"] for j in jobs)
claims = collections.Counter()
stored = collections.Counter()
for line in open(sys.argv[2]):
    m = re.search(r"job=(\d+)", line)
    if not m:
        continue
    if "claimed by a remote worker" in line:
        claims[int(m.group(1))] += 1
    elif "result stored" in line:
        stored[int(m.group(1))] += 1
print(f"jobs {len(jobs)}: states {dict(states)}, attempts {dict(attempts)}")
print(f"claims logged {sum(claims.values())} for {len(claims)} jobs, most for one job {max(claims.values())}; "
      f"results stored {sum(stored.values())}, most for one job {max(stored.values())}")
ok = (states["succeeded"] == n and attempts[1] == n and len(claims) == n
      and max(claims.values()) == 1 and max(stored.values()) == 1)
print("no job claimed twice, none lost" if ok else "FAILED: a job was claimed twice or lost")
sys.exit(0 if ok else 1)
PY
awk -v n="$jobs" -v w="$workers" -v a="$t0" -v b="$t1" -v c0="$c0" -v c1="$c1" 'BEGIN {
  printf "%d workers, %d jobs in %.1f s: %.1f claims/s; server CPU %.2f s = %.2f ms per job\n",
    w, n, b - a, n / (b - a), c1 - c0, 1000 * (c1 - c0) / n }'
printf 'load average (1, 5, 15 min): %s before, %s after\n' "$load0" "$(load)"
