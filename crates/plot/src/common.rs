//! What every figure kind shares: the embedded font, atomic PNG/SVG writing, the title and
//! caption frame, tick formatting, axis ranges, the colour map and the colour bar.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, FontTransform};

use crate::glyphs::GlyphFix;
use crate::PlotError;

/// Result of the drawing code: errors are backend messages, given a path by the caller.
pub(crate) type DrawResult<T> = Result<T, String>;

/// Turns any displayable error into the drawing code's error.
pub(crate) fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// The embedded DejaVu Sans (Bitstream Vera licence, see `assets/DejaVuSans-LICENSE.txt`).
pub(crate) static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The font family name under which the embedded font is registered.
pub(crate) const FAMILY: &str = "sans-serif";

/// Registers the embedded font with plotters once per process.
fn ensure_font() -> DrawResult<()> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT_BYTES).is_ok());
    if ok {
        Ok(())
    } else {
        Err("the embedded font could not be parsed".into())
    }
}

/// A figure kind: checks its data, then draws itself on any plotters backend.
pub(crate) trait Draw {
    /// Checks lengths and shapes; the message becomes [`PlotError::InvalidData`].
    fn validate(&self) -> Result<(), String>;
    /// Draws the whole figure on `root` (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<()>;
}

fn check<T: Draw>(item: &T, path: &Path, width: u32, height: u32) -> Result<(), PlotError> {
    let invalid = |message: String| PlotError::InvalidData {
        path: path.to_path_buf(),
        message,
    };
    if width < 16 || height < 16 {
        return Err(invalid(format!(
            "image size {width}×{height} is too small (at least 16×16)"
        )));
    }
    if (width as u64) * (height as u64) > 1 << 28 {
        return Err(invalid(format!("image size {width}×{height} is too large")));
    }
    item.validate().map_err(invalid)?;
    ensure_font().map_err(|message| PlotError::Render {
        path: path.to_path_buf(),
        message,
    })
}

/// Renders `item` as an RGB PNG and writes it atomically to `path`.
pub(crate) fn write_png<T: Draw>(item: &T, path: &Path, width: u32, height: u32) -> Result<(), PlotError> {
    check(item, path, width, height)?;
    let render_err = |message: String| PlotError::Render {
        path: path.to_path_buf(),
        message,
    };
    let mut buf = vec![255u8; width as usize * height as usize * 3];
    {
        let root = GlyphFix(BitMapBackend::with_buffer(&mut buf, (width, height))).into_drawing_area();
        root.fill(&WHITE).map_err(de).map_err(render_err)?;
        item.draw(&root).map_err(render_err)?;
        root.present().map_err(de).map_err(render_err)?;
    }
    let mut bytes = Vec::with_capacity(buf.len() / 8);
    {
        let encode_err = |e: png::EncodingError| PlotError::Encode {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let mut enc = png::Encoder::new(&mut bytes, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        let mut w = enc.write_header().map_err(encode_err)?;
        w.write_image_data(&buf).map_err(encode_err)?;
        w.finish().map_err(encode_err)?;
    }
    write_atomic(path, &bytes)
}

/// Renders `item` as SVG and writes it atomically to `path`.
pub(crate) fn write_svg<T: Draw>(item: &T, path: &Path, width: u32, height: u32) -> Result<(), PlotError> {
    check(item, path, width, height)?;
    let render_err = |message: String| PlotError::Render {
        path: path.to_path_buf(),
        message,
    };
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(de).map_err(render_err)?;
        item.draw(&root).map_err(render_err)?;
        root.present().map_err(de).map_err(render_err)?;
    }
    write_atomic(path, text.as_bytes())
}

/// Writes `bytes` to `path` atomically ([`grainfield_core::atomic`]).
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PlotError> {
    grainfield_core::atomic::write_atomically(path, |w| w.write_all(bytes)).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

// ---------------------------------------------------------------------------------------------
// Sizes and text.

/// Font and spacing sizes for one drawing area, in pixels.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Metrics {
    /// Tick labels and axis descriptions.
    pub fs: f64,
}

impl Metrics {
    /// Sizes that suit an area of `dim` pixels.
    pub fn for_dim((w, h): (u32, u32)) -> Self {
        Metrics {
            fs: (f64::from(w.min(h)) / 48.0).clamp(10.0, 26.0),
        }
    }
    pub fn title_fs(&self) -> f64 {
        self.fs * 1.25
    }
    pub fn caption_fs(&self) -> f64 {
        self.fs * 0.9
    }
    pub fn margin(&self) -> i32 {
        (self.fs * 0.9).round() as i32
    }
    /// Height of the x-axis label area (tick labels + description).
    pub fn x_label_area(&self) -> i32 {
        (self.fs * 3.4).round() as i32
    }
    pub fn line_width(&self) -> u32 {
        (self.fs / 8.0).round().max(1.0) as u32
    }
    pub fn marker_radius(&self) -> i32 {
        (self.fs * 0.28).round().max(2.0) as i32
    }
}

pub(crate) fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font()).color(&BLACK)
}

