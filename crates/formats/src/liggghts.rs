//! LIGGGHTS contact output: `compute pair/gran/local` and `compute wall/gran/local` written
//! with `dump local`, joined to the `dump custom` particle frames, mapped onto [`Frame`]s.
//!
//! The particle dumps are ordinary LAMMPS `dump custom` files (read by
//! [`crate::lammps::FrameStream`]); the contact dumps are parsed by
//! [`crate::lammps::DumpReader`]. Their columns are `c_NAME[k]`, k = 1…, filled in this fixed
//! order whatever the order of the keywords (LIGGGHTS `compute_pair_gran_local.cpp`,
//! `add_pair`/`add_wall_1`/`add_wall_2`), each group present only when requested:
//!
//! | group | pair/gran/local | wall/gran/local |
//! |---|---|---|
//! | `pos` (6) | x₁ y₁ z₁ x₂ y₂ z₂ | contact point (3), particle centre (3) |
//! | `vel` (6) | v₁ (3), v₂ (3) | wall velocity (3), particle velocity (3) |
//! | `id` (3) | id₁ id₂ periodic-flag | mesh index, triangle id, particle id |
//! | `force` (3) | force on particle 1 from particle 2 | force on the particle from the wall |
//! | `force_normal`, `force_tangential` (3 each) | its normal / tangential part | idem |
//! | `torque` (3) | torque on particle 1 | torque on the particle |
//! | `history`, `contactArea`, `delta`, `heatFlux` | (after the above; not read) | |
//!
//! Without keywords the compute stores `pos vel id force torque history contactArea`.
//! Tell the reader which groups the compute was given ([`LocalGroups`]); it needs `id` and
//! `force` (and `pos` for walls, whose normal is (contact point − centre)/|…|).
//!
//! Mapping (`grainfield_core::frame`): pair force f_ij = the dumped force on id₁ (LIGGGHTS 3.x
//! passes `i_forces.delta_F`); contact point on the line of centres, c = x₁ + (R₁ − δ/2) n with
//! n = (x₂ − x₁)/|x₂ − x₁| and δ = R₁ + R₂ − |x₂ − x₁| (minimum image); wall contacts: wall =
//! mesh index, force as dumped, point = dumped contact point, normal from the particle centre
//! into the wall. Torques are `None`: the dump holds the torque on particle 1 only, and the
//! torque on particle 2 differs from it by the rolling-resistance term, so m_ji is unknown.

use std::fs::File;
use std::io::BufReader;
use std::path::{Path, PathBuf};

use grainfield_core::{Frame, Vec3};

use crate::error::IoError;
use crate::frame_check::check_frame;
use crate::lammps::{DumpHeader, DumpReader, FrameStream, RowSelection, ValueKind};
use grainfield_core::frame::DefectSite;

/// Which keywords the `compute pair/gran/local` (or `wall/gran/local`) was given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LocalGroups {
    /// `pos`.
    pub pos: bool,
    /// `vel`.
    pub vel: bool,
    /// `id`.
    pub id: bool,
    /// `force`.
    pub force: bool,
    /// `force_normal`.
    pub force_normal: bool,
    /// `force_tangential`.
    pub force_tangential: bool,
    /// `torque`.
    pub torque: bool,
}

impl Default for LocalGroups {
    /// The brief's layout `pos vel id force torque` (also the compute's default, whose extra
    /// `history contactArea` come after and are not read).
    fn default() -> Self {
        LocalGroups {
            pos: true,
            vel: true,
            id: true,
            force: true,
            force_normal: false,
            force_tangential: false,
            torque: true,
        }
    }
}

impl LocalGroups {
    /// Parses the compute's keywords (e.g. `"pos vel id force torque"`; empty: the default).
    pub fn parse(keywords: &str) -> Result<Self, IoError> {
        let words: Vec<&str> = keywords.split_ascii_whitespace().collect();
        if words.is_empty() {
            return Ok(LocalGroups::default());
        }
        let mut g = LocalGroups {
            pos: false,
            vel: false,
            id: false,
            force: false,
            force_normal: false,
            force_tangential: false,
            torque: false,
        };
        for w in words {
            match w {
                "pos" => g.pos = true,
                "vel" => g.vel = true,
                "id" => g.id = true,
                "force" => g.force = true,
                "force_normal" => g.force_normal = true,
                "force_tangential" => g.force_tangential = true,
                "torque" => g.torque = true,
                "history" | "contactArea" | "delta" | "heatFlux" => {}
                other => {
                    return Err(IoError::Config {
                        file: PathBuf::new(),
                        key: "liggghts.groups".into(),
                        message: format!(
                            "unknown compute pair/gran/local keyword '{other}'; valid: pos vel id force force_normal force_tangential torque history contactArea delta heatFlux"
                        ),
                    })
                }
            }
        }
        Ok(g)
    }

