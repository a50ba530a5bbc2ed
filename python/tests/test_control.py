"""Feature groups from numpy arrays and the controller step by step (eq 9, 17, 46, 49, 50)."""

import numpy as np
import pytest

import constrained_servo as cs


def fig5_groups(position=(0.0, 4.0), goal=(-2.0, 0.0), weighting="minimal"):
    """§III-C4's robot at `position`: the position task and the wall x = −2 (d = x + 2)."""
    task = cs.FeatureGroup("position", np.array(position), np.array(goal), np.eye(2))
    wall = cs.FeatureGroup(
        "walls",
        [position[0] + 2.0],
        [4.0],
        [[1.0, 0.0]],
        limits=cs.Limits.lower_only(0.0, 1.0, 3.0),
        weighting=weighting,
        progress=True,
    )
    return [task, wall]


def test_feature_groups_from_arrays():
    task, wall = fig5_groups()
    assert (task.name, task.rows, task.joints, task.task_weight, task.limits, task.weighting) == (
        "position",
        2,
        2,
        1.0,
        None,
        None,
    )
    np.testing.assert_array_equal(task.error, [2.0, 4.0])
    assert isinstance(task.jacobian, np.ndarray) and task.jacobian.shape == (2, 2)
    # A constraint: hᵗ = 0 (§II-B2), one Limits per row.
    assert (wall.task_weight, wall.weighting, wall.progress) == (0.0, "minimal", True)
    assert wall.limits == [cs.Limits.lower_only(0.0, 1.0, 3.0)]
    task.value = [1.0, 1.0]
    np.testing.assert_array_equal(task.error, [3.0, 1.0])
    joints = cs.FeatureGroup(
        "joints", np.zeros(3), np.ones(3), np.eye(3), limits=cs.limits_from_ratios([[-1, 1]] * 3, 0.1, 0.05)
    )
    assert joints.limits[0] == cs.Limits.from_ratios(-1.0, 1.0, 0.1, 0.05)
    assert cs.FeatureGroup("t", [0.0], [0.0], [[1.0]], limits=cs.Limits.lower_only(0, 1, 2), task_weight=1.0).task_weight == 1.0


def test_a_task_alone_is_the_pseudo_inverse_with_the_adaptive_gain_at_lambda0():
    rng = np.random.default_rng(3)
    jacobian = rng.normal(size=(6, 6))
    value, desired = rng.normal(size=6), rng.normal(size=6)
    step = cs.Controller().step([cs.FeatureGroup("pbvs", value, desired, jacobian)])
    assert step.lambda_ == 1.0 and step.alpha == 1.0 and step.progress == 1.0  # eq 50 at ‖H_c‖ = 0
    np.testing.assert_allclose(step.q_dot, -np.linalg.solve(jacobian, value - desired), atol=1e-10)
    assert step.rank == "full" and step.rank_deficient_at is None
    np.testing.assert_array_equal(step.weights[0], np.ones(6))
    assert step.task_error_norm == pytest.approx(np.linalg.norm(value - desired))


def test_the_first_step_of_section_III_C4():
    # c = −2, a = −2, h^min = 1, μ = 0.5: the wall weighs h = μ h^min = 0.5.
    controller = cs.Controller(gain=1.0)
    groups = fig5_groups()
    step = controller.step(groups)
    wall = step.groups[1]
    assert wall.name == "walls" and wall.weighting == ["minimal"]
    (m,) = wall.minimal
    assert m.row == 0
    assert m.c == pytest.approx(-2.0, abs=1e-12)
    assert m.a == pytest.approx(-2.0, abs=1e-12)
    assert m.h_min == pytest.approx(1.0, abs=1e-12)
    assert m.injection == pytest.approx(0.5, abs=1e-12)
    assert wall.weights[0] == pytest.approx(0.5, abs=1e-12)
    np.testing.assert_array_equal(wall.errors, [-2.0])
    # eq 17 with H = diag(1, 1, 0.5).
    jacobian = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    h, e = np.array([1.0, 1.0, 0.5]), np.array([2.0, 4.0, -2.0])
    np.testing.assert_allclose(step.q_dot, -np.linalg.pinv(np.diag(h) @ jacobian) @ (h * e), atol=1e-12)
    assert step.weighted_error_norm == pytest.approx(np.linalg.norm(h * e))
    # Towards x2 = (2, 0): C2, the wall is not weighted.
    step = cs.Controller(gain=1.0).step(fig5_groups(goal=(2.0, 0.0)))
    assert step.groups[1].minimal[0].c == pytest.approx(2.0, abs=1e-12)
    assert step.groups[1].weights[0] == 0.0


def test_generic_weight_and_adaptive_gain_in_a_step():
    step = cs.Controller().step(fig5_groups(weighting="generic"))
    # d = 2 below dˢ = 3: eq 12 gives (3 − 2)/(2 − 0) = 0.5, and λ = eq 50 at ‖H_c‖ = 0.5.
    assert step.groups[1].weights[0] == pytest.approx(0.5, abs=1e-15)
    assert step.groups[1].weighting == ["generic"]
    assert step.lambda_ == pytest.approx(cs.adaptive_gain(0.5), abs=1e-15)
    # ξ of eq 49 fades the wall near the goal.
    near = cs.Controller(progress=(0.05, 0.5)).step(fig5_groups(position=(-1.9, 0.2), weighting="generic"))
    assert near.progress == pytest.approx(cs.progress(np.hypot(0.1, 0.2), 0.05, 0.5), abs=1e-15)
    assert 0.0 < near.progress < 1.0


