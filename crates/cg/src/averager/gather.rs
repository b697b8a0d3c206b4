//! Probe-major traversal: each probe sample searches the frame's cell lists for the items in
//! its reach (particles or their images, pair contacts, wall contacts) and adds their terms
//! (`terms.rs`). It serves every footprint, including grid directions integrated out, and is
//! the reference the item-major traversal (`scatter.rs`) is tested against.
//!
//! Per sample, each frame's sums are formed in Cartesian components, scaled by the frame's
//! time weight w_k and summed; the total is rotated once into the probe's basis. Probes are
//! independent, so the parallel path (rayon over probes) runs exactly the arithmetic of the
//! serial path: the two agree bit for bit. Besides the rows, it gives the pass-1 mean fields
//! at the particles ([`Fluctuation::AtParticle`](super::Fluctuation::AtParticle)) for either
//! traversal.

use super::prepare::{PreparedFrame, Weighted};
use super::{terms, Averager};
use crate::boundary::{ParticleEntries, Treatment};
use crate::field::derived::DerivedSums;
use crate::field::slots::DensityLayout;
use crate::field::sums::{field_row, BalanceSums, DensitySums, FluxSums};
use crate::neighbor::CellList;
use crate::probe::footprint::Footprint;
use crate::probe::IDENTITY;
use grainfield_core::math::{rotate_vector_back, Tensor3};
use grainfield_core::Vec3;
use rayon::prelude::*;

impl Averager {
    /// One row of field values per probe, probe-major (`at_particle`: the pass-1 fields at
    /// each particle when fluctuations are taken there; `row_start(p)`: the start of probe p's
    /// row, which its values extend); reports the probes done to `progress`.
    pub(super) fn gather_rows(
        &self,
        window: &[Weighted],
        at_particle: Option<&[Vec<(Vec3, Vec3)>]>,
        rho_p: Option<f64>,
        row_start: &(dyn Fn(usize) -> Vec<f64> + Sync),
        progress: &(dyn Fn(usize) + Sync),
    ) -> Vec<Vec<f64>> {
        let n = self.probes.len();
        let done = std::sync::atomic::AtomicUsize::new(0);
        let one = |p: usize| {
            let (d, f, b) = self.probe_sums(p, window, at_particle);
            let g = if self.needs.gradients {
                self.probe_gradients(p, window)
            } else {
                DerivedSums::default()
            };
            let row = field_row(row_start(p), &self.options.fields, &d, &f, &b, &g, rho_p);
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if k.is_multiple_of(256) || k == n {
                progress(k);
            }
            row
        };
        if self.options.parallel {
            (0..n).into_par_iter().map(one).collect()
        } else {
            (0..n).map(one).collect()
        }
    }

    /// Pass-1 mean velocity and spin at every particle of every window frame.
    pub(super) fn fields_at_particles(&self, window: &[Weighted]) -> Vec<Vec<(Vec3, Vec3)>> {
        let point = Footprint::point();
        window
            .iter()
            .map(|(pf, _, _)| {
                let eval = |x: &Vec3| {
                    let d = self.density_sums(*x, &IDENTITY, &point, window);
                    (d.velocity(), d.spin_velocity())
                };
                if self.options.parallel {
                    pf.frame.particles.position.par_iter().map(eval).collect()
                } else {
                    pf.frame.particles.position.iter().map(eval).collect()
                }
            })
            .collect()
    }

    /// Both passes (and the residuals) for probe `p`, summed over its samples.
    fn probe_sums(
        &self,
        p: usize,
        window: &[Weighted],
        at_particle: Option<&[Vec<(Vec3, Vec3)>]>,
    ) -> (DensitySums, FluxSums, BalanceSums) {
        let fp = self.probes.footprint();
        let samples = self.probes.samples(p);
        let mut dens = DensitySums::default();
        for s in samples {
            dens.add_scaled(&self.density_sums(s.point, &s.rotation, fp, window), s.weight);
        }
        let mut flux = FluxSums::default();
        if self.needs.fluxes {
            let (u, w) = (dens.velocity(), dens.spin_velocity());
            for s in samples {
                let f = self.flux_sums(s.point, &s.rotation, fp, window, u, w, at_particle);
                flux.add_scaled(&f, s.weight);
            }
        }
        let bal = if self.needs.balance {
            self.probe_balance(p, window)
        } else {
            BalanceSums::default()
        };
        (dens, flux, bal)
    }

    /// The balance residual sums of probe `p`, summed over its samples.
    fn probe_balance(&self, p: usize, window: &[Weighted]) -> BalanceSums {
        let mut bal = BalanceSums::default();
        for s in self.probes.samples(p) {
            bal.add_rotated(&self.balance_sums(s.point, window), &s.rotation, s.weight);
        }
        bal
    }

