//! `mpirun -np N grainfield average CONFIG.toml` (the `mpi` feature; docs/mpi.md): the
//! averaging over N ranks, with the serial run's output bit for bit, written once by rank 0.
//!
//! The split and the messages are `grainfield_distributed`'s; this module only moves them.
//! Every rank loads the config and builds the whole averager, then the rank-0 status of that
//! is agreed on by all ranks (a rank that fails there stops every rank). The frames are read
//! one of two ways ([`Reading`]). When the input can be read by time (binary frames, LAMMPS
//! dumps) each time group reads its own frames: a group of one rank averages them whole; the
//! ranks of a larger group read them in turn and send each other the part of each frame
//! the other needs, with the whole frame's grids (`share.rs`). Otherwise rank 0 reads them
//! all with the serial run's own time window (so it reads, checks and prepares exactly the
//! frames the serial run would, and fails where it would) and sends every rank its parts.
//! On each rank the main thread does all MPI calls (`Threading::Funneled`) and a worker
//! thread averages the rank's probes and times from a bounded channel; a rank whose worker
//! stopped keeps receiving until the end, so no sender waits forever. Rank 0 then gathers
//! every rank's rows or error: errors are printed once, naming their ranks; rows are put in
//! the serial order and written as the serial run writes them.

mod share;

use crate::average;
use anyhow::{anyhow, Context, Result};
use grainfield_cg::averager::{FrameGrids, Progress, READ_AHEAD};
use grainfield_cg::boundary::{ImageScope, MirrorMode};
use grainfield_cg::time::FrameWindow;
use grainfield_cg::{Averager, CgError};
use grainfield_core::Frame;
use grainfield_distributed::wire::{FromRank, ToRank};
use grainfield_distributed::{PartReach, Plan};
use grainfield_formats::FrameIter;
use mpi::collective::SystemOperation;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use std::path::Path;
use std::sync::atomic::Ordering::Relaxed;
use std::sync::mpsc;
use std::time::Instant;

/// Message tags: frames from the reader, results to rank 0, setup status to rank 0, a
/// failed rank's request that every rank stop.
const TAG_FRAME: i32 = 1;
const TAG_RESULT: i32 = 2;
const TAG_SETUP: i32 = 3;
const TAG_STOP: i32 = 4;

/// How long a main thread waits between polls for messages while its worker averages.
const POLL: std::time::Duration = std::time::Duration::from_millis(1);

/// Stopping every rank when one fails, without waiting for the others' work: the failing
/// rank's main thread sends its rank number (`TAG_STOP`) to the rank(s) that must know, the
/// main threads poll for it between their other calls, and the workers stop at their next
/// frame. The worker threads make no MPI calls; they only set and read these flags.
#[derive(Default)]
struct Stop {
    /// This rank's worker failed.
    failed: std::sync::atomic::AtomicBool,
    /// Whether this rank has sent its stop request.
    announced: std::sync::atomic::AtomicBool,
    /// The failed rank whose request arrived first, `usize::MAX` before one did.
    by: std::sync::atomic::AtomicUsize,
}

impl Stop {
    fn new() -> Self {
        Stop {
            by: std::sync::atomic::AtomicUsize::new(usize::MAX),
            ..Stop::default()
        }
    }

    /// Takes every stop request that has arrived; the first failed rank, if any did.
    fn poll(&self, world: &SimpleCommunicator) -> Option<usize> {
        while let Some(matched) = world.any_process().immediate_matched_probe_with_tag(TAG_STOP) {
            let (bytes, status) = matched.matched_receive_vec::<u8>();
            let from = <[u8; 8]>::try_from(&bytes[..])
                .map_or(status.source_rank() as usize, |b| u64::from_le_bytes(b) as usize);
            let _ = self.by.compare_exchange(usize::MAX, from, Relaxed, Relaxed);
        }
        self.requested()
    }

    /// The failed rank whose stop request arrived, if one did.
    fn requested(&self) -> Option<usize> {
        Some(self.by.load(Relaxed)).filter(|&r| r != usize::MAX)
    }

    /// When this rank's worker failed: sends the stop request to `to` (once).
    fn announce(&self, world: &SimpleCommunicator, rank: usize, to: impl Iterator<Item = usize>) {
        if self.failed.load(Relaxed) && !self.announced.swap(true, Relaxed) {
            let bytes = (rank as u64).to_le_bytes();
            for r in to.filter(|&r| r != rank) {
                world.process_at_rank(r as i32).send_with_tag(&bytes[..], TAG_STOP);
            }
        }
    }

