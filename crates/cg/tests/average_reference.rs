//! End to end on real LAMMPS output (`examples/lammps-small-hopper`, a 100-sphere hopper):
//! reader → averager → boundary rays. At the first frame (step 5000, where LAMMPS's own force
//! sums close to 6e-9) the momentum residual with the Zhu–Yu wall rays must equal, pointwise,
//! −Σ_i φ(r_i − r) f_i − Σ_i m_i (v_i·∇φ(r_i − r)) v_i, with f_i the total force LAMMPS dumped
//! (pairs + both walls + gravity): every sign convention of the mapping and of the wall terms
//! enters this identity. Without the wall term it fails near the walls.

#[path = "../../formats/tests/reference/mod.rs"]
mod reference;
use reference::{ref_dir, reference_frames};

use grainfield_cg::boundary::{BoundaryOptions, Treatment};
use grainfield_cg::field::Field;
use grainfield_cg::kernel::{SpaceKernel, TimeKernel};
use grainfield_cg::{Averager, AveragerOptions, ProbeSet};
use grainfield_core::Vec3;
use grainfield_formats::lammps::{DumpReader, RowSelection, ValueKind};
use std::collections::HashMap;

/// id → dumped total force at step 5000.
fn dumped_forces() -> HashMap<u64, Vec3> {
    let mut r = DumpReader::open(&ref_dir().join("particles.dump")).unwrap();
    let h = r.next_header().unwrap().unwrap();
    let mut sel = RowSelection::new(h.columns.len());
    let id = sel.select(h.column("id").unwrap(), ValueKind::Int);
    let f: Vec<usize> = ["fx", "fy", "fz"]
        .iter()
        .map(|c| sel.select(h.column(c).unwrap(), ValueKind::Float))
        .collect();
    let mut out = HashMap::new();
    r.for_each_row(&h, &sel, |row| {
        out.insert(
            row.ints[id],
            Vec3::new(row.floats[f[0]], row.floats[f[1]], row.floats[f[2]]),
        );
        Ok(())
    })
    .unwrap();
    out
}

#[test]
fn momentum_residual_matches_lammps_total_forces() {
    let frame = reference_frames("particles.dump").remove(0);
    let forces = dumped_forces();
    let kernel = SpaceKernel::johnson_sb(1.5, 1.0).unwrap();
    let probes: Vec<[f64; 3]> = (0..14)
        .map(|k| [-2.0 + 0.3 * k as f64, 0.4 - 0.1 * k as f64, 0.3 + 0.25 * k as f64])
        .collect();
    for treatment in [Treatment::ZhuYu, Treatment::None] {
        let options = AveragerOptions {
            fields: vec![Field::ResMom],
            boundary: BoundaryOptions {
                treatment,
                ..Default::default()
            },
            gravity: Vec3::new(0.0, 0.0, -1.0),
            ..Default::default()
        };
        let avg = Averager::new(
            kernel.clone(),
            TimeKernel::None,
            ProbeSet::points(&probes).unwrap(),
            options,
        )
        .unwrap();
        let t = avg
            .run(std::iter::once(Ok::<_, String>(frame.clone())), &[5.0], &|_| {})
            .unwrap();
        let mut worst_miss: f64 = 0.0;
        for (row, p) in probes.iter().enumerate() {
            let p = Vec3::from_array(*p);
            let ps = &frame.particles;
            let (mut expect, mut scale) = (Vec3::ZERO, 0.0);
            for i in 0..ps.len() {
                let x = ps.position[i] - p;
                let f = forces[&ps.id[i]];
                let h = kernel.value(x);
                expect -= h * f + ps.mass[i] * ps.velocity[i].dot(kernel.gradient(x)) * ps.velocity[i];
                scale += h * (f.length() + ps.mass[i]);
            }
            let got = Vec3::new(
                t.get(row, "res_mom_x"),
                t.get(row, "res_mom_y"),
                t.get(row, "res_mom_z"),
            );
            let miss = (got - expect).length() / scale.max(1e-300);
            if treatment == Treatment::ZhuYu {
                // LAMMPS's sums close to 6e-9 of forces up to 12.7: 1e-8 of the local load.
                assert!(
                    miss < 1e-8 || scale == 0.0,
                    "probe {row}: {got} vs {expect} (relative {miss:e})"
                );
            }
            worst_miss = worst_miss.max(miss);
        }
        if treatment == Treatment::None {
            assert!(
                worst_miss > 1e-2,
                "without the wall term the residual should miss the wall forces"
            );
        }
    }
}
