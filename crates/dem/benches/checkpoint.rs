//! Benchmark: what the checkpoint checksum costs. 24 000 spheres (the paper's hopper count)
//! inserted at a packing fraction of 0.3 and stepped once, so that the neighbour lists are
//! built; then the three parts of a checkpoint's life that the CRC-32 touches: writing the
//! bytes (`checkpoint_bytes`, checksum included), the CRC-32 of those bytes alone, and
//! restoring them (`restore`, which verifies the checksum first). The share of the checksum
//! is the second over the first (and over the third); the figures are in docs/benchmarks.md.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use grainfield_core::Vec3;
use grainfield_dem::prelude::*;

fn model() -> ContactModel {
    let i = Interaction {
        friction: 0.6,
        rolling_friction: 0.001,
        normal_damping: 0.1,
        tangential_damping: 0.3,
    };
    ContactModel::single(
        Material {
            youngs_modulus: 5e4,
            poisson_ratio: 0.3,
        },
        i,
        i,
        ContactOptions::default(),
    )
}

fn bench(c: &mut Criterion) {
    let n = 24_000;
    // Volume n π/6 / 0.3 as a box 30 × 30 × h.
    let h = n as f64 * std::f64::consts::PI / 6.0 / 0.3 / 900.0;
    let region = InsertionRegion::Box {
        lo: Vec3::new(-15.0, -15.0, 0.0),
        hi: Vec3::new(15.0, 15.0, h),
    };
    let specs = Insertion::new(
        region,
        n,
        RadiusDistribution::Monodisperse(0.5),
        6.0 / std::f64::consts::PI,
        3,
    )
    .generate(&[])
    .unwrap();
    let params = SimulationParams {
        dt: 1e-3,
        gravity: Vec3::new(0.0, 0.0, -1.0),
        skin: 0.2,
        parallel: false,
        start_time: 0.0,
        periodic: None,
    };
    let mut sim = Simulation::new(specs, Vec::new(), model(), params, None).unwrap();
    sim.step();
    let bytes = sim.checkpoint_bytes();
    let mut g = c.benchmark_group("checkpoint");
    g.throughput(Throughput::Bytes(bytes.len() as u64));
    g.bench_function("bytes (with CRC-32)", |b| b.iter(|| sim.checkpoint_bytes()));
    g.bench_function("CRC-32 alone", |b| b.iter(|| crc32fast::hash(&bytes)));
    g.bench_function("restore (verifies CRC-32)", |b| {
        b.iter(|| Simulation::restore(&bytes, Vec::new(), model(), params, None).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
