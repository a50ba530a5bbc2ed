//! §V's events as checks with margins, measured on the four cases of one world: what the paper
//! says happens in each case, each decided by a measured quantity against a stated margin, so
//! that an event a centimetre removes shows as one that does not hold.
//!
//! | case | event (§V) | decided by |
//! |---|---|---|
//! | 0 | the object leaves the eye-in-hand view "after few iterations" | left within [`EARLY_ITERATIONS`] |
//! | 1 | the object stays in view and the run converges | no node outside, converged |
//! | 1 | the camera "moves away from the object to keep it in the FoV" | [`BACK_AWAY_M`] beyond its start and goal distances |
//! | 1 | the landmark leaves the eye-to-hand view | a third of the dots [`LANDMARK_EXIT_PX`] outside |
//! | 2 | both views held, converges | no node, no dot outside, converged |
//! | 2 | joint 2 passes its experiment limit | by [`JOINT_PASS_M`] |
//! | 2 | … because the landmark is held | case 1 keeps q2 [`JOINT_PASS_M`] inside |
//! | 2 | … while the two views compete | both views' weights ≥ [`WEIGHT_UP`] as it passes |
//! | 3 | every constraint held, converges | |
//! | 3 | the crux: joint weights (eq 43) while both views' weights are up | one iteration with all three |
//! | 3 | λ (eq 50) "reduced by 10 at this time", then recovers | falls by [`LAMBDA_FALL`], back to [`LAMBDA_RECOVERY`] of it |
//! | 3 | eye-in-hand weights reach 20 | peak ≥ [`PEAK_WEIGHT`] |
//! | 3 | a second, smaller visibility peak later (≈ 600 of ≈ 1000) | in the second half, below half of it before and after |
//! | 3 | the run is long, the crux early (≈ 240 of ≈ 1000) | ≥ [`MIN_ITERATIONS`], crux in [`CRUX_SHARE`] |

use super::run::CaseRun;
use crate::world::robot::JointLimits;

/// Case 0's object must leave the view within this many iterations (5 s at 30 Hz).
pub const EARLY_ITERATIONS: usize = 150;
/// Case 1's camera must move this much farther from the object than it is at the start and at
/// the goal (so that the straight path alone cannot account for it), metres.
pub const BACK_AWAY_M: f64 = 0.02;
/// A third of the landmark's dots must be this far outside the eye-to-hand image, pixels.
pub const LANDMARK_EXIT_PX: f64 = 10.0;
/// Case 2's q2 passes its limit by this much, and case 1's stays this much inside, metres.
pub const JOINT_PASS_M: f64 = 0.01;
/// A view's weights are "up" at or above this largest weight.
pub const WEIGHT_UP: f64 = 1.0;
/// λ at the crux at most its value before the crux divided by this.
pub const LAMBDA_FALL: f64 = 5.0;
/// λ after the crux back to at least this share of its value before: eq 50 returns to λ0 only
/// when no feature is active, and a node left in its band at the goal keeps it a little lower.
pub const LAMBDA_RECOVERY: f64 = 0.8;
/// Case 3's eye-in-hand weights peak at least this high (the paper: 20).
pub const PEAK_WEIGHT: f64 = 10.0;
/// Case 3 runs at least this many iterations.
pub const MIN_ITERATIONS: usize = 300;
/// The crux falls within this share of case 3's run.
pub const CRUX_SHARE: (f64, f64) = (0.15, 0.40);

/// Joint 2 (1-based in the paper), horizontal in the eye-to-hand view.
const Q2: usize = 1;

/// One event of one case: whether it held on this world, by how much, and what decided it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EventCheck {
    pub case: u8,
    /// A short identifier (`case2_q2_pass`), stable across versions: a CSV column.
    pub id: &'static str,
    /// `margin >= 0`.
    pub holds: bool,
    /// Signed, in units of the event's own threshold: 0 on the threshold, 1 a whole threshold
    /// beyond it, negative when the event does not hold (clipped to [−5, 1], −5 when what
    /// decides it was not measured).
    pub margin: f64,
    /// The measured quantity, in words with its unit.
    pub measured: String,
}

