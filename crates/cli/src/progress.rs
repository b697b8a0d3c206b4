//! Terminal output of every subcommand: the log levels of `-q` / `-v` / `-vv`, the progress
//! bars, and the stage timings of `-vv`.
//!
//! Levels (`RUST_LOG` overrides them): `-q` errors only; default warnings and the one-line
//! summary each command ends with (target [`SUMMARY`]); `-v` info (the stages); `-vv` debug,
//! with the time each stage took ([`Stage`]).
//!
//! A bar is drawn only when stderr is a terminal and not with `-q`; it fits 80 columns (fixed
//! parts plus a message the callers keep short), and while one is shown every log line is
//! printed above it ([`BarWriter`] suspends the bar for the write), so logs never land inside
//! it.

use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The tracing target of the one-line summaries shown by default.
pub const SUMMARY: &str = "summary";

/// The bar being drawn, if any (log lines are written around it).
static ACTIVE: Mutex<Option<ProgressBar>> = Mutex::new(None);
/// `-q` was given.
static QUIET: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The bar template: 1 + 1 + 8 + 1 + 30 + 1 + 4 + 1 + 24 (the message, truncated) + 5 + the
/// eta (at most 4, e.g. `59s`, `23h`, `365d`) = 80 columns at most.
const TEMPLATE: &str = "{spinner} {elapsed_precise} {bar:30} {percent:>3}% {msg:24!} eta {eta}";

/// The `tracing` filter for `-q` (`quiet`) and `verbose` times `-v`.
pub fn filter_directives(quiet: bool, verbose: u8) -> &'static str {
    match (quiet, verbose) {
        (true, _) => "error",
        (false, 0) => "warn,summary=info",
        (false, 1) => "info",
        _ => "debug",
    }
}

/// Sets up logging to stderr for `-q` / `-v` (see the module head).
pub fn init_logging(quiet: bool, verbose: u8) {
    QUIET.store(quiet, std::sync::atomic::Ordering::Relaxed);
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(filter_directives(quiet, verbose)));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(|| BarWriter(Vec::new()))
        .with_ansi(std::io::stderr().is_terminal())
        .with_target(false)
        .init();
}

/// `-q` was given: print nothing but errors (not even the results a command echoes).
pub fn quiet() -> bool {
    QUIET.load(std::sync::atomic::Ordering::Relaxed)
}

/// A progress bar of `len` steps, hidden when stderr is not a terminal or with `-q`. Log
/// lines go above it until it is finished with [`finish`].
pub fn bar(len: u64) -> ProgressBar {
    let target = if quiet() || !std::io::stderr().is_terminal() {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    };
    let bar = ProgressBar::with_draw_target(Some(len), target);
    bar.set_style(ProgressStyle::with_template(TEMPLATE).expect("valid template"));
    *ACTIVE.lock().unwrap_or_else(|e| e.into_inner()) = Some(bar.clone());
    bar
}

/// Clears `bar` and writes log lines straight to stderr again.
pub fn finish(bar: &ProgressBar) {
    bar.finish_and_clear();
    *ACTIVE.lock().unwrap_or_else(|e| e.into_inner()) = None;
}

/// One log line, collected and written to stderr in one piece when dropped, with the active
/// bar (if any) suspended meanwhile.
pub struct BarWriter(Vec<u8>);

impl Write for BarWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Drop for BarWriter {
    fn drop(&mut self) {
        if self.0.is_empty() {
            return;
        }
        let active = ACTIVE.lock().unwrap_or_else(|e| e.into_inner()).clone();
        let write = || {
            let _ = std::io::stderr().lock().write_all(&self.0);
        };
        match active {
            Some(bar) => bar.suspend(write),
            None => write(),
        }
    }
}

/// A stage of a command, timed: `-vv` logs "NAME: S s" when it ends (is dropped).
pub struct Stage {
    name: String,
    started: Instant,
}

impl Stage {
    /// Starts timing the stage `name`.
    pub fn start(name: impl Into<String>) -> Self {
        Stage {
            name: name.into(),
            started: Instant::now(),
        }
    }
}

impl Drop for Stage {
    fn drop(&mut self) {
        tracing::debug!("stage {}: {:.3} s", self.name, self.started.elapsed().as_secs_f64());
    }
}

/// `n` and the noun, singular for one: `1 frame`, `2 frames`.
pub fn count(n: usize, singular: &str, plural: &str) -> String {
    format!("{n} {}", if n == 1 { singular } else { plural })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plurals() {
        assert_eq!(count(1, "frame", "frames"), "1 frame");
        assert_eq!(count(0, "frame", "frames"), "0 frames");
        assert_eq!(count(2, "frame", "frames"), "2 frames");
    }
}
