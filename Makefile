# The two entry points of README.md; both run scripts/setup.sh first.
.PHONY: run test setup lint bench

setup:
	@scripts/setup.sh

# Main job on embedded defaults.
run: setup
	cargo run --release -- mesh --lx 1 --hc 2.8 --mesh-size 0.3 --out mesh.vtu

# The whole test suite (what CI runs through .ci/run).
test: setup lint
	cargo test --workspace

lint:
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets -- -D warnings
	scripts/check-solver-purity.sh

# Benchmarks of BENCHMARKS.md (release build, not part of the tests).
bench: setup
	bench/newton.sh
