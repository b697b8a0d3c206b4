//! Line plots ([`LinePlot`], [`Series`]) and multi-panel figures ([`Figure`]).

use std::path::Path;

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::series::DashedLineSeries;

use crate::axes::{self, TickFmt};
use crate::colors;
use crate::font::font;
use crate::render::{self, de, DrawResult};
use crate::text::{self, Metrics};
use crate::PlotError;

/// How a [`Series`] is drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LineStyle {
    /// A line through the points.
    #[default]
    Line,
    /// A filled circle at each point.
    Markers,
    /// Both.
    LineMarkers,
}

/// Where a [`LinePlot`] puts its legend.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LegendPosition {
    /// Inside the plot, top right.
    #[default]
    UpperRight,
    /// Inside the plot, top left.
    UpperLeft,
    /// Inside the plot, bottom left.
    LowerLeft,
    /// Inside the plot, bottom right.
    LowerRight,
    /// No legend.
    Hidden,
}

/// One curve of a [`LinePlot`].
///
/// Points where `x` or `y` is not finite are skipped and break the line. An empty series
/// draws nothing but keeps its legend entry. `x` and `y` must have the same length.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Legend text; an empty label gets no legend entry.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates, one per abscissa.
    pub y: Vec<f64>,
    /// Line, markers or both.
    pub style: LineStyle,
    /// Draw the line dashed (markers are unaffected).
    pub dashed: bool,
    /// RGB colour; `None` takes the next colour of a ten-colour palette.
    pub color: Option<[u8; 3]>,
}

impl Series {
    /// A solid line.
    pub fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            ..Default::default()
        }
    }

    /// Markers only.
    pub fn markers(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            style: LineStyle::Markers,
            ..Series::line(label, x, y)
        }
    }

    /// A line with markers.
    pub fn line_markers(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            style: LineStyle::LineMarkers,
            ..Series::line(label, x, y)
        }
    }

    /// The same series, drawn dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// The same series in colour `rgb`.
    pub fn with_color(mut self, rgb: [u8; 3]) -> Self {
        self.color = Some(rgb);
        self
    }

    /// The runs of consecutive finite points.
    fn segments(&self) -> Vec<Vec<(f64, f64)>> {
        let mut out = Vec::new();
        let mut cur = Vec::new();
        for (&x, &y) in self.x.iter().zip(&self.y) {
            if x.is_finite() && y.is_finite() {
                cur.push((x, y));
            } else if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
        }
        if !cur.is_empty() {
            out.push(cur);
        }
        out
    }
}

/// A line plot: several [`Series`] on shared axes with a legend.
///
/// Axis ranges are the finite data's extent padded by 5 %, unless `x_range` / `y_range` give
/// them; points outside an explicit range are clipped.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinePlot {
    /// Drawn centred above the plot; may be empty.
    pub title: String,
    /// Drawn (wrapped) under the plot; may be empty.
    pub caption: String,
    /// The x-axis description.
    pub x_label: String,
    /// The y-axis description.
    pub y_label: String,
    /// The curves, drawn in order.
    pub series: Vec<Series>,
    /// Fixed x range `(min, max)`.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range `(min, max)`.
    pub y_range: Option<(f64, f64)>,
    /// Where the legend goes.
    pub legend: LegendPosition,
}

impl LinePlot {
    /// Renders the plot as a `width × height` PNG at `path`, atomically.
    pub fn write_png(&self, path: impl AsRef<Path>, width: u32, height: u32) -> Result<(), PlotError> {
        render::write_png(self, path.as_ref(), width, height)
    }

    /// Renders the plot as a `width × height` SVG at `path`, atomically.
    pub fn write_svg(&self, path: impl AsRef<Path>, width: u32, height: u32) -> Result<(), PlotError> {
        render::write_svg(self, path.as_ref(), width, height)
    }

