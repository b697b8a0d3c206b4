//! The figures of the reproduction: Figs. 3–7 of the paper (side views, density, velocity,
//! stress, couple stress), the r–z maps, the azimuthal couple stresses and the discharge
//! curve, each as PNG and SVG with its caption.

use super::analysis::{beverloo, BEVERLOO_C, BEVERLOO_K};
use super::outputs::{self, Table};
use super::report::PAPER_PHI;
use super::Case;
use anyhow::Result;
use grainfield_plot::{Figure, LegendPosition, LinePlot, MapPlot, ScatterPlot, Series};
use std::path::Path;

/// The profile tables a figure draws: the paper-mode and azimuthal profiles of the plain
/// construction and the paper-mode profiles with images for every field.
pub(super) struct Profiles<'a> {
    pub paper: &'a Table,
    pub azim: &'a Table,
    pub images: &'a Table,
}

/// The caption parts: what every profile figure shares (time, kernel, probes, constructions,
/// units), and the stress convention, stated only on the figures of T and M.
pub(super) struct Captions {
    pub common: String,
    pub tensor: String,
}

/// The colours of the two heights, named in every caption (legends are off: on these panels
/// every corner has data in it).
const Z4: [u8; 3] = [31, 119, 180];
const Z8: [u8; 3] = [214, 39, 40];
const HEIGHTS: &str = "blue z = 4, red z = 8";

/// One panel of radial profiles at z = 4 and 8: the paper-mode table of the plain
/// construction with markers, its azimuthal average dashed, the images construction as a
/// thin line; `scale` multiplies every value (ρ̄ from the density column is scale 1).
fn profile_plot(title: &str, y_label: &str, t: &Profiles, name: &str, scale: f64) -> LinePlot {
    let mut series = Vec::new();
    for (z, color) in [(4.0, Z4), (8.0, Z8)] {
        let scaled = |(r, v): (Vec<f64>, Vec<f64>)| (r, v.into_iter().map(|x| x * scale).collect::<Vec<f64>>());
        let (r, v) = scaled(t.paper.profile(z, name));
        series.push(Series::line_markers(format!("z = {z}"), r, v).with_color(color));
        let (r, v) = scaled(t.azim.profile(z, name));
        series.push(
            Series::line(format!("z = {z}, azimuthal"), r, v)
                .dashed()
                .with_color(color),
        );
        let (r, v) = scaled(t.images.profile(z, name));
        series.push(Series::line(format!("z = {z}, images"), r, v).with_color(color));
    }
    LinePlot {
        title: title.into(),
        x_label: "r / d".into(),
        y_label: y_label.into(),
        series,
        legend: LegendPosition::Hidden,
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
/// Fig. 4 is in the paper's units, ρ̄ = ρ/(πρ_p/6) = (6/π)φ, with the paper's packing
/// fractions on the axis and at the wall as black points (its peak values, at radii the paper
/// does not give, are in the caption).
pub(super) fn profile_figures(dir: &Path, t: &Profiles, c: &Captions, case: &Case) -> Result<()> {
    let rho_bar = 6.0 / std::f64::consts::PI;
    let mut fig4 = profile_plot("Fig. 4: density", "rho_bar = rho / (pi rho_p / 6)", t, "phi", rho_bar);
    let paper_points = |z: f64| -> Vec<f64> {
        let at = |label: &str| {
            PAPER_PHI
                .iter()
                .find(|(l, _)| *l == format!("z = {z}, {label}"))
                .map_or(f64::NAN, |p| p.1 * rho_bar)
        };
        vec![at("axis (r = 0)"), at("wall")]
    };
    if case.name == "full" {
        for (z, color) in [(4.0, Z4), (8.0, Z8)] {
            let s = Series::markers(format!("paper, z = {z}"), vec![0.0, case.radius], paper_points(z));
            fig4.series.push(s.with_color(color.map(|x| x / 3)));
        }
    }
    let paper_note = if case.name == "full" {
        "Dark points: the paper's packing fractions on the axis and at the wall (z = 4: 0.532, 0.543; z = 8: 0.563, 0.534), its peaks 0.604 (z = 4) and 0.59 (z = 8) at radii it does not state"
    } else {
        "the paper's values belong to the full hopper and are not drawn on this scaled case"
    };
    fig4.caption = format!("{}; {HEIGHTS}; phi = (pi/6) rho_bar. {paper_note}", c.common);
    save_line(&fig4, dir, "fig4-density")?;
    let fig5 = Figure {
        title: "Fig. 5: velocity".into(),
        caption: format!("{}; {HEIGHTS}", c.common),
        rows: 1,
        cols: 2,
        panels: vec![
            profile_plot("u_z", "u_z / sqrt(g d)", t, "u_z", 1.0),
            profile_plot("u_r", "u_r / sqrt(g d)", t, "u_r", 1.0),
        ],
    };
    save_figure(&fig5, dir, "fig5-velocity")?;
    // The 2×2 figures of tensor components.
    let grid = |title: &str, prefix: &str, comps: [&str; 4], y: &str, name: &str| {
        let fig = Figure {
            title: title.into(),
            caption: format!("{}; {HEIGHTS}; {}", c.common, c.tensor),
            rows: 2,
            cols: 2,
            panels: comps
                .iter()
                .map(|comp| {
                    let field = format!("{prefix}_{comp}");
                    profile_plot(&field, y, t, &field, 1.0)
                })
                .collect(),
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

/// Fig. 3: a slice |y| < 0.5 of the particles at each of `times`, coloured by speed; each
/// caption gives its own frame's time.
pub(super) fn side_views(dir: &Path, sim_dir: &Path, times: &[f64], case: &Case) -> Result<()> {
    for (k, &t) in times.iter().enumerate() {
        let f = outputs::frame_at(sim_dir, t, false)?;
        let ps = &f.particles;
        let keep: Vec<usize> = (0..ps.len()).filter(|&i| ps.position[i].y.abs() < 0.5).collect();
        let state = if f.time < case.t_open {
            format!("the settled bed before the orifice opens at t = {}", case.t_open)
        } else {
            format!(
                "discharging through the orifice of diameter {} (|x| < {}) in the floor z = 0",
                case.orifice,
                0.5 * case.orifice
            )
        };
        let p = ScatterPlot {
            title: format!("Fig. 3{}: side view at t = {:.1}", ["a", "b"][k.min(1)], f.time),
            caption: format!(
                "t = {:.1}; {state}; particles with centres in |y| < 0.5, no averaging; cylinder wall at |x| = {}",
                f.time, case.radius
            ),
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