/// Width in pixels of `text` in `style` (0 when it cannot be measured).
pub(crate) fn text_width<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str, style: &TextStyle) -> i32 {
    area.estimate_text_size(text, style).map(|(w, _)| w as i32).unwrap_or(0)
}

/// Breaks `text` into lines no wider than `max_w` pixels (explicit newlines are kept).
pub(crate) fn wrap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle,
    max_w: i32,
) -> Vec<String> {
    let mut lines = Vec::new();
    for para in text.lines() {
        let mut cur = String::new();
        for word in para.split_whitespace() {
            let cand = if cur.is_empty() {
                word.to_string()
            } else {
                format!("{cur} {word}")
            };
            if !cur.is_empty() && text_width(area, &cand, style) > max_w {
                lines.push(std::mem::replace(&mut cur, word.to_string()));
            } else {
                cur = cand;
            }
        }
        lines.push(cur);
    }
    while lines.last().is_some_and(|l| l.is_empty()) {
        lines.pop();
    }
    lines
}

/// Draws `title` centred along the top and `caption` (wrapped, left-aligned) along the
/// bottom of `area`; returns the area left in between. Empty strings take no room.
pub(crate) fn frame<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    caption: &str,
    m: Metrics,
) -> DrawResult<DrawingArea<DB, Shift>> {
    let (w, h) = area.dim_in_pixel();
    let mut inner = area.clone();
    if !title.trim().is_empty() {
        let style = font(m.title_fs()).pos(Pos::new(HPos::Center, VPos::Center));
        let th = (m.title_fs() * 1.9).round() as i32;
        let (top, rest) = inner.split_vertically(th.min(h as i32 / 2));
        let (tw, _) = top.dim_in_pixel();
        top.draw(&Text::new(title.trim().to_string(), (tw as i32 / 2, th / 2 + 2), style))
            .map_err(de)?;
        inner = rest;
    }
    if !caption.trim().is_empty() {
        let style = font(m.caption_fs()).pos(Pos::new(HPos::Left, VPos::Top));
        let pad = m.margin();
        let lines = wrap(area, caption.trim(), &style, w as i32 - 2 * pad);
        let lh = (m.caption_fs() * 1.35).round() as i32;
        let ch = lh * lines.len() as i32 + pad / 2;
        let (_, ih) = inner.dim_in_pixel();
        let (rest, bottom) = inner.split_vertically((ih as i32 - ch).max(ih as i32 / 2));
        for (k, line) in lines.iter().enumerate() {
            bottom
                .draw(&Text::new(line.clone(), (pad, k as i32 * lh), style.clone()))
                .map_err(de)?;
        }
        inner = rest;
    }
    Ok(inner)
}

// ---------------------------------------------------------------------------------------------
// Ticks and ranges.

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

// ---------------------------------------------------------------------------------------------
// Colours.

/// Matplotlib's viridis at nine evenly spaced stops; linear in between.
const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84],
    [72, 40, 120],
    [62, 73, 137],
    [49, 104, 142],
    [38, 130, 142],
    [31, 158, 137],
    [53, 183, 121],
    [110, 206, 88],
    [253, 231, 37],
];

/// The viridis colour map: `t` in `[0, 1]` (clamped) to RGB; dark purple at 0, yellow at 1.
/// A non-finite `t` gives mid grey.
pub fn viridis(t: f64) -> [u8; 3] {
    if !t.is_finite() {
        return [128, 128, 128];
    }
    let s = t.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    std::array::from_fn(|k| (f64::from(a[k]) + f * (f64::from(b[k]) - f64::from(a[k]))).round() as u8)
}

