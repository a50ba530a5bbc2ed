//! Running a campaign: for each law in turn, every pair of the shard, servoed by a pool of
//! threads that take the pairs in index order. Each row is appended to `runs.csv` and flushed as
//! soon as its run ends (a kill loses at most the row being written); at the end, even when
//! interrupted, the file is rewritten in (law, i, j) order, so that a seed gives the same file
//! whatever the threads or the shards.

use super::pairs::{Pairs, Shard};
use super::pose_set::PoseSet;
use super::servoing::{servo, ServoingOutcome, ServoingSetup, StopReason};
use crate::closed_loop::{LoopError, Perception, PerceptionMode, PerceptionSettings};
use crate::perception::trust::{LandmarkQuality, TrackingHealth};
use crate::record::{write_whole, RowFile};
#[cfg(feature = "visp")]
use crate::visp::{handoff_after, handoff_before};
use crate::world::scenario::Scenario;
use crate::world::scene::Scene;
use std::fs::File;
use std::io::BufRead;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, RwLock};

/// One servoing of the campaign: law `law` (its index in the campaign), from pose `from` to `to`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    pub law: usize,
    pub from: usize,
    pub to: usize,
    pub outcome: ServoingOutcome,
    /// Why the run could not be made (set-up, tracker or output failure), when it failed.
    pub error: Option<String>,
}

/// How a campaign's runs are trusted: the object is lost as soon as one node leaves the image
/// (the visibility constraint is about every node); with images, the moving edges restart from
/// the tracker's own pose every 10 frames, as in the experiment.
pub fn campaign_perception(landmark: LandmarkQuality) -> PerceptionSettings {
    PerceptionSettings {
        health: TrackingHealth { max_outside_fraction: 0.0, refresh_every: 10, ..TrackingHealth::default() },
        landmark,
        #[cfg(feature = "visp")]
        hybrid: None,
        object_fusion: false,
        #[cfg(feature = "visp")]
        depth: None,
    }
}

/// What a campaign runs.
pub struct Campaign<'a> {
    pub world: (&'a Scenario, &'a Scene),
    pub poses: &'a PoseSet,
    /// One setup per law.
    pub laws: &'a [ServoingSetup],
    pub mode: PerceptionMode,
    pub perception: PerceptionSettings,
    /// The pairs this process runs: a shard, or the one pair asked for.
    pub pairs: std::ops::Range<usize>,
    pub threads: usize,
}

impl Campaign<'_> {
    /// The pair indices of shard `shard` of all the pairs.
    pub fn shard_pairs(poses: usize, shard: Shard) -> std::ops::Range<usize> {
        shard.range(Pairs { poses }.count())
    }

    /// A fresh perception for one servoing of law `law`. With the prediction, every frame
    /// restarts the moving edges from the predicted pose, so the periodic refresh is off.
    pub fn perception(&self, law: usize) -> Result<Perception, LoopError> {
        let (scenario, scene) = self.world;
        if !self.laws[law].predict_from_command {
            return Perception::new(self.mode, scenario, scene, &self.perception);
        }
        let mut settings = self.perception;
        settings.health.refresh_every = 0;
        Ok(Perception::new(self.mode, scenario, scene, &settings)?.predicting_from_command())
    }

    /// One servoing.
    pub fn run_one(&self, law: usize, pair: usize, interrupted: &dyn Fn() -> bool) -> RunRow {
        let (_, scene) = self.world;
        let (from, to) = Pairs { poses: self.poses.poses.len() }.pair(pair);
        let joints = |k: usize| self.poses.joints.as_ref().map(|q| &q[k]);
        let result = self.perception(law).and_then(|mut perception| {
            servo(
                scene,
                (&self.poses.poses[from], joints(from)),
                (&self.poses.poses[to], joints(to)),
                &self.laws[law],
                &mut perception,
                &mut [],
                interrupted,
            )
        });
        let (outcome, error) = match result {
            Ok(outcome) => (outcome, None),
            Err(e) => (ServoingOutcome::failed(), Some(e.to_string())),
        };
        RunRow { law, from, to, outcome, error }
    }

    /// Runs every law on every pair of `self.pairs`, writing `csv` as the rows come; `on_row`
    /// sees each finished row (progress); `interrupted` stops new runs and the runs under way,
    /// which are not kept. Returns the rows kept, in (law, i, j) order, and the wall time of each
    /// law (seconds).
    pub fn run(
        &self,
        csv: &Path,
        interrupted: &(dyn Fn() -> bool + Sync),
        on_row: &mut dyn FnMut(&RunRow),
    ) -> std::io::Result<(Vec<RunRow>, Vec<f64>)> {
        let mut writer = RowWriter::create(csv)?;
        let mut rows = Vec::new();
        let mut seconds = Vec::with_capacity(self.laws.len());
        for law in 0..self.laws.len() {
            let clock = std::time::Instant::now();
            let next = AtomicUsize::new(self.pairs.start);
            let (send, receive) = mpsc::channel::<RunRow>();
            // No worker starts a run before every worker is started: one that could not be
            // leaves the others to stop at once, before they allocate anything (a bounded
            // address space then ends the campaign with the error, not with a failed allocation).
            let (gate, abandoned) = (RwLock::new(()), AtomicBool::new(false));
            let written = std::thread::scope(|scope| -> std::io::Result<()> {
                let mut workers = Vec::new();
                let closed = gate.write().map_err(|_| std::io::Error::other("the workers' gate is poisoned"))?;
                for worker in 0..self.threads.max(1) {
                    let send = send.clone();
                    let (next, gate, abandoned) = (&next, &gate, &abandoned);
                    let spawned = std::thread::Builder::new().spawn_scoped(scope, move || loop {
                        drop(gate.read());
                        if abandoned.load(Ordering::Relaxed) {
                            break;
                        }
                        let pair = next.fetch_add(1, Ordering::Relaxed);
                        if pair >= self.pairs.end || interrupted() {
                            break;
                        }
                        let row = self.run_one(law, pair, interrupted);
                        // The row's strings were made here and are read by the main thread.
                        #[cfg(feature = "visp")]
                        handoff_before(next);
                        if row.outcome.stop_reason == StopReason::Interrupted || send.send(row).is_err() {
                            break;
                        }
                    });
                    match spawned {
                        Ok(handle) => workers.push(handle),
                        Err(e) => {
                            abandoned.store(true, Ordering::Relaxed);
                            drop(closed);
                            return Err(std::io::Error::other(format!(
                                "cannot start worker thread {} of {}: {e} (give fewer --threads)",
                                worker + 1,
                                self.threads
                            )));
                        }
                    }
                }
                drop(closed);
                drop(send);
                for row in receive.iter() {
                    #[cfg(feature = "visp")]
                    handoff_after(&next);
                    writer.append(&row, self.laws)?;
                    on_row(&row);
                    rows.push(row);
                }
                // Joined one by one (pthread_join), so that race detectors see the workers end
                // before the main thread reuses what they read or wrote.
                for worker in workers {
                    worker.join().map_err(|_| std::io::Error::other("a campaign worker panicked"))?;
                }
                // Dropped after the joins: the workers' last sends wrote to its wakers.
                drop(receive);
                Ok(())
            });
            written?;
            seconds.push(clock.elapsed().as_secs_f64());
            if interrupted() {
                break;
            }
        }
        rows.sort_by_key(|r| (r.law, r.from, r.to));
        writer.rewrite(&rows, self.laws)?;
        Ok((rows, seconds))
    }
}

