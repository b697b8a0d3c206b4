//! The parallel schedule of the contact loops: which rows each task walks and where it writes.
//!
//! Pairs ([`colour_chunks`]): each half-list entry (i, j), j > i, writes to i and j. Rows are
//! cut into chunks of at least L rows, L the largest j − i of the list (after the spatial sort,
//! about two layers of cells), so a chunk's rows only write to itself and the next chunk. The
//! chunks run in two colours: first every even chunk (in parallel: their write ranges
//! [chunk k, chunk k + 2) are disjoint), then every odd one.
//!
//! Walls ([`particle_chunks`]): a wall contact writes only to its particle, so fixed chunks of
//! particles are independent.
//!
//! Both cuts depend only on the lists, never on the thread count, and the serial path runs the
//! same tasks in order on one thread: every force is summed in the same order with the same
//! operands, so serial and parallel results agree to the last bit, for any thread count.
//! Recording contacts runs serially (the records are in task order).

use std::ops::Range;

use grainfield_core::{Real, Vec3};
use rayon::prelude::*;

/// Smallest pair chunk (rows).
const MIN_CHUNK: usize = 1024;

/// Particles per wall chunk.
const WALL_CHUNK: usize = 2048;

/// Where a pair chunk writes: forces, torques and rolling factors from particle `base` on,
/// histories from entry `hist_base` on.
pub(crate) struct PairWrites<'a> {
    /// Zero `f`, `t` and `roll` before adding (the first colour, whose chunks' write ranges
    /// cover every particle).
    pub zero: bool,
    pub base: usize,
    pub f: &'a mut [Vec3],
    pub t: &'a mut [Vec3],
    pub roll: &'a mut [Real],
    pub hist_base: usize,
    pub hist: &'a mut [Vec3],
}

/// Splits `data` at the sorted `cuts` (each ≤ len) into consecutive pieces.
fn split_at_cuts<'a, T>(mut data: &'a mut [T], cuts: &[usize]) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(cuts.len() + 1);
    let mut at = 0;
    for &c in cuts {
        let (a, b) = std::mem::take(&mut data).split_at_mut(c - at);
        out.push(a);
        data = b;
        at = c;
    }
    out.push(data);
    out
}

/// Runs `run(rows, writes, record)` over the pair chunks of the CSR list `start` (one row per
/// particle, `start.len()` = n + 1), colour by colour; `max_forward` is the largest j − i.
/// Every particle's force, torque and rolling factor is overwritten. Returns the sum of what
/// the chunks return.
#[allow(clippy::too_many_arguments)]
pub(crate) fn colour_chunks<R>(
    start: &[u32],
    max_forward: usize,
    force: &mut [Vec3],
    torque: &mut [Vec3],
    factor: &mut [Real],
    history: &mut [Vec3],
    parallel: bool,
    mut record: Option<&mut R>,
    run: impl Fn(Range<usize>, PairWrites, Option<&mut R>) -> usize + Sync + Send,
) -> usize {
    let n = force.len();
    let chunk = max_forward.max(MIN_CHUNK);
    let bounds: Vec<usize> = (0..n).step_by(chunk).chain(std::iter::once(n)).collect();
    let m = bounds.len() - 1;
    let mut contacts = 0;
    for colour in 0..2 {
        // Write ranges [b_k, b_{k+2}) of this colour's chunks k, and their history ranges.
        let ks: Vec<usize> = (colour..m).step_by(2).collect();
        if ks.is_empty() {
            continue;
        }
        let cuts: Vec<usize> = ks.iter().map(|&k| bounds[k]).collect();
        let mut fs = split_at_cuts(&mut *force, &cuts).into_iter().skip(1);
        let mut ts = split_at_cuts(&mut *torque, &cuts).into_iter().skip(1);
        let mut rs = split_at_cuts(&mut *factor, &cuts).into_iter().skip(1);
        let hcuts: Vec<usize> = (1..m).map(|k| start[bounds[k]] as usize).collect();
        let mut hs: Vec<Option<&mut [Vec3]>> = split_at_cuts(&mut *history, &hcuts).into_iter().map(Some).collect();
        let jobs: Vec<_> = ks
            .iter()
            .map(|&k| {
                let rows = bounds[k]..bounds[k + 1];
                let writes = PairWrites {
                    zero: colour == 0,
                    base: bounds[k],
                    f: fs.next().unwrap(),
                    t: ts.next().unwrap(),
                    roll: rs.next().unwrap(),
                    hist_base: start[rows.start] as usize,
                    hist: hs[k].take().unwrap(),
                };
                (rows, writes)
            })
            .collect();
        contacts += if parallel && record.is_none() && jobs.len() > 1 {
            jobs.into_par_iter()
                .with_max_len(1)
                .map(|(rows, writes)| run(rows, writes, None))
                .sum::<usize>()
        } else {
            let mut c = 0;
            for (rows, writes) in jobs {
                c += run(rows, writes, record.as_deref_mut());
            }
            c
        };
    }
    contacts
}

/// Runs `run(rows, force, torque, history, record)` over chunks of particles (`force`,
/// `torque` and the wall `history` of the rows; `wall_start` the CSR starts of the wall
/// candidate lists), in parallel unless `record` is given; returns the sum of what the chunks
/// return.
pub(crate) fn particle_chunks<R>(
    wall_start: &[u32],
    force: &mut [Vec3],
    torque: &mut [Vec3],
    history: &mut [Vec3],
    parallel: bool,
    record: Option<&mut R>,
    run: impl Fn(Range<usize>, &mut [Vec3], &mut [Vec3], &mut [Vec3], Option<&mut R>) -> usize + Sync + Send,
) -> usize {
    let n = force.len();
    if !(parallel && record.is_none()) {
        return run(0..n, force, torque, history, record);
    }
    let mut chunks = Vec::with_capacity(n / WALL_CHUNK + 1);
    let mut hist: &mut [Vec3] = history;
    let mut fs: &mut [Vec3] = force;
    let mut ts: &mut [Vec3] = torque;
    let mut r0 = 0;
    while r0 < n {
        let r1 = (r0 + WALL_CHUNK).min(n);
        let len = (wall_start[r1] - wall_start[r0]) as usize;
        let (h, hr) = std::mem::take(&mut hist).split_at_mut(len);
        let (f, fr) = std::mem::take(&mut fs).split_at_mut(r1 - r0);
        let (t, tr) = std::mem::take(&mut ts).split_at_mut(r1 - r0);
        hist = hr;
        fs = fr;
        ts = tr;
        chunks.push((r0..r1, h, f, t));
        r0 = r1;
    }
    chunks
        .into_par_iter()
        .map(|(rows, h, f, t)| run(rows, f, t, h, None))
        .sum()
}
