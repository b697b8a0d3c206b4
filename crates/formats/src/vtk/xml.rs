//! The VTK XML pieces shared by every writer: the file envelope and `DataArray`s with
//! base64-encoded binary data.
//!
//! Encoding (VTK's "binary" inline format, uncompressed): each array is the base64 of a
//! little-endian `UInt64` byte count (the file declares `header_type="UInt64"`) followed by the
//! base64 of the little-endian data; the two are encoded separately and concatenated, as VTK's
//! own writer and reader do.
//!
//! Appended raw data (`AppendedData`, the field writers' choice: no base64 inflation, no
//! encoding pass, so a field file is written at the speed of the disk): each `DataArray` is an
//! empty element with `format="appended"` and `offset` = its byte position after the `_` that
//! opens `<AppendedData encoding="raw">`; there each array is a little-endian `UInt64` byte
//! count followed by the little-endian data, one after the other.

use std::fmt::Write as _;
use std::path::Path;

use crate::atomic::TextFile;
use crate::error::IoError;

use crate::mercury::text::fmt_f64;

const B64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Appends the standard base64 encoding (with `=` padding) of `bytes` to `out`.
pub fn base64_encode(bytes: &[u8], out: &mut String) {
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        out.push(B64[(n >> 18) as usize & 63] as char);
        out.push(B64[(n >> 12) as usize & 63] as char);
        out.push(if chunk.len() > 1 {
            B64[(n >> 6) as usize & 63] as char
        } else {
            '='
        });
        out.push(if chunk.len() > 2 {
            B64[n as usize & 63] as char
        } else {
            '='
        });
    }
}

/// The values of one array.
pub(crate) enum Values<'a> {
    /// `Float64`.
    F64(&'a [f64]),
    /// `Int64`.
    I64(&'a [i64]),
    /// `UInt8`.
    U8(&'a [u8]),
}

impl Values<'_> {
    fn type_name(&self) -> &'static str {
        match self {
            Values::F64(_) => "Float64",
            Values::I64(_) => "Int64",
            Values::U8(_) => "UInt8",
        }
    }

    fn bytes(&self) -> Vec<u8> {
        let mut out = Vec::new();
        self.append_bytes(&mut out);
        out
    }

    fn byte_len(&self) -> usize {
        match self {
            Values::F64(v) => 8 * v.len(),
            Values::I64(v) => 8 * v.len(),
            Values::U8(v) => v.len(),
        }
    }

    fn append_bytes(&self, out: &mut Vec<u8>) {
        out.reserve(self.byte_len());
        match self {
            Values::F64(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Values::I64(v) => v.iter().for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Values::U8(v) => out.extend_from_slice(v),
        }
    }
}

/// The raw bytes of a file's appended arrays, collected while its XML is written.
#[derive(Default)]
pub(crate) struct AppendedData {
    bytes: Vec<u8>,
}

impl AppendedData {
    /// Appends an empty `<DataArray … format="appended" offset="N"/>` to `out` and its byte
    /// count and data to the appended block; `components` and `tuples` as in [`data_array`].
    pub(crate) fn array(
        &mut self,
        out: &mut String,
        name: &str,
        n_components: usize,
        values: Values<'_>,
        components: Option<&[String]>,
        tuples: Option<usize>,
    ) {
        let format = format!("format=\"appended\" offset=\"{}\"", self.bytes.len());
        array_tag(out, name, n_components, &values, components, tuples, &format);
        out.push_str("/>\n");
        self.bytes.extend_from_slice(&(values.byte_len() as u64).to_le_bytes());
        values.append_bytes(&mut self.bytes);
    }

    /// Writes `path` atomically: `xml` (the file up to the dataset element's end), the
    /// appended block and `</VTKFile>`.
    pub(crate) fn write_file(self, path: &Path, xml: &str) -> Result<(), IoError> {
        let mut f = TextFile::create(path)?;
        f.write_str(xml)?;
        f.write_str("<AppendedData encoding=\"raw\">\n_")?;
        f.write_bytes(&self.bytes)?;
        f.write_str("\n</AppendedData>\n</VTKFile>\n")?;
        f.commit()
    }
}

/// Appends `<DataArray …>base64</DataArray>` to `out`. `components` names the components
/// (`ComponentName0…` attributes) when given; `tuples` adds `NumberOfTuples` (needed in
/// `FieldData`).
pub(crate) fn data_array(
    out: &mut String,
    name: &str,
    n_components: usize,
    values: Values<'_>,
    components: Option<&[String]>,
    tuples: Option<usize>,
) {
    array_tag(
        out,
        name,
        n_components,
        &values,
        components,
        tuples,
        "format=\"binary\"",
    );
    out.push('>');
    let data = values.bytes();
    base64_encode(&(data.len() as u64).to_le_bytes(), out);
    base64_encode(&data, out);
    out.push_str("</DataArray>\n");
}

/// `<DataArray` with its attributes (`format` is the encoding's attributes), unclosed.
fn array_tag(
    out: &mut String,
    name: &str,
    n_components: usize,
    values: &Values<'_>,
    components: Option<&[String]>,
    tuples: Option<usize>,
    format: &str,
) {
    let _ = write!(
        out,
        "<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{n_components}\" {format}",
        values.type_name(),
        escape(name)
    );
    if let Some(t) = tuples {
        let _ = write!(out, " NumberOfTuples=\"{t}\"");
    }
    if let Some(c) = components {
        for (k, n) in c.iter().enumerate() {
            let _ = write!(out, " ComponentName{k}=\"{}\"", escape(n));
        }
    }
}

/// The opening of a VTK XML file of `kind` (e.g. `ImageData`).
pub(crate) fn open_file(out: &mut String, kind: &str) {
    let _ = writeln!(
        out,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    );
}

/// `<FieldData>` with the time as `TimeValue` (one tuple).
pub(crate) fn time_field(out: &mut String, time: f64) {
    out.push_str("<FieldData>\n");
    data_array(out, "TimeValue", 1, Values::F64(&[time]), None, Some(1));
    out.push_str("</FieldData>\n");
}

/// Three numbers as an attribute value.
pub(crate) fn triple(v: [f64; 3]) -> String {
    format!("{} {} {}", fmt_f64(v[0]), fmt_f64(v[1]), fmt_f64(v[2]))
}

/// XML attribute escaping.
pub(crate) fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    // Proves: the encoder matches RFC 4648's test vectors (padding included).
    #[test]
    fn base64_vectors() {
        for (raw, enc) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            let mut s = String::new();
            base64_encode(raw.as_bytes(), &mut s);
            assert_eq!(s, enc);
        }
    }
}
