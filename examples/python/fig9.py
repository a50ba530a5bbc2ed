"""Fig. 9 (§IV-C) from Python: in a corridor, the constant gain makes the robot bounce between
the walls; the adaptive gain (eq 50) gives a smooth path.

    python examples/python/fig9.py OUT_DIR [--scenario data/scenarios/toy_fig9_corridor.toml]

writes OUT_DIR/fig9.png.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import constrained_servo as cs  # noqa: E402

SCENARIO = Path(__file__).resolve().parents[2] / "data" / "scenarios" / "toy_fig9_corridor.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="folder for fig9.png (created if missing)")
    parser.add_argument("--scenario", type=Path, default=SCENARIO)
    args = parser.parse_args()

    scenario = cs.Scenario.read(args.scenario)
    runs = {name: scenario.run(name) for name in ("constant_gain", "adaptive_gain")}

    figure, (paths, gains) = plt.subplots(2, 1, figsize=(9, 6.5))
    for k, ((x0, y0), (x1, y1)) in enumerate(scenario.walls):
        paths.plot([x0, x1], [y0, y1], color="black", linewidth=3, label="walls" if k == 0 else None)
    styles = {"constant_gain": ("tab:red", "-"), "adaptive_gain": ("tab:blue", "-")}
    for name, run in runs.items():
        colour, line = styles[name]
        label = name.replace("_", " ")
        paths.plot(run.position[:, 0], run.position[:, 1], line, color=colour, linewidth=1, label=f"{label} ({run.stop})")
        gains.plot(run.lambda_, line, color=colour, label=label)
    paths.plot(*scenario.start, "ko")
    paths.plot(*scenario.goal, "k*", markersize=10)
    paths.set(xlabel="x", ylabel="y", title=scenario.trajectory_title or "Fig. 9")
    paths.legend(fontsize=8, loc="lower right")
    gains.set(xlabel="iteration", ylabel="λ", yscale="log", title="gain: constant λ = 1, or eq 50 on ‖H_c‖")
    gains.legend(fontsize=8)
    figure.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    figure.savefig(args.out / "fig9.png", dpi=100)
    for name, run in runs.items():
        print(f"fig9.png: {name}: {run.stop} after {run.iterations} iterations, closest to a wall {run.distances.min():.3f}")


if __name__ == "__main__":
    main()
