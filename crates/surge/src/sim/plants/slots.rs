//! Where a plant's states sit in the loop's state: `phi, psi`, the shaft's two, the further ones
//! where a network's sit. The loop gathers them for the plant's evaluation and writes its rest
//! back; the loop's side of a plant (the transmitter, the command, the valve) is in
//! `industrial_plant.rs`, one path for every plant with states.

use crate::error::Result;
use crate::network::NETWORK_STATES;
use crate::sim::PlantRest;
use crate::sim::layout::Layout;

/// The most states a plant carries in the loop: `phi, psi`, the shaft's two, a network's.
pub(crate) const PLANT_STATES: usize = 4 + NETWORK_STATES;
/// A buffer of a plant's states or rates: room for a network's whole block after `phi, psi`
/// and the shaft's two, so that it is copied at a fixed size.
pub(crate) type PlantBuffer = [f64; PLANT_STATES];

/// Where a plant's states sit in the loop's state: `phi, psi` first, then the shaft's two slots
/// where it has a shaft, then `own` further states in the network's slots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct PlantSlots {
    /// The shaft's two (speed, governor integral).
    pub shaft: bool,
    /// How many further states (a network's, a plant of your own's beyond its first two).
    pub own: usize,
}

impl PlantSlots {
    /// Slots for a plant with `states` states (a shaft's slots only for the coupled plant).
    pub fn of(states: usize, shaft: bool) -> Self {
        let first = if shaft { 4 } else { 2 };
        PlantSlots {
            shaft,
            own: states.saturating_sub(first).min(NETWORK_STATES),
        }
    }

    /// Where the plant's state `i` sits in a loop state of width `N` (`i <` [`PlantSlots::count`]).
    pub fn index<const N: usize>(&self, i: usize) -> usize {
        match i {
            0 => Layout::<N>::PHI,
            1 => Layout::<N>::PSI,
            2 if self.shaft && Layout::<N>::SHAFT => Layout::<N>::SPEED,
            3 if self.shaft && Layout::<N>::SHAFT => Layout::<N>::GOV,
            _ => {
                Layout::<N>::NET0 + i
                    - if self.shaft && Layout::<N>::SHAFT {
                        4
                    } else {
                        2
                    }
            }
        }
    }

    /// How many states the plant has in a layout of width `N` (slots the layout lacks are left
    /// out).
    #[inline(always)]
    pub fn count<const N: usize>(&self) -> usize {
        let shaft = if self.shaft && Layout::<N>::SHAFT {
            2
        } else {
            0
        };
        let own = if Layout::<N>::NETWORK { self.own } else { 0 };
        2 + shaft + own
    }

    /// The plant's states from the loop's state `s`, into `c` (their count returned).
    #[inline(always)]
    pub fn gather<const N: usize>(&self, s: &[f64; N], c: &mut PlantBuffer) -> usize {
        c[0] = s[Layout::<N>::PHI];
        c[1] = s[Layout::<N>::PSI];
        let mut k = 2;
        if self.shaft && Layout::<N>::SHAFT {
            c[2] = s[Layout::<N>::SPEED];
            c[3] = s[Layout::<N>::GOV];
            k = 4;
        }
        if Layout::<N>::NETWORK && self.own > 0 {
            // The whole block (a fixed-size copy; slots beyond `own` are unused).
            let net = Layout::<N>::NET0;
            c[k..k + NETWORK_STATES].copy_from_slice(&s[net..net + NETWORK_STATES]);
            k += self.own;
        }
        k
    }

    /// The plant's states `c` back into the loop's state `s`.
    #[inline(always)]
    pub fn scatter<const N: usize>(&self, c: &[f64], s: &mut [f64; N]) {
        s[Layout::<N>::PHI] = c[0];
        s[Layout::<N>::PSI] = c[1];
        let mut k = 2;
        if self.shaft && Layout::<N>::SHAFT {
            s[Layout::<N>::SPEED] = c[2];
            s[Layout::<N>::GOV] = c[3];
            k = 4;
        }
        if Layout::<N>::NETWORK && self.own > 0 {
            let net = Layout::<N>::NET0;
            s[net..net + self.own].copy_from_slice(&c[k..k + self.own]);
        }
    }
}

/// The plant's states at t = 0 into the loop's state `s`, by `start` on its gathered states.
pub(crate) fn plant_start<const N: usize>(
    slots: PlantSlots,
    s: &mut [f64; N],
    start: impl FnOnce(&mut [f64]) -> Result<PlantRest>,
) -> Result<PlantRest> {
    let mut c = [0.0; PLANT_STATES];
    let k = slots.count::<N>();
    let rest = start(&mut c[..k])?;
    slots.scatter(&c[..k], s);
    Ok(rest)
}
