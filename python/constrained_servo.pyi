"""The weighted control law under constraints of Kermorgant & Chaumette, "Dealing with
constraints in sensor-based robot control" (IEEE T-RO 2014), from the Rust crate
constrained-servo without ViSP: limits (eq 11, 41), feature groups from numpy arrays, the
controller step by step (eq 9-12, 17, 39-44, 46, 49, 50), the weight functions of each equation,
and the 2D toy robot of §III-C4 and §IV (Figs 5, 6, 8, 9).

Errors are Python exceptions carrying the crate's messages unchanged: ValueError for an input
the crate refuses, OSError for a file it cannot read.
"""

from collections.abc import Sequence
from os import PathLike
from typing import Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__version__: str

Array = NDArray[np.float64]
Weighting = Literal["generic", "minimal"]
Band = Literal["normalised", "literal"]

class Limits:
    """Thresholds of one constrained feature: physical bounds [s⁻, s⁺], activation interval
    [s^a⁻, s^a⁺] (eq 41) and safe interval [s^s⁻, s^s⁺] (eq 11), ordered
    lower ≤ activation_lower ≤ safe_lower ≤ safe_upper ≤ activation_upper ≤ upper, lower < upper.
    A one-sided constraint has its three upper thresholds at +inf. Raises ValueError otherwise."""

    def __init__(
        self,
        lower: float,
        activation_lower: float,
        safe_lower: float,
        safe_upper: float,
        activation_upper: float,
        upper: float,
    ) -> None: ...
    @staticmethod
    def from_ratios(lower: float, upper: float, rho: float, rho_a: float = 0.0) -> Limits:
        """eq 11 and eq 41: the safe and activation intervals from the ratios 0 ≤ ρᵃ ≤ ρ ≤ 0.5."""
    @staticmethod
    def lower_only(lower: float, activation: float, safe: float) -> Limits:
        """A lower bound only (s ≥ s⁻): §III-C4's d⁻ = 0, dᵃ, dˢ."""
    @property
    def lower(self) -> float: ...
    @property
    def activation_lower(self) -> float: ...
    @property
    def safe_lower(self) -> float: ...
    @property
    def safe_upper(self) -> float: ...
    @property
    def activation_upper(self) -> float: ...
    @property
    def upper(self) -> float: ...
    def margin(self, s: float) -> float:
        """Distance to the nearest physical bound, negative beyond it."""
    def violated(self, s: float) -> bool:
        """At or beyond a physical bound."""
    def in_activation(self, s: float) -> bool:
        """Inside [s^a⁻, s^a⁺], where the minimal weight applies (§III-C5)."""
    def __eq__(self, other: object) -> bool: ...

def limits_from_ratios(bounds: ArrayLike, rho: float, rho_a: float = 0.0) -> list[Limits]:
    """eq 11 and eq 41 for every (s⁻, s⁺) row of `bounds` (m × 2)."""

class FeatureGroup:
    """One sensor's features, or the joints: m rows over n joint columns.

    `value` s and `desired` s* (m), `jacobian` Ĵ = L ⁱW_e ᵉJ_q (m × n, eq 6). Without `limits`
    a task group (hᵗ = 1); with `limits` (one per row, or one for every row) a constraint
    (hᵗ = 0, §II-B2) weighted by `weighting`: "generic" (eq 12) or "minimal" (§III-C5,
    eq 39-44). `task_weight` overrides hᵗ (eq 9); `progress` lets ξ (eq 49) fade the
    constraint weights; `desired_jacobian` is Ĵ at s* (§III-A a). Controller.step checks sizes."""

    value: Array
    desired: Array
    jacobian: Array
    def __init__(
        self,
        name: str,
        value: ArrayLike,
        desired: ArrayLike,
        jacobian: ArrayLike,
        limits: Limits | Sequence[Limits] | None = None,
        weighting: Weighting = "generic",
        task_weight: float | None = None,
        progress: bool = False,
        desired_jacobian: ArrayLike | None = None,
    ) -> None: ...
    @property
    def name(self) -> str: ...
    @property
    def error(self) -> Array:
        """e = s − s*"""
    @property
    def task_weight(self) -> float:
        """hᵗ (eq 9)"""
    @property
    def progress(self) -> bool: ...
    @property
    def limits(self) -> list[Limits] | None: ...
    @property
    def weighting(self) -> Weighting | None: ...
    @property
    def rows(self) -> int: ...
    @property
    def joints(self) -> int: ...

