//! The control law's properties (eq 17, 22, 23, 40, 50) at random configurations, and the
//! agreement with ViSP's `vpServo` and `vpAdaptiveGain`.

use approx::assert_relative_eq;
use constrained_servo::control::features::{image_point, pbvs};
use constrained_servo::control::weights::{adaptive_gain, adjugate_symmetric, minimal_weight_at, AdaptiveGain};
use constrained_servo::control::{
    control_law, ControlError, Controller, ControllerSettings, FeatureGroup, Gain, Interaction, Limits, RankSettings,
    RankStatus, Weighting,
};
use constrained_servo::geometry::{pose_from_vector, twist_transform};
use constrained_servo::visp::{adaptive_gain_value, Servo, ServoInteraction};
use nalgebra::{DMatrix, DVector, Matrix6, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_matrix(rng: &mut ChaCha8Rng, rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |_, _| rng.random_range(-1.0..1.0))
}

fn random_vector(rng: &mut ChaCha8Rng, rows: usize, low: f64, high: f64) -> DVector<f64> {
    DVector::from_fn(rows, |_, _| rng.random_range(low..high))
}

/// Cofactor adjugate, the literal definition of eq 34.
fn adjugate_by_cofactors(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows();
    DMatrix::from_fn(n, n, |i, j| {
        let minor = m.clone().remove_row(j).remove_column(i);
        let sign = if (i + j) % 2 == 0 { 1.0 } else { -1.0 };
        sign * minor.determinant()
    })
}

#[test]
fn eigen_adjugate_equals_the_cofactor_adjugate() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for _ in 0..20 {
        let j = random_matrix(&mut rng, 10, 4);
        let h = random_vector(&mut rng, 10, 0.0, 2.0);
        let hj = DMatrix::from_fn(10, 4, |r, c| h[r] * j[(r, c)]);
        let m = hj.transpose() * &hj;
        let ours = adjugate_symmetric(&m);
        let reference = adjugate_by_cofactors(&m);
        assert_relative_eq!(ours, reference, epsilon = 1e-9 * reference.norm().max(1.0));
    }
    // Singular (rank n − 1): the adjugate is still defined and not zero.
    let j = DMatrix::from_row_slice(3, 3, &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0]);
    let m = j.transpose() * &j;
    assert_relative_eq!(adjugate_symmetric(&m), adjugate_by_cofactors(&m), epsilon = 1e-9);
}

#[test]
fn minimal_weight_stops_the_feature_eq_40() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let rank = RankSettings::default();
    let mut checked = 0;
    while checked < 50 {
        let (m, n) = (rng.random_range(3..12), rng.random_range(2..7));
        if m < n + 1 {
            continue;
        }
        let j = random_matrix(&mut rng, m, n);
        let e = random_vector(&mut rng, m, -1.0, 1.0);
        let mut h = random_vector(&mut rng, m, 0.1, 2.0);
        let i = rng.random_range(0..m);
        let minimal = minimal_weight_at(&j, &h, &e, i);
        if minimal.value == 0.0 {
            // C2 (self-avoidance): e_i decreases whatever h_i ≥ 0.
            for weight in [0.0, 0.5, 3.0] {
                h[i] = weight;
                let law = control_law(&j, &h, &e, 1.0, &rank);
                assert!((j.row(i) * &law.q_dot)[0] * e[i] <= 1e-12);
            }
            continue;
        }
        h[i] = minimal.value;
        let law = control_law(&j, &h, &e, 1.0, &rank);
        assert!(matches!(law.rank, RankStatus::Full { .. }));
        let s_dot = (j.row(i) * &law.q_dot)[0];
        assert!(s_dot.abs() < 1e-9, "ṡ_i = {s_dot} at h_i = h_min = {}", minimal.value);
        // Same h_min whatever h_i was in A (J_i A does not depend on h_i, §III-C2).
        h[i] = 7.0;
        assert_relative_eq!(minimal_weight_at(&j, &h, &e, i).value, minimal.value, max_relative = 1e-9);
        checked += 1;
    }
}

