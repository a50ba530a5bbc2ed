"""The weight functions of each equation (eq 12, 39, 42, 44, 49, 50, Algorithm 1, eq 17)."""

import numpy as np
import pytest

import constrained_servo as cs


def eq12(s, lo, ss_lo, ss_hi, hi):
    return np.where(s > ss_hi, (s - ss_hi) / (hi - s), np.where(s < ss_lo, (ss_lo - s) / (s - lo), 0.0))


def test_generic_weight_eq12_null_when_safe_saturated_at_the_bounds():
    limits = cs.Limits.from_ratios(-1.0, 1.0, 0.25, 0.1)
    assert (limits.safe_lower, limits.safe_upper) == (-0.5, 0.5)
    assert (limits.activation_lower, limits.activation_upper) == pytest.approx((-0.8, 0.8))
    assert cs.generic_weight(0.0, limits) == 0.0
    assert cs.generic_weight(0.6, limits) == pytest.approx(0.25, abs=1e-12)
    assert cs.generic_weight(-0.9, limits) == pytest.approx(4.0, abs=1e-12)
    assert cs.generic_weight(1.0, limits) == 1e4
    assert cs.generic_weight(3.0, limits, max_weight=50.0) == 50.0
    s = np.linspace(-0.99, 0.99, 199)
    h = cs.generic_weight(s, limits)
    assert isinstance(h, np.ndarray) and h.shape == s.shape
    np.testing.assert_allclose(h, eq12(s, -1.0, -0.5, 0.5, 1.0), rtol=1e-12, atol=1e-15)
    # Any array-like, any shape.
    assert cs.generic_weight([[0.6, -0.9]], limits).shape == (1, 2)


def test_injection_eq44_section_III_C4():
    # §III-C4: dᵃ = 1, dˢ = 3, d = 2 gives μ = 0.5.
    limits = cs.Limits.lower_only(0.0, 1.0, 3.0)
    for band in ("normalised", "literal"):
        assert cs.injection(2.0, limits, band) == pytest.approx(0.5, abs=1e-15)
        assert cs.injection(3.0, limits, band) == 0.0
        assert cs.injection(1.0, limits, band) == 1.0
    d = np.linspace(1.01, 2.99, 50)
    # The band is 2 wide, where both readings agree with the formula of eq 44.
    # Lower band: x = dˢ − d, w = dˢ − dᵃ, μ = ½(1 + tanh(1/(w − x) − 1/x)).
    formula = 0.5 * (1.0 + np.tanh(1.0 / (d - 1.0) - 1.0 / (3.0 - d)))
    np.testing.assert_allclose(cs.injection(d, limits), formula, atol=1e-12)
    np.testing.assert_allclose(cs.injection(d, limits, "literal"), formula, atol=1e-12)
    assert np.all(np.diff(cs.injection(d, limits)) <= 0)
    assert np.all(np.diff(cs.injection(np.linspace(1.3, 2.7, 20), limits)) < 0)


def test_band_sigmoid_literal_is_a_step_on_centimetres_normalised_is_not():
    w = 0.03
    assert cs.band_sigmoid(0.25 * w, w, "literal") < 1e-100
    quarter = cs.band_sigmoid(0.25 * w, w)
    assert 0.01 < quarter < 0.2
    assert cs.band_sigmoid(0.25 * 30.0, 30.0) == pytest.approx(quarter, abs=1e-12)
    assert cs.band_sigmoid(1.0, 2.0, "literal") == 0.5


def test_constraint_weight_fig6_minimal_inside_activation_generic_outside():
    limits = cs.Limits.from_ratios(0.0, 10.0, 0.3, 0.1)  # safe [3, 7], activation [1, 9]
    h = lambda s, h_min: cs.constraint_weight(s, limits, "minimal", h_min=h_min)  # noqa: E731
    assert h(8.0, 0.5) == pytest.approx(0.25, abs=1e-12)  # μ(8) h^min = ½ · 0.5
    assert h(9.0, 0.5) == pytest.approx(0.5, abs=1e-12)  # μ = 1 at s^a⁺
    assert h(9.0 + 1e-9, 0.5) == pytest.approx(2.0, abs=1e-6)  # eq 12 beyond s^a⁺
    assert h(9.5, 0.5) == pytest.approx(5.0, abs=1e-12)
    assert h(2.0, 0.0) == 0.0  # C2: h^min = 0
    assert h(8.0, None) == 0.0
    assert cs.constraint_weight(8.0, limits, "generic") == pytest.approx(1 / 2, abs=1e-12)
    s = np.linspace(0.5, 9.5, 10)
    np.testing.assert_array_equal(cs.constraint_weight(s, limits, "generic"), cs.generic_weight(s, limits))


# §III-C4: the robot at x0 = (0, 4) goes to x1 = (−2, 0); the wall x = −2 is at d = 2, d* = 4,
# J_d = [1 0]. Rows: x, y (the task, h = 1) and d (the constraint).
J = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
E_TO_X1 = np.array([0.0 - -2.0, 4.0 - 0.0, 2.0 - 4.0])
E_TO_X2 = np.array([0.0 - 2.0, 4.0 - 0.0, 2.0 - 4.0])


