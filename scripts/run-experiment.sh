#!/usr/bin/env bash
# The main job: set-up, then the paper's experiment (§V, cases 0–3 on rendered images) with its
# figures, table, annotated frames and videos, written under out/experiment; the same under the
# rough calibration with noise; Fig. 7; the campaign of §V-F with every law; and the 2D robot's
# figures of §III–IV. The figures the README and docs/ show are copied into docs/results/.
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
# A §V world built from the paper's description (docs/experiment.md): the four cases on images,
# then the share of 50 nudged worlds in which each of §V's events holds (ideal perception).
square=data/scenarios/square/experiment_square.toml
"$cservo" experiment --scenario "$square" --case all --out out/square --force
"$cservo" experiment --scenario "$square" --perturb 50 --seed 1 --out out/square-perturb --force
# §V-F: 9900 servoings between 100 random poses, the paper's case 1 and every other law.
"$cservo" campaign --law all --out out/campaign --force
# §III-C and §IV: Figs 5, 6, 8 and 9 on the 2D robot.
for scenario in toy_fig5 toy_fig6_weights toy_fig8_local_minimum toy_fig9_corridor; do
    "$cservo" toy --scenario "data/scenarios/$scenario.toml" --out "out/$scenario" --force
done
# The figures README.md and docs/ show, copied from this run into docs/results/ under stable
# names (tests/docs_commands.rs checks that every image they show from docs/results/ is one of
# these `figure` lines). Case 0's frame is its last one: where the object is lost.
figure() { cp "out/$1" "docs/results/$2"; }
mkdir -p docs/results
case0_last=$(cd out && ls experiment/case0/frames/iter_*.png | tail -n 1)
figure experiment/fig3_injection.png fig3_injection.png
figure experiment/case3/frames/iter_0000.png initial_views_images.png
figure "$case0_last" case0_views_images.png
figure experiment/case1/frames/iter_0040.png case1_views_images.png
figure experiment/case2/frames/iter_0060.png case2_views_images.png
figure experiment/case3/frames/iter_0060.png case3_views_images.png
figure experiment/case1/weights_eye_in_hand.png case1_weights_eye_in_hand.png
figure experiment/case1/joints.png case1_joints.png
figure experiment/case2/weights_eye_in_hand.png case2_weights_eye_in_hand.png
figure experiment/case2/weights_eye_to_hand.png case2_weights_eye_to_hand.png
figure experiment/case2/joints.png case2_joints.png
figure experiment/case3/weights_eye_in_hand.png case3_weights_eye_in_hand.png
figure experiment/case3/weights_eye_to_hand.png case3_weights_eye_to_hand.png
figure experiment/case3/weights_joints.png case3_weights_joints.png
figure experiment/case3/camera_velocity.png case3_camera_velocity.png
figure experiment/case3/pbvs_error.png case3_pbvs_error.png
figure experiment/case3/joints.png case3_joints.png
figure experiment/trajectories.png trajectories.png
figure square/case2/joints.png square_case2_joints.png
figure square/case3/weights_eye_in_hand.png square_case3_weights_eye_in_hand.png
figure fig7/case3/joints.png fig7_joints.png
figure fig7/case3/weights_joints.png fig7_weights_joints.png
figure toy_fig5/trajectory.png toy_fig5.png
figure toy_fig6_weights/weights.png toy_fig6.png
figure toy_fig8_local_minimum/trajectory.png toy_fig8.png
figure toy_fig9_corridor/trajectory.png toy_fig9.png
