//! Fig. 3: the injection μ of eq 44 across the band from s^s to s^a, for the two readings of
//! its band ([`BandReading`]) in the units of the experiment's bands. Normalised, every band
//! draws the same smooth curve; literal, the curve depends on the unit: a step in metres, radians
//! and normalised image coordinates, a curve flattened towards ½ in pixels.

use crate::control::weights::{band_sigmoid, BandReading};
use crate::plot::{line_chart, whole_png, Chart, PlotError, Series};
use crate::world::scenario::Scenario;
use std::path::Path;

/// Samples across each band.
const SAMPLES: usize = 401;

/// The bands drawn: a label and the band's width s^a − s^s in its unit. The joints' are case
/// 3's (ρ − ρᵃ of each range); the image's are those a minimal weighting with ρᵃ = ρ / 2 would
/// have on the eye-in-hand image, in pixels and in normalised coordinates.
pub fn bands(scenario: &Scenario, rho: f64, rho_a: f64, visibility_rho: f64) -> Vec<(String, f64)> {
    let range = |j: usize| scenario.robot.experiment_q_max[j] - scenario.robot.experiment_q_min[j];
    let (q2, q4) = ((rho - rho_a) * range(1), (rho - rho_a) * range(3));
    let camera = &scenario.eye_in_hand;
    let pixels = 0.5 * visibility_rho * f64::from(camera.width);
    vec![
        (format!("q2, metres (band {:.0} mm)", 1e3 * q2), q2),
        (format!("q4, radians (band {q4:.2} rad)"), q4),
        (format!("image x, normalised (band {:.3})", pixels / camera.px), pixels / camera.px),
        (format!("image u, pixels (band {pixels:.0} px)"), pixels),
    ]
}

/// μ over the band, x from 0 (s^s) to 1 (s^a).
fn curve(label: String, width: f64, reading: BandReading) -> Series {
    let points = (0..SAMPLES)
        .map(|k| {
            let x = k as f64 / (SAMPLES - 1) as f64;
            (x, band_sigmoid(x * width, width, reading))
        })
        .collect();
    Series::new(label, points)
}

/// Draws Fig. 3 into `path`: the normalised reading once (it is the same in every unit), the
/// literal one for each band.
pub fn draw(path: &Path, bands: &[(String, f64)]) -> Result<(), PlotError> {
    let mut series =
        vec![curve("normalised band (this project's default), any unit".into(), 1.0, BandReading::Normalised)];
    for (label, width) in bands {
        series.push(curve(format!("literal: {label}"), *width, BandReading::Literal));
    }
    let chart = Chart::new(
        "Fig. 3: injection μ (eq 44) across the band, two readings",
        "(s − s^s) / (s^a − s^s)",
        "μ",
        &series,
    );
    // Drawn into a temporary file and renamed: a reader never meets half a PNG.
    whole_png(path, |temporary| line_chart(temporary, &chart))
}