/// The largest weight of group `name` at each command (empty when the run has no such group).
fn peak_series(run: &CaseRun, name: &str) -> Vec<f64> {
    run.history
        .weights
        .get(name)
        .map(|rows| rows.iter().map(|w| w.iter().copied().fold(0.0, f64::max)).collect())
        .unwrap_or_default()
}

fn at(series: &[f64], k: usize) -> f64 {
    series.get(k).copied().unwrap_or(0.0)
}

/// The margin of what was not measured (a case that did not run, an event that never came).
pub const UNMEASURED: f64 = -5.0;

/// `value` beyond `threshold` (above it when `above`), in units of `scale`, clipped to
/// [[`UNMEASURED`], 1].
fn beyond(value: f64, threshold: f64, scale: f64, above: bool) -> f64 {
    let d = if above { value - threshold } else { threshold - value };
    let m = d / scale;
    if m.is_nan() {
        UNMEASURED
    } else {
        m.clamp(UNMEASURED, 1.0)
    }
}

/// The checks of every event of §V on the runs of cases 0–3 of one world (`None`: the case did
/// not run, its events fail). `limits` are the experiment's joint limits, `goal_distance_m` the
/// camera's distance to the object at the desired pose.
pub fn check_events(runs: [Option<&CaseRun>; 4], limits: &JointLimits, goal_distance_m: f64) -> Vec<EventCheck> {
    let mut checks = Vec::new();
    let mut push = |case: u8, id: &'static str, margin: f64, measured: String| {
        checks.push(EventCheck { case, id, holds: margin >= 0.0, margin, measured });
    };
    let missing = || "the case did not run".to_owned();

    match runs[0] {
        Some(r) => {
            let left = r.facts.object_left_view_at.or(r.facts.object_lost_at);
            let margin =
                left.map_or(UNMEASURED, |k| beyond(k as f64, EARLY_ITERATIONS as f64, EARLY_ITERATIONS as f64, false));
            push(0, "case0_object_leaves_early", margin, left.map_or("never left".into(), |k| format!("left at {k}")));
        }
        None => push(0, "case0_object_leaves_early", UNMEASURED, missing()),
    }

    match runs[1] {
        Some(r) => {
            let f = &r.facts;
            let node = f.eye_in_hand_min_margin_px;
            let held = if f.converged { beyond(node, 0.0, VIEW_MARGIN_PX, true) } else { UNMEASURED };
            push(1, "case1_object_held", held, format!("converged {}, node margin {node:.1} px", f.converged));
            let farthest = f.object_distance_start_m.unwrap_or(f64::INFINITY).max(goal_distance_m);
            let growth = f.object_distance_max_m - farthest;
            push(
                1,
                "case1_backs_away",
                beyond(growth, BACK_AWAY_M, BACK_AWAY_M, true),
                format!("{:+.1} mm beyond the start and goal distances", 1e3 * growth),
            );
            let third = f.eye_to_hand_third_min_margin_px;
            push(
                1,
                "case1_landmark_leaves",
                beyond(third, -LANDMARK_EXIT_PX, LANDMARK_EXIT_PX, false),
                format!("a third of the dots at {third:.1} px"),
            );
        }
        None => {
            for id in ["case1_object_held", "case1_backs_away", "case1_landmark_leaves"] {
                push(1, id, UNMEASURED, missing());
            }
        }
    }

    match runs[2] {
        Some(r) => {
            let f = &r.facts;
            let views = f.eye_in_hand_min_margin_px.min(f.eye_to_hand_min_margin_px);
            let held = if f.converged { beyond(views, 0.0, VIEW_MARGIN_PX, true) } else { UNMEASURED };
            let measured = format!(
                "converged {}, node {:.1} px, dot {:.1} px",
                f.converged, f.eye_in_hand_min_margin_px, f.eye_to_hand_min_margin_px
            );
            push(2, "case2_views_held", held, measured);
            let pass = f.joint_min_margins[Q2];
            push(
                2,
                "case2_q2_pass",
                beyond(pass, -JOINT_PASS_M, JOINT_PASS_M, false),
                format!("q2 margin {:.1} mm", 1e3 * pass),
            );
            let case1 = runs[1].map(|r1| r1.facts.joint_min_margins[Q2]);
            push(
                2,
                "case2_pass_caused_by_landmark",
                case1.map_or(UNMEASURED, |m| beyond(m, JOINT_PASS_M, JOINT_PASS_M, true)),
                case1.map_or(missing(), |m| format!("case 1's q2 margin {:.1} mm", 1e3 * m)),
            );
            // The first iteration past the limit and the two commands before it (the command of
            // iteration k moves the joints of k + 1): the weaker view's weight there.
            let first = r.history.q.iter().position(|q| q[Q2] < limits.lower[Q2] || q[Q2] > limits.upper[Q2]);
            let (eye_in_hand, eye_to_hand) = (peak_series(r, "eye_in_hand"), peak_series(r, "eye_to_hand"));
            let weaker = first.map(|k| {
                (k.saturating_sub(2)..=k).map(|j| at(&eye_in_hand, j).min(at(&eye_to_hand, j))).fold(0.0, f64::max)
            });
            let measured = first.map_or("q2 never passed".into(), |k| {
                format!("at {k}: weights {:.2} / {:.2}", at(&eye_in_hand, k), at(&eye_to_hand, k))
            });
            push(
                2,
                "case2_pass_while_views_compete",
                weaker.map_or(UNMEASURED, |w| beyond(w, WEIGHT_UP, WEIGHT_UP, true)),
                measured,
            );
        }
        None => {
            for id in
                ["case2_views_held", "case2_q2_pass", "case2_pass_caused_by_landmark", "case2_pass_while_views_compete"]
            {
                push(2, id, UNMEASURED, missing());
            }
        }
    }

    match runs[3] {
        Some(r) => case3_checks(r, &mut push),
        None => {
            for id in CASE3_IDS {
                push(3, id, UNMEASURED, missing());
            }
        }
    }
    checks
}

