//! Frames matched by step across the particle, contact and wall dumps, streamed one at a time.
//!
//! [`FrameStream`] reads, for each frame, the particle frame, then the contact frame and each
//! wall frame of the same step (the k-th frame of every input belongs together; their steps must
//! agree). Contact and wall rows name particles by id; they are mapped to particle indices.
//! Only one frame is in memory at a time.
//!
//! Conventions of the produced [`Frame`] (docs/method.md §1–§2, `grainfield_core::frame`):
//! `pairs.force[k]` is f_ij, the force on i (`id1`) from j (`id2`); `torque_i`/`torque_j` are
//! m_ij about the centre of i and m_ji about the centre of j; `walls.normal` is the unit normal
//! from the particle centre into the wall. Values are taken in the dump's units (LAMMPS `units
//! lj` with d = m = g = 1 is grainfield's reduced system).
//!
//! The `lammps-pair-local` layout (pair_style granular) is converted as follows, with
//! n = (x_I − x_J)/|x_I − x_J| from the dumped branch vector, δ = R_I + R_J − dist,
//! l_I = R_I − δ/2, l_J = R_J − δ/2, R_eff = R_I R_J/(R_I + R_J), F_t the tangential force on I
//! and F_roll the rolling pseudo-force:
//! - force on I: f_IJ = F_n n + F_t;
//! - contact point: c = x_I − l_I n (on the line of centres, where LAMMPS applies the torque);
//! - torques: m_IJ = −l_I n × F_t + R_eff n × F_roll, m_JI = −l_J n × F_t − R_eff n × F_roll
//!   (pair_granular.cpp: `torque[i] -= dist_to_contact*(n×fs)`, `torque[i] += Reff (n×fr)`).
//!   They are only given when the rolling columns are present (else `None`), and refused when a
//!   twisting torque is non-zero (the dump has only its magnitude).
//!
//! The `lammps-wall-gran` layout: rows with flag 0 are skipped; the normal is
//! (c − x_i)/|c − x_i| (into the wall); the wall torque is `None`, because the fix's array lacks
//! the wall's rolling-resistance torque (in the reference run the tangential-force torque
//! (R − δ/2) n × f alone leaves 1.4e-2 of the dumped torque unexplained).

use std::cmp::Ordering;
use std::path::{Path, PathBuf};

use grainfield_core::frame::DefectSite;
use grainfield_core::{Frame, PairContacts, Particles, SimBox, Vec3, WallContacts};

use super::columns::{cl, cv, pk, wg, wv, ColumnMap, ColumnTable, ContactLayout, Resolved, WallLayout};
use super::dump::{DumpHeader, Row};
use super::pieces::DumpSeries;
use crate::error::IoError;
use crate::frame_check::check_frame;
use crate::registry::RangeShare;

/// One input: its files, its column map and the mapping resolved for the last header seen.
struct Source {
    role: String,
    series: DumpSeries,
    map: ColumnMap,
    cache: Option<(Vec<String>, Resolved)>,
}

impl Source {
    fn new(role: String, pieces: Vec<Vec<PathBuf>>, map: ColumnMap) -> Result<Self, IoError> {
        Ok(Source {
            role,
            series: DumpSeries::new(pieces)?,
            map,
            cache: None,
        })
    }

    /// Re-resolves the column map when the header's columns changed.
    fn resolve(&mut self, header: &DumpHeader) -> Result<(), IoError> {
        let fresh = match &self.cache {
            Some((cols, _)) => cols != &header.columns,
            None => true,
        };
        if fresh {
            let r = self.map.resolve(header, self.series.path())?;
            self.cache = Some((header.columns.clone(), r));
        }
        Ok(())
    }

    /// Reads the rows of `header` with the resolved mapping, calling `f(resolved, row)`.
    fn rows<F>(&mut self, header: &DumpHeader, mut f: F) -> Result<(), IoError>
    where
        F: FnMut(&Resolved, &Path, Row<'_>) -> Result<(), IoError>,
    {
        self.resolve(header)?;
        let Source { series, cache, .. } = self;
        let resolved = &cache.as_ref().expect("resolved above").1;
        series.for_each_row(&resolved.selection, |path, row| f(resolved, path, row))
    }
}

/// Builds a [`FrameStream`] without a config file.
///
/// ```no_run
/// use grainfield_formats::lammps::{ColumnMap, ContactLayout, FrameStream, WallLayout};
/// let frames = FrameStream::builder(vec!["particles.dump".into()])
///     .contacts(vec!["contacts.dump".into()], ColumnMap::contacts(ContactLayout::LammpsPairLocal))
///     .wall(vec!["wall_side.dump".into()], ColumnMap::walls(WallLayout::LammpsWallGran))
///     .timestep(0.001)
///     .open()?;
/// for frame in frames {
///     let frame = frame?;
///     println!("step {} has {} contacts", frame.step, frame.pairs.len());
/// }
/// # Ok::<(), grainfield_formats::IoError>(())
/// ```
#[derive(Clone, Debug)]
pub struct FrameStreamBuilder {
    /// Each input's pieces ([`super::pieces`]), each piece its files in order.
    particles: Vec<Vec<PathBuf>>,
    particle_columns: ColumnMap,
    contacts: Option<(Vec<Vec<PathBuf>>, ColumnMap)>,
    walls: Vec<(Vec<Vec<PathBuf>>, ColumnMap)>,
    timestep: Option<f64>,
    density: Option<f64>,
    pair_torques: bool,
}

impl FrameStreamBuilder {
    /// Particle dumps `files` (read in this order), default particle columns.
    pub fn new(files: Vec<PathBuf>) -> Self {
        FrameStreamBuilder::from_pieces(vec![files])
    }

