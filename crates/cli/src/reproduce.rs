//! `grainfield reproduce zhu-yu-2002 [--quick] [--out DIR] [--threads N]`: Zhu & Yu (2002) §III
//! end to end — the hopper simulation, the averaging, the figures and a report against the
//! paper's numbers (METHOD.md §11).
//!
//! Steps, each writing into the output folder:
//! 1. `simulation/`: the DEM run of the built-in config (`examples/hopper-zhu-yu-2002.toml`,
//!    or `examples/hopper-quick.toml` with `--quick`), frames only where they are needed (the
//!    time window of the averaging and a snapshot one time unit before the opening),
//!    `discharge.csv` always;
//! 2. `profiles-paper/`, `profiles-azimuthal/`, `map/`: `grainfield average` runs with the
//!    paper's S_B kernel (L_p = L_t = 4, σ = 1), densities with volume-preserving images,
//!    stresses with the boundary rays, balance residuals on the profiles;
//! 3. `figures/`: Figs. 3–7 of the paper and r–z maps, couple stresses and the discharge curve,
//!    PNG and SVG, each with a caption line;
//! 4. `report.md`: the table paper | grainfield and the qualitative trends checked one by one.

use crate::average;
use anyhow::{bail, Context, Result};
use grainfield_plot::{Figure, LinePlot, MapPlot, ScatterPlot, Series};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

const FULL_CONFIG: &str = include_str!("../../../examples/hopper-zhu-yu-2002.toml");
const QUICK_CONFIG: &str = include_str!("../../../examples/hopper-quick.toml");

/// The paper's numbers (METHOD.md §11).
const PAPER_PHI: [(&str, f64); 6] = [
    ("z = 4, axis (r = 0)", 0.532),
    ("z = 4, peak", 0.604),
    ("z = 4, wall", 0.543),
    ("z = 8, axis (r = 0)", 0.563),
    ("z = 8, peak", 0.59),
    ("z = 8, wall", 0.534),
];

/// What differs between the full and the quick case.
struct Case {
    name: &'static str,
    config: &'static str,
    /// Time of the averaged fields (the paper: 240).
    t_avg: f64,
    /// Opening of the orifice.
    t_open: f64,
    /// Cylinder radius and orifice diameter.
    radius: f64,
    orifice: f64,
    /// Points on a ring for the azimuthal profiles and for the maps.
    n_theta: usize,
    n_theta_map: usize,
}

