//! Fuzzes the LAMMPS dump block parser: any bytes give frames or an error, never a panic.
//! Every column of each block is read as a float (the strictest path through the row parser).
#![no_main]
use grainfield_formats::lammps::{DumpReader, RowSelection, ValueKind};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let mut r = DumpReader::new(Path::new("fuzz.dump"), data);
    while let Ok(Some(h)) = r.next_header() {
        let mut sel = RowSelection::new(h.columns.len());
        for k in 0..h.columns.len() {
            sel.select(k, ValueKind::Float);
        }
        if r.for_each_row(&h, &sel, |_| Ok(())).is_err() {
            break;
        }
    }
});
