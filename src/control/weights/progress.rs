use super::sigmoid::{band_sigmoid, BandReading};

/// Thresholds of the progress parameter (eq 49): constraints ignored below `e0`, full above `e1`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Progress {
    pub e0: f64,
    pub e1: f64,
}

/// eq 49: ξ(‖e_t‖), 0 when ‖e_t‖ ≤ e0, 1 when ‖e_t‖ ≥ e1, a smooth sigmoid between, its band
/// [e0, e1] read as `reading` says (eq 44's form: x = ‖e_t‖ − e0, w = e1 − e0).
pub fn progress(task_error_norm: f64, thresholds: &Progress, reading: BandReading) -> f64 {
    let Progress { e0, e1 } = *thresholds;
    band_sigmoid(task_error_norm - e0, e1 - e0, reading)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fades_between_e0_and_e1() {
        let p = Progress { e0: 0.1, e1: 0.5 };
        for reading in [BandReading::Normalised, BandReading::Literal] {
            assert_eq!(progress(0.05, &p, reading), 0.0);
            assert_eq!(progress(0.1, &p, reading), 0.0);
            assert_eq!(progress(0.6, &p, reading), 1.0);
            assert!((progress(0.3, &p, reading) - 0.5).abs() < 1e-15);
            assert!(progress(0.2, &p, reading) < progress(0.4, &p, reading));
        }
    }
}