def test_from_toml_is_the_same_controller():
    toml = "[gain]\nadaptive = false\nconstant = 1.0\n[progress]\ne0 = 0.05\ne1 = 0.5\n"
    a = cs.Controller.from_toml(toml).step(fig5_groups(weighting="generic"))
    b = cs.Controller(gain=1.0, progress=(0.05, 0.5)).step(fig5_groups(weighting="generic"))
    np.testing.assert_array_equal(a.q_dot, b.q_dot)
    assert (a.lambda_, a.progress) == (b.lambda_, b.progress)


def test_escape_grows_alpha_in_a_local_minimum():
    # The wall y = 0 straight between the robot (0, d) and its goal (0, −2): with eq 12's
    # h = (3 − d)/d, v_y ∝ (d + 2) + h² (d − 4) vanishes at some d in (1, 2), a local minimum
    # (eq 46) that Algorithm 1 leaves by growing α (here the robot stays put: α alone moves).
    lo, hi = 1.0, 2.0
    for _ in range(60):
        d = 0.5 * (lo + hi)
        lo, hi = (d, hi) if (d + 2) + ((3 - d) / d) ** 2 * (d - 4) < 0 else (lo, d)
    task = cs.FeatureGroup("position", [0.0, d], [0.0, -2.0], np.eye(2))
    wall = cs.FeatureGroup("walls", [d], [4.0], [[0.0, 1.0]], limits=cs.Limits.lower_only(0.0, 1.0, 3.0))
    plain = cs.Controller(gain=1.0).step([task, wall])
    assert plain.local_minimum and np.linalg.norm(plain.q_dot) < 1e-9 and plain.alpha == 1.0
    controller = cs.Controller(escape=True, gain=1.0)
    alphas = [controller.step([task, wall]).alpha for _ in range(5)]
    assert controller.alpha == alphas[-1]
    # α⁺ = 1.05 once; then the scaled command moves (‖q̇‖ > v_ε) and α relaxes: α ← 1 + α⁻ (α − 1).
    np.testing.assert_allclose(alphas, 1.0 + 0.05 * 0.99 ** np.arange(5), rtol=1e-12)


def test_a_feature_beyond_its_bound_is_a_crossing():
    wall = cs.FeatureGroup("walls", [-0.1], [4.0], [[1.0, 0.0]], limits=cs.Limits.lower_only(0.0, 1.0, 3.0))
    task = cs.FeatureGroup("position", [0.0, 0.0], [1.0, 0.0], np.eye(2))
    step = cs.Controller().step([task, wall])
    assert step.crossings == [(1, 0, -0.1, pytest.approx(-0.1))]
    assert step.groups[1].weighting == ["capped"]


def test_errors_carry_the_crates_messages():
    with pytest.raises(ValueError, match=r"^no feature group given to the controller$"):
        cs.Controller().step([])
    task = cs.FeatureGroup("position", [0.0, 4.0], [-2.0, 0.0], np.eye(2))
    wide = cs.FeatureGroup("walls", [2.0], [4.0], [[1.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match=r"^group `walls`: jacobian has 3 columns, expected 2 \(joints of the first group\)$"):
        cs.Controller().step([task, wide])
    short = cs.FeatureGroup("walls", [2.0, 1.0], [4.0], [[1.0, 0.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match=r"^group `walls`: desired has 1 rows, expected 2$"):
        cs.Controller().step([task, short])
    nan = cs.FeatureGroup("position", [np.nan, 4.0], [-2.0, 0.0], np.eye(2))
    with pytest.raises(ValueError, match=r"^group `position`, row 0: value is not finite \(NaN\)$"):
        cs.Controller().step([nan])
    two_limits = cs.FeatureGroup("walls", [2.0], [4.0], [[1.0, 0.0]], limits=[cs.Limits.lower_only(0, 1, 3)] * 2)
    with pytest.raises(ValueError, match=r"^group `walls`: limits has 2 rows, expected 1$"):
        cs.Controller().step([task, two_limits])
    with pytest.raises(ValueError, match=r"^invalid limits: need 0 <= rho_a \(0.3\) <= rho \(0.2\) <= 0.5$"):
        cs.Limits.from_ratios(0.0, 1.0, 0.2, 0.3)
    with pytest.raises(ValueError, match=r"^invalid limits: thresholds not ordered"):
        cs.Limits(0.0, 2.0, 1.0, 3.0, 4.0, 5.0)
    with pytest.raises(ValueError, match=r"^`controller.gain.constant` = -2: must be positive and finite$"):
        cs.Controller(gain=-2.0)
    with pytest.raises(ValueError, match=r"^`controller.escape.increase` = 0.9: α⁺ must exceed 1$"):
        cs.Controller(escape_increase=0.9)
    with pytest.raises(ValueError, match=r"^`controller.progress.e1` = 0.1: must exceed progress.e0$"):
        cs.Controller(progress=(0.5, 0.1))
    with pytest.raises(ValueError, match=r"^weighting: unknown variant `optimal`, expected `generic` or `minimal`$"):
        cs.FeatureGroup("walls", [2.0], [4.0], [[1.0, 0.0]], weighting="optimal")
    with pytest.raises(ValueError, match=r"^interaction: unknown variant `both`"):
        cs.Controller(interaction="both")
    with pytest.raises(ValueError, match=r"unknown field `gian`"):
        cs.Controller.from_toml("gian = 1")
