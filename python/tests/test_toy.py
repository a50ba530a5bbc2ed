"""The toy robot of §III-C4 and §IV (Figs 5, 6, 8, 9) from Python, against what the crate's toy
gives and what its tests (tests/control_toy.rs) assert."""

import runpy
from pathlib import Path

import numpy as np
import pytest

import constrained_servo as cs

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "python"


def closest(run: cs.ToyRun) -> float:
    return float(run.distances.min())


def test_fig5_first_iteration_has_the_papers_numbers(scenarios):
    s = cs.Scenario.read(scenarios / "toy_fig5.toml")
    to_x1 = s.run("minimal")
    np.testing.assert_array_equal(to_x1.distances[0], [2.0])
    (m,) = to_x1.minimal[0]
    assert m.c == pytest.approx(-2.0, abs=1e-12)
    assert m.a == pytest.approx(-2.0, abs=1e-12)
    assert m.h_min == pytest.approx(1.0, abs=1e-12)
    assert m.injection == pytest.approx(0.5, abs=1e-12)
    assert to_x1.wall_weights[0, 0] == pytest.approx(0.5, abs=1e-12)
    assert to_x1.h_min[0, 0] == m.h_min and to_x1.injection[0, 0] == m.injection

    to_x2 = s.run("minimal_to_x2")
    (m,) = to_x2.minimal[0]
    assert m.c == pytest.approx(2.0, abs=1e-12)
    assert m.h_min == 0.0
    assert to_x2.wall_weights[0, 0] == 0.0
    np.testing.assert_array_equal(s.goal_of("minimal_to_x2"), [2.0, 0.0])


def test_fig5_minimal_weight_stops_at_activation_generic_keeps_farther(scenarios):
    s = cs.Scenario.read(scenarios / "toy_fig5.toml")
    assert (s.activation, s.safe, s.desired) == (1.0, 3.0, 4.0)
    minimal = s.run("minimal")
    assert minimal.stop == "converged"
    assert closest(minimal) >= s.activation
    assert minimal.wall_weights[-1, 0] == 0.0  # self-avoidance once the wall's end is passed
    assert np.linalg.norm(minimal.final_position - s.goal) < s.tolerance
    generic = s.run("generic")
    assert generic.stop == "converged"
    assert closest(generic) > closest(minimal)
    assert minimal.position.shape == (minimal.iterations, 2)
    np.testing.assert_array_equal(minimal.position[0], s.start)


class Fig5Wall:
    """The wall x = −2, 2 ≤ y ≤ 8 of Fig. 5: unsigned distance to the segment and its gradient."""

    def __init__(self, start, end):
        self.a, self.ab = np.asarray(start, float), np.asarray(end, float) - np.asarray(start, float)

    def distance(self, p):
        t = np.clip((p - self.a) @ self.ab / (self.ab @ self.ab), 0.0, 1.0)
        away = p - (self.a + t * self.ab)
        d = np.linalg.norm(away)
        return d, away / d


@pytest.mark.parametrize("variant", ["minimal", "generic"])
def test_fig5_by_a_python_loop_is_the_crates_toy(scenarios, variant):
    """The loop written in Python over Controller.step, FeatureGroups rebuilt from numpy
    arrays at every iteration, follows the crate's toy loop to the last bit."""
    s = cs.Scenario.read(scenarios / "toy_fig5.toml")
    reference = s.run(variant)
    (wall,) = [Fig5Wall(*w) for w in s.walls]
    settings = {"gain": 1.0} if variant == "minimal" else {"gain": 1.0, "progress": (0.05, 0.5)}
    controller = cs.Controller(**settings)
    p, path, weights = s.start.copy(), [], []
    for _ in range(s.max_iterations):
        d, gradient = wall.distance(p)
        task = cs.FeatureGroup("position", p, s.goal, np.eye(2))
        walls = cs.FeatureGroup(
            "walls", [d], [s.desired], gradient[None, :], limits=s.limits, weighting=variant, progress=True
        )
        step = controller.step([task, walls])
        path.append(p.copy())
        weights.append(step.weights[1][0])
        if step.task_error_norm < s.tolerance:
            break
        p = p + step.q_dot * s.dt
    assert len(path) == reference.iterations
    np.testing.assert_array_equal(np.array(path), reference.position)
    np.testing.assert_array_equal(np.array(weights), reference.wall_weights[:, 0])


def test_fig8_plain_law_is_stuck_algorithm_1_escapes(scenarios):
    s = cs.Scenario.read(scenarios / "toy_fig8_local_minimum.toml")
    plain = s.run("plain")
    assert plain.stop == "local_minimum"
    assert plain.weighted_error_norm[-1] > 0.1
    escape = s.run("escape")
    assert escape.stop == "converged"
    assert np.linalg.norm(escape.final_position - s.goal) < 2 * s.tolerance
    assert escape.alpha.max() > 1.5
    assert closest(escape) > s.activation
    assert escape.final_position[1] < s.walls[0, 0, 1]  # round the floor's end, not through it


