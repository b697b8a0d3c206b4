//! Colours: the viridis map for values (plotters' `ViridisRGB`) and the categorical palette for
//! line series.

use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;

/// The viridis colour map (plotters' `ViridisRGB`: eight stops of matplotlib's map, linear in
/// between): `t` in `[0, 1]` (clamped) to RGB; dark purple at 0, yellow at 1. A non-finite `t`
/// gives mid grey (plotters would panic on NaN).
pub fn viridis(t: f64) -> [u8; 3] {
    if !t.is_finite() {
        return [128, 128, 128];
    }
    let RGBColor(r, g, b) = ViridisRGB::get_color(t.clamp(0.0, 1.0));
    [r, g, b]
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends() {
        assert_eq!(viridis(0.0), [68, 1, 84]);
        assert_eq!(viridis(1.0), [254, 232, 37]);
        assert_eq!(viridis(2.0), [254, 232, 37]);
        assert_eq!(viridis(f64::NAN), [128, 128, 128]);
        // matplotlib's viridis(0.5) is #21918c = (33, 145, 140)
        let mid = viridis(0.5);
        assert!(
            mid.iter()
                .zip([33, 145, 140])
                .all(|(&a, b)| (i32::from(a) - b).abs() <= 3),
            "{mid:?}"
        );
    }
}
