//! The weighted control law q̇ = −λ (H Ĵ)⁺ H e (eq 17) and the [`Controller`] that computes the
//! weights of every group at each step.

use super::error::ControlError;
use super::group::{FeatureGroup, Weighting};
use super::weights::{
    adaptive_gain, adjugate_symmetric, constraint_weight, minimal_coefficients, progress, AdaptiveGain, BandReading,
    Escape, EscapeSettings, MinimalWeight, Progress,
};
use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, Matrix6, OMatrix, OVector, SymmetricEigen, Vector6};

/// Which interaction matrix Ĵ uses (§III-A a).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Interaction {
    /// L(s)
    #[default]
    Current,
    /// L(s*); groups without a `desired_jacobian` use their current one.
    Desired,
    /// ½ (L(s) + L(s*))
    Mean,
}

/// The gain λ of eq 17.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gain {
    Constant(f64),
    /// eq 50, evaluated on the norm of [`GainNorm`].
    Adaptive(AdaptiveGain),
}

/// The norm eq 50 is evaluated on. §V: "computed from the activation matrix norm"; this
/// project reads it as the spectral norm of the constraint weights H_c (their largest, α and ξ
/// applied), so that λ = λ0 while no constraint is active. The other readings, to compare.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GainNorm {
    /// ‖H_c‖₂ = max hᶜ (the default).
    #[default]
    LargestConstraintWeight,
    /// ‖H_c‖_F = √Σ hᶜ².
    ConstraintFrobenius,
    /// ‖H‖₂ over every row, the task's hᵗ = 1 included: λ ≤ λ(1) even with no constraint active.
    WholeMatrix,
}

/// What the constraint weight is outside the activation interval [s^a⁻, s^a⁺] with the minimal
/// weighting. §III-C5: "If the feature goes out of [s^a⁻, s^a⁺] the generic weighting is used";
/// at s^a the weight then steps from h^min to eq 12's value there, (ρ − ρᵃ)/ρᵃ. This project
/// keeps that step; `at_least_minimal` never lets the weight drop below h^min beyond s^a.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ActivationStep {
    #[default]
    Generic,
    AtLeastMinimal,
}

/// When H Ĵ is treated as rank-deficient and how the command is then bounded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RankSettings {
    /// H Ĵ is rank-deficient when σ_min < `tolerance` σ_max.
    pub tolerance: f64,
    /// Damped least squares when rank-deficient: (H Ĵ)ᵀ H Ĵ + δ² I with δ = `damping` σ_max,
    /// so each singular direction is amplified by at most 1 / (2δ).
    pub damping: f64,
}

impl Default for RankSettings {
    fn default() -> Self {
        RankSettings { tolerance: 1e-6, damping: 1e-3 }
    }
}

/// Rank of H Ĵ at a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RankStatus {
    /// Full column rank: the exact pseudo-inverse of eq 17 was used. `condition` bounds
    /// σ_max/σ_min from above (the bound of the Cholesky path, or the exact value).
    Full { condition: f64 },
    /// Rank below n: the damped least-squares fallback was used (or q̇ = 0 when H Ĵ = 0).
    Deficient { rank: usize, condition: f64 },
}

/// The solution of eq 17 for given weights.
#[derive(Debug, Clone, PartialEq)]
pub struct LawSolution {
    pub q_dot: DVector<f64>,
    pub rank: RankStatus,
}

/// eq 17: q̇ = −λ (H Ĵ)⁺ H e, H = diag(`weights`).
///
/// Computed as (H Ĵ)⁺ = ((H Ĵ)ᵀ H Ĵ)⁺ (H Ĵ)ᵀ through the n × n eigen-decomposition, which gives the
/// rank and, when deficient, the damped least-squares fallback of [`RankSettings`].
pub fn control_law(
    jacobian: &DMatrix<f64>,
    weights: &DVector<f64>,
    error: &DVector<f64>,
    gain: f64,
    rank: &RankSettings,
) -> LawSolution {
    let mut workspace = Workspace::new(jacobian.nrows(), jacobian.ncols());
    workspace.jacobian.copy_from(jacobian);
    workspace.error.copy_from(error);
    workspace.solve(weights, gain, rank)
}