class MinimalRow:
    """A minimal weight computed at a step: μ(s) (eq 44), c, a (eq 39), h^min (eq 42)."""

    @property
    def row(self) -> int: ...
    @property
    def injection(self) -> float: ...
    @property
    def c(self) -> float: ...
    @property
    def a(self) -> float: ...
    @property
    def h_min(self) -> float: ...

class GroupOutput:
    """One group's part of a step."""

    @property
    def name(self) -> str: ...
    @property
    def weights(self) -> Array:
        """h = hᵗ + α ξ hᶜ as applied (eq 9)."""
    @property
    def errors(self) -> Array:
        """e = s − s*"""
    @property
    def weighting(self) -> list[Literal["safe", "minimal", "generic", "capped"]]:
        """The weighting of each row of a constraint group (empty for a task)."""
    @property
    def minimal(self) -> list[MinimalRow]:
        """The rows where the injected minimal weight was computed."""

class StepOutput:
    """The result of Controller.step."""

    @property
    def q_dot(self) -> Array:
        """q̇ (n), eq 17."""
    @property
    def lambda_(self) -> float:
        """λ (eq 50, or the constant gain)."""
    @property
    def alpha(self) -> float:
        """α of Algorithm 1."""
    @property
    def progress(self) -> float:
        """ξ (eq 49), 1 without progress settings."""
    @property
    def groups(self) -> list[GroupOutput]: ...
    @property
    def weights(self) -> list[Array]:
        """The applied weights of each group, in the order given to step."""
    @property
    def rank(self) -> Literal["full", "deficient"]: ...
    @property
    def rank_deficient_at(self) -> int | None: ...
    @property
    def condition(self) -> float: ...
    @property
    def crossings(self) -> list[tuple[int, int, float, float]]:
        """(group index, row, value, margin) of each feature at or beyond its bound."""
    @property
    def weighted_error_norm(self) -> float:
        """‖H e‖"""
    @property
    def task_error_norm(self) -> float:
        """‖e_t‖ over the groups with hᵗ > 0."""
    @property
    def local_minimum(self) -> bool:
        """eq 46 held."""

class Controller:
    """The weighted multi-sensor controller: weights (eq 9-12, 39-44, 49), Algorithm 1
    (eq 46), the gain (eq 50) and the law q̇ = −λ (H Ĵ)⁺ H e (eq 17). Every setting left out is
    the paper's; `gain` is a constant λ (default: eq 50 with `adaptive_gain` = (λ0, λ∞, λ'0) =
    (1, 0.1, 0.5)); `progress` = (e0, e1) of eq 49. Invalid values raise ValueError naming the
    field."""

    def __init__(
        self,
        *,
        gain: float | None = None,
        adaptive_gain: tuple[float, float, float] | None = None,
        interaction: Literal["current", "desired", "mean"] | None = None,
        escape: bool | None = None,
        escape_increase: float | None = None,
        escape_decrease: float | None = None,
        velocity_threshold: float | None = None,
        error_threshold: float | None = None,
        stall_velocity: Literal["command", "effector"] | None = None,
        progress: tuple[float, float] | None = None,
        max_weight: float | None = None,
        rank_tolerance: float | None = None,
        damping: float | None = None,
        gain_norm: Literal["largest_constraint_weight", "constraint_frobenius", "whole_matrix"] | None = None,
        activation_step: Literal["generic", "at_least_minimal"] | None = None,
        band: Band | None = None,
    ) -> None: ...
    @staticmethod
    def from_toml(text: str) -> Controller:
        """A controller from a `[controller]` table's TOML text."""
    def step(self, groups: Sequence[FeatureGroup]) -> StepOutput:
        """One control step over `groups` (same n joint columns): weights, Algorithm 1, λ, q̇."""
    @property
    def alpha(self) -> float:
        """The current escape factor α (Algorithm 1)."""
    def set_effector_jacobian(self, e_j_e: ArrayLike) -> None:
        """ᵉJ_e (6 × n) for eq 46's ‖v_e‖ with stall_velocity="effector"."""

@overload
def generic_weight(s: float, limits: Limits, max_weight: float | None = None) -> float: ...
@overload
def generic_weight(s: ArrayLike, limits: Limits, max_weight: float | None = None) -> Array: ...
def generic_weight(s: float | ArrayLike, limits: Limits, max_weight: float | None = None) -> float | Array:
    """eq 12, saturated at `max_weight` (the controller's 1e4 by default)."""

