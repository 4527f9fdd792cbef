#!/usr/bin/env bash
# Jobs per hour of the coarse SPP case (mesh_size 1 mm, u_max 0.5 mm; six
# configurations) through `spp serve --cores 2`, against the same jobs run
# back to back with `spp simulate --threads 1`, two at a time (the same
# CPU budget and the same policy: one solver thread per job). Prints both
# rates, the service's overhead in wall time and in CPU time (utime + stime
# of the simulate processes, of the server process), and the machine's load
# average before each phase and at the end: other work on the machine slows
# either phase, and only the CPU-time comparison is robust to it.
# Usage: bench/service.sh
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/common.sh
load0=$(load)
configs=("1 4.8" "1 3.8" "1 2.8" "1 1.8" "1 0.8" "0.5 2.8")
n=${#configs[@]}

c0=$(cpu $$ children)
t0=$(date +%s.%N)
printf '%s\n' "${configs[@]}" | xargs -P 2 -L 1 sh -c \
  "$bin simulate --lx \$0 --hc \$1 --mesh-size 1.0 --u-max 0.5 --threads 1 --out $work/\$0-\$1.h5 > /dev/null 2>&1"
t1=$(date +%s.%N)
direct=$(awk "BEGIN {print $t1 - $t0}")
direct_cpu=$(awk "BEGIN {print $(cpu $$ children) - $c0}")

load1=$(load)
start_server
cases=$(printf '%s\n' "${configs[@]}" | awk '{printf "%s{\"lx\": %s, \"hc\": %s}", (NR > 1 ? "," : ""), $1, $2}')
c0=$(cpu "$server")
t0=$(date +%s.%N)
curl -sf -X POST "$url/v1/sweeps" -H 'Content-Type: application/json' -d "{\"name\": \"bench\", \"base\": {\"mesh_size\": 1.0, \"u_max\": 0.5}, \"cases\": [$cases]}" > /dev/null
until curl -sf "$url/v1/sweeps/1" | grep -q '"done":true'; do sleep 0.2; done
t1=$(date +%s.%N)
service=$(awk "BEGIN {print $t1 - $t0}")
service_cpu=$(awk "BEGIN {print $(cpu "$server") - $c0}")
curl -sf "$url/v1/sweeps/1" | grep -q "\"succeeded\":$n" || { echo "not all jobs succeeded" >&2; exit 1; }

printf 'jobs: %d (mesh_size 1.0, u_max 0.5), 2 cores\n' "$n"
printf 'load average (1, 5, 15 min): %s before spp simulate, %s before spp serve, %s at the end\n' \
  "$load0" "$load1" "$(load)"
awk -v n="$n" -v d="$direct" -v s="$service" -v dc="$direct_cpu" -v sc="$service_cpu" 'BEGIN {
  printf "spp simulate, 2 at a time: %6.1f s  %7.1f jobs/h  %6.1f s CPU\n", d, 3600 * n / d, dc
  printf "spp serve --cores 2:       %6.1f s  %7.1f jobs/h  %6.1f s CPU\n", s, 3600 * n / s, sc
  printf "service overhead: %+.1f %% wall time, %+.1f %% CPU time\n", 100 * (s - d) / d, 100 * (sc - dc) / dc
}'
