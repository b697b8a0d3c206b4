//! Rendering a figure to a file: the [`Draw`] trait every figure kind implements, the checks of
//! image size and data, PNG encoding and SVG output, each written atomically.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::font::ensure_font;
use crate::glyphs::GlyphFix;
use crate::PlotError;

/// Result of the drawing code: errors are backend messages, given a path by the caller.
pub(crate) type DrawResult<T> = Result<T, String>;

/// Turns any displayable error into the drawing code's error.
pub(crate) fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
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
