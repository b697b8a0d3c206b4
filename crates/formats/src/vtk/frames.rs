//! DEM frames as VTK unstructured grids: particles as points (vertex cells) carrying their
//! state, and the contact network as line cells carrying the force.
//!
//! Particle file (`.vtu`): points = centres; point arrays `id` (Int64), `velocity` (3),
//! `spin` (3, angular velocity), `radius`, `mass`. Use a Glyph filter with `radius` as scale
//! (scale factor 2) to draw the spheres in ParaView.
//!
//! Contact file (`.vtu`): points = the particle centres (in frame order) followed by one point
//! per wall contact (its contact point); cells = one line per pair contact (i → j) and one
//! line per wall contact (particle centre → contact point). Cell arrays: `force` (3; pairs:
//! f_ij, the force on i from j; walls: the force on the particle), `force_magnitude`, `kind`
//! (0 pair, 1 wall), `wall` (wall index, −1 for pairs). Point array `id` (particle id; −1 for
//! wall contact points). Pairs across a periodic boundary are drawn between the two centres
//! as stored (a long line).

use std::path::{Path, PathBuf};

use grainfield_core::Frame;

use super::xml::{data_array, open_file, time_field, Values};
use super::{cells, unstructured_points, write_pvd};
use crate::atomic::TextFile;
use crate::error::IoError;

fn write_text(path: &Path, s: &str) -> Result<(), IoError> {
    let mut f = TextFile::create(path)?;
    f.write_str(s)?;
    f.commit()
}