    /// Draws the plot, with its title and caption, on `area`.
    fn draw_in<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>, m: Metrics) -> DrawResult<()> {
        let inner = text::frame(area, &self.title, &self.caption, m)?;
        let points = || self.series.iter().flat_map(|s| s.segments().into_iter().flatten());
        let xr = axes::axis_range(self.x_range, axes::finite_extent(points().map(|p| p.0)), 0.05);
        // with a fixed x range, the y range fits the points inside it (and vice versa)
        let in_x = |v: f64| self.x_range.is_none() || (v >= xr.0 && v <= xr.1);
        let yr = axes::axis_range(
            self.y_range,
            axes::finite_extent(points().filter(|p| in_x(p.0)).map(|p| p.1)),
            0.05,
        );
        let xr = if self.x_range.is_none() && self.y_range.is_some() {
            axes::axis_range(
                None,
                axes::finite_extent(points().filter(|p| p.1 >= yr.0 && p.1 <= yr.1).map(|p| p.0)),
                0.05,
            )
        } else {
            xr
        };
        let (nx, ny) = (8, 8);
        let (fx, fy) = (TickFmt::new(xr, nx), TickFmt::new(yr, ny));
        let yla = axes::y_label_area(&inner, yr, &fy, m, !self.y_label.trim().is_empty());
        let mut chart = ChartBuilder::on(&inner)
            .margin(m.margin())
            .x_label_area_size(m.x_label_area())
            .y_label_area_size(yla)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(de)?;
        let (fxc, fyc) = (move |v: &f64| fx.format(*v), move |v: &f64| fy.format(*v));
        chart
            .configure_mesh()
            .x_labels(nx)
            .y_labels(ny)
            .x_label_formatter(&fxc)
            .y_label_formatter(&fyc)
            .x_desc(self.x_label.trim())
            .y_desc(self.y_label.trim())
            .label_style(font(m.fs))
            .axis_desc_style(font(m.fs))
            .max_light_lines(0)
            .bold_line_style(RGBColor(225, 225, 225))
            .draw()
            .map_err(de)?;
        axes::draw_frame(&chart)?;

        let lw = m.line_width();
        let mr = m.marker_radius();
        let dash = (m.fs * 0.8).round() as i32;
        let gap = (m.fs * 0.45).round() as i32;
        let mut any_label = false;
        for (k, s) in self.series.iter().enumerate() {
            let [r, g, b] = s.color.unwrap_or(colors::PALETTE[k % colors::PALETTE.len()]);
            let color = RGBColor(r, g, b);
            let line_style = color.stroke_width(lw);
            let segs = s.segments();
            let (lines, marks) = clip(&segs, xr, yr);
            let has_line = matches!(s.style, LineStyle::Line | LineStyle::LineMarkers);
            let has_markers = matches!(s.style, LineStyle::Markers | LineStyle::LineMarkers);
            if has_line {
                for line in &lines {
                    if s.dashed {
                        chart
                            .draw_series(DashedLineSeries::new(line.iter().copied(), dash, gap, line_style))
                            .map_err(de)?;
                    } else {
                        chart
                            .draw_series(LineSeries::new(line.iter().copied(), line_style))
                            .map_err(de)?;
                    }
                }
            }
            if has_markers {
                chart
                    .draw_series(marks.iter().map(|&p| Circle::new(p, mr, color.filled())))
                    .map_err(de)?;
            }
            if s.label.trim().is_empty() {
                continue;
            }
            any_label = true;
            // The legend entry rides on an empty series, so empty and gappy series get one too.
            let anno = chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(de)?;
            anno.label(s.label.trim());
            let (dashed, half) = (s.dashed, (m.fs * 0.9).round() as i32);
            let h = move |x: i32, y: i32| vec![(x, y), (x + 2 * half, y)];
            let (d2, g2) = ((dash / 2).max(2), (gap / 2).max(2));
            let dot = move |x: i32, y: i32| Circle::new((x + half, y), mr, color.filled());
            match (has_line, dashed, has_markers) {
                (true, false, false) => anno.legend(move |(x, y)| PathElement::new(h(x, y), line_style)),
                (true, true, false) => anno.legend(move |(x, y)| DashedPathElement::new(h(x, y), d2, g2, line_style)),
                (true, false, true) => anno
                    .legend(move |(x, y)| EmptyElement::at((0, 0)) + PathElement::new(h(x, y), line_style) + dot(x, y)),
                (true, true, true) => anno.legend(move |(x, y)| {
                    EmptyElement::at((0, 0)) + DashedPathElement::new(h(x, y), d2, g2, line_style) + dot(x, y)
                }),
                (false, _, _) => anno.legend(move |(x, y)| dot(x, y)),
            };
        }
        let pos = match self.legend {
            LegendPosition::UpperRight => SeriesLabelPosition::UpperRight,
            LegendPosition::UpperLeft => SeriesLabelPosition::UpperLeft,
            LegendPosition::LowerLeft => SeriesLabelPosition::LowerLeft,
            LegendPosition::LowerRight => SeriesLabelPosition::LowerRight,
            LegendPosition::Hidden => return Ok(()),
        };
        if any_label {
            chart
                .configure_series_labels()
                .position(pos)
                .margin(m.margin())
                .legend_area_size((m.fs * 2.6).round() as i32)
                .label_font(font(m.fs))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .draw()
                .map_err(de)?;
        }
        Ok(())
    }
}

/// Clips polylines to the rectangle `xr × yr` (plotters would clamp points outside onto the
/// border instead): returns the visible pieces of line and the points inside.
type Polyline = Vec<(f64, f64)>;
fn clip(segs: &[Polyline], xr: (f64, f64), yr: (f64, f64)) -> (Vec<Polyline>, Vec<(f64, f64)>) {
    let inside = |p: (f64, f64)| p.0 >= xr.0 && p.0 <= xr.1 && p.1 >= yr.0 && p.1 <= yr.1;
    let marks = segs.iter().flatten().copied().filter(|&p| inside(p)).collect();
    let mut lines = Vec::new();
    for seg in segs {
        if seg.iter().all(|&p| inside(p)) {
            lines.push(seg.clone());
            continue;
        }
        let mut cur: Polyline = Vec::new();
        for w in seg.windows(2) {
            match clip_segment(w[0], w[1], xr, yr) {
                None => {
                    if cur.len() > 1 {
                        lines.push(std::mem::take(&mut cur));
                    }
                    cur.clear();
                }
                Some((a, b)) => {
                    if cur.last() != Some(&a) {
                        if cur.len() > 1 {
                            lines.push(std::mem::take(&mut cur));
                        }
                        cur = vec![a];
                    }
                    cur.push(b);
                    if b != w[1] {
                        lines.push(std::mem::take(&mut cur));
                    }
                }
            }
        }
        if cur.len() > 1 {
            lines.push(cur);
        }
    }
    (lines, marks)
}

