//! The ordered pairs (i, j), i ≠ j, of N poses, by index, without building them: pair p is
//! (p / (N − 1), the p mod (N − 1)-th other pose). A shard is a contiguous range of pair indices,
//! the same for every machine that asks for shard K of S.

use std::ops::Range;

/// The N(N − 1) ordered pairs of `poses` poses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pairs {
    pub poses: usize,
}

impl Pairs {
    /// How many pairs; 0 below two poses.
    pub fn count(&self) -> usize {
        self.poses.saturating_mul(self.poses.saturating_sub(1))
    }

    /// Pair `index` as (from, to).
    pub fn pair(&self, index: usize) -> (usize, usize) {
        let others = self.poses - 1;
        let from = index / others;
        let rank = index % others;
        (from, if rank >= from { rank + 1 } else { rank })
    }

    /// The index of pair (from, to), when both are poses and differ.
    pub fn index(&self, from: usize, to: usize) -> Option<usize> {
        (from < self.poses && to < self.poses && from != to)
            .then(|| from * (self.poses - 1) + if to > from { to - 1 } else { to })
    }
}

/// Shard `index` of `count` (0 ≤ index < count): which part of the pairs one process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// `K/N` with 0 ≤ K < N.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (k, n) = text.split_once('/').ok_or_else(|| format!("`{text}`: expected K/N, e.g. 0/4"))?;
        let number = |s: &str| s.trim().parse::<usize>().map_err(|_| format!("`{text}`: `{s}` is not a count"));
        let (index, count) = (number(k)?, number(n)?);
        if count == 0 || index >= count {
            return Err(format!("`{text}`: need 0 ≤ K < N (shards are numbered from 0)"));
        }
        Ok(Shard { index, count })
    }

    /// The shard Slurm gives this array task: (`SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN`)
    /// / `SLURM_ARRAY_TASK_STEP` (each when set) of `SLURM_ARRAY_TASK_COUNT`; `None` outside an
    /// array job (none of them set). Checked as `--shard` is: a variable that is not a count, a
    /// missing one, or a task outside the array is an error naming the variable.
    pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Option<Self>, String> {
        const ID: &str = "SLURM_ARRAY_TASK_ID";
        const COUNT: &str = "SLURM_ARRAY_TASK_COUNT";
        const MIN: &str = "SLURM_ARRAY_TASK_MIN";
        const MAX: &str = "SLURM_ARRAY_TASK_MAX";
        const STEP: &str = "SLURM_ARRAY_TASK_STEP";
        let number = |name: &str| -> Result<Option<usize>, String> {
            var(name)
                .map(|s| {
                    s.trim().parse::<usize>().map_err(|_| {
                        format!("{name}=`{}` is not a count (or give --shard K/N)", crate::input::shorten(&s))
                    })
                })
                .transpose()
        };
        let incomplete = |set: &str, missing: &str| {
            format!("{set} is set but {missing} is not: an incomplete Slurm array (give --shard K/N)")
        };
        let (id, count, min, max, step) = (number(ID)?, number(COUNT)?, number(MIN)?, number(MAX)?, number(STEP)?);
        let (id, count) = match (id, count) {
            (None, None) if min.is_none() && max.is_none() && step.is_none() => return Ok(None),
            (Some(id), Some(count)) => (id, count),
            (Some(_), None) => return Err(incomplete(ID, COUNT)),
            (None, _) => {
                let set = [COUNT, MIN, MAX, STEP].into_iter().find(|name| var(name).is_some()).unwrap_or(COUNT);
                return Err(incomplete(set, ID));
            }
        };
        let min = min.unwrap_or(0);
        if let Some(max) = max.filter(|&max| id > max) {
            return Err(format!("{ID}={id} is above {MAX}={max}"));
        }
        let offset = id.checked_sub(min).ok_or_else(|| format!("{ID}={id} is below {MIN}={min}"))?;
        let step = match step {
            Some(0) => return Err(format!("{STEP}=0: an array's step is at least 1")),
            Some(step) => step,
            None => 1,
        };
        if offset % step != 0 {
            return Err(format!("{ID}={id} is not {MIN}={min} plus a multiple of {STEP}={step}"));
        }
        Shard::parse(&format!("{}/{count}", offset / step))
            .map(Some)
            .map_err(|_| format!("{ID}={id} is task {} of the array, but {COUNT}={count}", offset / step))
    }

    /// This shard's pair indices out of `total`: contiguous, the shards together cover all of them.
    pub fn range(&self, total: usize) -> Range<usize> {
        let bound = |k: usize| ((total as u128 * k as u128) / self.count as u128) as usize;
        bound(self.index)..bound(self.index + 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_are_every_ordered_pair_once() {
        let pairs = Pairs { poses: 5 };
        let all: Vec<(usize, usize)> = (0..pairs.count()).map(|p| pairs.pair(p)).collect();
        let expected: Vec<(usize, usize)> =
            (0..5).flat_map(|i| (0..5).filter(move |&j| j != i).map(move |j| (i, j))).collect();
        assert_eq!(all, expected);
        for (p, &(i, j)) in all.iter().enumerate() {
            assert_eq!(pairs.index(i, j), Some(p));
        }
        assert_eq!(pairs.index(2, 2), None);
        assert_eq!(Pairs { poses: 1 }.count(), 0);
        assert_eq!(Pairs { poses: usize::MAX }.count(), usize::MAX);
    }

    #[test]
    fn shards_cover_the_pairs_once() {
        let total = 9900;
        let mut next = 0;
        for k in 0..7 {
            let range = Shard { index: k, count: 7 }.range(total);
            assert_eq!(range.start, next);
            next = range.end;
        }
        assert_eq!(next, total);
        assert!(Shard::parse("3/3").is_err() && Shard::parse("a/3").is_err() && Shard::parse("1/0").is_err());
        assert_eq!(Shard::parse("2/5"), Ok(Shard { index: 2, count: 5 }));
        let env = |vars: &'static [(&'static str, &'static str)]| {
            move |name: &str| vars.iter().find(|(k, _)| *k == name).map(|(_, v)| v.to_string())
        };
        assert_eq!(
            Shard::from_slurm(env(&[
                ("SLURM_ARRAY_TASK_ID", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_MIN", "1")
            ])),
            Ok(Some(Shard { index: 3, count: 4 }))
        );
        assert_eq!(Shard::from_slurm(env(&[])), Ok(None));
        assert_eq!(
            Shard::from_slurm(env(&[
                ("SLURM_ARRAY_TASK_ID", "7"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
                ("SLURM_ARRAY_TASK_MIN", "3"),
                ("SLURM_ARRAY_TASK_STEP", "2")
            ])),
            Ok(Some(Shard { index: 2, count: 3 }))
        );
        let refused = |vars: &'static [(&'static str, &'static str)], needle: &str| {
            let message = Shard::from_slurm(env(vars)).expect_err("refused");
            assert!(message.contains(needle), "{message}");
        };
        refused(
            &[("SLURM_ARRAY_TASK_ID", "garbage"), ("SLURM_ARRAY_TASK_COUNT", "4")],
            "SLURM_ARRAY_TASK_ID=`garbage`",
        );
        refused(&[("SLURM_ARRAY_TASK_ID", "2")], "SLURM_ARRAY_TASK_COUNT is not");
        refused(&[("SLURM_ARRAY_TASK_COUNT", "4")], "SLURM_ARRAY_TASK_ID is not");
        refused(&[("SLURM_ARRAY_TASK_ID", "4"), ("SLURM_ARRAY_TASK_COUNT", "4")], "task 4 of the array");
        refused(
            &[("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_COUNT", "4"), ("SLURM_ARRAY_TASK_MIN", "2")],
            "below",
        );
    }
}
