//! Which share of a sweep one process runs: `--shard I/N`, or the SLURM array task.

use crate::error::{Error, Result};

/// Share `index` of `count` (0 ≤ index < count): the cases whose plan position p has
/// p mod count = index. Interleaving keeps the shares balanced when cost grows along the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This share, from 0.
    pub index: usize,
    /// How many shares.
    pub count: usize,
}

impl Shard {
    /// Every case.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parse `I/N` (I from 0).
    pub fn parse(text: &str) -> Result<Self> {
        let bad = || Error::usage("shard", format!("`{text}`: expected I/N with 0 ≤ I < N, for example 0/4"));
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The share a SLURM array task runs, from its environment, or `None` outside an array job.
    ///
    /// Task ids run from `SLURM_ARRAY_TASK_MIN` (0 or 1 or anything) in steps of
    /// `SLURM_ARRAY_TASK_STEP`, and `SLURM_ARRAY_TASK_COUNT` says how many there are, so the
    /// share is (id − min) / step. Arrays given as a list with gaps (`--array=1,4,9`) cannot be
    /// mapped this way and are refused with a message.
    pub fn from_slurm(get: impl Fn(&str) -> Option<String>) -> Result<Option<Self>> {
        let Some(id) = get("SLURM_ARRAY_TASK_ID") else { return Ok(None) };
        let num = |name: &str, default: Option<usize>| -> Result<usize> {
            match get(name) {
                Some(v) => v.trim().parse().map_err(|_| {
                    Error::usage(name, format!("`{v}` is not a whole number (set by SLURM for array jobs)"))
                }),
                None => default.ok_or_else(|| {
                    Error::usage(name, "SLURM_ARRAY_TASK_ID is set but this is not: is this an array job?")
                }),
            }
        };
        let id: usize = id
            .trim()
            .parse()
            .map_err(|_| Error::usage("SLURM_ARRAY_TASK_ID", format!("`{id}` is not a whole number")))?;
        let count = num("SLURM_ARRAY_TASK_COUNT", None)?;
        let min = num("SLURM_ARRAY_TASK_MIN", Some(0))?;
        let step = num("SLURM_ARRAY_TASK_STEP", Some(1))?.max(1);
        let offset = id.checked_sub(min).filter(|o| o % step == 0).map(|o| o / step);
        match offset {
            Some(index) if index < count && count > 0 => Ok(Some(Shard { index, count })),
            _ => Err(Error::usage(
                "SLURM_ARRAY_TASK_ID",
                format!(
                    "task {id} (min {min}, step {step}, count {count}) does not map to a share: \
                     submit the array as a range such as --array=0-{}",
                    count.saturating_sub(1)
                ),
            )),
        }
    }

    /// Whether the case at plan position `position` is in this share.
    pub fn owns(&self, position: usize) -> bool {
        position % self.count == self.index
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn env(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let m: HashMap<String, String> = pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        move |k| m.get(k).cloned()
    }

    #[test]
    fn parses_and_rejects() {
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2"] {
            assert!(Shard::parse(bad).unwrap_err().is_bad_input(), "{bad}");
        }
    }

    #[test]
    fn slurm_arrays_from_zero_from_one_and_with_steps() {
        let zero = env(&[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
        ]);
        assert_eq!(Shard::from_slurm(zero).unwrap(), Some(Shard { index: 2, count: 3 }));
        let one = env(&[
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ]);
        assert_eq!(Shard::from_slurm(one).unwrap(), Some(Shard { index: 0, count: 3 }));
        let step = env(&[
            ("SLURM_ARRAY_TASK_ID", "14"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_MIN", "10"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ]);
        assert_eq!(Shard::from_slurm(step).unwrap(), Some(Shard { index: 2, count: 4 }));
        assert_eq!(Shard::from_slurm(env(&[])).unwrap(), None);
        let gap = env(&[
            ("SLURM_ARRAY_TASK_ID", "9"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
        ]);
        assert!(Shard::from_slurm(gap).unwrap_err().is_bad_input());
    }

    #[test]
    fn shares_cover_every_position_once() {
        let n = 3;
        for p in 0..20 {
            let owners = (0..n).filter(|&i| Shard { index: i, count: n }.owns(p)).count();
            assert_eq!(owners, 1);
        }
    }
}