    /// Particle dumps written in pieces (`dump … file.*.%`, [`super::pieces`]): each piece's
    /// files in order; the k-th frame is the k-th frame of every piece, in piece order.
    pub fn from_pieces(pieces: Vec<Vec<PathBuf>>) -> Self {
        FrameStreamBuilder {
            particles: pieces,
            particle_columns: ColumnMap::particles(),
            contacts: None,
            walls: Vec::new(),
            timestep: None,
            density: None,
            pair_torques: true,
        }
    }

    /// The particle column map (default [`ColumnMap::particles`]).
    pub fn particle_columns(mut self, map: ColumnMap) -> Self {
        self.particle_columns = map;
        self
    }

    /// Pair-contact dumps, read in this order, and their column map (which fixes the layout).
    pub fn contacts(self, files: Vec<PathBuf>, map: ColumnMap) -> Self {
        self.contact_pieces(vec![files], map)
    }

    /// Pair-contact dumps written in pieces (as [`FrameStreamBuilder::from_pieces`]).
    pub fn contact_pieces(mut self, pieces: Vec<Vec<PathBuf>>, map: ColumnMap) -> Self {
        self.contacts = Some((pieces, map));
        self
    }

    /// Adds a wall: its dumps and column map. Walls are numbered in the order they are added
    /// (`WallContacts::wall`).
    pub fn wall(self, files: Vec<PathBuf>, map: ColumnMap) -> Self {
        self.wall_pieces(vec![files], map)
    }

    /// Adds a wall whose dumps were written in pieces (as [`FrameStreamBuilder::from_pieces`]).
    pub fn wall_pieces(mut self, pieces: Vec<Vec<PathBuf>>, map: ColumnMap) -> Self {
        self.walls.push((pieces, map));
        self
    }

    /// Time per step (time = step × timestep, in the dump's time unit). Without it the dump's
    /// `ITEM: TIME` is used, and a dump without one is an error.
    pub fn timestep(mut self, dt: f64) -> Self {
        self.timestep = Some(dt);
        self
    }

    /// Particle density ρ_p, for dumps without a mass column: m = ρ_p (4/3) π R³.
    /// (Reduced units: ρ_p = 6/π for d = m = 1.)
    pub fn density(mut self, rho: f64) -> Self {
        self.density = Some(rho);
        self
    }

    /// Whether to reconstruct pair torques in the `lammps-pair-local` layout (default true).
    pub fn pair_torques(mut self, on: bool) -> Self {
        self.pair_torques = on;
        self
    }

    /// The files (indices into every piece's file list) that can hold a frame whose time lies
    /// in `lo..=hi`, from their first headers, when every input is one file per step cut
    /// alike; `None` when the series must be read whole ([`super::by_time`]).
    pub fn files_between(&self, lo: f64, hi: f64) -> Option<std::ops::Range<usize>> {
        let mut inputs: Vec<&[Vec<PathBuf>]> = vec![&self.particles];
        inputs.extend(self.contacts.iter().map(|(p, _)| p.as_slice()));
        inputs.extend(self.walls.iter().map(|(p, _)| p.as_slice()));
        super::by_time::files_between(&inputs, self.timestep, lo, hi)
    }

    /// Keeps only the files `range` of every piece of every input (as [`Self::files_between`]
    /// found them).
    pub fn keep_files(mut self, range: std::ops::Range<usize>) -> Self {
        let keep = |pieces: &mut Vec<Vec<PathBuf>>| {
            for files in pieces.iter_mut() {
                *files = files.get(range.clone()).map(<[PathBuf]>::to_vec).unwrap_or_default();
            }
        };
        keep(&mut self.particles);
        if let Some((pieces, _)) = self.contacts.as_mut() {
            keep(pieces);
        }
        for (pieces, _) in self.walls.iter_mut() {
            keep(pieces);
        }
        self
    }