    /// The worker's result, noting a failure of its own (not a stop it was told).
    fn note(&self, result: FromRank) -> FromRank {
        if matches!(result, FromRank::Failed { stopped: false, .. }) {
            self.failed.store(true, Relaxed);
        }
        result
    }
}

/// What a stopped rank's averaging reports (left out of the error when the cause is known).
fn stopped_by(r: usize) -> String {
    format!("stopped: rank {r} failed")
}

/// Whether this process was started by an MPI launcher (mpirun, mpiexec, srun): then
/// `grainfield average` runs distributed, else exactly as the serial build.
pub fn under_launcher() -> bool {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS"]
        .iter()
        .any(|v| std::env::var_os(v).is_some())
}

/// What a rank's worker receives: its part of a frame, or why the reader stopped.
type PartItem = std::result::Result<(Frame, FrameGrids), String>;

/// The distributed `grainfield average`; `space_parts` forces that many probe parts per
/// time group.
pub fn run(
    config_path: &Path,
    out: Option<&Path>,
    threads: Option<usize>,
    space_parts: Option<usize>,
    overwrite: bool,
) -> Result<()> {
    let started = Instant::now();
    let (universe, _) = mpi::initialize_with_threading(mpi::Threading::Funneled)
        .ok_or_else(|| anyhow!("MPI was initialised already"))?;
    let world = universe.world();
    let (rank, size) = (world.rank() as usize, world.size() as usize);

    // Setup on every rank, then agreed on: a config error stops all ranks, printed once.
    // Rank 0 alone claims the output folder (it alone writes there).
    let claim = (rank == 0).then_some((out, overwrite));
    let setup = setup(config_path, threads, space_parts, size, rank, claim);
    let status = match &setup {
        Ok(_) => FromRank::Rows(Vec::new()),
        Err(e) => FromRank::Failed {
            message: chain(e),
            stopped: false,
        },
    };
    let all = gather(&world, rank, size, status, TAG_SETUP)?;
    let mut go = u8::from(all.as_ref().is_none_or(|s| failures(s).is_none()));
    world.process_at_rank(0).broadcast_into(&mut go);
    if go == 0 {
        return match all.as_ref().and_then(|s| failures(s)) {
            Some(report) => Err(anyhow!(report)),
            None => Ok(()), // not rank 0: rank 0 reports
        };
    }
    let (mut setup, frames, by_time) = setup.expect("setup failed on some rank, yet all agreed to go on");
    // Every group's reader must be able to read by time, else rank 0 reads for all.
    let able = u8::from(by_time.as_ref().is_none_or(Option::is_some));
    let mut all_able = 0u8;
    world.all_reduce_into(&able, &mut all_able, SystemOperation::min());
    let (reading, frames, shared) = match (all_able == 1, by_time) {
        (true, own) if setup.plan.parts == 1 => {
            let whole = own
                .flatten()
                .map(|f| Box::new(f.filter_map(Result::transpose)) as FrameIter);
            (Reading::Groups, whole, None)
        }
        (true, own) => (Reading::Groups, None, own.flatten()),
        (false, _) => (Reading::RankZero, frames, None),
    };
    setup.reading = reading;

    tracing::info!(
        "rank {rank} of {size}: {} output times, probes {:?}",
        setup.work_times.len(),
        setup.plan.work(rank).probes
    );
    let (tx, rx) = mpsc::sync_channel::<PartItem>(READ_AHEAD);
    let stop = Stop::new();
    let reader = setup.reader_of(rank);
    let (result, reader_error) = if setup.reading == Reading::Groups && setup.plan.parts == 1 {
        drop((tx, rx));
        // Each rank reads its own frames; a failing rank asks every other to stop.
        std::thread::scope(|scope| {
            let worker = scope.spawn(|| stop.note(average_own_frames(&setup, rank, &stop, frames)));
            while !worker.is_finished() {
                stop.poll(&world);
                std::thread::sleep(POLL);
            }
            stop.announce(&world, rank, 0..size);
            let result = worker.join().unwrap_or_else(|_| FromRank::Failed {
                message: "the averaging thread panicked".into(),
                stopped: false,
            });
            (result, None)
        })
    } else {
        std::thread::scope(|scope| {
            let worker = scope.spawn(|| stop.note(average_part(&setup, rank, rx)));
            // The ranks of a group share its frames (`share.rs`), or rank 0 reads them all and
            // the other ranks with probes receive their parts; a rank without probes is sent
            // nothing (its worker sees the channel closed at once). A failing rank asks every
            // rank to stop: the readers then stop reading and tell the ranks they feed.
            let reader_error = if setup.reading == Reading::Groups {
                share::share_frames(&world, &setup, shared, tx, &stop)
            } else if rank == reader {
                dispatch(&world, &setup, frames, tx, &stop)
            } else {
                match setup.mine {
                    Some(_) => receive(&world, tx, &stop, rank, reader),
                    None => drop(tx),
                }
                None
            };
            let result = worker.join().unwrap_or_else(|_| FromRank::Failed {
                message: "the averaging thread panicked".into(),
                stopped: false,
            });
            (result, reader_error)
        })
    };
    tracing::info!(
        "rank {rank}: done in {:.2} s{}",
        started.elapsed().as_secs_f64(),
        peak_memory().map_or(String::new(), |kb| format!(
            ", peak memory {:.1} MB",
            kb as f64 / 1024.0
        ))
    );

    // A group's reader reports its reading error as its own (rank 0's reading error, when it
    // reads for every rank, is reported as such below).
    let (result, reader_error) = match reader_error {
        Some(message) if setup.reading == Reading::Groups => (
            FromRank::Failed {
                message,
                stopped: false,
            },
            None,
        ),
        e => (result, e),
    };
    let results = gather(&world, rank, size, result, TAG_RESULT)?;
    // Stop requests still in flight are taken before MPI is finalised.
    world.barrier();
    stop.poll(&world);
    let Some(results) = results else {
        return Ok(());
    };
    if let Some(e) = reader_error {
        return Err(anyhow!("rank 0 (reading frames): {e}"));
    }
    if let Some(report) = failures(&results) {
        return Err(anyhow!(report));
    }
    let per_rank = results
        .into_iter()
        .map(|r| match r {
            FromRank::Rows(rows) => rows,
            FromRank::Failed { .. } => unreachable!("failures reported above"),
        })
        .collect();
    let rows = setup
        .plan
        .assemble(per_rank)
        .ok_or_else(|| anyhow!("the ranks' rows do not fit the split (a bug)"))?;
    let (columns, fields) = setup.whole.columns();
    let table = grainfield_cg::field::table(columns, rows, fields);
    average::write(&setup.cfg, &setup.whole, table, out, started)
}

