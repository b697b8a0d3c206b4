//! Probe counts with checked arithmetic, and the memory a probe set will take.
//!
//! Counts multiply (grid n_x n_y n_z, rings n_r n_z n_θ, probes × times × columns); every
//! product here is checked, so a count that overflows `usize` is an error and not a wrapped
//! small number. [`MemoryEstimate`] is what an averaging run holds for its probes before the
//! first frame arrives: the probe set itself, the per-sample sums of both passes, and the
//! output table. It is an estimate of the part that grows with the probes (the frames, cell
//! lists and window are extra), made before anything is allocated, so that a caller can
//! refuse a probe set larger than a limit with the figure in the message.

use crate::error::CgError;
use crate::field::sums::{BalanceSums, DensitySums, FluxSums};
use crate::probe::{CylindricalMode, Sample};

/// How many probes and samples a probe set has, computed without building it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ProbeCounts {
    /// Output rows per time.
    pub probes: usize,
    /// Samples over all probes (one per probe, except for averaged cylindrical rings).
    pub samples: usize,
    /// Coordinate columns per row.
    pub coords: usize,
}

fn product(factors: &[usize], what: &str) -> Result<usize, CgError> {
    factors
        .iter()
        .try_fold(1usize, |acc, &f| acc.checked_mul(f))
        .ok_or_else(|| CgError::Probes(format!("{what} {factors:?} overflow the probe count")))
}

impl ProbeCounts {
    /// A Cartesian grid of `n` cells per axis.
    pub fn grid(n: [usize; 3]) -> Result<Self, CgError> {
        let probes = product(&n, "grid cells n =")?;
        Ok(ProbeCounts {
            probes,
            samples: probes,
            coords: 3,
        })
    }

    /// An explicit list of `n` points.
    pub fn points(n: usize) -> Self {
        ProbeCounts {
            probes: n,
            samples: n,
            coords: 3,
        }
    }

    /// `radii × heights` rings sampled as `mode` says (n_θ points for azimuthal and sectors,
    /// two for the paper's mode).
    pub fn cylindrical(radii: usize, heights: usize, mode: CylindricalMode, n_theta: usize) -> Result<Self, CgError> {
        let rings = product(&[radii, heights], "rings (radii, heights) =")?;
        let per_ring = match mode {
            CylindricalMode::Paper => 2,
            _ => n_theta,
        };
        let samples = product(&[rings, per_ring], "samples (rings, points per ring) =")?;
        Ok(match mode {
            CylindricalMode::Sectors => ProbeCounts {
                probes: samples,
                samples,
                coords: 3,
            },
            _ => ProbeCounts {
                probes: rings,
                samples,
                coords: 2,
            },
        })
    }
}

/// The memory of an averaging run's probe-dependent state, in bytes (see the module head).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MemoryEstimate {
    /// Probe set and per-sample sums.
    pub samples: u64,
    /// The output table: `times × probes` rows of `1 + coords + columns` values.
    pub table: u64,
}

impl MemoryEstimate {
    /// Bytes one sample costs: the sample itself, its sums of both passes and the balance
    /// sums (an upper bound: a run that needs fewer sums keeps fewer), and its slot in the
    /// traversal's index.
    pub const BYTES_PER_SAMPLE: u64 = (std::mem::size_of::<Sample>()
        + std::mem::size_of::<DensitySums>()
        + std::mem::size_of::<FluxSums>()
        + std::mem::size_of::<BalanceSums>()
        + 4 * std::mem::size_of::<usize>()) as u64;

    /// The estimate for `counts` probes evaluated at `times` output times with `columns`
    /// field columns; `None` when it does not fit in `u64` (which no machine holds either).
    pub fn new(counts: ProbeCounts, times: usize, columns: usize) -> Option<Self> {
        let samples = (counts.samples as u64).checked_mul(Self::BYTES_PER_SAMPLE)?;
        // A row is a Vec of f64 (its header of three words, then the values).
        let row = (1 + counts.coords as u64 + columns as u64)
            .checked_mul(8)?
            .checked_add(24)?;
        let rows = (times as u64).checked_mul(counts.probes as u64)?;
        Some(MemoryEstimate {
            samples,
            table: rows.checked_mul(row)?,
        })
    }

    /// Total bytes.
    pub fn total(&self) -> u64 {
        self.samples.saturating_add(self.table)
    }
}

/// `bytes` for a message, in binary units (`44.7 GiB`).
pub fn format_bytes(bytes: u64) -> String {
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut v = bytes as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{bytes} B")
    } else {
        format!("{v:.1} {}", UNITS[u])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Proves: the counts are the products the probe sets build (checked against the built
    /// sets), and a product past `usize::MAX` is an error, not a wrapped number.
    #[test]
    fn counts_match_the_built_sets_and_overflow_is_refused() {
        use crate::probe::ProbeSet;
        let g = ProbeSet::grid([0.0; 3], [1.0, 2.0, 3.0], [2, 3, 4]).unwrap();
        let c = ProbeCounts::grid([2, 3, 4]).unwrap();
        assert_eq!((c.probes, c.samples), (g.len(), g.sample_count()));
        for mode in [
            CylindricalMode::Paper,
            CylindricalMode::Azimuthal,
            CylindricalMode::Sectors,
        ] {
            let s = ProbeSet::cylindrical([0.0; 3], [0.0, 0.0, 1.0], &[0.5, 1.5, 2.5], &[1.0, 2.0], mode, 5).unwrap();
            let c = ProbeCounts::cylindrical(3, 2, mode, 5).unwrap();
            assert_eq!(
                (c.probes, c.samples, c.coords),
                (s.len(), s.sample_count(), s.coord_names().len())
            );
        }
        let big = 1usize << 32;
        let e = ProbeCounts::grid([big, big, big]).unwrap_err().to_string();
        assert!(e.contains("overflow the probe count"), "{e}");
        assert!(ProbeCounts::cylindrical(big, big, CylindricalMode::Azimuthal, 2).is_err());
        assert!(ProbeCounts::cylindrical(big, 1, CylindricalMode::Azimuthal, big).is_err());
        assert!(MemoryEstimate::new(ProbeCounts::points(usize::MAX), usize::MAX, 1).is_none());
    }

    /// Proves: the estimate is the sum of its documented parts (1000 probes, 2 times, 4
    /// columns: rows of 1 + 3 + 4 values of 8 bytes plus a 24-byte header).
    #[test]
    fn estimate_is_the_documented_sum() {
        let m = MemoryEstimate::new(ProbeCounts::points(1000), 2, 4).unwrap();
        assert_eq!(m.table, 2000 * (8 * 8 + 24));
        assert_eq!(m.samples, 1000 * MemoryEstimate::BYTES_PER_SAMPLE);
        assert_eq!(format_bytes(512), "512 B");
        assert_eq!(format_bytes(3 << 30), "3.0 GiB");
    }
}
