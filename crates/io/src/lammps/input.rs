//! The `[input]` table of the averaging config, and [`open_frames`] that turns it into a
//! [`FrameStream`].
//!
//! ```toml
//! [input]
//! format = "lammps"
//! particles = "run/particles.*.dump"      # path or glob
//! contacts = "run/contacts.*.dump"        # optional
//! walls = ["run/wall_side.dump"]          # optional
//! timestep = 0.001                        # time = step * timestep
//! density = 1.9098593                     # particle density, when the dump has no mass column
//! contact_layout = "vector"               # or "lammps-pair-local"
//! wall_layout = "vector"                  # or "lammps-wall-gran"
//! [input.particle_columns]                # optional renaming (internal name = "dump column name")
//! [input.contact_columns]
//! id1 = "c_pp[1]"
//! [input.wall_columns]
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::columns::{ColumnMap, ContactLayout, WallLayout};
use super::frames::{expand_paths, FrameStream, FrameStreamBuilder};
use crate::error::IoError;

/// The input file format.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InputFormat {
    /// LAMMPS text dumps (`dump custom` / `dump local`).
    #[default]
    Lammps,
    /// grainfield binary frames (`.gfb`, [`crate::binary`]): `particles` names the one file,
    /// which holds contacts and walls too; the other path and column keys are not used.
    Binary,
}

fn yes() -> bool {
    true
}

/// The `[input]` table: where the DEM frames are and how to read them. Unknown keys are errors.
///
/// Paths are relative to the config file's folder (the `base_dir` of [`open_frames`]).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputConfig {
    /// Input format: `"lammps"` (default) or `"binary"` (`particles = "frames.gfb"`).
    #[serde(default)]
    pub format: InputFormat,
    /// Particle dumps (`dump custom`): a path or a glob (`*`, `?`, `[...]`); glob matches are
    /// read in natural order of their names (`particles.200.dump` before `particles.1000.dump`).
    /// Required.
    pub particles: String,
    /// Pair-contact dumps: a path or a glob, read in natural order. Optional: without it the
    /// frames have no pair contacts.
    #[serde(default)]
    pub contacts: Option<String>,
    /// Wall-contact dumps, one entry per wall (each a path or a glob); the entry's index is
    /// `WallContacts::wall`. Default: none.
    #[serde(default)]
    pub walls: Vec<String>,
    /// Time per step in the dump's time unit (time = step × timestep); for LAMMPS `units lj`
    /// with d = m = g = 1 that is grainfield's reduced time √(d/g). Typical 1e-5–1e-3.
    /// Default: none, then the dump's `ITEM: TIME` is used and a dump without it is an error.
    #[serde(default)]
    pub timestep: Option<f64>,
    /// Particle density ρ_p in the dump's mass/length³ unit, used when the particle dump has no
    /// mass column: m = ρ_p (4/3) π R³ (reduced units: 6/π = 1.9098593). Default: none (the
    /// mass column is then required). A mass column, when present, wins.
    #[serde(default)]
    pub density: Option<f64>,
    /// Layout of the contact dumps: `"vector"` (default; `id1 id2 fx fy fz` + optional
    /// columns) or `"lammps-pair-local"` (`compute property/local patom1 patom2` +
    /// `compute pair/local dist force p1..p12`).
    #[serde(default)]
    pub contact_layout: ContactLayout,
    /// Layout of the wall dumps: `"vector"` (default; `id fx fy fz cx cy cz nx ny nz` +
    /// optional `tx ty tz`, `w`, `q`) or `"lammps-wall-gran"` (the `contacts` array
    /// `f_FIX[1..8]` of `fix wall/gran`).
    #[serde(default)]
    pub wall_layout: WallLayout,
    /// For `lammps-wall-gran`: the fix name of each wall (same length as `walls`), giving the
    /// default columns `f_<name>[1..8]`. Default: empty, then each dump's fix is found in its
    /// header (the one `f_NAME[1]` column).
    #[serde(default)]
    pub wall_fixes: Vec<String>,
    /// For `lammps-pair-local`: reconstruct the pair torques m_ij, m_ji from the tangential and
    /// rolling forces. Default true; set false for a contact model with twisting torque (the
    /// dump has only its magnitude).
    #[serde(default = "yes")]
    pub pair_torques: bool,
    /// Renaming of particle columns: internal key = dump column name. Keys: `id x y z vx vy vz
    /// omegax omegay omegaz radius mass intrinsic_energy heat_source`. Default: the key names.
    #[serde(default)]
    pub particle_columns: BTreeMap<String, String>,
    /// Renaming of contact columns (keys depend on `contact_layout`, see
    /// [`crate::lammps::columns`]). Default: the layout's names.
    #[serde(default)]
    pub contact_columns: BTreeMap<String, String>,
    /// Renaming of wall columns, applied to every wall (keys depend on `wall_layout`).
    /// Default: the layout's names.
    #[serde(default)]
    pub wall_columns: BTreeMap<String, String>,
}

