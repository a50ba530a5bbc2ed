//! `campaign merge`: the shards of one campaign put together, after proving that they are what
//! their summaries say: the same campaign and poses, each row a pair of its shard's range, no
//! pair twice, no pair of a completed shard missing, the shards covering every pair once. An
//! interrupted (or failed) shard, or a missing one, is refused unless the merge is partial, and
//! then the merged summary lists the pairs with no run. Every input is read before anything is
//! written.

use super::output::{summarize_lines, write_summary, CampaignSpec, CampaignSummary};
use super::pairs::{Pairs, Shard};
use super::run::{read_rows, RUNS_HEADER};
use super::summary::parse_row;
use crate::record::{write_whole, RunEnd};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Every shard read and checked, ready to be written.
#[derive(Debug)]
pub struct MergedCampaign {
    summary: CampaignSummary,
    /// `runs.csv`'s rows in (law, i, j) order.
    lines: Vec<String>,
    poses_csv: String,
}

/// One shard's folder, read.
struct ShardFiles {
    dir: PathBuf,
    spec: CampaignSpec,
    status: RunEnd,
    pairs: (usize, usize),
    lines: Vec<String>,
    poses_csv: String,
}

fn read_shard(dir: &Path) -> Result<ShardFiles, String> {
    let path = dir.join("summary.json");
    let shown = path.display();
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{shown}: {e}"))?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("{shown}: not JSON: {e}"))?;
    let spec: CampaignSpec = serde_json::from_value(value["campaign"].clone())
        .map_err(|e| format!("{shown}: not a campaign summary: {e}"))?;
    let detail = || value["detail"].as_str().unwrap_or("no detail").to_owned();
    let status = match value["status"].as_str() {
        Some("completed") => RunEnd::Completed,
        Some("interrupted") => RunEnd::Interrupted(detail()),
        Some("failed") => RunEnd::Failed(detail()),
        _ => return Err(format!("{shown}: `status` {} is not completed, interrupted or failed", value["status"])),
    };
    let (Some(a), Some(b)) = (value["pairs_run"][0].as_u64(), value["pairs_run"][1].as_u64()) else {
        return Err(format!("{shown}: no pairs_run [first, end)"));
    };
    let (a, b) = (a as usize, b as usize);
    if a > b || b > spec.pairs {
        return Err(format!("{shown}: pairs_run [{a}, {b}) is not a range of the campaign's {} pairs", spec.pairs));
    }
    let lines = read_rows(&dir.join("runs.csv"))?;
    let poses = dir.join("poses.csv");
    let poses_csv = std::fs::read_to_string(&poses).map_err(|e| format!("{}: {e}", poses.display()))?;
    Ok(ShardFiles { dir: dir.to_path_buf(), spec, status, pairs: (a, b), lines, poses_csv })
}

/// Pair indices as half-open ranges [start, end).
fn ranges(indices: impl IntoIterator<Item = usize>) -> Vec<(usize, usize)> {
    let mut out: Vec<(usize, usize)> = Vec::new();
    for p in indices {
        match out.last_mut() {
            Some((_, end)) if *end == p => *end += 1,
            _ => out.push((p, p + 1)),
        }
    }
    out
}

