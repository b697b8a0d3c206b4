//! Fuzzes `.data` + `.fstat` read in lockstep into frames (pair twins, walls, time matching).
//! The input is split at the first 0xFF byte: `.data` text before, `.fstat` text after.
#![no_main]
use grainfield_formats::mercury::{DataReader, FstatReader, MercuryFrames, MercuryOptions};
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let cut = data.iter().position(|&b| b == 0xFF).unwrap_or(data.len());
    let (d, f) = (&data[..cut], &data[(cut + 1).min(data.len())..]);
    let opts = MercuryOptions {
        density: Some(1.9098593171027443),
        ..MercuryOptions::default()
    };
    let dr = DataReader::new(Path::new("fuzz.data"), d);
    let fr = FstatReader::new(Path::new("fuzz.fstat"), f);
    if let Ok(frames) = MercuryFrames::new(dr, Some(fr), opts) {
        for frame in frames {
            match frame {
                // Every frame a reader returns passes the shared value check.
                Ok(f) => assert_eq!(f.validate(), Ok(())),
                Err(_) => break,
            }
        }
    }
});