    /// 1-based `c_NAME[k]` index of the first value of each group: (pos, id, force).
    fn offsets(&self) -> (usize, usize, usize) {
        let pos = 1;
        let id = pos + 6 * self.pos as usize + 6 * self.vel as usize;
        let force = id + 3 * self.id as usize;
        (pos, id, force)
    }
}

/// A `dump local` input and the compute name in its column names.
struct LocalDump {
    reader: DumpReader<BufReader<File>>,
    compute: Option<String>,
    role: &'static str,
}

impl LocalDump {
    /// The compute name: given, or the one `c_NAME[1]` column of the header.
    fn compute_name(&self, h: &DumpHeader) -> Result<String, IoError> {
        if let Some(c) = &self.compute {
            return Ok(c.clone());
        }
        let mut names: Vec<&str> = h
            .columns
            .iter()
            .filter_map(|c| c.strip_prefix("c_")?.split_once('[').map(|x| x.0))
            .collect();
        names.sort_unstable();
        names.dedup();
        match names.as_slice() {
            [one] => Ok(one.to_string()),
            _ => Err(IoError::Malformed {
                file: self.reader.path().to_path_buf(),
                line: h.columns_line,
                message: format!(
                    "cannot tell the {} compute from the columns (found compute names {:?}); name it",
                    self.role, names
                ),
            }),
        }
    }

    /// Column index of `c_NAME[k]`, or a [`IoError::ColumnMissing`] naming `key`.
    fn column(&self, h: &DumpHeader, name: &str, k: usize, key: &str) -> Result<usize, IoError> {
        let col = format!("c_{name}[{k}]");
        h.column(&col).ok_or_else(|| IoError::ColumnMissing {
            file: self.reader.path().to_path_buf(),
            line: h.columns_line,
            key: key.to_string(),
            column: col,
            available: h.columns.join(" "),
        })
    }
}

/// Frames of a LIGGGHTS run: particle dumps plus optional pair and wall `dump local` files
/// (an iterator of `Result<Frame, IoError>` that ends after the first error).
pub struct LiggghtsFrames {
    particles: FrameStream,
    particle_file: PathBuf,
    pairs: Option<LocalDump>,
    walls: Option<LocalDump>,
    groups: LocalGroups,
    wall_groups: LocalGroups,
    done: bool,
}

/// Builds [`LiggghtsFrames`].
#[derive(Clone, Debug)]
pub struct LiggghtsFramesBuilder {
    particles: PathBuf,
    pairs: Option<(PathBuf, Option<String>)>,
    walls: Option<(PathBuf, Option<String>)>,
    groups: LocalGroups,
    wall_groups: LocalGroups,
    timestep: Option<f64>,
    density: Option<f64>,
}

impl LiggghtsFramesBuilder {
    /// A builder reading the `dump custom` particle file `particles`.
    pub fn new(particles: &Path) -> Self {
        LiggghtsFramesBuilder {
            particles: particles.to_path_buf(),
            pairs: None,
            walls: None,
            groups: LocalGroups::default(),
            wall_groups: LocalGroups::default(),
            timestep: None,
            density: None,
        }
    }

    /// The pair/gran/local dump; `compute` = the compute's name (found in the header if `None`).
    pub fn pairs(mut self, path: &Path, compute: Option<&str>, groups: LocalGroups) -> Self {
        self.pairs = Some((path.to_path_buf(), compute.map(str::to_string)));
        self.groups = groups;
        self
    }

    /// The wall/gran/local dump.
    pub fn walls(mut self, path: &Path, compute: Option<&str>, groups: LocalGroups) -> Self {
        self.walls = Some((path.to_path_buf(), compute.map(str::to_string)));
        self.wall_groups = groups;
        self
    }

    /// Time per step (LIGGGHTS dumps have no `ITEM: TIME` unless asked for).
    pub fn timestep(mut self, dt: f64) -> Self {
        self.timestep = Some(dt);
        self
    }

    /// Particle density, when the particle dump has no mass column.
    pub fn density(mut self, rho: f64) -> Self {
        self.density = Some(rho);
        self
    }

