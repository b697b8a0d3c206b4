//! The vertical colour bar beside a map or scatter plot: its width and its drawing.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontTransform;

use crate::axes::{nice_ticks, TickFmt};
use crate::colors::value_color;
use crate::font::font;
use crate::render::{de, DrawResult};
use crate::text::{text_width, Metrics};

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
