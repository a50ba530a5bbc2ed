"""The package in a few lines (the README's example): §III-C4's first step, the Fig. 5 run and a
small campaign of §V-F with ideal perception. Run from the repository's root:

    .venv/bin/python examples/python/quickstart.py
"""

import numpy as np

import constrained_servo as cs

task = cs.FeatureGroup("position", [0.0, 4.0], [-2.0, 0.0], np.eye(2))  # s, s*, Ĵ
wall = cs.FeatureGroup("wall", [2.0], [4.0], [[1.0, 0.0]], limits=cs.Limits.lower_only(0.0, 1.0, 3.0), weighting="minimal")
step = cs.Controller(gain=1.0).step([task, wall])  # eq 17, the wall's minimal weight (eq 39–44)
m = step.groups[1].minimal[0]
print(f"q_dot = {step.q_dot}, h = {step.weights[1][0]:g}: c = {m.c:g}, a = {m.a:g}, h_min = {m.h_min:g}, mu = {m.injection:g}")
run = cs.Scenario.read("data/scenarios/toy_fig5.toml").run("minimal")  # Fig. 5
print(f"Fig. 5: {run.stop} after {run.iterations} iterations, closest to the wall {run.distances.min():.3f}")
rows = cs.campaign("data/scenarios/experiment_default.toml", laws="case1", poses=3)  # pandas.DataFrame(rows)
print(f"campaign: {rows['converged'].sum()} of {len(rows['law'])} runs converged")
