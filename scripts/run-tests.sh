#!/usr/bin/env bash
# Runs the whole test suite (every test binary of `cargo test --workspace
# --all-targets`) and closes with one summary line "tests: N passed, M
# failed" summed over every binary. Arguments go to the build (cargo).
#
# The discrepancy acceptance binary (tests/discrepancy: minutes of solves
# that keep both cores busy) runs beside the other binaries rather than
# after them: those spend much of their time waiting on servers, Slurm and
# sockets, so the suite takes about as long as the discrepancy binary
# alone. cargo builds everything first; the binaries are then run here, each
# from its package's directory as `cargo test` runs them (one cargo cannot
# run two binaries at once, and a second would wait for the first's lock).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace --all-targets --no-run --message-format=json-render-diagnostics "$@" |
  python3 scripts/run_test_binaries.py discrepancy
