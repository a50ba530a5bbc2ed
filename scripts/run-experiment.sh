#!/usr/bin/env bash
# The main job: set-up, then the paper's experiment (§V, cases 0–3 on rendered images) with its
# figures, table, annotated frames and videos, written under out/experiment; the same under the
# rough calibration with noise; Fig. 7; the campaign of §V-F with every law; and the 2D robot's
# figures of §III–IV.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --bin cservo
cservo=target/release/cservo
"$cservo" experiment --case all --out out/experiment --force
# §V's rough calibration (1 cm and 2° on cMo2 and fMc2) with image noise σ = 2, case 3.
"$cservo" experiment --case 3 --calibration-error 10,2 --noise 2 --out out/experiment-rough --force
# §IV-A, Fig. 7: Algorithm 1 escaping a local minimum (IBVS with joint limits), and without it.
"$cservo" experiment --scenario data/scenarios/fig7_joint_limits.toml --case 3 --out out/fig7 --force
"$cservo" experiment --scenario data/scenarios/fig7_joint_limits_no_escape.toml --case 3 --out out/fig7_no_escape --force
# §V-F: 9900 servoings between 100 random poses, the paper's case 1 and every other law.
"$cservo" campaign --law all --out out/campaign --force
# §III-C and §IV: Figs 5, 6, 8 and 9 on the 2D robot.
for scenario in toy_fig5 toy_fig6_weights toy_fig8_local_minimum toy_fig9_corridor; do
    "$cservo" toy --scenario "data/scenarios/$scenario.toml" --out "out/$scenario" --force
done
