//! Text layout: font and spacing sizes for an area, text widths, word wrapping, and the title
//! and caption frame around a figure.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::font::font;
use crate::render::{de, DrawResult};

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