    /// The gradient-pass sums of probe `p` (docs/method.md §13), summed over its samples in
    /// the probe's basis.
    fn probe_gradients(&self, p: usize, window: &[Weighted]) -> DerivedSums {
        let point_fp = Footprint::point();
        let mut acc = DerivedSums::default();
        for s in self.probes.samples(p) {
            let mut g = DerivedSums::default();
            for (pf, wk, _) in window {
                if *wk == 0.0 {
                    continue;
                }
                let ps = &pf.frame.particles;
                let (entries, cells) = pf.density_entries();
                // h again from value_and_gradient, as the item-major traversal takes it.
                self.for_each_entry(entries, cells, s.point, &point_fp, |e, _| {
                    let x = entries.position[e] - s.point;
                    terms::add_gradient(&mut g, ps, entries, e, self.space.value_and_gradient(x), *wk);
                });
            }
            g.rotate(&s.rotation);
            acc.add_scaled(&g, s.weight);
        }
        acc
    }

    /// Calls `f(k, h)` for every entry k of `entries` with non-zero weight h = W(x_k − point).
    #[inline]
    fn for_each_entry(
        &self,
        entries: &ParticleEntries,
        cells: &CellList,
        point: Vec3,
        fp: &Footprint,
        mut f: impl FnMut(usize, f64),
    ) {
        let reach = fp.reach(&self.space);
        let pos = &entries.position;
        let c2 = self.space.support_radius().powi(2);
        let is_point = fp.is_point();
        cells.for_each_in_box(point - reach, point + reach, |k| {
            let x = pos[k] - point;
            let h = if is_point {
                let r2 = x.length_squared();
                if r2 >= c2 {
                    return;
                }
                self.space.value_r2(r2)
            } else {
                fp.point_weight(&self.space, x)
            };
            if h != 0.0 {
                f(k, h);
            }
        });
    }

    /// Pass 1 at one sample point, vectors in the basis `q` (with images when they are on).
    fn density_sums(&self, point: Vec3, q: &Tensor3, fp: &Footprint, window: &[Weighted]) -> DensitySums {
        let mut acc = DensitySums::default();
        for (pf, wk, _) in window {
            if *wk == 0.0 {
                continue;
            }
            let ps = &pf.frame.particles;
            let (entries, cells) = pf.density_entries();
            let mut d = DensitySums::default();
            self.for_each_entry(entries, cells, point, fp, |k, h| {
                terms::add_density(&mut d, ps, entries, k, h, DensityLayout::ALL)
            });
            acc.add_scaled(&d, *wk);
        }
        acc.rotate(q);
        acc
    }

    /// Pass 2 at one sample point; `u_loc`, `w_loc` are the probe's mean fields in basis `q`.
    #[allow(clippy::too_many_arguments)]
    fn flux_sums(
        &self,
        point: Vec3,
        q: &Tensor3,
        fp: &Footprint,
        window: &[Weighted],
        u_loc: Vec3,
        w_loc: Vec3,
        at_particle: Option<&[Vec<(Vec3, Vec3)>]>,
    ) -> FluxSums {
        let u = rotate_vector_back(q, u_loc);
        let w = rotate_vector_back(q, w_loc);
        let mut acc = FluxSums::default();
        for (k, (pf, wk, _)) in window.iter().enumerate() {
            if *wk == 0.0 {
                continue;
            }
            let ps = &pf.frame.particles;
            // Cartesian sums for this frame, rotated once at the end.
            let mut f = FluxSums::default();
            // K′ is an energy density: it sees the images, so that E = K + K′ + U holds.
            let (kinetic_images, kinetic_plain) = self.needs.kinetic_for(pf.imaged.is_some());
            if let (Some((entries, cells)), true) = (&pf.imaged, kinetic_images.any()) {
                self.for_each_entry(entries, cells, point, fp, |e, h| {
                    let i = entries.source[e] as usize;
                    let mean = at_particle.map_or((u, w), |fields| fields[k][i]);
                    terms::add_image_fluctuation(&mut f, ps, entries, e, h, mean, kinetic_images);
                });
            }
            if kinetic_plain.any() {
                self.for_each_entry(&pf.plain, &pf.plain_cells, point, fp, |e, h| {
                    let i = pf.plain.source[e] as usize;
                    let mean = at_particle.map_or((u, w), |fields| fields[k][i]);
                    terms::add_particle_flux(&mut f, ps, i, h, mean, kinetic_plain);
                });
            }
            if self.needs.contact_fluxes() {
                self.contact_flux_sums(pf, point, fp, u, w, &mut f);
            }
            if self.needs.walls {
                self.wall_flux_sums(pf, point, fp, u, w, &mut f);
            }
            acc.add_scaled(&f, *wk);
        }
        acc.rotate(q);
        acc
    }