#[test]
fn null_weights_remove_features_eq_22_not_eq_23() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let rank = RankSettings::default();
    for _ in 0..20 {
        let (active, removed, n) = (8, 4, 5);
        let j = random_matrix(&mut rng, active + removed, n);
        let e = random_vector(&mut rng, active + removed, -1.0, 1.0);
        let mut h = random_vector(&mut rng, active + removed, 0.2, 2.0);
        h.rows_mut(active, removed).fill(0.0);
        let full = control_law(&j, &h, &e, 0.7, &rank).q_dot;
        let reduced = control_law(
            &j.rows(0, active).into_owned(),
            &h.rows(0, active).into_owned(),
            &e.rows(0, active).into_owned(),
            0.7,
            &rank,
        )
        .q_dot;
        assert_relative_eq!(full, reduced, epsilon = 1e-10);
        // eq 23: −λ Ĵ⁺ H e keeps the zeroed rows in the pseudo-inverse.
        let he = h.component_mul(&e);
        let eq23 = -0.7 * j.clone().pseudo_inverse(1e-12).unwrap() * he;
        assert!((eq23 - &full).norm() > 1e-3);
    }
}

#[test]
fn identity_weights_give_the_classical_law() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let j = random_matrix(&mut rng, 12, 6);
    let e = random_vector(&mut rng, 12, -1.0, 1.0);
    let law = control_law(&j, &DVector::from_element(12, 1.0), &e, 0.5, &RankSettings::default());
    let classical = -0.5 * j.pseudo_inverse(1e-12).unwrap() * e;
    assert_relative_eq!(law.q_dot, classical, epsilon = 1e-12);
}

#[test]
fn adaptive_gain_equals_visp() {
    let gain = AdaptiveGain::default();
    for norm in [0.0, 0.1, 0.5, 1.0, 2.0, 5.0, 10.0, 50.0] {
        let visp = adaptive_gain_value(1.0, 0.1, 0.5, norm).unwrap();
        assert_relative_eq!(adaptive_gain(norm, &gain), visp, max_relative = 1e-12);
    }
}

#[test]
fn rank_loss_is_reported_and_the_command_stays_finite() {
    // Two identical columns: H Ĵ has rank 2 of 3.
    let j = DMatrix::from_row_slice(4, 3, &[1.0, 1.0, 0.0, 2.0, 2.0, 1.0, 0.5, 0.5, 3.0, 1.0, 1.0, 0.0]);
    let e = DVector::from_vec(vec![1.0, -1.0, 0.5, 2.0]);
    let law = control_law(&j, &DVector::from_element(4, 1.0), &e, 1.0, &RankSettings::default());
    assert!(matches!(law.rank, RankStatus::Deficient { rank: 2, .. }));
    assert!(law.q_dot.iter().all(|v| v.is_finite()) && law.q_dot.norm() < 10.0);
    let zero = control_law(&j, &DVector::zeros(4), &e, 1.0, &RankSettings::default());
    assert_eq!(zero.q_dot, DVector::zeros(3));
    assert!(matches!(zero.rank, RankStatus::Deficient { rank: 0, .. }));
}

#[test]
fn crossing_a_bound_saturates_the_weight_and_is_recorded() {
    let mut controller = Controller::new(ControllerSettings::default());
    let task = FeatureGroup::task(
        "position",
        DVector::from_vec(vec![0.0, -0.5]),
        DVector::from_vec(vec![0.0, -3.0]),
        DMatrix::identity(2, 2),
    );
    for weighting in [Weighting::Minimal, Weighting::Generic] {
        for distance in [0.0, -0.3, 1e-300] {
            let wall = FeatureGroup::task(
                "walls",
                DVector::from_vec(vec![distance]),
                DVector::from_vec(vec![4.0]),
                DMatrix::from_row_slice(1, 2, &[0.0, 1.0]),
            )
            .constrained(vec![Limits::lower_only(0.0, 1.0, 3.0).unwrap()], weighting);
            let out = controller.step(&[task.clone(), wall]).unwrap();
            assert!(out.q_dot.iter().all(|v| v.is_finite()));
            let h = out.groups[1].weights[0];
            assert!(h.is_finite() && h >= 0.0);
            if distance <= 0.0 {
                assert_eq!(out.crossings.len(), 1);
                assert_eq!(h, controller.settings.max_weight);
            }
        }
    }
}

#[test]
fn pbvs_and_points_match_visp_vpservo() {
    for interaction in [Interaction::Current, Interaction::Desired, Interaction::Mean] {
        compare_with_visp(interaction);
    }
}

