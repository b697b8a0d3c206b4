//! Time averaging over frames (docs/method.md §7).
//!
//! The time integral ∫ ds of the space–time average is replaced by Σ_k w_k over the frames
//! s_k inside the window (t − L_t, t + L_t), with w_k = f(s_k − t) renormalised so that
//! Σ_k w_k = 1 (renormalising removes the quadrature error of Σ f Δs − 1: 3e-7 at Δs = 0.1,
//! 4e-4 at Δs = 0.5 for S_B L_t = 4, σ_t = 1). With [`TimeKernel::None`] the frame at exactly
//! the output time gets weight 1.
//!
//! [`FrameWindow`] streams frames through: it holds only the frames inside the current
//! window, pulls more from the source as the output time advances and drops those left behind.

use crate::error::CgError;
use crate::kernel::TimeKernel;
use std::collections::VecDeque;

/// Relative tolerance for matching frame times against window edges and output times.
const TIME_TOL: f64 = 1e-9;

fn time_eps(t: f64) -> f64 {
    TIME_TOL * t.abs().max(1.0)
}

/// Renormalised weights of the frames at `times` (ascending) for output time `t`. Frames
/// outside the support get weight 0. Errors when the frames do not cover the window: a gap
/// at its start or end, or inside it, wider than 1.5 × the typical frame spacing.
pub fn window_weights(kernel: &TimeKernel, t: f64, times: &[f64]) -> Result<Vec<f64>, CgError> {
    if matches!(kernel, TimeKernel::None) {
        let eps = time_eps(t);
        let hit = times.iter().position(|s| (s - t).abs() <= eps).ok_or_else(|| {
            CgError::TimeWindow(format!(
                "time kernel 'none' needs a frame at exactly t = {t}; {}",
                nearest(times, t)
            ))
        })?;
        let mut w = vec![0.0; times.len()];
        w[hit] = 1.0;
        return Ok(w);
    }
    let l = kernel.half_width();
    let (a, b) = (t - l, t + l);
    let eps = time_eps(t.abs() + l);
    let inside: Vec<usize> = (0..times.len())
        .filter(|&k| times[k] >= a - eps && times[k] <= b + eps)
        .collect();
    if inside.len() < 2 {
        return Err(CgError::TimeWindow(format!(
            "window [{a}, {b}] around t = {t} holds {} frame(s); at least 2 are needed ({})",
            inside.len(),
            nearest(times, t)
        )));
    }
    let win: Vec<f64> = inside.iter().map(|&k| times[k]).collect();
    let mut gaps: Vec<f64> = win.windows(2).map(|p| p[1] - p[0]).collect();
    gaps.sort_by(f64::total_cmp);
    let spacing = gaps[gaps.len() / 2];
    let allowed = 1.5 * spacing + eps;
    if win[0] - a > allowed.max(spacing + eps) {
        return Err(CgError::TimeWindow(format!(
            "window [{a}, {b}] around t = {t} is not covered: the first frame is at {} (gap of {} at the start; frame spacing {spacing})",
            win[0],
            win[0] - a
        )));
    }
    if b - win[win.len() - 1] > allowed.max(spacing + eps) {
        return Err(CgError::TimeWindow(format!(
            "window [{a}, {b}] around t = {t} is not covered: the last frame is at {} (gap of {} at the end; frame spacing {spacing})",
            win[win.len() - 1],
            b - win[win.len() - 1]
        )));
    }
    if let Some(p) = win.windows(2).find(|p| p[1] - p[0] > allowed) {
        return Err(CgError::TimeWindow(format!(
            "window [{a}, {b}] around t = {t} has a gap between the frames at {} and {} ({} against a spacing of {spacing})",
            p[0],
            p[1],
            p[1] - p[0]
        )));
    }
    let mut w = vec![0.0; times.len()];
    let mut total = 0.0;
    for &k in &inside {
        w[k] = kernel.value(times[k] - t);
        total += w[k];
    }
    if total.is_nan() || total <= 0.0 {
        return Err(CgError::TimeWindow(format!(
            "all frame weights vanish in the window around t = {t}"
        )));
    }
    for x in &mut w {
        *x /= total;
    }
    Ok(w)
}

