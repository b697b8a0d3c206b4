//! Which output times and probes each rank averages, and the rows put back in serial order.
//!
//! Conventions: times are indices into the sorted output times; probes are indices in output
//! order; rank r has time group r / parts and probe part r % parts. Groups and parts are
//! contiguous and differ in size by at most one (the first ones are the larger).

use std::ops::Range;

/// The split of a run over ranks.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Plan {
    /// Number of ranks.
    pub ranks: usize,
    /// Number of time groups (ranks / parts).
    pub groups: usize,
    /// Number of probe parts per time group.
    pub parts: usize,
    /// Number of output times.
    pub times: usize,
    /// Number of probes.
    pub probes: usize,
}

/// What one rank averages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RankWork {
    /// Its time group.
    pub group: usize,
    /// Indices into the sorted output times.
    pub times: Range<usize>,
    /// Its probes (may be empty when there are more parts than probes).
    pub probes: Range<usize>,
}

/// An impossible split.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PlanError {
    /// The probe parts asked for do not divide the number of ranks.
    #[error("--space-parts {parts} does not divide the {ranks} ranks (each time group needs as many ranks)")]
    PartsNotDividing {
        /// Parts asked for.
        parts: usize,
        /// Ranks in the run.
        ranks: usize,
    },
    /// Zero ranks or parts.
    #[error("a split needs at least one rank and one probe part")]
    Empty,
}

/// `n` items cut into `k` contiguous blocks; block `b` of them.
fn block(n: usize, k: usize, b: usize) -> Range<usize> {
    let (base, extra) = (n / k, n % k);
    let start = b * base + b.min(extra);
    start..start + base + usize::from(b < extra)
}

impl Plan {
    /// The split of `times` output times and `probes` probes over `ranks` ranks: `parts` probe
    /// parts per time group when given (it must divide `ranks`), else as many time groups as
    /// possible (the largest divisor of `ranks` not above `times`: splitting the times sends
    /// each frame to fewer ranks and needs no halo), the rest as probe parts.
    pub fn new(ranks: usize, times: usize, probes: usize, parts: Option<usize>) -> Result<Self, PlanError> {
        if ranks == 0 || parts == Some(0) {
            return Err(PlanError::Empty);
        }
        let parts = match parts {
            Some(p) if !ranks.is_multiple_of(p) => return Err(PlanError::PartsNotDividing { parts: p, ranks }),
            Some(p) => p,
            None => {
                let groups = (1..=ranks)
                    .rev()
                    .find(|g| ranks.is_multiple_of(*g) && *g <= times.max(1))
                    .unwrap_or(1);
                ranks / groups
            }
        };
        Ok(Plan {
            ranks,
            groups: ranks / parts,
            parts,
            times,
            probes,
        })
    }

    /// What rank `rank` averages.
    pub fn work(&self, rank: usize) -> RankWork {
        let group = rank / self.parts;
        RankWork {
            group,
            times: block(self.times, self.groups, group),
            probes: block(self.probes, self.parts, rank % self.parts),
        }
    }

    /// The rows of every rank (each time-major over its times, then its probes, as
    /// `Averager::run` gives them) in the serial order: time-major over all times, then all
    /// probes. `None` when a rank's row count does not fit its work.
    pub fn assemble(&self, per_rank: Vec<Vec<Vec<f64>>>) -> Option<Vec<Vec<f64>>> {
        if per_rank.len() != self.ranks {
            return None;
        }
        let mut slots: Vec<Option<Vec<f64>>> = vec![None; self.times * self.probes];
        for (rank, rows) in per_rank.into_iter().enumerate() {
            let work = self.work(rank);
            if rows.len() != work.times.len() * work.probes.len() {
                return None;
            }
            let mut rows = rows.into_iter();
            for t in work.times.clone() {
                for p in work.probes.clone() {
                    slots[t * self.probes + p] = rows.next();
                }
            }
        }
        slots.into_iter().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every (time, probe) belongs to exactly one rank, whatever the split.
    #[test]
    fn every_time_and_probe_has_one_rank() {
        for ranks in 1..=7 {
            for times in 0..=5 {
                for probes in 0..=6 {
                    for parts in [None, Some(1), Some(ranks)] {
                        let plan = Plan::new(ranks, times, probes, parts).unwrap();
                        let mut owner = vec![0u32; times * probes];
                        for r in 0..ranks {
                            let w = plan.work(r);
                            for t in w.times.clone() {
                                for p in w.probes.clone() {
                                    owner[t * probes + p] += 1;
                                }
                            }
                        }
                        assert!(
                            owner.iter().all(|&n| n == 1),
                            "{ranks} ranks, {times} times, {probes} probes"
                        );
                    }
                }
            }
        }
    }

    /// Times are split first: 4 ranks over 2 times give 2 groups of 2 parts; 3 ranks over 2
    /// times one group of 3 parts (3 has no divisor 2).
    #[test]
    fn times_split_first_as_far_as_ranks_divide() {
        let p = Plan::new(4, 2, 10, None).unwrap();
        assert_eq!((p.groups, p.parts), (2, 2));
        let p = Plan::new(3, 2, 10, None).unwrap();
        assert_eq!((p.groups, p.parts), (1, 3));
        let p = Plan::new(4, 100, 10, None).unwrap();
        assert_eq!((p.groups, p.parts), (4, 1));
        assert_eq!(p.work(3).times, 75..100);
    }

    /// More parts than probes: the last ranks get none.
    #[test]
    fn a_part_may_have_no_probes() {
        let p = Plan::new(4, 1, 2, Some(4)).unwrap();
        assert_eq!(p.work(0).probes, 0..1);
        assert_eq!(p.work(1).probes, 1..2);
        assert!(p.work(2).probes.is_empty() && p.work(3).probes.is_empty());
    }

    /// A split whose parts do not divide the ranks is refused with the flag named.
    #[test]
    fn parts_must_divide_ranks() {
        let e = Plan::new(4, 3, 3, Some(3)).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--space-parts 3 does not divide the 4 ranks (each time group needs as many ranks)"
        );
    }

    /// Rows come back in the serial order: rows labelled (t, p) from each rank's work.
    #[test]
    fn assemble_gives_serial_order() {
        let plan = Plan::new(6, 3, 5, Some(2)).unwrap();
        let per_rank = (0..6)
            .map(|r| {
                let w = plan.work(r);
                w.times
                    .clone()
                    .flat_map(|t| w.probes.clone().map(move |p| vec![t as f64, p as f64]))
                    .collect()
            })
            .collect();
        let rows = plan.assemble(per_rank).unwrap();
        let expected: Vec<Vec<f64>> = (0..3)
            .flat_map(|t| (0..5).map(move |p| vec![t as f64, p as f64]))
            .collect();
        assert_eq!(rows, expected);
    }
}
