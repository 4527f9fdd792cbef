#!/usr/bin/env bash
# `make test`: the lints and the whole test suite. The Python packages and
# Chromium the tests need are installed in the background (downloads and
# unpacking, little CPU) while the lints and the build run, and waited for
# before the first test binary starts. Clippy and the build stay one after
# the other: side by side on 2 cores they took 10.4 min against 7.4.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p target
scripts/setup-python.sh > target/setup-python.log 2>&1 &
python=$!
scripts/setup-browser.sh > target/setup-browser.log 2>&1 &
browser=$!
make --no-print-directory lint
cargo test --workspace --all-targets --no-run
for job in "$python:target/setup-python.log" "$browser:target/setup-browser.log"; do
  log=${job#*:}
  wait "${job%%:*}" || { cat "$log" >&2; echo "test: $log failed" >&2; exit 1; }
done
scripts/run-tests.sh
