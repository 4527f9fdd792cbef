#!/usr/bin/env bash
# spp side by side with CalculiX on the same mesh (docs/peers.md).
#
#   bench/peer.sh compare [spp simulate flags...]
#       Exports the job as a deck (spp export-inp), runs CalculiX on it, then
#       spp simulate on the same job (one after the other, 2 threads each),
#       and writes the comparison table (peaks, RMS differences, wall times
#       and their ratio, load averages) to $OUT/table.md, the curves to
#       $OUT/curves.svg. Example (the coarse mesh of BENCHMARKS.md):
#         bench/peer.sh compare --lx 1 --hc 2.8 --mu 0.4 --mesh-size 0.75 --substrate-element 2
#   bench/peer.sh check [--u-max U] [extra export-inp flags...]
#       Runs the exported deck in CalculiX for l_x in {1, 0.75, 0.5} x H_c in
#       {4.8, 2.8, 0.8} on the coarse mesh (s = 0.75, substrate 2 mm) with a
#       short driver travel (default u_max = 1 mm: a few increments past first
#       contact at u = 0.1 mm), plus H_c = 4.8 with tip contact, and reports
#       per deck whether CalculiX read it and finished without errors.
#   bench/peer.sh locking
#       The element check: spp's locking cantilever (SPEC 7) in spp (mean
#       dilatation, plain hex8) and CalculiX (C3D8, C3D8I, C3D8R), same mesh,
#       against Timoshenko (spp peer-locking); table in $OUT/table.md.
#
# Environment: OUT (default bench/peer-out/<mode>-<time>), ELEMENT (C3D8I),
# PROCEDURE (static), CCX (ccx). CalculiX runs under nice -n 10 with
# OMP_NUM_THREADS=2 CCX_NPROC_EQUATION_SOLVER=2; installs calculix-ccx
# (Debian) if ccx is missing. Not part of make test or CI.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
mode=${1:-}
[ $# -gt 0 ] && shift
case "$mode" in
  compare|check|locking) ;;
  *) sed -n '2,25p' "$0" | sed 's/^# \{0,1\}//'; exit 2 ;;
esac

CCX=${CCX:-ccx}
ELEMENT=${ELEMENT:-C3D8I}
PROCEDURE=${PROCEDURE:-static}
if ! command -v "$CCX" >/dev/null; then
  echo "peer: installing calculix-ccx" >&2
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends calculix-ccx >/dev/null
fi
cargo build --release -q
spp="$root/target/release/spp"
OUT=${OUT:-bench/peer-out/$mode-$(date +%Y%m%d-%H%M%S)}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)

load() { cut -d' ' -f1-3 /proc/loadavg | sed 's/ /, /g'; }

# timed FILE CMD...: runs CMD, writes "wall cpu" seconds (cpu = user +
# system of CMD and its children) to FILE; CMD's own output as redirected.
timed() {
  local file=$1 status=0
  shift
  /usr/bin/time -f '%e %U %S' -o "$file.raw" "$@" || status=$?
  # The last line (time puts "Command exited with non-zero status" first).
  tail -n 1 "$file.raw" | awk '{ printf "%.1f %.1f\n", $1, $2 + $3 }' >"$file"
  return $status
}

# run_ccx NAME: runs $OUT/NAME.inp; prints "status|wall|cpu|load".
run_ccx() {
  local name=$1 l status
  l=$(load)
  (cd "$OUT" && OMP_NUM_THREADS=2 CCX_NPROC_EQUATION_SOLVER=2 \
    timed "$name.time" nice -n 10 "$CCX" -i "$name" >"$name.log" 2>&1) || true
  if grep -q '\*ERROR' "$OUT/$name.log"; then
    status="error: $(grep -m1 -A1 '\*ERROR' "$OUT/$name.log" | tr -s ' \n' ' ' | cut -c1-120)"
  elif grep -q 'Job finished' "$OUT/$name.log"; then
    status=finished
  else
    status="stopped without 'Job finished'"
  fi
  read -r wall cpu <"$OUT/$name.time"
  echo "$status|$wall|$cpu|$l"
}

# Increments, last driver u, and F_s, F_n there, as CalculiX printed them.
dat_summary() {
  awk '/total force \(fx,fy,fz\) for set TOP_DRIVEN/ { getline; getline; fs = $2; fn = -$3 }
       /displacements \(vx,vy,vz\) for set DRIVER/ { getline; getline; n++; u = $3 }
       END { printf "%d|%.3f|%.4f|%.4f", n, u, fs, fn }' "$1"
}

