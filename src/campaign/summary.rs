//! The campaign's figures, per law, computed from the rows of `runs.csv` as written (so that a
//! merge of shards gives the same summary as one run, to the bit), and its table.
//!
//! The paper's metric (§V-F: "98 % converge while ensuring the visibility constraint with the
//! maximum weight being less than 20") is the share of all runs that converged with no
//! constraint of the law violated and every weight below 20; the weights of runs that did not
//! converge do not enter it.

use super::laws::parse_laws;
use super::run::percentile;
use crate::closed_loop::Method;
use crate::tasks::Case;
use serde::Serialize;
use std::collections::BTreeMap;

/// One row of `runs.csv`, read back.
#[derive(Debug, Clone, PartialEq)]
pub struct RowFacts {
    pub law: String,
    pub plant: String,
    pub from: usize,
    pub to: usize,
    pub converged: bool,
    pub stop_reason: String,
    pub iterations: usize,
    pub max_weight: f64,
    pub violations: [usize; 3],
}

/// Parses a row of `runs.csv` (see `run::RUNS_HEADER`).
pub fn parse_row(line: &str) -> Result<RowFacts, String> {
    let fields: Vec<&str> = line.splitn(15, ',').collect();
    if fields.len() < 14 {
        return Err(format!("`{line}`: {} fields, a run has 15", fields.len()));
    }
    let count = |k: usize| fields[k].parse::<usize>().map_err(|_| format!("`{line}`: field {} is not a count", k + 1));
    let max_weight = fields[9].parse::<f64>().map_err(|_| format!("`{line}`: max_weight is not a number"))?;
    Ok(RowFacts {
        law: fields[0].to_owned(),
        plant: fields[1].to_owned(),
        from: count(2)?,
        to: count(3)?,
        converged: fields[4] == "true",
        stop_reason: fields[5].to_owned(),
        iterations: count(6)?,
        max_weight,
        violations: [count(11)?, count(12)?, count(13)?],
    })
}

/// Percentiles of a run figure (nearest rank).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    pub p50: f64,
    pub p95: f64,
    pub p99: f64,
    pub max: f64,
}

impl Spread {
    fn of(mut values: Vec<f64>) -> Self {
        values.sort_by(f64::total_cmp);
        Spread {
            p50: percentile(&values, 50.0),
            p95: percentile(&values, 95.0),
            p99: percentile(&values, 99.0),
            max: values.last().copied().unwrap_or(f64::NAN),
        }
    }
}

/// The figures of one law.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LawSummary {
    pub law: String,
    pub plant: String,
    /// Servoings made (pairs out of the gantry's reach excluded).
    pub runs: usize,
    /// Runs that converged.
    pub runs_converged: usize,
    /// Runs with at least one iteration violating the constraint (truth): a node out of the
    /// eye-in-hand image, a dot out of the eye-to-hand image, a joint past its limit.
    pub runs_violating_eye_in_hand: usize,
    pub runs_violating_eye_to_hand: usize,
    pub runs_violating_joints: usize,
    /// Iterations of the converged runs.
    pub iterations_converged: Spread,
    /// Largest constraint weight of each run, over all runs.
    pub max_weight: Spread,
    /// Converged, no violation, every weight below 20: the paper's figure (§V-F), over `runs`.
    pub paper_metric: usize,
    pub paper_metric_ratio: f64,
    /// Pairs out of the gantry's reach (not servoings), counted apart.
    pub outside_workspace: usize,
    pub stop_reasons: BTreeMap<String, usize>,
}

