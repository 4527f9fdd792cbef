#!/usr/bin/env bash
# Installs what a fresh machine of this kind lacks to build and test spp:
# Debian packages (pkg-config; HDF5 1.10 headers and tools for the result
# files; curl for the README walk-through; Slurm and munge for the tests of
# the Slurm executor, which start a single-node cluster of their own).
# Headless Chromium for the test of the web page is scripts/setup-browser.sh.
# Idempotent and quick when everything is present; called by every Makefile
# target, so nobody runs it by hand.
set -euo pipefail

packages=(pkg-config libhdf5-dev hdf5-tools curl slurmctld slurmd slurm-client munge)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""
  [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

command -v cargo >/dev/null || { echo "setup: cargo not found; install Rust (rustup) first" >&2; exit 1; }

# .cargo/config.toml builds for x86-64-v3 (AVX2, FMA, BMI2): a CPU without
# them would stop the programs with an illegal instruction. Say so here.
if [ "$(uname -m)" = x86_64 ] && [ -z "${RUSTFLAGS+set}" ]; then
  for flag in avx2 fma bmi2; do
    grep -qw "$flag" /proc/cpuinfo || {
      echo "setup: this CPU lacks $flag, which the x86-64-v3 build of .cargo/config.toml needs;" \
        "build portably with RUSTFLAGS=\"\" (the same results, slower)" >&2
      exit 1
    }
  done
fi
