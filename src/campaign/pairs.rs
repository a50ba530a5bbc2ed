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

    /// The shard Slurm gives this array task: `SLURM_ARRAY_TASK_ID` (minus `SLURM_ARRAY_TASK_MIN`
    /// when set) of `SLURM_ARRAY_TASK_COUNT`; `None` outside an array job.
    pub fn from_slurm(var: impl Fn(&str) -> Option<String>) -> Result<Option<Self>, String> {
        let (Some(id), Some(count)) = (var("SLURM_ARRAY_TASK_ID"), var("SLURM_ARRAY_TASK_COUNT")) else {
            return Ok(None);
        };
        let number =
            |name: &str, s: &str| s.trim().parse::<usize>().map_err(|_| format!("{name}=`{s}` is not a count"));
        let id = number("SLURM_ARRAY_TASK_ID", &id)?;
        let min = match var("SLURM_ARRAY_TASK_MIN") {
            Some(min) => number("SLURM_ARRAY_TASK_MIN", &min)?,
            None => 0,
        };
        let index = id
            .checked_sub(min)
            .ok_or_else(|| format!("SLURM_ARRAY_TASK_ID {id} is below SLURM_ARRAY_TASK_MIN {min}"))?;
        Shard::parse(&format!("{index}/{}", number("SLURM_ARRAY_TASK_COUNT", &count)?)).map(Some)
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
    }
}
