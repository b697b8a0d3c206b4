//! The LAMMPS reader against real LAMMPS output (`examples/lammps-small-hopper`, written by
//! LAMMPS 29 Sep 2021 from a 100-sphere hopper; see its README.md).
//!
//! What these tests prove: the reader maps every LAMMPS column to the right quantity with the
//! right sign, because Newton's second law closes particle by particle against LAMMPS's own
//! dumped totals — Σ pair forces (+f_ij on i, −f_ij on j) + wall forces + gravity = dumped
//! `fx fy fz`, and Σ pair torques (m_ij on i, m_ji on j) = dumped `tqx tqy tqz` for particles
//! without a wall contact.

mod reference;
use reference::{ref_dir, reference_frames};

use std::collections::HashMap;

use grainfield_core::{Frame, Vec3};
use grainfield_formats::lammps::{DumpReader, RowSelection, ValueKind};
use grainfield_formats::{open_frames, InputConfig};

/// Per frame (step, id → the named columns as a vector), read with the generic parser.
fn dumped_vectors(file: &str, cols: [&str; 3]) -> Vec<(i64, HashMap<u64, Vec3>)> {
    let path = ref_dir().join(file);
    let mut r = DumpReader::open(&path).unwrap();
    let mut out = Vec::new();
    while let Some(h) = r.next_header().unwrap() {
        let mut sel = RowSelection::new(h.columns.len());
        let id = sel.select(h.column("id").unwrap(), ValueKind::Int);
        let s: Vec<usize> = cols
            .iter()
            .map(|c| sel.select(h.column(c).unwrap(), ValueKind::Float))
            .collect();
        let mut m = HashMap::new();
        r.for_each_row(&h, &sel, |row| {
            m.insert(
                row.ints[id],
                Vec3::new(row.floats[s[0]], row.floats[s[1]], row.floats[s[2]]),
            );
            Ok(())
        })
        .unwrap();
        out.push((h.step, m));
    }
    out
}

/// Σ over contacts of the forces on each particle, plus gravity (0, 0, −m).
fn force_sums(f: &Frame) -> Vec<Vec3> {
    let mut sum: Vec<Vec3> = f.particles.mass.iter().map(|&m| Vec3::new(0.0, 0.0, -m)).collect();
    for k in 0..f.pairs.len() {
        sum[f.pairs.i[k] as usize] += f.pairs.force[k];
        sum[f.pairs.j[k] as usize] -= f.pairs.force[k];
    }
    for k in 0..f.walls.len() {
        sum[f.walls.particle[k] as usize] += f.walls.force[k];
    }
    sum
}

fn max_error(f: &Frame, sums: &[Vec3], dumped: &HashMap<u64, Vec3>, skip: &[bool]) -> (f64, f64) {
    let (mut err, mut scale) = (0.0f64, 0.0f64);
    for (i, s) in sums.iter().enumerate() {
        if skip[i] {
            continue;
        }
        let want = dumped[&f.particles.id[i]];
        err = err.max((*s - want).abs().max_element());
        scale = scale.max(want.abs().max_element());
    }
    (err, scale)
}

