//! The worked example of docs/examples/walls: a settled bed in a flat-bottomed cylinder,
//! averaged with each boundary treatment (zhu-yu, weinhart, none), and a figure of T_zz and of
//! the momentum residual against the distance from the floor (on the axis) and from the side
//! wall (at mid-height). Run from the repository root:
//!
//! ```sh
//! cargo run --release --example boundary_treatments
//! ```
//!
//! It writes docs/examples/walls/boundary-treatments.{png,svg} and profiles.csv.

use grainfield_cg::{Averager, FieldTable};
use grainfield_config::average::LoadedConfig;
use grainfield_plot::{Figure, LinePlot, Series};
use std::fmt::Write as _;
use std::path::Path;

const AXIS: usize = 41;

fn run(config: &Path) -> Result<FieldTable, Box<dyn std::error::Error>> {
    let cfg = LoadedConfig::load(config)?;
    let avg = Averager::new(
        cfg.space_kernel()?,
        cfg.time_kernel()?,
        cfg.probe_set()?,
        cfg.averager_options()?,
    )?;
    let frames = grainfield_formats::open_frames(&cfg.config.input, &cfg.base_dir)?;
    Ok(avg.run(frames, cfg.times(), &|_| {}).map_err(|e| e.to_string())?)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/examples/walls");
    let mut panels = vec![
        LinePlot {
            title: "T_zz on the axis".into(),
            x_label: "distance from the floor / d".into(),
            y_label: "T_zz / (mg/d^2)".into(),
            ..Default::default()
        },
        LinePlot {
            title: "momentum residual on the axis".into(),
            x_label: "distance from the floor / d".into(),
            y_label: "|residual| / |rho g|".into(),
            ..Default::default()
        },
        LinePlot {
            title: "T_xx at z = 8".into(),
            x_label: "distance from the side wall / d".into(),
            y_label: "T_xx / (mg/d^2)".into(),
            ..Default::default()
        },
        LinePlot {
            title: "momentum residual at z = 8".into(),
            x_label: "distance from the side wall / d".into(),
            y_label: "|residual| / |rho g|".into(),
            ..Default::default()
        },
    ];
    let mut csv = String::from("treatment,line,distance,T_zz,T_xx,residual_over_rho_g\n");
    for treatment in ["zhu-yu", "weinhart", "none"] {
        let t = run(&dir.join(format!("{treatment}.toml")))?;
        let residual = |row: usize| {
            let r =
                (t.get(row, "res_mom_x").powi(2) + t.get(row, "res_mom_y").powi(2) + t.get(row, "res_mom_z").powi(2))
                    .sqrt();
            r / t.get(row, "rho").max(1e-12)
        };
        let (axis, radius): (Vec<usize>, Vec<usize>) = ((0..AXIS).collect(), (AXIS..t.rows.len()).collect());
        let floor: Vec<f64> = axis.iter().map(|&k| t.get(k, "z")).collect();
        let side: Vec<f64> = radius.iter().map(|&k| 7.5 - t.get(k, "x")).collect();
        let col = |rows: &[usize], f: &dyn Fn(usize) -> f64| rows.iter().map(|&k| f(k)).collect::<Vec<f64>>();
        panels[0].series.push(Series::line(
            treatment,
            floor.clone(),
            col(&axis, &|k| t.get(k, "T_zz")),
        ));
        panels[1]
            .series
            .push(Series::line(treatment, floor.clone(), col(&axis, &residual)));
        panels[2].series.push(Series::line(
            treatment,
            side.clone(),
            col(&radius, &|k| t.get(k, "T_xx")),
        ));
        panels[3]
            .series
            .push(Series::line(treatment, side.clone(), col(&radius, &residual)));
        for (line, rows, dist) in [("axis", &axis, &floor), ("radius", &radius, &side)] {
            for (k, &row) in rows.iter().enumerate() {
                let _ = writeln!(
                    csv,
                    "{treatment},{line},{},{:e},{:e},{:e}",
                    dist[k],
                    t.get(row, "T_zz"),
                    t.get(row, "T_xx"),
                    residual(row)
                );
            }
        }
    }
    let fig = Figure {
        title: "Boundary treatments on a settled bed in a flat-bottomed cylinder".into(),
        caption: "S_B kernel L = 4, sigma = 1, one frame; T tension positive (first index = plane normal); residual = |d(rho u)/dt + div(rho u u) - div T - rho g (- t)| / |rho g|, static (no d/dt)".into(),
        rows: 2,
        cols: 2,
        panels,
    };
    fig.write_png(dir.join("boundary-treatments.png"), 1600, 1200)?;
    fig.write_svg(dir.join("boundary-treatments.svg"), 1600, 1200)?;
    grainfield_formats::csv::write_atomically(&dir.join("profiles.csv"), |w| w.write_all(csv.as_bytes()))?;
    println!("wrote {}", dir.join("boundary-treatments.png").display());
    Ok(())
}