/// Reads and checks `shards` (see the module doc); `partial` accepts interrupted or missing
/// shards, whose pairs with no run the summary then lists.
pub fn read_shards(shards: &[PathBuf], partial: bool) -> Result<MergedCampaign, String> {
    let read = shards.iter().map(|dir| read_shard(dir)).collect::<Result<Vec<_>, _>>()?;
    let first = read.first().ok_or("no shard given")?;
    let spec = first.spec.clone();
    let pairs = Pairs { poses: spec.poses };
    let law_index: BTreeMap<&str, usize> = spec.laws.iter().enumerate().map(|(k, l)| (l.as_str(), k)).collect();
    let mut unfinished = Vec::new();
    let mut keyed: BTreeMap<(usize, usize), String> = BTreeMap::new();
    let mut covered: Vec<(usize, usize, &Path)> = Vec::new();
    for shard in &read {
        let dir = shard.dir.display();
        if shard.spec != spec {
            return Err(format!(
                "{dir}: another campaign than {} (laws, poses, seed or settings differ)",
                first.dir.display()
            ));
        }
        if shard.poses_csv != first.poses_csv {
            return Err(format!("{dir}/poses.csv differs from {}/poses.csv: not the same poses", first.dir.display()));
        }
        let (a, b) = shard.pairs;
        let csv = shard.dir.join("runs.csv");
        let mut present = BTreeSet::new();
        for (n, line) in shard.lines.iter().enumerate() {
            let at = || format!("{} row {} (`{}`)", csv.display(), n + 1, crate::input::shorten(line));
            let row = parse_row(line).map_err(|e| format!("{}: {e}", csv.display()))?;
            let law = *law_index
                .get(row.law.as_str())
                .ok_or_else(|| format!("{}: law {} is not the campaign's", at(), row.law))?;
            let p = pairs.index(row.from, row.to).ok_or_else(|| {
                format!("{}: ({}, {}) is not a pair of the {} poses", at(), row.from, row.to, spec.poses)
            })?;
            if !(a..b).contains(&p) {
                return Err(format!(
                    "{}: pair {p} = ({}, {}) is outside the pairs [{a}, {b}) its summary claims",
                    at(),
                    row.from,
                    row.to
                ));
            }
            if !present.insert((law, p)) {
                return Err(format!(
                    "{}: the run of {} on pair ({}, {}) appears twice",
                    at(),
                    row.law,
                    row.from,
                    row.to
                ));
            }
            keyed.insert((law, p), line.clone());
        }
        let missing = (b - a) * spec.laws.len() - present.len();
        match &shard.status {
            RunEnd::Completed if missing > 0 => {
                let (law, p) = (0..spec.laws.len())
                    .flat_map(|law| (a..b).map(move |p| (law, p)))
                    .find(|key| !present.contains(key))
                    .unwrap_or((0, a));
                let (i, j) = pairs.pair(p);
                return Err(format!(
                    "{}: its summary says completed, pairs [{a}, {b}), but {missing} of its {} runs are not in runs.csv (the first: {} on pair ({i}, {j}))",
                    dir,
                    (b - a) * spec.laws.len(),
                    spec.laws[law]
                ));
            }
            // Stopped after its last run: the rows prove it whole.
            _ if missing == 0 => {}
            end => unfinished.push(format!("{dir} {} ({missing} runs missing)", end.describe())),
        }
        covered.push((a, b, &shard.dir));
    }
    covered.sort();
    let mut next = 0;
    let mut gaps = Vec::new();
    for (a, b, dir) in &covered {
        if *a < next {
            return Err(format!(
                "{} repeats pairs: it starts at pair {a}, but the shards before it end at {next} (each pair must be in one shard)",
                dir.display()
            ));
        }
        if *a > next {
            gaps.push((next, *a));
        }
        next = *b;
    }
    if next < spec.pairs {
        gaps.push((next, spec.pairs));
    }
    if !partial {
        if let Some(why) = unfinished.first() {
            return Err(format!("{why}: run it again to its end, or merge with --partial"));
        }
        if let Some((a, b)) = gaps.first() {
            return Err(format!(
                "no shard holds pairs [{a}, {b}) of the {}: a shard is missing (or merge with --partial)",
                spec.pairs
            ));
        }
    }
    let missing_pairs: BTreeMap<String, Vec<(usize, usize)>> = spec
        .laws
        .iter()
        .enumerate()
        .map(|(law, name)| (name.clone(), ranges((0..spec.pairs).filter(|&p| !keyed.contains_key(&(law, p))))))
        .filter(|(_, missing)| !missing.is_empty())
        .collect();
    let status = if missing_pairs.is_empty() {
        match unfinished.first() {
            Some(why) => RunEnd::Interrupted(why.clone()),
            None => RunEnd::Completed,
        }
    } else {
        let runs: usize = missing_pairs.values().flatten().map(|(a, b)| b - a).sum();
        let mut why = format!("merged with --partial, {runs} runs missing (missing_pairs)");
        for shard in &unfinished {
            why.push_str(&format!("; {shard}"));
        }
        for (a, b) in &gaps {
            why.push_str(&format!("; no shard holds pairs [{a}, {b})"));
        }
        RunEnd::Interrupted(why)
    };
    let lines: Vec<String> = keyed.into_values().collect();
    let summary = CampaignSummary {
        status,
        laws: summarize_lines(&spec.laws, &lines)?,
        pairs_run: (0, spec.pairs),
        shard: Shard::WHOLE,
        missing_pairs,
        campaign: spec,
    };
    Ok(MergedCampaign { summary, lines, poses_csv: first.poses_csv.clone() })
}

impl MergedCampaign {
    /// Writes `runs.csv`, `poses.csv`, `summary.json`, `campaign.md` and the histograms into
    /// `out` (readied by the caller); returns the table.
    pub fn write(&self, out: &Path) -> Result<String, String> {
        let mut text = String::from(RUNS_HEADER);
        text.push('\n');
        for line in &self.lines {
            text.push_str(line);
            text.push('\n');
        }
        write_whole(&out.join("runs.csv"), &text).map_err(|e| e.to_string())?;
        write_whole(&out.join("poses.csv"), &self.poses_csv).map_err(|e| e.to_string())?;
        write_summary(out, &self.summary, &BTreeMap::new())
    }

    pub fn summary(&self) -> &CampaignSummary {
        &self.summary
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_pairs_are_listed_as_ranges() {
        assert_eq!(ranges([0, 1, 2, 5, 7, 8]), vec![(0, 3), (5, 6), (7, 9)]);
        assert!(ranges([]).is_empty());
    }
}
