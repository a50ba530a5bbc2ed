#!/usr/bin/env bash
# The whole test suite: set-up, formatting, lints, then every test of the workspace, the
# controller built alone (without ViSP), the documentation without a warning, and the Python
# package (scripts/python-tests.sh: its build, pytest suite and examples).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo fmt --all -- --check
cargo clippy --workspace --all-targets -- -D warnings
cargo test --workspace
cargo build --no-default-features --lib --examples
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps
scripts/python-tests.sh