// Proves: counts, steps, time = step × timestep, box bounds and flags, and the derived wall
// normals (unit, pointing from the centre into the wall) come out as LAMMPS wrote them.
#[test]
fn counts_time_and_box() {
    let frames = reference_frames("particles.dump");
    assert_eq!(frames.len(), 2);
    let steps: Vec<i64> = frames.iter().map(|f| f.step).collect();
    assert_eq!(steps, [5000, 5100]);
    assert!((frames[0].time - 5.0).abs() < 1e-12 && (frames[1].time - 5.1).abs() < 1e-12);
    let pairs: Vec<usize> = frames.iter().map(|f| f.pairs.len()).collect();
    assert_eq!(pairs, [189, 185]);
    for f in &frames {
        assert_eq!(f.particles.len(), 100);
        let per_wall = |b: u32| f.walls.wall.iter().filter(|&&w| w == b).count();
        assert_eq!((per_wall(0), per_wall(1)), (47, 13));
        let b = f.sim_box.unwrap();
        assert_eq!(b.lo, Vec3::new(-3.5, -3.5, -6.0));
        assert_eq!(b.hi, Vec3::new(3.5, 3.5, 100.0));
        assert_eq!(b.periodic, [false; 3]);
        assert!(f.particles.radius.iter().all(|&r| r == 0.5) && f.particles.mass.iter().all(|&m| m == 1.0));
        assert!(f.particles.inertia.iter().all(|&i| (i - 0.1).abs() < 1e-15));
        assert!(f.pairs.torque_i.is_some() && f.pairs.point.is_some());
        for k in 0..f.walls.len() {
            let n = f.walls.normal[k];
            assert!((n.length() - 1.0).abs() < 1e-12);
            let x = f.particles.position[f.walls.particle[k] as usize];
            if f.walls.wall[k] == 1 {
                assert!(n.z < -0.999_999, "bottom-plate normal must point down, got {n}");
            } else {
                let radial = Vec3::new(x.x, x.y, 0.0).normalize();
                assert!(
                    n.dot(radial) > 0.999,
                    "side-wall normal must point outwards, got {n} at {x}"
                );
            }
        }
        // Contact points lie between the centres, at R − δ/2 from i.
        for k in 0..f.pairs.len() {
            let (xi, xj) = (
                f.particles.position[f.pairs.i[k] as usize],
                f.particles.position[f.pairs.j[k] as usize],
            );
            let c = f.pairs.point.as_ref().unwrap()[k];
            let d = (xj - xi).length();
            let li = 0.5 - 0.5 * (1.0 - d);
            assert!(((c - xi).length() - li).abs() < 1e-8 && ((c - xi).cross(xj - xi)).length() < 1e-8);
        }
    }
}

// Proves: pair forces (sign: on i = id1 from j = id2), wall forces and particle masses are read
// correctly: the per-particle force balance closes against LAMMPS's dumped total force, to
// < 1e-8 at step 5000 (the setup frame) and < 0.02 at step 5100, where compute pair/local
// re-evaluates the damping with end-of-step velocities (README: about 0.009 there).
#[test]
fn force_balance_against_dumped_totals() {
    let frames = reference_frames("particles.dump");
    let dumped = dumped_vectors("particles.dump", ["fx", "fy", "fz"]);
    let mut errors = Vec::new();
    for (f, (step, want)) in frames.iter().zip(&dumped) {
        assert_eq!(f.step, *step);
        let (err, scale) = max_error(f, &force_sums(f), want, &vec![false; f.particles.len()]);
        eprintln!("step {step}: max |Σf + m g − f_dumped| = {err:.3e} (largest dumped component {scale:.3})");
        errors.push(err);
    }
    assert!(errors[0] < 1e-8, "step 5000: force balance error {:e}", errors[0]);
    assert!(errors[1] < 0.02, "step 5100: force balance error {:e}", errors[1]);
}