if [ "$mode" = locking ]; then
  "$spp" peer-locking --dir "$OUT" --ccx "$CCX" | tee "$OUT/table.md"
  exit 0
fi

if [ "$mode" = check ]; then
  u_max=1.0
  if [ "${1:-}" = "--u-max" ]; then u_max=$2; shift 2; fi
  table="$OUT/table.md"
  {
    echo "CalculiX $(dpkg-query -W -f='${Version}' calculix-ccx 2>/dev/null || echo '?') on the exported deck: element $ELEMENT, $PROCEDURE, mesh 0.75 mm, substrate 2 mm, u_max $u_max mm"
    echo
    echo "| l_x | H_c (mm) | tip contact | CalculiX | increments | last u (mm) | F_s, F_n there (N) | wall time (s) | load average |"
    echo "|---|---|---|---|---|---|---|---|---|"
  } >"$table"
  cases=()
  for lx in 1 0.75 0.5; do for hc in 4.8 2.8 0.8; do cases+=("$lx $hc no"); done; done
  cases+=("1 4.8 yes")
  for c in "${cases[@]}"; do
    read -r lx hc tip <<<"$c"
    name="check-lx$lx-hc$hc"
    if [ "$tip" = yes ]; then name+=-tip; fi
    flags=(--lx "$lx" --hc "$hc" --mesh-size 0.75 --substrate-element 2 --u-max "$u_max"
           --element "$ELEMENT" --procedure "$PROCEDURE" --no-field-output)
    if [ "$tip" = yes ]; then flags+=(--tip-contact); fi
    "$spp" export-inp "${flags[@]}" "$@" --out "$OUT/$name.inp" >/dev/null
    IFS='|' read -r status secs _ l <<<"$(run_ccx "$name")"
    IFS='|' read -r n u fs fn <<<"$(dat_summary "$OUT/$name.dat")"
    echo "| $lx | $hc | $tip | $status | $n | $u | $fs, $fn | $secs | $l |" | tee -a "$table"
  done
  echo "wrote $table"
  exit 0
fi

# compare: the job's flags are those of spp simulate.
name=peer
"$spp" export-inp "$@" --element "$ELEMENT" --procedure "$PROCEDURE" --out "$OUT/$name.inp" | tee "$OUT/export.txt"
echo "CalculiX ($ELEMENT, $PROCEDURE) on $OUT/$name.inp ..." >&2
IFS='|' read -r ccx_status ccx_secs ccx_cpu ccx_load <<<"$(run_ccx "$name")"
IFS='|' read -r ccx_n ccx_u _ _ <<<"$(dat_summary "$OUT/$name.dat")"
echo "CalculiX: $ccx_status, $ccx_n increments to u = $ccx_u mm, $ccx_secs s, CPU $ccx_cpu s (load $ccx_load)" >&2
echo "spp simulate ..." >&2
spp_load=$(load)
timed "$OUT/spp.time" "$spp" simulate "$@" --threads 2 --out "$OUT/spp.h5" 2>"$OUT/spp.log" >"$OUT/spp.txt"
read -r spp_secs spp_cpu <"$OUT/spp.time"
echo "spp: $(grep -E '^(increments|wall)' "$OUT/spp.txt" | tr '\n' ' ') (load $spp_load)" >&2
{
  "$spp" peer-compare --spp "$OUT/spp.h5" --dat "$OUT/$name.dat" \
    --title "spp $* against CalculiX ($ELEMENT, $PROCEDURE)" \
    --spp-seconds "$spp_secs" --peer-seconds "$ccx_secs" \
    --spp-cpu-seconds "$spp_cpu" --peer-cpu-seconds "$ccx_cpu" \
    --spp-load "$spp_load" --peer-load "$ccx_load" --svg "$OUT/curves.svg"
  echo
  echo "CalculiX: $ccx_status; $ccx_n increments, last u = $ccx_u mm."
  echo "spp: $(grep -E '^(increments|max penetration)' "$OUT/spp.txt" | tr '\n' ';')"
} | tee "$OUT/table.md"
echo "wrote $OUT/table.md, $OUT/curves.svg" >&2