    /// Opens the files.
    pub fn open(self) -> Result<LiggghtsFrames, IoError> {
        let mut b = FrameStream::builder(vec![self.particles.clone()]);
        if let Some(dt) = self.timestep {
            b = b.timestep(dt);
        }
        if let Some(rho) = self.density {
            b = b.density(rho);
        }
        let need = |g: &LocalGroups, wall: bool, role: &str| -> Result<(), IoError> {
            if !g.id || !g.force || (wall && !g.pos) {
                return Err(IoError::Config {
                    file: PathBuf::new(),
                    key: format!("liggghts.{role}"),
                    message: format!(
                        "the {role} compute needs the keywords id and force{} to be read",
                        if wall { " and pos" } else { "" }
                    ),
                });
            }
            Ok(())
        };
        let open = |p: Option<(PathBuf, Option<String>)>, role: &'static str| -> Result<Option<LocalDump>, IoError> {
            p.map(|(path, compute)| {
                Ok(LocalDump {
                    reader: DumpReader::open(&path)?,
                    compute,
                    role,
                })
            })
            .transpose()
        };
        if self.pairs.is_some() {
            need(&self.groups, false, "pair/gran/local")?;
        }
        if self.walls.is_some() {
            need(&self.wall_groups, true, "wall/gran/local")?;
        }
        Ok(LiggghtsFrames {
            particles: b.open()?,
            particle_file: self.particles,
            pairs: open(self.pairs, "pair/gran/local")?,
            walls: open(self.walls, "wall/gran/local")?,
            groups: self.groups,
            wall_groups: self.wall_groups,
            done: false,
        })
    }
}

impl LiggghtsFrames {
    /// A builder for the particle dump `particles`.
    pub fn builder(particles: &Path) -> LiggghtsFramesBuilder {
        LiggghtsFramesBuilder::new(particles)
    }

    /// The next frame; `Ok(None)` when every input has ended.
    pub fn next_frame(&mut self) -> Result<Option<Frame>, IoError> {
        let Some(mut frame) = self.particles.next_frame()? else {
            for d in [self.pairs.as_mut(), self.walls.as_mut()].into_iter().flatten() {
                if let Some(h) = d.reader.next_header()? {
                    return Err(IoError::UnmatchedFrame {
                        file: d.reader.path().to_path_buf(),
                        line: h.step_line,
                        step: h.step,
                        other_role: "particle".into(),
                        other: self.particle_file.clone(),
                    });
                }
            }
            return Ok(None);
        };
        let ids: std::collections::HashMap<u64, u32> = frame
            .particles
            .id
            .iter()
            .enumerate()
            .map(|(k, &id)| (id, k as u32))
            .collect();
        let pfile = self.particle_file.clone();
        let mut pair_lines = None;
        if let Some(d) = self.pairs.as_mut() {
            let h = matching(d, &frame, &pfile)?;
            let lines = read_pairs(d, &h, &self.groups, &ids, &pfile, &mut frame)?;
            pair_lines = Some((d.reader.path().to_path_buf(), lines));
        }
        if let Some(d) = self.walls.as_mut() {
            let h = matching(d, &frame, &pfile)?;
            read_walls(d, &h, &self.wall_groups, &ids, &pfile, &mut frame)?;
        }
        // The particles passed the check in the LAMMPS reader; this checks the contacts.
        check_frame(&frame, &pfile, None, |site| match (site, &pair_lines) {
            (DefectSite::Pair(k), Some((file, lines))) => Some((file.clone(), lines.get(k).copied())),
            _ => None,
        })?;
        Ok(Some(frame))
    }
}

/// The next header of `d`, which must have the frame's step.
fn matching(d: &mut LocalDump, frame: &Frame, pfile: &Path) -> Result<DumpHeader, IoError> {
    match d.reader.next_header()? {
        None => Err(IoError::Io {
            path: d.reader.path().to_path_buf(),
            line: None,
            source: std::io::Error::new(
                std::io::ErrorKind::UnexpectedEof,
                format!(
                    "the {} dump ended after {} frames, but {} has a frame at step {}",
                    d.role,
                    d.reader.frames_read(),
                    pfile.display(),
                    frame.step
                ),
            ),
        }),
        Some(h) if h.step != frame.step => Err(IoError::Malformed {
            file: d.reader.path().to_path_buf(),
            line: h.step_line,
            message: format!(
                "steps disagree: this {} frame has step {}, but the particle frame read with it ({}) has step {}",
                d.role,
                h.step,
                pfile.display(),
                frame.step
            ),
        }),
        Some(h) => Ok(h),
    }
}

fn unknown(d: &LocalDump, id: u64, line: usize, step: i64, pfile: &Path) -> IoError {
    IoError::UnknownParticle {
        file: d.reader.path().to_path_buf(),
        line,
        id,
        step,
        particles: pfile.to_path_buf(),
    }
}

