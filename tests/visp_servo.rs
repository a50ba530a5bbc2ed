//! ViSP's `vpServo` PBVS against a hand computation of −λ J⁺ e, and `vpAdaptiveGain` against eq 50.

use constrained_servo::geometry::{pose_from_vector, skew, theta_u};
use constrained_servo::visp::{adaptive_gain_value, Afma6, Servo, ServoInteraction};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Interaction matrix of s = (c*t_c, θu) for the pose c*Mc (§V-A): [[c*Rc, 0], [0, L_θu]].
fn pbvs_interaction(cd_m_c: &constrained_servo::geometry::Pose) -> Matrix6<f64> {
    let rotation = cd_m_c.rotation.to_rotation_matrix();
    let tu = theta_u(&rotation);
    let theta = tu.norm();
    let mut l_w = Matrix3::identity();
    if theta > 1e-12 {
        let u = skew(&(tu / theta));
        let sinc = |x: f64| if x.abs() < 1e-12 { 1.0 } else { x.sin() / x };
        l_w += theta / 2.0 * u + (1.0 - sinc(theta) / sinc(theta / 2.0).powi(2)) * u * u;
    }
    let mut l = Matrix6::zeros();
    l.fixed_view_mut::<3, 3>(0, 0).copy_from(rotation.matrix());
    l.fixed_view_mut::<3, 3>(3, 3).copy_from(&l_w);
    l
}

fn random_q(rng: &mut ChaCha8Rng, robot: &Afma6) -> Vector6<f64> {
    let (q_min, q_max) = robot.joint_limits().expect("limits");
    Vector6::from_fn(|i, _| rng.random_range(q_min[i] + 0.05..q_max[i] - 0.05))
}