    /// Calls `f(entry, a, d)` for pair-contact entries whose segment a + ρd (a = start − point)
    /// may come within the footprint's reach of `point`.
    #[inline]
    fn for_each_contact(&self, pf: &PreparedFrame, point: Vec3, fp: &Footprint, mut f: impl FnMut(usize, Vec3, Vec3)) {
        let c2 = self.space.support_radius().powi(2);
        let reach = fp.reach(&self.space) + Vec3::splat(pf.half_length_max);
        let is_point = fp.is_point();
        pf.contact_cells.for_each_in_box(point - reach, point + reach, |e| {
            let k = pf.contact_source[e] as usize;
            let a = pf.contact_start[e] - point;
            let d = pf.branches[k];
            if is_point && segment_distance_squared(a, d) >= c2 {
                return;
            }
            f(e, a, d);
        });
    }

    /// Pair-contact part of pass 2 (Cartesian).
    fn contact_flux_sums(&self, pf: &PreparedFrame, point: Vec3, fp: &Footprint, u: Vec3, w: Vec3, f: &mut FluxSums) {
        let needs = self.needs.contact();
        self.for_each_contact(pf, point, fp, |e, a, d| {
            let k = pf.contact_source[e] as usize;
            let psi = if needs.stress {
                if fp.is_point() {
                    self.space.segment_weight_unit(a, pf.branch_unit[k], pf.branch_len[k])
                } else {
                    fp.segment_weight(&self.space, a, d)
                }
            } else {
                0.0
            };
            let hsum = if needs.sources {
                fp.point_weight(&self.space, a) + fp.point_weight(&self.space, a + d)
            } else {
                0.0
            };
            terms::add_contact(f, pf, k, needs, psi, hsum, (u, w));
        });
    }

    /// Calls `f(contact, a)` for wall-contact entries that may be seen from `point`
    /// (a = r_i − point).
    #[inline]
    fn for_each_wall_contact(&self, pf: &PreparedFrame, point: Vec3, fp: &Footprint, mut f: impl FnMut(usize, Vec3)) {
        let reach = fp.reach(&self.space) + Vec3::splat(pf.walls.half_length_max);
        let c2 = self.space.support_radius().powi(2);
        let is_point = fp.is_point();
        pf.walls.cells.for_each_in_box(point - reach, point + reach, |e| {
            let a = pf.walls.centre[e] - point;
            // Distance from the probe to the (clipped) ray or branch.
            if is_point && segment_distance_squared(a, pf.walls.segment[e]) >= c2 {
                return;
            }
            f(pf.walls.source[e] as usize, a);
        });
    }

    /// Wall-contact part of pass 2 (Cartesian): T_b, M_b and the wall part of q_E.
    fn wall_flux_sums(&self, pf: &PreparedFrame, point: Vec3, fp: &Footprint, u: Vec3, w: Vec3, f: &mut FluxSums) {
        self.for_each_wall_contact(pf, point, fp, |k, a| {
            let (psi, d, hc) = terms::wall_weights(&self.space, self.options.boundary.treatment, fp, pf, k, a);
            terms::add_wall(f, pf, k, psi, d, hc, (u, w));
        });
    }

    /// Balance residuals at one point (Cartesian), from exact kernel derivatives with the
    /// plain kernel (the terms: `terms::add_balance_*`).
    fn balance_sums(&self, point: Vec3, window: &[Weighted]) -> BalanceSums {
        let treatment = self.options.boundary.treatment;
        let mut b = BalanceSums::default();
        let point_fp = Footprint::point();
        for (pf, wk, rk) in window {
            self.for_each_entry(&pf.plain, &pf.plain_cells, point, &point_fp, |e, h| {
                let x = pf.plain.position[e] - point;
                let i = pf.plain.source[e] as usize;
                terms::add_balance_particle(
                    &mut b,
                    &self.space,
                    &pf.frame.particles,
                    i,
                    x,
                    h,
                    (*wk, *rk),
                    (self.options.gravity, pf.image_terms(i)),
                );
            });
            if *wk == 0.0 {
                continue;
            }
            self.for_each_contact(pf, point, &point_fp, |e, a, d| {
                let k = pf.contact_source[e] as usize;
                terms::add_balance_contact(&mut b, &self.space, pf, k, a, d, *wk);
            });
            if treatment == Treatment::None {
                continue;
            }
            self.for_each_wall_contact(pf, point, &point_fp, |k, a| {
                terms::add_balance_wall(&mut b, &self.space, pf, k, a, treatment, *wk);
            });
        }
        b
    }
}

/// Squared distance from the sample (the origin) to the segment a + ρd, ρ ∈ [0, 1]: a point
/// probe beyond the support radius from an item's segment sees nothing of it.
#[inline]
fn segment_distance_squared(a: Vec3, d: Vec3) -> f64 {
    let dd = d.length_squared();
    let rho = if dd > 0.0 {
        (-a.dot(d) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + rho * d).length_squared()
}
