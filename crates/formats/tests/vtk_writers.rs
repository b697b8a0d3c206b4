//! The VTK writers' output parsed back as XML, without VTK.
//!
//! What this proves: every file kind (`.vti` grid series + `.pvd`, `.vts` cylindrical sectors
//! and rings with real point coordinates, `.vtu` probe points, particles and contact lines)
//! is well-formed VTK XML of the right type, declares its arrays as binary base64 (frames) or
//! appended raw data (fields) whose UInt64 byte header matches the data, and holds arrays with the expected names, component counts, tuple
//! counts and values (taken from the source table or frame; tensors row-major). The same
//! expectations are checked with VTK's own reader in `vtk_python.rs`.

#[path = "vtk/common.rs"]
mod common;

use std::collections::HashMap;

/// One `<DataArray>`: its location, attributes and decoded values.
#[derive(Debug)]
struct Array {
    location: String,
    attrs: HashMap<String, String>,
    values: Vec<f64>,
}

fn b64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => (c - b'A') as u32,
            b'a'..=b'z' => (c - b'a' + 26) as u32,
            b'0'..=b'9' => (c - b'0' + 52) as u32,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("bad base64 character {c}"),
        }
    };
    let mut out = Vec::new();
    let bytes: Vec<u8> = s.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    assert_eq!(bytes.len() % 4, 0, "base64 length");
    for q in bytes.chunks(4) {
        let pad = q.iter().filter(|&&c| c == b'=').count();
        let n = q
            .iter()
            .take(4 - pad)
            .enumerate()
            .fold(0u32, |n, (k, &c)| n | (val(c) << (18 - 6 * k)));
        let b = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&b[..3 - pad]);
    }
    out
}

fn attrs(tag: &str) -> HashMap<String, String> {
    let mut m = HashMap::new();
    let mut rest = tag;
    while let Some(eq) = rest.find("=\"") {
        let key = rest[..eq]
            .rsplit(|c: char| c.is_whitespace())
            .next()
            .unwrap()
            .to_string();
        let after = &rest[eq + 2..];
        let end = after.find('"').unwrap();
        m.insert(key, after[..end].to_string());
        rest = &after[end + 1..];
    }
    m
}

/// The attributes of the first `<NAME …>` tag.
fn tag_attrs(xml: &str, name: &str) -> HashMap<String, String> {
    let start = xml.find(&format!("<{name} ")).unwrap_or_else(|| panic!("no <{name}>"));
    let end = start + xml[start..].find('>').unwrap();
    attrs(&xml[start..end])
}

/// The little-endian values of one array's bytes.
fn decode(data: &[u8], kind: &str) -> Vec<f64> {
    match kind {
        "Float64" => data
            .chunks(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect(),
        "Int64" => data
            .chunks(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap()) as f64)
            .collect(),
        "UInt8" => data.iter().map(|&b| b as f64).collect(),
        t => panic!("unexpected type {t}"),
    }
}

/// A file split into its XML and its raw appended block (the bytes after the `_` up to the
/// closing `</AppendedData>`), when it has one.
fn split_appended(bytes: &[u8]) -> (String, Option<Vec<u8>>) {
    const OPEN: &[u8] = b"<AppendedData encoding=\"raw\">\n_";
    const CLOSE: &[u8] = b"\n</AppendedData>\n</VTKFile>\n";
    match bytes.windows(OPEN.len()).position(|w| w == OPEN) {
        None => (String::from_utf8(bytes.to_vec()).unwrap(), None),
        Some(k) => {
            assert!(bytes.ends_with(CLOSE), "appended block not closed");
            let mut xml = String::from_utf8(bytes[..k].to_vec()).unwrap();
            xml.push_str("</VTKFile>\n");
            (xml, Some(bytes[k + OPEN.len()..bytes.len() - CLOSE.len()].to_vec()))
        }
    }
}

fn arrays(xml: &str, appended: Option<&[u8]>) -> Vec<Array> {
    let mut out = Vec::new();
    let mut pos = 0;
    while let Some(off) = xml[pos..].find("<DataArray ") {
        let start = pos + off;
        let before = &xml[..start];
        let location = ["<PointData>", "<CellData>", "<FieldData>", "<Points>", "<Cells>"]
            .iter()
            .filter_map(|t| before.rfind(t).map(|p| (p, *t)))
            .max()
            .map(|(_, t)| t.trim_matches(['<', '>']).to_string())
            .unwrap();
        let tag_end = start + xml[start..].find('>').unwrap();
        let a = attrs(&xml[start..tag_end]);
        let (values, close) = match a["format"].as_str() {
            "binary" => {
                let close = tag_end + xml[tag_end..].find("</DataArray>").unwrap();
                let text = &xml[tag_end + 1..close];
                // UInt64 header: 8 bytes = 12 base64 characters, encoded on its own.
                let header = b64_decode(&text[..12]);
                let nbytes = u64::from_le_bytes(header.try_into().unwrap()) as usize;
                let data = b64_decode(&text[12..]);
                assert_eq!(data.len(), nbytes, "byte header of {:?}", a.get("Name"));
                (decode(&data, &a["type"]), close)
            }
            "appended" => {
                assert!(xml[..tag_end].ends_with('/'), "an appended array is an empty element");
                let raw = appended.expect("appended array without an <AppendedData> block");
                let offset: usize = a["offset"].parse().unwrap();
                let nbytes = u64::from_le_bytes(raw[offset..offset + 8].try_into().unwrap()) as usize;
                let data = &raw[offset + 8..offset + 8 + nbytes];
                (decode(data, &a["type"]), tag_end)
            }
            f => panic!("unexpected format {f}"),
        };
        out.push(Array {
            location,
            attrs: a,
            values,
        });
        pos = close;
    }
    out
}

