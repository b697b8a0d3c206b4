//! Fuzzes the LIGGGHTS pair/wall local readers joined to a fixed, valid particle dump. The
//! input is split at the first 0xFF byte into the pair and the wall `dump local` text; both
//! are written to temporary files (the reader opens files).
#![no_main]
use grainfield_formats::liggghts::{LiggghtsFrames, LocalGroups};
use libfuzzer_sys::fuzz_target;

const PARTICLES: &str = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n0 3\nITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius mass\n1 1 0 0 0.5 0 0 0 0 0 0 0.5 1\n2 1 0 0 1.5 0 0 0 0 0 0 0.5 1\n3 1 0 0 2.5 0 0 0 0 0 0 0.5 1\n";

fuzz_target!(|data: &[u8]| {
    let dir = std::env::temp_dir().join(format!("grainfield-fuzz-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let cut = data.iter().position(|&b| b == 0xFF).unwrap_or(data.len());
    let (pp, ww) = (dir.join("p.dump"), dir.join("w.dump"));
    let part = dir.join("particles.dump");
    if !part.is_file() {
        std::fs::write(&part, PARTICLES).unwrap();
    }
    std::fs::write(&pp, &data[..cut]).unwrap();
    std::fs::write(&ww, &data[(cut + 1).min(data.len())..]).unwrap();
    let g = LocalGroups::default();
    if let Ok(frames) = LiggghtsFrames::builder(&part)
        .pairs(&pp, None, g)
        .walls(&ww, None, g)
        .timestep(1.0)
        .open()
    {
        for frame in frames {
            match frame {
                // Every frame a reader returns passes the shared value check.
                Ok(f) => assert_eq!(f.validate(), Ok(())),
                Err(_) => break,
            }
        }
    }
});
