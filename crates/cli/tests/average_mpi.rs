//! `mpirun -np N grainfield average` writes the serial run's output bit for bit (docs/mpi.md):
//! the same fields.csv and VTK files, for N = 1 … 4, with the output times split over the
//! ranks and, with `--space-parts`, the probes of each frame too.
//!
//! The scenes are synthetic lattice beds (`grainfield_testkit::bed`) written as CSV frames:
//! a bed periodic in every direction (periodic ghosts, time averaging over three frames,
//! balance residuals), a bed between two side walls on a floor (Zhu–Yu rays, mirror images),
//! and a bed in a cylinder on a floor with cylindrical probes averaged over several frames.
//! Bit for bit holds because each rank's part of a frame is prepared on the whole frame's
//! cell-list grids, so every probe sums the same items in the same order as the serial run.
//!
//! These tests need the binary built with `--features mpi` and `mpirun` on the PATH; without
//! them they print why and pass, unless GRAINFIELD_REQUIRE_MPI=1 (set by .ci/run), when they
//! fail instead.

use grainfield_formats::registry::{create_writer, FrameFormat, WriteOptions};
use grainfield_testkit::bed::{BedSpec, BedWalls};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Whether MPI runs are possible here; `None` after printing why not (or a panic when they
/// are required).
fn mpi_available() -> Option<()> {
    let help = Command::new(env!("CARGO_BIN_EXE_grainfield"))
        .args(["average", "--help"])
        .output()
        .expect("running grainfield");
    let reason = if !String::from_utf8_lossy(&help.stdout).contains("--space-parts") {
        "the grainfield binary was built without the `mpi` feature (cargo test --features grainfield/mpi)"
    } else if Command::new("mpirun").arg("--version").output().is_err() {
        "mpirun is not on the PATH (Debian: apt-get install openmpi-bin libopenmpi-dev)"
    } else {
        return Some(());
    };
    if std::env::var("GRAINFIELD_REQUIRE_MPI").is_ok_and(|v| v == "1") {
        panic!("GRAINFIELD_REQUIRE_MPI=1 but {reason}");
    }
    eprintln!("skipping the MPI test: {reason}");
    None
}

/// Writes the frames of `bed` at `times` (steps 0, 1, …) as CSV frames `dir/bed.*.csv`.
fn write_bed(dir: &Path, bed: &BedSpec, times: &[f64]) {
    let mut w = create_writer(
        &dir.join("bed.particles.csv"),
        FrameFormat::Csv,
        &WriteOptions::default(),
    )
    .expect("creating the CSV frames");
    for (k, t) in times.iter().enumerate() {
        w.write_frame(&bed.frame(k as i64, *t)).expect("writing a frame");
    }
    w.finish().expect("finishing the CSV frames");
}

/// An average config over the CSV bed in its folder, with the given kernel, probes, boundary
/// and walls tables.
fn config(dir: &Path, body: &str) -> PathBuf {
    let text = format!(
        r#"version = 1

[input]
format = "csv"
particles = "bed.particles.csv"

{body}

[output]
dir = "out"
fields = ["rho", "u", "omega", "T", "T_kin", "T_c", "M", "K"]
units = "reduced"
formats = ["csv", "vtk"]
"#
    );
    let path = dir.join("average.toml");
    std::fs::write(&path, text).expect("writing the config");
    path
}

fn run(cmd: &mut Command) -> Output {
    cmd.env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMPI_MCA_rmaps_base_oversubscribe", "1")
        .output()
        .expect("running a command")
}

/// `grainfield -q average CONFIG --out OUT [extra]`, serially or under `mpirun -np ranks`.
fn average(config: &Path, out: &Path, ranks: Option<usize>, extra: &[&str]) -> Output {
    let bin = env!("CARGO_BIN_EXE_grainfield");
    let mut cmd = match ranks {
        None => Command::new(bin),
        Some(n) => {
            let mut c = Command::new("mpirun");
            // A hang fails the test instead of stalling it (mpirun kills the job).
            c.args(["--timeout", "120", "-np", &n.to_string(), "--oversubscribe", bin]);
            c
        }
    };
    cmd.args(["-q", "average"])
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(extra);
    run(&mut cmd)
}

/// The first line of a failed run's stderr without its `error: ` prefix: the message itself.
fn first_error_line(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr);
    err.lines()
        .next()
        .expect("a failed run prints its error")
        .trim_start_matches("error: ")
        .to_string()
}