    /// Opens the first file of every input and returns the stream.
    pub fn open(self) -> Result<FrameStream, IoError> {
        let config = |key: &str, message: String| IoError::Config {
            file: PathBuf::new(),
            key: key.to_string(),
            message,
        };
        let none = |pieces: &[Vec<PathBuf>]| pieces.iter().all(Vec::is_empty);
        if none(&self.particles) {
            return Err(config("particles", "no particle file given".into()));
        }
        if let Some(dt) = self.timestep {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(config("timestep", format!("expected a positive number, found {dt}")));
            }
        }
        if let Some(rho) = self.density {
            if !(rho.is_finite() && rho > 0.0) {
                return Err(config("density", format!("expected a positive number, found {rho}")));
            }
        }
        if self.particle_columns.table() != ColumnTable::Particles {
            return Err(config("particle_columns", "not a particle column map".into()));
        }
        let contacts = match self.contacts {
            Some((files, map)) => {
                if !matches!(map.table(), ColumnTable::Contacts(_)) {
                    return Err(config("contact_columns", "not a contact column map".into()));
                }
                if none(&files) {
                    return Err(config("contacts", "no contact file given".into()));
                }
                Some(Source::new("contact".into(), files, map)?)
            }
            None => None,
        };
        let mut walls = Vec::with_capacity(self.walls.len());
        for (b, (files, map)) in self.walls.into_iter().enumerate() {
            if !matches!(map.table(), ColumnTable::Walls(_)) {
                return Err(config("wall_columns", format!("wall {b}: not a wall column map")));
            }
            if none(&files) {
                return Err(config("walls", format!("wall {b}: no file given")));
            }
            walls.push(Source::new(format!("wall {b}"), files, map)?);
        }
        Ok(FrameStream {
            particles: Source::new("particle".into(), self.particles, self.particle_columns)?,
            contacts,
            walls,
            timestep: self.timestep,
            density: self.density,
            pair_torques: self.pair_torques,
            dense: Vec::new(),
            sparse: std::collections::HashMap::new(),
            done: false,
        })
    }
}

/// Frames of LAMMPS dumps, one at a time (an iterator of `Result<Frame, IoError>`; after the
/// first error it ends).
pub struct FrameStream {
    particles: Source,
    contacts: Option<Source>,
    walls: Vec<Source>,
    timestep: Option<f64>,
    density: Option<f64>,
    pair_torques: bool,
    /// id → index when the ids are dense (u32::MAX = absent).
    dense: Vec<u32>,
    /// id → index otherwise.
    sparse: std::collections::HashMap<u64, u32>,
    done: bool,
}

/// Above this many unused slots per particle the id index is a hash map.
const DENSE_FACTOR: u64 = 4;

impl FrameStream {
    /// A builder reading the particle dumps `files` in order.
    pub fn builder(files: Vec<PathBuf>) -> FrameStreamBuilder {
        FrameStreamBuilder::new(files)
    }

    /// Reads the next frame; `Ok(None)` when every input has ended together.
    pub fn next_frame(&mut self) -> Result<Option<Frame>, IoError> {
        self.next_frame_in(f64::NEG_INFINITY, f64::INFINITY)
    }

    /// The frames whose time lies in `lo..=hi`, for a reader of one time window (docs/mpi.md):
    /// the frames before `lo` are skipped (their headers read and matched across the inputs,
    /// their rows passed over unparsed, so a defect in a row there is not seen), and the
    /// stream ends at the first frame after `hi` (its rows unread), so frames after it are
    /// not read either. With readers sharing the range (`share`), the frames of the range
    /// that are another reader's are passed over the same way and come as `Ok(None)`.
    pub fn between(self, lo: f64, hi: f64, share: RangeShare) -> FramesBetween {
        FramesBetween {
            stream: self,
            lo,
            hi,
            share,
            next: 0,
        }
    }

    /// The next frame whose time lies in `lo..=hi`, read; `Ok(None)` at the end of the inputs
    /// or at the first frame after `hi`.
    fn next_frame_in(&mut self, lo: f64, hi: f64) -> Result<Option<Frame>, IoError> {
        match self.next_header_in(lo, hi)? {
            Some((ph, time)) => self.frame_of(ph, time).map(Some),
            None => Ok(None),
        }
    }

    /// The particle header and time of the next frame whose time lies in `lo..=hi`, its rows
    /// not read yet, the frames before it passed over ([`Self::pass_over`]); `None` at the
    /// end of the inputs or at the first frame after `hi`.
    fn next_header_in(&mut self, lo: f64, hi: f64) -> Result<Option<(DumpHeader, f64)>, IoError> {
        loop {
            let Some(ph) = self.particles.series.next_header()? else {
                return self.check_all_ended().map(|_| None);
            };
            let time = self.frame_time(&ph)?;
            if time > hi {
                return Ok(None);
            }
            if !matches!(time.partial_cmp(&lo), Some(Ordering::Less)) {
                return Ok(Some((ph, time))); // also a time that is not a number: the checks refuse it
            }
            self.pass_over(&ph)?;
        }
    }

