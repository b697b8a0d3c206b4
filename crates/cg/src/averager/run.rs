//! The run loop: output times in ascending order, the streaming time window of prepared
//! frames, and per output time the window's averaging into one row per probe.
//!
//! For each output time t the window ([`FrameWindow`]) drops the frames behind it and takes
//! the next ones from the source, each prepared once (`prepare.rs`). The frames in the window
//! get their renormalised weights w_k ([`crate::time`]) and, for the balance residuals, their
//! rates ẇ_k; the fields at the particles follow when fluctuations are taken there, then one
//! traversal (`scatter.rs` or `gather.rs`, chosen when the averager is built) gives the rows.
//!
//! A parallel run reads frames on a thread of its own, up to [`READ_AHEAD`] ahead, so that
//! reading and parsing overlap the averaging; with the item-major traversal, pass 1 is summed
//! frame by frame as the frames arrive (`scatter::Pass1`) and is used for the window only
//! when its frames and time-kernel values are exactly the window's, else pass 1 is done over
//! the window.

use super::prepare::{FrameGrids, PreparedFrame, Weighted};
use super::{scatter, Averager, Fluctuation};
use crate::error::CgError;
use crate::field::{Field, FieldTable};
use crate::kernel::TimeKernel;
use crate::time::{window_weights, FrameWindow, WindowError};
use grainfield_core::Frame;

/// An error of [`Averager::run`]: from the frame source or from the averaging.
#[derive(Debug)]
pub enum RunError<E> {
    /// The frame source failed.
    Source(E),
    /// The averaging failed.
    Average(CgError),
}

impl<E: std::fmt::Display> std::fmt::Display for RunError<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::Source(e) => write!(f, "{e}"),
            RunError::Average(e) => write!(f, "{e}"),
        }
    }
}

impl<E: std::fmt::Debug + std::fmt::Display> std::error::Error for RunError<E> {}

/// Progress events of [`Averager::run`].
#[derive(Clone, Copy, Debug)]
pub enum Progress {
    /// Averaging output time number `index` (of `total`) starts, with `frames` in its window.
    Time {
        /// Index of the output time.
        index: usize,
        /// Number of output times.
        total: usize,
        /// Frames in the window.
        frames: usize,
    },
    /// `done` probes of `total` finished for the current time.
    Probes {
        /// Probes finished.
        done: usize,
        /// Probes in all.
        total: usize,
    },
}

/// One window averaged, before its rows are made ([`Averager::window_output`]).
enum WindowOutput<'p> {
    /// The item-major traversal's sample index and sums by slot.
    Sums(&'p scatter::SampleIndex, Box<scatter::SlotSums<'p>>),
    /// The probe-major traversal's rows, made probe by probe.
    Rows(Vec<Vec<f64>>),
}

/// Frames a parallel [`Averager::run`] queues ahead of the averaging (read on a thread of
/// its own; one more may be in the reader's hands).
pub const READ_AHEAD: usize = 2;

