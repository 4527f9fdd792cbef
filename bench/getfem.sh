#!/usr/bin/env bash
# The SPP problem solved by GetFEM, an independent peer of spp (docs/peers.md).
#
#   bench/getfem.sh run [spp_getfem.py flags...]
#       Installs python3-getfem (Debian) if it is missing, then solves one case
#       single-threaded under nice, e.g.
#         bench/getfem.sh run --lx 1 --mu 0.4 --du 0.2 --u-max 5.1 --out lx1.csv
#       (flags: /usr/bin/python3 bench/getfem/spp_getfem.py --help).
#   bench/getfem.sh compare GETFEM.csv SPP.h5 [U_MAX]
#       F_s and F_n of both codes side by side: peaks, the first F_n peak C,
#       RMS differences as % of the peaks (bench/getfem/compare.py; needs
#       python3-h5py, installed if missing).
#
# GetFEM takes 30-120 s per load step on this mesh (41k unknowns, one core);
# not part of make test or CI. The Debian module is seen only by /usr/bin/python3.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-}
[ $# -gt 0 ] && shift
case "$mode" in
  run|compare) ;;
  *) sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'; exit 2 ;;
esac

need() { # need MODULE PACKAGE: apt-get install PACKAGE unless python can import MODULE
  /usr/bin/python3 -c "import $1" 2>/dev/null && return 0
  echo "getfem: installing $2" >&2
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "$2" >/dev/null
}

if [ "$mode" = run ]; then
  need getfem python3-getfem
  OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 exec nice -n 5 /usr/bin/python3 bench/getfem/spp_getfem.py "$@"
else
  need h5py python3-h5py
  need numpy python3-numpy
  exec /usr/bin/python3 bench/getfem/compare.py "$@"
fi