    /// Passes over the frame of particle header `ph`: the other inputs' headers of the same
    /// step are read and matched, every row is left unread (skipped by the next header).
    fn pass_over(&mut self, ph: &DumpHeader) -> Result<(), IoError> {
        let pfile = self.particles.series.path().to_path_buf();
        if self.contacts.is_some() {
            self.matching_header(None, ph, &pfile)?;
        }
        for b in 0..self.walls.len() {
            self.matching_header(Some(b), ph, &pfile)?;
        }
        Ok(())
    }

    /// The frame of particle header `ph` at `time`: its rows, the other inputs' frames of the
    /// same step, the checks.
    fn frame_of(&mut self, ph: DumpHeader, time: f64) -> Result<Frame, IoError> {
        let mut frame = Frame {
            step: ph.step,
            time,
            ..Frame::default()
        };
        let pfile = self.particles.series.path().to_path_buf();
        let b = &ph.bounds;
        let periodic = b.periodic();
        if b.is_tilted() && periodic.iter().any(|&p| p) {
            return Err(IoError::Malformed {
                file: pfile,
                line: ph.step_line + 3,
                message: format!(
                    "triclinic box with tilt factors {:?} and periodic axes is not supported",
                    b.tilt.unwrap_or_default()
                ),
            });
        }
        frame.sim_box = Some(SimBox {
            lo: Vec3::from_array(b.lo),
            hi: Vec3::from_array(b.hi),
            periodic,
        });

        self.read_particles(&ph, &mut frame.particles)?;
        self.index_particles(&ph, &frame.particles)?;

        if self.contacts.is_some() {
            let ch = self.matching_header(None, &ph, &pfile)?;
            self.read_pairs(&ch, &pfile, &mut frame)?;
        }
        for b in 0..self.walls.len() {
            let wh = self.matching_header(Some(b), &ph, &pfile)?;
            self.read_walls(b, &wh, &pfile, &mut frame)?;
        }
        // Particle and contact rows are kept one per line, in order; wall rows are not (rows
        // without contact are skipped), so those are named by row.
        // Rows are named by file and line, also across the pieces of a piecewise dump.
        let (particles, contacts) = (&self.particles.series, self.contacts.as_ref());
        check_frame(&frame, &pfile, None, |site| match (site, contacts) {
            (DefectSite::Particle(k), _) => Some(particles.site(k)).map(|(f, l)| (f, Some(l))),
            (DefectSite::Pair(k), Some(c)) => Some(c.series.site(k)).map(|(f, l)| (f, Some(l))),
            (DefectSite::Box, _) => Some((pfile.clone(), Some(ph.step_line + 3))),
            _ => None,
        })?;
        Ok(frame)
    }

    /// The time of the particle frame of header `ph`: step × timestep, else its `ITEM: TIME`.
    fn frame_time(&self, ph: &DumpHeader) -> Result<f64, IoError> {
        match (self.timestep, ph.time) {
            (Some(dt), _) => Ok(ph.step as f64 * dt),
            (None, Some(t)) => Ok(t),
            (None, None) => Err(IoError::Malformed {
                file: self.particles.series.path().to_path_buf(),
                line: ph.step_line,
                message: "cannot compute the time: no timestep given and the dump has no 'ITEM: TIME'".into(),
            }),
        }
    }

    /// After the particle input ended: every other input must have ended too.
    fn check_all_ended(&mut self) -> Result<Option<Frame>, IoError> {
        let pfile = self.particles.series.path().to_path_buf();
        let others = self.contacts.iter_mut().chain(self.walls.iter_mut());
        for src in others {
            if let Some(h) = src.series.next_header()? {
                return Err(IoError::UnmatchedFrame {
                    file: src.series.path().to_path_buf(),
                    line: h.step_line,
                    step: h.step,
                    other_role: "particle".into(),
                    other: pfile,
                });
            }
        }
        Ok(None)
    }

    /// The next header of the contact input (`wall == None`) or of wall `b`, checked against
    /// the particle header.
    fn matching_header(&mut self, wall: Option<usize>, ph: &DumpHeader, pfile: &Path) -> Result<DumpHeader, IoError> {
        let src = match wall {
            None => self.contacts.as_mut().expect("checked by the caller"),
            Some(b) => &mut self.walls[b],
        };
        match src.series.next_header()? {
            None => Err(IoError::UnmatchedFrame {
                file: pfile.to_path_buf(),
                line: ph.step_line,
                step: ph.step,
                other_role: src.role.clone(),
                other: src.series.path().to_path_buf(),
            }),
            Some(h) if h.step != ph.step => Err(IoError::StepMismatch {
                file_a: pfile.to_path_buf(),
                line_a: ph.step_line,
                step_a: ph.step,
                file_b: src.series.path().to_path_buf(),
                line_b: h.step_line,
                step_b: h.step,
            }),
            Some(h) => Ok(h),
        }
    }