fn compare_with_visp(interaction: Interaction) {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let points = 5;
    let cd_m_c = pose_from_vector(&[0.1, -0.05, 0.2, 0.3, -0.2, 0.4]);
    let c_m_e = pose_from_vector(&[0.0, 0.02, -0.1, 0.0, 0.0, 0.3]);
    let c_v_e = twist_transform(&c_m_e);
    let e_j_e = Matrix6::from_fn(|i, j| if i == j { 1.0 } else { 0.0 } + 0.2 * ((i + 2 * j) % 3) as f64 - 0.2);
    let c_w_j = DMatrix::from_column_slice(6, 6, (c_v_e * e_j_e).as_slice());

    let visp_interaction = match interaction {
        Interaction::Current => ServoInteraction::Current,
        Interaction::Desired => ServoInteraction::Desired,
        Interaction::Mean => ServoInteraction::Mean,
    };
    let mut servo = Servo::new_pbvs(visp_interaction, points).unwrap();
    servo.set_constant_gain(0.6).unwrap();
    servo.set_robot(&c_v_e, &e_j_e).unwrap();
    servo.set_pbvs(&cd_m_c).unwrap();
    let mut pbvs_group = FeatureGroup::new("pbvs", 6, 6);
    pbvs_group.value.copy_from(&pbvs::features(&cd_m_c));
    pbvs::jacobian_into(&pbvs::interaction(&cd_m_c), &c_w_j, &mut pbvs_group.jacobian);
    let mut pbvs_desired = DMatrix::zeros(6, 6);
    pbvs::jacobian_into(&pbvs::desired_interaction(), &c_w_j, &mut pbvs_desired);
    pbvs_group.desired_jacobian = Some(pbvs_desired);
    let current: Vec<Vector3<f64>> = (0..points)
        .map(|_| Vector3::new(rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3), rng.random_range(0.5..1.5)))
        .collect();
    let desired: Vec<Vector3<f64>> = (0..points)
        .map(|_| Vector3::new(rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3), rng.random_range(0.5..1.5)))
        .collect();
    let mut point_group = FeatureGroup::new("points", 2 * points, 6);
    image_point::values_into(&current, &mut point_group.value);
    image_point::values_into(&desired, &mut point_group.desired);
    image_point::jacobian_into(&current, &c_w_j, &mut point_group.jacobian);
    let mut points_desired = DMatrix::zeros(2 * points, 6);
    image_point::jacobian_into(&desired, &c_w_j, &mut points_desired);
    point_group.desired_jacobian = Some(points_desired);
    for k in 0..points {
        servo.set_point(k, &current[k], &desired[k]).unwrap();
    }
    let visp_q_dot = servo.compute().unwrap();
    let visp_jacobian = servo.task_jacobian().unwrap();

    if interaction == Interaction::Current {
        let mut ours = DMatrix::zeros(6 + 2 * points, 6);
        ours.rows_mut(0, 6).copy_from(&pbvs_group.jacobian);
        ours.rows_mut(6, 2 * points).copy_from(&point_group.jacobian);
        assert_relative_eq!(ours, visp_jacobian, epsilon = 1e-9);
    }

    let settings = ControllerSettings { gain: Gain::Constant(0.6), interaction, ..ControllerSettings::default() };
    let out = Controller::new(settings).step(&[pbvs_group, point_group]).unwrap();
    for k in 0..6 {
        assert_relative_eq!(out.q_dot[k], visp_q_dot[k], epsilon = 1e-9);
    }
}

