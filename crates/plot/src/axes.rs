//! Axes: ranges from the data, equal aspect, tick positions and labels, the y label area and
//! the frame around a plotting area.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::font::font;
use crate::render::{de, DrawResult};
use crate::text::{text_width, Metrics};

/// A tick-label formatter for an axis spanning `range`, with about `n` labels.
///
/// Plain decimals for magnitudes in [1e-3, 1e5), otherwise `1.5e-5`-style; trailing zeros
/// are trimmed so `0`, `0.5`, `1` read naturally.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TickFmt {
    decimals: usize,
    exp: Option<i32>,
}

impl TickFmt {
    pub fn new((lo, hi): (f64, f64), n: usize) -> Self {
        let span = (hi - lo).abs();
        let mag = lo.abs().max(hi.abs());
        if !(span.is_finite() && span > 0.0 && mag > 0.0) {
            return TickFmt { decimals: 3, exp: None };
        }
        // the finest step plotters could choose: {1,2,5}·10^k with at most n labels
        let fine = 10f64.powf((span / n.max(1) as f64).log10().floor());
        if (1e-3..1e5).contains(&mag) {
            let decimals = (-fine.log10().floor()).clamp(0.0, 12.0) as usize;
            TickFmt { decimals, exp: None }
        } else {
            let exp = mag.log10().floor() as i32;
            let decimals = (f64::from(exp) - fine.log10().floor()).clamp(0.0, 6.0) as usize;
            TickFmt {
                decimals,
                exp: Some(exp),
            }
        }
    }

    pub fn format(&self, v: f64) -> String {
        match self.exp {
            None => trim(format!("{:.*}", self.decimals, v)),
            Some(e) => {
                let mant = v / 10f64.powi(e);
                let s = trim(format!("{:.*}", self.decimals, mant));
                if s == "0" {
                    s
                } else {
                    format!("{s}e{e}")
                }
            }
        }
    }
}

fn trim(s: String) -> String {
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Min and max of the finite values, if any.
pub(crate) fn finite_extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A usable axis range: the explicit one if valid, else the extent padded by `pad` of its
/// span (a degenerate extent is widened; no data gives `0..1`).
pub(crate) fn axis_range(explicit: Option<(f64, f64)>, extent: Option<(f64, f64)>, pad: f64) -> (f64, f64) {
    if let Some((a, b)) = explicit {
        if a.is_finite() && b.is_finite() && a != b {
            return (a.min(b), a.max(b));
        }
    }
    match extent {
        None => (0.0, 1.0),
        Some((lo, hi)) if hi > lo => {
            let p = (hi - lo) * pad;
            (lo - p, hi + p)
        }
        Some((v, _)) => {
            let d = if v == 0.0 { 0.5 } else { v.abs() * 0.1 };
            (v - d, v + d)
        }
    }
}

/// Widens one of the ranges so one data unit spans as many pixels in x as in y on a
/// plotting area of `pw × ph` pixels.
pub(crate) fn equalize(x: (f64, f64), y: (f64, f64), pw: i32, ph: i32) -> ((f64, f64), (f64, f64)) {
    if pw <= 0 || ph <= 0 {
        return (x, y);
    }
    let (sx, sy) = (x.1 - x.0, y.1 - y.0);
    let (upx_x, upx_y) = (sx / f64::from(pw), sy / f64::from(ph));
    if upx_x > upx_y {
        let ny = upx_x * f64::from(ph);
        let c = 0.5 * (y.0 + y.1);
        (x, (c - 0.5 * ny, c + 0.5 * ny))
    } else {
        let nx = upx_y * f64::from(pw);
        let c = 0.5 * (x.0 + x.1);
        ((c - 0.5 * nx, c + 0.5 * nx), y)
    }
}

/// Width of a y-axis label area: the widest tick label plus room for the description.
pub(crate) fn y_label_area<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    range: (f64, f64),
    fmt: &TickFmt,
    m: Metrics,
    with_desc: bool,
) -> i32 {
    let style = font(m.fs);
    let widest = [
        range.0,
        range.1,
        0.5 * (range.0 + range.1),
        -range.0.abs().max(range.1.abs()),
    ]
    .iter()
    .map(|&v| text_width(area, &fmt.format(v), &style))
    .max()
    .unwrap_or(0);
    widest + (m.fs * if with_desc { 2.6 } else { 1.0 }).round() as i32
}

