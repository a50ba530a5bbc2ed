#!/usr/bin/env bash
# The main job: set-up, then the paper's experiment (§V, cases 0–3 on rendered images) with its
# figures, table, annotated frames and videos, written under out/experiment.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo run --release -- experiment --case all --out out/experiment --force
# §V's rough calibration (1 cm and 2° on cMo2 and fMc2) with image noise σ = 2, case 3.
cargo run --release -- experiment --case 3 --calibration-error 10,2 --noise 2 --out out/experiment-rough --force
