//! Item-major traversal for point probes: each particle, contact and wall contact visits the
//! samples within its reach, instead of each sample searching for its items.
//!
//! The samples of every probe are binned once, when the averager is built, into a cell list
//! ([`SampleIndex`]) whose slowest axis is the probe set's longest one. Its cell planes are cut
//! into *slabs* (one for a serial run, four per thread for a parallel one); a slab owns the
//! samples of its planes, which are contiguous in the cell list's slot order. Each slab
//! collects the items that can reach it from the frame's own cell lists, and for each item
//! walks the rows of sample cells inside the item's bounding box (the support ball of a
//! particle, the capsule of a contact segment or a clipped wall ray), applies the exact
//! distance test and adds the item's terms (`terms.rs`) with the frame's time weight folded
//! in. Slabs write disjoint slots, so they run in parallel. Items are visited in the order of
//! the frame's cell list whatever the query box, so a sample receives its terms in the same
//! order whichever slab it falls in: the results do not depend on the slab count, and the
//! serial and parallel paths agree bit for bit. Against the probe-major traversal only the
//! order of the sums differs (round-off; tested in `tests/walls.rs`).
//!
//! Pass 1 (densities) runs over all slabs, the probes' u and ω follow, then pass 2, and when
//! asked the balance residuals (the same terms as the probe-major traversal, `gather.rs`);
//! the rows of field values come last. Within a run (`run.rs`), pass 1 may be done frame by
//! frame as the frames arrive ([`Pass1`]), so that it overlaps the reading of the next ones.

use super::candidates::Candidates;
use super::prepare::{PreparedFrame, Weighted};
use super::{terms, Averager};
use crate::boundary::ParticleEntries;
use crate::boundary::Treatment;
use crate::field::derived::DerivedSums;
use crate::field::slots::{DensityLayout, DensitySlots, DensitySlotsMut, FluxSlots, FluxSlotsMut, FluxTarget};
use crate::field::sums::{field_row, BalanceSums, DensitySums, FluxSums};
use crate::neighbor::CellList;
use crate::probe::footprint::Footprint;
use crate::probe::ProbeSet;
use grainfield_core::math::rotate_vector_back;
use grainfield_core::Vec3;
use rayon::prelude::*;
use std::borrow::Cow;
use std::ops::Range;

/// One slab: a run of z-cell planes of the sample index and the slots of its samples.
#[derive(Clone, Debug)]
struct Slab {
    planes: Range<usize>,
    slots: Range<usize>,
    /// Extent of its samples along the slab axis (original coordinates).
    lo: f64,
    hi: f64,
}

/// The samples of a probe set, binned for the item-major traversal.
#[derive(Clone, Debug)]
pub(super) struct SampleIndex {
    /// Axis order of the cell list: original axis `perm[k]` is the list's axis k; the slab
    /// axis `perm[2]` is the longest extent.
    perm: [usize; 3],
    cells: CellList,
    /// Sample positions by slot (original coordinates).
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    /// Slot of each sample (samples numbered probe by probe).
    slot_of: Vec<u32>,
    slabs: Vec<Slab>,
}