impl Averager {
    /// [`Averager::average_window`], with pass 1 possibly done already frame by frame
    /// (`pass1`, used only when its frames and their f_k are exactly those the window's
    /// weights count, else pass 1 is done here); each probe's values extend `row_start(p)`.
    pub(super) fn average_window_with(
        &self,
        frames: &[&PreparedFrame],
        t: f64,
        pass1: Option<&scatter::Pass1>,
        row_start: &(dyn Fn(usize) -> Vec<f64> + Sync),
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<Vec<Vec<f64>>, CgError> {
        let output = self.window_output(frames, t, pass1, row_start, progress)?;
        Ok(self.window_rows(output, row_start))
    }

    /// The rows of a window's output.
    fn window_rows(&self, output: WindowOutput, row_start: &(dyn Fn(usize) -> Vec<f64> + Sync)) -> Vec<Vec<f64>> {
        match output {
            WindowOutput::Sums(index, sums) => self.scatter_rows(index, *sums, row_start),
            WindowOutput::Rows(rows) => rows,
        }
    }

    /// What averaging one window gives before its rows: the item-major traversal's sums by
    /// slot, which hold nothing of the frames, or the probe-major traversal's rows.
    fn window_output<'p>(
        &'p self,
        frames: &[&PreparedFrame],
        t: f64,
        pass1: Option<&'p scatter::Pass1>,
        row_start: &(dyn Fn(usize) -> Vec<f64> + Sync),
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<WindowOutput<'p>, CgError> {
        let mut order: Vec<&PreparedFrame> = frames.to_vec();
        order.sort_by(|a, b| a.frame.time.total_cmp(&b.frame.time));
        let times: Vec<f64> = order.iter().map(|f| f.frame.time).collect();
        let weights = window_weights(&self.time, t, &times)?;
        let rates = self.weight_rates(t, &times, &weights);
        let window: Vec<Weighted> = order
            .iter()
            .zip(weights.iter().zip(&rates))
            .filter(|(_, (w, r))| **w > 0.0 || **r != 0.0)
            .map(|(f, (w, r))| (*f, *w, *r))
            .collect();
        let rho_p = self.solid_density(&window[0].0.frame)?;
        let at_particle = match self.options.fluctuation {
            Fluctuation::AtParticle if self.needs.fluxes => Some(self.fields_at_particles(&window)),
            _ => None,
        };
        Ok(match &self.samples {
            Some(index) => {
                let counted: Vec<(f64, f64)> = (times.iter().zip(&weights))
                    .filter(|(_, w)| **w > 0.0)
                    .map(|(s, _)| (*s, self.time.value(*s - t)))
                    .collect();
                let pass1 = pass1.filter(|p| {
                    p.t.to_bits() == t.to_bits()
                        && p.added.len() == counted.len()
                        && p.added
                            .iter()
                            .zip(&counted)
                            .all(|(a, b)| (a.0.to_bits(), a.1.to_bits()) == (b.0.to_bits(), b.1.to_bits()))
                });
                WindowOutput::Sums(
                    index,
                    Box::new(self.scatter_sums_of_window(
                        index,
                        &window,
                        at_particle.as_deref(),
                        pass1,
                        rho_p,
                        progress,
                    )),
                )
            }
            None => WindowOutput::Rows(self.gather_rows(&window, at_particle.as_deref(), rho_p, row_start, progress)),
        })
    }