/// What every rank builds before the frames flow.
struct Setup {
    cfg: grainfield_config::average::LoadedConfig,
    /// The averager over every probe (rank 0 prepares the whole frames with it).
    whole: Averager,
    plan: Plan,
    /// Per rank: the reach of its probes (`None` without probes).
    reaches: Vec<Option<PartReach>>,
    /// Per time group: the first and last of its output times (sorted).
    group_times: Vec<Option<(f64, f64)>>,
    /// This rank's averager (`None` without probes) and output times.
    mine: Option<Averager>,
    work_times: Vec<f64>,
    /// Who reads the frames.
    reading: Reading,
}

/// Who reads the frames.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Reading {
    /// The ranks of each time group read that group's frames alone: the input can be read by
    /// time (`grainfield_formats::open_shared_frames_between`: binary frames by their header
    /// times, LAMMPS dumps by their files' first headers or by passing over the earlier
    /// frames unparsed), so they decode or parse only their windows' frames. A group of one
    /// rank averages them whole; the ranks of a larger group read its frames in turn and
    /// send each other their parts (`share.rs`).
    Groups,
    /// Rank 0 reads every frame, as the serial run does, and feeds every rank.
    RankZero,
}

impl Setup {
    /// The first rank of `rank`'s time group (rank 0 when it reads for every rank).
    fn reader_of(&self, rank: usize) -> usize {
        match self.reading {
            Reading::Groups => rank - rank % self.plan.parts,
            Reading::RankZero => 0,
        }
    }