/// The law solved with Algorithm 1's current α, before α is updated.
struct Probe {
    alpha: f64,
    lambda: f64,
    solution: LawSolution,
    weighted_error_norm: f64,
    local_minimum: bool,
}

/// Buffers of one step, reused while the sizes stay the same.
#[derive(Debug, Clone)]
struct Workspace {
    jacobian: DMatrix<f64>,
    error: DVector<f64>,
    /// H² Ĵ
    squared_jacobian: DMatrix<f64>,
    weighted_error: DVector<f64>,
    normal: DMatrix<f64>,
    rhs: DVector<f64>,
}

impl Workspace {
    fn new(rows: usize, joints: usize) -> Self {
        Workspace {
            jacobian: DMatrix::zeros(rows, joints),
            error: DVector::zeros(rows),
            squared_jacobian: DMatrix::zeros(rows, joints),
            weighted_error: DVector::zeros(rows),
            normal: DMatrix::zeros(joints, joints),
            rhs: DVector::zeros(joints),
        }
    }

    /// normal = (H Ĵ)ᵀ H Ĵ = Ĵᵀ H² Ĵ, rhs = (H Ĵ)ᵀ H e = Ĵᵀ H² e, weighted_error = H e.
    /// Column by column (contiguous in nalgebra's column-major storage), symmetric half once.
    fn weigh(&mut self, weights: &DVector<f64>) {
        let rows = self.jacobian.nrows();
        let joints = self.jacobian.ncols();
        let (h, e) = (weights.as_slice(), self.error.as_slice());
        for ((he, &w), &x) in self.weighted_error.as_mut_slice().iter_mut().zip(h).zip(e) {
            *he = w * x;
        }
        let jacobian = self.jacobian.as_slice();
        let squared = self.squared_jacobian.as_mut_slice();
        for c in 0..joints {
            let column = &jacobian[c * rows..(c + 1) * rows];
            for ((out, &j), &w) in squared[c * rows..(c + 1) * rows].iter_mut().zip(column).zip(h) {
                *out = j * w * w;
            }
        }
        let squared = self.squared_jacobian.as_slice();
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        for c in 0..joints {
            let weighted = &squared[c * rows..(c + 1) * rows];
            for r in 0..=c {
                let value = dot(&jacobian[r * rows..(r + 1) * rows], weighted);
                self.normal[(r, c)] = value;
                self.normal[(c, r)] = value;
            }
            self.rhs[c] = dot(weighted, e);
        }
    }

    fn solve(&mut self, weights: &DVector<f64>, gain: f64, settings: &RankSettings) -> LawSolution {
        self.weigh(weights);
        if let Some(solution) = self.solve_certainly_full_rank(gain, settings) {
            return solution;
        }
        let joints = self.normal.nrows();
        let eigen = SymmetricEigen::new(self.normal.clone());
        let singular = eigen.eigenvalues.map(|l| l.max(0.0).sqrt());
        let sigma_max = singular.max();
        let sigma_min = singular.min();
        if sigma_max <= f64::MIN_POSITIVE {
            return LawSolution {
                q_dot: DVector::zeros(joints),
                rank: RankStatus::Deficient { rank: 0, condition: f64::INFINITY },
            };
        }
        let rank = singular.iter().filter(|&&s| s >= settings.tolerance * sigma_max).count();
        let condition = if sigma_min > 0.0 { sigma_max / sigma_min } else { f64::INFINITY };
        let delta2 = if rank < joints { (settings.damping * sigma_max).powi(2) } else { 0.0 };
        let projected = eigen.eigenvectors.tr_mul(&self.rhs);
        let scaled = DVector::from_fn(joints, |k, _| projected[k] / (eigen.eigenvalues[k].max(0.0) + delta2));
        let q_dot = &eigen.eigenvectors * scaled * (-gain);
        let rank =
            if rank < joints { RankStatus::Deficient { rank, condition } } else { RankStatus::Full { condition } };
        LawSolution { q_dot, rank }
    }