/// Writes the particles of `frame` as a `.vtu` file.
pub fn write_particles_vtu(path: &Path, frame: &Frame) -> Result<(), IoError> {
    let p = &frame.particles;
    let n = p.len();
    let mut s = String::new();
    open_file(&mut s, "UnstructuredGrid");
    s.push_str("<UnstructuredGrid>\n");
    time_field(&mut s, frame.time);
    s.push_str(&format!(
        "<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n<PointData>\n"
    ));
    let ids: Vec<i64> = p.id.iter().map(|&i| i as i64).collect();
    data_array(&mut s, "id", 1, Values::I64(&ids), None, None);
    let flat = |v: &[grainfield_core::Vec3]| -> Vec<f64> { v.iter().flat_map(|x| x.to_array()).collect() };
    let xyz: Vec<String> = ["x", "y", "z"].map(String::from).to_vec();
    data_array(&mut s, "velocity", 3, Values::F64(&flat(&p.velocity)), Some(&xyz), None);
    data_array(&mut s, "spin", 3, Values::F64(&flat(&p.spin)), Some(&xyz), None);
    data_array(&mut s, "radius", 1, Values::F64(&p.radius), None, None);
    data_array(&mut s, "mass", 1, Values::F64(&p.mass), None, None);
    s.push_str("</PointData>\n<CellData>\n</CellData>\n");
    unstructured_points(&mut s, &flat(&p.position));
    let conn: Vec<i64> = (0..n as i64).collect();
    let offs: Vec<i64> = (1..=n as i64).collect();
    cells(&mut s, &conn, &offs, &vec![1u8; n]);
    s.push_str("</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    write_text(path, &s)
}

/// Writes the contact network of `frame` as a `.vtu` file of lines.
pub fn write_contacts_vtu(path: &Path, frame: &Frame) -> Result<(), IoError> {
    let p = &frame.particles;
    let (c, w) = (&frame.pairs, &frame.walls);
    let n_points = p.len() + w.len();
    let n_cells = c.len() + w.len();
    let mut pts: Vec<f64> = p.position.iter().flat_map(|x| x.to_array()).collect();
    pts.extend(w.point.iter().flat_map(|x| x.to_array()));
    let mut ids: Vec<i64> = p.id.iter().map(|&i| i as i64).collect();
    ids.extend(std::iter::repeat_n(-1, w.len()));
    let mut conn = Vec::with_capacity(2 * n_cells);
    let mut force = Vec::with_capacity(3 * n_cells);
    let mut mag = Vec::with_capacity(n_cells);
    let mut kind = Vec::with_capacity(n_cells);
    let mut wall = Vec::with_capacity(n_cells);
    for k in 0..c.len() {
        conn.extend([c.i[k] as i64, c.j[k] as i64]);
        force.extend(c.force[k].to_array());
        mag.push(c.force[k].length());
        kind.push(0i64);
        wall.push(-1i64);
    }
    for k in 0..w.len() {
        conn.extend([w.particle[k] as i64, (p.len() + k) as i64]);
        force.extend(w.force[k].to_array());
        mag.push(w.force[k].length());
        kind.push(1);
        wall.push(w.wall[k] as i64);
    }
    let mut s = String::new();
    open_file(&mut s, "UnstructuredGrid");
    s.push_str("<UnstructuredGrid>\n");
    time_field(&mut s, frame.time);
    s.push_str(&format!(
        "<Piece NumberOfPoints=\"{n_points}\" NumberOfCells=\"{n_cells}\">\n<PointData>\n"
    ));
    data_array(&mut s, "id", 1, Values::I64(&ids), None, None);
    s.push_str("</PointData>\n<CellData>\n");
    let xyz: Vec<String> = ["x", "y", "z"].map(String::from).to_vec();
    data_array(&mut s, "force", 3, Values::F64(&force), Some(&xyz), None);
    data_array(&mut s, "force_magnitude", 1, Values::F64(&mag), None, None);
    data_array(&mut s, "kind", 1, Values::I64(&kind), None, None);
    data_array(&mut s, "wall", 1, Values::I64(&wall), None, None);
    s.push_str("</CellData>\n");
    unstructured_points(&mut s, &pts);
    let offs: Vec<i64> = (1..=n_cells as i64).map(|k| 2 * k).collect();
    cells(&mut s, &conn, &offs, &vec![3u8; n_cells]);
    s.push_str("</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    write_text(path, &s)
}

/// Writes a series of frames as `STEM.particles.000000.vtu`, `STEM.contacts.000000.vtu`, …
/// into a folder, and on [`FrameVtkSeries::finish`] the collections `STEM.particles.pvd` and
/// `STEM.contacts.pvd`.
pub struct FrameVtkSeries {
    dir: PathBuf,
    stem: String,
    contacts: bool,
    particle_entries: Vec<(f64, String)>,
    contact_entries: Vec<(f64, String)>,
    files: Vec<PathBuf>,
}

impl FrameVtkSeries {
    /// A series in `dir` named `stem`; `contacts` adds the contact-network files.
    pub fn new(dir: &Path, stem: &str, contacts: bool) -> Self {
        FrameVtkSeries {
            dir: dir.to_path_buf(),
            stem: stem.to_string(),
            contacts,
            particle_entries: Vec::new(),
            contact_entries: Vec::new(),
            files: Vec::new(),
        }
    }

    /// Writes the files of one frame.
    pub fn write_frame(&mut self, frame: &Frame) -> Result<(), IoError> {
        let k = self.particle_entries.len();
        let name = format!("{}.particles.{k:06}.vtu", self.stem);
        let path = self.dir.join(&name);
        write_particles_vtu(&path, frame)?;
        self.files.push(path);
        self.particle_entries.push((frame.time, name));
        if self.contacts {
            let name = format!("{}.contacts.{k:06}.vtu", self.stem);
            let path = self.dir.join(&name);
            write_contacts_vtu(&path, frame)?;
            self.files.push(path);
            self.contact_entries.push((frame.time, name));
        }
        Ok(())
    }

    /// Writes the `.pvd` collections; returns every file written.
    pub fn finish(mut self) -> Result<Vec<PathBuf>, IoError> {
        let pvd = self.dir.join(format!("{}.particles.pvd", self.stem));
        write_pvd(&pvd, &self.particle_entries)?;
        self.files.push(pvd);
        if self.contacts {
            let pvd = self.dir.join(format!("{}.contacts.pvd", self.stem));
            write_pvd(&pvd, &self.contact_entries)?;
            self.files.push(pvd);
        }
        Ok(self.files)
    }
}