@overload
def injection(s: float, limits: Limits, band: Band = "normalised") -> float: ...
@overload
def injection(s: ArrayLike, limits: Limits, band: Band = "normalised") -> Array: ...
def injection(s: float | ArrayLike, limits: Limits, band: Band = "normalised") -> float | Array:
    """eq 44: μ(s), 0 at s^s, 1 at s^a, C^∞ between."""

@overload
def band_sigmoid(x: float, w: float, band: Band = "normalised") -> float: ...
@overload
def band_sigmoid(x: ArrayLike, w: float, band: Band = "normalised") -> Array: ...
def band_sigmoid(x: float | ArrayLike, w: float, band: Band = "normalised") -> float | Array:
    """The sigmoid of eq 44 and eq 49, ½(1 + tanh(1/(w − x) − 1/x))."""

@overload
def constraint_weight(
    s: float,
    limits: Limits,
    weighting: Weighting,
    h_min: float | None = None,
    max_weight: float | None = None,
    band: Band = "normalised",
) -> float: ...
@overload
def constraint_weight(
    s: ArrayLike,
    limits: Limits,
    weighting: Weighting,
    h_min: float | None = None,
    max_weight: float | None = None,
    band: Band = "normalised",
) -> Array: ...
def constraint_weight(
    s: float | ArrayLike,
    limits: Limits,
    weighting: Weighting,
    h_min: float | None = None,
    max_weight: float | None = None,
    band: Band = "normalised",
) -> float | Array:
    """§III-C5: μ(s) h^min inside [s^a⁻, s^a⁺] (eq 43, 44) and eq 12 outside with "minimal";
    eq 12 with "generic"."""

def minimal_weight(c: float, a: float) -> float:
    """eq 42: sqrt(c / a) when c and a share their sign (C1), else 0 (C2)."""

def minimal_coefficients(row: ArrayLike, adjugate: ArrayLike, others: ArrayLike, error: float) -> tuple[float, float, float]:
    """eq 39 and eq 42: (c_i, a_i, h_i^min) from A = adj(Ĵᵀ H² Ĵ), J_i, Σ_{j≠i} h_j² J_jᵀ e_j, e_i."""

def minimal_weight_at(jacobian: ArrayLike, weights: ArrayLike, error: ArrayLike, i: int) -> tuple[float, float, float]:
    """eq 39 and eq 42 for row i of (Ĵ, h, e): (c_i, a_i, h_i^min)."""

def adjugate_symmetric(m: ArrayLike) -> Array:
    """adj(M) of a symmetric matrix, singular or not: the A of eq 39."""

@overload
def progress(task_error_norm: float, e0: float, e1: float, band: Band = "normalised") -> float: ...
@overload
def progress(task_error_norm: ArrayLike, e0: float, e1: float, band: Band = "normalised") -> Array: ...
def progress(task_error_norm: float | ArrayLike, e0: float, e1: float, band: Band = "normalised") -> float | Array:
    """eq 49: ξ, 0 below e0, 1 above e1, smooth between."""

@overload
def adaptive_gain(
    norm: float, at_zero: float | None = None, at_infinity: float | None = None, slope_at_zero: float | None = None
) -> float: ...
@overload
def adaptive_gain(
    norm: ArrayLike, at_zero: float | None = None, at_infinity: float | None = None, slope_at_zero: float | None = None
) -> Array: ...
def adaptive_gain(
    norm: float | ArrayLike,
    at_zero: float | None = None,
    at_infinity: float | None = None,
    slope_at_zero: float | None = None,
) -> float | Array:
    """eq 50: λ(x) = (λ0 − λ∞) exp(−λ'0 x / (λ0 − λ∞)) + λ∞, the paper's (1, 0.1, 0.5) by default."""

def control_law(
    jacobian: ArrayLike,
    weights: ArrayLike,
    error: ArrayLike,
    gain: float,
    rank_tolerance: float | None = None,
    damping: float | None = None,
) -> tuple[Array, int | None]:
    """eq 17: (q̇ = −λ (H Ĵ)⁺ H e, the rank of H Ĵ when deficient else None)."""