    /// dw_k/dt of the renormalised weights w_k = f(s_k − t)/Σ_j f(s_j − t):
    /// ẇ_k = (−f′(s_k − t) + w_k Σ_j f′(s_j − t)) / Σ_j f(s_j − t). Zero for a single frame.
    fn weight_rates(&self, t: f64, times: &[f64], weights: &[f64]) -> Vec<f64> {
        if !self.needs.balance || matches!(self.time, TimeKernel::None) {
            return vec![0.0; times.len()];
        }
        let inside = |k: usize| weights[k] > 0.0;
        let total: f64 = (0..times.len())
            .filter(|&k| inside(k))
            .map(|k| self.time.value(times[k] - t))
            .sum();
        let dtotal: f64 = (0..times.len())
            .filter(|&k| inside(k))
            .map(|k| self.time.derivative(times[k] - t))
            .sum();
        (0..times.len())
            .map(|k| {
                if inside(k) {
                    (-self.time.derivative(times[k] - t) + weights[k] * dtotal) / total
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// [`Averager::run`] and [`Averager::run_on_grids`]: on the calling thread when serial,
    /// else with a reader thread. Each frame comes with the grids to prepare it on, if any.
    pub(super) fn run_stream<E: Send>(
        &self,
        source: impl Iterator<Item = Result<(Frame, Option<FrameGrids>), E>> + Send,
        times: &[f64],
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<FieldTable, RunError<E>> {
        if !self.options.parallel {
            return self.run_frames(source, times, progress);
        }
        // Read ahead: a thread reads (and parses) the next frames while this one prepares
        // and averages. It stops at the first error it passes on, or when the averaging no
        // longer listens (the receiver is dropped when `run_frames` returns).
        std::thread::scope(|scope| {
            let (tx, rx) = std::sync::mpsc::sync_channel(READ_AHEAD);
            scope.spawn(move || {
                for item in source {
                    let failed = item.is_err();
                    if tx.send(item).is_err() || failed {
                        break;
                    }
                }
            });
            self.run_frames(rx.into_iter(), times, progress)
        })
    }

    /// The run loop on the calling thread: per output time, the window advanced over the
    /// source, then averaged.
    fn run_frames<E>(
        &self,
        source: impl Iterator<Item = Result<(Frame, Option<FrameGrids>), E>>,
        times: &[f64],
        progress: &(dyn Fn(Progress) + Sync),
    ) -> Result<FieldTable, RunError<E>> {
        let mut times = times.to_vec();
        times.sort_by(f64::total_cmp);
        let (columns, fields) = self.table_columns();
        let mut rows = Vec::with_capacity(times.len() * self.probes.len());
        let mut window: FrameWindow<PreparedFrame> = FrameWindow::new();
        // The window pulls a frame, then prepares it at once: the grids of the frame pulled
        // last are those of the frame being prepared.
        let grids = std::cell::Cell::new(None);
        let mut source = source.map(|item| {
            item.map(|(frame, g)| {
                grids.set(g);
                frame
            })
        });
        let half = self.time.half_width();
        for (ti, &t) in times.iter().enumerate() {
            // Item-major pass 1 frame by frame as frames arrive (a parallel run reads the next
            // ones meanwhile); the frames already held first, in time order.
            let mut pass1 = self
                .samples
                .as_ref()
                .filter(|_| !matches!(self.time, TimeKernel::None))
                .map(|index| scatter::Pass1::new(index, t, self.needs.density));
            if let (Some(index), Some(acc)) = (&self.samples, pass1.as_mut()) {
                for pf in window.frames() {
                    self.pass1_add_frame(index, acc, pf);
                }
            }
            let mut prepare = |f: Frame| {
                let pf = self.prepare_frame_on(f, grids.get().as_ref())?;
                if let (Some(index), Some(acc)) = (&self.samples, pass1.as_mut()) {
                    self.pass1_add_frame(index, acc, &pf);
                }
                Ok(pf)
            };
            window
                .advance(t, half, &mut source, &mut prepare, |p| p.frame.time)
                .map_err(|e| match e {
                    WindowError::Source(e) => RunError::Source(e),
                    WindowError::Order(e) => RunError::Average(e),
                })?;
            let frames: Vec<&PreparedFrame> = window.frames().collect();
            progress(Progress::Time {
                index: ti,
                total: times.len(),
                frames: frames.len(),
            });
            let n = self.probes.len();
            // Each row is allocated once, at its full width, and its values written into it.
            let row_start = |p: usize| {
                let mut row = Vec::with_capacity(columns.len());
                row.push(t);
                row.extend_from_slice(self.probes.coords(p));
                row
            };
            let output = self
                .window_output(&frames, t, pass1.as_ref(), &row_start, &|done| {
                    progress(Progress::Probes { done, total: n })
                })
                .map_err(RunError::Average)?;
            if ti + 1 == times.len() {
                // After the last output time nothing needs the window's frames: they go
                // before the rows, which take their place.
                drop(frames);
                window = FrameWindow::new();
            }
            rows.extend(self.window_rows(output, &row_start));
        }
        Ok(crate::field::table(columns, rows, fields))
    }

    /// [`Averager::columns`].
    pub(super) fn table_columns(&self) -> (Vec<String>, Vec<(Field, usize)>) {
        let mut columns = vec!["t".to_string()];
        columns.extend(self.probes.coord_names().iter().map(|s| s.to_string()));
        let mut fields = Vec::new();
        for f in &self.options.fields {
            fields.push((*f, columns.len()));
            columns.extend(f.columns(self.probes.components()));
        }
        (columns, fields)
    }
}
