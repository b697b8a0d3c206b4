//! Every VTK file grainfield writes, opened with VTK's own readers (`vtk` from PyPI).
//!
//! What this proves: ParaView's file readers (vtkXMLImageDataReader, vtkXMLStructuredGridReader,
//! vtkXMLUnstructuredGridReader) accept each file, and find the expected array names, component
//! and tuple counts and values (the same expectations as `vtk_writers.rs`); each `.pvd` lists
//! files that exist. The field files hold appended raw data and the frames base64 arrays
//! (`vtk_writers.rs` checks which is which), so both encodings go through VTK's reader.
//! Skipped, with a message, when `python3` or its `vtk` module is missing (install with
//! `pip install vtk`), unless `GRAINFIELD_REQUIRE_VTK` is set, as CI does: then a missing
//! reader fails the test.

#[path = "vtk/common.rs"]
mod common;

use std::process::Command;

fn python_with_vtk() -> Option<String> {
    for py in ["python3", "python"] {
        if let Ok(out) = Command::new(py)
            .args(["-c", "import vtk; print(vtk.vtkVersion.GetVTKVersion())"])
            .output()
        {
            if out.status.success() {
                return Some(py.to_string());
            }
        }
    }
    None
}

// Proves: see the module head; skipped (passing, with a printed message) without python3 + vtk.
#[test]
fn vtk_python_reader_accepts_every_file() {
    let Some(py) = python_with_vtk() else {
        assert!(
            std::env::var_os("GRAINFIELD_REQUIRE_VTK").is_none(),
            "GRAINFIELD_REQUIRE_VTK is set (as in CI) but python3 cannot import vtk"
        );
        eprintln!(
            "SKIPPED vtk_python_reader_accepts_every_file: python3 with the `vtk` module not found (pip install vtk)"
        );
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let expects = common::write_all(dir);
    let mut manifest = String::new();
    for e in &expects {
        let samples: Vec<String> = e.samples.iter().map(|(k, v)| format!("{k}={v:?}")).collect();
        manifest.push_str(&format!(
            "{}\t{}\t{}\t{}\t{}\t{}\n",
            e.file,
            e.location,
            e.array,
            e.components,
            e.tuples,
            samples.join(";")
        ));
    }
    let mpath = tmp.path().join("manifest.tsv.txt");
    std::fs::write(&mpath, manifest).unwrap();
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/vtk/check_vtk.py");
    let out = Command::new(py).arg(&script).arg(dir).arg(&mpath).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("{stdout}{stderr}");
    assert!(out.status.success(), "check_vtk.py failed:\n{stdout}\n{stderr}");
}