// Proves: the reconstructed pair torques of the lammps-pair-local layout,
// m_ij = −l_i n × F_t + R_eff n × F_roll and m_ji = −l_j n × F_t − R_eff n × F_roll,
// sum per particle to LAMMPS's dumped total torque `tqx tqy tqz` to < 1e-8 at step 5000 for
// every particle without a wall contact (the wall fixes' torques are not in their dumps).
#[test]
fn pair_torques_against_dumped_totals() {
    let frames = reference_frames("particles_torque.dump");
    let dumped = dumped_vectors("particles_torque.dump", ["tqx", "tqy", "tqz"]);
    for (f, (step, want)) in frames.iter().zip(&dumped) {
        let (ti, tj) = (f.pairs.torque_i.as_ref().unwrap(), f.pairs.torque_j.as_ref().unwrap());
        let mut sum = vec![Vec3::ZERO; f.particles.len()];
        for k in 0..f.pairs.len() {
            sum[f.pairs.i[k] as usize] += ti[k];
            sum[f.pairs.j[k] as usize] += tj[k];
        }
        let mut on_wall = vec![false; f.particles.len()];
        for &p in &f.walls.particle {
            on_wall[p as usize] = true;
        }
        let free = on_wall.iter().filter(|&&w| !w).count();
        let (err, scale) = max_error(f, &sum, want, &on_wall);
        // For information: the wall-touching particles, with the wall's tangential torque
        // (lever R − δ/2 along the normal) added.
        let mut with_wall = sum.clone();
        for k in 0..f.walls.len() {
            let i = f.walls.particle[k] as usize;
            let x = f.particles.position[i];
            let gap = (f.walls.point[k] - x).length();
            let lever = f.particles.radius[i] - 0.5 * (f.particles.radius[i] - gap);
            with_wall[i] += (lever * f.walls.normal[k]).cross(f.walls.force[k]);
        }
        let not_wall: Vec<bool> = on_wall.iter().map(|w| !w).collect();
        let (werr, _) = max_error(f, &with_wall, want, &not_wall);
        eprintln!(
            "step {step}: {free} particles without wall contact: max |Σm − tq_dumped| = {err:.3e} (largest {scale:.3e}); \
             wall-touching particles with (R−δ/2) n × f_wall added: {werr:.3e}"
        );
        if *step == 5000 {
            assert!(
                free > 20,
                "too few particles without wall contacts ({free}) for the check to mean much"
            );
            assert!(err < 1e-8, "step 5000: pair torque error {err:e}");
        }
    }
}

// Proves: the [input] config table opens the same frames as the builder, with relative paths
// resolved against the config's folder and the wall fixes named or found in the headers.
#[test]
fn config_opens_the_same_frames() {
    let text = r#"
format = "lammps"
particles = "particles.dump"
contacts = "contacts.dump"
walls = ["wall_side.dump", "wall_bottom.dump"]
timestep = 0.001
contact_layout = "lammps-pair-local"
wall_layout = "lammps-wall-gran"
[contact_columns]
id1 = "c_pp[1]"
"#;
    let input: InputConfig = toml::from_str(text).unwrap();
    let frames = open_frames(&input, &ref_dir())
        .unwrap()
        .collect::<Result<Vec<_>, _>>()
        .unwrap();
    assert_eq!(frames, reference_frames("particles.dump"));
}

/// Writes one frame block of a LAMMPS-style dump.
fn write_block(out: &mut String, step: i64, kind: &str, cols: &str, rows: &[String]) {
    use std::fmt::Write;
    let count = if kind == "ATOMS" {
        "NUMBER OF ATOMS"
    } else {
        "NUMBER OF ENTRIES"
    };
    write!(
        out,
        "ITEM: TIMESTEP\n{step}\nITEM: {count}\n{}\nITEM: BOX BOUNDS ff ff ff\n-3.5 3.5\n-3.5 3.5\n-6 100\nITEM: {kind} {cols}\n",
        rows.len()
    )
    .unwrap();
    for r in rows {
        out.push_str(r);
        out.push('\n');
    }
}

fn v(x: Vec3) -> String {
    format!("{:e} {:e} {:e}", x.x, x.y, x.z)
}