    /// The ranks of the time group whose first rank is `reader`, or every rank.
    fn fed_by(&self, reader: usize) -> std::ops::Range<usize> {
        match self.reading {
            Reading::Groups => reader..reader + self.plan.parts,
            Reading::RankZero => 0..self.plan.ranks,
        }
    }
}

/// The frame source: on rank 0, the whole input (in case rank 0 reads for every rank).
type Frames = Option<FrameIter>;

/// On every rank of a time group with output times: its share of that group's frames read by
/// time (`RangeShare`: frame j of the group's range is its rank `j % parts`'s), or `None`
/// when the input cannot be read so (then rank 0 reads for every rank).
type FramesByTime = Option<Option<grainfield_formats::SharedFrameIter>>;

/// The time range whose frames group `g`'s windows can take: its first and last output times
/// widened by the time kernel's half width and a tolerance (never one frame too few).
fn group_range(setup: &Setup, g: usize) -> Option<(f64, f64)> {
    let (t0, t1) = setup.group_times.get(g).copied().flatten()?;
    let half = setup.whole.time_kernel().half_width();
    Some((
        t0 - half - window_tolerance(t0, half),
        t1 + half + window_tolerance(t1, half),
    ))
}

fn setup(
    config_path: &Path,
    threads: Option<usize>,
    space_parts: Option<usize>,
    size: usize,
    rank: usize,
    claim: Option<(Option<&Path>, bool)>,
) -> Result<(Setup, Frames, FramesByTime)> {
    let (cfg, whole) = average::load(config_path, threads, claim)?;
    let mut times = cfg.times().to_vec();
    times.sort_by(f64::total_cmp);
    let plan = Plan::new(size, times.len(), whole.probes().len(), space_parts)?;
    let reaches = (0..size).map(|r| PartReach::new(&whole, plan.work(r).probes)).collect();
    let group_times = (0..plan.groups)
        .map(|g| {
            let range = plan.work(g * plan.parts).times;
            (!range.is_empty()).then(|| (times[range.start], times[range.end - 1]))
        })
        .collect();
    let work = plan.work(rank);
    let mine = if work.probes.is_empty() {
        None
    } else {
        Some(whole.with_probes(whole.probes().select(work.probes.clone())?)?)
    };
    let frames = if rank == 0 {
        Some(grainfield_formats::open_frames(&cfg.config.input, &cfg.base_dir)?)
    } else {
        None
    };
    let setup = Setup {
        reading: Reading::RankZero,
        work_times: times[work.times].to_vec(),
        cfg,
        whole,
        plan,
        reaches,
        group_times,
        mine,
    };
    // Each rank of a group tries to read its share of the group's frames by time. Failing to
    // (an error opening them too) only means rank 0 reads, and then fails where the serial
    // run fails.
    let share = grainfield_formats::RangeShare {
        reader: rank % setup.plan.parts,
        readers: setup.plan.parts,
    };
    let by_time = group_range(&setup, work.group).map(|(lo, hi)| {
        let (input, base) = (&setup.cfg.config.input, &setup.cfg.base_dir);
        let frames = grainfield_formats::open_shared_frames_between(input, base, lo, hi, share);
        let frames = frames.ok().flatten();
        tracing::info!(
            "rank {rank}: {}",
            match frames {
                Some(_) if share.readers == 1 => format!("reads the frames of t = {lo:.6} to {hi:.6} by time"),
                Some(_) => format!(
                    "reads frame j of t = {lo:.6} to {hi:.6} by time when j mod {} = {}",
                    share.readers, share.reader
                ),
                None => "cannot read its frames by time".into(),
            }
        );
        frames
    });
    Ok((setup, frames, by_time))
}

/// The worker: this rank's probes and times over the parts it receives.
fn average_part(setup: &Setup, rank: usize, rx: mpsc::Receiver<PartItem>) -> FromRank {
    let Some(mine) = &setup.mine else {
        rx.into_iter().for_each(drop);
        return FromRank::Rows(Vec::new());
    };
    let bar = RankBar::new(setup, rank);
    let progress = |p: Progress| bar.update(p);
    let result = mine.run_on_grids(rx.into_iter(), &setup.work_times, &progress);
    bar.finish();
    match result {
        Ok(table) => FromRank::Rows(table.rows),
        Err(grainfield_cg::averager::RunError::Source(m)) => FromRank::Failed {
            message: m,
            stopped: true,
        },
        Err(grainfield_cg::averager::RunError::Average(e)) => FromRank::Failed {
            message: e.to_string(),
            stopped: false,
        },
    }
}