impl InputConfig {
    /// Checks values and column keys; `config_file` is named in the errors
    /// ([`IoError::Config`] with keys like `input.contact_columns.fx`).
    pub fn validate(&self, config_file: &Path) -> Result<(), IoError> {
        let err = |key: &str, message: String| IoError::Config {
            file: config_file.to_path_buf(),
            key: format!("input.{key}"),
            message,
        };
        if self.format == InputFormat::Binary {
            let unused = [
                ("contacts", self.contacts.is_some()),
                ("walls", !self.walls.is_empty()),
                ("wall_fixes", !self.wall_fixes.is_empty()),
                ("particle_columns", !self.particle_columns.is_empty()),
                ("contact_columns", !self.contact_columns.is_empty()),
                ("wall_columns", !self.wall_columns.is_empty()),
            ];
            if let Some((k, _)) = unused.iter().find(|(_, given)| *given) {
                return Err(err(
                    k,
                    "not used with format = \"binary\" (the .gfb file holds every table)".into(),
                ));
            }
        }
        if let Some(dt) = self.timestep {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(err("timestep", format!("expected a positive number, found {dt}")));
            }
        }
        if let Some(rho) = self.density {
            if !(rho.is_finite() && rho > 0.0) {
                return Err(err("density", format!("expected a positive number, found {rho}")));
            }
        }
        if !self.wall_fixes.is_empty() && self.wall_fixes.len() != self.walls.len() {
            return Err(err(
                "wall_fixes",
                format!(
                    "expected one fix name per wall ({}), found {}",
                    self.walls.len(),
                    self.wall_fixes.len()
                ),
            ));
        }
        if !self.wall_fixes.is_empty() && self.wall_layout != WallLayout::LammpsWallGran {
            return Err(err(
                "wall_fixes",
                "only used with wall_layout = \"lammps-wall-gran\"".into(),
            ));
        }
        if self.contacts.is_none() && !self.contact_columns.is_empty() {
            return Err(err("contact_columns", "given, but there is no `contacts` input".into()));
        }
        if self.walls.is_empty() && !self.wall_columns.is_empty() {
            return Err(err("wall_columns", "given, but there are no `walls`".into()));
        }
        self.particle_map(config_file)?;
        self.contact_map(config_file)?;
        self.wall_map(None, config_file)?;
        Ok(())
    }

    fn renamed(
        mut map: ColumnMap,
        table: &str,
        renames: &BTreeMap<String, String>,
        file: &Path,
    ) -> Result<ColumnMap, IoError> {
        for (k, c) in renames {
            map.rename(k, c.as_str()).map_err(|e| IoError::Config {
                file: file.to_path_buf(),
                key: format!("input.{table}.{k}"),
                message: e.to_string(),
            })?;
        }
        Ok(map)
    }

    fn particle_map(&self, file: &Path) -> Result<ColumnMap, IoError> {
        Self::renamed(ColumnMap::particles(), "particle_columns", &self.particle_columns, file)
    }

    fn contact_map(&self, file: &Path) -> Result<ColumnMap, IoError> {
        Self::renamed(
            ColumnMap::contacts(self.contact_layout),
            "contact_columns",
            &self.contact_columns,
            file,
        )
    }

    fn wall_map(&self, b: Option<usize>, file: &Path) -> Result<ColumnMap, IoError> {
        let mut map = ColumnMap::walls(self.wall_layout);
        if let Some(fix) = b.and_then(|b| self.wall_fixes.get(b)) {
            map = map.with_fix(fix.as_str());
        }
        Self::renamed(map, "wall_columns", &self.wall_columns, file)
    }

    /// The [`FrameStreamBuilder`] this config describes, paths expanded against `base_dir`.
    pub fn builder(&self, base_dir: &Path) -> Result<FrameStreamBuilder, IoError> {
        let file = base_dir;
        let mut b =
            FrameStream::builder(expand_paths(&self.particles, base_dir)?).particle_columns(self.particle_map(file)?);
        if let Some(c) = &self.contacts {
            b = b.contacts(expand_paths(c, base_dir)?, self.contact_map(file)?);
        }
        for (k, w) in self.walls.iter().enumerate() {
            b = b.wall(expand_paths(w, base_dir)?, self.wall_map(Some(k), file)?);
        }
        if let Some(dt) = self.timestep {
            b = b.timestep(dt);
        }
        if let Some(rho) = self.density {
            b = b.density(rho);
        }
        Ok(b.pair_torques(self.pair_torques))
    }
}