// Proves: the expectations of common::write_all hold for every file, read with a minimal XML
// and base64 parser; the grid, structured-grid and collection headers are right.
#[test]
fn every_file_parses_back_with_expected_arrays() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let expects = common::write_all(dir);
    let mut parsed: HashMap<String, (String, Vec<Array>)> = HashMap::new();
    for f in common::files(dir) {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let (xml, appended) = split_appended(&std::fs::read(&f).unwrap());
        assert!(xml.starts_with("<?xml version=\"1.0\"?>\n<VTKFile "), "{name}");
        assert!(xml.trim_end().ends_with("</VTKFile>"), "{name}");
        // Field files are appended raw binary (written at disk speed), frames inline base64.
        let field_file = !name.ends_with(".pvd") && !name.starts_with("particles") && !name.starts_with("contacts");
        assert_eq!(
            appended.is_some(),
            field_file,
            "{name}: appended raw data exactly in field files"
        );
        let a = arrays(&xml, appended.as_deref());
        parsed.insert(name, (xml, a));
    }
    assert!(
        !parsed.keys().any(|k| k.contains(".tmp")),
        "temporary files left: {:?}",
        parsed.keys()
    );
    for e in &expects {
        let (_, arrays) = parsed.get(&e.file).unwrap_or_else(|| panic!("{} not written", e.file));
        let loc = match e.location {
            "point" => "PointData",
            "cell" => "CellData",
            "field" => "FieldData",
            _ => "Points",
        };
        let a = arrays
            .iter()
            .find(|a| a.location == loc && a.attrs["Name"] == e.array)
            .unwrap_or_else(|| panic!("{}: no {loc} array {}", e.file, e.array));
        let nc: usize = a.attrs["NumberOfComponents"].parse().unwrap();
        assert_eq!(nc, e.components, "{} {}", e.file, e.array);
        assert_eq!(a.values.len(), e.components * e.tuples, "{} {}", e.file, e.array);
        for &(k, v) in &e.samples {
            assert_eq!(a.values[k], v, "{} {} value {k}", e.file, e.array);
        }
    }

    // Structure of the grid file and the collection.
    let (vti, _) = &parsed["grid.000001.vti"];
    let g = tag_attrs(vti, "ImageData");
    assert_eq!(g["WholeExtent"], "0 2 0 1 0 0");
    assert_eq!(g["Origin"], "0.5 0.25 0.5");
    assert_eq!(g["Spacing"], "1.0 0.5 1.0");
    assert_eq!(tag_attrs(vti, "VTKFile")["header_type"], "UInt64");
    let t = &parsed["grid.000000.vti"].1;
    let tensor = t.iter().find(|a| a.attrs["Name"] == "T").unwrap();
    assert_eq!(tensor.attrs["ComponentName1"], "xy", "tensors are row-major");
    assert_eq!(tensor.attrs["ComponentName3"], "yx");
    let (pvd, _) = &parsed["grid.pvd"];
    assert!(pvd.contains("<DataSet timestep=\"0.0\" group=\"\" part=\"0\" file=\"grid.000000.vti\"/>"));
    assert!(pvd.contains("<DataSet timestep=\"0.5\" group=\"\" part=\"0\" file=\"grid.000001.vti\"/>"));
    let (vts, arr) = &parsed["cyl.vts"];
    assert_eq!(tag_attrs(vts, "StructuredGrid")["WholeExtent"], "0 3 0 1 0 1");
    let u = arr.iter().find(|a| a.attrs["Name"] == "u").unwrap();
    assert_eq!(
        u.attrs["ComponentName1"], "theta",
        "cylindrical components named r theta z"
    );
    let (vtu, arr) = &parsed["contacts.vtu"];
    let piece = tag_attrs(vtu, "Piece");
    assert_eq!(
        (piece["NumberOfPoints"].as_str(), piece["NumberOfCells"].as_str()),
        ("5", "4")
    );
    let conn = arr.iter().find(|a| a.attrs["Name"] == "connectivity").unwrap();
    assert_eq!(conn.values, [0.0, 1.0, 1.0, 2.0, 0.0, 3.0, 2.0, 4.0]);
    let types = arr.iter().find(|a| a.attrs["Name"] == "types").unwrap();
    assert_eq!(types.values, [3.0; 4], "VTK_LINE cells");
}