/// A view is held with a full margin this far inside its image, pixels.
const VIEW_MARGIN_PX: f64 = 5.0;

const CASE3_IDS: [&str; 7] = [
    "case3_all_held",
    "case3_crux",
    "case3_lambda_falls",
    "case3_eye_in_hand_peak",
    "case3_second_peak",
    "case3_long_run",
    "case3_crux_early",
];

fn case3_checks(r: &CaseRun, push: &mut impl FnMut(u8, &'static str, f64, String)) {
    let f = &r.facts;
    let views = f.eye_in_hand_min_margin_px.min(f.eye_to_hand_min_margin_px);
    let held = if f.constraints_held && f.converged {
        beyond(views, 0.0, VIEW_MARGIN_PX, true).min(beyond(f.joint_min_margin, 0.0, JOINT_PASS_M, true))
    } else {
        UNMEASURED
    };
    push(
        3,
        CASE3_IDS[0],
        held,
        format!(
            "held {}, converged {}, node {:.1} px, dot {:.1} px, joint {:.1} mm",
            f.constraints_held,
            f.converged,
            f.eye_in_hand_min_margin_px,
            f.eye_to_hand_min_margin_px,
            1e3 * f.joint_min_margin
        ),
    );
    let (eye_in_hand, eye_to_hand, joints) =
        (peak_series(r, "eye_in_hand"), peak_series(r, "eye_to_hand"), peak_series(r, "joints"));
    let lambda = &r.history.lambda;
    let n = lambda.len();
    // The crux: joint weights on while both views' weights are up; its margin is the weaker
    // view's weight above WEIGHT_UP at the best such iteration.
    let both = |k: usize| at(&eye_in_hand, k).min(at(&eye_to_hand, k));
    let crux: Vec<usize> = (0..n).filter(|&k| at(&joints, k) > 0.0 && both(k) > WEIGHT_UP).collect();
    let strongest = (0..n).filter(|&k| at(&joints, k) > 0.0).map(both).fold(0.0, f64::max);
    push(
        3,
        CASE3_IDS[1],
        if crux.is_empty() {
            beyond(strongest, WEIGHT_UP, WEIGHT_UP, true).min(-1e-9)
        } else {
            beyond(strongest, WEIGHT_UP, WEIGHT_UP, true)
        },
        format!("{} iterations, both views up to {strongest:.2} with joint weights", crux.len()),
    );
    // λ at the crux against λ before it; recovered when it comes back to LAMBDA_RECOVERY of it.
    let lowest = crux.iter().copied().min_by(|&a, &b| lambda[a].total_cmp(&lambda[b]));
    match (crux.first(), crux.last(), lowest) {
        (Some(&start), Some(&end), Some(k)) => {
            let before = lambda[..start].iter().copied().fold(0.0, f64::max).max(lambda[start]);
            let after = lambda[end..].iter().copied().fold(0.0, f64::max);
            let fall = before / lambda[k];
            let margin = beyond(fall, LAMBDA_FALL, LAMBDA_FALL, true).min(beyond(
                after,
                LAMBDA_RECOVERY * before,
                LAMBDA_RECOVERY * before,
                true,
            ));
            push(
                3,
                CASE3_IDS[2],
                margin,
                format!("λ {before:.3} → {:.3} (÷{fall:.1}) at {k}, then {after:.3}", lambda[k]),
            );
        }
        _ => push(3, CASE3_IDS[2], UNMEASURED, "no crux".into()),
    }
    let peak = eye_in_hand.iter().copied().fold(0.0, f64::max);
    push(3, CASE3_IDS[3], beyond(peak, PEAK_WEIGHT, PEAK_WEIGHT, true), format!("peak {peak:.2}"));
    // The visibility weights (both views) over the run: the largest peak of the second half
    // below the first half's, with a dip between them below half of it.
    let visibility: Vec<f64> = (0..n).map(|k| at(&eye_in_hand, k).max(at(&eye_to_hand, k))).collect();
    let half = n / 2;
    let argmax = |range: std::ops::Range<usize>| {
        range.clone().max_by(|&a, &b| visibility[a].total_cmp(&visibility[b])).unwrap_or(range.start)
    };
    let (first, second) = (argmax(0..half), argmax(half..n));
    let (p1, p2) = (at(&visibility, first), at(&visibility, second));
    let dip = (first..second).map(|k| visibility[k]).fold(f64::INFINITY, f64::min);
    // A peak falls again: weights still up at the goal are not one.
    let fall = visibility[second..].iter().copied().fold(f64::INFINITY, f64::min);
    let later = if n > 1 {
        let below_half = |v: f64| beyond(v, 0.5 * p2, 0.5 * p2.max(WEIGHT_UP), false);
        beyond(p2, WEIGHT_UP, WEIGHT_UP, true)
            .min(beyond(p2, p1, p1.max(WEIGHT_UP), false))
            .min(below_half(dip))
            .min(below_half(fall))
    } else {
        UNMEASURED
    };
    push(
        3,
        CASE3_IDS[4],
        later,
        format!("{p1:.2} at {first}, then {p2:.2} at {second} (dip {dip:.2} before, {fall:.2} after)"),
    );
    push(
        3,
        CASE3_IDS[5],
        beyond(f.iterations as f64, MIN_ITERATIONS as f64, MIN_ITERATIONS as f64, true),
        format!("{} iterations", f.iterations),
    );
    let share = lowest.map(|k| k as f64 / f.iterations.max(1) as f64);
    let half_width = 0.5 * (CRUX_SHARE.1 - CRUX_SHARE.0);
    let centre = 0.5 * (CRUX_SHARE.0 + CRUX_SHARE.1);
    push(
        3,
        CASE3_IDS[6],
        share.map_or(UNMEASURED, |s| beyond((s - centre).abs(), half_width, half_width, false)),
        share.map_or("no crux".into(), |s| format!("at {:.0} % of the run", 100.0 * s)),
    );
}