impl SampleIndex {
    /// Bins the samples of `probes` with cells of about a third of the support radius `c`
    /// into slabs for a `parallel` or serial run; `None` when some sample cannot be binned (a
    /// non-finite point: the probe-major path then handles it).
    pub(super) fn new(probes: &ProbeSet, c: f64, parallel: bool) -> Option<Self> {
        // Enough slabs for the threads to balance; one when serial (fewer slabs visit each
        // item fewer times; the results do not depend on the count).
        let slabs = if parallel { 4 * rayon::current_num_threads() } else { 1 };
        let points: Vec<Vec3> = (0..probes.len())
            .flat_map(|p| probes.samples(p).iter().map(|s| s.point))
            .collect();
        let (mut lo, mut hi) = (Vec3::splat(f64::INFINITY), Vec3::splat(f64::NEG_INFINITY));
        for p in &points {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        let ext = hi - lo;
        let slab_axis = (0..3).fold(2, |best, a| if ext[a] > ext[best] { a } else { best });
        let mut perm = [0, 1, 2];
        perm.swap(slab_axis, 2);
        let permuted: Vec<Vec3> = points.iter().map(|p| permute(*p, perm)).collect();
        let cells = CellList::new(&permuted, c / 3.0);
        let slots = cells.slots();
        if slots.len() != points.len() {
            return None;
        }
        let mut slot_of = vec![0u32; points.len()];
        for (slot, &s) in slots.iter().enumerate() {
            slot_of[s as usize] = slot as u32;
        }
        let pick = |a: usize| slots.iter().map(|&s| points[s as usize][a]).collect::<Vec<f64>>();
        let (x, y, z) = (pick(0), pick(1), pick(2));
        let planes = cells.dims()[2];
        let per_slab = planes.div_ceil(slabs.max(1)).max(1);
        let slabs = (0..planes)
            .step_by(per_slab)
            .map(|start| {
                let planes = start..(start + per_slab).min(planes);
                let slots = cells.plane_slots(planes.clone());
                let along = [&x, &y, &z][slab_axis];
                let (lo, hi) = along[slots.clone()]
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(*v), h.max(*v)));
                Slab { planes, slots, lo, hi }
            })
            .filter(|s| !s.slots.is_empty())
            .collect();
        Some(SampleIndex {
            perm,
            cells,
            x,
            y,
            z,
            slot_of,
            slabs,
        })
    }

    /// Position of the sample in `slot`.
    #[inline]
    fn point(&self, slot: usize) -> Vec3 {
        Vec3::new(self.x[slot], self.y[slot], self.z[slot])
    }

    /// The query box of a frame's item cell list for items within `reach` of the slab.
    fn item_box(&self, slab: &Slab, reach: f64) -> (Vec3, Vec3) {
        let axis = self.perm[2];
        let mut lo = Vec3::splat(f64::NEG_INFINITY);
        let mut hi = Vec3::splat(f64::INFINITY);
        lo[axis] = slab.lo - reach;
        hi[axis] = slab.hi + reach;
        (lo, hi)
    }

    /// Calls `f(slot)` for the slab's samples whose cells overlap the box [lo, hi].
    #[inline]
    fn for_each_slot(&self, slab: &Slab, lo: Vec3, hi: Vec3, mut f: impl FnMut(usize)) {
        self.for_each_run(slab, lo, hi, |slots| slots.for_each(&mut f));
    }

    /// Calls `f(slots)` for the runs of consecutive slots (cell rows) that hold the slab's
    /// samples whose cells overlap the box [lo, hi].
    #[inline]
    fn for_each_run(&self, slab: &Slab, lo: Vec3, hi: Vec3, f: impl FnMut(Range<usize>)) {
        let (plo, phi) = (permute(lo, self.perm), permute(hi, self.perm));
        self.cells.for_each_row_in_box(plo, phi, slab.planes.clone(), f);
    }

    /// The runs of [`SampleIndex::for_each_run`] as (start, end) pairs into `runs` (emptied
    /// first); returns how many samples they hold.
    #[inline]
    fn runs_in_box(&self, slab: &Slab, lo: Vec3, hi: Vec3, runs: &mut Vec<(usize, usize)>) -> usize {
        runs.clear();
        let mut total = 0;
        self.for_each_run(slab, lo, hi, |r| {
            total += r.len();
            runs.push((r.start, r.end));
        });
        total
    }
}

#[inline]
fn permute(v: Vec3, perm: [usize; 3]) -> Vec3 {
    Vec3::new(v[perm[0]], v[perm[1]], v[perm[2]])
}

/// Squared distance from the origin to the segment a + t n̂, t ∈ [0, len].
#[inline]
fn segment_distance2(a: Vec3, n: Vec3, len: f64) -> f64 {
    let t = (-a.dot(n)).clamp(0.0, len);
    (a + t * n).length_squared()
}

/// A run of consecutive slots that [`Averager::per_slab_into`] cuts into the slabs' parts:
/// one array of sums, or the pass-2 arrays of [`FluxSlots`] together.
trait SlotRun: Sized + Send {
    /// The slots before `mid` and those from it.
    fn split_run(self, mid: usize) -> (Self, Self);
}

impl<T: Send> SlotRun for &mut [T] {
    fn split_run(self, mid: usize) -> (Self, Self) {
        self.split_at_mut(mid)
    }
}

impl SlotRun for FluxSlotsMut<'_> {
    fn split_run(self, mid: usize) -> (Self, Self) {
        self.split_at(mid)
    }
}