    fn read_particles(&mut self, ph: &DumpHeader, p: &mut Particles) -> Result<(), IoError> {
        let n = ph.capacity;
        p.id.reserve(n);
        p.position.reserve(n);
        p.velocity.reserve(n);
        p.spin.reserve(n);
        p.radius.reserve(n);
        p.mass.reserve(n);
        p.inertia.reserve(n);
        let density = self.density;
        self.particles.resolve(ph)?;
        let r = &self.particles.cache.as_ref().expect("resolved").1;
        if r.slot(pk::MASS).is_none() && density.is_none() {
            return Err(IoError::ColumnMissing {
                file: self.particles.series.path().to_path_buf(),
                line: ph.columns_line,
                key: "mass, or a particle density".into(),
                column: self.particles.map.column("mass").unwrap_or_default(),
                available: ph.columns.join(" "),
            });
        }
        if r.slot(pk::ENERGY).is_some() {
            p.intrinsic_energy = Some(Vec::with_capacity(n));
        }
        if r.slot(pk::HEAT).is_some() {
            p.heat_source = Some(Vec::with_capacity(n));
        }
        if r.slot(pk::SPECIES).is_some() {
            p.species = Some(Vec::with_capacity(n));
        }
        self.particles.rows(ph, |r, path, row| {
            let f = row.floats;
            let v3 = |k: usize| Vec3::new(f[slot(r, k)], f[slot(r, k + 1)], f[slot(r, k + 2)]);
            let radius = f[slot(r, pk::RADIUS)];
            if radius <= 0.0 {
                return Err(not_positive(path, row.line, r.name(pk::RADIUS), radius));
            }
            let mass = match (r.slot(pk::MASS), density) {
                (Some(s), _) => {
                    let m = f[s];
                    if m <= 0.0 {
                        return Err(not_positive(path, row.line, r.name(pk::MASS), m));
                    }
                    m
                }
                (None, Some(rho)) => rho * (4.0 / 3.0) * std::f64::consts::PI * radius.powi(3),
                (None, None) => unreachable!("checked before reading"),
            };
            p.push_sphere(row.ints[slot(r, pk::ID)], v3(pk::X), v3(pk::V), v3(pk::W), radius, mass);
            if let (Some(e), Some(s)) = (p.intrinsic_energy.as_mut(), r.slot(pk::ENERGY)) {
                e.push(f[s]);
            }
            if let (Some(h), Some(s)) = (p.heat_source.as_mut(), r.slot(pk::HEAT)) {
                h.push(f[s]);
            }
            if let (Some(t), Some(s)) = (p.species.as_mut(), r.slot(pk::SPECIES)) {
                t.push(
                    crate::species::species_index(f[s]).ok_or_else(|| IoError::InvalidNumber {
                        file: path.to_path_buf(),
                        line: row.line,
                        column: r.name(pk::SPECIES).to_string(),
                        expected: crate::species::EXPECTED,
                        found: format!("{}", f[s]),
                    })?,
                );
            }
            Ok(())
        })
    }

    /// Builds the id → index map of the particle frame; duplicate ids are errors.
    fn index_particles(&mut self, ph: &DumpHeader, p: &Particles) -> Result<(), IoError> {
        let n = p.id.len() as u64;
        let max = p.id.iter().copied().max().unwrap_or(0);
        let series = &self.particles.series;
        let dup = |k: usize, first: usize, id: u64| {
            let ((file, line), (first_file, first_line)) = (series.site(k), series.site(first));
            if file == first_file {
                IoError::DuplicateId {
                    file,
                    line,
                    first_line,
                    id,
                    step: ph.step,
                }
            } else {
                IoError::Malformed {
                    file,
                    line,
                    message: format!(
                        "duplicate particle id {id} in the frame at step {}: also in piece {}, line {first_line}",
                        ph.step,
                        first_file.display()
                    ),
                }
            }
        };
        self.sparse.clear();
        self.dense.clear();
        if max <= DENSE_FACTOR * n + 1024 {
            self.dense.resize(max as usize + 1, u32::MAX);
            for (k, &id) in p.id.iter().enumerate() {
                let e = &mut self.dense[id as usize];
                if *e != u32::MAX {
                    return Err(dup(k, *e as usize, id));
                }
                *e = k as u32;
            }
        } else {
            for (k, &id) in p.id.iter().enumerate() {
                if let Some(first) = self.sparse.insert(id, k as u32) {
                    return Err(dup(k, first as usize, id));
                }
            }
        }
        Ok(())
    }

