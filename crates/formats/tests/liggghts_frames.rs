//! LIGGGHTS `compute pair/gran/local` / `wall/gran/local` dumps joined to particle frames.
//!
//! What this proves: with the `pos vel id force torque` layout the reader finds id₁, id₂ and
//! the force in the compute's fixed column order (c_NAME[13..15], [16..18]), takes the force
//! as f_ij on id₁, puts the contact point on the line of centres, maps wall rows to the mesh
//! index with the normal from the particle into the wall, and the force balance of a
//! three-sphere stack closes particle by particle; another keyword set (`id force`) shifts the
//! columns accordingly; missing groups and columns are refused with the column named.

use std::path::{Path, PathBuf};

use grainfield_core::Vec3;
use grainfield_formats::liggghts::{LiggghtsFrames, LocalGroups};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/liggghts")
}

// Proves: the stack's pair and wall forces plus gravity sum to zero for every particle, in
// both frames, with the documented mapping.
#[test]
fn stack_force_balance_with_pos_vel_id_force_torque() {
    let d = dir();
    let g = LocalGroups::parse("pos vel id force torque").unwrap();
    let frames: Vec<_> = LiggghtsFrames::builder(&d.join("particles.dump"))
        .pairs(&d.join("pairs.dump"), None, g)
        .walls(&d.join("walls.dump"), Some("cwgl"), g)
        .timestep(1e-3)
        .open()
        .unwrap()
        .collect::<Result<Vec<_>, _>>()
        .unwrap();
    assert_eq!(frames.len(), 2);
    for f in &frames {
        assert_eq!(f.pairs.len(), 2);
        assert_eq!(f.pairs.force[0], Vec3::new(0.5, 0.0, -2.0));
        assert_eq!(f.pairs.point.as_ref().unwrap()[1], Vec3::new(0.0, 0.0, 2.0));
        assert_eq!(f.walls.wall, [0, 1]);
        assert_eq!(f.walls.normal[0], Vec3::new(0.0, 0.0, -1.0));
        assert_eq!(f.walls.normal[1], Vec3::new(-1.0, 0.0, 0.0));
        assert!(f.pairs.torque_i.is_none());
        let mut r: Vec<Vec3> = f.particles.mass.iter().map(|m| Vec3::new(0.0, 0.0, -m)).collect();
        for k in 0..f.pairs.len() {
            r[f.pairs.i[k] as usize] += f.pairs.force[k];
            r[f.pairs.j[k] as usize] -= f.pairs.force[k];
        }
        for k in 0..f.walls.len() {
            r[f.walls.particle[k] as usize] += f.walls.force[k];
        }
        for (k, v) in r.iter().enumerate() {
            assert!(v.length() < 1e-12, "step {} particle {k}: {v:?}", f.step);
        }
    }
    assert_eq!(frames[1].time, 0.1);
}

// Proves: with keywords `id force` the ids are c_NAME[1..2] and the force c_NAME[4..6]; a
// wall compute without `pos` and a dump lacking a needed column are errors naming them.
#[test]
fn other_layouts_and_refusals() {
    let tmp = tempfile::tempdir().unwrap();
    let d = dir();
    let text = std::fs::read_to_string(d.join("pairs.dump")).unwrap();
    // Keep columns 13..18 (id id periodic fx fy fz) and rename them c_pp[1..6].
    let mut out = String::new();
    for line in text.lines() {
        if line.starts_with("ITEM: ENTRIES") {
            out.push_str("ITEM: ENTRIES c_pp[1] c_pp[2] c_pp[3] c_pp[4] c_pp[5] c_pp[6] \n");
        } else if line.split_whitespace().count() == 21 {
            let t: Vec<&str> = line.split_whitespace().collect();
            out.push_str(&t[12..18].join(" "));
            out.push('\n');
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    let p = tmp.path().join("pp.dump");
    std::fs::write(&p, out).unwrap();
    let frames: Vec<_> = LiggghtsFrames::builder(&d.join("particles.dump"))
        .pairs(&p, None, LocalGroups::parse("id force").unwrap())
        .timestep(1e-3)
        .open()
        .unwrap()
        .collect::<Result<Vec<_>, _>>()
        .unwrap();
    assert_eq!(frames[0].pairs.force[1], Vec3::new(0.5, 0.0, -1.0));

    let e = LiggghtsFrames::builder(&d.join("particles.dump"))
        .walls(&d.join("walls.dump"), None, LocalGroups::parse("id force").unwrap())
        .open()
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("id and force and pos"), "{e}");
    let e = LiggghtsFrames::builder(&d.join("particles.dump"))
        .pairs(&p, None, LocalGroups::default())
        .timestep(1e-3)
        .open()
        .unwrap()
        .next()
        .unwrap()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("pp.dump:9: column 'c_pp[13]' (for 'id1') is not in the header"),
        "{e}"
    );
    let e = LocalGroups::parse("pos velocity").unwrap_err().to_string();
    assert!(e.contains("'velocity'"), "{e}");
}
