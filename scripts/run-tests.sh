#!/usr/bin/env bash
# The whole test suite: set-up, formatting, lints, then every test of the workspace, the
# crate built and tested alone (without ViSP), the documentation, both ways, without a warning,
# and the Python package (scripts/python-tests.sh: its build, pytest suite and examples).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo fmt --all -- --check
cargo clippy --workspace --all-targets -- -D warnings
cargo test --workspace
# On nalgebra alone: the law, the robots, the servo loop and the campaign with ideal perception.
cargo clippy --no-default-features --lib --examples --test loop_without_visp --test panda_case3 -- -D warnings
cargo test --no-default-features --lib --examples --test loop_without_visp --test panda_case3
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --no-default-features
scripts/python-tests.sh
