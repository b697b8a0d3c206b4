//! A uniform cell grid over the particles' bounding box, filled by a counting sort.
//!
//! Cells are numbered c = (iz n_y + iy) n_x + ix. Sorting the particles by cell gives both
//! the spatial re-sort (memory locality) and contiguous cell ranges. The 13 "forward" cells of
//! the half stencil have larger numbers than the cell itself, so a particle's forward
//! neighbours all have larger sorted indices: the half list holds each pair once, as (i, j)
//! with i < j.
//!
//! Along a periodic axis the grid spans the periodic length exactly (cells of L/n ≥ the
//! cutoff) and neighbouring cells wrap around ([`CellGrid::periodic_neighbors`]); the forward
//! stencil's ordering argument then fails across the seam, so the rebuild visits the whole
//! stencil and keeps j > i.

use grainfield_core::{Real, Vec3};

use crate::periodic::PeriodicBox;

/// The grid and the sorted cell ranges.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    /// Lower corner.
    pub lo: Vec3,
    /// Cell edge lengths (each ≥ the cutoff).
    pub cell: Vec3,
    /// Cells per axis.
    pub dims: [usize; 3],
    /// Sorted particle range of cell c: `start[c]..start[c + 1]`.
    pub start: Vec<u32>,
    /// Cell of each sorted particle.
    pub cell_of: Vec<u32>,
    /// Periodic flag per axis (from the last sort).
    pub periodic: [bool; 3],
}

/// Offsets (dx, dy, dz) of the 13 forward cells of the half stencil.
pub const FORWARD: [[i32; 3]; 13] = [
    [1, 0, 0],
    [-1, 1, 0],
    [0, 1, 0],
    [1, 1, 0],
    [-1, -1, 1],
    [0, -1, 1],
    [1, -1, 1],
    [-1, 0, 1],
    [0, 0, 1],
    [1, 0, 1],
    [-1, 1, 1],
    [0, 1, 1],
    [1, 1, 1],
];

impl CellGrid {
    /// Sets up the grid over `positions[k]` for k in `members` with cells of at least `cutoff`
    /// (the number of cells is capped near 4 per particle), and returns the sorted order
    /// (new index → member) in `order`. Along the periodic axes of `periodic` the grid spans
    /// the box (the members' centres must be wrapped into it).
    pub fn sort(
        &mut self,
        positions: &[Vec3],
        members: &[u32],
        cutoff: Real,
        periodic: Option<&PeriodicBox>,
        order: &mut Vec<u32>,
    ) {
        order.clear();
        let n = members.len();
        let (mut lo, mut hi) = (Vec3::splat(Real::INFINITY), Vec3::splat(Real::NEG_INFINITY));
        for &m in members {
            let x = positions[m as usize];
            lo = lo.min(x);
            hi = hi.max(x);
        }
        if n == 0 {
            lo = Vec3::ZERO;
            hi = Vec3::ZERO;
        }
        self.periodic = [false; 3];
        if let Some(b) = periodic {
            for a in 0..3 {
                if b.periodic[a] {
                    lo[a] = b.lo[a];
                    hi[a] = b.hi[a];
                    self.periodic[a] = true;
                }
            }
        }
        let extent = (hi - lo).max(Vec3::splat(1e-9));
        let mut h = cutoff.max(1e-9);
        let max_cells = (4 * n).max(64) as Real;
        let count = |h: Real| {
            let d = (extent / h).floor().max(Vec3::ONE);
            (d, d.x * d.y * d.z)
        };
        while count(h).1 > max_cells {
            h *= 1.26;
        }
        let d = count(h).0;
        self.dims = [d.x as usize, d.y as usize, d.z as usize];
        self.lo = lo;
        self.cell = extent / d;
        let ncell = self.dims[0] * self.dims[1] * self.dims[2];
        self.start.clear();
        self.start.resize(ncell + 1, 0);
        // Cell of each member, then counting sort (stable).
        let inv = Vec3::ONE / self.cell;
        let mut cells: Vec<u32> = Vec::with_capacity(n);
        for &m in members {
            let c = self.cell_index(positions[m as usize], inv);
            cells.push(c);
            self.start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            self.start[c + 1] += self.start[c];
        }
        order.resize(n, 0);
        let mut fill = self.start.clone();
        self.cell_of.clear();
        self.cell_of.resize(n, 0);
        for (k, &m) in members.iter().enumerate() {
            let c = cells[k] as usize;
            let slot = fill[c] as usize;
            order[slot] = m;
            self.cell_of[slot] = c as u32;
            fill[c] += 1;
        }
    }

    #[inline]
    fn cell_index(&self, x: Vec3, inv: Vec3) -> u32 {
        let r = (x - self.lo) * inv;
        let ix = (r.x as isize).clamp(0, self.dims[0] as isize - 1) as usize;
        let iy = (r.y as isize).clamp(0, self.dims[1] as isize - 1) as usize;
        let iz = (r.z as isize).clamp(0, self.dims[2] as isize - 1) as usize;
        ((iz * self.dims[1] + iy) * self.dims[0] + ix) as u32
    }

    /// (ix, iy, iz) of cell `c`.
    #[inline]
    pub fn coords(&self, c: u32) -> [i32; 3] {
        let c = c as usize;
        let ix = c % self.dims[0];
        let iy = (c / self.dims[0]) % self.dims[1];
        let iz = c / (self.dims[0] * self.dims[1]);
        [ix as i32, iy as i32, iz as i32]
    }

    /// The distinct cells whose coordinates differ from `q` by at most 1 per axis, wrapping
    /// around periodic axes (`q`'s own cell included), into `out` (cleared first), sorted.
    pub fn periodic_neighbors(&self, q: [i32; 3], out: &mut Vec<usize>) {
        out.clear();
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let mut c = [q[0] + dx, q[1] + dy, q[2] + dz];
                    for (a, v) in c.iter_mut().enumerate() {
                        let n = self.dims[a] as i32;
                        if self.periodic[a] {
                            *v = v.rem_euclid(n);
                        }
                    }
                    if let Some(cc) = self.cell_at(c) {
                        out.push(cc);
                    }
                }
            }
        }
        out.sort_unstable();
        out.dedup();
    }

    /// The cell at integer coordinates, if inside the grid.
    #[inline]
    pub fn cell_at(&self, q: [i32; 3]) -> Option<usize> {
        for (a, &v) in q.iter().enumerate() {
            if v < 0 || v >= self.dims[a] as i32 {
                return None;
            }
        }
        Some((q[2] as usize * self.dims[1] + q[1] as usize) * self.dims[0] + q[0] as usize)
    }
}
