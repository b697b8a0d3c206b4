//! Neighbour search: cell lists with a Verlet skin.
//!
//! At a rebuild the particles not removed are sorted by cell ([`cell_grid::CellGrid`]) — the
//! spatial re-sort that keeps neighbours close in memory — and the half list is built: row i
//! holds every j > i with |r_j − r_i| < R_i + R_j + skin. Each entry carries its tangential
//! history δ_t, carried over from the previous list by particle ids
//! ([`crate::contact::tangential`]). A second, per-particle list holds the active walls within
//! R_i + skin of each particle, with their histories.
//!
//! The list stays valid while no particle has moved more than half the skin since the rebuild;
//! the integrator measures that, and the pipeline rebuilds only then (or when a wall switches
//! on or off, or particles were removed and the list must be compacted).
//!
//! In a periodic box ([`crate::periodic`]) distances are minimum images and the cells wrap
//! around the periodic axes; a pair across the seam is listed once, in the row of its smaller
//! sorted index, like any other. Such a row's reach j − i can be up to about two layers of
//! cells (y) instead of one, which only makes the pair loop's chunks larger.

pub mod cell_grid;

use grainfield_core::wall::WallShape;
use grainfield_core::{Real, Vec3};
use rayon::prelude::*;

use crate::contact::tangential::find_pair_history;
use crate::particles::{ParticleSet, PermuteScratch};
use crate::periodic::{MinimumImage, PeriodicBox};
use crate::wall::Wall;
use cell_grid::{CellGrid, FORWARD};

/// The half pair list, the wall candidate list and their histories (CSR layout).
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    /// Verlet skin (reduced units of length; typical 0.1–0.3 d).
    pub skin: Real,
    /// Row starts of the pair list (len = particles + 1).
    pub(crate) start: Vec<u32>,
    /// Neighbour j of each entry (j > row i).
    pub(crate) nbr: Vec<u32>,
    /// Row i of each entry (derived from `start` by [`Self::update_derived`]).
    pub(crate) row: Vec<u32>,
    /// δ_t of each entry, of i relative to j.
    pub(crate) history: Vec<Vec3>,
    /// The largest j − i of the pair list (the reach of a row's writes).
    pub(crate) max_forward: usize,
    /// Row starts of the wall candidate list.
    pub(crate) wall_start: Vec<u32>,
    /// Wall index of each candidate.
    pub(crate) wall_index: Vec<u32>,
    /// δ_t of each wall candidate.
    pub(crate) wall_history: Vec<Vec3>,
    /// Number of rebuilds so far.
    pub builds: u64,
    grid: CellGrid,
    prev_start: Vec<u32>,
    prev_nbr: Vec<u32>,
    prev_history: Vec<Vec3>,
    prev_wall_start: Vec<u32>,
    prev_wall_index: Vec<u32>,
    prev_wall_history: Vec<Vec3>,
    order: Vec<u32>,
    members: Vec<u32>,
    scratch: PermuteScratch,
}

/// Rows per parallel chunk of the rebuild.
const REBUILD_CHUNK: usize = 2048;

impl NeighborList {
    /// An empty list with the given skin.
    pub fn new(skin: Real) -> Self {
        NeighborList {
            skin,
            ..Default::default()
        }
    }

    /// Number of pair entries (pairs within the cutoff, in contact or not).
    pub fn pair_entries(&self) -> usize {
        self.nbr.len()
    }

    /// The largest j − i of the pair list: the reach of a row's writes, which sets the chunk
    /// size of the parallel pair loop.
    pub fn max_forward(&self) -> usize {
        self.max_forward
    }

    /// Number of wall candidate entries.
    pub fn wall_entries(&self) -> usize {
        self.wall_index.len()
    }

    /// Row i of the pair list: entry range.
    #[inline]
    pub(crate) fn row(&self, i: usize) -> std::ops::Range<usize> {
        self.start[i] as usize..self.start[i + 1] as usize
    }

