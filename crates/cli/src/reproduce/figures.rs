//! The figures of the reproduction: Figs. 3–7 of the paper (side views, density, velocity,
//! stress, couple stress), the r–z maps, the azimuthal couple stresses and the discharge
//! curve, each as PNG and SVG with its caption.

use super::analysis::{beverloo, BEVERLOO_C, BEVERLOO_K};
use super::outputs::{self, Table};
use super::Case;
use anyhow::Result;
use grainfield_plot::{Figure, LinePlot, MapPlot, ScatterPlot, Series};
use std::path::Path;

/// One panel of radial profiles at z = 4 and 8: the paper-mode table solid with markers,
/// the azimuthal one dashed.
fn profile_plot(
    title: &str,
    y_label: &str,
    paper: &Table,
    azim: &Table,
    names: &[(&str, &str)],
    caption: &str,
) -> LinePlot {
    let mut series = Vec::new();
    for (name, label) in names {
        for z in [4.0, 8.0] {
            let (r, v) = paper.profile(z, name);
            series.push(Series::line_markers(format!("{label}, z = {z}"), r, v));
            let (r, v) = azim.profile(z, name);
            series.push(Series::line(format!("{label}, z = {z} (azimuthal)"), r, v).dashed());
        }
    }
    LinePlot {
        title: title.into(),
        caption: caption.into(),
        x_label: "r / d".into(),
        y_label: y_label.into(),
        series,
        ..Default::default()
    }
}

fn save_line(p: &LinePlot, dir: &Path, name: &str) -> Result<()> {
    p.write_png(dir.join(format!("{name}.png")), 1200, 800)?;
    p.write_svg(dir.join(format!("{name}.svg")), 1200, 800)?;
    Ok(())
}

fn save_figure(f: &Figure, dir: &Path, name: &str) -> Result<()> {
    f.write_png(dir.join(format!("{name}.png")), 1600, 1200)?;
    f.write_svg(dir.join(format!("{name}.svg")), 1600, 1200)?;
    Ok(())
}

/// Figs. 4–7 (density, velocity, stress, couple stress) and the azimuthal couple stresses.
pub(super) fn profile_figures(dir: &Path, paper: &Table, azim: &Table, caption: &str) -> Result<()> {
    save_line(
        &profile_plot(
            "Fig. 4: packing fraction",
            "phi",
            paper,
            azim,
            &[("phi", "phi")],
            caption,
        ),
        dir,
        "fig4-density",
    )?;
    let fig5 = Figure {
        title: "Fig. 5: velocity".into(),
        caption: caption.into(),
        rows: 1,
        cols: 2,
        panels: vec![
            profile_plot("u_z", "u_z / sqrt(g d)", paper, azim, &[("u_z", "u_z")], ""),
            profile_plot("u_r", "u_r / sqrt(g d)", paper, azim, &[("u_r", "u_r")], ""),
        ],
    };
    save_figure(&fig5, dir, "fig5-velocity")?;
    let panels = |prefix: &str, comps: [&str; 4], y: &str| -> Vec<LinePlot> {
        comps
            .iter()
            .map(|c| {
                profile_plot(
                    &format!("{prefix}_{c}"),
                    y,
                    paper,
                    azim,
                    &[(&format!("{prefix}_{c}"), &format!("{prefix}_{c}"))],
                    "",
                )
            })
            .collect()
    };
    // The three 2×2 figures of tensor components.
    let grid = |title: &str, prefix: &str, comps: [&str; 4], y: &str, name: &str| {
        let fig = Figure {
            title: title.into(),
            caption: caption.into(),
            rows: 2,
            cols: 2,
            panels: panels(prefix, comps, y),
        };
        save_figure(&fig, dir, name)
    };
    grid(
        "Fig. 6: stress",
        "T",
        ["zz", "rr", "rz", "zr"],
        "T / (pi rho_p d g / 6)",
        "fig6-stress",
    )?;
    grid(
        "Fig. 7: couple stress",
        "M",
        ["rr", "rz", "zr", "zz"],
        "M / (pi rho_p d^2 g / 6)",
        "fig7-couple-stress",
    )?;
    grid(
        "Couple stress, azimuthal components (not in the paper)",
        "M",
        ["rtheta", "thetar", "ztheta", "thetaz"],
        "M / (pi rho_p d^2 g / 6)",
        "couple-stress-azimuthal",
    )?;
    Ok(())
}

