//! Time to render particle side views (ScatterPlot to PNG) of 2 400 and 24 000 circles at
//! 1600 × 1000 pixels: random centres in a box, radii 0.45–0.5, speeds as colour.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use grainfield_plot::ScatterPlot;
use grainfield_testkit::Rng;

/// `n` circles in a 120-wide box as high as a packing of them would be.
fn scene(n: usize) -> ScatterPlot {
    let mut rng = Rng::new(2002);
    let height = n as f64 / 120.0;
    let points = (0..n)
        .map(|_| (rng.range(0.0, 120.0), rng.range(0.0, height)))
        .collect();
    let radius = (0..n).map(|_| rng.range(0.45, 0.5)).collect();
    let value = (0..n).map(|_| rng.normal().abs()).collect();
    ScatterPlot {
        title: "side view".into(),
        x_label: "x / d".into(),
        y_label: "z / d".into(),
        points,
        radius,
        value,
        colorbar_label: "|v|".into(),
        equal_aspect: true,
        ..Default::default()
    }
}

fn scatter_png(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let mut group = c.benchmark_group("scatter_png");
    group.sample_size(10);
    for n in [2_400, 24_000] {
        let plot = scene(n);
        let path = dir.path().join(format!("scatter_{n}.png"));
        group.bench_with_input(BenchmarkId::from_parameter(n), &plot, |b, plot| {
            b.iter(|| plot.write_png(&path, 1600, 1000).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, scatter_png);
criterion_main!(benches);
