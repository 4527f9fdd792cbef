#!/usr/bin/env bash
# `make test`: the lints and the whole test suite, with the slow set-up
# beside the build: the Python packages and Chromium the tests need are
# installed in the background (downloads, little CPU), and clippy runs
# beside the test build in its own target directory (target/lint), filling
# the cores the build leaves idle while it links and compiles the last
# crates one at a time. All are waited for before the first test binary.
set -euo pipefail
cd "$(dirname "$0")/.."
mkdir -p target
scripts/setup-python.sh > target/setup-python.log 2>&1 &
python=$!
scripts/setup-browser.sh > target/setup-browser.log 2>&1 &
browser=$!
make --no-print-directory lint-quick
CARGO_TARGET_DIR=target/lint make --no-print-directory clippy > target/clippy.log 2>&1 &
clippy=$!
cargo test --workspace --all-targets --no-run
for job in "$clippy:target/clippy.log" "$python:target/setup-python.log" \
  "$browser:target/setup-browser.log"; do
  log=${job#*:}
  wait "${job%%:*}" || { cat "$log" >&2; echo "test: $log failed" >&2; exit 1; }
done
echo "lints passed; clippy log in target/clippy.log" >&2
scripts/run-tests.sh
