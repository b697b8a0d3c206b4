//! The sums of the item-major traversal by sample slot, one array per sum: an array holds a
//! value per slot when a requested field needs that sum (the layout the averager derives from
//! its needs) and is empty otherwise, so the memory follows the field list. Pass 2
//! ([`FluxSlots`] of [`FluxSums`]) is 95 numbers a slot in all, pass 1 ([`DensitySlots`] of
//! [`DensitySums`]) 13; `rho phi u T_kin T_c` need 18 and 5 of them.
//!
//! The terms of `averager/terms.rs` write through a target trait ([`FluxTarget`],
//! [`DensityTarget`]) that a whole sums struct (the probe-major traversal) and one slot of
//! these arrays ([`SlotFlux`], [`SlotDensity`]) both implement: the same arithmetic in the
//! same order either way, so a slot read back with `sums` holds the bits a sums struct would,
//! and the sums left out read as the zeros such a struct would have kept. A term that writes
//! a sum the layout left out is a bug of the layout: it panics on the empty array's bounds
//! check rather than losing the term.

use crate::field::sums::{DensitySums, FluxSums};
use grainfield_core::math::TENSOR_ZERO;
use grainfield_core::{Tensor3, Vec3};

/// The layout, slot arrays, target trait and slot view of one sums struct, from its members
/// with their types and zeros.
macro_rules! sum_slots {
    (
        $sums:ident: $layout:ident, $slots:ident, $slots_mut:ident, $target:ident, $view:ident;
        $($(#[$doc:meta])* $name:ident: $ty:ty = $zero:expr;)*
    ) => {
        #[doc = concat!("Which sums of [`", stringify!($sums), "`] get an array of slots.")]
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
        pub(crate) struct $layout {
            $($(#[$doc])* pub $name: bool,)*
        }

        impl $layout {
            /// Every sum.
            #[allow(dead_code, reason = "DensityLayout::ALL is the probe-major traversal's, FluxLayout::ALL the tests'")]
            pub(crate) const ALL: Self = Self { $($name: true,)* };
        }

        #[doc = concat!("The sums of [`", stringify!($sums), "`] by slot: per sum, a value per slot or nothing.")]
        #[derive(Clone, Debug)]
        pub(crate) struct $slots {
            $($name: Vec<$ty>,)*
        }

        #[doc = concat!("A run of consecutive slots of [`", stringify!($slots), "`], borrowed for writing (one slab's).")]
        #[derive(Debug)]
        pub(crate) struct $slots_mut<'a> {
            $($name: &'a mut [$ty],)*
        }

        #[doc = concat!("Where the terms of one sample go: a place for each sum of [`", stringify!($sums), "`].")]
        pub(crate) trait $target {
            $($(#[$doc])* fn $name(&mut self) -> &mut $ty;)*
        }

        impl $target for $sums {
            $(#[inline(always)] fn $name(&mut self) -> &mut $ty { &mut self.$name })*
        }

        #[doc = concat!("One slot of a [`", stringify!($slots_mut), "`], as a [`", stringify!($target), "`] (`slot` counted from the run's start).")]
        pub(crate) struct $view<'r, 'a> {
            slots: &'r mut $slots_mut<'a>,
            slot: usize,
        }

        impl $target for $view<'_, '_> {
            $(#[inline(always)] fn $name(&mut self) -> &mut $ty { &mut self.slots.$name[self.slot] })*
        }

        impl $slots {
            /// `len` zeroed slots of the sums `layout` names.
            pub(crate) fn zeroed(layout: $layout, len: usize) -> Self {
                $slots {
                    $($name: if layout.$name { vec![$zero; len] } else { Vec::new() },)*
                }
            }

            /// The sums of `slot` (zero where the layout has no array).
            #[inline]
            pub(crate) fn sums(&self, slot: usize) -> $sums {
                let mut f = $sums::default();
                $(if let Some(v) = self.$name.get(slot) { f.$name = *v; })*
                f
            }

            /// Every slot, for writing.
            pub(crate) fn as_mut(&mut self) -> $slots_mut<'_> {
                $slots_mut { $($name: &mut self.$name,)* }
            }

            /// Bytes the arrays hold.
            #[cfg(test)]
            pub(crate) fn bytes(&self) -> usize {
                0 $(+ std::mem::size_of_val(self.$name.as_slice()))*
            }
        }

        impl<'a> $slots_mut<'a> {
            /// The slots before `mid` and those from it (empty arrays stay empty on both sides).
            pub(crate) fn split_at(self, mid: usize) -> (Self, Self) {
                $(let $name = split(self.$name, mid);)*
                ($slots_mut { $($name: $name.0,)* }, $slots_mut { $($name: $name.1,)* })
            }

            /// Slot `slot` of the run (counted from its start), for the terms to write into.
            #[inline(always)]
            pub(crate) fn at(&mut self, slot: usize) -> $view<'_, 'a> {
                $view { slots: self, slot }
            }
        }
    };
}

sum_slots! {
    FluxSums: FluxLayout, FluxSlots, FluxSlotsMut, FluxTarget, SlotFlux;
    /// 2ρK′.
    fluctuation_energy: f64 = 0.0;
    /// T_kin.
    stress_kinetic: Tensor3 = TENSOR_ZERO;
    /// T_c.
    stress_contact: Tensor3 = TENSOR_ZERO;
    /// M_kin.
    couple_kinetic: Tensor3 = TENSOR_ZERO;
    /// M_c.
    couple_contact: Tensor3 = TENSOR_ZERO;
    /// M′.
    spin_supply: Vec3 = Vec3::ZERO;
    /// The kinetic part of q_E.
    energy_flux_kinetic: Vec3 = Vec3::ZERO;
    /// The contact part of q_E.
    energy_flux_contact: Vec3 = Vec3::ZERO;
    /// Γ.
    energy_source: f64 = 0.0;
    /// T_b.
    stress_boundary: Tensor3 = TENSOR_ZERO;
    /// M_b.
    couple_boundary: Tensor3 = TENSOR_ZERO;
    /// The wall part of q_E.
    energy_flux_boundary: Vec3 = Vec3::ZERO;
    /// Weinhart's t.
    force_density: Vec3 = Vec3::ZERO;
    /// Weinhart's torque density.
    torque_density: Vec3 = Vec3::ZERO;
    /// Σ h m v′·v′.
    velocity_fluctuation: f64 = 0.0;
    /// Σ h I ω′·ω′.
    spin_fluctuation: f64 = 0.0;
    /// The contact fabric.
    fabric: Tensor3 = TENSOR_ZERO;
    /// The contact number density.
    contact_number: f64 = 0.0;
    /// The normal-force part of T_c.
    stress_contact_normal: Tensor3 = TENSOR_ZERO;
}

sum_slots! {
    DensitySums: DensityLayout, DensitySlots, DensitySlotsMut, DensityTarget, SlotDensity;
    /// Σ h m.
    mass: f64 = 0.0;
    /// Σ h m v.
    momentum: Vec3 = Vec3::ZERO;
    /// Σ h I.
    inertia: f64 = 0.0;
    /// Σ h I ω_i.
    spin: Vec3 = Vec3::ZERO;
    /// Σ h (ε + K_i).
    energy: f64 = 0.0;
    /// Σ h ε.
    intrinsic: f64 = 0.0;
    /// Σ h H.
    heat: f64 = 0.0;
    /// Σ h.
    number: f64 = 0.0;
    /// Σ h V_i.
    volume: f64 = 0.0;
}

/// `s` split at `mid`, or two empty slices when `s` is empty (a sum the layout left out).
fn split<T>(s: &mut [T], mid: usize) -> (&mut [T], &mut [T]) {
    if s.is_empty() {
        s.split_at_mut(0)
    } else {
        s.split_at_mut(mid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each sum written through a slot comes back in its own member of [`FluxSums`], and a
    /// split keeps the slot numbering of each half.
    #[test]
    fn slots_return_each_sum_in_its_own_member() {
        let layout = FluxLayout {
            stress_kinetic: true,
            stress_contact: true,
            energy_source: true,
            force_density: true,
            ..FluxLayout::default()
        };
        let mut slots = FluxSlots::zeroed(layout, 4);
        assert_eq!(slots.bytes(), 4 * (9 + 9 + 1 + 3) * 8);
        let (mut lo, mut hi) = slots.as_mut().split_at(1);
        lo.at(0).stress_kinetic()[0][1] = 1.0;
        hi.at(2).stress_contact()[2][0] = 2.0;
        *hi.at(0).energy_source() = 3.0;
        hi.at(1).force_density().y = 4.0;
        let (a, c, b, d) = (slots.sums(0), slots.sums(3), slots.sums(1), slots.sums(2));
        let mut want = FluxSums::default();
        want.stress_kinetic[0][1] = 1.0;
        assert_eq!(a, want);
        let mut want = FluxSums::default();
        want.stress_contact[2][0] = 2.0;
        assert_eq!(c, want);
        let want = FluxSums {
            energy_source: 3.0,
            ..FluxSums::default()
        };
        assert_eq!(b, want);
        let want = FluxSums {
            force_density: Vec3::new(0.0, 4.0, 0.0),
            ..FluxSums::default()
        };
        assert_eq!(d, want);
    }

    /// The slot lists name every member of the sums structs: with every sum laid out, a slot
    /// holds as many bytes as the struct.
    #[test]
    fn every_member_has_its_array() {
        assert_eq!(
            FluxSlots::zeroed(FluxLayout::ALL, 3).bytes(),
            3 * std::mem::size_of::<FluxSums>()
        );
        assert_eq!(
            DensitySlots::zeroed(DensityLayout::ALL, 3).bytes(),
            3 * std::mem::size_of::<DensitySums>()
        );
    }

    /// A sum the layout left out has no slot: writing it is caught, not lost.
    #[test]
    #[should_panic]
    fn writing_a_sum_left_out_panics() {
        let mut slots = FluxSlots::zeroed(FluxLayout::default(), 2);
        *slots.as_mut().at(1).energy_source() = 1.0;
    }
}
