//! Fuzzes the CSV frame reader. The input is split at 0xFF bytes into the particle, contact
//! and wall tables (missing parts: no table).
#![no_main]
use grainfield_formats::csv_frames::{CsvFrames, CsvInput, CsvOptions};
use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;

fuzz_target!(|data: &[u8]| {
    let mut parts = data.split(|&b| b == 0xFF);
    let input = |name: &str, b: &[u8]| vec![CsvInput::Text(PathBuf::from(name), b.to_vec())];
    let p = parts.next().unwrap_or(&[]);
    let c = parts.next().map(|b| input("fuzz.contacts.csv", b));
    let w = parts.next().map(|b| input("fuzz.walls.csv", b));
    let opts = CsvOptions {
        timestep: Some(0.001),
        density: Some(1.0),
    };
    if let Ok(frames) = CsvFrames::new(input("fuzz.particles.csv", p), c, w, opts) {
        for frame in frames {
            match frame {
                // Every frame a reader returns passes the shared value check.
                Ok(f) => assert_eq!(f.validate(), Ok(())),
                Err(_) => break,
            }
        }
    }
});