#[test]
fn pbvs_velocity_equals_hand_computation() {
    let robot = Afma6::new().expect("Afma6");
    let c_v_e = robot.c_v_e().expect("cVe");
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut servo = Servo::new_pbvs(ServoInteraction::Current, 0).expect("servo");
    let lambda = 0.7;
    servo.set_constant_gain(lambda).expect("gain");
    for _ in 0..50 {
        let q = random_q(&mut rng, &robot);
        let e_j_e = robot.e_j_e(&q).expect("eJe");
        let cd_m_c = pose_from_vector(&[
            rng.random_range(-0.3..0.3),
            rng.random_range(-0.3..0.3),
            rng.random_range(-0.3..0.3),
            rng.random_range(-1.5..1.5),
            rng.random_range(-1.5..1.5),
            rng.random_range(-1.5..1.5),
        ]);
        servo.set_robot(&c_v_e, &e_j_e).expect("robot");
        servo.set_pbvs(&cd_m_c).expect("features");
        let visp = servo.compute().expect("control law");

        let jacobian = pbvs_interaction(&cd_m_c) * c_v_e * e_j_e;
        let t = cd_m_c.translation.vector;
        let tu = theta_u(&cd_m_c.rotation.to_rotation_matrix());
        let error = Vector6::new(t.x, t.y, t.z, tu.x, tu.y, tu.z);
        let pinv = DMatrix::from_column_slice(6, 6, jacobian.as_slice()).pseudo_inverse(1e-12).expect("pinv");
        let hand = -lambda * pinv * DVector::from_column_slice(error.as_slice());
        for i in 0..6 {
            let scale = 1.0f64.max(hand[i].abs());
            assert!((visp[i] - hand[i]).abs() < 1e-12 * scale, "joint {i}: ViSP {} vs hand {}", visp[i], hand[i]);
        }
        let task_error = servo.task_error().expect("error");
        for i in 0..6 {
            assert!((task_error[i] - error[i]).abs() < 1e-12);
        }
        let task_jacobian = servo.task_jacobian().expect("jacobian");
        for i in 0..6 {
            for j in 0..6 {
                assert!((task_jacobian[(i, j)] - jacobian[(i, j)]).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn stacked_points_extend_the_task() {
    let robot = Afma6::new().expect("Afma6");
    let q = Vector6::new(0.1, 0.0, 0.1, 0.2, 1.0, 0.1);
    let mut servo = Servo::new_pbvs(ServoInteraction::Current, 2).expect("servo");
    assert_eq!(servo.rows(), 10);
    servo.set_robot(&robot.c_v_e().expect("cVe"), &robot.e_j_e(&q).expect("eJe")).expect("robot");
    servo.set_pbvs(&pose_from_vector(&[0.1, 0.0, 0.0, 0.0, 0.0, 0.2])).expect("pbvs");
    servo.set_point(0, &[0.1, 0.2, 1.0].into(), &[0.0, 0.1, 0.9].into()).expect("point 0");
    servo.set_point(1, &[-0.1, 0.0, 1.2].into(), &[0.0, 0.0, 1.0].into()).expect("point 1");
    assert!(servo.set_point(2, &[0.0, 0.0, 1.0].into(), &[0.0, 0.0, 1.0].into()).is_err());
    let v = servo.compute().expect("control law");
    assert!(v.iter().all(|x| x.is_finite()));
    let error = servo.task_error().expect("error");
    assert_eq!(error.len(), 10);
    assert!((error[6] - 0.1).abs() < 1e-12 && (error[7] - 0.1).abs() < 1e-12);
    // Point rows: the classical interaction matrix at (x, y, Z) = (0.1, 0.2, 1), times cVe eJe.
    let jacobian = servo.task_jacobian().expect("jacobian");
    let (x, y, z) = (0.1, 0.2, 1.0);
    let l = nalgebra::SMatrix::<f64, 2, 6>::from_row_slice(&[
        -1.0 / z,
        0.0,
        x / z,
        x * y,
        -(1.0 + x * x),
        y,
        0.0,
        -1.0 / z,
        y / z,
        1.0 + y * y,
        -x * y,
        -x,
    ]);
    let expected = l * robot.c_v_e().expect("cVe") * robot.e_j_e(&q).expect("eJe");
    for j in 0..6 {
        assert!((jacobian[(6, j)] - expected[(0, j)]).abs() < 1e-12);
        assert!((jacobian[(7, j)] - expected[(1, j)]).abs() < 1e-12);
    }
}

#[test]
fn joint_limit_avoidance_runs_after_compute() {
    let robot = Afma6::new().expect("Afma6");
    let q = Vector6::new(0.65, 0.0, 0.1, 0.2, 1.0, 0.1);
    let (q_min, q_max) = robot.joint_limits().expect("limits");
    let mut servo = Servo::new_pbvs(ServoInteraction::Current, 0).expect("servo");
    servo.set_robot(&robot.c_v_e().expect("cVe"), &robot.e_j_e(&q).expect("eJe")).expect("robot");
    servo.set_pbvs(&pose_from_vector(&[0.1, 0.0, 0.0, 0.0, 0.0, 0.2])).expect("pbvs");
    let before = servo.joint_limit_avoidance(&q, &Vector6::zeros(), &q_min, &q_max, 0.1, 0.3, 0.7);
    assert!(before.is_err(), "avoidance needs a computed law");
    let q_dot = servo.compute().expect("law");
    let secondary = servo.joint_limit_avoidance(&q, &q_dot, &q_min, &q_max, 0.1, 0.3, 0.7).expect("avoidance");
    // A full-rank 6-DOF task leaves no free DOF: the projected secondary task is null.
    assert!(secondary.norm() < 1e-9, "{secondary}");
}

#[test]
fn adaptive_gain_matches_eq_50() {
    let (at_zero, at_infinity, slope) = (1.0, 0.1, 0.5);
    for norm in [0.0, 1.0, 5.0] {
        let visp = adaptive_gain_value(at_zero, at_infinity, slope, norm).expect("gain");
        let eq50 = (at_zero - at_infinity) * (-slope / (at_zero - at_infinity) * norm).exp() + at_infinity;
        assert!((visp - eq50).abs() < 1e-14, "at {norm}: ViSP {visp} vs eq 50 {eq50}");
    }
    assert!((adaptive_gain_value(1.0, 0.1, 0.5, 0.0).expect("gain") - 1.0).abs() < 1e-15);
}
