/// How the C^∞ steps of eq 44 and eq 49 read their band.
///
/// Both have the form ½(1 + tanh(1/(w − x) − 1/x)) for x from 0 to w across the band
/// (eq 44: x = s − s^s, w = s^a − s^s; eq 49: x = ‖e_t‖ − e0, w = e1 − e0). Taken in the
/// feature's own unit, the shape depends on the unit: on a band of a few centimetres in metres
/// the terms are in the hundreds and tanh switches in a sliver, a step, where §III-C3 and Fig. 3
/// describe a weight that "smoothly increases", "as progressively as possible". The paper's own
/// example (§III-C4: d^a = 1, d^s = 3) has a band 2 units wide, where the formula draws Fig. 3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum BandReading {
    /// The band scaled to the width of §III-C4's example (2) before the formula: Fig. 3's
    /// smooth curve whatever the unit (this project's reading of the paper, its default).
    #[default]
    Normalised,
    /// The formula on the values in their own unit (pixels, metres, radians).
    Literal,
}

/// The width of the band of §III-C4's example (d^s − d^a = 3 − 1), where both readings agree.
pub const EXAMPLE_BAND_WIDTH: f64 = 2.0;

/// The sigmoid of eq 44 and eq 49 at `x` in a band of width `w` (0 at x = 0, 1 at x = w,
/// ½ in the middle), read as `reading` says.
pub fn band_sigmoid(x: f64, w: f64, reading: BandReading) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= w {
        return 1.0;
    }
    let (x, w) = match reading {
        BandReading::Normalised => (EXAMPLE_BAND_WIDTH * x / w, EXAMPLE_BAND_WIDTH),
        BandReading::Literal => (x, w),
    };
    0.5 * (1.0 + (1.0 / (w - x) - 1.0 / x).tanh())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_readings_agree_on_the_example_band() {
        for x in [0.1, 0.5, 1.0, 1.3, 1.9] {
            let n = band_sigmoid(x, 2.0, BandReading::Normalised);
            let l = band_sigmoid(x, 2.0, BandReading::Literal);
            assert!((n - l).abs() < 1e-15, "x = {x}: {n} vs {l}");
        }
        assert_eq!(band_sigmoid(1.0, 2.0, BandReading::Literal), 0.5);
    }

    #[test]
    fn literal_is_a_step_on_a_band_of_centimetres_normalised_is_not() {
        // A 3 cm band in metres: a quarter of the way in, literal μ is ~0, normalised ~0.07.
        let w = 0.03;
        assert!(band_sigmoid(0.25 * w, w, BandReading::Literal) < 1e-100);
        let quarter = band_sigmoid(0.25 * w, w, BandReading::Normalised);
        assert!((0.01..0.2).contains(&quarter), "{quarter}");
        // Normalised: the same curve in any unit.
        let in_mm = band_sigmoid(0.25 * 30.0, 30.0, BandReading::Normalised);
        assert!((quarter - in_mm).abs() < 1e-12);
        assert!(band_sigmoid(0.0, w, BandReading::Normalised) == 0.0);
        assert!(band_sigmoid(w, w, BandReading::Normalised) == 1.0);
    }
}
