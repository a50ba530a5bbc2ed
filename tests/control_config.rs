//! Invalid controller and constraint settings are rejected with the field and value named.

use constrained_servo::control::config::{parse_controller, ConfigError, RatioConstraintConfig};
use constrained_servo::control::{Gain, Weighting};

fn rejected(text: &str, field: &str, value: &str) {
    match parse_controller(text) {
        Err(ConfigError::Invalid { field: f, value: v, .. }) => {
            assert_eq!((f.as_str(), v.as_str()), (field, value), "for {text}");
        }
        other => panic!("{text}: expected an invalid field, got {other:?}"),
    }
}

#[test]
fn bad_values_name_their_field() {
    rejected("[gain]\nadaptive = false\nconstant = -1.0", "controller.gain.constant", "-1");
    rejected("[gain]\nat_zero = 0.05", "controller.gain.at_zero", "0.05");
    rejected("[gain]\nslope_at_zero = 0.0", "controller.gain.slope_at_zero", "0");
    rejected("[progress]\ne0 = 0.5\ne1 = 0.2", "controller.progress.e1", "0.2");
    rejected("[escape]\nincrease = 0.9", "controller.escape.increase", "0.9");
    rejected("[escape]\ndecrease = 0.9", "controller.escape.decrease", "0.9");
    rejected("max_weight = 0.0", "controller.max_weight", "0");
}

#[test]
fn unknown_fields_and_types_are_parse_errors_naming_the_key() {
    let Err(ConfigError::Parse(message)) = parse_controller("gian = 1.0") else { panic!("accepted a typo") };
    assert!(message.contains("gian"), "{message}");
    let Err(ConfigError::Parse(message)) = parse_controller("interaction = \"sideways\"") else { panic!() };
    assert!(message.contains("sideways"), "{message}");
}

#[test]
fn valid_text_gives_the_settings() {
    let s = parse_controller("interaction = \"mean\"\n[gain]\nadaptive = false\nconstant = 0.5").unwrap();
    assert_eq!(s.gain, Gain::Constant(0.5));
}

#[test]
fn ratio_constraints_are_checked() {
    let ok = RatioConstraintConfig { rho: 0.1, rho_a: Some(0.05), weighting: Weighting::Minimal };
    let limits = ok.limits("joints", &[(-1.0, 1.0)]).unwrap();
    assert!((limits[0].safe_lower + 0.8).abs() < 1e-12 && (limits[0].activation_upper - 0.9).abs() < 1e-12);
    let err = |c: RatioConstraintConfig, bounds: &[(f64, f64)]| match c.limits("joints", bounds) {
        Err(ConfigError::Invalid { field, value, .. }) => (field, value),
        other => panic!("{other:?}"),
    };
    assert_eq!(err(RatioConstraintConfig { rho: 0.6, ..ok }, &[(0.0, 1.0)]), ("joints.rho".into(), "0.6".into()));
    assert_eq!(
        err(RatioConstraintConfig { rho_a: Some(0.2), ..ok }, &[(0.0, 1.0)]),
        ("joints.rho_a".into(), "0.2".into())
    );
    assert_eq!(
        err(RatioConstraintConfig { rho_a: None, ..ok }, &[(0.0, 1.0)]),
        ("joints.rho_a".into(), "missing".into())
    );
    assert_eq!(err(ok, &[(0.0, 1.0), (2.0, 1.0)]), ("joints.bounds[1]".into(), "[2, 1]".into()));
}
