//! LAMMPS dumps read for one time range (`grainfield_formats::open_frames_between`, what a
//! time group's reader uses under MPI, docs/mpi.md): the range's frames are the frames the
//! whole reading gives, bit for bit, and what lies outside the range is not parsed.
//!
//! Two layouts of the same frames of a synthetic walled bed (`grainfield_testkit::bed`,
//! written by `lammps_writer`): one file per step (`particles.<step>.dump`, the files chosen
//! by their first headers) and each input as one file holding every step (the frames before
//! the range passed over, headers read and rows unparsed).

use std::path::{Path, PathBuf};

use grainfield_core::Frame;
use grainfield_formats::lammps_writer::{write_frame, DumpSelection};
use grainfield_formats::{open_frames, open_frames_between, FrameFormat, InputConfig};
use grainfield_testkit::bed::{BedSpec, BedWalls};

const WALLS: usize = 3;
const TIMES: [f64; 6] = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5];

/// The bed's frames at [`TIMES`] (steps 0 … 5) written one file per step into `dir/steps`
/// and concatenated into one file per input in `dir/single`.
fn write_both_layouts(dir: &Path) {
    let bed = BedSpec {
        sites: [4, 3, 3],
        periodic: [false; 3],
        walls: BedWalls::Planes,
        seed: 31,
    };
    let (steps, single) = (dir.join("steps"), dir.join("single"));
    std::fs::create_dir_all(&single).unwrap();
    for (k, &t) in TIMES.iter().enumerate() {
        let frame = bed.frame(k as i64, t);
        for file in write_frame(&steps, &frame, WALLS, None, DumpSelection::default()).unwrap() {
            let name = file.file_name().unwrap().to_string_lossy().into_owned();
            let table = name.split('.').next().unwrap().to_string();
            let text = std::fs::read_to_string(&file).unwrap();
            let whole = single.join(format!("{table}.dump"));
            let mut all = std::fs::read_to_string(&whole).unwrap_or_default();
            all.push_str(&text);
            std::fs::write(whole, all).unwrap();
        }
    }
}

/// The `[input]` table over `dir/sub`, `step` being `.*` (one file per step) or empty.
fn input(sub: &str, step: &str) -> InputConfig {
    let mut i = InputConfig::new(FrameFormat::Lammps, format!("{sub}/particles{step}.dump"));
    i.contacts = Some(format!("{sub}/contacts{step}.dump"));
    i.walls = (0..WALLS).map(|b| format!("{sub}/wall{b}{step}.dump")).collect();
    i
}

/// The steps of `frames`, for messages (a frame's own Debug text is thousands of lines).
fn steps(frames: &[Frame]) -> Vec<i64> {
    frames.iter().map(|f| f.step).collect()
}

/// `got` is `expected` frame for frame, every value bit for bit.
fn assert_same_frames(got: &[Frame], expected: &[Frame], what: &str) {
    assert_eq!(steps(got), steps(expected), "{what}: the steps");
    assert!(got == expected, "{what}: the frames differ from the whole reading's");
}

fn read_all(input: &InputConfig, dir: &Path) -> Vec<Frame> {
    open_frames(input, dir).unwrap().collect::<Result<_, _>>().unwrap()
}

fn read_between(input: &InputConfig, dir: &Path, lo: f64, hi: f64) -> Result<Vec<Frame>, String> {
    let frames = open_frames_between(input, dir, lo, hi)
        .unwrap()
        .expect("LAMMPS reads by time");
    frames.collect::<Result<_, _>>().map_err(|e| e.to_string())
}

/// Makes the last row's last value of `path` unreadable; the `name:line` of that row.
fn spoil_last_row(path: &Path) -> String {
    grainfield_testkit::dump_edit::replace_last_value(path, |_| "x".into())
}

// Proves: in both layouts the frames of a range are exactly the frames of the whole reading
// whose time lies in it (widened ranges, a range between two frames, one past the end).
#[test]
fn a_range_gives_the_whole_readings_frames_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    write_both_layouts(dir.path());
    let all = read_all(&input("steps", ".*"), dir.path());
    assert_eq!(all.len(), TIMES.len());
    for (sub, step) in [("steps", ".*"), ("single", "")] {
        let inp = input(sub, step);
        assert_same_frames(&read_all(&inp, dir.path()), &all, &format!("{sub}: the whole reading"));
        for (lo, hi) in [(0.15, 0.35), (-1.0, 0.0), (0.12, 0.18), (0.45, 9.0), (0.0, 0.5)] {
            let got = read_between(&inp, dir.path(), lo, hi).unwrap();
            let expected: Vec<Frame> = all.iter().filter(|f| (lo..=hi).contains(&f.time)).cloned().collect();
            assert_same_frames(&got, &expected, &format!("{sub}: frames of [{lo}, {hi}]"));
        }
    }
}

