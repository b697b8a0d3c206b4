//! Cell lists: find the points (particle centres, contact midpoints) inside a box.
//!
//! Built once per frame when the frame enters the time window and shared by every probe.
//! Points are binned into cubic cells of a chosen size over their bounding box (CSR storage:
//! `cell_start` offsets into one index array, no allocation per cell). A query visits the cells
//! overlapping an axis-aligned box and yields candidate indices; callers apply the exact test.

use grainfield_core::Vec3;

/// The grid of a cell list: its origin, inverse cell edge and cells per axis. Binning a
/// subset of a set's points on the set's grid ([`CellList::on_grid`]) stores the subset in
/// the same relative order as the whole set (what a distributed run needs to sum a probe's
/// terms in the serial order).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CellGrid {
    /// Lower corner of the first cell.
    pub origin: Vec3,
    /// 1 / cell edge.
    pub inv_cell: f64,
    /// Cells along x, y, z.
    pub dims: [usize; 3],
}

impl CellGrid {
    /// The cell of `p` (x fastest, z slowest); points outside the grid go to its border cells.
    #[inline]
    fn cell_of(&self, p: &Vec3) -> usize {
        let dims = self.dims;
        let c = ((*p - self.origin) * self.inv_cell).floor();
        let ix = (c.x as usize).min(dims[0] - 1);
        let iy = (c.y as usize).min(dims[1] - 1);
        let iz = (c.z as usize).min(dims[2] - 1);
        (iz * dims[1] + iy) * dims[0] + ix
    }
}

/// A cell list over a fixed set of points.
#[derive(Clone, Debug, Default)]
pub struct CellList {
    origin: Vec3,
    inv_cell: f64,
    dims: [usize; 3],
    cell_start: Vec<u32>,
    indices: Vec<u32>,
}

/// Most cells a list may have; larger boxes get larger cells.
const MAX_CELLS: usize = 1 << 22;

