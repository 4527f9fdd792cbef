# The two entry points of README.md; both run scripts/setup.sh first.
.PHONY: run test check setup setup-python setup-browser lint lint-quick clippy bench

setup:
	@scripts/setup.sh

# The Python readers (VTK, PyVista, h5py) the API tests open result files with.
setup-python:
	@scripts/setup-python.sh

# Headless Chromium for the test of the web page.
setup-browser:
	@scripts/setup-browser.sh

# Main job on embedded defaults: the sweep service (./spp-data, 127.0.0.1:8080,
# 2 cores); see README.md for a curl walk-through. Stop it with ctrl-c.
run: setup
	cargo run --release -- serve

# The whole test suite (what CI runs through .ci/run): lint, build, every
# test binary; scripts/test.sh installs the Python packages and Chromium
# beside the lint and the build.
test: setup
	scripts/test.sh

# The quick loop while working (a few minutes warm): lint, every unit
# test, the API and the verification binaries; `make test` runs the rest
# (the SPP acceptance runs, the discrepancy workflow, the Slurm cluster).
check: setup setup-python setup-browser lint
	cargo test --workspace --lib --bins --test api --test verification

lint: lint-quick clippy

clippy:
	cargo clippy --workspace --all-targets -- -D warnings

lint-quick:
	cargo fmt --all -- --check
	scripts/check-solver-purity.sh
	scripts/check-import-cycles.py src/lib.rs src/main.rs
	scripts/check-function-length.py src/lib.rs src/main.rs solver/src/lib.rs

# Benchmarks of BENCHMARKS.md (release build, not part of the tests).
bench: setup
	bench/newton.sh
	bench/spp-run.sh
	bench/service.sh