// Proves: the `vector` layouts (pair contacts with contact point and both torques, walls with
// normal), particle masses from a density, renamed columns, and globs read in natural order
// across files (step 5000 in `*.900.dump`, 5100 in `*.1000.dump`, so plain string order would
// swap them) give back exactly the frames read from the LAMMPS layouts.
#[test]
fn vector_layouts_density_and_globs_round_trip() {
    let frames = reference_frames("particles.dump");
    let dir = tempfile::tempdir().unwrap();
    for (f, tag) in frames.iter().zip(["900", "1000"]) {
        let p = &f.particles;
        let ids = &p.id;
        let prow: Vec<String> = (0..p.len())
            .map(|i| {
                format!(
                    "{} {} {} {} {:e}",
                    ids[i],
                    v(p.position[i]),
                    v(p.velocity[i]),
                    v(p.spin[i]),
                    p.radius[i]
                )
            })
            .collect();
        let c = &f.pairs;
        let (pt, ti, tj) = (
            c.point.as_ref().unwrap(),
            c.torque_i.as_ref().unwrap(),
            c.torque_j.as_ref().unwrap(),
        );
        let crow: Vec<String> = (0..c.len())
            .map(|k| {
                let (i, j) = (ids[c.i[k] as usize], ids[c.j[k] as usize]);
                format!("{i} {j} {} {} {} {}", v(c.force[k]), v(pt[k]), v(ti[k]), v(tj[k]))
            })
            .collect();
        let w = &f.walls;
        for b in 0..2u32 {
            let wrow: Vec<String> = (0..w.len())
                .filter(|&k| w.wall[k] == b)
                .map(|k| {
                    format!(
                        "{} {} {} {}",
                        ids[w.particle[k] as usize],
                        v(w.force[k]),
                        v(w.point[k]),
                        v(w.normal[k])
                    )
                })
                .collect();
            let mut s = String::new();
            write_block(&mut s, f.step, "ATOMS", "id fx fy fz cx cy cz nx ny nz", &wrow);
            std::fs::write(dir.path().join(format!("wall{b}.{tag}.dump")), s).unwrap();
        }
        let mut s = String::new();
        write_block(&mut s, f.step, "ATOMS", "ident x y z vx vy vz wx wy wz radius", &prow);
        std::fs::write(dir.path().join(format!("particles.{tag}.dump")), s).unwrap();
        let mut s = String::new();
        write_block(
            &mut s,
            f.step,
            "ENTRIES",
            "id1 id2 fx fy fz cx cy cz t1x t1y t1z t2x t2y t2z ",
            &crow,
        );
        std::fs::write(dir.path().join(format!("contacts.{tag}.dump")), s).unwrap();
    }
    let text = r#"
particles = "particles.*.dump"
contacts = "contacts.*.dump"
walls = ["wall0.*.dump", "wall1.*.dump"]
timestep = 0.001
density = 1.909859317102744
[particle_columns]
id = "ident"
omegax = "wx"
omegay = "wy"
omegaz = "wz"
"#;
    let input: InputConfig = toml::from_str(text).unwrap();
    let back = open_frames(&input, dir.path())
        .unwrap()
        .collect::<Result<Vec<_>, _>>()
        .unwrap();
    assert_eq!(back.len(), 2);
    for (a, b) in frames.iter().zip(&back) {
        assert_eq!((a.step, a.time), (b.step, b.time));
        assert_eq!(a.particles.position, b.particles.position);
        assert_eq!(a.particles.spin, b.particles.spin);
        assert!(b.particles.mass.iter().all(|&m| (m - 1.0).abs() < 1e-14));
        assert_eq!(
            (&a.pairs.i, &a.pairs.j, &a.pairs.force),
            (&b.pairs.i, &b.pairs.j, &b.pairs.force)
        );
        assert_eq!(
            (&a.pairs.point, &a.pairs.torque_i, &a.pairs.torque_j),
            (&b.pairs.point, &b.pairs.torque_i, &b.pairs.torque_j)
        );
        let (wa, wb) = (&a.walls, &b.walls);
        assert!(wa.particle == wb.particle && wa.wall == wb.wall && wa.force == wb.force && wa.point == wb.point);
        // The normal is normalised again on reading: equal to the last bits.
        assert!(wa
            .normal
            .iter()
            .zip(&wb.normal)
            .all(|(x, y)| (*x - *y).abs().max_element() < 1e-15));
    }
}