    fn read_pairs(&mut self, ch: &DumpHeader, pfile: &Path, frame: &mut Frame) -> Result<(), IoError> {
        let src = self.contacts.as_mut().expect("checked by the caller");
        let layout = match src.map.table() {
            ColumnTable::Contacts(l) => l,
            _ => unreachable!("checked by the builder"),
        };
        src.resolve(ch)?;
        let r = &src.cache.as_ref().expect("resolved").1;
        let n = ch.capacity;
        let Frame {
            particles, pairs, step, ..
        } = frame;
        let ids = IdIndex {
            dense: &self.dense,
            sparse: &self.sparse,
            step: *step,
            particles: pfile,
        };
        let c: &mut PairContacts = pairs;
        c.i.reserve(n);
        c.j.reserve(n);
        c.force.reserve(n);
        match layout {
            ContactLayout::Vector => {
                c.point = with(n, r.has_all(cv::C, 3));
                c.torque_i = with(n, r.has_all(cv::T1, 6));
                c.torque_j = with(n, r.has_all(cv::T1, 6));
                c.power_i = with(n, r.has_all(cv::W1, 2));
                c.power_j = with(n, r.has_all(cv::W1, 2));
                c.heat_i = with(n, r.has_all(cv::Q1, 2));
                c.heat_j = with(n, r.has_all(cv::Q1, 2));
                src.rows(ch, |r, path, row| {
                    let f = row.floats;
                    let v3 = |k: usize| Vec3::new(f[slot(r, k)], f[slot(r, k + 1)], f[slot(r, k + 2)]);
                    let i = ids.get(row.ints[slot(r, cv::ID1)], path, row.line)?;
                    let j = ids.get(row.ints[slot(r, cv::ID2)], path, row.line)?;
                    c.i.push(i);
                    c.j.push(j);
                    c.force.push(v3(cv::F));
                    if let Some(v) = c.point.as_mut() {
                        v.push(v3(cv::C));
                    }
                    if let (Some(a), Some(b)) = (c.torque_i.as_mut(), c.torque_j.as_mut()) {
                        a.push(v3(cv::T1));
                        b.push(v3(cv::T2));
                    }
                    if let (Some(a), Some(b)) = (c.power_i.as_mut(), c.power_j.as_mut()) {
                        a.push(f[slot(r, cv::W1)]);
                        b.push(f[slot(r, cv::W2)]);
                    }
                    if let (Some(a), Some(b)) = (c.heat_i.as_mut(), c.heat_j.as_mut()) {
                        a.push(f[slot(r, cv::Q1)]);
                        b.push(f[slot(r, cv::Q2)]);
                    }
                    Ok(())
                })
            }
            ContactLayout::LammpsPairLocal => {
                let torques = self.pair_torques && r.has_all(cl::ROLL, 3);
                c.point = Some(Vec::with_capacity(n));
                c.torque_i = with(n, torques);
                c.torque_j = with(n, torques);
                src.rows(ch, |r, path, row| {
                    let f = row.floats;
                    let v3 = |k: usize| Vec3::new(f[slot(r, k)], f[slot(r, k + 1)], f[slot(r, k + 2)]);
                    let i = ids.get(row.ints[slot(r, cl::ID1)], path, row.line)?;
                    let j = ids.get(row.ints[slot(r, cl::ID2)], path, row.line)?;
                    let branch = v3(cl::BRANCH); // x_I − x_J
                    let len = branch.length();
                    if len <= 0.0 {
                        return Err(IoError::Malformed {
                            file: path.to_path_buf(),
                            line: row.line,
                            message: format!("zero branch vector ({}) between ids {} and {}", r.name(cl::BRANCH), particles.id[i as usize], particles.id[j as usize]),
                        });
                    }
                    let nrm = branch / len;
                    let dist = r.slot(cl::DIST).map_or(len, |s| f[s]);
                    let ft = v3(cl::FT);
                    let force = f[slot(r, cl::FN)] * nrm + ft;
                    let (ri, rj) = (particles.radius[i as usize], particles.radius[j as usize]);
                    let delta = ri + rj - dist;
                    let li = ri - 0.5 * delta;
                    let lj = rj - 0.5 * delta;
                    c.i.push(i);
                    c.j.push(j);
                    c.force.push(force);
                    if let Some(p) = c.point.as_mut() {
                        p.push(particles.position[i as usize] - li * nrm);
                    }
                    if let (Some(a), Some(b)) = (c.torque_i.as_mut(), c.torque_j.as_mut()) {
                        if let Some(s) = r.slot(cl::TWIST) {
                            if f[s] != 0.0 {
                                return Err(IoError::Malformed {
                                    file: path.to_path_buf(),
                                    line: row.line,
                                    message: format!(
                                        "column '{}': twisting torque magnitude {} is non-zero; the dump lacks its direction, so pair torques cannot be reconstructed (set pair_torques = false)",
                                        r.name(cl::TWIST),
                                        f[s]
                                    ),
                                });
                            }
                        }
                        let reff = ri * rj / (ri + rj);
                        let n_ft = nrm.cross(ft);
                        let roll = reff * nrm.cross(v3(cl::ROLL));
                        a.push(-li * n_ft + roll);
                        b.push(-lj * n_ft - roll);
                    }
                    Ok(())
                })
            }
        }
    }