class Escape:
    """Algorithm 1: the escape factor α, with α⁺, α⁻ and eq 46's thresholds v_ε, e_ε."""

    def __init__(
        self,
        *,
        enabled: bool = True,
        increase: float | None = None,
        decrease: float | None = None,
        velocity_threshold: float | None = None,
        error_threshold: float | None = None,
    ) -> None: ...
    @property
    def alpha(self) -> float: ...
    def is_local_minimum(self, velocity_norm: float, weighted_error_norm: float) -> bool:
        """eq 46: ‖v‖ < v_ε with ‖H e‖ > e_ε."""
    def update(self, velocity_norm: float, weighted_error_norm: float) -> bool:
        """One pass of Algorithm 1; returns whether a local minimum was detected."""

class Scenario:
    """A toy scenario (data/scenarios/toy_*.toml): the 2D point robot of §III-C4 and §IV among
    walls, each a distance constraint d ≥ 0 with dᵃ, dˢ, d*."""

    @staticmethod
    def read(path: str | PathLike[str]) -> Scenario: ...
    @staticmethod
    def parse(text: str) -> Scenario: ...
    @property
    def start(self) -> Array: ...
    @property
    def goal(self) -> Array: ...
    @property
    def dt(self) -> float: ...
    @property
    def max_iterations(self) -> int: ...
    @property
    def tolerance(self) -> float: ...
    @property
    def limits(self) -> Limits: ...
    @property
    def activation(self) -> float: ...
    @property
    def safe(self) -> float: ...
    @property
    def desired(self) -> float: ...
    @property
    def walls(self) -> Array:
        """k × 2 × 2: walls[k] = [[x_from, y_from], [x_to, y_to]]."""
    @property
    def variants(self) -> list[str]: ...
    @property
    def trajectory_title(self) -> str | None: ...
    @property
    def weights_title(self) -> str | None: ...
    def goal_of(self, variant: str) -> Array: ...
    def weighting_of(self, variant: str) -> Weighting: ...
    def run(self, variant: str) -> ToyRun:
        """Runs `variant` to its end, every iteration kept (eq 17 with its weighting)."""

class ToyRun:
    """One toy run: arrays over the n iterations, per wall (n × k)."""

    @property
    def variant(self) -> str: ...
    @property
    def stop(self) -> Literal["converged", "local_minimum", "max_iterations"]: ...
    @property
    def iterations(self) -> int: ...
    @property
    def final_position(self) -> Array: ...
    @property
    def position(self) -> Array: ...
    @property
    def velocity(self) -> Array: ...
    @property
    def distances(self) -> Array:
        """Signed distance to each wall, negative beyond it (n × k)."""
    @property
    def wall_weights(self) -> Array: ...
    @property
    def lambda_(self) -> Array: ...
    @property
    def alpha(self) -> Array: ...
    @property
    def weighted_error_norm(self) -> Array: ...
    @property
    def injection(self) -> Array:
        """μ (eq 44) per wall, NaN where no minimal weight was computed."""
    @property
    def h_min(self) -> Array:
        """h^min (eq 42) per wall, NaN where none was computed."""
    @property
    def minimal(self) -> list[list[MinimalRow]]: ...
    def columns(self) -> dict[str, Array]:
        """Every series as 1-D arrays, ready for pandas.DataFrame."""

class WeightCurve:
    """Fig. 6 (§III-C5): one bounded feature's weight over s with the minimal weighting."""

    def __init__(
        self,
        bounds: tuple[float, float],
        rho: float,
        rho_a: float,
        upper_h_min: float,
        lower_h_min: float,
        samples: int = 401,
        shown_weight: float = 4.0,
    ) -> None: ...
    @staticmethod
    def read(path: str | PathLike[str]) -> WeightCurve: ...
    @property
    def limits(self) -> Limits: ...
    @property
    def max_weight(self) -> float: ...
    @property
    def shown_weight(self) -> float: ...
    def sample(self, s: float) -> tuple[float, float]:
        """(h, eq 12 alone) at s."""
    def curve(self) -> dict[str, Array]:
        """s, weight, generic over [s⁻, s⁺], each threshold and both sides of each step."""

def campaign(
    experiment: str | PathLike[str], laws: str = "case1", poses: int = 4, seed: int = 1
) -> dict[str, NDArray[np.generic]]:
    """§V-F's campaign with ideal perception: each law of `laws` ("case0,case1", "all") on every
    ordered pair of `poses` random poses drawn with `seed`, in the world of the `experiment`
    file. Returns the columns of runs.csv as 1-D numpy arrays, ready for pandas.DataFrame.
    A law on the gantry needs ViSP: its rows have stop_reason "failed" and say so in `detail`."""