/// The viridis colour of `v` on the range `lo..hi`.
pub(crate) fn value_color(v: f64, (lo, hi): (f64, f64)) -> RGBColor {
    let [r, g, b] = viridis((v - lo) / (hi - lo));
    RGBColor(r, g, b)
}

/// A categorical palette (matplotlib's tab10) for line series.
pub(crate) const PALETTE: [[u8; 3]; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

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

/// Layout of a colour bar: bar width, tick length, gap before labels.
fn colorbar_parts(m: Metrics) -> (i32, i32, i32) {
    let bar = (m.fs * 1.3).round() as i32;
    let tick = (m.fs * 0.35).round().max(2.0) as i32;
    (bar, tick, (m.fs * 0.3).round() as i32)
}

/// Width in pixels of a colour bar area (gap + bar + ticks + labels + description).
pub(crate) fn colorbar_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    range: (f64, f64),
    label: &str,
    m: Metrics,
) -> i32 {
    let (bar, tick, gap) = colorbar_parts(m);
    let fmt = TickFmt::new(range, 6);
    let style = font(m.fs);
    let widest = nice_ticks(range, 6)
        .iter()
        .map(|&v| text_width(area, &fmt.format(v), &style))
        .max()
        .unwrap_or(0);
    let desc = if label.trim().is_empty() {
        0
    } else {
        (m.fs * 2.0).round() as i32
    };
    m.margin() + bar + tick + gap + widest + desc + m.margin()
}

/// Draws a vertical colour bar for `range` in `area`, its bar spanning the same pixel rows
/// as the plotting area of a chart with margin `m.margin()` and bottom label area
/// `m.x_label_area()` beside it.
pub(crate) fn draw_colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    range: (f64, f64),
    label: &str,
    m: Metrics,
) -> DrawResult<()> {
    let (w, h) = area.dim_in_pixel();
    let (bar, tick, gap) = colorbar_parts(m);
    let (x0, x1) = (m.margin(), m.margin() + bar);
    let (top, bottom) = (m.margin(), h as i32 - m.margin() - m.x_label_area());
    if bottom - top < 4 {
        return Ok(());
    }
    let (lo, hi) = range;
    let y_of = |v: f64| bottom as f64 - (v - lo) / (hi - lo) * (bottom - top) as f64;
    // one strip per pixel row, coloured at the row's centre value
    for y in top..bottom {
        let v = lo + (hi - lo) * (bottom as f64 - y as f64 - 0.5) / (bottom - top) as f64;
        area.draw(&Rectangle::new([(x0, y), (x1, y + 1)], value_color(v, range).filled()))
            .map_err(de)?;
    }
    area.draw(&PathElement::new(
        vec![(x0, top), (x1, top), (x1, bottom), (x0, bottom), (x0, top)],
        BLACK.stroke_width(1),
    ))
    .map_err(de)?;
    let fmt = TickFmt::new(range, 6);
    let style = font(m.fs).pos(Pos::new(HPos::Left, VPos::Center));
    for v in nice_ticks(range, 6) {
        let y = y_of(v).round() as i32;
        area.draw(&PathElement::new(vec![(x1, y), (x1 + tick, y)], BLACK.stroke_width(1)))
            .map_err(de)?;
        area.draw(&Text::new(fmt.format(v), (x1 + tick + gap, y), style.clone()))
            .map_err(de)?;
    }
    if !label.trim().is_empty() {
        let desc = font(m.fs)
            .pos(Pos::new(HPos::Center, VPos::Center))
            .transform(FontTransform::Rotate270);
        let x = w as i32 - m.margin() - (m.fs * 0.7).round() as i32;
        area.draw(&Text::new(label.trim().to_string(), (x, (top + bottom) / 2), desc))
            .map_err(de)?;
    }
    Ok(())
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
    fn viridis_ends() {
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [253, 231, 37]);
        assert_eq!(viridis(2.0), [253, 231, 37]);
        assert_eq!(viridis(f64::NAN), [128, 128, 128]);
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