/// Draws a thin black frame around a chart's plotting area.
pub(crate) fn draw_frame<DB: DrawingBackend>(
    chart: &ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
) -> DrawResult<()> {
    let area = chart.plotting_area();
    let (xs, ys) = area.get_pixel_range();
    let (x0, y0) = (0, 0);
    let (x1, y1) = (xs.end - xs.start - 1, ys.end - ys.start - 1);
    area.strip_coord_spec()
        .draw(&PathElement::new(
            vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)],
            BLACK.stroke_width(1),
        ))
        .map_err(de)
}

/// Tick positions at multiples of a {1, 2, 5}·10^k step, at most `max_n` of them, inside
/// `lo..=hi`.
pub(crate) fn nice_ticks((lo, hi): (f64, f64), max_n: usize) -> Vec<f64> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) || max_n == 0 {
        return Vec::new();
    }
    let mut step = 10f64.powf((span / max_n as f64).log10().floor());
    for mult in [1.0, 2.0, 5.0, 10.0, 20.0, 50.0] {
        let s = step * mult;
        let count = (hi / s + 1e-9).floor() - (lo / s - 1e-9).ceil() + 1.0;
        if count <= max_n as f64 {
            step = s;
            break;
        }
    }
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last)
        .map(|k| if k == 0 { 0.0 } else { k as f64 * step })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_read_naturally() {
        let f = TickFmt::new((0.0, 1.0), 8);
        assert_eq!(f.format(0.5), "0.5");
        assert_eq!(f.format(1.0), "1");
        assert_eq!(f.format(-0.0), "0");
        let f = TickFmt::new((0.0, 2.0e-5), 8);
        assert_eq!(f.format(1.5e-5), "1.5e-5");
        assert_eq!(f.format(0.0), "0");
        let f = TickFmt::new((0.0, 3.0e6), 8);
        assert_eq!(f.format(2.0e6), "2e6");
        let f = TickFmt::new((0.0, 250.0), 8);
        assert_eq!(f.format(200.0), "200");
    }

    #[test]
    fn ranges_pad_and_widen() {
        assert_eq!(axis_range(None, None, 0.05), (0.0, 1.0));
        assert_eq!(axis_range(None, Some((0.0, 10.0)), 0.05), (-0.5, 10.5));
        assert_eq!(axis_range(None, Some((0.0, 0.0)), 0.05), (-0.5, 0.5));
        assert_eq!(axis_range(Some((2.0, 1.0)), Some((0.0, 10.0)), 0.05), (1.0, 2.0));
        assert_eq!(axis_range(Some((f64::NAN, 1.0)), Some((0.0, 10.0)), 0.0), (0.0, 10.0));
        assert_eq!(finite_extent([f64::NAN, 3.0, f64::INFINITY, -1.0]), Some((-1.0, 3.0)));
        let (x, y) = equalize((0.0, 1.0), (0.0, 1.0), 200, 100);
        assert_eq!(y, (0.0, 1.0));
        assert!((x.1 - x.0 - 2.0).abs() < 1e-12);
    }

    #[test]
    fn ticks_are_nice() {
        let t = nice_ticks((0.0, 1.0), 6);
        assert_eq!(t.len(), 6);
        assert!(t
            .iter()
            .zip([0.0, 0.2, 0.4, 0.6, 0.8, 1.0])
            .all(|(a, b)| (a - b).abs() < 1e-12));
        assert_eq!(nice_ticks((0.5, 0.6), 6).len(), 6);
        assert_eq!(nice_ticks((-3.0, 7.0), 6), vec![-2.0, 0.0, 2.0, 4.0, 6.0]);
        assert!(nice_ticks((1.0, 1.0), 6).is_empty());
    }
}
