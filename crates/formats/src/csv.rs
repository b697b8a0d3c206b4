//! `fields.csv`: `#` comment lines (kernel, parameters, units, stress convention), one header
//! line of column names, then one row per (time, probe).
//!
//! Files are written to a temporary file beside the target and renamed into place, so an
//! interrupted run never leaves a half-written table under the final name.

use crate::error::IoError;
use grainfield_core::FieldTable;
use std::io::Write;
use std::path::Path;

/// Writes `table` with the given comment lines (without the leading `# `).
pub fn write_fields_csv(path: &Path, table: &FieldTable, comments: &[String]) -> Result<(), IoError> {
    write_atomically(path, |w| {
        for c in comments {
            writeln!(w, "# {c}")?;
        }
        writeln!(w, "{}", table.columns.join(","))?;
        let mut line = String::new();
        for row in &table.rows {
            line.clear();
            for (k, v) in row.iter().enumerate() {
                if k > 0 {
                    line.push(',');
                }
                if v.is_nan() {
                    line.push_str("nan");
                } else {
                    use std::fmt::Write as _;
                    let _ = write!(line, "{v:e}");
                }
            }
            line.push('\n');
            w.write_all(line.as_bytes())?;
        }
        Ok(())
    })
}

/// Runs `body` on a buffered temporary file next to `path`, then renames it to `path`.
pub fn write_atomically(path: &Path, body: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<(), IoError> {
    let io_err = |e: std::io::Error| IoError::Io {
        path: path.to_path_buf(),
        line: None,
        source: e,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io_err)?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        body(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        Ok(())
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io_err(e));
    }
    std::fs::rename(&tmp, path).map_err(io_err)
}