    /// The exact pseudo-inverse by Cholesky when H Ĵ is certainly of full rank, `None` to let the
    /// eigen-decomposition decide. With N = (H Ĵ)ᵀ H Ĵ, λ_max ≤ trace N and 1/λ_min ≤ trace N⁻¹,
    /// so κ = σ_max/σ_min ≤ √(trace N · trace N⁻¹) =: `condition` (at most √n κ² / κ off): below
    /// 1/`tolerance`, no singular value is under the tolerance. Nearly every step takes this path,
    /// several times cheaper than the eigen-decomposition.
    fn solve_certainly_full_rank(&self, gain: f64, settings: &RankSettings) -> Option<LawSolution> {
        let (q_dot, condition) = if self.normal.nrows() == 6 {
            // Six joints, the robots of §V: on the stack, unrolled (the same operations in the
            // same order as the dynamic path, so the same bits).
            let normal = Matrix6::from_column_slice(self.normal.as_slice());
            let rhs = Vector6::from_column_slice(self.rhs.as_slice());
            let (q_dot, condition) = certainly_full_rank(normal, &rhs, settings.tolerance)?;
            (DVector::from_column_slice(q_dot.as_slice()), condition)
        } else {
            certainly_full_rank(self.normal.clone(), &self.rhs, settings.tolerance)?
        };
        Some(LawSolution { q_dot: q_dot * (-gain), rank: RankStatus::Full { condition } })
    }
}

/// N⁻¹ b by Cholesky, with the bound on κ(H Ĵ) of [`Workspace::solve_certainly_full_rank`];
/// `None` when N is not positive definite or the bound is not below 1/`tolerance`.
fn certainly_full_rank<D: Dim>(
    normal: OMatrix<f64, D, D>,
    rhs: &OVector<f64, D>,
    tolerance: f64,
) -> Option<(OVector<f64, D>, f64)>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let trace = normal.trace();
    let (joints, shape) = (normal.nrows(), normal.shape_generic().0);
    let cholesky = normal.cholesky()?;
    let inverse_l = cholesky.l_dirty().solve_lower_triangular(&OMatrix::<f64, D, D>::identity_generic(shape, shape))?;
    // trace N⁻¹ = ‖L⁻¹‖²_F (lower triangle only: `l_dirty` leaves the upper one unspecified).
    let inverse_trace: f64 = (0..joints).map(|c| (c..joints).map(|r| inverse_l[(r, c)].powi(2)).sum::<f64>()).sum();
    let condition = (trace * inverse_trace).sqrt();
    if !(condition.is_finite() && condition * tolerance < 1.0) {
        return None;
    }
    Some((cholesky.solve(rhs), condition))
}

/// Everything the controller is configured with (see `config` for the TOML form).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerSettings {
    pub interaction: Interaction,
    pub gain: Gain,
    pub escape: EscapeSettings,
    /// eq 49 on the groups with `progress`; `None` keeps ξ = 1.
    pub progress: Option<Progress>,
    /// Saturation of every constraint weight (eq 12 → ∞ at the bound, and beyond it).
    pub max_weight: f64,
    pub rank: RankSettings,
    /// The norm of eq 50.
    pub gain_norm: GainNorm,
    /// The weight beyond s^a with the minimal weighting.
    pub activation_step: ActivationStep,
    /// How eq 44 and eq 49 read their bands.
    pub band: BandReading,
}

impl Default for ControllerSettings {
    fn default() -> Self {
        ControllerSettings {
            interaction: Interaction::Current,
            gain: Gain::Adaptive(AdaptiveGain::default()),
            escape: EscapeSettings::default(),
            progress: None,
            max_weight: 1e4,
            rank: RankSettings::default(),
            gain_norm: GainNorm::default(),
            activation_step: ActivationStep::default(),
            band: BandReading::default(),
        }
    }
}