/// The readings of the paper this project chose can be switched, and each does what its name
/// says: the norm of eq 50, the velocity of eq 46, and the weight beyond s^a (§III-C5).
#[test]
fn the_other_readings_of_the_paper_do_what_they_say() {
    use constrained_servo::control::weights::{EscapeSettings, StallVelocity};
    use constrained_servo::control::{ActivationStep, GainNorm};
    // One task row and two constrained rows inside their margin bands, generic weights.
    let limits = Limits::from_ratios(0.0, 1.0, 0.2, 0.1).expect("limits");
    let constraint = FeatureGroup::task(
        "c",
        DVector::from_vec(vec![0.9, 0.12]),
        DVector::from_vec(vec![0.5, 0.5]),
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]),
    )
    .constrained(vec![limits; 2], Weighting::Generic);
    let task = FeatureGroup::task(
        "t",
        DVector::from_vec(vec![1.0, 1.0]),
        DVector::zeros(2),
        DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]),
    );
    let groups = [task, constraint];
    // eq 12: (0.9 − 0.8)/(1 − 0.9) = 1, (0.2 − 0.12)/(0.12 − 0) = 2/3.
    let (h1, h2): (f64, f64) = (1.0, 2.0 / 3.0);
    let gain = AdaptiveGain::default();
    for (norm, expected) in [
        (GainNorm::LargestConstraintWeight, h1),
        (GainNorm::ConstraintFrobenius, (h1 * h1 + h2 * h2).sqrt()),
        (GainNorm::WholeMatrix, 1.0_f64.max(h1)),
    ] {
        let settings =
            ControllerSettings { gain: Gain::Adaptive(gain), gain_norm: norm, ..ControllerSettings::default() };
        let step = Controller::new(settings).step(&groups).expect("step");
        assert_relative_eq!(step.lambda, adaptive_gain(expected, &gain), epsilon = 1e-12);
    }
    // ‖v_e‖ = ‖eJe q̇‖ instead of ‖q̇‖: with eJe = 10 I the same command is no longer "stalled".
    let escape = EscapeSettings { velocity_threshold: 1.0, error_threshold: 1e-3, ..EscapeSettings::default() };
    let slow = ControllerSettings { gain: Gain::Constant(1e-3), escape, ..ControllerSettings::default() };
    let mut command = Controller::new(slow);
    assert!(command.step(&groups).expect("step").local_minimum);
    let mut effector = Controller::new(ControllerSettings {
        escape: EscapeSettings { velocity: StallVelocity::Effector, ..escape },
        ..slow
    });
    effector.set_effector_jacobian(&(DMatrix::identity(2, 2) * 1e4));
    assert!(!effector.step(&groups).expect("step").local_minimum);
    // Beyond s^a with minimal weights: eq 12 (a step down from h^min), or never below h^min.
    let beyond = Limits::from_ratios(0.0, 1.0, 0.3, 0.1).expect("limits");
    let approaching = FeatureGroup::task(
        "s",
        DVector::from_vec(vec![0.95]),
        DVector::from_vec(vec![0.5]),
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
    )
    .constrained(vec![beyond], Weighting::Minimal);
    // The task pulls the feature up, towards its bound: configuration C1, h^min > 0.
    let pull = FeatureGroup::task("t", DVector::from_vec(vec![-50.0, 0.0]), DVector::zeros(2), DMatrix::identity(2, 2));
    let both = [pull, approaching];
    let weight = |step: ActivationStep| {
        let settings =
            ControllerSettings { gain: Gain::Constant(1.0), activation_step: step, ..ControllerSettings::default() };
        Controller::new(settings).step(&both).expect("step").groups[1].weights[0]
    };
    // eq 12 at 0.95: (0.95 − 0.7)/(1 − 0.95) = 5. eq 39 with A = adj(diag(1 + h², 1)): c = 50,
    // a = 0.45, so h^min = √(50 / 0.45) ≈ 10.54 (eq 42).
    assert_relative_eq!(weight(ActivationStep::Generic), 5.0, epsilon = 1e-9);
    assert_relative_eq!(weight(ActivationStep::AtLeastMinimal), (50.0f64 / 0.45).sqrt(), epsilon = 1e-9);
}

/// A Jacobian entry that is NaN or infinite anywhere (six joints, as on §V's robots, or three) is
/// refused with its group and row named, and no command comes out of it.
#[test]
fn a_non_finite_jacobian_entry_is_refused_with_its_row() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for joints in [6, 3] {
        for (row, column, bad) in [(0, 0, f64::NAN), (4, joints - 1, f64::INFINITY), (7, 1, f64::NEG_INFINITY)] {
            let mut jacobian = random_matrix(&mut rng, 8, joints);
            jacobian[(row, column)] = bad;
            let group =
                FeatureGroup::task("points", random_vector(&mut rng, 8, -1.0, 1.0), DVector::zeros(8), jacobian);
            match Controller::new(ControllerSettings::default()).step(&[group]) {
                Err(ControlError::NonFinite { group, row: found, what, value }) => {
                    assert_eq!((group.as_str(), found, what), ("points", row, "jacobian"));
                    assert!(!value.is_finite(), "{value}");
                }
                other => panic!("{joints} joints, {bad} at ({row}, {column}): {other:?}"),
            }
        }
    }
}