/// Every file of folder `a` has a twin in `b`, and no more files; all but the run manifest
/// byte for byte.
fn assert_same_files(a: &Path, b: &Path, what: &str) {
    let names = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap_or_else(|e| panic!("{what}: reading {}: {e}", d.display()))
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    let (na, nb) = (names(a), names(b));
    assert_eq!(na, nb, "{what}: different files");
    assert!(na.iter().any(|n| n == "fields.csv") && na.iter().any(|n| n.ends_with(".pvd")));
    // The run manifest holds each run's own id (README "Output folders"); the rest must match.
    for n in na.iter().filter(|n| *n != "grainfield-run.toml") {
        let (x, y) = (std::fs::read(a.join(n)).unwrap(), std::fs::read(b.join(n)).unwrap());
        if x != y && n.ends_with(".csv") {
            let (x, y) = (String::from_utf8_lossy(&x), String::from_utf8_lossy(&y));
            let first = x.lines().zip(y.lines()).find(|(p, q)| p != q);
            panic!("{what}: {n} differs from the serial run's, first at {first:?}");
        }
        assert!(x == y, "{what}: {n} differs from the serial run's");
    }
}

/// The serial output of `config`, then under 1 … 4 ranks, each way of splitting the work:
/// the times first (the default), the probes of each frame (`--space-parts N`), both.
fn assert_mpi_equals_serial(dir: &Path, config: &Path) {
    let serial = dir.join("serial");
    let out = average(config, &serial, None, &["--threads", "1"]);
    assert!(
        out.status.success(),
        "serial run: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    for ranks in 1..=4usize {
        let mut splits = vec![vec![], vec!["--space-parts".to_string(), ranks.to_string()]];
        if ranks == 4 {
            splits.push(vec!["--space-parts".into(), "2".into()]);
        }
        for split in splits {
            let name = format!("np{ranks}{}", split.join(""));
            let mut extra: Vec<&str> = split.iter().map(String::as_str).collect();
            extra.extend(["--threads", "1"]);
            let got = dir.join(&name);
            let out = average(config, &got, Some(ranks), &extra);
            assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
            assert_same_files(&serial, &got, &name);
        }
    }
}

/// A bed periodic in x, y and z: periodic ghosts of particles and contacts across the faces
/// (the probe parts are z slabs, so a part's halo wraps around), time averaging over three
/// frames per output time, the balance residuals.
#[test]
fn periodic_bed_equals_serial_bit_for_bit() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    let bed = BedSpec {
        sites: [6, 6, 6],
        periodic: [true; 3],
        walls: BedWalls::None,
        seed: 11,
    };
    write_bed(dir.path(), &bed, &[0.0, 0.1, 0.2, 0.3, 0.4]);
    let config = config(
        dir.path(),
        r#"[kernel]
space = { type = "gaussian", w = 0.5 }
time = { type = "uniform", half_width = 0.15 }

[probes]
type = "grid"
min = [0.0, 0.0, 0.0]
max = [6.0, 6.0, 6.0]
n = [6, 6, 6]
times = [0.1, 0.2, 0.3]"#,
    );
    let text = std::fs::read_to_string(&config).unwrap();
    std::fs::write(
        &config,
        text.replace("units = \"reduced\"", "units = \"reduced\"\nbalance = true"),
    )
    .unwrap();
    assert_mpi_equals_serial(dir.path(), &config);
}

/// The walled bed's kernel, probes, boundary and walls (Zhu–Yu rays, mirror images), with
/// `images` of `[boundary]` as given.
fn walled_bed_tables(images: &str) -> String {
    format!(
        r#"[kernel]
space = {{ type = "johnson-sb", L = 1.5, sigma = 1.0 }}
time = {{ type = "none" }}

[probes]
type = "grid"
min = [0.0, 0.0, 0.0]
max = [6.0, 4.0, 4.0]
n = [12, 4, 8]
times = [0.0, 0.1]

[boundary]
treatment = "zhu-yu"
mirror = "volume-preserving"
images = "{images}"

[[walls]]
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]

[[walls]]
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [1.0, 0.0, 0.0]

[[walls]]
type = "plane"
point = [6.0, 0.0, 0.0]
normal = [-1.0, 0.0, 0.0]"#
    )
}

