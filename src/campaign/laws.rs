//! The laws a campaign compares, and the plant each runs on: §V-F simulates case 1 with a
//! free-flying camera; the laws that need the eye-to-hand landmark or the joints (cases 2 and 3,
//! `vpServo` + joint-limit avoidance, the velocity-damper QP) run on the gantry.

use crate::closed_loop::Method;
use crate::control::weights::AdaptiveGain;
use crate::control::Gain;
use crate::tasks::Case;

/// What moves the camera.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantKind {
    FreeFlying,
    Gantry,
}

/// Every law of `cservo compare`, in table order.
pub const ALL: [Method; 8] = [
    Method::Weighted(Case::Pbvs),
    Method::Weighted(Case::EyeInHandVisibility),
    Method::Weighted(Case::EyeToHandVisibility),
    Method::Weighted(Case::JointLimits),
    Method::VispPbvs,
    Method::VispPbvsJointLimits,
    Method::VispPbvsPoints,
    Method::DampedQp,
];

/// The plant a law needs: the gantry when it uses the landmark or the joints.
pub fn plant_of(method: Method) -> PlantKind {
    let case = method.features();
    if case.uses_eye_to_hand() || case.uses_joints() {
        PlantKind::Gantry
    } else {
        PlantKind::FreeFlying
    }
}

/// `all`, or names separated by commas: `case0`…`case3`, `visp_pbvs`, `visp_pbvs_joint_limits`,
/// `visp_pbvs_points`, `damped_qp`.
pub fn parse_laws(text: &str) -> Result<Vec<Method>, String> {
    if text.trim() == "all" {
        return Ok(ALL.to_vec());
    }
    let mut laws = Vec::new();
    for name in text.split(',').map(str::trim) {
        let law = ALL.iter().copied().find(|m| m.slug() == name).ok_or_else(|| {
            let names: Vec<String> = ALL.iter().map(Method::slug).collect();
            format!("`{name}`: expected all or one of {}", names.join(", "))
        })?;
        if laws.contains(&law) {
            return Err(format!("`{name}` is given twice"));
        }
        laws.push(law);
    }
    Ok(laws)
}

/// `--gain`: a constant λ, or eq 50's triple λ0,λ∞,λ'0.
pub fn parse_gain(text: &str) -> Result<Gain, String> {
    let numbers: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>().ok().filter(|v| v.is_finite() && *v > 0.0))
        .collect::<Option<_>>()
        .ok_or_else(|| format!("`{text}`: expected positive numbers: λ, or λ0,λ∞,λ'0"))?;
    match numbers.as_slice() {
        [lambda] if *lambda <= 100.0 => Ok(Gain::Constant(*lambda)),
        [at_zero, at_infinity, slope_at_zero] if at_zero > at_infinity && *at_zero <= 100.0 => {
            Ok(Gain::Adaptive(AdaptiveGain {
                at_zero: *at_zero,
                at_infinity: *at_infinity,
                slope_at_zero: *slope_at_zero,
            }))
        }
        [_] => Err(format!("`{text}`: a constant gain above 100 is not a servo gain")),
        [_, _, _] => Err(format!("`{text}`: eq 50 needs λ0 > λ∞ and λ0 ≤ 100")),
        _ => Err(format!("`{text}`: expected λ, or λ0,λ∞,λ'0")),
    }
}

/// The gain as `summary.json` states it, in the order `--gain` takes it (1/s): `[λ]`, or
/// `[λ0, λ∞, λ'0]` for eq 50.
pub fn gain_numbers(gain: &Gain) -> Vec<f64> {
    match gain {
        Gain::Constant(lambda) => vec![*lambda],
        Gain::Adaptive(a) => vec![a.at_zero, a.at_infinity, a.slope_at_zero],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laws_and_gains_parse() {
        assert_eq!(parse_laws("all").map(|l| l.len()), Ok(8));
        assert_eq!(
            parse_laws("case1, damped_qp"),
            Ok(vec![Method::Weighted(Case::EyeInHandVisibility), Method::DampedQp])
        );
        assert!(parse_laws("case4").is_err() && parse_laws("case1,case1").is_err());
        assert_eq!(plant_of(Method::Weighted(Case::EyeInHandVisibility)), PlantKind::FreeFlying);
        assert_eq!(plant_of(Method::Weighted(Case::JointLimits)), PlantKind::Gantry);
        assert_eq!(parse_gain("0.5"), Ok(Gain::Constant(0.5)));
        assert!(matches!(parse_gain("1,0.1,0.5"), Ok(Gain::Adaptive(_))));
        assert!(parse_gain("0.1,1,0.5").is_err() && parse_gain("-1").is_err() && parse_gain("1,2").is_err());
    }
}