/// Rank 0 reading for every rank ([`Reading::RankZero`]): the serial run's time window over
/// the frame source; each frame it would prepare is prepared whole (its checks and grids)
/// and each rank with probes gets its part while its time group's window may still take it.
/// Returns the reader's error, if any (every rank was told to stop).
fn dispatch(
    world: &SimpleCommunicator,
    setup: &Setup,
    frames: Frames,
    own: mpsc::SyncSender<PartItem>,
    stop: &Stop,
) -> Option<String> {
    let whole = &setup.whole;
    let half = whole.time_kernel().half_width();
    let me = setup.reader_of(world.rank() as usize);
    let mut times = setup.cfg.times().to_vec();
    times.sort_by(f64::total_cmp);
    let fed = setup.fed_by(me);
    // A group has had its last frame once it got one past its last window.
    let mut group_done = vec![false; setup.group_times.len()];
    let tol = |t: f64| window_tolerance(t, half);
    let mut send_parts = |frame: Frame| -> std::result::Result<f64, CgError> {
        let t = frame.time;
        let wanted: Vec<bool> = setup
            .group_times
            .iter()
            .zip(&group_done)
            .map(|(g, done)| g.is_some_and(|(t0, _)| !done && t >= t0 - half - tol(t0)))
            .collect();
        let to = fed.clone().filter(|r| wanted[r / setup.plan.parts]);
        cut_parts(setup, frame, to, |r, part, grids| {
            if r == me {
                // The worker may have stopped already; the others still need their parts.
                let _ = own.send(Ok((part, grids)));
            } else {
                let bytes = ToRank::Part(Box::new((part, grids))).encode();
                world.process_at_rank(r as i32).send_with_tag(&bytes[..], TAG_FRAME);
            }
        })?;
        for (g, done) in group_done.iter_mut().enumerate() {
            if let Some((_, t1)) = setup.group_times[g] {
                *done |= t > t1 + half + tol(t1);
            }
        }
        Ok(t)
    };
    // Before each frame: a rank that failed (this reader's own worker, or another's request)
    // ends the reading; the window's complaint about the missing frames is then moot.
    let stopped = std::cell::Cell::new(None);
    let ranks = world.size() as usize;
    let mut frames = frames.into_iter().flatten().take_while(|_| {
        // This reader's own worker failing stops every rank, not only the ones it feeds.
        stop.announce(world, me, 0..ranks);
        let by = stop.poll(world).or(stop.failed.load(Relaxed).then_some(me));
        stopped.set(by);
        by.is_none()
    });
    let mut window: FrameWindow<f64> = FrameWindow::new();
    let mut failed = None;
    for &t in &times {
        let advanced = window.advance(t, half, &mut frames, &mut send_parts, |t| *t);
        if stopped.get().is_some() {
            break;
        }
        if let Err(e) = advanced {
            failed = Some(match e {
                grainfield_cg::time::WindowError::Source(e) => chain(&anyhow::Error::new(e)),
                grainfield_cg::time::WindowError::Order(e) => e.to_string(),
            });
            break;
        }
    }
    let last = match (&failed, stopped.get()) {
        (_, Some(r)) => {
            tracing::info!("rank {me}: {}, the reading stopped", stopped_by(r));
            let _ = own.send(Err(stopped_by(r)));
            ToRank::Stop(r as u64)
        }
        (Some(m), None) => {
            let _ = own.send(Err(failed_reading(me, m)));
            ToRank::Abort(m.clone())
        }
        (None, None) => ToRank::End,
    };
    drop(own);
    let bytes = last.encode();
    for r in fed.filter(|&r| r != me && setup.reaches[r].is_some()) {
        world.process_at_rank(r as i32).send_with_tag(&bytes[..], TAG_FRAME);
    }
    failed
}