/// A minimal weight computed at a step, for row `row` of its group.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinimalRow {
    pub row: usize,
    /// μ(s) (eq 44)
    pub injection: f64,
    pub weight: MinimalWeight,
}

/// Which weighting gave a constrained row its hᶜ at a step (§III-C5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AppliedWeighting {
    /// In the safe interval [s^s⁻, s^s⁺]: hᶜ = 0.
    Safe,
    /// The injected minimal weight μ h^min (eq 43), inside [s^a⁻, s^a⁺].
    Minimal,
    /// The generic weight (eq 12).
    Generic,
    /// Saturated at `max_weight` (this project's bound on eq 12, which is infinite at the bound).
    Capped,
}

/// Per-group result of a step.
#[derive(Debug, Clone, PartialEq)]
pub struct GroupOutput {
    /// h_i = hᵗ + α ξ hᶜ as applied.
    pub weights: DVector<f64>,
    /// e = s − s*
    pub errors: DVector<f64>,
    /// Rows where the injected minimal weight was used.
    pub minimal: Vec<MinimalRow>,
    /// The weighting of each row of a constraint group (empty for a task group).
    pub weighting: Vec<AppliedWeighting>,
}

/// A feature at or beyond its physical bound (a crossing between two steps): its weight was
/// saturated at `max_weight`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BoundCrossing {
    pub group: usize,
    pub row: usize,
    pub value: f64,
    /// Negative or null distance to the bound.
    pub margin: f64,
}

/// The result of [`Controller::step`].
#[derive(Debug, Clone, PartialEq)]
pub struct StepOutput {
    pub q_dot: DVector<f64>,
    pub lambda: f64,
    pub alpha: f64,
    /// ξ (eq 49), 1 without progress settings.
    pub progress: f64,
    /// In the order of the groups given to `step`.
    pub groups: Vec<GroupOutput>,
    pub rank: RankStatus,
    pub crossings: Vec<BoundCrossing>,
    /// ‖H e‖ with the applied weights.
    pub weighted_error_norm: f64,
    /// ‖e_t‖ over the groups with hᵗ > 0.
    pub task_error_norm: f64,
    /// eq 46 held (before α was applied).
    pub local_minimum: bool,
}

/// The weighted multi-sensor controller: weights (eq 9–12, 39–44, 49), Algorithm 1, gain (eq 50)
/// and the law (eq 17).
#[derive(Debug, Clone)]
pub struct Controller {
    pub settings: ControllerSettings,
    escape: Escape,
    workspace: Workspace,
    /// hᶜ of the last step per row, standing in for the other minimal weights (see `step`).
    previous_constraint: DVector<f64>,
    task: DVector<f64>,
    constraint: DVector<f64>,
    scale: DVector<f64>,
    weights: DVector<f64>,
    effector_jacobian: Option<DMatrix<f64>>,
}

impl Controller {
    pub fn new(settings: ControllerSettings) -> Self {
        Controller {
            settings,
            escape: Escape::new(settings.escape),
            workspace: Workspace::new(0, 0),
            previous_constraint: DVector::zeros(0),
            task: DVector::zeros(0),
            constraint: DVector::zeros(0),
            scale: DVector::zeros(0),
            weights: DVector::zeros(0),
            effector_jacobian: None,
        }
    }

    /// The current escape factor α.
    pub fn alpha(&self) -> f64 {
        self.escape.alpha
    }