/// Liang–Barsky: the part of segment `p`–`q` inside `xr × yr`, if any.
fn clip_segment(p: (f64, f64), q: (f64, f64), xr: (f64, f64), yr: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (q.0 - p.0, q.1 - p.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (den, num) in [(-dx, p.0 - xr.0), (dx, xr.1 - p.0), (-dy, p.1 - yr.0), (dy, yr.1 - p.1)] {
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
        } else {
            let t = num / den;
            if den < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let at = |t: f64| {
        if t == 0.0 {
            p
        } else if t == 1.0 {
            q
        } else {
            (p.0 + t * dx, p.1 + t * dy)
        }
    };
    Some((at(t0), at(t1)))
}

fn validate_line(p: &LinePlot) -> Result<(), String> {
    for (k, s) in p.series.iter().enumerate() {
        if s.x.len() != s.y.len() {
            return Err(format!(
                "series {k} ({:?}) has {} x values but {} y values",
                s.label,
                s.x.len(),
                s.y.len()
            ));
        }
    }
    Ok(())
}

impl render::Draw for LinePlot {
    fn validate(&self) -> Result<(), String> {
        validate_line(self)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<()> {
        self.draw_in(root, Metrics::for_dim(root.dim_in_pixel()))
    }
}

/// A grid of [`LinePlot`] panels under one title, with one caption under the whole figure.
///
/// Panels fill the grid row by row; `rows * cols` must be at least `panels.len()` (unused
/// cells stay blank). Each panel keeps its own title, labels, legend and (optional) caption.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Figure {
    /// Drawn centred above all panels; may be empty.
    pub title: String,
    /// Drawn (wrapped) under all panels, e.g. kernel, time, probe mode, sign convention.
    pub caption: String,
    /// Number of panel rows.
    pub rows: usize,
    /// Number of panel columns.
    pub cols: usize,
    /// The panels, row by row.
    pub panels: Vec<LinePlot>,
}

impl Figure {
    /// Renders the figure as a `width × height` PNG at `path`, atomically.
    pub fn write_png(&self, path: impl AsRef<Path>, width: u32, height: u32) -> Result<(), PlotError> {
        render::write_png(self, path.as_ref(), width, height)
    }

    /// Renders the figure as a `width × height` SVG at `path`, atomically.
    pub fn write_svg(&self, path: impl AsRef<Path>, width: u32, height: u32) -> Result<(), PlotError> {
        render::write_svg(self, path.as_ref(), width, height)
    }
}

impl render::Draw for Figure {
    fn validate(&self) -> Result<(), String> {
        if self.rows == 0 || self.cols == 0 {
            return Err(format!(
                "a figure needs at least one row and one column, not {}×{}",
                self.rows, self.cols
            ));
        }
        if self.rows * self.cols < self.panels.len() {
            return Err(format!(
                "{} panels do not fit in {}×{}",
                self.panels.len(),
                self.rows,
                self.cols
            ));
        }
        self.panels.iter().try_for_each(validate_line)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<()> {
        let m = Metrics::for_dim(root.dim_in_pixel());
        let inner = text::frame(root, &self.title, &self.caption, m)?;
        let pm = Metrics {
            fs: (m.fs * 0.8).max(10.0),
        };
        for (panel, area) in self.panels.iter().zip(inner.split_evenly((self.rows, self.cols))) {
            panel.draw_in(&area, pm)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::clip;

    #[test]
    fn lines_are_clipped_not_clamped() {
        let segs = vec![vec![(0.0, 0.0), (2.0, 2.0), (4.0, 0.0)]];
        let (lines, marks) = clip(&segs, (0.0, 3.0), (0.0, 3.0));
        assert_eq!(lines, vec![vec![(0.0, 0.0), (2.0, 2.0), (3.0, 1.0)]]);
        assert_eq!(marks, vec![(0.0, 0.0), (2.0, 2.0)]);
        // leaves and comes back: two pieces
        let segs = vec![vec![(0.0, 0.0), (1.0, 5.0), (2.0, 0.0)]];
        let (lines, _) = clip(&segs, (0.0, 2.0), (0.0, 2.5));
        assert_eq!(lines.len(), 2);
        assert_eq!(lines[0], vec![(0.0, 0.0), (0.5, 2.5)]);
        assert_eq!(lines[1], vec![(1.5, 2.5), (2.0, 0.0)]);
        // entirely outside
        let (lines, marks) = clip(&[vec![(5.0, 5.0), (6.0, 6.0)]], (0.0, 1.0), (0.0, 1.0));
        assert!(lines.is_empty() && marks.is_empty());
    }
}