/// The parts of `frame` for the ranks `to` that have probes, each handed to `each` with the
/// whole frame's grids as soon as it is cut (so only one part is held at a time): the frame
/// is prepared whole once (its checks and grids) and each part cut from it.
///
/// When preparing changes the frame itself (images for every field extend it; a partial
/// average by species keeps the selected particles and turns cross contacts into contact
/// ends; `fabric_walls` appends the wall contacts as ends), the parts are cut from the frame
/// as read and each rank prepares its own part the same way (in the whole prepared frame's
/// relative order, on its grids): a part cut from the prepared frame would be transformed
/// twice.
fn cut_parts(
    setup: &Setup,
    frame: Frame,
    to: impl Iterator<Item = usize>,
    mut each: impl FnMut(usize, Frame, FrameGrids),
) -> std::result::Result<(), CgError> {
    let options = setup.whole.options();
    let boundary = &options.boundary;
    let all_images = boundary.images == ImageScope::All && boundary.mirror != MirrorMode::Off;
    let transforms = all_images || options.species.is_some() || options.fabric_walls;
    let read = transforms.then(|| frame.clone());
    let pf = setup.whole.prepare(frame)?;
    let grids = pf.grids();
    let source = read.as_ref().unwrap_or(&pf.frame);
    let periodic = boundary.periodic_box(source);
    for r in to {
        if let Some(reach) = &setup.reaches[r] {
            each(r, reach.part_of(source, periodic.as_ref()), grids);
        }
    }
    Ok(())
}

/// Rank 0's progress bar over its own share of the work (its output times × its probes;
/// the ranks' shares are about equal), the serial run's bar otherwise: hidden with `-q` or
/// when stderr is not a terminal. The other ranks show none.
struct RankBar {
    bar: Option<indicatif::ProgressBar>,
    probes: usize,
    current: std::sync::atomic::AtomicUsize,
}

impl RankBar {
    fn new(setup: &Setup, rank: usize) -> Self {
        let probes = setup.mine.as_ref().map_or(0, |m| m.probes().len());
        let steps = (setup.work_times.len() * probes) as u64;
        RankBar {
            bar: (rank == 0 && steps > 0).then(|| crate::progress::bar(steps)),
            probes,
            current: std::sync::atomic::AtomicUsize::new(0),
        }
    }

    fn update(&self, p: Progress) {
        let Some(bar) = &self.bar else { return };
        match p {
            Progress::Time { index, total, frames } => {
                self.current.store(index, Relaxed);
                bar.set_message(format!("rank 0: time {}/{total}, {frames} fr", index + 1));
            }
            Progress::Probes { done, .. } => {
                bar.set_position((self.current.load(Relaxed) * self.probes + done) as u64);
            }
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            crate::progress::finish(bar);
        }
    }
}

/// How far beyond a window's edge frames are still handed to it: wider than the window's own
/// tolerance, so a rank may get one frame too many (which its window drops), never too few.
fn window_tolerance(t: f64, half: f64) -> f64 {
    1e-6 * (t.abs() + half).max(1.0)
}

/// What a rank fed by `reader` is told when that reader's input failed with `m`.
fn failed_reading(reader: usize, m: &str) -> String {
    format!("stopped: rank {reader} failed reading the frames ({m})")
}

/// A rank reading its own frames (a time group of one rank, [`Reading::Groups`]): its
/// group's frames, read by time, through the serial run's averager over every probe (the
/// whole frames, so the serial sums).
fn average_own_frames(setup: &Setup, rank: usize, stop: &Stop, frames: Frames) -> FromRank {
    let (Some(mine), Some(frames)) = (&setup.mine, frames) else {
        return FromRank::Rows(Vec::new());
    };
    let bar = RankBar::new(setup, rank);
    let progress = |p: Progress| bar.update(p);
    // Frame by frame: a stop request ends this rank's work at its next frame.
    let frames = frames.map(|f| match stop.requested() {
        Some(r) => Err(Err(stopped_by(r))),
        None => f.map_err(Ok),
    });
    let result = mine.run(frames, &setup.work_times, &progress);
    bar.finish();
    match result {
        Ok(table) => FromRank::Rows(table.rows),
        Err(grainfield_cg::averager::RunError::Source(Ok(e))) => FromRank::Failed {
            message: chain(&anyhow::Error::new(e)),
            stopped: false,
        },
        Err(grainfield_cg::averager::RunError::Source(Err(m))) => {
            tracing::info!("rank {rank}: {m}");
            FromRank::Failed {
                message: m,
                stopped: true,
            }
        }
        Err(grainfield_cg::averager::RunError::Average(e)) => FromRank::Failed {
            message: e.to_string(),
            stopped: false,
        },
    }
}

