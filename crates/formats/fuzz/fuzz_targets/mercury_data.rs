//! Fuzzes the MercuryDPM `.data` reader: any bytes give snapshots or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let mut r = grainfield_formats::mercury::DataReader::new(Path::new("fuzz.data"), data);
    while let Ok(Some(_)) = r.next_snapshot() {}
});
