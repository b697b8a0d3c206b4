//! The pass-2 sums of the item-major traversal by sample slot, one array per sum of
//! [`FluxSums`]: an array holds a value per slot when a requested field needs that sum (the
//! [`FluxLayout`] the averager derives from its needs) and is empty otherwise, so the memory
//! follows the field list. All of [`FluxSums`] is 95 numbers a slot; `rho phi u T_kin T_c`
//! need 18 of them.
//!
//! The terms of `averager/terms.rs` write through [`FluxTarget`], which a whole [`FluxSums`]
//! (the probe-major traversal) and one slot of these arrays ([`SlotFlux`]) both implement: the
//! same arithmetic in the same order either way, so a slot read back with [`FluxSlots::sums`]
//! holds the bits a [`FluxSums`] accumulator would, and the sums left out read as the zeros
//! such an accumulator would have kept. A term that writes a sum the layout left out is a bug
//! of the layout: it panics on the empty array's bounds check rather than losing the term.

use crate::field::sums::FluxSums;
use grainfield_core::math::TENSOR_ZERO;
use grainfield_core::{Tensor3, Vec3};

/// The sums of [`FluxSums`] with their types and zeros, once for every item generated below.
macro_rules! flux_slots {
    ($($(#[$doc:meta])* $name:ident: $ty:ty = $zero:expr;)*) => {
        /// Which pass-2 sums get an array of slots.
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
        pub(crate) struct FluxLayout {
            $($(#[$doc])* pub $name: bool,)*
        }

        /// The pass-2 sums by slot: per sum, a value per slot or nothing.
        #[derive(Debug)]
        pub(crate) struct FluxSlots {
            $($name: Vec<$ty>,)*
        }

        /// A run of consecutive slots of [`FluxSlots`], borrowed for writing (one slab's).
        #[derive(Debug)]
        pub(crate) struct FluxSlotsMut<'a> {
            $($name: &'a mut [$ty],)*
        }

        /// Where the terms of one sample's pass 2 go: a place for each sum of [`FluxSums`].
        pub(crate) trait FluxTarget {
            $($(#[$doc])* fn $name(&mut self) -> &mut $ty;)*
        }

        impl FluxTarget for FluxSums {
            $(#[inline(always)] fn $name(&mut self) -> &mut $ty { &mut self.$name })*
        }

        impl FluxTarget for SlotFlux<'_, '_> {
            $(#[inline(always)] fn $name(&mut self) -> &mut $ty { &mut self.slots.$name[self.slot] })*
        }

        impl FluxSlots {
            /// `len` zeroed slots of the sums `layout` names.
            pub(crate) fn zeroed(layout: FluxLayout, len: usize) -> Self {
                FluxSlots {
                    $($name: if layout.$name { vec![$zero; len] } else { Vec::new() },)*
                }
            }

            /// The sums of `slot` as a [`FluxSums`] (zero where the layout has no array).
            #[inline]
            pub(crate) fn sums(&self, slot: usize) -> FluxSums {
                let mut f = FluxSums::default();
                $(if let Some(v) = self.$name.get(slot) { f.$name = *v; })*
                f
            }

            /// Every slot, for writing.
            pub(crate) fn as_mut(&mut self) -> FluxSlotsMut<'_> {
                FluxSlotsMut { $($name: &mut self.$name,)* }
            }

            /// Bytes the arrays hold.
            #[cfg(test)]
            pub(crate) fn bytes(&self) -> usize {
                0 $(+ std::mem::size_of_val(self.$name.as_slice()))*
            }
        }

        impl<'a> FluxSlotsMut<'a> {
            /// The slots before `mid` and those from it (empty arrays stay empty on both sides).
            pub(crate) fn split_at(self, mid: usize) -> (Self, Self) {
                $(let $name = split(self.$name, mid);)*
                (FluxSlotsMut { $($name: $name.0,)* }, FluxSlotsMut { $($name: $name.1,)* })
            }
        }
    };
}

flux_slots! {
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

/// One slot of a [`FluxSlotsMut`], as a [`FluxTarget`] (`slot` counted from the run's start).
pub(crate) struct SlotFlux<'r, 'a> {
    slots: &'r mut FluxSlotsMut<'a>,
    slot: usize,
}

impl<'a> FluxSlotsMut<'a> {
    /// Slot `slot` of the run (counted from its start), for the terms to write into.
    #[inline(always)]
    pub(crate) fn at(&mut self, slot: usize) -> SlotFlux<'_, 'a> {
        SlotFlux { slots: self, slot }
    }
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

    /// A sum the layout left out has no slot: writing it is caught, not lost.
    #[test]
    #[should_panic]
    fn writing_a_sum_left_out_panics() {
        let mut slots = FluxSlots::zeroed(FluxLayout::default(), 2);
        *slots.as_mut().at(1).energy_source() = 1.0;
    }
}