const WALLED_BED: BedSpec = BedSpec {
    sites: [6, 4, 4],
    periodic: [false; 3],
    walls: BedWalls::Planes,
    seed: 12,
};

/// The walled bed with images for every field (`images = "all"`: the frame extended by its
/// images, wall contacts as contacts with the image; docs/method.md §6): each rank extends
/// its part, and the parts reach the images of their probes.
#[test]
fn walled_bed_with_images_for_every_field_equals_serial_bit_for_bit() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    write_bed(dir.path(), &WALLED_BED, &[0.0, 0.1]);
    let config = config(dir.path(), &walled_bed_tables("all"));
    assert_mpi_equals_serial(dir.path(), &config);
}

/// Writes the bed's frames as LAMMPS dumps into `dir/single` (`lammps_writer`) and the same
/// dumps cut into the pieces of a 4-processor run, `dir/pieces/<table>.<step>.<piece>.dump`
/// (uneven blocks of rows, one empty; the contacts cut elsewhere than the particles, so a
/// piece's contacts name particles of other pieces).
fn write_bed_in_pieces(dir: &Path, bed: &BedSpec, times: &[f64]) {
    use grainfield_formats::lammps_writer::{write_frame, DumpSelection};
    use grainfield_testkit::dump_pieces::split_dump;
    let (single, pieces) = (dir.join("single"), dir.join("pieces"));
    std::fs::create_dir_all(&pieces).unwrap();
    for (k, t) in times.iter().enumerate() {
        let frame = bed.frame(k as i64, *t);
        let files = write_frame(&single, &frame, 3, None, DumpSelection::default()).unwrap();
        for file in files {
            let text = std::fs::read_to_string(&file).unwrap();
            let rows = text.lines().count();
            let cuts = if file.to_string_lossy().contains("particles") {
                vec![rows / 5, rows / 5, rows / 2]
            } else {
                vec![rows / 3, rows / 2, rows / 2]
            };
            let name = file.file_name().unwrap().to_string_lossy().into_owned();
            let stem = name.strip_suffix(".dump").unwrap();
            for (p, piece) in split_dump(&text, &cuts).into_iter().enumerate() {
                std::fs::write(pieces.join(format!("{stem}.{p}.dump")), piece).unwrap();
            }
        }
    }
}