impl SlotRun for DensitySlotsMut<'_> {
    fn split_run(self, mid: usize) -> (Self, Self) {
        self.split_at(mid)
    }
}

/// The sums of one window by slot (Cartesian), from which its rows are made: they hold
/// nothing of the window's frames.
pub(super) struct SlotSums<'p> {
    /// The number of each probe's first sample.
    first_sample: Vec<usize>,
    /// Pass 1 by slot (the frame-by-frame [`Pass1`]'s, or the window's own), and the factor
    /// its probe sums take.
    dens: Cow<'p, DensitySlots>,
    scale: f64,
    /// Pass 2 by slot (`None` when no field needs it).
    flux: Option<FluxSlots>,
    /// The balance residual and gradient sums per probe, when asked.
    balance: Option<Vec<BalanceSums>>,
    gradients: Option<Vec<DerivedSums>>,
    /// The material density for φ.
    rho_p: Option<f64>,
}

/// Pass 1 done frame by frame as the frames arrive (`Averager::run`), so that it overlaps the
/// reading of the next frames: per slot Σ_k f_k (the frame's terms), with f_k = f(s_k − t)
/// the time kernel's value, not yet divided by F = Σ_k f_k. The renormalised weights are
/// w_k = f_k / F, so pass 1 with these sums and a factor 1/F is the window's pass 1; it is
/// used only when the frames it holds, with their f_k, are exactly those the window's weights
/// give a weight to (checked in `run.rs`).
pub(super) struct Pass1 {
    /// Output time.
    pub t: f64,
    /// Unnormalised pass-1 sums by slot.
    pub sums: DensitySlots,
    /// (frame time, f_k) of the frames added, in order (f_k ≠ 0).
    pub added: Vec<(f64, f64)>,
    /// Σ f_k in that order.
    pub total: f64,
}

impl Pass1 {
    /// Zeroed sums at output time `t` of the pass-1 sums `layout` names.
    pub fn new(index: &SampleIndex, t: f64, layout: DensityLayout) -> Self {
        Pass1 {
            t,
            sums: DensitySlots::zeroed(layout, index.x.len()),
            added: Vec::new(),
            total: 0.0,
        }
    }
}

impl Averager {
    /// Adds frame `pf` to the frame-by-frame pass 1 `acc` (nothing when its time weight at
    /// `acc.t` is 0).
    pub(super) fn pass1_add_frame(&self, index: &SampleIndex, acc: &mut Pass1, pf: &PreparedFrame) {
        let f = self.time.value(pf.frame.time - acc.t);
        if f == 0.0 {
            return;
        }
        let one: [Weighted; 1] = [(pf, f, 0.0)];
        self.per_slab_into(index, acc.sums.as_mut(), |slab, mut part| {
            self.density_slab(index, slab, &one, &mut part)
        });
        acc.added.push((pf.frame.time, f));
        acc.total += f;
    }