/// The frames held around `t`, for messages (times shown to 12 significant digits, so that
/// step × timestep round-off does not show).
fn nearest(times: &[f64], t: f64) -> String {
    let show = |x: f64| format!("{}", format!("{x:.11e}").parse::<f64>().unwrap_or(x));
    let k = times.partition_point(|s| *s < t);
    match (k.checked_sub(1).map(|i| times[i]), times.get(k)) {
        (None, None) => "no frames are held".into(),
        (Some(a), None) => format!("the last frame is at {}", show(a)),
        (None, Some(b)) => format!("the next frame is at {}", show(*b)),
        (Some(a), Some(b)) => format!("the frames around it are at {} and {}", show(a), show(*b)),
    }
}

/// A streaming window of prepared frames, in time order.
///
/// `T` is whatever the averager keeps per frame (the frame plus its cell lists); `time_of`
/// gives its time. Memory holds only the frames inside the current window.
pub struct FrameWindow<T> {
    frames: VecDeque<T>,
    exhausted: bool,
    last_time: f64,
}

impl<T> Default for FrameWindow<T> {
    fn default() -> Self {
        FrameWindow {
            frames: VecDeque::new(),
            exhausted: false,
            last_time: f64::NEG_INFINITY,
        }
    }
}

impl<T> FrameWindow<T> {
    /// An empty window.
    pub fn new() -> Self {
        Self::default()
    }

    /// Moves the window to [t − half_width, t + half_width]: drops older frames and pulls
    /// frames from `source` (preparing each with `prepare`) until one lies past the window's
    /// end or the source ends. Frames must arrive in increasing time.
    pub fn advance<E>(
        &mut self,
        t: f64,
        half_width: f64,
        source: &mut dyn Iterator<Item = Result<grainfield_core::Frame, E>>,
        prepare: &mut dyn FnMut(grainfield_core::Frame) -> Result<T, CgError>,
        time_of: impl Fn(&T) -> f64,
    ) -> Result<(), WindowError<E>> {
        let eps = time_eps(t.abs() + half_width);
        while let Some(front) = self.frames.front() {
            if time_of(front) < t - half_width - eps {
                self.frames.pop_front();
            } else {
                break;
            }
        }
        while !self.exhausted && self.last_time <= t + half_width + eps {
            match source.next() {
                None => self.exhausted = true,
                Some(Err(e)) => return Err(WindowError::Source(e)),
                Some(Ok(frame)) => {
                    if frame.time <= self.last_time {
                        return Err(WindowError::Order(CgError::Frames(format!(
                            "frame at t = {} (step {}) follows one at t = {}: frames must be in increasing time",
                            frame.time, frame.step, self.last_time
                        ))));
                    }
                    self.last_time = frame.time;
                    if frame.time >= t - half_width - eps {
                        self.frames.push_back(prepare(frame).map_err(WindowError::Order)?);
                    }
                }
            }
        }
        Ok(())
    }

    /// The frames now held, in time order.
    pub fn frames(&self) -> impl ExactSizeIterator<Item = &T> {
        self.frames.iter()
    }

    /// Number of frames held.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// True when no frame is held.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }
}

/// Why the window could not advance.
#[derive(Debug)]
pub enum WindowError<E> {
    /// The frame source failed.
    Source(E),
    /// Frames out of order, or a frame the averager refused.
    Order(CgError),
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/method.md §7: renormalised weights sum to 1; gaps are reported with their position.
    #[test]
    fn weights_renormalise_and_gaps_are_named() {
        let k = TimeKernel::uniform(1.0).unwrap();
        let times: Vec<f64> = (0..=40).map(|i| i as f64 * 0.1).collect();
        let w = window_weights(&k, 2.0, &times).unwrap();
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert_eq!(w[0], 0.0);
        let err = window_weights(&k, 0.5, &times).unwrap_err().to_string();
        assert!(err.contains("not covered") && err.contains("start"), "{err}");
        let mut gappy = times.clone();
        gappy.retain(|s| !(1.7..2.3).contains(s));
        let err = window_weights(&k, 2.0, &gappy).unwrap_err().to_string();
        assert!(
            err.contains("gap between the frames at 1.6") && err.contains("2.3"),
            "{err}"
        );
        let err = window_weights(&TimeKernel::None, 0.55, &times).unwrap_err().to_string();
        assert!(err.contains("around it are at 0.5 and 0.6"), "{err}");
        let w = window_weights(&TimeKernel::None, 0.5, &times).unwrap();
        assert_eq!(w[5], 1.0);
    }
}