/// The config of [`config`] reading LAMMPS dumps from `sub/` (`%`: the pieces), written to
/// the same `average.toml` (`fields.csv` names its config).
fn lammps_config(dir: &Path, sub: &str, piece: &str, body: &str) -> PathBuf {
    let path = config(dir, body);
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "format = \"csv\"\nparticles = \"bed.particles.csv\"",
        &format!(
            "format = \"lammps\"\nparticles = \"{sub}/particles.*{piece}.dump\"\ncontacts = \"{sub}/contacts.*{piece}.dump\"\nwalls = [\"{sub}/wall0.*{piece}.dump\", \"{sub}/wall1.*{piece}.dump\", \"{sub}/wall2.*{piece}.dump\"]"
        ),
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// LAMMPS dumps written per processor (`dump … file.*.%`): the pieces of each frame give the
/// single dump's output bit for bit, serially and under 1 … 4 ranks (rank 0 reads the pieces
/// as the serial run does).
#[test]
fn lammps_pieces_equal_the_single_dump_bit_for_bit() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    write_bed_in_pieces(dir.path(), &WALLED_BED, &[0.0, 0.1]);
    let tables = walled_bed_tables("densities");
    let single = lammps_config(dir.path(), "single", "", &tables);
    let reference = dir.path().join("single-serial");
    let out = average(&single, &reference, None, &["--threads", "1"]);
    assert!(
        out.status.success(),
        "single dump: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let pieces = lammps_config(dir.path(), "pieces", ".%", &tables);
    let serial = dir.path().join("pieces-serial");
    let out = average(&pieces, &serial, None, &["--threads", "1"]);
    assert!(out.status.success(), "pieces: {}", String::from_utf8_lossy(&out.stderr));
    assert_same_files(&reference, &serial, "pieces, serial");
    for ranks in 1..=4usize {
        let got = dir.path().join(format!("pieces-np{ranks}"));
        let out = average(
            &pieces,
            &got,
            Some(ranks),
            &["--space-parts", &ranks.to_string(), "--threads", "1"],
        );
        assert!(
            out.status.success(),
            "np{ranks}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_same_files(&reference, &got, &format!("pieces, np{ranks}"));
    }
}

/// Makes the mass of the last row of the dump `path` negative; `name:line` of that row.
fn negate_last_mass(path: &Path) -> String {
    grainfield_testkit::dump_edit::replace_last_value(path, |mass| format!("-{mass}"))
}

/// The walled bed's tables over seven frames (t = 0, 0.1, …, 0.6), with the time kernel
/// and output times given.
fn walled_bed_tables_over(time: &str, times: &str) -> String {
    walled_bed_tables("densities")
        .replace("time = { type = \"none\" }", &format!("time = {time}"))
        .replace("times = [0.0, 0.1]", &format!("times = {times}"))
}

/// LAMMPS dumps one file per step and processor (`dump … file.*.%`), with time averaging over
/// three frames at four output times: the first rank of each time group reads only its
/// group's files (found by their first headers) and averages them, or feeds its group's
/// ranks their parts; under every split the output is the serial one bit for bit.
#[test]
fn lammps_step_files_read_by_their_groups_equal_serial_bit_for_bit() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    write_bed_in_pieces(dir.path(), &WALLED_BED, &[0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
    let tables = walled_bed_tables_over("{ type = \"uniform\", half_width = 0.15 }", "[0.1, 0.2, 0.4, 0.5]");
    let config = lammps_config(dir.path(), "pieces", ".%", &tables);
    assert_mpi_equals_serial(dir.path(), &config);
}

/// The per-step dumps of `dir/single` (as [`write_bed_in_pieces`] writes them) concatenated
/// into one file per table holding every step, `dir/one/<table>.dump`, as a LAMMPS `dump`
/// without `*` writes them.
fn join_steps(dir: &Path, steps: usize) {
    let one = dir.join("one");
    std::fs::create_dir_all(&one).unwrap();
    for table in ["particles", "contacts", "wall0", "wall1", "wall2"] {
        let text: String = (0..steps)
            .map(|k| std::fs::read_to_string(dir.join(format!("single/{table}.{k}.dump"))).unwrap())
            .collect();
        std::fs::write(one.join(format!("{table}.dump")), text).unwrap();
    }
}

/// LAMMPS dumps holding every step in one file per table: each time group's reader passes
/// over the frames before its windows unparsed; under every split the output is the serial
/// one bit for bit.
#[test]
fn a_lammps_dump_of_every_step_read_by_the_groups_equals_serial_bit_for_bit() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    write_bed_in_pieces(dir.path(), &WALLED_BED, &[0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
    join_steps(dir.path(), 7);
    let tables = walled_bed_tables_over("{ type = \"uniform\", half_width = 0.15 }", "[0.1, 0.2, 0.4, 0.5]");
    let config = lammps_config(dir.path(), "one", "", &tables);
    let text = std::fs::read_to_string(&config).unwrap().replace(".*.dump", ".dump");
    std::fs::write(&config, text).unwrap();
    assert_mpi_equals_serial(dir.path(), &config);
}

/// A group's reader opens only its group's files: with a piece of a step that no window
/// needs made bad (t = 0.3; output times 0.1 and 0.5 without time averaging), the serial run,
/// which reads every step up to its last window, refuses it; on two ranks (one time each)
/// and on four (two groups of two ranks, each fed by its first rank) the output is the
/// serial output of the intact files. A bad piece inside group 1's window is then reported
/// once, by that group's reader, rank 2, with the serial run's message, and no rank hangs.
#[test]
fn group_readers_read_only_their_groups_step_files() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    write_bed_in_pieces(dir.path(), &WALLED_BED, &[0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
    let tables = walled_bed_tables_over("{ type = \"none\" }", "[0.1, 0.5]");
    let config = lammps_config(dir.path(), "pieces", ".%", &tables);
    let serial = dir.path().join("serial");
    let out = average(&config, &serial, None, &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    let step_3 = dir.path().join("pieces/particles.3.2.dump");
    let intact = std::fs::read(&step_3).unwrap();
    let outside = negate_last_mass(&step_3);
    let out = average(&config, &dir.path().join("serial-bad"), None, &[]);
    assert!(
        first_error_line(&out).contains(&outside),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for (ranks, split) in [(2, "1"), (4, "2")] {
        let got = dir.path().join(format!("np{ranks}"));
        let out = average(&config, &got, Some(ranks), &["--space-parts", split]);
        assert!(
            out.status.success(),
            "np{ranks}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_same_files(&serial, &got, &format!("np{ranks} over a bad step no window needs"));
    }

    std::fs::write(&step_3, intact).unwrap();
    let inside = negate_last_mass(&dir.path().join("pieces/particles.5.2.dump"));
    let out = average(&config, &dir.path().join("serial-bad-5"), None, &[]);
    let message = first_error_line(&out);
    assert!(message.contains(&inside), "{message}");
    let out = average(&config, &dir.path().join("np4-bad"), Some(4), &["--space-parts", "2"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the run over a bad step 5 succeeded: {err}");
    assert!(
        err.contains(&format!("rank 2: {message}")),
        "expected «rank 2: {message}» in:\n{err}"
    );
    assert_eq!(err.matches(&inside).count(), 1, "printed once:\n{err}");
    assert!(!dir.path().join("np4-bad").join("fields.csv").exists());
}

/// A bad piece (a negative mass in piece 2 at step 1) is named by its file, serially and
/// under MPI, where the reader of that step reports it.
#[test]
fn a_bad_piece_names_its_file() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    write_bed_in_pieces(dir.path(), &WALLED_BED, &[0.0, 0.1]);
    let where_ = negate_last_mass(&dir.path().join("pieces/particles.1.2.dump"));
    let pieces = lammps_config(dir.path(), "pieces", ".%", &walled_bed_tables("densities"));
    let serial = average(&pieces, &dir.path().join("serial"), None, &[]);
    let err = String::from_utf8_lossy(&serial.stderr);
    assert!(!serial.status.success() && err.contains(&where_), "serial: {err}");
    let out = average(&pieces, &dir.path().join("np2"), Some(2), &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains(&where_), "np2: {err}");
    assert_eq!(err.matches(&where_).count(), 1, "printed once:\n{err}");
}

/// A bed between the side walls x = 0 and x = 6 on a floor: Zhu–Yu boundary rays and mirror
/// images (with corner images), two frames without time averaging.
#[test]
fn walled_bed_with_images_and_rays_equals_serial_bit_for_bit() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    write_bed(dir.path(), &WALLED_BED, &[0.0, 0.1]);
    let config = config(dir.path(), &walled_bed_tables("densities"));
    assert_mpi_equals_serial(dir.path(), &config);
}

/// The hopper case: a bed in a cylinder of radius 2.5 on a floor, cylindrical probes (rings
/// averaged over θ) and a time window of three frames per output time.
#[test]
fn cylindrical_hopper_with_time_averaging_equals_serial_bit_for_bit() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    let bed = BedSpec {
        sites: [6, 6, 4],
        periodic: [false; 3],
        walls: BedWalls::Cylinder(2.5),
        seed: 13,
    };
    write_bed(dir.path(), &bed, &[0.0, 0.1, 0.2, 0.3, 0.4, 0.5]);
    let config = config(
        dir.path(),
        r#"[kernel]
space = { type = "johnson-sb", L = 1.5, sigma = 1.0 }
time = { type = "uniform", half_width = 0.15 }

[probes]
type = "cylindrical"
origin = [3.0, 3.0, 0.0]
axis = [0.0, 0.0, 1.0]
r = [0.0, 2.5, 6]
z = [0.5, 3.5, 4]
mode = "azimuthal"
n_theta = 16
times = [0.1, 0.2, 0.3, 0.4]

[boundary]
treatment = "zhu-yu"
mirror = "volume-preserving"

[[walls]]
type = "cylinder"
origin = [3.0, 3.0, 0.0]
axis = [0.0, 0.0, 1.0]
radius = 2.5

[[walls]]
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]"#,
    );
    assert_mpi_equals_serial(dir.path(), &config);
}

/// Partial fields by species (docs/method.md §13) on the two-species example: a real LAMMPS
/// frame with `type`, species 2 averaged, contacts with species 1 as contact ends, wall
/// contacts in the fabric, density images in the cylinder. Each rank's part keeps its
/// particles' species (one output time: under the time split the other ranks have none).
#[test]
fn two_species_example_equals_serial_bit_for_bit() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let example = examples.join("lammps-two-species");
    let text = std::fs::read_to_string(example.join("average.toml")).unwrap();
    // Its paths made absolute, and the VTK files written too (the comparison wants both).
    let text = text
        .replace("\"particles.dump\"", &format!("{:?}", example.join("particles.dump")))
        .replace(
            "\"../lammps-small-hopper/",
            &format!("\"{}/", examples.join("lammps-small-hopper").display()),
        )
        .replace("[output]\n", "[output]\nformats = [\"csv\", \"vtk\"]\n");
    assert!(text.contains("formats = [\"csv\", \"vtk\"]") && !text.contains("\"../"));
    let config = dir.path().join("species.toml");
    std::fs::write(&config, text).unwrap();
    assert_mpi_equals_serial(dir.path(), &config);
}

/// Writes the frames of `bed` at `times` as the binary file `dir/bed.gfb`.
fn write_bed_binary(dir: &Path, bed: &BedSpec, times: &[f64]) {
    let mut w = create_writer(&dir.join("bed.gfb"), FrameFormat::Binary, &WriteOptions::default()).unwrap();
    for (k, t) in times.iter().enumerate() {
        w.write_frame(&bed.frame(k as i64, *t)).unwrap();
    }
    w.finish().unwrap();
}

/// The config of [`config`] over `dir/bed.gfb`.
fn binary_config(dir: &Path, body: &str) -> PathBuf {
    let path = config(dir, body);
    let text = std::fs::read_to_string(&path).unwrap().replace(
        "format = \"csv\"\nparticles = \"bed.particles.csv\"",
        "format = \"binary\"\nparticles = \"bed.gfb\"",
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// The periodic bed's tables over seven frames, time averaging over three frames at four
/// output times.
const PERIODIC_TABLES: &str = r#"[kernel]
space = { type = "gaussian", w = 0.5 }
time = { type = "uniform", half_width = 0.15 }

[probes]
type = "grid"
min = [0.0, 0.0, 0.0]
max = [6.0, 6.0, 6.0]
n = [6, 6, 6]
times = [0.1, 0.2, 0.4, 0.5]"#;

const PERIODIC_BED: BedSpec = BedSpec {
    sites: [6, 6, 6],
    periodic: [true; 3],
    walls: BedWalls::None,
    seed: 17,
};

/// Binary frames: with the times split (one rank per time group) every rank reads its own
/// windows' frames from the file by their header times; with the probes split rank 0 reads
/// and sends the parts. Both give the serial output bit for bit.
#[test]
fn binary_frames_read_by_their_ranks_equal_serial_bit_for_bit() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    write_bed_binary(dir.path(), &PERIODIC_BED, &[0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]);
    let config = binary_config(dir.path(), PERIODIC_TABLES);
    assert_mpi_equals_serial(dir.path(), &config);
}

/// A rank reading its own frames decodes only its windows' frames: with a frame that no
/// window needs made corrupt (its CRC-32 fails), the run on two ranks, one output time each,
/// still writes the output of the intact file. (The serial run reads every frame up to its
/// last window and refuses the file.)
#[test]
fn ranks_reading_their_own_frames_skip_the_others() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    let times = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6];
    write_bed_binary(dir.path(), &PERIODIC_BED, &times);
    let tables = PERIODIC_TABLES
        .replace("{ type = \"uniform\", half_width = 0.15 }", "{ type = \"none\" }")
        .replace("times = [0.1, 0.2, 0.4, 0.5]", "times = [0.1, 0.5]");
    let config = binary_config(dir.path(), &tables);
    let serial = dir.path().join("serial");
    let out = average(&config, &serial, None, &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // Frame 3 (t = 0.3) is in no window.
    corrupt_frame(&dir.path().join("bed.gfb"), 3);
    let out = average(&config, &dir.path().join("serial-corrupt"), None, &[]);
    assert!(!out.status.success(), "the serial run reads frame 3");
    assert!(first_error_line(&out).contains("CRC-32"), "{}", first_error_line(&out));
    let got = dir.path().join("np2");
    let out = average(&config, &got, Some(2), &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_same_files(&serial, &got, "np2 over the file with frame 3 corrupt");
}

/// A 4 × 4 × 3 bed periodic in x and y on a floor (the error tests' small scene).
fn floor_bed(seed: u64) -> BedSpec {
    BedSpec {
        sites: [4, 4, 3],
        periodic: [true, true, false],
        walls: BedWalls::Planes,
        seed,
    }
}

/// The floor bed's tables: a Gaussian kernel, the time kernel and probes given, Zhu–Yu rays
/// from the floor.
fn floor_bed_tables(time: &str, probes: &str) -> String {
    format!(
        r#"[kernel]
space = {{ type = "gaussian", w = 0.5 }}
time = {time}

[probes]
{probes}

[boundary]
treatment = "zhu-yu"

[[walls]]
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]"#
    )
}

/// The floor bed's 4 × 4 × 3 grid of probes at `times`.
fn floor_bed_grid(times: &str) -> String {
    format!("type = \"grid\"\nmin = [0.0, 0.0, 0.0]\nmax = [4.0, 4.0, 3.0]\nn = [4, 4, 3]\ntimes = {times}")
}

/// Flips a byte in the body of frame `k` of the binary file `gfb` (its CRC-32 then fails).
fn corrupt_frame(gfb: &Path, k: usize) {
    let at = grainfield_formats::binary::BinaryFrames::open(gfb)
        .unwrap()
        .offset(k)
        .unwrap();
    let mut bytes = std::fs::read(gfb).unwrap();
    bytes[at as usize + 200] ^= 0x40;
    std::fs::write(gfb, bytes).unwrap();
}

/// Four probe parts over two probes: ranks 2 and 3 hold none, receive no frames and still
/// take part; the output is the serial one.
#[test]
fn ranks_without_probes_take_part() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    write_bed(dir.path(), &floor_bed(14), &[0.0]);
    let probes = "type = \"points\"\npoints = [[1.0, 1.0, 1.0], [3.0, 3.0, 2.0]]\ntimes = [0.0]";
    let config = config(dir.path(), &floor_bed_tables("{ type = \"none\" }", probes));
    let serial = dir.path().join("serial");
    assert!(average(&config, &serial, None, &[]).status.success());
    let got = dir.path().join("np4");
    let out = average(&config, &got, Some(4), &["--space-parts", "4"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_same_files(&serial, &got, "np4 with two probes");
}

/// An error on one rank only: the output time 9.0 has no frames in its window, and with one
/// time per rank only rank 2 averages it. The run fails, prints the serial run's message once
/// with the rank named, and writes nothing; the other ranks do not hang.
#[test]
fn an_error_on_one_rank_reaches_the_user_once() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    write_bed(dir.path(), &floor_bed(15), &[0.0, 0.1, 0.2]);
    let tables = floor_bed_tables(
        "{ type = \"uniform\", half_width = 0.15 }",
        &floor_bed_grid("[0.05, 0.1, 9.0]"),
    );
    let config = config(dir.path(), &tables);
    let serial = average(&config, &dir.path().join("serial"), None, &[]);
    assert!(!serial.status.success());
    let message = first_error_line(&serial);

    let out = average(&config, &dir.path().join("np3"), Some(3), &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the MPI run succeeded: {err}");
    assert!(
        err.contains(&format!("rank 2: {message}")),
        "expected «rank 2: {message}» in:\n{err}"
    );
    assert_eq!(err.matches(&message).count(), 1, "the message is printed once:\n{err}");
    assert!(!dir.path().join("np3").join("fields.csv").exists());
}

/// A rank that fails early stops the others at once: with the times split over two ranks
/// reading their own binary frames, rank 1's first frame of its own is corrupt. Rank 1's
/// error (the serial run's message) is printed once with its rank, and rank 0 stops at its
/// next frame instead of averaging its twenty output times (its log says so).
#[test]
fn an_early_failure_on_a_later_rank_stops_rank_0() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    let bed = BedSpec {
        sites: [8, 8, 8],
        ..PERIODIC_BED
    };
    let times: Vec<f64> = (0..40).map(|k| 0.1 * k as f64).collect();
    write_bed_binary(dir.path(), &bed, &times);
    let outputs: Vec<String> = (1..39).map(|k| format!("{:.1}", 0.1 * k as f64)).collect();
    let tables = PERIODIC_TABLES
        .replace("max = [6.0, 6.0, 6.0]", "max = [8.0, 8.0, 8.0]")
        .replace("n = [6, 6, 6]", "n = [8, 8, 8]")
        .replace(
            "times = [0.1, 0.2, 0.4, 0.5]",
            &format!("times = [{}]", outputs.join(", ")),
        );
    let config = binary_config(dir.path(), &tables);
    // Frame 21 (t = 2.1) is in rank 1's windows only (rank 0's last is 1.9 ± 0.15).
    corrupt_frame(&dir.path().join("bed.gfb"), 21);
    let serial = average(&config, &dir.path().join("serial"), None, &[]);
    assert!(!serial.status.success());
    let message = first_error_line(&serial);
    assert!(message.contains("frame 21") && message.contains("CRC-32"), "{message}");

    let bin = env!("CARGO_BIN_EXE_grainfield");
    let out = run(Command::new("mpirun")
        .args(["--timeout", "120", "-np", "2", "--oversubscribe", bin, "-v", "average"])
        .arg(&config)
        .arg("--out")
        .arg(dir.path().join("np2")));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the MPI run succeeded: {err}");
    assert!(
        err.contains(&format!("rank 1: {message}")),
        "expected «rank 1: {message}» in:\n{err}"
    );
    assert_eq!(err.matches(&message).count(), 1, "the message is printed once:\n{err}");
    assert!(
        err.contains("rank 0: stopped: rank 1 failed"),
        "rank 0 did not stop early:\n{err}"
    );
    assert!(!dir.path().join("np2").join("fields.csv").exists());
}

/// The ranks of a time group read its frames in turn: with one output time averaged over
/// three frames on two and three ranks (`--space-parts`), frame 1 of the window is rank 1's
/// to read. Made corrupt, it fails there: the serial run's message is printed once with
/// rank 1 named, the group's other ranks stop (they were waiting for its part), nothing is
/// written and no rank hangs.
#[test]
fn a_group_rank_failing_to_read_its_turn_stops_the_group() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    write_bed_binary(dir.path(), &PERIODIC_BED, &[0.0, 0.1, 0.2, 0.3]);
    let tables = PERIODIC_TABLES.replace("times = [0.1, 0.2, 0.4, 0.5]", "times = [0.1]");
    let config = binary_config(dir.path(), &tables);
    let serial = dir.path().join("serial");
    let out = average(&config, &serial, None, &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for ranks in [2, 3] {
        let got = dir.path().join(format!("np{ranks}"));
        let out = average(&config, &got, Some(ranks), &["--space-parts", &ranks.to_string()]);
        assert!(
            out.status.success(),
            "np{ranks}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert_same_files(&serial, &got, &format!("np{ranks}, the frames read in turn"));
    }
    corrupt_frame(&dir.path().join("bed.gfb"), 1);
    let out = average(&config, &dir.path().join("serial-bad"), None, &[]);
    let message = first_error_line(&out);
    assert!(message.contains("frame 1") && message.contains("CRC-32"), "{message}");
    for ranks in [2, 3] {
        let got = dir.path().join(format!("np{ranks}-bad"));
        let out = average(&config, &got, Some(ranks), &["--space-parts", &ranks.to_string()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success(),
            "np{ranks} over a corrupt frame 1 succeeded: {err}"
        );
        assert!(
            err.contains(&format!("rank 1: {message}")),
            "expected «rank 1: {message}» in:\n{err}"
        );
        assert_eq!(err.matches(&message).count(), 1, "printed once:\n{err}");
        assert!(!got.join("fields.csv").exists());
    }
}

/// A frame file that breaks after the first frame: rank 0's reader fails as the serial run
/// does, every rank stops, and the reader's message is printed once.
#[test]
fn a_reader_error_stops_every_rank() {
    let Some(()) = mpi_available() else { return };
    let dir = tempfile::tempdir().unwrap();
    write_bed(dir.path(), &floor_bed(16), &[0.0, 0.1, 0.2]);
    let particles = dir.path().join("bed.particles.csv");
    let text = std::fs::read_to_string(&particles).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    let last = lines.len() - 1;
    lines[last] = "this is not a number";
    std::fs::write(&particles, lines.join("\n") + "\n").unwrap();
    let tables = floor_bed_tables("{ type = \"none\" }", &floor_bed_grid("[0.0, 0.1, 0.2]"));
    let config = config(dir.path(), &tables);
    let serial = average(&config, &dir.path().join("serial"), None, &[]);
    assert!(!serial.status.success());
    let first = first_error_line(&serial);

    let out = average(&config, &dir.path().join("np3"), Some(3), &["--space-parts", "1"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the MPI run succeeded: {err}");
    assert!(err.contains("rank 0 (reading frames): "), "{err}");
    assert!(err.contains(&first), "expected the serial message «{first}» in:\n{err}");
    assert_eq!(err.matches(&first).count(), 1, "printed once:\n{err}");
}