pub fn run(quick: bool, out: Option<&Path>, threads: Option<usize>) -> Result<()> {
    let started = Instant::now();
    let case = if quick {
        Case {
            name: "quick",
            config: QUICK_CONFIG,
            t_avg: 45.0,
            t_open: 20.0,
            radius: 7.5,
            orifice: 5.0,
            n_theta: 16,
            n_theta_map: 4,
        }
    } else {
        Case {
            name: "full",
            config: FULL_CONFIG,
            t_avg: 240.0,
            t_open: 80.0,
            radius: 15.0,
            orifice: 8.0,
            n_theta: 32,
            n_theta_map: 8,
        }
    };
    let out = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from(format!("reproduce-zhu-yu-2002-{}", case.name)));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let l_t = 4.0;

    // 1. Simulation: the built-in config with frames before the opening and around t_avg.
    let mut sim_cfg: toml::Table = toml::from_str(case.config).context("the built-in hopper config")?;
    let sim_dir = out.join("simulation");
    set(
        &mut sim_cfg,
        &["output", "dir"],
        toml::Value::String("simulation".into()),
    );
    let windows = toml::Value::Array(vec![
        toml::Value::Array(vec![(case.t_open - 1.0).into(), (case.t_open - 1.0).into()]),
        toml::Value::Array(vec![(case.t_avg - l_t).into(), (case.t_avg + l_t).into()]),
    ]);
    set(&mut sim_cfg, &["time", "output_windows"], windows);
    let sim_path = out.join("simulation.toml");
    write_text(&sim_path, &toml::to_string(&sim_cfg)?)?;
    tracing::info!("reproduce ({}): simulating {}", case.name, sim_path.display());
    let t0 = Instant::now();
    crate::simulate::run(&sim_path, Some(&sim_dir), threads)?;
    let sim_seconds = t0.elapsed().as_secs_f64();
    let threads_used = rayon::current_num_threads();

    // 2. Averaging.
    let input: toml::Table = toml::from_str(&std::fs::read_to_string(sim_dir.join("average-input.toml"))?)?;
    let mut input = input
        .get("input")
        .and_then(|v| v.as_table())
        .cloned()
        .context("average-input.toml has no [input]")?;
    for key in ["particles", "contacts"] {
        if let Some(toml::Value::String(s)) = input.get(key).cloned() {
            input.insert(key.into(), toml::Value::String(format!("simulation/{s}")));
        }
    }
    if let Some(toml::Value::Array(ws)) = input.get("walls").cloned() {
        let ws = ws
            .into_iter()
            .map(|w| toml::Value::String(format!("simulation/{}", w.as_str().unwrap_or(""))))
            .collect();
        input.insert("walls".into(), toml::Value::Array(ws));
    }
    input.insert("timestep".into(), sim_cfg["time"]["dt"].clone());
    let walls_at = |t: f64| -> Vec<toml::Value> {
        sim_cfg
            .get("walls")
            .and_then(|w| w.as_array())
            .cloned()
            .unwrap_or_default()
            .into_iter()
            .filter(|w| {
                let from = w.get("active_from").and_then(as_f64).unwrap_or(f64::NEG_INFINITY);
                let until = w.get("active_until").and_then(as_f64).unwrap_or(f64::INFINITY);
                t >= from && t < until
            })
            .collect()
    };
    let r = case.radius;
    let nr = (2.0 * r) as usize + 1;
    let t1 = Instant::now();
    let profile = |mode: &str, n_theta: usize, dir: &str| -> Result<PathBuf> {
        let probes = format!(
            "type = \"cylindrical\"\norigin = [0.0, 0.0, 0.0]\naxis = [0.0, 0.0, 1.0]\nr = [0.0, {r}, {nr}]\nz = [4.0, 8.0, 2]\nmode = \"{mode}\"\nn_theta = {n_theta}\ntimes = [{}]\n",
            case.t_avg
        );
        let fields = r#"["rho", "phi", "u", "omega", "T", "T_kin", "T_c", "T_b", "M", "M_kin", "M_c"]"#;
        average_in(&out, dir, &input, &walls_at(case.t_avg), &probes, fields, true)
    };
    let paper = profile("paper", 2, "profiles-paper")?;
    let azim = profile("azimuthal", case.n_theta, "profiles-azimuthal")?;
    let top = bed_top(&sim_dir, case.t_avg).unwrap_or(2.0 * r);
    let nz = ((top - 0.25) / 0.5).floor().max(1.0) as usize + 1;
    let map_probes = format!(
        "type = \"cylindrical\"\norigin = [0.0, 0.0, 0.0]\naxis = [0.0, 0.0, 1.0]\nr = [0.0, {r}, {nr}]\nz = [0.25, {}, {nz}]\nmode = \"azimuthal\"\nn_theta = {}\ntimes = [{}]\n",
        0.25 + 0.5 * (nz - 1) as f64,
        case.n_theta_map,
        case.t_avg
    );
    let map = average_in(
        &out,
        "map",
        &input,
        &walls_at(case.t_avg),
        &map_probes,
        r#"["rho", "phi", "u", "T", "M"]"#,
        false,
    )?;
    let avg_seconds = t1.elapsed().as_secs_f64();

    // 3. Figures and 4. report.
    let paper_t = Table::read(&paper.join("fields.csv"))?;
    let azim_t = Table::read(&azim.join("fields.csv"))?;
    let map_t = Table::read(&map.join("fields.csv"))?;
    let discharge = Table::read(&sim_dir.join("discharge.csv"))?;
    let fig = out.join("figures");
    std::fs::create_dir_all(&fig)?;
    let caption = |mode: &str| {
        format!(
            "S_B kernel L_p = L_t = 4, sigma = 1; t = {}; {mode}; T, M tension positive, first index = plane normal; paper units",
            case.t_avg
        )
    };
    profile_figures(
        &fig,
        &paper_t,
        &azim_t,
        &caption("cylindrical probes: paper two-point (solid) and azimuthal (dashed)"),
    )?;
    map_figures(
        &fig,
        &map_t,
        &caption(&format!("azimuthal average over {} points", case.n_theta_map)),
    )?;
    // The snapshot one time unit before the opening: the settled bed on the closed bottom.
    let t_settled = case.t_open - 1.0;
    side_views(
        &fig,
        &sim_dir,
        &[t_settled, case.t_avg],
        &caption("particles with centres in |y| < 0.5"),
    )?;
    let rate = discharge_figure(&fig, &discharge, &case)?;
    let bottom = bottom_stress(&sim_dir, t_settled, r)?.map(|s| (s, bed_top(&sim_dir, t_settled).unwrap_or(f64::NAN)));

    let report = report_text(
        &case,
        &paper_t,
        &azim_t,
        &discharge,
        rate,
        bottom,
        sim_seconds,
        avg_seconds,
        threads_used,
        started.elapsed().as_secs_f64(),
    );
    write_text(&out.join("report.md"), &report)?;
    println!("{report}");
    tracing::info!(
        "reproduce ({}): done in {:.1} s, output in {}",
        case.name,
        started.elapsed().as_secs_f64(),
        out.display()
    );
    Ok(())
}

