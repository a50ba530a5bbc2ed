//! One control step at the experiment's size (m = 96: 6 PBVS + 24 eye-in-hand + 60 eye-to-hand
//! image coordinates + 6 joints, n = 6), weights included (generic visibility weights, minimal
//! joint weights with progress), next to ViSP's `vpServo::computeControlLaw` on 6 + 90 rows.

use constrained_servo::control::features::{eye_to_hand_point, image_point, joint_position, pbvs};
use constrained_servo::control::weights::Progress;
use constrained_servo::control::{Controller, ControllerSettings, FeatureGroup, Limits, Weighting};
use constrained_servo::geometry::{pose_from_vector, twist_transform, Pose};
use constrained_servo::visp::{Servo, ServoInteraction};
use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DMatrix, Matrix6, Point3, Vector3};
use std::hint::black_box;

struct Setup {
    cd_m_c: Pose,
    c2_m_e: Pose,
    c_w_j: DMatrix<f64>,
    e_j_e: DMatrix<f64>,
    eye_in_hand: Vec<Vector3<f64>>,
    eye_to_hand: Vec<Vector3<f64>>,
    groups: Vec<FeatureGroup>,
}

fn setup() -> Setup {
    let cd_m_c = pose_from_vector(&[0.1, -0.05, 0.2, 0.3, -0.2, 0.4]);
    let c_m_e = pose_from_vector(&[0.0, 0.02, -0.1, 0.0, 0.0, 0.3]);
    let c2_m_e = pose_from_vector(&[0.05, -0.1, 1.5, 0.2, 0.1, -0.3]);
    let e_j_e = DMatrix::from_fn(6, 6, |i, j| if i == j { 1.0 } else { 0.1 * ((i + 2 * j) % 3) as f64 });
    let c_v_e = twist_transform(&c_m_e);
    let c_w_j = DMatrix::from_column_slice(6, 6, c_v_e.as_slice()) * &e_j_e;
    // 12 object nodes, some near the image border (active visibility weights).
    let eye_in_hand: Vec<Vector3<f64>> =
        (0..12).map(|k| Vector3::new(-0.38 + 0.07 * k as f64, 0.3 - 0.05 * k as f64, 0.8 + 0.02 * k as f64)).collect();
    let landmark: Vec<Point3<f64>> =
        (0..30).map(|k| Point3::new(0.01 * (k % 6) as f64 - 0.025, 0.01 * (k / 6) as f64 - 0.02, 0.0)).collect();
    let eye_to_hand: Vec<Vector3<f64>> = landmark.iter().map(|p| image_point::project(&(c2_m_e * p).coords)).collect();
    let border = RatioBorders::new(0.05);

    let mut pbvs_group = FeatureGroup::new("pbvs", 6, 6);
    pbvs_group.value.copy_from(&pbvs::features(&cd_m_c));
    let mut eih = FeatureGroup::new("eye_in_hand", 24, 6).constrained(vec![border.limits; 24], Weighting::Generic);
    image_point::values_into(&eye_in_hand, &mut eih.value);
    let mut eth = FeatureGroup::new("eye_to_hand", 60, 6).constrained(vec![border.limits; 60], Weighting::Generic);
    image_point::values_into(&eye_to_hand, &mut eth.value);
    let joint_limits = Limits::from_ratios(-1.0, 1.0, 0.1, 0.05).unwrap();
    let mut joints =
        FeatureGroup::new("joints", 6, 6).constrained(vec![joint_limits; 6], Weighting::Minimal).with_progress();
    // Every joint in its activation band: six minimal weights per step.
    joints.value.copy_from_slice(&[0.85, -0.86, 0.84, -0.87, 0.88, -0.83]);
    joints.jacobian = joint_position::jacobian(6);
    Setup { cd_m_c, c2_m_e, c_w_j, e_j_e, eye_in_hand, eye_to_hand, groups: vec![pbvs_group, eih, eth, joints] }
}

struct RatioBorders {
    limits: Limits,
}

impl RatioBorders {
    fn new(rho: f64) -> Self {
        RatioBorders { limits: Limits::from_ratios(-0.4, 0.4, rho, 0.0).unwrap() }
    }
}

/// Our features' Jacobians (eq 6) for the setup.
fn jacobians(s: &mut Setup) {
    pbvs::jacobian_into(&pbvs::interaction(&s.cd_m_c), &s.c_w_j, &mut s.groups[0].jacobian);
    image_point::jacobian_into(&s.eye_in_hand, &s.c_w_j, &mut s.groups[1].jacobian);
    let apparent = eye_to_hand_point::apparent_twist_jacobian(&s.c2_m_e, &s.e_j_e);
    eye_to_hand_point::jacobian_into(&s.eye_to_hand, &apparent, &mut s.groups[2].jacobian);
}

fn bench(c: &mut Criterion) {
    let mut s = setup();
    jacobians(&mut s);
    let settings =
        ControllerSettings { progress: Some(Progress { e0: 0.01, e1: 0.1 }), ..ControllerSettings::default() };
    let mut controller = Controller::new(settings);
    let first = controller.step(&s.groups).unwrap();
    assert_eq!(first.groups[3].minimal.len(), 6, "the six joints must use the minimal weight");
    assert_eq!(s.groups.iter().map(|g| g.rows()).sum::<usize>(), 96);

    let mut group = c.benchmark_group("control_step_m96_n6");
    group.bench_function("ours: step", |b| b.iter(|| black_box(controller.step(black_box(&s.groups)).unwrap())));
    group.bench_function("ours: jacobians + step", |b| {
        b.iter(|| {
            jacobians(&mut s);
            black_box(controller.step(black_box(&s.groups)).unwrap())
        })
    });

    let points = 45;
    let mut servo = Servo::new_pbvs(ServoInteraction::Current, points).unwrap();
    let c_v_e = twist_transform(&pose_from_vector(&[0.0, 0.02, -0.1, 0.0, 0.0, 0.3]));
    let e_j_e = Matrix6::from_fn(|i, j| s.e_j_e[(i, j)]);
    servo.set_constant_gain(0.5).unwrap();
    servo.set_pbvs(&s.cd_m_c).unwrap();
    for (k, p) in s.eye_in_hand.iter().chain(&s.eye_to_hand).enumerate().take(points) {
        servo.set_point(k, p, &Vector3::new(0.0, 0.0, 1.0)).unwrap();
    }
    assert_eq!(servo.rows(), 96);
    group.bench_function("visp: set_robot + computeControlLaw", |b| {
        b.iter(|| {
            servo.set_robot(black_box(&c_v_e), black_box(&e_j_e)).unwrap();
            black_box(servo.compute().unwrap())
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