// Proves: a row outside the range is not parsed (a bad value there passes unseen, where the
// whole reading refuses it), and a bad row inside the range is refused with its file and
// line as the whole reading refuses it.
#[test]
fn rows_outside_the_range_are_not_parsed() {
    let dir = tempfile::tempdir().unwrap();
    write_both_layouts(dir.path());
    let all = read_all(&input("steps", ".*"), dir.path());
    // One file per step: step 1 is spoilt, and the range [0.25, 0.45] does not open it.
    let outside = spoil_last_row(&dir.path().join("steps/particles.1.dump"));
    let whole = open_frames(&input("steps", ".*"), dir.path())
        .unwrap()
        .collect::<Result<Vec<_>, _>>()
        .unwrap_err()
        .to_string();
    assert!(whole.contains(&outside), "{whole}");
    let got = read_between(&input("steps", ".*"), dir.path(), 0.25, 0.45).unwrap();
    assert_same_frames(&got, &all[3..5], "steps 3 and 4");

    let inside = spoil_last_row(&dir.path().join("steps/contacts.4.dump"));
    let e = read_between(&input("steps", ".*"), dir.path(), 0.25, 0.45).unwrap_err();
    assert!(e.contains(&inside), "{e}");

    // The single file: its last frame (t = 0.5) is spoilt; a range before it never reads it.
    let last = spoil_last_row(&dir.path().join("single/particles.dump"));
    let got = read_between(&input("single", ""), dir.path(), 0.0, 0.45).unwrap();
    assert_same_frames(&got, &all[..5], "steps 0 to 4 of the single files");
    let e = read_between(&input("single", ""), dir.path(), 0.45, 0.6).unwrap_err();
    assert!(e.contains(&last), "{e}");
}

// Proves: the frames passed over are still matched across the inputs by their headers: a
// contact file whose skipped frame has another step is refused, naming both files.
#[test]
fn skipped_frames_are_matched_by_step() {
    let dir = tempfile::tempdir().unwrap();
    write_both_layouts(dir.path());
    let contacts: PathBuf = dir.path().join("single/contacts.dump");
    let text = std::fs::read_to_string(&contacts).unwrap();
    std::fs::write(
        &contacts,
        text.replacen("ITEM: TIMESTEP\n1\n", "ITEM: TIMESTEP\n9\n", 1),
    )
    .unwrap();
    let e = read_between(&input("single", ""), dir.path(), 0.35, 0.45).unwrap_err();
    assert!(e.contains("particles.dump") && e.contains("contacts.dump"), "{e}");
}

/// Every frame of the range as `readers` readers sharing it see them: per frame, the reader
/// that read it and the frame.
fn read_shared(inp: &InputConfig, dir: &Path, lo: f64, hi: f64, readers: usize) -> Vec<(usize, Frame)> {
    let views: Vec<Vec<Option<Frame>>> = (0..readers)
        .map(|reader| {
            let share = grainfield_formats::RangeShare { reader, readers };
            let frames = grainfield_formats::open_shared_frames_between(inp, dir, lo, hi, share)
                .unwrap()
                .unwrap();
            frames.collect::<Result<_, _>>().unwrap()
        })
        .collect();
    let n = views[0].len();
    assert!(
        views.iter().all(|v| v.len() == n),
        "every reader sees every frame of the range"
    );
    (0..n)
        .map(|j| {
            let own: Vec<(usize, &Frame)> = views
                .iter()
                .enumerate()
                .filter_map(|(r, v)| v[j].as_ref().map(|f| (r, f)))
                .collect();
            assert_eq!(own.len(), 1, "frame {j} is read by exactly one reader");
            (own[0].0, own[0].1.clone())
        })
        .collect()
}

// Proves: readers sharing a range each read frame j when j % readers is theirs, and the
// frames they read together are the range's frames bit for bit, in both layouts.
#[test]
fn readers_sharing_a_range_read_every_frame_once() {
    let dir = tempfile::tempdir().unwrap();
    write_both_layouts(dir.path());
    let all = read_all(&input("steps", ".*"), dir.path());
    for (sub, step) in [("steps", ".*"), ("single", "")] {
        for readers in [2, 3] {
            let shared = read_shared(&input(sub, step), dir.path(), 0.05, 0.45, readers);
            let by: Vec<usize> = shared.iter().map(|(r, _)| *r).collect();
            let expected_by: Vec<usize> = (0..4).map(|j| j % readers).collect();
            assert_eq!(by, expected_by, "{sub}, {readers} readers");
            let frames: Vec<Frame> = shared.into_iter().map(|(_, f)| f).collect();
            assert_same_frames(&frames, &all[1..5], &format!("{sub}, {readers} readers"));
        }
    }
}
