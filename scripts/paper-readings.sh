#!/usr/bin/env bash
# Where the paper can be read two ways, runs the experiment (ideal perception, all cases) with
# this project's reading and with each other one, and prints the four cases side by side:
#   - the norm of eq 50: the largest constraint weight (ours), ‖H_c‖_F, or ‖H‖ with the task;
#   - the velocity of Algorithm 1's stall test (eq 46): ‖q̇‖ (ours) or ‖v_e‖ = ‖eJe q̇‖;
#   - beyond s^a with minimal weights: eq 12 (ours, a step at s^a) or never below h^min;
#   - the bands of eq 44 and eq 49: scaled to §III-C4's width (ours, Fig. 3's curve) or literal;
#   - the joint features' reference: the centre of their range (ours) or the joints at the goal.
# Usage: scripts/paper-readings.sh [EXPERIMENT.toml] (default: the default experiment).
set -euo pipefail
cd "$(dirname "$0")/.."
experiment=$(realpath "${1:-data/scenarios/experiment_default.toml}")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
world_dir=$(dirname "$experiment")
variant() { # name, then the lines to add under [controller], [controller.escape] and [tasks]
  local name=$1 controller=$2 escape=$3 tasks=${4:-}
  python3 - "$experiment" "$work/$name.toml" "$world_dir" "$controller" "$escape" "$tasks" <<'PY'
import re, sys
source, target, world_dir, controller, escape, tasks = sys.argv[1:]
text = open(source).read()
text = re.sub(r'^world = "([^"/][^"]*)"', lambda m: f'world = "{world_dir}/{m.group(1)}"', text, flags=re.M)
if controller:
    if re.search(r'^\[controller\]$', text, flags=re.M):
        text = re.sub(r'^\[controller\]$', '[controller]\n' + controller, text, count=1, flags=re.M)
    else:
        text += '\n[controller]\n' + controller + '\n'
if escape:
    if re.search(r'^\[controller\.escape\]$', text, flags=re.M):
        text = re.sub(r'^\[controller\.escape\]$', '[controller.escape]\n' + escape, text, count=1, flags=re.M)
    else:
        text += '\n[controller.escape]\n' + escape + '\n'
if tasks:
    if re.search(r'^\[tasks\]$', text, flags=re.M):
        text = re.sub(r'^\[tasks\]$', '[tasks]\n' + tasks, text, count=1, flags=re.M)
    else:
        text += '\n[tasks]\n' + tasks + '\n'
open(target, 'w').write(text)
PY
}
variant ours "" ""
variant gain_norm_frobenius 'gain_norm = "constraint_frobenius"' ""
variant gain_norm_whole_matrix 'gain_norm = "whole_matrix"' ""
variant stall_velocity_effector "" 'velocity = "effector"'
variant activation_step_at_least_minimal 'activation_step = "at_least_minimal"' ""
variant band_literal 'band = "literal"' ""
variant joint_reference_goal "" "" 'joint_reference = "goal"'
cargo build --release --quiet
for name in ours gain_norm_frobenius gain_norm_whole_matrix stall_velocity_effector activation_step_at_least_minimal \
  band_literal joint_reference_goal; do
  echo "## $name"
  target/release/cservo experiment --case all --perception ideal --scenario "$work/$name.toml" --out "$work/out-$name" 2>/dev/null
  echo
done