    /// One control step over `groups` (all with the same number n of joint columns).
    ///
    /// Order: e and Ĵ; hᶜ of each constraint row (generic, or injected minimal inside the
    /// activation interval); with the escape enabled, q̇ from h = hᵗ + α ξ hᶜ with the α of the
    /// previous step feeds Algorithm 1 (so α keeps growing while the scaled command is still
    /// stuck, and relaxes once the robot moves); then h = hᵗ + α ξ hᶜ with the updated α, λ, eq 17.
    ///
    /// Minimal weights are computed one feature at a time as in §III-C2, the other features at
    /// their current weight; other *minimal* weights enter at their previous-step value (exact
    /// when a single constraint is active, a fixed-point iteration over time otherwise, §III-C5).
    ///
    /// The adaptive gain (eq 50) takes the norm of [`GainNorm`]: by default of the constraint
    /// weights ‖α ξ H_c‖ (largest hᶜ, the spectral norm of a diagonal matrix), so λ = λ0 while
    /// no constraint is active.
    pub fn step(&mut self, groups: &[FeatureGroup]) -> Result<StepOutput, ControlError> {
        let (rows, joints) = check(groups)?;
        self.resize(rows, joints);
        self.fill(groups);
        let settings = self.settings;
        let task_error_norm = groups
            .iter()
            .filter(|g| g.task_weight > 0.0)
            .map(|g| g.value.iter().zip(g.desired.iter()).map(|(s, d)| (s - d) * (s - d)).sum::<f64>())
            .sum::<f64>()
            .sqrt();
        let xi = settings.progress.map_or(1.0, |p| progress(task_error_norm, &p, settings.band));

        let mut crossings = Vec::new();
        let mut pending = Vec::new();
        let mut offset = 0;
        for (g, group) in groups.iter().enumerate() {
            let scale = if group.progress { xi } else { 1.0 };
            for r in 0..group.rows() {
                let i = offset + r;
                self.task[i] = group.task_weight;
                self.scale[i] = scale;
                self.constraint[i] = 0.0;
                if let Some(constraint) = &group.constraint {
                    let limits = &constraint.limits[r];
                    let s = group.value[r];
                    if limits.violated(s) {
                        crossings.push(BoundCrossing { group: g, row: r, value: s, margin: limits.margin(s) });
                    }
                    if constraint.weighting == Weighting::Minimal && limits.in_activation(s) {
                        let mu = super::weights::injection(s, limits, settings.band);
                        if mu > 0.0 {
                            pending.push((g, r, i, mu, None));
                            self.constraint[i] = self.previous_constraint[i];
                        }
                    } else {
                        self.constraint[i] = constraint_weight(
                            s,
                            limits,
                            constraint.weighting,
                            None,
                            settings.max_weight,
                            settings.band,
                        );
                        if constraint.weighting == Weighting::Minimal
                            && settings.activation_step == ActivationStep::AtLeastMinimal
                        {
                            pending.push((g, r, i, 1.0, Some(self.constraint[i])));
                        }
                    }
                }
            }
            offset += group.rows();
        }

        let mut minimal_rows: Vec<Vec<MinimalRow>> = vec![Vec::new(); groups.len()];
        if !pending.is_empty() {
            self.compose(1.0);
            self.workspace.weigh(&self.weights);
            let adjugate = adjugate_symmetric(&self.workspace.normal);
            // All from the same A and b (`weights` is not recomposed in this loop).
            for &(g, r, i, mu, generic) in &pending {
                let row = self.workspace.jacobian.row(i).transpose();
                let h2 = self.weights[i] * self.weights[i];
                let others = &self.workspace.rhs - &row * (h2 * self.workspace.error[i]);
                let weight = minimal_coefficients(&row, &adjugate, &others, self.workspace.error[i]);
                let minimal = (mu * weight.value).min(settings.max_weight);
                // Beyond s^a with `at_least_minimal`: the generic weight, never below h^min.
                self.constraint[i] = generic.map_or(minimal, |generic| generic.max(minimal));
                minimal_rows[g].push(MinimalRow { row: r, injection: mu, weight });
            }
        }
        self.previous_constraint.copy_from(&self.constraint);

        // Algorithm 1 probes the law with the current α, then updates α. When α comes out the
        // same (always while no local minimum is met: 1 + α⁻·0 = 1), the probe is the command:
        // same weights, same gain, same solution, so it is not solved twice.
        let probe = if settings.escape.enabled {
            let alpha = self.escape.alpha;
            self.compose(alpha);
            let lambda = self.gain(alpha);
            let solution = self.workspace.solve(&self.weights, lambda, &settings.rank);
            let weighted = self.workspace.weighted_error.norm();
            let local_minimum = self.escape.update(self.stall_velocity(&solution.q_dot), weighted);
            Some(Probe { alpha, lambda, solution, weighted_error_norm: weighted, local_minimum })
        } else {
            None
        };
        let alpha = self.escape.alpha;
        let (solution, lambda, weighted_error_norm, local_minimum) = match probe {
            Some(probe) if probe.alpha == alpha => {
                (probe.solution, probe.lambda, probe.weighted_error_norm, probe.local_minimum)
            }
            probe => {
                self.compose(alpha);
                let lambda = self.gain(alpha);
                let solution = self.workspace.solve(&self.weights, lambda, &settings.rank);
                let weighted_error_norm = self.workspace.weighted_error.norm();
                let local_minimum = match probe {
                    Some(probe) => probe.local_minimum,
                    None => self.escape.update(self.stall_velocity(&solution.q_dot), weighted_error_norm),
                };
                (solution, lambda, weighted_error_norm, local_minimum)
            }
        };

        let mut outputs = Vec::with_capacity(groups.len());
        let mut offset = 0;
        for (group, minimal) in groups.iter().zip(minimal_rows) {
            let m = group.rows();
            let weighting = match &group.constraint {
                None => Vec::new(),
                Some(constraint) => (0..m)
                    .map(|r| {
                        let (s, limits) = (group.value[r], &constraint.limits[r]);
                        let applied = alpha * self.scale[offset + r] * self.constraint[offset + r];
                        if applied >= settings.max_weight || self.constraint[offset + r] >= settings.max_weight {
                            AppliedWeighting::Capped
                        } else if s >= limits.safe_lower && s <= limits.safe_upper {
                            AppliedWeighting::Safe
                        } else if constraint.weighting == super::group::Weighting::Minimal && limits.in_activation(s) {
                            AppliedWeighting::Minimal
                        } else {
                            AppliedWeighting::Generic
                        }
                    })
                    .collect(),
            };
            outputs.push(GroupOutput {
                weights: self.weights.rows(offset, m).into_owned(),
                errors: self.workspace.error.rows(offset, m).into_owned(),
                minimal,
                weighting,
            });
            offset += m;
        }
        Ok(StepOutput {
            q_dot: solution.q_dot,
            lambda,
            alpha,
            progress: xi,
            groups: outputs,
            rank: solution.rank,
            crossings,
            weighted_error_norm,
            task_error_norm,
            local_minimum,
        })
    }

