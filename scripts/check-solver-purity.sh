#!/usr/bin/env bash
# The solver crate is pure computation: fail if any I/O, async, database or
# HTTP crate appears among its normal (non-dev) dependencies.
set -euo pipefail
forbidden='^(tokio|sqlx|hdf5|hdf5-metno|axum|hyper|reqwest|rusqlite|mio|async-std) '
deps=$(cargo tree -p spp-solver -e normal --prefix none --format '{p}' | sort -u)
if echo "$deps" | grep -E "$forbidden"; then
  echo "spp-solver depends on an I/O or async crate (above): keep I/O in the service crate" >&2
  exit 1
fi
echo "spp-solver dependencies are pure: $(echo "$deps" | wc -l) crates, none for I/O"
