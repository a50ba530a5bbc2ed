//! ViSP's Afma6 model: its Jacobian agrees with finite differences, its IK inverts its FK.

use constrained_servo::visp::Afma6;
use nalgebra::{Matrix6, Vector6};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_q(rng: &mut ChaCha8Rng, robot: &Afma6) -> Vector6<f64> {
    let (q_min, q_max) = robot.joint_limits().expect("limits");
    Vector6::from_fn(|i, _| rng.random_range(q_min[i] + 0.1..q_max[i] - 0.1))
}

#[test]
fn joint_limits_match_the_notes() {
    let (q_min, q_max) = Afma6::new().expect("Afma6").joint_limits().expect("limits");
    let expected_min = [-0.6501, -0.6001, -0.5001, -2.7301, -0.1001, -1.5901];
    let expected_max = [0.7001, 0.5201, 0.4601, 2.7301, 2.4801, 1.5901];
    for i in 0..6 {
        assert!((q_min[i] - expected_min[i]).abs() < 1e-9, "q_min[{i}] = {}", q_min[i]);
        assert!((q_max[i] - expected_max[i]).abs() < 1e-9, "q_max[{i}] = {}", q_max[i]);
    }
}

#[test]
fn e_j_e_agrees_with_finite_differences_of_f_m_e() {
    let robot = Afma6::new().expect("Afma6");
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let h = 1e-5;
    for _ in 0..30 {
        let q = random_q(&mut rng, &robot);
        let analytic = robot.e_j_e(&q).expect("eJe");
        let mut numeric = Matrix6::zeros();
        for j in 0..6 {
            let mut plus = q;
            let mut minus = q;
            plus[j] += h;
            minus[j] -= h;
            // Body twist of the effector, in the effector frame, from dfMe/dq_j by central
            // differences: v = Rᵀ ṫ and [ω]× = Rᵀ Ṙ.
            let at = robot.f_m_e(&q).expect("fMe").to_homogeneous();
            let derivative = (robot.f_m_e(&plus).expect("fMe").to_homogeneous()
                - robot.f_m_e(&minus).expect("fMe").to_homogeneous())
                / (2.0 * h);
            let r_t = at.fixed_view::<3, 3>(0, 0).transpose();
            let v = r_t * derivative.fixed_view::<3, 1>(0, 3);
            let w_cross = r_t * derivative.fixed_view::<3, 3>(0, 0);
            let w = nalgebra::Vector3::new(w_cross[(2, 1)], w_cross[(0, 2)], w_cross[(1, 0)]);
            numeric.fixed_view_mut::<3, 1>(0, j).copy_from(&v);
            numeric.fixed_view_mut::<3, 1>(3, j).copy_from(&w);
        }
        let gap = (analytic - numeric).abs().max();
        assert!(gap < 1e-6, "eJe differs from finite differences by {gap:e} at q = {q:?}");
    }
}

#[test]
fn inverse_kinematics_gives_back_q() {
    let robot = Afma6::new().expect("Afma6");
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for _ in 0..30 {
        let q = random_q(&mut rng, &robot);
        let f_m_c = robot.f_m_c(&q).expect("fMc");
        let guess = q + Vector6::from_fn(|_, _| rng.random_range(-0.05..0.05));
        let found = robot.inverse(&f_m_c, &guess).expect("IK").expect("a solution exists");
        assert!((found - q).abs().max() < 1e-6, "IK gave {found:?} for {q:?}");
    }
}

#[test]
fn camera_frame_is_consistent() {
    let robot = Afma6::new().expect("Afma6");
    let q = Vector6::new(0.1, -0.1, 0.2, 0.3, 0.8, -0.2);
    let f_m_c = robot.f_m_c(&q).expect("fMc");
    let via_effector = robot.f_m_e(&q).expect("fMe") * robot.e_m_c().expect("eMc");
    assert!((f_m_c.to_homogeneous() - via_effector.to_homogeneous()).abs().max() < 1e-12);
    let c_v_e = robot.c_v_e().expect("cVe");
    let expected = constrained_servo::geometry::twist_transform(&robot.e_m_c().expect("eMc").inverse());
    assert!((c_v_e - expected).abs().max() < 1e-12);
}