    /// The effector Jacobian ᵉJ_e for eq 46's ‖v_e‖ ([`super::weights::StallVelocity::Effector`]); without one,
    /// v_e is taken as q̇ (a free-flying camera).
    pub fn set_effector_jacobian(&mut self, e_j_e: &DMatrix<f64>) {
        self.effector_jacobian = Some(e_j_e.clone());
    }

    /// The velocity eq 46 compares with v_ε.
    fn stall_velocity(&self, q_dot: &DVector<f64>) -> f64 {
        match (self.settings.escape.velocity, &self.effector_jacobian) {
            (super::weights::StallVelocity::Effector, Some(e_j_e)) if e_j_e.ncols() == q_dot.len() => {
                (e_j_e * q_dot).norm()
            }
            _ => q_dot.norm(),
        }
    }

    /// h = hᵗ + α ξ hᶜ, capped at `max_weight`.
    fn compose(&mut self, alpha: f64) {
        let max = self.settings.max_weight;
        for i in 0..self.weights.len() {
            self.weights[i] = self.task[i] + (alpha * self.scale[i] * self.constraint[i]).min(max);
        }
    }

    /// λ from the settings, on ‖α ξ H_c‖.
    fn gain(&self, alpha: f64) -> f64 {
        match self.settings.gain {
            Gain::Constant(lambda) => lambda,
            Gain::Adaptive(parameters) => {
                let max = self.settings.max_weight;
                let constraint_weights =
                    self.constraint.as_slice().iter().zip(self.scale.as_slice()).map(|(c, s)| (alpha * s * c).min(max));
                let norm = match self.settings.gain_norm {
                    GainNorm::LargestConstraintWeight => constraint_weights.fold(0.0, f64::max),
                    GainNorm::ConstraintFrobenius => constraint_weights.map(|h| h * h).sum::<f64>().sqrt(),
                    GainNorm::WholeMatrix => {
                        self.task.as_slice().iter().zip(constraint_weights).map(|(t, c)| t + c).fold(0.0, f64::max)
                    }
                };
                adaptive_gain(norm, &parameters)
            }
        }
    }