/// Opens the frames described by `input`; relative paths are relative to `base_dir` (the config
/// file's folder). Config errors found here name `base_dir` as their file: call
/// [`InputConfig::validate`] with the config file's path first for exact messages.
pub fn open_frames(input: &InputConfig, base_dir: &Path) -> Result<InputFrames, IoError> {
    let shown: PathBuf = base_dir.to_path_buf();
    input.validate(&shown)?;
    match input.format {
        InputFormat::Lammps => Ok(InputFrames::Lammps(input.builder(base_dir)?.open()?)),
        InputFormat::Binary => Ok(InputFrames::Binary(
            crate::binary::BinaryFrames::open(&base_dir.join(&input.particles))?.into_iter(),
        )),
    }
}

/// The frames [`open_frames`] streams: LAMMPS dumps or a binary `.gfb` file.
#[allow(clippy::large_enum_variant)]
pub enum InputFrames {
    /// LAMMPS text dumps.
    Lammps(FrameStream),
    /// A `.gfb` file.
    Binary(crate::binary::IntoIter),
}

impl From<FrameStream> for InputFrames {
    fn from(s: FrameStream) -> Self {
        InputFrames::Lammps(s)
    }
}

impl Iterator for InputFrames {
    type Item = Result<grainfield_core::Frame, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        match self {
            InputFrames::Lammps(s) => s.next(),
            InputFrames::Binary(b) => b.next(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize)]
    struct Doc {
        input: InputConfig,
    }

    // Proves: the documented example of the [input] table parses as written, with defaults for
    // the keys it leaves out, and column tables are checked against the layout's keys.
    #[test]
    fn example_parses() {
        let text = r#"
[input]
format = "lammps"
particles = "run/particles.*.dump"      # path or glob
contacts = "run/contacts.*.dump"        # optional
walls = ["run/wall_side.dump"]          # optional
timestep = 0.001                        # time = step * timestep
density = 1.9098593                     # particle density, when the dump has no mass column
contact_layout = "vector"               # or "lammps-pair-local"
wall_layout = "vector"                  # or "lammps-wall-gran"
[input.particle_columns]                # optional renaming (internal name = "dump column name")
[input.contact_columns]                 # optional renaming, default names as above
id1 = "c_pp[1]"
[input.wall_columns]
"#;
        let doc: Doc = toml::from_str(text).unwrap();
        let i = doc.input;
        assert_eq!(i.timestep, Some(0.001));
        assert_eq!(i.walls, ["run/wall_side.dump"]);
        assert!(i.pair_torques);
        i.validate(Path::new("avg.toml")).unwrap();
        let mut bad = i.clone();
        bad.contact_layout = ContactLayout::LammpsPairLocal;
        bad.contact_columns.insert("fx".into(), "f1".into());
        let e = bad.validate(Path::new("avg.toml")).unwrap_err().to_string();
        assert!(
            e.starts_with("avg.toml: input.contact_columns.fx: unknown column key 'fx'"),
            "{e}"
        );
        assert!(e.contains("id1, id2, dist, fn"), "{e}");
    }
}