    fn read_walls(&mut self, b: usize, wh: &DumpHeader, pfile: &Path, frame: &mut Frame) -> Result<(), IoError> {
        let src = &mut self.walls[b];
        let layout = match src.map.table() {
            ColumnTable::Walls(l) => l,
            _ => unreachable!("checked by the builder"),
        };
        src.resolve(wh)?;
        let r = &src.cache.as_ref().expect("resolved").1;
        let Frame {
            particles, walls, step, ..
        } = frame;
        let ids = IdIndex {
            dense: &self.dense,
            sparse: &self.sparse,
            step: *step,
            particles: pfile,
        };
        let w: &mut WallContacts = walls;
        let wall = b as u32;
        // The optional vectors exist when any wall has them; a wall without them then has
        // no way to fill them, so for several walls they must agree.
        let (has_t, has_w, has_q) = match layout {
            WallLayout::Vector => (r.has_all(wv::T, 3), r.slot(wv::W).is_some(), r.slot(wv::Q).is_some()),
            WallLayout::LammpsWallGran => (false, false, false),
        };
        let (has_c, has_n) = match layout {
            WallLayout::Vector => (r.has_all(wv::C, 3), r.has_all(wv::N, 3)),
            WallLayout::LammpsWallGran => (true, false),
        };
        let first = b == 0;
        let agree = |have: bool, had: bool, what: &str| -> Result<bool, IoError> {
            if first || have == had {
                Ok(have)
            } else {
                Err(IoError::Malformed {
                    file: src.series.path().to_path_buf(),
                    line: wh.columns_line,
                    message: format!(
                        "wall {b} {} the {what} columns but wall 0 {}; all walls must agree",
                        if have { "has" } else { "lacks" },
                        if have { "lacks them" } else { "has them" }
                    ),
                })
            }
        };
        if agree(has_t, w.torque.is_some(), "torque")? && first {
            w.torque = Some(Vec::new());
        }
        if agree(has_w, w.power.is_some(), "power")? && first {
            w.power = Some(Vec::new());
        }
        if agree(has_q, w.heat.is_some(), "heat")? && first {
            w.heat = Some(Vec::new());
        }
        src.rows(wh, |r, path, row| {
            let f = row.floats;
            let v3 = |k: usize| Vec3::new(f[slot(r, k)], f[slot(r, k + 1)], f[slot(r, k + 2)]);
            let (id_key, fk, ck) = match layout {
                WallLayout::Vector => (wv::ID, wv::F, wv::C),
                WallLayout::LammpsWallGran => (wg::ID, wg::F, wg::C),
            };
            if layout == WallLayout::LammpsWallGran && f[slot(r, wg::FLAG)] < 0.5 {
                return Ok(()); // not in contact with this wall
            }
            let i = ids.get(row.ints[slot(r, id_key)], path, row.line)?;
            // A wall dump without the contact point leaves point and normal NaN: the averager
            // derives them from its configured walls (or refuses). Without the normal it is
            // the direction from the centre to the contact point.
            let point = if has_c { v3(ck) } else { Vec3::NAN };
            let (normal, what) = match layout {
                WallLayout::Vector if has_n => (v3(wv::N), "normal"),
                _ if !has_c => (Vec3::NAN, "normal"),
                _ => (
                    point - particles.position[i as usize],
                    "contact point − particle centre",
                ),
            };
            let len = normal.length();
            if len <= 0.0 {
                return Err(IoError::Malformed {
                    file: path.to_path_buf(),
                    line: row.line,
                    message: format!("zero wall normal ({what}) for particle id {}", particles.id[i as usize]),
                });
            }
            w.particle.push(i);
            w.wall.push(wall);
            w.force.push(v3(fk));
            w.point.push(point);
            w.normal.push(if len.is_nan() { normal } else { normal / len });
            if let Some(t) = w.torque.as_mut() {
                t.push(v3(wv::T));
            }
            if let Some(p) = w.power.as_mut() {
                p.push(f[slot(r, wv::W)]);
            }
            if let Some(q) = w.heat.as_mut() {
                q.push(f[slot(r, wv::Q)]);
            }
            Ok(())
        })
    }
}

impl Iterator for FrameStream {
    type Item = Result<Frame, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        crate::error::fused_next(self, |s| &mut s.done, Self::next_frame)
    }
}

/// The frames of a [`FrameStream`] in a time range ([`FrameStream::between`]); after the
/// first error, or the first frame after the range, it ends.
pub struct FramesBetween {
    stream: FrameStream,
    lo: f64,
    hi: f64,
    share: RangeShare,
    /// Index of the next frame of the range.
    next: usize,
}

impl FramesBetween {
    fn next_shared(&mut self) -> Result<Option<Option<Frame>>, IoError> {
        let Some((ph, time)) = self.stream.next_header_in(self.lo, self.hi)? else {
            return Ok(None);
        };
        let j = self.next;
        self.next += 1;
        if self.share.takes(j) {
            self.stream.frame_of(ph, time).map(|f| Some(Some(f)))
        } else {
            self.stream.pass_over(&ph).map(|_| Some(None))
        }
    }
}

impl Iterator for FramesBetween {
    /// A frame of the range, or `None` for one another reader of the range reads.
    type Item = Result<Option<Frame>, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        crate::error::fused_next(self, |s| &mut s.stream.done, Self::next_shared)
    }
}

