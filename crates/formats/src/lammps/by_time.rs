//! The files of a dump series that can hold frames of a time range, found from each file's
//! first header alone, so that a reader of one time window (an MPI rank's time group,
//! docs/mpi.md) opens only its own files.
//!
//! A dump written with a `*` in its name (`dump … run/particles.*.dump`, also per processor,
//! `run/particles.*.%.dump`) is one file per written step. File k then holds the frames from
//! its first header's time t_k up to, not including, t_{k+1} (the last file to no end), and
//! the files that can hold a frame of [lo, hi] are those with t_k ≤ hi and t_{k+1} > lo.
//!
//! The selection is only made when it cannot change what is read: every input (particles,
//! contacts, each wall) and every piece has the same number of files, at least two; file k of
//! every input starts at the same step (piece 0's files are looked at; the other pieces are
//! checked against piece 0 as their frames are read, as in the serial run); and the times t_k
//! increase strictly. For anything else (one file holding every step, inputs cut differently,
//! a header that does not parse, a time that cannot be computed) there is no selection: the
//! caller then passes over the frames before the range ([`super::FrameStream::between`]),
//! which reports the defects of their headers as the serial run does. A defect in the rows
//! outside the range is not seen.

use std::ops::Range;
use std::path::PathBuf;

use super::dump::DumpReader;

/// The files, as indices into every piece's file list, that can hold a frame whose time lies
/// in `lo..=hi`, when the series allow a selection (module head); `None` otherwise. The range
/// is empty when no file can.
///
/// `inputs` are the series' pieces (each input a list of pieces, each piece its files in
/// order), particles first; `timestep` gives the time as step × timestep, else each first
/// header's `ITEM: TIME` is used.
pub fn files_between(inputs: &[&[Vec<PathBuf>]], timestep: Option<f64>, lo: f64, hi: f64) -> Option<Range<usize>> {
    let particles = inputs.first()?.first()?;
    let n = particles.len();
    let aligned = inputs.iter().all(|pieces| pieces.iter().all(|files| files.len() == n));
    if n < 2 || !aligned {
        return None;
    }
    let first_header = |path: &PathBuf| DumpReader::open(path).ok()?.next_header().ok().flatten();
    let mut times = Vec::with_capacity(n);
    for k in 0..n {
        let head = first_header(&particles[k])?;
        // Piece 0 of each other input; the other pieces' steps are checked as the frames are
        // read (`pieces.rs`), as in the serial run.
        let same_step = inputs[1..]
            .iter()
            .all(|pieces| first_header(&pieces[0][k]).is_some_and(|h| h.step == head.step));
        if !same_step {
            return None;
        }
        let t = match timestep {
            Some(dt) => head.step as f64 * dt,
            None => head.time?,
        };
        if !t.is_finite() || times.last().is_some_and(|&last| t <= last) {
            return None;
        }
        times.push(t);
    }
    let holds = |k: usize| times[k] <= hi && times.get(k + 1).is_none_or(|&next| next > lo);
    let first = (0..n).find(|&k| holds(k));
    Some(match first {
        Some(a) => a..a + (a..n).take_while(|&k| holds(k)).count(),
        None => 0..0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// A one-frame dump of `step` (with `ITEM: TIME` when given) at `dir/name`.
    fn dump(dir: &Path, name: &str, step: i64, time: Option<f64>) -> PathBuf {
        let time = time.map_or(String::new(), |t| format!("ITEM: TIME\n{t}\n"));
        let text = format!(
            "{time}ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id x y z\n1 0.5 0.5 0.5\n"
        );
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    /// Steps 0, 10, …, 50 as one file each, timestep 0.01: times 0, 0.1, …, 0.5.
    fn series(dir: &Path, stem: &str) -> Vec<Vec<PathBuf>> {
        vec![(0..6)
            .map(|k| dump(dir, &format!("{stem}.{}.dump", 10 * k), 10 * k, None))
            .collect()]
    }

    // Proves: file k is chosen when [t_k, t_{k+1}) meets [lo, hi]: a range inside one file's
    // interval, one on a file's first time, one across files, one past the last file (which
    // runs to no end) and one before the first file.
    #[test]
    fn files_whose_frames_can_lie_in_the_range() {
        let dir = tempfile::tempdir().unwrap();
        let p = series(dir.path(), "p");
        let pick = |lo, hi| files_between(&[&p], Some(0.01), lo, hi);
        assert_eq!(pick(0.12, 0.18), Some(1..2));
        assert_eq!(pick(0.2, 0.2), Some(2..3));
        assert_eq!(pick(0.15, 0.31), Some(1..4));
        assert_eq!(pick(7.0, 8.0), Some(5..6));
        assert_eq!(pick(-2.0, -1.0), Some(0..0));
    }

    // Proves: the contacts' and the walls' files must start at the particles' steps; a
    // series cut differently gives no selection (the whole series is then read).
    #[test]
    fn inputs_must_be_cut_alike() {
        let dir = tempfile::tempdir().unwrap();
        let p = series(dir.path(), "p");
        let c = series(dir.path(), "c");
        assert_eq!(files_between(&[&p, &c], Some(0.01), 0.1, 0.1), Some(1..2));
        let mut shifted = c.clone();
        shifted[0][3] = dump(dir.path(), "c.31.dump", 31, None);
        assert_eq!(files_between(&[&p, &shifted], Some(0.01), 0.1, 0.1), None);
        let fewer = vec![c[0][..5].to_vec()];
        assert_eq!(files_between(&[&p, &fewer], Some(0.01), 0.1, 0.1), None);
    }

    // Proves: without a timestep the first headers' ITEM: TIME are used, and a header
    // without one, times that do not increase, one file, or a file that is not a dump give
    // no selection.
    #[test]
    fn times_from_the_headers_or_no_selection() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let timed: Vec<PathBuf> = (0..3)
            .map(|k| dump(d, &format!("t.{k}.dump"), k, Some(0.5 * k as f64)))
            .collect();
        assert_eq!(
            files_between(&[std::slice::from_ref(&timed)], None, 0.6, 0.9),
            Some(1..2)
        );
        assert_eq!(files_between(&[&series(d, "p")], None, 0.0, 1.0), None);
        let backwards = vec![timed[1].clone(), timed[0].clone(), timed[2].clone()];
        assert_eq!(files_between(&[&[backwards]], None, 0.0, 1.0), None);
        assert_eq!(files_between(&[&[timed[..1].to_vec()]], None, 0.0, 1.0), None);
        let junk = d.join("junk.dump");
        std::fs::write(&junk, "not a dump\n").unwrap();
        let broken = vec![timed[0].clone(), junk, timed[2].clone()];
        assert_eq!(files_between(&[&[broken]], None, 0.0, 1.0), None);
    }
}