/// `runs.csv`: the header, then one row per run (see docs/formats.md).
pub const RUNS_HEADER: &str = "law,plant,i,j,converged,stop_reason,iterations,final_translation_error_m,final_rotation_error_rad,max_weight,eye_in_hand_min_margin_px,violations_eye_in_hand,violations_eye_to_hand,violations_joints,detail";

fn row_text(row: &RunRow, laws: &[ServoingSetup]) -> String {
    let o = &row.outcome;
    let setup = &laws[row.law];
    let plant = match setup.plant {
        super::laws::PlantKind::FreeFlying => "free_flying",
        super::laws::PlantKind::Gantry => "gantry",
    };
    // Why a failed run could not be made, else how a run stopped short of converging; quoted, a
    // quote inside doubled (RFC 4180).
    let detail = row.error.as_ref().or(o.stop_detail.as_ref());
    let detail = detail.map(|d| format!("\"{}\"", d.replace('"', "\"\""))).unwrap_or_default();
    // Runs that never started (out of the gantry's reach, failed) have no errors nor margins.
    let number = |v: f64, text: String| if v.is_finite() { text } else { String::new() };
    format!(
        "{},{plant},{},{},{},{},{},{},{},{:.6},{},{},{},{},{detail}",
        setup.method.slug(),
        row.from,
        row.to,
        o.converged(),
        o.stop_reason.as_str(),
        o.iterations,
        number(o.translation_error, format!("{:.6e}", o.translation_error)),
        number(o.rotation_error, format!("{:.6e}", o.rotation_error)),
        o.max_weight,
        number(o.min_margin_px, format!("{:.3}", o.min_margin_px)),
        o.violations,
        o.eye_to_hand_violations,
        o.joint_violations,
    )
}

/// Appends rows as they come, each whole ([`RowFile`]); rewrites the file in order at the end.
struct RowWriter {
    rows: RowFile,
}

impl RowWriter {
    fn create(path: &Path) -> std::io::Result<Self> {
        Ok(RowWriter { rows: RowFile::create(path, Some(RUNS_HEADER))? })
    }

    fn append(&mut self, row: &RunRow, laws: &[ServoingSetup]) -> std::io::Result<()> {
        self.rows.append_line(&row_text(row, laws))
    }

    /// The same rows in order, written whole and renamed over the first (which is kept as it
    /// was if that fails).
    fn rewrite(self, rows: &[RunRow], laws: &[ServoingSetup]) -> std::io::Result<()> {
        let mut text = String::from(RUNS_HEADER);
        text.push('\n');
        for row in rows {
            text.push_str(&row_text(row, laws));
            text.push('\n');
        }
        write_whole(self.rows.path(), &text)
            .map_err(|e| std::io::Error::other(format!("sorting the rows by (law, i, j): {e}")))
    }
}

/// The rows of a `runs.csv` as text lines (header excluded), for merging shards.
pub fn read_rows(path: &Path) -> Result<Vec<String>, String> {
    let shown = path.display();
    let file = File::open(path).map_err(|e| format!("{shown}: {e}"))?;
    let mut lines = std::io::BufReader::new(file).lines();
    match lines.next() {
        Some(Ok(header)) if header == RUNS_HEADER => {}
        Some(Ok(header)) => return Err(format!("{shown}: not a campaign runs.csv (header `{header}`)")),
        Some(Err(e)) => return Err(format!("{shown}: {e}")),
        None => return Err(format!("{shown}: empty")),
    }
    lines.collect::<Result<Vec<String>, _>>().map_err(|e| format!("{shown}: {e}"))
}

/// The p-th percentile (0–100) of sorted values, nearest rank.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((p / 100.0) * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_by_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(percentile(&v, 50.0), 50.0);
        assert_eq!(percentile(&v, 95.0), 95.0);
        assert_eq!(percentile(&v, 100.0), 100.0);
        assert_eq!(percentile(&[3.0], 99.0), 3.0);
        assert!(percentile(&[], 50.0).is_nan());
    }
}