impl CellList {
    /// Bins `points` into cells of edge ≈ `cell_size` (enlarged if the box would need more than
    /// 4 M cells). Non-finite points are not binned.
    pub fn new(points: &[Vec3], cell_size: f64) -> Self {
        let finite = || points.iter().filter(|p| p.is_finite());
        let Some(first) = finite().next() else {
            return CellList::default();
        };
        let (mut lo, mut hi) = (*first, *first);
        for p in finite() {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let ext = (hi - lo).max(Vec3::splat(1e-12));
        let mut h = cell_size.max(1e-12);
        loop {
            let cells: f64 = (0..3).map(|a| (ext[a] / h).floor() + 1.0).product();
            if cells <= MAX_CELLS as f64 {
                break;
            }
            h *= 1.5;
        }
        let dims = [0, 1, 2].map(|a| (ext[a] / h).floor() as usize + 1);
        let grid = CellGrid {
            origin: lo,
            inv_cell: 1.0 / h,
            dims,
        };
        Self::on_grid(points, grid)
    }

    /// Bins `points` on a given grid (that of a list over a superset of them, from
    /// [`CellList::grid`]); non-finite points are not binned. An empty grid (that of a list
    /// without points) gives an empty list.
    pub fn on_grid(points: &[Vec3], grid: CellGrid) -> Self {
        if grid.dims.contains(&0) {
            return CellList::default();
        }
        let finite = || points.iter().filter(|p| p.is_finite());
        let dims = grid.dims;
        let ncell = dims[0] * dims[1] * dims[2];
        let cell_of = |p: &Vec3| grid.cell_of(p);
        let mut counts = vec![0u32; ncell + 1];
        for p in finite() {
            counts[cell_of(p) + 1] += 1;
        }
        for k in 0..ncell {
            counts[k + 1] += counts[k];
        }
        let mut fill = counts.clone();
        let mut indices = vec![0u32; counts[ncell] as usize];
        for (i, p) in points.iter().enumerate() {
            if p.is_finite() {
                let c = cell_of(p);
                indices[fill[c] as usize] = i as u32;
                fill[c] += 1;
            }
        }
        CellList {
            origin: grid.origin,
            inv_cell: grid.inv_cell,
            dims,
            cell_start: counts,
            indices,
        }
    }

    /// The grid the points are binned on.
    pub fn grid(&self) -> CellGrid {
        CellGrid {
            origin: self.origin,
            inv_cell: self.inv_cell,
            dims: self.dims,
        }
    }

    /// Calls `f(i)` for every point whose cell overlaps the box [lo, hi] (a superset of the
    /// points inside it).
    #[inline]
    pub fn for_each_in_box(&self, lo: Vec3, hi: Vec3, mut f: impl FnMut(usize)) {
        self.for_each_row_in_box(lo, hi, 0..self.dims[2], |slots| {
            for &i in &self.indices[slots] {
                f(i as usize);
            }
        });
    }

    /// Calls `f(slots)` for every row of cells (fixed y and z cells, a run of x cells) that
    /// overlaps the box [lo, hi] and lies in the z-cell planes `planes`. `slots` is a range
    /// of positions in [`CellList::slots`]: the points are stored by cell, x fastest, z slowest,
    /// so the points of consecutive z planes occupy consecutive slots.
    #[inline]
    pub fn for_each_row_in_box(
        &self,
        lo: Vec3,
        hi: Vec3,
        planes: std::ops::Range<usize>,
        mut f: impl FnMut(std::ops::Range<usize>),
    ) {
        if self.indices.is_empty() || planes.start >= planes.end {
            return;
        }
        let range = |a: usize| -> Option<(usize, usize)> {
            let l = cell_floor((lo[a] - self.origin[a]) * self.inv_cell);
            let h = cell_floor((hi[a] - self.origin[a]) * self.inv_cell);
            let top = (self.dims[a] - 1) as f64;
            if h < 0.0 || l > top || l.is_nan() || h.is_nan() {
                return None;
            }
            Some((l.max(0.0) as usize, h.min(top) as usize))
        };
        let (Some((x0, x1)), Some((y0, y1)), Some((z0, z1))) = (range(0), range(1), range(2)) else {
            return;
        };
        let (z0, z1) = (z0.max(planes.start), z1.min(planes.end - 1));
        for iz in z0..=z1 {
            for iy in y0..=y1 {
                let row = (iz * self.dims[1] + iy) * self.dims[0];
                let start = self.cell_start[row + x0] as usize;
                let end = self.cell_start[row + x1 + 1] as usize;
                if start < end {
                    f(start..end);
                }
            }
        }
    }

    /// Number of cells along x, y, z.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The point index stored in each slot (points ordered by cell).
    pub fn slots(&self) -> &[u32] {
        &self.indices
    }

    /// The slots of the points in the z-cell planes `planes`.
    pub fn plane_slots(&self, planes: std::ops::Range<usize>) -> std::ops::Range<usize> {
        if self.indices.is_empty() {
            return 0..0;
        }
        let plane = self.dims[0] * self.dims[1];
        let end = planes.end.min(self.dims[2]);
        let start = planes.start.min(end);
        self.cell_start[start * plane] as usize..self.cell_start[end * plane] as usize
    }
}

/// ⌊v⌋ for the cell ranges of a box query, without a libm call (baseline x86-64 has no
/// rounding instruction): exact for 0 ≤ v < 2⁶⁴, −1 for every v < 0 (a query only needs to
/// know that it starts below the first cell or ends before it), NaN for NaN.
#[inline]
fn cell_floor(v: f64) -> f64 {
    if v >= 0.0 {
        (v as u64) as f64
    } else if v < 0.0 {
        -1.0
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every point inside a query box is reported (the list may report more, never fewer).
    #[test]
    fn box_query_finds_every_point_inside() {
        let mut pts = Vec::new();
        let mut s = 12345u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            pts.push(Vec3::new(rnd() * 10.0, rnd() * 7.0 - 3.0, rnd() * 4.0));
        }
        let cl = CellList::new(&pts, 0.7);
        for q in 0..50 {
            let c = Vec3::new(rnd() * 12.0 - 1.0, rnd() * 9.0 - 4.0, rnd() * 6.0 - 1.0);
            let r = 0.3 + q as f64 * 0.05;
            let (lo, hi) = (c - Vec3::splat(r), c + Vec3::splat(r));
            let mut found = vec![false; pts.len()];
            cl.for_each_in_box(lo, hi, |i| found[i] = true);
            for (i, p) in pts.iter().enumerate() {
                if p.cmpge(lo).all() && p.cmple(hi).all() {
                    assert!(found[i], "point {i} missed");
                }
            }
        }
    }
}
