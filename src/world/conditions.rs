//! Harder conditions applied over a scenario from the command line: the paper's rough
//! calibration (§V: "1 cm and 2° error on cMo2 and fMc2") and image noise, without a second
//! copy of the world file.

use crate::input::readable;
use crate::world::scenario::{in_calibration_range, Scenario, ScenarioError, NOISE_SIGMA_RANGE};

/// Size of a calibration error: translation in millimetres, rotation in degrees.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CalibrationErrorSize {
    pub translation_mm: f64,
    pub rotation_deg: f64,
}

impl std::str::FromStr for CalibrationErrorSize {
    type Err = String;

    /// `MM,DEG`, e.g. `10,2`, at most 1000 mm and 180°.
    fn from_str(text: &str) -> Result<Self, String> {
        let parts: Vec<&str> = text.split(',').map(str::trim).collect();
        let [mm, deg] = parts.as_slice() else {
            return Err(format!("`{text}`: expected MM,DEG (e.g. 10,2)"));
        };
        let number = |s: &str, what: &str| -> Result<f64, String> {
            s.parse::<f64>().ok().filter(|v| v.is_finite() && *v >= 0.0).ok_or_else(|| {
                format!(
                    "`{}`: {what} `{}` is not a non-negative number",
                    crate::input::shorten(text),
                    crate::input::shorten(s)
                )
            })
        };
        let size =
            CalibrationErrorSize { translation_mm: number(mm, "millimetres")?, rotation_deg: number(deg, "degrees")? };
        in_calibration_range(size.translation_mm, size.rotation_deg)?;
        Ok(size)
    }
}

/// `--noise SIGMA`: a standard deviation in gray levels, in [`NOISE_SIGMA_RANGE`].
pub fn parse_noise_sigma(text: &str) -> Result<f64, String> {
    let value: f64 =
        text.trim().parse().map_err(|_| format!("`{}` is not a number of gray levels", crate::input::shorten(text)))?;
    if value.is_finite() && NOISE_SIGMA_RANGE.contains(&value) {
        Ok(value)
    } else {
        Err(format!(
            "{} is outside the allowed range [{}, {}] gray levels",
            readable(value),
            NOISE_SIGMA_RANGE.start(),
            NOISE_SIGMA_RANGE.end()
        ))
    }
}

/// What to change in a scenario; `None` keeps the file's value.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Conditions {
    /// Rescales the scenario's calibration errors of cMo2 and fMc2 to this size, keeping their
    /// directions (the file says which way the calibration is wrong, this how much).
    pub calibration_error: Option<CalibrationErrorSize>,
    /// Standard deviation of the image noise, gray levels (both cameras).
    pub noise_sigma: Option<f64>,
    /// Seed of the noise.
    pub seed: Option<u64>,
}

impl Conditions {
    /// The scenario under these conditions; the error names the field that cannot take them.
    pub fn apply(&self, scenario: &Scenario, path: &str) -> Result<Scenario, ScenarioError> {
        let mut changed = scenario.clone();
        let field = |name: &str, message: String| ScenarioError::Field {
            path: path.to_owned(),
            field: name.to_owned(),
            message,
        };
        if let Some(size) = self.calibration_error {
            changed.landmark.calibration_error = rescaled(&scenario.landmark.calibration_error, size)
                .map_err(|m| field("landmark.calibration_error", m))?;
            changed.eye_to_hand.calibration_error = rescaled(&scenario.eye_to_hand.calibration_error, size)
                .map_err(|m| field("eye_to_hand.calibration_error", m))?;
        }
        if let Some(sigma) = self.noise_sigma {
            changed.render.noise_sigma = sigma;
        }
        if let Some(seed) = self.seed {
            changed.render.seed = seed;
        }
        changed.validate().map_err(|(name, message)| field(&name, message))?;
        Ok(changed)
    }
}

/// `[mm, mm, mm, deg, deg, deg]` with its translation and rotation parts scaled to `size`.
fn rescaled(error: &[f64; 6], size: CalibrationErrorSize) -> Result<[f64; 6], String> {
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let (translation, rotation) = (norm(&error[..3]), norm(&error[3..]));
    let scale = |part: f64, wanted: f64, unit: &str| {
        if wanted == 0.0 {
            Ok(0.0)
        } else if part > 0.0 {
            Ok(wanted / part)
        } else {
            Err(format!("has no {unit} part to scale to {wanted}; give it a direction in the scenario"))
        }
    };
    let t = scale(translation, size.translation_mm, "translation")?;
    let r = scale(rotation, size.rotation_deg, "rotation")?;
    Ok([error[0] * t, error[1] * t, error[2] * t, error[3] * r, error[4] * r, error[5] * r])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rescaling_keeps_the_direction_and_sets_the_size() {
        let size = CalibrationErrorSize { translation_mm: 10.0, rotation_deg: 2.0 };
        let e = rescaled(&[3.0, -4.0, 0.0, 0.0, 0.5, 0.0], size).expect("rescaled");
        assert!((e[0] - 6.0).abs() < 1e-12 && (e[1] + 8.0).abs() < 1e-12 && e[2] == 0.0);
        assert!((e[4] - 2.0).abs() < 1e-12);
        assert!(rescaled(&[0.0; 6], size).is_err());
        let none = CalibrationErrorSize { translation_mm: 0.0, rotation_deg: 0.0 };
        assert_eq!(rescaled(&[0.0; 6], none).expect("zero"), [0.0; 6]);
    }

    #[test]
    fn parses_millimetres_and_degrees() {
        let size: CalibrationErrorSize = "10, 2".parse().expect("parsed");
        assert_eq!(size, CalibrationErrorSize { translation_mm: 10.0, rotation_deg: 2.0 });
        for bad in ["10", "10,2,3", "a,2", "-1,2", "10,inf", "1e308,1e308", "1001,2", "10,181"] {
            assert!(bad.parse::<CalibrationErrorSize>().is_err(), "{bad}");
        }
    }
}