@pytest.mark.parametrize("h_d", [0.0, 0.5, 3.0])
def test_minimal_weight_eq39_eq42_section_III_C4(h_d):
    # c = −2, a = −2, h^min = 1 (A does not depend on h_d, §III-C2).
    c, a, h_min = cs.minimal_weight_at(J, [1.0, 1.0, h_d], E_TO_X1, 2)
    assert c == pytest.approx(-2.0, abs=1e-12)
    assert a == pytest.approx(-2.0, abs=1e-12)
    assert h_min == pytest.approx(1.0, abs=1e-12)
    # Towards x2 = (2, 0) the task drives the robot away: c = 2, C2, h^min = 0.
    c, a, h_min = cs.minimal_weight_at(J, [1.0, 1.0, h_d], E_TO_X2, 2)
    assert c == pytest.approx(2.0, abs=1e-12) and h_min == 0.0
    assert cs.minimal_weight(-2.0, -2.0) == 1.0
    assert cs.minimal_weight(2.0, -2.0) == 0.0
    assert cs.minimal_weight(8.0, 2.0) == 2.0


def test_minimal_coefficients_from_the_adjugate():
    h = np.array([1.0, 1.0, 0.5])
    normal = J.T @ np.diag(h**2) @ J
    adjugate = cs.adjugate_symmetric(normal)
    np.testing.assert_allclose(adjugate, np.linalg.det(normal) * np.linalg.inv(normal), atol=1e-12)
    others = J[:2].T @ (h[:2] ** 2 * E_TO_X1[:2])
    assert cs.minimal_coefficients(J[2], adjugate, others, E_TO_X1[2]) == pytest.approx(
        cs.minimal_weight_at(J, h, E_TO_X1, 2), abs=1e-12
    )
    # The injected weight of §III-C4: μ h^min = 0.5 · 1 = 0.5.
    mu = cs.injection(2.0, cs.Limits.lower_only(0.0, 1.0, 3.0))
    assert mu * cs.minimal_weight_at(J, h, E_TO_X1, 2)[2] == pytest.approx(0.5, abs=1e-12)


def test_adjugate_of_a_singular_matrix_is_its_cofactor_matrix():
    v = np.array([[1.0, 2.0, 0.5], [0.0, 1.0, 1.0]])
    m = v.T @ v  # 3 × 3, rank 2
    cofactors = np.array(
        [[(-1) ** (i + j) * np.linalg.det(np.delete(np.delete(m, i, 0), j, 1)) for j in range(3)] for i in range(3)]
    )
    np.testing.assert_allclose(cs.adjugate_symmetric(m), cofactors.T, atol=1e-9)


def test_progress_eq49_fades_between_e0_and_e1():
    for band in ("normalised", "literal"):
        assert cs.progress(0.05, 0.1, 0.5, band) == 0.0
        assert cs.progress(0.1, 0.1, 0.5, band) == 0.0
        assert cs.progress(0.6, 0.1, 0.5, band) == 1.0
        assert cs.progress(0.3, 0.1, 0.5, band) == pytest.approx(0.5, abs=1e-15)
    xi = cs.progress(np.linspace(0.11, 0.49, 20), 0.1, 0.5)
    assert np.all(np.diff(xi) > 0)


def test_adaptive_gain_eq50_the_papers_parameters():
    assert cs.adaptive_gain(0.0) == pytest.approx(1.0)
    assert cs.adaptive_gain(1e6) == pytest.approx(0.1)
    step = 1e-7
    assert (cs.adaptive_gain(step) - cs.adaptive_gain(0.0)) / step == pytest.approx(-0.5, rel=1e-5)
    x = np.array([0.0, 1.0, 5.0, 20.0])
    np.testing.assert_allclose(cs.adaptive_gain(x), 0.9 * np.exp(-0.5 * x / 0.9) + 0.1, rtol=1e-14)
    assert cs.adaptive_gain(2.0, at_zero=2.0, at_infinity=1.0, slope_at_zero=1.0) == pytest.approx(np.exp(-2) + 1)


def test_control_law_eq17_is_the_weighted_pseudo_inverse():
    rng = np.random.default_rng(7)
    jacobian = rng.normal(size=(8, 6))
    h = rng.uniform(0.0, 3.0, size=8)
    e = rng.normal(size=8)
    q_dot, rank = cs.control_law(jacobian, h, e, 0.7)
    assert rank is None
    np.testing.assert_allclose(q_dot, -0.7 * np.linalg.pinv(np.diag(h) @ jacobian) @ (h * e), atol=1e-12)
    # H Ĵ of rank 1 over 2 joints: the damped fallback, and its rank.
    q_dot, rank = cs.control_law([[1.0, 0.0], [2.0, 0.0]], [1.0, 1.0], [1.0, 1.0], 1.0)
    assert rank == 1 and q_dot[1] == 0.0
    assert q_dot[0] == pytest.approx(-3.0 / 5.0, rel=1e-5)


def test_escape_algorithm1():
    escape = cs.Escape()
    assert escape.update(0.0, 1.0)
    assert escape.alpha == pytest.approx(1.05, abs=1e-15)
    assert not escape.update(1.0, 1.0)
    assert escape.alpha == pytest.approx(1.0 + 0.99 * 0.05, abs=1e-15)
    off = cs.Escape(enabled=False)
    assert off.update(0.0, 1.0) and off.alpha == 1.0
    assert not cs.Escape().is_local_minimum(0.0, 0.05)
