//! The paper's case 3 on the 7-joint Panda with ideal perception (`examples/panda_case3.rs`):
//! PBVS alone lets a corner leave the image and joint 7 pass its experiment limit; PBVS under
//! the visibility and joint constraints converges with every signed margin positive at every
//! iteration.

#[path = "../examples/panda_case3.rs"]
#[allow(dead_code)]
mod panda_case3;

use panda_case3::{run, Scenario, Task};

#[test]
fn pbvs_alone_violates_both_constraints() {
    let scenario = Scenario::turn_and_approach().expect("scenario");
    let r = run(&scenario, Task::PbvsAlone).expect("run");
    assert!(r.min_image_margin_px < -10.0, "a corner outside the image: {} px", r.min_image_margin_px);
    assert!(r.image_left_at.is_some());
    assert!(r.min_joint_margin < -0.3, "joint past its limit by {} rad", -r.min_joint_margin);
    assert_eq!(r.joint_passed_at.map(|(_, joint)| joint), Some(7));
    assert!(r.converged, "PBVS alone reaches the goal all the same, past the limits");
}

#[test]
fn case_3_converges_with_every_constraint_held() {
    let scenario = Scenario::turn_and_approach().expect("scenario");
    let r = run(&scenario, Task::Case3).expect("run");
    assert!(r.converged, "after {} iterations: {} m, {} rad", r.iterations, r.translation_error, r.rotation_error);
    assert!(r.translation_error < 1e-3 && r.rotation_error < 0.1f64.to_radians());
    assert!(r.iterations < 400, "{} iterations", r.iterations);
    assert!(r.min_image_margin_px > 5.0, "closest corner {} px from the border", r.min_image_margin_px);
    assert!(r.min_joint_margin > 0.1, "closest joint {} rad from its limit", r.min_joint_margin);
    assert_eq!((r.image_left_at, r.joint_passed_at), (None, None));
    assert!(r.min_lambda < 0.9, "the constraints weighed: λ fell to {}", r.min_lambda);
    // The seventh degree of freedom did the work joint 7 could not: the goal reached with it
    // inside its limit, where PBVS alone ends 0.33 rad past it.
    assert!(r.q[6] > -0.2 + 0.1, "joint 7 ends at {}", r.q[6]);
}
