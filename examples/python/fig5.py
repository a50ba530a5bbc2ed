"""Fig. 5 (§III-C4) from Python: the robot's paths to x1 with the minimal weight and with the
generic weight (eq 12), and the weight of the wall along each path.

    python examples/python/fig5.py OUT_DIR [--scenario data/scenarios/toy_fig5.toml]

writes OUT_DIR/fig5.png.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import constrained_servo as cs  # noqa: E402

SCENARIO = Path(__file__).resolve().parents[2] / "data" / "scenarios" / "toy_fig5.toml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="folder for fig5.png (created if missing)")
    parser.add_argument("--scenario", type=Path, default=SCENARIO)
    args = parser.parse_args()

    scenario = cs.Scenario.read(args.scenario)
    runs = {name: scenario.run(name) for name in ("minimal", "generic")}

    figure, (paths, weights) = plt.subplots(1, 2, figsize=(11, 4.5))
    for (x0, y0), (x1, y1) in scenario.walls:
        paths.plot([x0, x1], [y0, y1], color="black", linewidth=3, label="wall")
        # dᵃ from the wall: where the minimal weight stops the approach.
        paths.plot([x0 + scenario.activation, x1 + scenario.activation], [y0, y1], "k:", linewidth=1, label="$d^a$")
    styles = {"minimal": ("tab:blue", "-"), "generic": ("tab:red", "--")}
    for name, run in runs.items():
        colour, line = styles[name]
        paths.plot(run.position[:, 0], run.position[:, 1], line, color=colour, label=f"{name} weight ({run.stop})")
        weights.plot(run.wall_weights[:, 0], line, color=colour, label=f"{name} weight")
    paths.plot(*scenario.start, "ko")
    paths.annotate("$x_0$", scenario.start, textcoords="offset points", xytext=(6, 4))
    paths.plot(*scenario.goal, "k*", markersize=10)
    paths.annotate("$x_1$", scenario.goal, textcoords="offset points", xytext=(6, 4))
    paths.set(xlabel="x", ylabel="y", aspect="equal", xlim=(-4.0, 3.0))
    paths.set_title(scenario.trajectory_title or "Fig. 5a", fontsize=9)
    paths.legend(fontsize=8, loc="lower right")
    weights.set(xlabel="iteration", ylabel="h of the wall")
    weights.set_title(scenario.weights_title or "Fig. 5b", fontsize=9)
    weights.legend(fontsize=8)
    figure.tight_layout()
    args.out.mkdir(parents=True, exist_ok=True)
    figure.savefig(args.out / "fig5.png", dpi=100)
    first = runs["minimal"].minimal[0][0]
    print(
        f"fig5.png: first iteration c = {first.c:g}, a = {first.a:g}, h^min = {first.h_min:g}, "
        f"mu = {first.injection:g}, h = {runs['minimal'].wall_weights[0, 0]:g}"
    )


if __name__ == "__main__":
    main()