fn read_pairs(
    d: &mut LocalDump,
    h: &DumpHeader,
    g: &LocalGroups,
    ids: &std::collections::HashMap<u64, u32>,
    pfile: &Path,
    frame: &mut Frame,
) -> Result<Vec<usize>, IoError> {
    let name = d.compute_name(h)?;
    let (_, id0, f0) = g.offsets();
    let mut sel = RowSelection::new(h.columns.len());
    let id1 = sel.select(d.column(h, &name, id0, "id1")?, ValueKind::Int);
    let id2 = sel.select(d.column(h, &name, id0 + 1, "id2")?, ValueKind::Int);
    let mut fs = [0; 3];
    for (a, key) in ["fx", "fy", "fz"].iter().enumerate() {
        fs[a] = sel.select(d.column(h, &name, f0 + a, key)?, ValueKind::Float);
    }
    let step = frame.step;
    let Frame {
        particles,
        pairs,
        sim_box,
        ..
    } = frame;
    let mut points = Vec::with_capacity(h.capacity);
    let path = d.reader.path().to_path_buf();
    let mut rows: Vec<(usize, u64, u64, Vec3)> = Vec::with_capacity(h.capacity);
    d.reader.for_each_row(h, &sel, |row| {
        let f = row.floats;
        rows.push((
            row.line,
            row.ints[id1],
            row.ints[id2],
            Vec3::new(f[fs[0]], f[fs[1]], f[fs[2]]),
        ));
        Ok(())
    })?;
    let mut lines = Vec::with_capacity(rows.len());
    for (line, a, b, force) in rows {
        let i = *ids.get(&a).ok_or_else(|| unknown(d, a, line, step, pfile))?;
        let j = *ids.get(&b).ok_or_else(|| unknown(d, b, line, step, pfile))?;
        if i == j {
            return Err(IoError::Malformed {
                file: path.clone(),
                line,
                message: format!("contact of particle {a} with itself"),
            });
        }
        let (ri, rj) = (particles.radius[i as usize], particles.radius[j as usize]);
        let mut dv = particles.position[j as usize] - particles.position[i as usize];
        if let Some(b) = sim_box {
            dv = b.minimum_image(dv);
        }
        let len = dv.length();
        if len <= 0.0 {
            return Err(IoError::Malformed {
                file: path.clone(),
                line,
                message: format!("particles {a} and {b} are at the same position"),
            });
        }
        let n = dv / len;
        let delta = ri + rj - len;
        pairs.i.push(i);
        pairs.j.push(j);
        pairs.force.push(force);
        points.push(particles.position[i as usize] + (ri - 0.5 * delta) * n);
        lines.push(line);
    }
    pairs.point = Some(points);
    Ok(lines)
}

fn read_walls(
    d: &mut LocalDump,
    h: &DumpHeader,
    g: &LocalGroups,
    ids: &std::collections::HashMap<u64, u32>,
    pfile: &Path,
    frame: &mut Frame,
) -> Result<(), IoError> {
    let name = d.compute_name(h)?;
    let (p0, id0, f0) = g.offsets();
    let mut sel = RowSelection::new(h.columns.len());
    let mesh = sel.select(d.column(h, &name, id0, "mesh")?, ValueKind::Int);
    let pid = sel.select(d.column(h, &name, id0 + 2, "id")?, ValueKind::Int);
    let mut fs = [0; 3];
    let mut cs = [0; 3];
    for a in 0..3 {
        fs[a] = sel.select(d.column(h, &name, f0 + a, ["fx", "fy", "fz"][a])?, ValueKind::Float);
        cs[a] = sel.select(d.column(h, &name, p0 + a, ["cx", "cy", "cz"][a])?, ValueKind::Float);
    }
    let mut rows: Vec<(usize, u64, u64, Vec3, Vec3)> = Vec::with_capacity(h.capacity);
    d.reader.for_each_row(h, &sel, |row| {
        let f = row.floats;
        rows.push((
            row.line,
            row.ints[mesh],
            row.ints[pid],
            Vec3::new(f[fs[0]], f[fs[1]], f[fs[2]]),
            Vec3::new(f[cs[0]], f[cs[1]], f[cs[2]]),
        ));
        Ok(())
    })?;
    let step = frame.step;
    let path = d.reader.path().to_path_buf();
    for (line, m, id, force, c) in rows {
        let i = *ids.get(&id).ok_or_else(|| unknown(d, id, line, step, pfile))?;
        let wall = u32::try_from(m).map_err(|_| IoError::InvalidNumber {
            file: path.clone(),
            line,
            column: format!("c_{name}[{id0}]"),
            expected: "a mesh index below 2^32",
            found: m.to_string(),
        })?;
        let n = c - frame.particles.position[i as usize];
        let len = n.length();
        if len <= 0.0 {
            return Err(IoError::Malformed {
                file: path.clone(),
                line,
                message: format!("zero wall normal (contact point − particle centre) for particle id {id}"),
            });
        }
        let w = &mut frame.walls;
        w.particle.push(i);
        w.wall.push(wall);
        w.force.push(force);
        w.point.push(c);
        w.normal.push(n / len);
    }
    Ok(())
}

impl Iterator for LiggghtsFrames {
    type Item = Result<Frame, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        crate::error::fused_next(self, |s| &mut s.done, Self::next_frame)
    }
}
