//! This project's stop for a run that makes no progress toward its goal ([`super::Stop::Stalled`]),
//! not the paper's: without it such a run goes on to the iteration limit.
//!
//! The progress is read on the measured PBVS error c*Mc, the error the loop's convergence test
//! reads: its translation in metres and its rotation θu in radians, each divided by its
//! convergence tolerance, as one vector of norm r (r < 1 in both parts is convergence). The run
//! is stalled when, for `window` iterations in a row, r has stayed above (1 − `decrease`) times
//! its reference: the reference is r at the start, and becomes r each time r falls below
//! (1 − `decrease`) times it. A run that goes down by `decrease` of its error every `window`
//! iterations, however slowly, is never cut.
//!
//! Algorithm 1 (`control::weights::Escape`) acts on a law that is stuck: while its α is more
//! than [`ESCAPE_ACTING`] above 1, the count restarts at every iteration (the reference is the
//! error then), so the escape has all the time it takes, and `window` more iterations once α
//! has relaxed.

/// α above 1 + this: Algorithm 1 is acting (its constraint weights 1 % above the law's own).
pub const ESCAPE_ACTING: f64 = 0.01;

/// The stall criterion's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StallSettings {
    /// Iterations without progress before the run stops as stalled.
    pub window: usize,
    /// The fraction of its error the normalised error must lose to count as progress.
    pub decrease: f64,
}

impl Default for StallSettings {
    /// 600 iterations (20 s at 30 Hz) to lose 5 % of the error: on §V-F's 100 poses (every
    /// law) it cuts no run that converges without it, where 300 cut 52 of case 3's (each
    /// converging after 794 to 993 iterations).
    fn default() -> Self {
        StallSettings { window: 600, decrease: 0.05 }
    }
}

/// The count of iterations without progress over a run.
#[derive(Debug, Clone, Copy)]
pub struct StallWatch {
    settings: StallSettings,
    /// The normalised error that progress is measured from, and its iteration.
    reference: Option<(f64, usize)>,
}

impl StallWatch {
    pub fn new(settings: StallSettings) -> Self {
        StallWatch { settings, reference: None }
    }

    /// The normalised error r of a measured PBVS error (metres, radians) for the tolerances.
    pub fn normalised(error: (f64, f64), tolerances: (f64, f64)) -> f64 {
        (error.0 / tolerances.0).hypot(error.1 / tolerances.1)
    }

    /// Iteration `k` with normalised error `r`, and whether Algorithm 1 is acting; returns the
    /// reference error when the run has now made no progress for `window` iterations.
    pub fn update(&mut self, k: usize, r: f64, escaping: bool) -> Option<f64> {
        match self.reference {
            Some((reference, _)) if !escaping && r > (1.0 - self.settings.decrease) * reference => {}
            _ => self.reference = Some((r, k)),
        }
        let (reference, since) = self.reference?;
        (k - since >= self.settings.window).then_some(reference)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn first_stall(errors: impl Iterator<Item = f64>, escaping: impl Fn(usize) -> bool) -> Option<usize> {
        let mut watch = StallWatch::new(StallSettings { window: 50, decrease: 0.05 });
        errors.enumerate().find_map(|(k, r)| watch.update(k, r, escaping(k)).map(|_| k))
    }

    #[test]
    fn a_flat_error_stalls_after_the_window() {
        assert_eq!(first_stall((0..200).map(|_| 7.0), |_| false), Some(50));
    }

    #[test]
    fn a_slow_decrease_is_never_cut() {
        // 8 % lost every 50 iterations, with ±2 % wiggles every few iterations.
        let slow = (0..3000).map(|k| 1e3 * (1.0f64 - 0.08).powf(k as f64 / 50.0) * (1.0 + 0.02 * (k as f64).sin()));
        assert_eq!(first_stall(slow, |_| false), None);
        // 4 % every 50 iterations is not progress enough.
        let slower = (0..3000).map(|k| 1e3 * (1.0f64 - 0.04).powf(k as f64 / 50.0));
        assert!(first_stall(slower, |_| false).is_some());
    }

    #[test]
    fn the_window_restarts_while_the_escape_acts() {
        let flat = || (0..400).map(|_| 3.0);
        assert_eq!(first_stall(flat(), |k| k < 120), Some(169));
    }

    #[test]
    fn the_error_is_normalised_by_each_tolerance() {
        let r = StallWatch::normalised((3e-3, 4.0 * 0.1f64.to_radians()), (1e-3, 0.1f64.to_radians()));
        assert!((r - 5.0).abs() < 1e-12, "{r}");
    }
}