    /// Recomputes what derives from the CSR rows: the row of each entry and the largest
    /// j − i of the list.
    pub(crate) fn update_derived(&mut self) {
        let n = self.start.len().saturating_sub(1);
        self.row.clear();
        self.row.resize(self.nbr.len(), 0);
        for i in 0..n {
            self.row[self.start[i] as usize..self.start[i + 1] as usize].fill(i as u32);
        }
        self.max_forward = (0..n)
            .map(|i| {
                let r = self.row(i);
                if r.is_empty() {
                    0
                } else {
                    // Entries of a row are not sorted; take the largest.
                    self.nbr[r].iter().map(|&j| j as usize - i).max().unwrap_or(0)
                }
            })
            .max()
            .unwrap_or(0);
    }

    /// Re-sorts `particles` (dropping removed ones), rebuilds both lists and carries the
    /// histories over. `active[w]` says which walls exist now. With `periodic` the centres
    /// of the particles not removed must lie in its box along its periodic axes.
    pub fn rebuild(
        &mut self,
        particles: &mut ParticleSet,
        walls: &[Wall],
        active: &[bool],
        periodic: Option<&PeriodicBox>,
        parallel: bool,
    ) {
        let periodic = periodic.filter(|b| b.any_periodic());
        self.builds += 1;
        // 1. Spatial sort of the particles that remain.
        self.members.clear();
        self.members
            .extend((0..particles.len() as u32).filter(|&k| !particles.removed[k as usize]));
        let cutoff = 2.0 * particles.max_radius() + self.skin;
        self.grid
            .sort(&particles.position, &self.members, cutoff, periodic, &mut self.order);
        particles.permute(&self.order, &mut self.scratch);
        let n = particles.len();

        // 2. Keep the old lists (indexed by old particle indices) for the history transfer.
        std::mem::swap(&mut self.start, &mut self.prev_start);
        std::mem::swap(&mut self.nbr, &mut self.prev_nbr);
        std::mem::swap(&mut self.history, &mut self.prev_history);
        std::mem::swap(&mut self.wall_start, &mut self.prev_wall_start);
        std::mem::swap(&mut self.wall_index, &mut self.prev_wall_index);
        std::mem::swap(&mut self.wall_history, &mut self.prev_wall_history);

        // 3. Pair rows and wall rows, chunk by chunk (identical serial and parallel).
        let skin = self.skin;
        let candidates: Vec<(u32, WallShape)> = walls
            .iter()
            .enumerate()
            .filter(|(w, _)| active[*w])
            .map(|(w, wall)| (w as u32, wall.candidate_shape(skin)))
            .collect();
        let ctx = BuildContext {
            grid: &self.grid,
            particles,
            skin,
            order: &self.order,
            prev_start: &self.prev_start,
            prev_nbr: &self.prev_nbr,
            prev_history: &self.prev_history,
            prev_wall_start: &self.prev_wall_start,
            prev_wall_index: &self.prev_wall_index,
            prev_wall_history: &self.prev_wall_history,
            walls: &candidates,
            image: periodic.map(MinimumImage::new),
        };
        let ranges: Vec<std::ops::Range<usize>> = (0..n)
            .step_by(REBUILD_CHUNK)
            .map(|s| s..(s + REBUILD_CHUNK).min(n))
            .collect();
        let chunks: Vec<RowChunk> = if parallel {
            ranges.into_par_iter().map(|r| ctx.build_rows(r)).collect()
        } else {
            ranges.into_iter().map(|r| ctx.build_rows(r)).collect()
        };
        self.start.clear();
        self.nbr.clear();
        self.history.clear();
        self.wall_start.clear();
        self.wall_index.clear();
        self.wall_history.clear();
        self.start.push(0);
        self.wall_start.push(0);
        for c in &chunks {
            let base = self.nbr.len() as u32;
            self.start.extend(c.row_end.iter().map(|&e| base + e));
            self.nbr.extend_from_slice(&c.nbr);
            self.history.extend_from_slice(&c.history);
            let wbase = self.wall_index.len() as u32;
            self.wall_start.extend(c.wall_row_end.iter().map(|&e| wbase + e));
            self.wall_index.extend_from_slice(&c.wall_index);
            self.wall_history.extend_from_slice(&c.wall_history);
        }

        // 4. The row of each entry and the reach of the rows (for the chunked force loop).
        self.update_derived();

        // 5. Reference positions for the half-skin criterion.
        particles.position_at_rebuild.copy_from_slice(&particles.position);
    }
}