/// The next frame message from rank `from`, polling for it so that this rank's own failure
/// is announced to every rank meanwhile, and stop requests are taken as they arrive.
fn next_message(
    world: &SimpleCommunicator,
    from: usize,
    stop: &Stop,
    rank: usize,
) -> std::result::Result<ToRank, grainfield_distributed::wire::WireError> {
    let ranks = world.size() as usize;
    loop {
        stop.announce(world, rank, 0..ranks);
        stop.poll(world);
        if let Some(matched) = world
            .process_at_rank(from as i32)
            .immediate_matched_probe_with_tag(TAG_FRAME)
        {
            let (bytes, _) = matched.matched_receive_vec::<u8>();
            return ToRank::decode(&bytes);
        }
        std::thread::sleep(POLL);
    }
}

/// A rank fed by `reader`: parts from the reader to the worker until the end (or the
/// reader's abort), also after the worker stopped.
fn receive(world: &SimpleCommunicator, tx: mpsc::SyncSender<PartItem>, stop: &Stop, rank: usize, reader: usize) {
    loop {
        let item = match next_message(world, reader, stop, rank) {
            Ok(ToRank::Part(part)) => Ok(*part),
            Ok(ToRank::End) => return,
            Ok(ToRank::Abort(m)) => {
                let _ = tx.send(Err(failed_reading(reader, &m)));
                return;
            }
            Ok(ToRank::Stop(r)) => {
                if r as usize != rank {
                    tracing::info!("rank {rank}: {}", stopped_by(r as usize));
                }
                let _ = tx.send(Err(stopped_by(r as usize)));
                return;
            }
            Err(e) => Err(e.to_string()),
        };
        let _ = tx.send(item);
    }
}

/// Every rank's `mine` at rank 0 (in rank order; `None` on the other ranks).
fn gather(
    world: &SimpleCommunicator,
    rank: usize,
    size: usize,
    mine: FromRank,
    tag: i32,
) -> Result<Option<Vec<FromRank>>> {
    if rank != 0 {
        world.process_at_rank(0).send_with_tag(&mine.encode()[..], tag);
        return Ok(None);
    }
    let mut all = vec![mine];
    for r in 1..size {
        let (bytes, _) = world.process_at_rank(r as i32).receive_vec_with_tag::<u8>(tag);
        all.push(FromRank::decode(&bytes).with_context(|| format!("the result of rank {r}"))?);
    }
    Ok(Some(all))
}

/// The ranks' errors, once each with the ranks that raised it; ranks that only stopped
/// because another failed are left out when a cause is known.
fn failures(results: &[FromRank]) -> Option<String> {
    let failed: Vec<(usize, &str, bool)> = results
        .iter()
        .enumerate()
        .filter_map(|(r, x)| match x {
            FromRank::Failed { message, stopped } => Some((r, message.as_str(), *stopped)),
            FromRank::Rows(_) => None,
        })
        .collect();
    if failed.is_empty() {
        return None;
    }
    let causes: Vec<&(usize, &str, bool)> = match failed.iter().filter(|f| !f.2).collect::<Vec<_>>() {
        c if c.is_empty() => failed.iter().collect(),
        c => c,
    };
    let mut lines: Vec<(Vec<usize>, &str)> = Vec::new();
    for (r, m, _) in causes {
        match lines.iter_mut().find(|(_, x)| x == m) {
            Some((ranks, _)) => ranks.push(*r),
            None => lines.push((vec![*r], m)),
        }
    }
    let text: Vec<String> = lines
        .into_iter()
        .map(|(ranks, m)| {
            let names: Vec<String> = ranks.iter().map(|r| r.to_string()).collect();
            let label = if ranks.len() == 1 { "rank" } else { "ranks" };
            format!("{label} {}: {m}", names.join(", "))
        })
        .collect();
    Some(text.join("\n"))
}

/// An error with its causes, as main prints them.
fn chain(e: &anyhow::Error) -> String {
    let mut text = e.to_string();
    for cause in e.chain().skip(1).map(|c| c.to_string()) {
        if !text.contains(&cause) {
            text.push_str(&format!(": {cause}"));
        }
    }
    text
}

/// Peak resident memory of this process in kB (Linux `/proc/self/status` VmHWM).
fn peak_memory() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
