//! Where each state sits in the loop's state vector: the narrow layouts the built-in
//! controllers run in, the wide one for larger controllers and for storage.

use crate::control::{Controller, MAX_CONTROLLER_STATES};
use crate::error::{Result, SurgeError};

/// The width of a stored loop state: `[x, c_0..c_17, phi, psi, N, ∫(N_0 − N)]`
/// (the controller's states from `c_0`, as many as it carries; unused entries are zero).
pub const LOOP_STATES: usize = C0 + MAX_CONTROLLER_STATES + 4;
/// The controller slots of a narrow loop (the built-in controllers carry at most 8).
const NARROW_SLOTS: usize = 8;
/// The paper's loop, whose plant has no states: `[x, c_0..c_7]`.
pub(crate) const PAPER_STATES: usize = C0 + NARROW_SLOTS;
/// A narrow loop without a shaft: `[x, c_0..c_7, phi, psi]`.
pub(crate) const CORE_STATES: usize = C0 + NARROW_SLOTS + 2;
/// A narrow loop with a shaft: `[.., phi, psi, N, ∫(N_0 − N)]`.
pub(crate) const SHAFT_STATES: usize = CORE_STATES + 2;
/// A narrow loop with a network: `[.., phi, psi, N, ∫(N_0 − N), n_0..n_8]` (the network's own
/// states: its volumes besides the discharge, its ducts' flows, its check valves' discs).
pub(crate) const NETWORK_WIDTH: usize = SHAFT_STATES + crate::network::NETWORK_STATES;
pub(crate) const X: usize = 0;
pub(crate) const C0: usize = 1;

/// Where each state sits in a loop state of width `N` (a narrow loop, [`PAPER_STATES`],
/// [`CORE_STATES`] or [`SHAFT_STATES`], or the wide one, [`LOOP_STATES`], for a controller with more than 8 states
/// and for storage). A narrow loop keeps 8 controller slots whatever its controller carries:
/// DOPRI5's error norm is an RMS over the states, so the slots fix the step sequences (and every
/// number recorded from them) of the built-in controllers.
pub(crate) struct Layout<const N: usize>;

impl<const N: usize> Layout<N> {
    /// Slots for the controller's states.
    pub const SLOTS: usize = if N == LOOP_STATES {
        MAX_CONTROLLER_STATES
    } else {
        NARROW_SLOTS
    };
    /// Whether the layout has the plant's states (all but the paper's loop).
    pub const PLANT: bool = N != PAPER_STATES;
    pub const PHI: usize = C0 + Self::SLOTS;
    pub const PSI: usize = Self::PHI + 1;
    pub const SPEED: usize = Self::PSI + 1;
    pub const GOV: usize = Self::SPEED + 1;
    /// Whether the layout has the shaft's two states.
    pub const SHAFT: bool = N > Self::GOV;
    /// Where a network's own states start: after the shaft's in a network loop; in storage
    /// ([`LOOP_STATES`]) in the controller slots a narrow controller leaves free (a network runs
    /// controllers of at most 8 states).
    pub const NET0: usize = if N == LOOP_STATES {
        C0 + NARROW_SLOTS
    } else {
        Self::GOV + 1
    };
    /// Whether the layout carries a network's states.
    pub const NETWORK: bool = N == NETWORK_WIDTH || N == LOOP_STATES;
}

const _: () = assert!(NETWORK_WIDTH != LOOP_STATES);
const _: () = assert!(PAPER_STATES < CORE_STATES);
const _: () = assert!(NARROW_SLOTS + crate::network::NETWORK_STATES <= MAX_CONTROLLER_STATES);

/// The loop width for a controller with `states` states: narrow when it fits (on the paper's
/// plant, `paper`, without the plant's two slots).
pub(crate) fn loop_width(states: usize, shaft: bool, network: bool, paper: bool) -> Result<usize> {
    if network {
        if states > NARROW_SLOTS {
            return Err(SurgeError::invalid(
                "controller states",
                states as f64,
                format!("a controller on a network may carry at most {NARROW_SLOTS} states"),
            ));
        }
        return Ok(NETWORK_WIDTH);
    }
    if states > MAX_CONTROLLER_STATES {
        return Err(SurgeError::invalid(
            "controller states",
            states as f64,
            format!("a controller may carry at most {MAX_CONTROLLER_STATES} states"),
        ));
    }
    Ok(match (states <= NARROW_SLOTS, shaft) {
        (true, false) if paper => PAPER_STATES,
        (true, false) => CORE_STATES,
        (true, true) => SHAFT_STATES,
        (false, _) => LOOP_STATES,
    })
}

/// The controller's states in a loop state.
#[inline(always)]
pub(crate) fn controller_states<'s, K: Controller + ?Sized>(
    controller: &K,
    s: &'s [f64],
) -> &'s [f64] {
    &s[C0..C0 + controller.states()]
}

/// Where the controller's states named `k1`, `k2`, `k3` (adapted gains) and `ym` (a reference
/// model's output) sit among its states, read off its state names once per system: a run's
/// `k1, k2, k3` and `ym` columns (NaN where the controller has no such state).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct NamedStates {
    k: [Option<usize>; 3],
    ym: Option<usize>,
}

impl NamedStates {
    /// The positions of `controller`'s named states.
    pub(crate) fn of<K: Controller + ?Sized>(controller: &K) -> Self {
        let at = |name: &str| controller.state_index(name);
        NamedStates {
            k: [at("k1"), at("k2"), at("k3")],
            ym: at("ym"),
        }
    }

    /// `([k1, k2, k3], ym)` from the controller's states `c`.
    #[inline(always)]
    pub(crate) fn read(&self, c: &[f64]) -> ([f64; 3], f64) {
        let get = |i: Option<usize>| i.map_or(f64::NAN, |i| c[i]);
        (self.k.map(get), get(self.ym))
    }
}
