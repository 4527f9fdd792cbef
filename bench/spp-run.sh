#!/usr/bin/env bash
# The run benchmark: `spp simulate` at l_x 1, H_c 2.8, mu 0.4 to
# separation on 2 threads, REPEAT times per mesh size (default 3), one run at
# a time. Prints every run (wall, CPU, peak RSS and the deterministic counts)
# and the median wall time per mesh size.
# Usage: bench/spp-run.sh [mesh sizes...]   (default 0.5 0.3; REPEAT=3)
set -euo pipefail
cd "$(dirname "$0")/.."
source bench/common.sh
sizes=("${@:-0.5 0.3}")
repeat=${REPEAT:-3}
echo "load before: $(load)"
for s in ${sizes[@]}; do
  walls=()
  for i in $(seq "$repeat"); do
    /usr/bin/time -f "%e %U %M" -o "$work/time" \
      $bin simulate --lx 1 --hc 2.8 --mu 0.4 --mesh-size "$s" --substrate-element 2 \
      --threads 2 --out "$work/run.h5" > "$work/out" 2> /dev/null
    read -r wall user rss < "$work/time"
    walls+=("$wall")
    peak=$(sed -nE 's/peak shear force +([^ ]+) N at u = ([^ ]+) mm/B \1 N at \2 mm/p' "$work/out")
    counts=$(sed -nE 's/^increments ([0-9]+)  Newton iterations ([0-9]+) \(\+ ([0-9]+) in failed attempts\).*/\1 increments, \2 Newton iterations + \3 failed/p' "$work/out")
    linear=$(sed -nE 's/^factorizations ([0-9]+)  GMRES iterations ([0-9]+)  LU analyses ([0-9]+) \(([0-9]+) new orderings\)  floored pivots ([0-9]+)/\1 factorizations, \2 GMRES iterations, \3 LU analyses (\4 orderings), \5 floored pivots/p' "$work/out")
    echo "s = $s run $i: ${wall} s wall, ${user} s user, $((rss / 1024)) MB; $counts; $linear; $peak"
  done
  median=$(printf '%s\n' "${walls[@]}" | sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}')
  echo "s = $s: median wall ${median} s of $repeat runs"
done
echo "load after: $(load)"