fn as_f64(v: &toml::Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

fn set(t: &mut toml::Table, path: &[&str], value: toml::Value) {
    let (last, parents) = path.split_last().expect("non-empty path");
    let mut cur = t;
    for p in parents {
        cur = cur
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .expect("a table");
    }
    cur.insert(last.to_string(), value);
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    grainfield_formats::csv::write_atomically(path, |w| w.write_all(text.as_bytes()))?;
    Ok(())
}

/// Writes an averaging config into `out/dir.toml` and runs it; returns the output folder.
fn average_in(
    out: &Path,
    dir: &str,
    input: &toml::Table,
    walls: &[toml::Value],
    probes: &str,
    fields: &str,
    balance: bool,
) -> Result<PathBuf> {
    let mut text = String::from("version = 1\n\n[input]\n");
    text += &toml::to_string(input)?;
    text += "\n[kernel]\nspace = { type = \"johnson-sb\", L = 4.0, sigma = 1.0 }\ntime = { type = \"johnson-sb\", L = 4.0, sigma = 1.0 }\n";
    text += &format!("\n[probes]\n{probes}");
    text += "\n[boundary]\ntreatment = \"zhu-yu\"\nmirror = \"volume-preserving\"\n";
    let mut wt = toml::Table::new();
    wt.insert("walls".into(), toml::Value::Array(walls.to_vec()));
    text += &format!("\n{}", toml::to_string(&wt)?);
    text += &format!("\n[output]\ndir = \"{dir}\"\nfields = {fields}\nunits = \"paper\"\nbalance = {balance}\n");
    let path = out.join(format!("{dir}.toml"));
    write_text(&path, &text)?;
    tracing::info!("reproduce: averaging {}", path.display());
    average::run(&path, None, None)?;
    Ok(out.join(dir))
}

/// A CSV table read back (`#` comments skipped).
struct Table {
    columns: HashMap<String, usize>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn read(path: &Path) -> Result<Table> {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let mut lines = text.lines().filter(|l| !l.starts_with('#') && !l.trim().is_empty());
        let header = lines.next().with_context(|| format!("{}: no header", path.display()))?;
        let columns = header
            .split(',')
            .enumerate()
            .map(|(k, c)| (c.trim().to_string(), k))
            .collect();
        let mut rows = Vec::new();
        for (n, l) in lines.enumerate() {
            let row: Result<Vec<f64>, _> = l.split(',').map(|v| v.trim().parse::<f64>()).collect();
            rows.push(row.with_context(|| format!("{}: data row {}", path.display(), n + 1))?);
        }
        Ok(Table { columns, rows })
    }

    fn col(&self, name: &str) -> Vec<f64> {
        match self.columns.get(name) {
            Some(&k) => self.rows.iter().map(|r| r[k]).collect(),
            None => vec![f64::NAN; self.rows.len()],
        }
    }

    /// (r, value) of the rows at height z.
    fn profile(&self, z: f64, name: &str) -> (Vec<f64>, Vec<f64>) {
        let (zs, rs, vs) = (self.col("z"), self.col("r"), self.col(name));
        let keep: Vec<usize> = (0..zs.len()).filter(|&k| (zs[k] - z).abs() < 1e-9).collect();
        (
            keep.iter().map(|&k| rs[k]).collect(),
            keep.iter().map(|&k| vs[k]).collect(),
        )
    }
}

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

fn profile_figures(dir: &Path, paper: &Table, azim: &Table, caption: &str) -> Result<()> {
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
    let fig6 = Figure {
        title: "Fig. 6: stress".into(),
        caption: caption.into(),
        rows: 2,
        cols: 2,
        panels: panels("T", ["zz", "rr", "rz", "zr"], "T / (pi rho_p d g / 6)"),
    };
    save_figure(&fig6, dir, "fig6-stress")?;
    let fig7 = Figure {
        title: "Fig. 7: couple stress".into(),
        caption: caption.into(),
        rows: 2,
        cols: 2,
        panels: panels("M", ["rr", "rz", "zr", "zz"], "M / (pi rho_p d^2 g / 6)"),
    };
    save_figure(&fig7, dir, "fig7-couple-stress")?;
    let azimuthal = Figure {
        title: "Couple stress, azimuthal components (not in the paper)".into(),
        caption: caption.into(),
        rows: 2,
        cols: 2,
        panels: panels(
            "M",
            ["rtheta", "thetar", "ztheta", "thetaz"],
            "M / (pi rho_p d^2 g / 6)",
        ),
    };
    save_figure(&azimuthal, dir, "couple-stress-azimuthal")?;
    Ok(())
}

fn map_figures(dir: &Path, map: &Table, caption: &str) -> Result<()> {
    let (rs, zs) = (map.col("r"), map.col("z"));
    let mut r_axis: Vec<f64> = rs.clone();
    r_axis.sort_by(f64::total_cmp);
    r_axis.dedup();
    let mut z_axis: Vec<f64> = zs.clone();
    z_axis.sort_by(f64::total_cmp);
    z_axis.dedup();
    let speed: Vec<f64> = (0..map.rows.len())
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

/// The frame the simulation wrote nearest to time `t` (its particles, and its contacts and
/// walls when `full`), read from that step's files only.
fn frame_at(sim_dir: &Path, t: f64, full: bool) -> Result<grainfield_core::Frame> {
    let cfg: toml::Table = toml::from_str(&std::fs::read_to_string(sim_dir.join("average-input.toml"))?)?;
    let input: grainfield_formats::InputConfig = cfg["input"].clone().try_into()?;
    // The dumps are named NAME.<step>.dump; the step nearest t among the particle files.
    let mut steps: Vec<i64> = std::fs::read_dir(sim_dir)?
        .filter_map(|e| {
            let name = e.ok()?.file_name().into_string().ok()?;
            name.strip_prefix("particles.")?.strip_suffix(".dump")?.parse().ok()
        })
        .collect();
    steps.sort();
    let probe = grainfield_formats::InputConfig {
        particles: format!(
            "particles.{}.dump",
            steps.first().context("no particle frames were written")?
        ),
        contacts: None,
        walls: Vec::new(),
        ..input.clone()
    };
    let first = grainfield_formats::open_frames(&probe, sim_dir)?
        .next()
        .context("empty particle dump")??;
    let dt = if first.step != 0 {
        first.time / first.step as f64
    } else {
        0.001
    };
    let step = *steps
        .iter()
        .min_by(|a, b| ((**a as f64) * dt - t).abs().total_cmp(&((**b as f64) * dt - t).abs()))
        .expect("non-empty");
    let at = |pattern: &str| pattern.replace('*', &step.to_string());
    let input = grainfield_formats::InputConfig {
        particles: at(&input.particles),
        contacts: if full { input.contacts.as_deref().map(at) } else { None },
        walls: if full {
            input.walls.iter().map(|w| at(w)).collect()
        } else {
            Vec::new()
        },
        ..input
    };
    let frame = grainfield_formats::open_frames(&input, sim_dir)?
        .next()
        .context("empty dump")??;
    Ok(frame)
}

fn bed_top(sim_dir: &Path, t: f64) -> Option<f64> {
    let f = frame_at(sim_dir, t, false).ok()?;
    let mut z: Vec<f64> = f.particles.position.iter().map(|p| p.z).collect();
    z.sort_by(f64::total_cmp);
    // The height below which 99 % of the particles lie.
    z.get((z.len() as f64 * 0.99) as usize).copied()
}

fn side_views(dir: &Path, sim_dir: &Path, times: &[f64], caption: &str) -> Result<()> {
    for (k, &t) in times.iter().enumerate() {
        let f = frame_at(sim_dir, t, false)?;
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

/// Beverloo W = C n_b √g (D₀ − k d)^{5/2} in particles per unit time, n_b = 0.6 · 6/π.
fn beverloo(c: f64, k: f64, d0: f64) -> f64 {
    c * 0.6 * 6.0 / std::f64::consts::PI * (d0 - k).max(0.0).powf(2.5)
}

/// Fits the discharge rate (particles per unit time) over the steady part of the discharge
/// (from 5 time units after the opening to the end) and plots the curve with Beverloo's line.
fn discharge_figure(dir: &Path, d: &Table, case: &Case) -> Result<f64> {
    let (t, n) = (d.col("t"), d.col("particles"));
    let sel: Vec<usize> = (0..t.len()).filter(|&k| t[k] >= case.t_open + 5.0).collect();
    if sel.len() < 2 {
        bail!("the discharge curve has too few points after the opening");
    }
    let (mt, mn) = (
        sel.iter().map(|&k| t[k]).sum::<f64>() / sel.len() as f64,
        sel.iter().map(|&k| n[k]).sum::<f64>() / sel.len() as f64,
    );
    let (sxy, sxx) = sel.iter().fold((0.0, 0.0), |(a, b), &k| {
        (a + (t[k] - mt) * (n[k] - mn), b + (t[k] - mt).powi(2))
    });
    let rate = -sxy / sxx;
    let w = beverloo(0.58, 1.5, case.orifice);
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
    save_line(&p, dir, "discharge")?;
    Ok(rate)
}

/// Mean normal stress on the bottom before the opening: Σ f_z of the floor contacts over the
/// bottom's area, from the snapshot at `t_settled` (before the plug is removed).
fn bottom_stress(sim_dir: &Path, t_settled: f64, radius: f64) -> Result<Option<f64>> {
    let f = frame_at(sim_dir, t_settled, true)?;
    if (f.time - t_settled).abs() > 1e-6 {
        return Ok(None);
    }
    let fz: f64 = (0..f.walls.len())
        .filter(|&k| f.walls.normal[k].z < -0.9)
        .map(|k| f.walls.force[k].z)
        .sum();
    Ok(Some(fz / (std::f64::consts::PI * radius * radius)))
}

#[allow(clippy::too_many_arguments)]
fn report_text(
    case: &Case,
    paper: &Table,
    azim: &Table,
    discharge: &Table,
    rate: f64,
    bottom: Option<(f64, f64)>,
    sim_seconds: f64,
    avg_seconds: f64,
    threads: usize,
    total_seconds: f64,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# grainfield reproduces Zhu & Yu (2002) §III ({} run)\n", case.name);
    let _ = writeln!(
        s,
        "Hopper: cylinder D = {} d, orifice D0 = {} d opened at t = {}, fields at t = {} (S_B kernel, L_p = L_t = 4, sigma = 1; densities with volume-preserving images, stresses with the Zhu-Yu boundary rays). Units: the paper's (phi, u/sqrt(gd), T/(pi rho_p d g/6)).\n",
        2.0 * case.radius, case.orifice, case.t_open, case.t_avg
    );
    if case.name == "quick" {
        let _ = writeln!(s, "**Quick run**: a scaled hopper (4 000 spheres, D = 15, D0 = 5) with frames every 0.5; its numbers are not the paper's case and are listed only to show the pipeline. The paper's case is the full run (`grainfield reproduce zhu-yu-2002`).\n");
    }
    let peak = |t: &Table, z: f64| {
        let (r, v) = t.profile(z, "phi");
        let k = (0..v.len())
            .filter(|&k| v[k].is_finite())
            .max_by(|&a, &b| v[a].total_cmp(&v[b]));
        k.map(|k| (v[k], r[k])).unwrap_or((f64::NAN, f64::NAN))
    };
    let at = |t: &Table, z: f64, r0: f64, name: &str| {
        let (r, v) = t.profile(z, name);
        (0..r.len())
            .find(|&k| (r[k] - r0).abs() < 1e-9)
            .map(|k| v[k])
            .unwrap_or(f64::NAN)
    };
    let _ = writeln!(s, "## Packing fraction\n\n| quantity | paper | grainfield (paper two-point) | grainfield (azimuthal) |\n|---|---|---|---|");
    let r = case.radius;
    let ours = |t: &Table| {
        let (p4, r4) = peak(t, 4.0);
        let (p8, r8) = peak(t, 8.0);
        [
            (at(t, 4.0, 0.0, "phi"), None),
            (p4, Some(r4)),
            (at(t, 4.0, r, "phi"), None),
            (at(t, 8.0, 0.0, "phi"), None),
            (p8, Some(r8)),
            (at(t, 8.0, r, "phi"), None),
        ]
    };
    let (a, b) = (ours(paper), ours(azim));
    for (k, (label, value)) in PAPER_PHI.iter().enumerate() {
        let show = |(v, rp): (f64, Option<f64>)| match rp {
            Some(rp) => format!("{v:.3} (r = {rp})"),
            None => format!("{v:.3}"),
        };
        let diff = a[k].0 - value;
        let flag = if diff.abs() <= 0.02 {
            "within 0.02"
        } else {
            "off by more than 0.02"
        };
        let _ = writeln!(
            s,
            "| phi, {label} | {value} | {} ({diff:+.3}, {flag}) | {} |",
            show(a[k]),
            show(b[k])
        );
    }
    let w = beverloo(0.58, 1.5, case.orifice);
    let c_fit = rate / beverloo(1.0, 1.5, case.orifice);
    // k that fits with C = 0.58: (W / (C n_b))^{2/5} = D0 − k.
    let k_fit = case.orifice - (rate / (0.58 * 0.6 * 6.0 / std::f64::consts::PI)).powf(0.4);
    let _ = writeln!(
        s,
        "\n## Discharge\n\n| quantity | paper / estimate | grainfield |\n|---|---|---|"
    );
    let spread = if case.name == "full" {
        "; 60-85 across published constants"
    } else {
        ""
    };
    let _ = writeln!(s, "| discharge rate (particles per unit time) | {w:.1} (Beverloo C = 0.58, k = 1.5, rho_b = 0.6 rho_p{spread}) | {rate:.1} (C = {c_fit:.3} with k = 1.5, or k = {k_fit:.2} with C = 0.58) |");
    let (t, n) = (discharge.col("t"), discharge.col("particles"));
    let gone = |at_t: f64| {
        let k = (0..t.len()).min_by(|&a, &b| (t[a] - at_t).abs().total_cmp(&(t[b] - at_t).abs()));
        k.map(|k| n[0] - n[k]).unwrap_or(f64::NAN)
    };
    let _ = writeln!(
        s,
        "| particles gone by t = {} | about 11 500 (full case) | {:.0} |",
        case.t_avg,
        gone(case.t_avg)
    );
    let height = bottom.map_or(30.0, |b| b.1);
    let (hydro, janssen) = {
        let rho_b = 0.6 * 6.0 / std::f64::consts::PI;
        let k_j = 1.0 - (0.6f64.atan()).sin();
        let d = 2.0 * case.radius;
        (
            rho_b * height,
            rho_b * d / (4.0 * 0.3 * k_j) * (1.0 - (-4.0 * 0.3 * k_j * height / d).exp()),
        )
    };
    let _ = writeln!(
        s,
        "| bottom stress before opening (mg/d^2) | about 26 (Janssen) vs 34 (hydrostatic), bed 30 d | {} (mean over the bottom; for this bed of {height:.1} d: Janssen {janssen:.1} with K = 1 - sin(atan 0.6), mu_w = 0.3; hydrostatic {hydro:.1}) |",
        bottom.map_or("n/a".to_string(), |b| format!("{:.1}", b.0))
    );
    // Residuals over the profiles.
    let res = |t: &Table| {
        let (rho, x, y, z) = (
            t.col("rho"),
            t.col("res_mom_r"),
            t.col("res_mom_theta"),
            t.col("res_mom_z"),
        );
        let v: Vec<f64> = (0..rho.len())
            .filter(|&k| rho[k] > 0.05)
            .map(|k| (x[k].powi(2) + y[k].powi(2) + z[k].powi(2)).sqrt() / rho[k])
            .collect();
        let max = v.iter().copied().fold(0.0, f64::max);
        let rms = (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt();
        (max, rms)
    };
    let (pm, pr) = res(paper);
    let (am, ar) = res(azim);
    let _ = writeln!(s, "| momentum residual / (rho g) over the profiles | 0 (exact balance) | paper mode: max {pm:.2e}, rms {pr:.2e}; azimuthal: max {am:.2e}, rms {ar:.2e} |");

    let _ = writeln!(
        s,
        "\n## Qualitative trends (METHOD.md §11), checked on the paper-mode profiles\n"
    );
    let prof = |z: f64, name: &str| paper.profile(z, name).1;
    let phi4 = prof(4.0, "phi");
    let phi8 = prof(8.0, "phi");
    let spread = |v: &[f64]| {
        v.iter().copied().filter(|x| x.is_finite()).fold(f64::MIN, f64::max)
            - v.iter().copied().filter(|x| x.is_finite()).fold(f64::MAX, f64::min)
    };
    let uz4 = prof(4.0, "u_z");
    let ur4 = prof(4.0, "u_r");
    let tzz4 = prof(4.0, "T_zz");
    let trr4 = prof(4.0, "T_rr");
    let last = phi4.len().saturating_sub(2);
    let max_abs = |v: &[f64]| {
        v.iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(0.0f64, |m, x| m.max(x.abs()))
    };
    let checks: Vec<(String, bool)> = vec![
        (
            "density lowest on the axis, then a peak, then lower at the wall (z = 4)".into(),
            phi4.first().copied().unwrap_or(f64::NAN) < peak(paper, 4.0).0
                && phi4.last().copied().unwrap_or(f64::NAN) < peak(paper, 4.0).0,
        ),
        (
            "the density varies more at z = 4 than at z = 8".into(),
            spread(&phi4) > spread(&phi8),
        ),
        (
            "|u_z| largest on the axis and small near the wall".into(),
            uz4.first().map(|x| x.abs()).unwrap_or(0.0) >= 0.99 * max_abs(&uz4)
                && uz4.get(last).map(|x| x.abs()).unwrap_or(f64::NAN) < 0.3 * max_abs(&uz4),
        ),
        (
            "u_r zero on the axis".into(),
            ur4.first().map(|x| x.abs()).unwrap_or(f64::NAN) < 0.05 * max_abs(&uz4),
        ),
        (
            "|u_z| much larger than |u_r|".into(),
            max_abs(&uz4) > 3.0 * max_abs(&ur4),
        ),
        (
            "|T_zz| and |T_rr| grow with r".into(),
            tzz4.get(last).map(|x| x.abs()).unwrap_or(0.0) > tzz4.first().map(|x| x.abs()).unwrap_or(f64::NAN)
                && trr4.get(last).map(|x| x.abs()).unwrap_or(0.0) > trr4.first().map(|x| x.abs()).unwrap_or(f64::NAN),
        ),
    ];
    for (what, ok) in &checks {
        let _ = writeln!(s, "- [{}] {what}", if *ok { "x" } else { " " });
    }
    let trz = prof(4.0, "T_rz");
    let tzr = prof(4.0, "T_zr");
    let _ = writeln!(s, "- T_rz against T_zr at z = 4 (paper: equal in the centre, different near the wall): r = 0: {:.3} / {:.3}; r = {}: {:.3} / {:.3}", trz.first().unwrap_or(&f64::NAN), tzr.first().unwrap_or(&f64::NAN), r - 1.0, trz.get(last).unwrap_or(&f64::NAN), tzr.get(last).unwrap_or(&f64::NAN));
    let m_abs = |name: &str| max_abs(&prof(4.0, name));
    let _ = writeln!(s, "- couple stresses (paper: small except M_rr and M_rz near the wall): max |M_rr| {:.3e}, |M_rz| {:.3e}, |M_zr| {:.3e}, |M_zz| {:.3e}; azimuthal |M_rtheta| {:.3e}, |M_thetar| {:.3e}", m_abs("M_rr"), m_abs("M_rz"), m_abs("M_zr"), m_abs("M_zz"), m_abs("M_rtheta"), m_abs("M_thetar"));
    let _ = writeln!(s, "\nFigures: `figures/` (fig3a/b side views, fig4 density, fig5 velocity, fig6 stress, fig7 couple stress, maps, azimuthal couple stresses, discharge). Profiles: `profiles-paper/fields.csv`, `profiles-azimuthal/fields.csv`, `map/fields.csv`.\n");
    let _ = writeln!(s, "## Run\n\n| | |\n|---|---|\n| simulation | {sim_seconds:.1} s |\n| averaging | {avg_seconds:.1} s |\n| total wall time | {total_seconds:.1} s |\n| threads | {threads} |\n| grainfield | {} |", env!("CARGO_PKG_VERSION"));
    s
}
