"""The controller from Python in a few lines: §III-C4's first step, then the whole Fig. 5 run.

    python examples/python/quickstart.py
"""

from pathlib import Path

import numpy as np

import constrained_servo as cs

# §III-C4: the robot at (0, 4) goes to (−2, 0); the wall x = −2 is at d = 2 (J_d = [1 0]), d* = 4.
task = cs.FeatureGroup("position", [0.0, 4.0], [-2.0, 0.0], np.eye(2))
wall = cs.FeatureGroup("wall", [2.0], [4.0], [[1.0, 0.0]], limits=cs.Limits.lower_only(0.0, 1.0, 3.0), weighting="minimal")
step = cs.Controller(gain=1.0).step([task, wall])
m = step.groups[1].minimal[0]
print(f"q_dot = {step.q_dot}, h = {step.weights[1][0]:g}: c = {m.c:g}, a = {m.a:g}, h_min = {m.h_min:g}, mu = {m.injection:g}")

scenario = cs.Scenario.read(Path(__file__).resolve().parents[2] / "data" / "scenarios" / "toy_fig5.toml")
run = scenario.run("minimal")
print(f"Fig. 5: {run.stop} after {run.iterations} iterations, closest to the wall {run.distances.min():.3f}")
