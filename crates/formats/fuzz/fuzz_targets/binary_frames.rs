//! Fuzzes the `.gfb` binary frame reader: any bytes give frames or an error, never a panic
//! (counts are checked against the bytes left before anything is allocated).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("grainfield-fuzz-{}.gfb", std::process::id()));
    if std::fs::write(&path, data).is_err() {
        return;
    }
    if let Ok(mut frames) = grainfield_formats::binary::BinaryFrames::open(&path) {
        for f in frames.iter() {
            match f {
                // Every frame a reader returns passes the shared value check.
                Ok(f) => assert_eq!(f.validate(), Ok(())),
                Err(_) => break,
            }
        }
    }
});
