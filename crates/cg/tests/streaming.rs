//! Frames stream through `Averager::run`; a parallel run reads them on a thread of its own,
//! ahead of the averaging. These tests pin what a caller sees either way: the same table, the
//! source's error when a frame the window needs fails, no error for frames beyond the last
//! window; and `run`'s pass 1, done frame by frame as the frames arrive, equals the window's
//! pass 1 (`Averager::average_window`) to round-off.

mod common;

use common::{frame, particles_at, simple_cubic, Rng, RngExt};
use grainfield_cg::averager::RunError;
use grainfield_cg::field::Field;
use grainfield_cg::kernel::{SpaceKernel, TimeKernel};
use grainfield_cg::{Averager, AveragerOptions, FieldTable, ProbeSet};
use grainfield_core::Frame;

/// Ten frames of a jittered lattice with random velocities, at t = 0, 1, …, 9.
fn frames() -> Vec<Frame> {
    let mut rng = Rng::new(7);
    (0..10)
        .map(|k| {
            let mut ps = particles_at(&simple_cubic(5, 1.0));
            for (x, v) in ps.position.iter_mut().zip(ps.velocity.iter_mut()) {
                *x += rng.normal_vec(0.01);
                *v = rng.normal_vec(0.1);
            }
            let mut f = frame(ps);
            f.step = k;
            f.time = k as f64;
            f
        })
        .collect()
}

fn averager(parallel: bool) -> Averager {
    let options = AveragerOptions {
        fields: vec![Field::Rho, Field::U, Field::T],
        parallel,
        ..Default::default()
    };
    let probes = ProbeSet::grid([0.5; 3], [3.5; 3], [4, 4, 4]).unwrap();
    Averager::new(
        SpaceKernel::gaussian(0.5).unwrap(),
        TimeKernel::johnson_sb(1.5, 1.0).unwrap(),
        probes,
        options,
    )
    .unwrap()
}

/// Averages at t = 1 and 2 (S_B time kernel of half-width 1.5) with the frames from `source`;
/// frame `fail` (if any) is an error instead.
fn run(parallel: bool, fail: Option<usize>) -> Result<FieldTable, RunError<String>> {
    let avg = averager(parallel);
    let source = frames().into_iter().enumerate().map(move |(k, f)| {
        if Some(k) == fail {
            Err(format!("frame {k} is broken"))
        } else {
            Ok(f)
        }
    });
    avg.run(source, &[1.0, 2.0], &|_| {})
}

#[test]
fn parallel_reading_ahead_gives_the_serial_table_and_errors() {
    let serial = run(false, None).unwrap();
    let parallel = run(true, None).unwrap();
    assert_eq!(serial.columns, parallel.columns);
    let bits = |t: &FieldTable| t.rows.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&serial), bits(&parallel), "serial and parallel tables differ");
    assert!(serial.rows.iter().flatten().all(|v| v.is_finite()));

    // A frame inside a window fails: both report the source's error.
    for parallel in [false, true] {
        match run(parallel, Some(2)) {
            Err(RunError::Source(e)) => assert_eq!(e, "frame 2 is broken"),
            other => panic!(
                "parallel {parallel}: expected the source error, got {:?}",
                other.map(|t| t.rows.len())
            ),
        }
    }
    // A frame far beyond the last window (t = 2 + 1.5) fails: it is never needed, and the
    // reader thread, which reads at most two frames ahead, never reaches it either.
    for parallel in [false, true] {
        let t = run(parallel, Some(8)).unwrap_or_else(|e| panic!("parallel {parallel}: {e}"));
        assert_eq!(bits(&t), bits(&serial));
    }
}

#[test]
fn frame_by_frame_pass_one_equals_the_windows() {
    let table = run(true, None).unwrap();
    let avg = averager(true);
    let prepared: Vec<_> = frames().into_iter().map(|f| avg.prepare(f).unwrap()).collect();
    // The window of t = 1 (half-width 1.5): frames 0, 1, 2 (t = -0.5 … 2.5).
    let window: Vec<_> = prepared[..3].iter().collect();
    let rows = avg.average_window(&window, 1.0, &|_| {}).unwrap();
    let first = table.columns.iter().position(|c| c == "rho").unwrap();
    let (mut worst, mut same_bits) = (0.0f64, true);
    for (row, want) in table.rows.iter().filter(|r| r[0] == 1.0).zip(&rows) {
        for (a, b) in row[first..].iter().zip(want) {
            worst = worst.max((a - b).abs() / b.abs().max(1e-3));
            same_bits &= a.to_bits() == b.to_bits();
        }
    }
    assert!(
        worst < 1e-13,
        "frame-by-frame pass 1 differs from the window's by {worst:e}"
    );
    // It divides by the sum of the time weights at the end instead of weighting each frame by
    // its renormalised weight: the last bits differ (the S_B weights of the three frames do not
    // sum to 1 exactly). Equal bits would mean that `run` did not
    // take the frame-by-frame path.
    assert!(
        !same_bits,
        "run's table has the window pass's bits: frame-by-frame pass 1 not used"
    );
}