/// r–z maps of φ, |u| and T_zz.
pub(super) fn map_figures(dir: &Path, map: &Table, caption: &str) -> Result<()> {
    let (rs, zs) = (map.col("r"), map.col("z"));
    let mut r_axis: Vec<f64> = rs.clone();
    r_axis.sort_by(f64::total_cmp);
    r_axis.dedup();
    let mut z_axis: Vec<f64> = zs.clone();
    z_axis.sort_by(f64::total_cmp);
    z_axis.dedup();
    let speed: Vec<f64> = (0..map.len())
        .map(|k| (map.col("u_r")[k].powi(2) + map.col("u_theta")[k].powi(2) + map.col("u_z")[k].powi(2)).sqrt())
        .collect();
    for (name, values, label) in [
        ("map-phi", map.col("phi"), "phi"),
        ("map-speed", speed, "|u| / sqrt(g d)"),
        ("map-Tzz", map.col("T_zz"), "T_zz"),
    ] {
        // Rows come z-outer, r-inner: the map's row-major layout.
        let p = MapPlot {
            title: format!("{label} in the r-z plane (not in the paper)"),
            caption: caption.into(),
            x_label: "r / d".into(),
            y_label: "z / d".into(),
            x: r_axis.clone(),
            y: z_axis.clone(),
            values,
            colorbar_label: label.into(),
            equal_aspect: true,
            ..Default::default()
        };
        p.write_png(dir.join(format!("{name}.png")), 900, 1200)?;
        p.write_svg(dir.join(format!("{name}.svg")), 900, 1200)?;
    }
    Ok(())
}

/// Fig. 3: a slice |y| < 0.5 of the particles at each of `times`, coloured by speed.
pub(super) fn side_views(dir: &Path, sim_dir: &Path, times: &[f64], caption: &str) -> Result<()> {
    for (k, &t) in times.iter().enumerate() {
        let f = outputs::frame_at(sim_dir, t, false)?;
        let ps = &f.particles;
        let keep: Vec<usize> = (0..ps.len()).filter(|&i| ps.position[i].y.abs() < 0.5).collect();
        let p = ScatterPlot {
            title: format!("Fig. 3{}: side view at t = {:.1}", ["a", "b"][k.min(1)], f.time),
            caption: caption.into(),
            x_label: "x / d".into(),
            y_label: "z / d".into(),
            points: keep.iter().map(|&i| (ps.position[i].x, ps.position[i].z)).collect(),
            radius: keep.iter().map(|&i| ps.radius[i]).collect(),
            value: keep.iter().map(|&i| ps.velocity[i].length()).collect(),
            colorbar_label: "|v| / sqrt(g d)".into(),
            equal_aspect: true,
            ..Default::default()
        };
        let name = format!("fig3{}-side-view", ["a", "b"][k.min(1)]);
        p.write_png(dir.join(format!("{name}.png")), 900, 1200)?;
        p.write_svg(dir.join(format!("{name}.svg")), 900, 1200)?;
    }
    Ok(())
}

/// The discharge curve with Beverloo's line from the opening, captioned with the fitted
/// `rate`.
pub(super) fn discharge(dir: &Path, d: &Table, rate: f64, case: &Case) -> Result<()> {
    let (t, n) = (d.col("t"), d.col("particles"));
    let w = beverloo(BEVERLOO_C, BEVERLOO_K, case.orifice);
    let n0 = n.first().copied().unwrap_or(0.0);
    let line_t = vec![case.t_open, *t.last().unwrap_or(&case.t_open)];
    let line_n: Vec<f64> = line_t.iter().map(|&x| n0 - w * (x - case.t_open)).collect();
    let p = LinePlot {
        title: "Discharge (not in the paper)".into(),
        caption: format!(
            "particles left against time; fitted rate {rate:.1} per unit time; Beverloo C = 0.58, k = 1.5: {w:.1}"
        ),
        x_label: "t / sqrt(d/g)".into(),
        y_label: "particles".into(),
        series: vec![
            Series::line("grainfield", t.clone(), n.clone()),
            Series::line("Beverloo", line_t, line_n).dashed(),
        ],
        ..Default::default()
    };
    save_line(&p, dir, "discharge")
}