/// An empty vector with room for `n` when `present`.
fn with<T>(n: usize, present: bool) -> Option<Vec<T>> {
    present.then(|| Vec::with_capacity(n))
}

/// The slot of a key the resolution guarantees (required or checked present).
#[inline]
fn slot(r: &Resolved, k: usize) -> usize {
    r.slot(k).expect("key resolved")
}

fn not_positive(path: &Path, line: usize, column: &str, value: f64) -> IoError {
    IoError::NotPositive {
        file: path.to_path_buf(),
        line,
        column: column.to_string(),
        value,
    }
}

/// Looks particle ids up in the particle frame.
struct IdIndex<'a> {
    dense: &'a [u32],
    sparse: &'a std::collections::HashMap<u64, u32>,
    step: i64,
    particles: &'a Path,
}

impl IdIndex<'_> {
    #[inline]
    fn get(&self, id: u64, file: &Path, line: usize) -> Result<u32, IoError> {
        let found = if self.dense.is_empty() {
            self.sparse.get(&id).copied()
        } else {
            self.dense.get(id as usize).copied().filter(|&k| k != u32::MAX)
        };
        found.ok_or_else(|| IoError::UnknownParticle {
            file: file.to_path_buf(),
            line,
            id,
            step: self.step,
            particles: self.particles.to_path_buf(),
        })
    }
}

/// Expands `pattern` (a path or a glob, relative to `base_dir` unless absolute) into files,
/// sorted naturally (`particles.200.dump` before `particles.1000.dump`). A plain path is
/// returned as is (opening it reports a missing file); a glob that matches nothing is
/// [`IoError::GlobNoMatch`].
pub fn expand_paths(pattern: &str, base_dir: &Path) -> Result<Vec<PathBuf>, IoError> {
    let is_glob = pattern.contains(['*', '?', '[']);
    let joined = base_dir.join(pattern);
    if !is_glob {
        return Ok(vec![joined]);
    }
    let full = if Path::new(pattern).is_absolute() {
        pattern.to_string()
    } else {
        let base = base_dir.to_string_lossy();
        let base = glob::Pattern::escape(&base);
        if base.is_empty() {
            pattern.to_string()
        } else {
            format!("{}/{}", base.trim_end_matches('/'), pattern)
        }
    };
    let opts = glob::MatchOptions {
        case_sensitive: true,
        require_literal_separator: true,
        require_literal_leading_dot: false,
    };
    let shown = joined.display().to_string();
    let paths = glob::glob_with(&full, opts).map_err(|e| IoError::GlobPattern {
        pattern: shown.clone(),
        message: e.to_string(),
    })?;
    let mut files = Vec::new();
    for p in paths {
        let p = p.map_err(|e| IoError::io(e.path(), None, std::io::Error::other(e.to_string())))?;
        if p.is_file() {
            files.push(p);
        }
    }
    if files.is_empty() {
        return Err(IoError::GlobNoMatch { pattern: shown });
    }
    files.sort_by(|a, b| natural_cmp(&a.to_string_lossy(), &b.to_string_lossy()));
    Ok(files)
}

/// Natural order of two strings: runs of digits compare as numbers (`a9` < `a10`), the rest
/// character by character; ties (e.g. leading zeros) fall back to plain order.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (x, y) = (a.as_bytes(), b.as_bytes());
    let (mut i, mut j) = (0, 0);
    while i < x.len() && j < y.len() {
        if x[i].is_ascii_digit() && y[j].is_ascii_digit() {
            let si = i;
            while i < x.len() && x[i].is_ascii_digit() {
                i += 1;
            }
            let sj = j;
            while j < y.len() && y[j].is_ascii_digit() {
                j += 1;
            }
            let da = trim_zeros(&x[si..i]);
            let db = trim_zeros(&y[sj..j]);
            let o = da.len().cmp(&db.len()).then_with(|| da.cmp(db));
            if o != Ordering::Equal {
                return o;
            }
        } else {
            let o = x[i].cmp(&y[j]);
            if o != Ordering::Equal {
                return o;
            }
            i += 1;
            j += 1;
        }
    }
    (x.len() - i).cmp(&(y.len() - j)).then_with(|| a.cmp(b))
}

fn trim_zeros(d: &[u8]) -> &[u8] {
    let k = d.iter().position(|&c| c != b'0').unwrap_or(d.len());
    &d[k..]
}

#[cfg(test)]
mod tests {
    use super::*;

    // Proves: natural order puts step 200 before step 1000 and compares the text around the
    // numbers.
    #[test]
    fn natural_order() {
        let mut v = vec!["p.1000.dump", "p.200.dump", "p.30.dump", "a.5.dump", "p.0200.dump"];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(v, ["a.5.dump", "p.30.dump", "p.0200.dump", "p.200.dump", "p.1000.dump"]);
    }
}
