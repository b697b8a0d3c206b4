//! A time group of several ranks (`--space-parts`) sharing the reading of its frames, when
//! the input can be read by time: frame j of the group's range is read, prepared whole and
//! cut by the group's rank `j % parts`, which sends every rank of the group with probes its
//! part. So the group's ranks read and prepare its frames in turn, instead of one of them
//! reading them all while the others wait.
//!
//! Every rank sees every frame of the range in the same order (their headers,
//! `grainfield_formats::RangeShare`), so each knows who sends it frame j. On each rank a
//! reader thread reads and cuts its own frames ahead (one frame's parts at a time), while the
//! main thread, which makes every MPI call, goes through the frames in order: it sends the
//! parts of its own frames and receives its part of the others'. Parts reach the worker in
//! frame order, as from a single reader.
//!
//! Ending: each rank ends with one last message to every other rank of the group: `End` after
//! the last frame, `Stop` when it stopped because a rank failed (its worker, or another rank's
//! request), `Abort` with the error when its reading failed. Then it takes every other rank's
//! messages up to that one's last (dropping parts it no longer needs), so no rank is left
//! blocked sending to one that stopped early.

use super::{chain, cut_parts, failed_reading, next_message, stopped_by, PartItem, Setup, Stop, TAG_FRAME};
use grainfield_cg::averager::FrameGrids;
use grainfield_core::Frame;
use grainfield_distributed::wire::ToRank;
use grainfield_formats::SharedFrameIter;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::ops::Range;
use std::sync::atomic::Ordering::Relaxed;
use std::sync::mpsc;

/// What the reader thread hands the main thread for the next frame of the range.
enum Step {
    /// This rank's frame: its own part (when it has probes) and the others' parts encoded.
    Own {
        mine: Option<Box<(Frame, FrameGrids)>>,
        others: Vec<(usize, Vec<u8>)>,
    },
    /// Another rank's frame.
    Other,
    /// Reading or preparing this rank's next frame failed (the message).
    Failed(String),
}

/// This rank's part of its group's shared reading (module head): feeds its worker through
/// `own` and the group's other ranks. Returns this rank's reading error, if any.
pub(super) fn share_frames(
    world: &SimpleCommunicator,
    setup: &Setup,
    frames: Option<SharedFrameIter>,
    own: mpsc::SyncSender<PartItem>,
    stop: &Stop,
) -> Option<String> {
    let rank = world.rank() as usize;
    let ranks = world.size() as usize;
    let first = setup.reader_of(rank);
    let group = setup.fed_by(first);
    let parts = setup.plan.parts;
    let has_probes = setup.reaches[rank].is_some();
    let (tx, rx) = mpsc::sync_channel::<Step>(1);
    std::thread::scope(|scope| {
        let reader_group = group.clone();
        scope.spawn(move || read_own(setup, frames, reader_group, rank, tx));
        // Whose last message has arrived, and the one this rank sends.
        let mut ended = vec![false; ranks];
        let mut last = ToRank::End;
        let mut failed = None;
        for (j, step) in rx.iter().enumerate() {
            stop.announce(world, rank, 0..ranks);
            if let Some(r) = stop.poll(world).or(stop.failed.load(Relaxed).then_some(rank)) {
                let _ = own.send(Err(stopped_by(r)));
                last = ToRank::Stop(r as u64);
                break;
            }
            match step {
                Step::Own { mine, others } => {
                    for (r, bytes) in others {
                        world.process_at_rank(r as i32).send_with_tag(&bytes[..], TAG_FRAME);
                    }
                    if let Some(part) = mine {
                        // The worker may have stopped already; the others still need theirs.
                        let _ = own.send(Ok(*part));
                    }
                }
                Step::Other if !has_probes => {}
                Step::Other => {
                    let from = first + j % parts;
                    match receive_from(world, from, stop, rank) {
                        Ok(part) => {
                            let _ = own.send(Ok(part));
                        }
                        Err((message, why, was_last)) => {
                            ended[from] = was_last;
                            let _ = own.send(Err(message));
                            last = ToRank::Stop(why as u64);
                            break;
                        }
                    }
                }
                Step::Failed(m) => {
                    let _ = own.send(Err(failed_reading(rank, &m)));
                    last = ToRank::Abort(m.clone());
                    failed = Some(m);
                    break;
                }
            }
        }
        // The reader thread ends at its next frame (its channel is closed).
        drop(rx);
        drop(own);
        let bytes = last.encode();
        for r in group.clone().filter(|&r| r != rank) {
            world.process_at_rank(r as i32).send_with_tag(&bytes[..], TAG_FRAME);
        }
        for r in group.filter(|&r| r != rank && !ended[r]) {
            drain(world, r);
        }
        failed
    })
}

/// The reader thread: the frames of the range in order; this rank's own read, prepared whole
/// and cut into the parts of every rank of `group` with probes.
fn read_own(
    setup: &Setup,
    frames: Option<SharedFrameIter>,
    group: Range<usize>,
    rank: usize,
    tx: mpsc::SyncSender<Step>,
) {
    for item in frames.into_iter().flatten() {
        let step = match item {
            Ok(None) => Step::Other,
            Ok(Some(frame)) => {
                let (mut mine, mut others) = (None, Vec::new());
                let cut = cut_parts(setup, frame, group.clone(), |r, part, grids| {
                    if r == rank {
                        mine = Some(Box::new((part, grids)));
                    } else {
                        others.push((r, ToRank::Part(Box::new((part, grids))).encode()));
                    }
                });
                match cut {
                    Ok(()) => Step::Own { mine, others },
                    Err(e) => Step::Failed(e.to_string()),
                }
            }
            Err(e) => Step::Failed(chain(&anyhow::Error::new(e))),
        };
        let failed = matches!(step, Step::Failed(_));
        if tx.send(step).is_err() || failed {
            return;
        }
    }
}

/// This rank's part of a frame from rank `from` ([`next_message`]); `Err((message for the
/// worker, the failed rank, whether it was `from`'s last message))` otherwise.
fn receive_from(
    world: &SimpleCommunicator,
    from: usize,
    stop: &Stop,
    rank: usize,
) -> Result<(Frame, FrameGrids), (String, usize, bool)> {
    match next_message(world, from, stop, rank) {
        Ok(ToRank::Part(part)) => Ok(*part),
        Ok(ToRank::Stop(r)) => Err((stopped_by(r as usize), r as usize, true)),
        Ok(ToRank::Abort(m)) => Err((failed_reading(from, &m), from, true)),
        Ok(ToRank::End) => Err((format!("rank {from} ended its frames early (a bug)"), from, true)),
        Err(e) => Err((e.to_string(), from, false)),
    }
}

/// Takes rank `from`'s messages up to its last one (`End`, `Stop`, `Abort`), dropping them.
fn drain(world: &SimpleCommunicator, from: usize) {
    loop {
        let (bytes, _) = world.process_at_rank(from as i32).receive_vec_with_tag::<u8>(TAG_FRAME);
        if !matches!(ToRank::decode(&bytes), Ok(ToRank::Part(_))) {
            return;
        }
    }
}