def lateral_sign_changes(run: cs.ToyRun) -> int:
    vy = run.velocity[:, 1]
    vy = vy[np.abs(vy) > 1e-3]
    return int(np.sum(vy[1:] * vy[:-1] < 0))


def test_fig9_constant_gain_oscillates_adaptive_gain_is_smooth(scenarios):
    s = cs.Scenario.read(scenarios / "toy_fig9_corridor.toml")
    constant, adaptive = s.run("constant_gain"), s.run("adaptive_gain")
    for run in (constant, adaptive):
        assert np.all(run.distances > 0.0) and np.all(np.abs(run.position[:, 1]) < 0.5)
    assert lateral_sign_changes(constant) >= 30
    assert np.abs(constant.position[20:30, 1]).max() > 0.2
    assert lateral_sign_changes(adaptive) == 0
    assert adaptive.stop == "converged"
    assert np.all(adaptive.lambda_ <= 1.0) and adaptive.lambda_.min() < 0.2
    assert np.abs(adaptive.position[20:30, 1]).max() < 0.01


def test_run_columns_are_ready_for_pandas(scenarios):
    run = cs.Scenario.read(scenarios / "toy_fig9_corridor.toml").run("adaptive_gain")
    columns = run.columns()
    assert {"iteration", "x", "y", "vx", "vy", "lambda", "alpha", "distance_0", "weight_1", "h_min_0"} <= set(columns)
    assert all(isinstance(v, np.ndarray) and v.shape == (run.iterations,) for v in columns.values())
    np.testing.assert_array_equal(columns["distance_1"], run.distances[:, 1])
    np.testing.assert_array_equal(columns["lambda"], run.lambda_)
    assert np.all(np.isnan(columns["h_min_0"]))  # generic weighting: no minimal weight computed


def test_fig6_weight_curve(scenarios):
    curve = cs.WeightCurve.read(scenarios / "toy_fig6_weights.toml")
    l = curve.limits
    assert (l.activation_lower, l.safe_lower, l.safe_upper, l.activation_upper) == (1.0, 3.0, 7.0, 9.0)
    assert curve.sample(8.0) == (pytest.approx(0.25, abs=1e-12), pytest.approx(0.5, abs=1e-12))
    assert curve.sample(9.0)[0] == pytest.approx(0.5, abs=1e-12)
    assert curve.sample(0.0)[0] == curve.max_weight
    points = curve.curve()
    assert np.all(np.diff(points["s"]) > 0)
    assert np.any((points["s"] > 9.0) & (points["s"] < 9.0 + 1e-6) & (points["weight"] > 1.99))
    same = cs.WeightCurve((0.0, 10.0), 0.3, 0.1, upper_h_min=0.5, lower_h_min=0.0)
    np.testing.assert_array_equal(same.curve()["weight"], points["weight"])


def test_scenario_errors_carry_the_crates_messages(scenarios, tmp_path):
    with pytest.raises(OSError, match=r"^cannot read scenario .*missing\.toml: "):
        cs.Scenario.read(tmp_path / "missing.toml")
    text = (scenarios / "toy_fig5.toml").read_text()
    with pytest.raises(ValueError, match=r"`constraint\.safe` = 0\.5: must exceed constraint\.activation"):
        cs.Scenario.parse(text.replace("safe = 3.0", "safe = 0.5", 1))
    with pytest.raises(ValueError, match=r"`start` = \[-2\.0, 4\.0\]: lies on walls\[0\]"):
        cs.Scenario.parse(text.replace("start = [0.0, 4.0]", "start = [-2.0, 4.0]", 1))
    with pytest.raises(ValueError, match=r"^no variant `fast` in the scenario \(variants: minimal, generic, minimal_to_x2\)$"):
        cs.Scenario.parse(text).run("fast")
    with pytest.raises(ValueError, match=r"`weight_curve\.rho` = 0\.7: must be in \[0, 0\.5\]"):
        cs.WeightCurve((0.0, 10.0), 0.7, 0.1, 0.5, 0.0)
    with pytest.raises(ValueError, match=r"a robot scenario, not a weight curve"):
        cs.WeightCurve.read(scenarios / "toy_fig5.toml")


def test_the_quickstart_example_prints_the_papers_numbers(capsys, monkeypatch):
    monkeypatch.chdir(EXAMPLES.parents[1])  # it reads data/ from the repository's root
    runpy.run_path(str(EXAMPLES / "quickstart.py"), run_name="__main__")
    first, second, third = capsys.readouterr().out.splitlines()
    assert first == "q_dot = [-1.2 -4. ], h = 0.5: c = -2, a = -2, h_min = 1, mu = 0.5"
    assert second.startswith("Fig. 5: converged after ")
    assert third == "campaign: 6 of 6 runs converged"