/// The summary of the rows of each law, in the order of `laws`.
pub fn summarize(laws: &[String], rows: &[RowFacts]) -> Vec<LawSummary> {
    laws.iter()
        .map(|law| {
            let all: Vec<&RowFacts> = rows.iter().filter(|r| &r.law == law).collect();
            let outside_workspace = all.iter().filter(|r| r.stop_reason == "outside_workspace").count();
            let made: Vec<&RowFacts> = all.iter().copied().filter(|r| r.stop_reason != "outside_workspace").collect();
            let mut stop_reasons = BTreeMap::new();
            for r in &made {
                *stop_reasons.entry(r.stop_reason.clone()).or_insert(0) += 1;
            }
            let violated = |k: usize| made.iter().filter(|r| r.violations[k] > 0).count();
            let paper_metric =
                made.iter().filter(|r| r.converged && r.violations == [0, 0, 0] && r.max_weight < 20.0).count();
            let converged: Vec<&&RowFacts> = made.iter().filter(|r| r.converged).collect();
            LawSummary {
                law: law.clone(),
                plant: all.first().map_or_else(String::new, |r| r.plant.clone()),
                runs: made.len(),
                runs_converged: converged.len(),
                runs_violating_eye_in_hand: violated(0),
                runs_violating_eye_to_hand: violated(1),
                runs_violating_joints: violated(2),
                iterations_converged: Spread::of(converged.iter().map(|r| r.iterations as f64).collect()),
                max_weight: Spread::of(made.iter().map(|r| r.max_weight).collect()),
                paper_metric,
                paper_metric_ratio: if made.is_empty() { 0.0 } else { paper_metric as f64 / made.len() as f64 },
                outside_workspace,
                stop_reasons,
            }
        })
        .collect()
}

/// Whether a law (its id) weighs constraints: the weighted law of cases 1 to 3. vpServo's tasks,
/// the QP and PBVS alone (case 0) have no constraint weights: a 0 would read as a measured weight.
pub fn has_constraint_weights(law: &str) -> bool {
    matches!(parse_laws(law).as_deref(), Ok([Method::Weighted(case)]) if !matches!(case, Case::Pbvs))
}

fn percent(part: usize, whole: usize) -> String {
    if whole == 0 {
        "—".to_owned()
    } else {
        format!("{:.1} %", 100.0 * part as f64 / whole as f64)
    }
}

/// The markdown table, one row per law; `seconds` per law when known (not in the summary: it
/// is not reproducible).
pub fn table(laws: &[LawSummary], names: &BTreeMap<String, String>, seconds: &BTreeMap<String, f64>) -> String {
    let mut out = String::from(
        "| law | plant | runs | converged | runs with a violation (eye-in-hand / eye-to-hand / joints) | iterations p50 / p95 (converged) | max weight p50 / p95 / max | paper's metric (converged, no violation, weights < 20) | wall time (s) |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for l in laws {
        let gantry = l.plant == "gantry";
        let violations = if gantry {
            format!("{} / {} / {}", l.runs_violating_eye_in_hand, l.runs_violating_eye_to_hand, l.runs_violating_joints)
        } else {
            format!("{} / — / —", l.runs_violating_eye_in_hand)
        };
        let time = seconds.get(&l.law).map_or("—".to_owned(), |s| format!("{s:.1}"));
        let weighted = has_constraint_weights(&l.law);
        // Percentiles of no run (nothing converged, nothing run) are not a figure: "—", not NaN.
        let weights = if weighted && l.max_weight.max.is_finite() {
            format!("{:.2} / {:.2} / {:.2}", l.max_weight.p50, l.max_weight.p95, l.max_weight.max)
        } else {
            "—".to_owned()
        };
        let iterations = if l.iterations_converged.p50.is_finite() {
            format!("{:.0} / {:.0}", l.iterations_converged.p50, l.iterations_converged.p95)
        } else {
            "—".to_owned()
        };
        out.push_str(&format!(
            "| {} | {} | {} | {} ({}) | {} | {} | {} | {} ({}) | {} |\n",
            names.get(&l.law).unwrap_or(&l.law),
            l.plant.replace('_', "-"),
            l.runs,
            l.runs_converged,
            percent(l.runs_converged, l.runs),
            violations,
            iterations,
            weights,
            l.paper_metric,
            percent(l.paper_metric, l.runs),
            time
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_law_with_no_converged_run_shows_no_nan() {
        let row = RowFacts {
            law: "case1".into(),
            plant: "free_flying".into(),
            from: 0,
            to: 4,
            converged: false,
            stop_reason: "tracker_off".into(),
            iterations: 276,
            max_weight: 0.0,
            violations: [0, 0, 0],
        };
        let laws = summarize(&["case1".into()], &[row]);
        assert!(laws[0].iterations_converged.p50.is_nan());
        let table = table(&laws, &BTreeMap::new(), &BTreeMap::new());
        assert!(!table.contains("NaN"), "{table}");
        assert!(table.contains("| 1 | 0 (0.0 %) | 0 / — / — | — | 0.00 / 0.00 / 0.00 |"), "{table}");
    }
}
