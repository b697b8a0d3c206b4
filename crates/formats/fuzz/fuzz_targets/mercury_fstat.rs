//! Fuzzes the MercuryDPM `.fstat` reader: any bytes give snapshots or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let mut r = grainfield_formats::mercury::FstatReader::new(Path::new("fuzz.fstat"), data);
    while let Ok(Some(_)) = r.next_snapshot() {}
});