    fn resize(&mut self, rows: usize, joints: usize) {
        if self.workspace.jacobian.shape() != (rows, joints) {
            self.workspace = Workspace::new(rows, joints);
            self.previous_constraint = DVector::zeros(rows);
            self.task = DVector::zeros(rows);
            self.constraint = DVector::zeros(rows);
            self.scale = DVector::zeros(rows);
            self.weights = DVector::zeros(rows);
        }
    }

    /// Stacks e and the chosen Ĵ (eq 6).
    fn fill(&mut self, groups: &[FeatureGroup]) {
        let mut offset = 0;
        for group in groups {
            let m = group.rows();
            let mut block = self.workspace.jacobian.rows_mut(offset, m);
            match (self.settings.interaction, &group.desired_jacobian) {
                (Interaction::Desired, Some(desired)) => block.copy_from(desired),
                (Interaction::Mean, Some(desired)) => {
                    block.copy_from(&group.jacobian);
                    block += desired;
                    block *= 0.5;
                }
                _ => block.copy_from(&group.jacobian),
            }
            let mut error = self.workspace.error.rows_mut(offset, m);
            error.copy_from(&group.value);
            error -= &group.desired;
            offset += m;
        }
    }
}

/// Sizes and finiteness of the groups: (m, n).
fn check(groups: &[FeatureGroup]) -> Result<(usize, usize), ControlError> {
    let first = groups.first().ok_or(ControlError::NoGroups)?;
    let joints = first.jacobian.ncols();
    let mut rows = 0;
    for g in groups {
        let m = g.rows();
        let mismatch = |what, found| ControlError::RowMismatch { group: g.name.clone(), what, found, expected: m };
        if g.desired.len() != m {
            return Err(mismatch("desired", g.desired.len()));
        }
        if g.jacobian.nrows() != m {
            return Err(mismatch("jacobian", g.jacobian.nrows()));
        }
        if g.jacobian.ncols() != joints {
            return Err(ControlError::ColumnMismatch {
                group: g.name.clone(),
                found: g.jacobian.ncols(),
                expected: joints,
            });
        }
        if let Some(d) = &g.desired_jacobian {
            if d.shape() != g.jacobian.shape() {
                return Err(mismatch("desired_jacobian", d.nrows()));
            }
        }
        if let Some(c) = &g.constraint {
            if c.limits.len() != m {
                return Err(mismatch("limits", c.limits.len()));
            }
        }
        let non_finite =
            |what, row: usize, value: f64| ControlError::NonFinite { group: g.name.clone(), row, what, value };
        for r in 0..m {
            if !g.value[r].is_finite() {
                return Err(non_finite("value", r, g.value[r]));
            }
            if !g.desired[r].is_finite() {
                return Err(non_finite("desired", r, g.desired[r]));
            }
        }
        if !all_finite(g.jacobian.as_slice()) {
            if let Some(k) = g.jacobian.as_slice().iter().position(|v| !v.is_finite()) {
                return Err(non_finite("jacobian", k % m, g.jacobian[k]));
            }
        }
        if !(g.task_weight.is_finite() && g.task_weight >= 0.0) {
            return Err(non_finite("task_weight", 0, g.task_weight));
        }
        rows += m;
    }
    Ok((rows, joints))
}

/// Whether no value is infinite or NaN: the exponent bits of every value, or-ed without a branch
/// (a check made on every Jacobian entry at every step; the loop vectorizes where `is_finite`
/// with an early exit does not).
fn all_finite(values: &[f64]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    !values.iter().fold(false, |any, v| any | (v.to_bits() & EXPONENT == EXPONENT))
}
