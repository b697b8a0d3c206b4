//! Frames stream through `Averager::run`; a parallel run reads them on a thread of its own,
//! ahead of the averaging. These tests pin what a caller sees either way: the same table, the
//! source's error when a frame the window needs fails, no error for frames beyond the last
//! window.

mod common;

use common::{frame, particles_at, simple_cubic, Rng};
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
                *x += rng.vec(0.01);
                *v = rng.vec(0.1);
            }
            let mut f = frame(ps);
            f.step = k;
            f.time = k as f64;
            f
        })
        .collect()
}

/// Averages at t = 1 and 2 (uniform window of half-width 1.5) with the frames from `source`;
/// frame `fail` (if any) is an error instead.
fn run(parallel: bool, fail: Option<usize>) -> Result<FieldTable, RunError<String>> {
    let options = AveragerOptions {
        fields: vec![Field::Rho, Field::U, Field::T],
        parallel,
        ..Default::default()
    };
    let probes = ProbeSet::grid([0.5; 3], [3.5; 3], [4, 4, 4]).unwrap();
    let avg = Averager::new(
        SpaceKernel::gaussian(0.5).unwrap(),
        TimeKernel::uniform(1.5).unwrap(),
        probes,
        options,
    )
    .unwrap();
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