/// What one chunk of rows produced.
struct RowChunk {
    row_end: Vec<u32>,
    nbr: Vec<u32>,
    history: Vec<Vec3>,
    wall_row_end: Vec<u32>,
    wall_index: Vec<u32>,
    wall_history: Vec<Vec3>,
}

struct BuildContext<'a> {
    grid: &'a CellGrid,
    particles: &'a ParticleSet,
    skin: Real,
    order: &'a [u32],
    prev_start: &'a [u32],
    prev_nbr: &'a [u32],
    prev_history: &'a [Vec3],
    prev_wall_start: &'a [u32],
    prev_wall_index: &'a [u32],
    prev_wall_history: &'a [Vec3],
    walls: &'a [(u32, WallShape)],
    /// The minimum image, in a periodic box.
    image: Option<MinimumImage>,
}

impl BuildContext<'_> {
    fn build_rows(&self, rows: std::ops::Range<usize>) -> RowChunk {
        let p = self.particles;
        let g = self.grid;
        let mut out = RowChunk {
            row_end: Vec::with_capacity(rows.len()),
            nbr: Vec::with_capacity(rows.len() * 8),
            history: Vec::with_capacity(rows.len() * 8),
            wall_row_end: Vec::with_capacity(rows.len()),
            wall_index: Vec::new(),
            wall_history: Vec::new(),
        };
        let mut cells = Vec::with_capacity(27);
        for i in rows {
            let xi = p.position[i];
            let ri = p.radius[i] + self.skin;
            let oi = self.order[i];
            let c = g.cell_of[i];
            match self.image {
                None => {
                    let visit = |js: std::ops::Range<usize>, out: &mut RowChunk| {
                        for j in js {
                            let cut = ri + p.radius[j];
                            if (p.position[j] - xi).length_squared() < cut * cut {
                                out.nbr.push(j as u32);
                                let h = find_pair_history(
                                    self.prev_start,
                                    self.prev_nbr,
                                    self.prev_history,
                                    oi,
                                    self.order[j],
                                );
                                out.history.push(h);
                            }
                        }
                    };
                    visit(i + 1..g.start[c as usize + 1] as usize, &mut out);
                    let q = g.coords(c);
                    for off in FORWARD {
                        if let Some(cc) = g.cell_at([q[0] + off[0], q[1] + off[1], q[2] + off[2]]) {
                            visit(g.start[cc] as usize..g.start[cc + 1] as usize, &mut out);
                        }
                    }
                }
                Some(image) => {
                    // The whole stencil (wrapping), keeping j > i: across the seam the forward
                    // cells do not hold the larger indices.
                    g.periodic_neighbors(g.coords(c), &mut cells);
                    for &cc in &cells {
                        let js = (g.start[cc] as usize).max(i + 1)..g.start[cc + 1] as usize;
                        for j in js {
                            let cut = ri + p.radius[j];
                            if image.apply(p.position[j] - xi).length_squared() < cut * cut {
                                out.nbr.push(j as u32);
                                let h = find_pair_history(
                                    self.prev_start,
                                    self.prev_nbr,
                                    self.prev_history,
                                    oi,
                                    self.order[j],
                                );
                                out.history.push(h);
                            }
                        }
                    }
                }
            }
            out.row_end.push(out.nbr.len() as u32);

            // Wall candidates.
            for (w, shape) in self.walls {
                if shape.contact(xi, ri).is_some() {
                    out.wall_index.push(*w);
                    out.wall_history.push(self.prev_wall_history(oi, *w));
                }
            }
            out.wall_row_end.push(out.wall_index.len() as u32);
        }
        out
    }

    fn prev_wall_history(&self, old: u32, wall: u32) -> Vec3 {
        let o = old as usize;
        if o + 1 >= self.prev_wall_start.len() {
            return Vec3::ZERO;
        }
        let (s, e) = (self.prev_wall_start[o] as usize, self.prev_wall_start[o + 1] as usize);
        (s..e)
            .find(|&k| self.prev_wall_index[k] == wall)
            .map_or(Vec3::ZERO, |k| self.prev_wall_history[k])
    }
}
