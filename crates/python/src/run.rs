//! One averaging run from Python: the GIL released, progress reported on the caller's thread,
//! Ctrl-C honoured.
//!
//! The engine runs on a thread of its own (with its rayon workers) while the calling thread,
//! without the GIL, waits for it; every [`TICK`] it takes the GIL back for a moment to let
//! Python handle signals (`Ctrl-C` raises `KeyboardInterrupt` there, and only there) and to
//! call the progress callback, so user code never runs on an engine thread.
//!
//! Stopping: the engine has no cancel hook, so a stop request is a flag that both things the
//! engine calls back into look at: the frame source (which then fails with
//! `SourceError::Stopped`) and the progress closure, called after every slab of probes, which
//! unwinds with a private [`Stopped`] payload through `resume_unwind` (no panic hook, no
//! message). The unwind is caught on the run's thread; the engine's state is the run's own
//! and is dropped with it. So a run stops within one slab of work, not at the end of a frame.

use crate::errors::{run_error, SourceError};
use grainfield_cg::averager::{Progress, RunError};
use grainfield_cg::{Averager, FieldTable};
use grainfield_core::Frame;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// How often the waiting thread checks for signals and reports progress.
const TICK: Duration = Duration::from_millis(100);

/// The unwind payload of a stopped run.
struct Stopped;

/// What to tell about progress: a callable `(done, total)`, or a tqdm bar.
pub enum Reporter {
    /// `progress=callable`.
    Callback(Py<PyAny>),
    /// `progress=True`: a `tqdm.tqdm` bar.
    Bar(Py<PyAny>),
}

impl Reporter {
    /// The reporter of the `progress=` argument: None/False for none, True for a tqdm bar, or a
    /// callable.
    pub fn of(progress: Option<&Bound<'_, PyAny>>, total: usize) -> PyResult<Option<Self>> {
        let Some(p) = progress else { return Ok(None) };
        if p.is_none() {
            return Ok(None);
        }
        if let Ok(b) = p.extract::<bool>() {
            if !b {
                return Ok(None);
            }
            let tqdm = p.py().import("tqdm").map_err(|_| {
                crate::errors::ConfigError::new_err(
                    "progress=True shows a tqdm bar, but tqdm is not installed (pip install tqdm); or pass a callable(done, total)",
                )
            })?;
            let kwargs = pyo3::types::PyDict::new(p.py());
            kwargs.set_item("total", total)?;
            kwargs.set_item("unit", "probe")?;
            let bar = tqdm.getattr("tqdm")?.call((), Some(&kwargs))?;
            return Ok(Some(Reporter::Bar(bar.unbind())));
        }
        if !p.is_callable() {
            return Err(crate::errors::ConfigError::new_err(format!(
                "progress: expected True, False, None or a callable(done, total), got {}",
                p.get_type().name()?
            )));
        }
        Ok(Some(Reporter::Callback(p.clone().unbind())))
    }

    fn report(&self, py: Python<'_>, done: usize, total: usize) -> PyResult<()> {
        match self {
            Reporter::Callback(f) => f.bind(py).call1((done, total)).map(|_| ()),
            Reporter::Bar(bar) => {
                let bar = bar.bind(py);
                bar.setattr("n", done)?;
                bar.call_method0("refresh").map(|_| ())
            }
        }
    }

    fn close(&self, py: Python<'_>) -> PyResult<()> {
        match self {
            Reporter::Callback(_) => Ok(()),
            Reporter::Bar(bar) => bar.bind(py).call_method0("close").map(|_| ()),
        }
    }
}

/// Runs `averager` over `source` at `times` on `threads` workers (None: rayon's global pool, all
/// cores), reporting to `reporter`; see the module head.
pub fn run_averaging(
    py: Python<'_>,
    averager: &Averager,
    source: impl Iterator<Item = Result<Frame, SourceError>> + Send,
    times: &[f64],
    threads: Option<usize>,
    reporter: Option<Reporter>,
) -> PyResult<FieldTable> {
    let pool = match threads {
        Some(n) if n > 1 => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| PyRuntimeError::new_err(format!("setting up {n} worker threads: {e}")))?,
        ),
        _ => None,
    };
    let n_probes = averager.probes().len();
    let total = n_probes * times.len();
    let stop = AtomicBool::new(false);
    let (time_index, probes_done) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let progress = |p: Progress| {
        if stop.load(Ordering::Relaxed) {
            resume_unwind(Box::new(Stopped));
        }
        match p {
            Progress::Time { index, .. } => {
                time_index.store(index, Ordering::Relaxed);
                probes_done.store(0, Ordering::Relaxed);
            }
            Progress::Probes { done, .. } => probes_done.store(done, Ordering::Relaxed),
        }
    };
    let source = source.map(|item| {
        if stop.load(Ordering::Relaxed) {
            Err(SourceError::Stopped)
        } else {
            item
        }
    });
    let done = || time_index.load(Ordering::Relaxed) * n_probes + probes_done.load(Ordering::Relaxed);
    let mut interrupt: Option<PyErr> = None;
    let outcome = py.detach(|| {
        std::thread::scope(|scope| {
            let (finished, wait) = mpsc::channel::<()>();
            let (pool, progress) = (&pool, &progress);
            let run = scope.spawn(move || {
                let result = catch_unwind(AssertUnwindSafe(|| match pool {
                    Some(pool) => pool.install(|| averager.run(source, times, progress)),
                    None => averager.run(source, times, progress),
                }));
                let _ = finished.send(());
                result
            });
            let mut reported = usize::MAX;
            while let Err(mpsc::RecvTimeoutError::Timeout) = wait.recv_timeout(TICK) {
                if interrupt.is_some() {
                    continue;
                }
                let checked = Python::attach(|py| {
                    py.check_signals()?;
                    let d = done();
                    if let Some(r) = &reporter {
                        if d != reported {
                            r.report(py, d, total)?;
                            reported = d;
                        }
                    }
                    Ok::<(), PyErr>(())
                });
                if let Err(e) = checked {
                    interrupt = Some(e);
                    stop.store(true, Ordering::Relaxed);
                }
            }
            run.join()
        })
    });
    if let Some(r) = &reporter {
        if interrupt.is_none() {
            r.report(py, total, total)?;
        }
        r.close(py)?;
    }
    if let Some(e) = interrupt {
        return Err(e);
    }
    match outcome {
        Ok(Ok(Ok(table))) => Ok(table),
        Ok(Ok(Err(RunError::Source(SourceError::Stopped)))) => Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
            "the averaging was stopped",
        )),
        Ok(Ok(Err(e))) => Err(run_error(e)),
        Ok(Err(payload)) | Err(payload) => {
            if payload.is::<Stopped>() {
                Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
                    "the averaging was stopped",
                ))
            } else {
                resume_unwind(payload)
            }
        }
    }
}
