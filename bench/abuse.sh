#!/usr/bin/env bash
# The abuse suite (bench/abuse.py) against a release build: malformed
# bodies, bad ids and headers, 200 concurrent submissions, 600 discrepancy
# posts, 300 idle sockets, slow clients, 40 concurrent s = 0.1 mm decks
# (peak RSS), SIGKILL mid-POST. Prints its table; exit status 1 on any
# 5xx, hang or failed check. About 3 minutes on 2 cores.
# Usage: bench/abuse.sh [--seed N]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
exec python3 bench/abuse.py ./target/release/spp "$@"