    /// The window's sums by slot, item-major: both passes and, when asked, the balance
    /// residuals and the gradient sums. `pass1`: pass 1 already done frame by frame (its
    /// frames checked by the caller); `at_particle`: the pass-1 fields at each particle when
    /// fluctuations are taken there. The rows follow from them alone
    /// ([`Averager::scatter_rows`]), so the window's frames may go first.
    pub(super) fn scatter_sums_of_window<'p>(
        &self,
        index: &SampleIndex,
        window: &[Weighted],
        at_particle: Option<&[Vec<(Vec3, Vec3)>]>,
        pass1: Option<&'p Pass1>,
        rho_p: Option<f64>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> SlotSums<'p> {
        let first_sample = self.first_samples();
        let (dens, scale, flux) = self.scatter_sums(index, window, at_particle, pass1, &first_sample, progress);
        // Sums no field asks for are one zero each, not one per probe.
        let balance = self.needs.balance.then(|| self.scatter_balance(index, window));
        let gradients = self.needs.gradients.then(|| self.scatter_gradients(index, window));
        SlotSums {
            first_sample,
            dens,
            scale,
            flux,
            balance,
            gradients,
            rho_p,
        }
    }

    /// One row of field values per probe from the window's sums, each extending
    /// `row_start(p)`.
    pub(super) fn scatter_rows(
        &self,
        index: &SampleIndex,
        sums: SlotSums,
        row_start: &(dyn Fn(usize) -> Vec<f64> + Sync),
    ) -> Vec<Vec<f64>> {
        let n = self.probes.len();
        let (no_bal, no_grad) = (BalanceSums::default(), DerivedSums::default());
        // Each probe's sums are formed from the slots as its row is made, not held for every
        // probe at once (its densities a second time, by the same arithmetic as for its means).
        let zero = FluxSums::default();
        let first_sample = &sums.first_sample;
        let row = |p: usize| {
            let dens = self.probe_density(index, &sums.dens, sums.scale, p, first_sample[p]);
            let flux = match &sums.flux {
                Some(slots) => {
                    let mut f = FluxSums::default();
                    for (j, s) in self.probes.samples(p).iter().enumerate() {
                        let mut fs = slots.sums(index.slot_of[first_sample[p] + j] as usize);
                        fs.rotate(&s.rotation);
                        f.add_scaled(&fs, s.weight);
                    }
                    f
                }
                None => zero,
            };
            let bal = sums.balance.as_ref().map_or(&no_bal, |b| &b[p]);
            let grad = sums.gradients.as_ref().map_or(&no_grad, |g| &g[p]);
            field_row(row_start(p), &self.options.fields, &dens, &flux, bal, grad, sums.rho_p)
        };
        if self.options.parallel {
            (0..n).into_par_iter().map(row).collect()
        } else {
            (0..n).map(row).collect()
        }
    }

    /// The number of probe p's first sample, for every p (samples numbered probe by probe).
    fn first_samples(&self) -> Vec<usize> {
        (0..self.probes.len())
            .scan(0, |next, p| {
                let first = *next;
                *next += self.probes.samples(p).len();
                Some(first)
            })
            .collect()
    }

    /// Probe p's pass-1 sums in its basis: its samples' slots (`first`: its first sample's
    /// number) rotated and summed with their weights times `scale`.
    #[inline]
    fn probe_density(
        &self,
        index: &SampleIndex,
        dens_slots: &DensitySlots,
        scale: f64,
        p: usize,
        first: usize,
    ) -> DensitySums {
        let mut d = DensitySums::default();
        for (j, s) in self.probes.samples(p).iter().enumerate() {
            let mut ds = dens_slots.sums(index.slot_of[first + j] as usize);
            ds.rotate(&s.rotation);
            d.add_scaled(&ds, s.weight * scale);
        }
        d
    }

    /// Both passes, item-major: the pass-1 sums by slot (Cartesian) with the factor their
    /// probe sums take ([`Averager::probe_density`]), and the pass-2 sums by slot (Cartesian,
    /// only those the fields need; `None` when no field needs pass 2).
    fn scatter_sums<'p>(
        &self,
        index: &SampleIndex,
        window: &[Weighted],
        at_particle: Option<&[Vec<(Vec3, Vec3)>]>,
        pass1: Option<&'p Pass1>,
        first_sample: &[usize],
        progress: &(dyn Fn(usize) + Sync),
    ) -> (Cow<'p, DensitySlots>, f64, Option<FluxSlots>) {
        let n = self.probes.len();
        let passes = usize::from(pass1.is_none()) + usize::from(self.needs.fluxes);
        let total = index.slabs.len() * passes;
        let done = std::sync::atomic::AtomicUsize::new(0);
        let tick = || {
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(n * k / total.max(1));
        };
        // Pass 1, by slot (Cartesian); done frame by frame, its sums are divided by Σ f_k.
        let (dens_slots, scale): (Cow<'p, DensitySlots>, f64) = match pass1 {
            Some(p) => (Cow::Borrowed(&p.sums), 1.0 / p.total),
            None => {
                let mut computed = DensitySlots::zeroed(self.needs.density, index.x.len());
                self.per_slab_into(index, computed.as_mut(), |slab, mut acc| {
                    self.density_slab(index, slab, window, &mut acc);
                    tick();
                });
                (Cow::Owned(computed), 1.0)
            }
        };
        if !self.needs.fluxes {
            return (dens_slots, scale, None);
        }
        // Each sample's means (u, ω) from its probe's densities, back in Cartesian.
        let mut means = vec![(Vec3::ZERO, Vec3::ZERO); index.x.len()];
        for (p, &first) in first_sample.iter().enumerate() {
            let d = self.probe_density(index, &dens_slots, scale, p, first);
            let (u, w) = (d.velocity(), d.spin_velocity());
            for (j, s) in self.probes.samples(p).iter().enumerate() {
                means[index.slot_of[first + j] as usize] =
                    (rotate_vector_back(&s.rotation, u), rotate_vector_back(&s.rotation, w));
            }
        }

        // Pass 2, by slot (Cartesian); rotated and summed per probe as the rows are made.
        let layout = self.needs.flux_layout(self.options.boundary.treatment);
        let mut flux_slots = FluxSlots::zeroed(layout, index.x.len());
        self.per_slab_into(index, flux_slots.as_mut(), |slab, mut acc| {
            self.flux_slab(index, slab, window, &means, at_particle, &mut acc);
            tick();
        });
        (dens_slots, scale, Some(flux_slots))
    }

    /// The balance residual sums of every probe, item-major (in the probe's basis, summed over
    /// its samples with their weights).
    fn scatter_balance(&self, index: &SampleIndex, window: &[Weighted]) -> Vec<BalanceSums> {
        let slots: Vec<BalanceSums> = self.per_slab(index, |slab, acc| self.balance_slab(index, slab, window, acc));
        let mut out = Vec::with_capacity(self.probes.len());
        let mut sample = 0;
        for p in 0..self.probes.len() {
            let mut bal = BalanceSums::default();
            let samples = self.probes.samples(p);
            for (j, s) in samples.iter().enumerate() {
                bal.add_rotated(&slots[index.slot_of[sample + j] as usize], &s.rotation, s.weight);
            }
            sample += samples.len();
            out.push(bal);
        }
        out
    }

    /// The gradient-pass sums of every probe (docs/method.md §13), item-major, in the probe's
    /// basis and summed over its samples with their weights.
    fn scatter_gradients(&self, index: &SampleIndex, window: &[Weighted]) -> Vec<DerivedSums> {
        let c = self.space.support_radius();
        let (c2, reach) = (c * c, Vec3::splat(c));
        let slots: Vec<DerivedSums> = self.per_slab(index, |slab, acc| {
            let base = slab.slots.start;
            let (qlo, qhi) = index.item_box(slab, c);
            let mut runs = Vec::new();
            for (pf, wk, _) in window {
                if *wk == 0.0 {
                    continue;
                }
                let ps = &pf.frame.particles;
                let (entries, cells) = pf.density_entries();
                // Value and gradient from one kernel evaluation per pair (not the batched
                // values of `scatter_entries` and a gradient on top).
                cells.for_each_in_box(qlo, qhi, |e| {
                    let x = entries.position[e];
                    index.runs_in_box(slab, x - reach, x + reach, &mut runs);
                    for s in runs.iter().flat_map(|&(lo, hi)| lo..hi) {
                        let a = x - index.point(s);
                        if a.length_squared() < c2 {
                            let hg = self.space.value_and_gradient(a);
                            terms::add_gradient(&mut acc[s - base], ps, entries, e, hg, *wk);
                        }
                    }
                });
            }
        });
        let mut out = Vec::with_capacity(self.probes.len());
        let mut sample = 0;
        for p in 0..self.probes.len() {
            let mut g = DerivedSums::default();
            let samples = self.probes.samples(p);
            for (j, s) in samples.iter().enumerate() {
                let mut gs = slots[index.slot_of[sample + j] as usize];
                gs.rotate(&s.rotation);
                g.add_scaled(&gs, s.weight);
            }
            sample += samples.len();
            out.push(g);
        }
        out
    }

    /// The balance residual sums for the samples of one slab (Cartesian).
    fn balance_slab(&self, index: &SampleIndex, slab: &Slab, window: &[Weighted], acc: &mut [BalanceSums]) {
        let base = slab.slots.start;
        let treatment = self.options.boundary.treatment;
        let c2 = self.space.support_radius().powi(2);
        for (pf, wk, rk) in window {
            let (wk, rk) = (*wk, *rk);
            let ps = &pf.frame.particles;
            self.scatter_entries(index, slab, &pf.plain, &pf.plain_cells, |s, e, h| {
                let x = pf.plain.position[e] - index.point(s);
                let i = pf.plain.source[e] as usize;
                terms::add_balance_particle(
                    &mut acc[s - base],
                    &self.space,
                    ps,
                    i,
                    x,
                    h,
                    (wk, rk),
                    (self.options.gravity, pf.image_terms(i)),
                );
            });
            if wk == 0.0 {
                continue;
            }
            self.for_each_contact_slot(index, slab, pf, |s, k, a| {
                if segment_distance2(a, pf.branch_unit[k], pf.branch_len[k]) < c2 {
                    terms::add_balance_contact(&mut acc[s - base], &self.space, pf, k, a, pf.branches[k], wk);
                }
            });
            if treatment == Treatment::None {
                continue;
            }
            self.for_each_wall_slot(index, slab, pf, |s, k, a, n, len| {
                if segment_distance2(a, n, len) < c2 {
                    terms::add_balance_wall(&mut acc[s - base], &self.space, pf, k, a, treatment, wk);
                }
            });
        }
    }

    /// Sums by slot: `f(slab, acc)` adds each slab's terms into its part `acc` of the slots
    /// (zeroed first; slabs in parallel when the options say so, the zeroing too).
    fn per_slab<T: Send + Sync + Default + Clone>(
        &self,
        index: &SampleIndex,
        f: impl Fn(&Slab, &mut [T]) + Sync + Send,
    ) -> Vec<T> {
        let total = index.x.len();
        let mut out: Vec<T> = if self.options.parallel {
            (0..total).into_par_iter().map(|_| T::default()).collect()
        } else {
            vec![T::default(); total]
        };
        self.per_slab_into(index, &mut out[..], f);
        out
    }

    /// `f(slab, acc)` on every slab's part `acc` of the slots `out` (in parallel when the
    /// options say so).
    fn per_slab_into<P: SlotRun>(&self, index: &SampleIndex, out: P, f: impl Fn(&Slab, P) + Sync + Send) {
        let mut parts = Vec::with_capacity(index.slabs.len());
        let (mut rest, mut at): (P, usize) = (out, 0);
        for slab in &index.slabs {
            let (_, tail) = rest.split_run(slab.slots.start - at);
            let (mine, tail) = tail.split_run(slab.slots.len());
            parts.push((slab, mine));
            (rest, at) = (tail, slab.slots.end);
        }
        if self.options.parallel {
            parts.into_par_iter().for_each(|(slab, acc)| f(slab, acc));
        } else {
            parts.into_iter().for_each(|(slab, acc)| f(slab, acc));
        }
    }

    /// Calls `f(slot, entry, h)` for every sample of `slab` and entry within the support.
    #[inline]
    fn scatter_entries(
        &self,
        index: &SampleIndex,
        slab: &Slab,
        entries: &ParticleEntries,
        cells: &CellList,
        mut f: impl FnMut(usize, usize, f64),
    ) {
        let c = self.space.support_radius();
        let (qlo, qhi) = index.item_box(slab, c);
        let reach = Vec3::splat(c);
        let (mut runs, mut weights) = (Vec::new(), Vec::new());
        cells.for_each_in_box(qlo, qhi, |e| {
            let x = entries.position[e];
            let total = index.runs_in_box(slab, x - reach, x + reach, &mut runs);
            weights.resize(total, 0.0);
            self.space
                .values_at_runs(x, &runs, &index.x, &index.y, &index.z, &mut weights);
            let slots = runs.iter().flat_map(|&(lo, hi)| lo..hi);
            for (s, &h) in slots.zip(weights.iter()) {
                if h != 0.0 {
                    f(s, e, h);
                }
            }
        });
    }

    /// Pass 1 for the samples of one slab.
    fn density_slab(&self, index: &SampleIndex, slab: &Slab, window: &[Weighted], acc: &mut DensitySlotsMut) {
        let base = slab.slots.start;
        for (pf, wk, _) in window {
            if *wk == 0.0 {
                continue;
            }
            let ps = &pf.frame.particles;
            let (entries, cells) = pf.density_entries();
            self.scatter_entries(index, slab, entries, cells, |s, e, h| {
                terms::add_density(&mut acc.at(s - base), ps, entries, e, wk * h, self.needs.density)
            });
        }
    }

    /// Pass 2 for the samples of one slab; `means` holds each slot's (u, ω), Cartesian.
    fn flux_slab(
        &self,
        index: &SampleIndex,
        slab: &Slab,
        window: &[Weighted],
        means: &[(Vec3, Vec3)],
        at_particle: Option<&[Vec<(Vec3, Vec3)>]>,
        acc: &mut FluxSlotsMut,
    ) {
        let base = slab.slots.start;
        for (k, (pf, wk, _)) in window.iter().enumerate() {
            let wk = *wk;
            if wk == 0.0 {
                continue;
            }
            let ps = &pf.frame.particles;
            let (kinetic_images, kinetic_plain) = self.needs.kinetic_for(pf.imaged.is_some());
            if let (Some((entries, cells)), true) = (&pf.imaged, kinetic_images.any()) {
                self.scatter_entries(index, slab, entries, cells, |s, e, h| {
                    let i = entries.source[e] as usize;
                    let mean = at_particle.map_or(means[s], |fields| fields[k][i]);
                    terms::add_image_fluctuation(&mut acc.at(s - base), ps, entries, e, wk * h, mean, kinetic_images);
                });
            }
            if kinetic_plain.any() {
                self.scatter_entries(index, slab, &pf.plain, &pf.plain_cells, |s, e, h| {
                    let i = pf.plain.source[e] as usize;
                    let mean = at_particle.map_or(means[s], |fields| fields[k][i]);
                    terms::add_particle_flux(&mut acc.at(s - base), ps, i, wk * h, mean, kinetic_plain);
                });
            }
            if self.needs.contact_fluxes() {
                self.scatter_contacts(index, slab, pf, wk, means, acc);
            }
            if self.needs.walls {
                self.scatter_walls(index, slab, pf, wk, means, acc);
            }
        }
    }

    /// Whether T_c is the only contact term of frame `pf` (then the dyad d ⊗ f is formed once
    /// per contact).
    fn contact_stress_only(&self, pf: &PreparedFrame) -> bool {
        let needs = self.needs.contact();
        needs.stress && !needs.torques && !needs.sources && !needs.fabric && !needs.normal && pf.powers.is_none()
    }

    /// Pair-contact part of pass 2 for one slab and frame (time weight `wk`): per contact, the
    /// samples within reach of its segment are gathered densely (`candidates.rs`), then their
    /// weights computed in one batch and their terms added in visiting order.
    fn scatter_contacts(
        &self,
        index: &SampleIndex,
        slab: &Slab,
        pf: &PreparedFrame,
        wk: f64,
        means: &[(Vec3, Vec3)],
        acc: &mut FluxSlotsMut,
    ) {
        let base = slab.slots.start;
        let needs = self.needs.contact();
        let c = self.space.support_radius();
        let (c2, reach) = (c * c, Vec3::splat(c));
        let (qlo, qhi) = index.item_box(slab, c + pf.half_length_max);
        let stress_only = self.contact_stress_only(pf);
        // MercuryCG's cylinder reaches √2 c from the segment (its bounding box stays ±c).
        let search2 = self.mercury.map_or(c2, |m| m.reach() * m.reach());
        let (mut near, mut runs, mut weights) = (Candidates::default(), Vec::new(), Vec::new());
        pf.contact_cells.for_each_in_box(qlo, qhi, |e| {
            let k = pf.contact_source[e] as usize;
            let start = pf.contact_start[e];
            let (n, len) = (pf.branch_unit[k], pf.branch_len[k]);
            let end = start + pf.branches[k];
            index.runs_in_box(slab, start.min(end) - reach, start.max(end) + reach, &mut runs);
            near.near_segment(start, n, len, search2, &runs, &index.x, &index.y, &index.z);
            let m = near.len;
            weights.resize(m, 0.0);
            if let (true, Some(mcg)) = (needs.stress, &self.mercury) {
                let (b, norm) = (pf.branches[k], mcg.normalisation(len));
                for (q, psi) in weights.iter_mut().enumerate() {
                    let r = Vec3::new(near.x[q], near.y[q], near.z[q]);
                    *psi = mcg.weight_with(start - r, b, norm);
                }
            } else if needs.stress {
                self.space
                    .segment_weights_unit(start, n, len, &near.x[..m], &near.y[..m], &near.z[..m], &mut weights);
            } else {
                weights.fill(0.0);
            }
            if stress_only {
                // T_c alone: ψ w_k (d ⊗ f) with d ⊗ f formed once per contact, into T_c's
                // own array (72 bytes a slot, so the accumulator stays in cache).
                let g = terms::contact_dyad(pf, k);
                for (&slot, &psi) in near.slot[..m].iter().zip(weights.iter()) {
                    if psi != 0.0 {
                        terms::add_dyad(acc.at(slot as usize - base).stress_contact(), wk * psi, &g);
                    }
                }
                return;
            }
            for (&slot, &psi) in near.slot[..m].iter().zip(weights.iter()) {
                let s = slot as usize;
                // No separate distance test: both weights are 0 beyond the support.
                let hsum = if needs.sources {
                    let a = start - index.point(s);
                    self.space.value(a) + self.space.value(a + pf.branches[k])
                } else {
                    0.0
                };
                if psi != 0.0 || hsum != 0.0 {
                    terms::add_contact(&mut acc.at(s - base), pf, k, needs, wk * psi, wk * hsum, means[s]);
                }
            }
        });
    }

    /// Wall-contact part of pass 2 for one slab and frame (time weight `wk`).
    fn scatter_walls(
        &self,
        index: &SampleIndex,
        slab: &Slab,
        pf: &PreparedFrame,
        wk: f64,
        means: &[(Vec3, Vec3)],
        acc: &mut FluxSlotsMut,
    ) {
        let base = slab.slots.start;
        let treatment = self.options.boundary.treatment;
        // MercuryCG's weight applies to Weinhart's branch (contact point to centre) only.
        let mercury = self.mercury.filter(|_| treatment == Treatment::Weinhart);
        let c2 = mercury.map_or(self.space.support_radius().powi(2), |m| m.reach() * m.reach());
        let point = Footprint::point();
        self.for_each_wall_slot(index, slab, pf, |s, k, a, n, len| {
            if segment_distance2(a, n, len) < c2 {
                let (mut psi, d, hc) = terms::wall_weights(&self.space, treatment, &point, pf, k, a);
                if let Some(mcg) = &mercury {
                    psi = mcg.weight(a, d);
                }
                terms::add_wall(&mut acc.at(s - base), pf, k, wk * psi, d, wk * hc, means[s]);
            }
        });
    }

    /// Calls `f(slot, k, a)` for every pair contact k of `pf` and sample of `slab` inside the
    /// bounding box of the contact's segment grown by the support radius (a = r_i − sample;
    /// the caller applies the exact test or relies on zero weights).
    #[inline]
    fn for_each_contact_slot(
        &self,
        index: &SampleIndex,
        slab: &Slab,
        pf: &PreparedFrame,
        mut f: impl FnMut(usize, usize, Vec3),
    ) {
        let c = self.space.support_radius();
        let reach = Vec3::splat(c);
        let (qlo, qhi) = index.item_box(slab, c + pf.half_length_max);
        pf.contact_cells.for_each_in_box(qlo, qhi, |e| {
            let k = pf.contact_source[e] as usize;
            let start = pf.contact_start[e];
            let end = start + pf.branches[k];
            index.for_each_slot(slab, start.min(end) - reach, start.max(end) + reach, |s| {
                f(s, k, start - index.point(s))
            });
        });
    }

    /// Calls `f(slot, k, a, n, len)` for every wall-contact entry of `pf` (wall contact k, its
    /// ray clipped to the probe domain or Weinhart's branch along unit n over `len`) and sample
    /// of `slab` inside the entry's bounding box grown by the support radius (a = r_i − sample).
    #[inline]
    fn for_each_wall_slot(
        &self,
        index: &SampleIndex,
        slab: &Slab,
        pf: &PreparedFrame,
        mut f: impl FnMut(usize, usize, Vec3, Vec3, f64),
    ) {
        let c = self.space.support_radius();
        let reach = Vec3::splat(c);
        let walls = &pf.walls;
        let (qlo, qhi) = index.item_box(slab, c + walls.half_length_max);
        walls.cells.for_each_in_box(qlo, qhi, |e| {
            let k = walls.source[e] as usize;
            let (centre, seg) = (walls.centre[e], walls.segment[e]);
            let len = seg.length();
            let n = if len > 0.0 { seg / len } else { Vec3::ZERO };
            let end = centre + seg;
            index.for_each_slot(slab, centre.min(end) - reach, centre.max(end) + reach, |s| {
                f(s, k, centre - index.point(s), n, len)
            });
        });
    }
}
