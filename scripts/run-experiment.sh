#!/usr/bin/env bash
# The main job: set-up, then the paper's experiment (§V, cases 0–3 on rendered images) with its
# figures, table, annotated frames and videos, written under out/experiment.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo run --release -- experiment --case all --out out/experiment
