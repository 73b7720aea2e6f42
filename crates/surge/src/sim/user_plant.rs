//! A plant of your own in the loop: two states (the measured flow and the pressure the recycle
//! valve sees) and up to nine more of its own (a rotor speed, a second volume), driven by the
//! upstream flow and the recycle flow.

use crate::control::Valve;
use crate::error::Result;
use std::sync::Arc;

/// What the loop needs of a plant. The sensor reads `state[0]` (a flow, so the controller's
/// `y' = rates[0]` does not depend on the command directly: no algebraic loop); the valve sees
/// `state[1]` as its pressure (`co = C f(z) sqrt(psi)` for a valve with a capacity).
///
/// ```
/// use surge::control::Valve;
/// use surge::sim::LoopPlant;
/// /// A flow that follows `d + co` with a lag of 0.5.
/// #[derive(Debug)]
/// struct Lagged;
/// impl LoopPlant for Lagged {
///     fn rest(&self, d0: f64, valve: &Valve) -> surge::Result<[f64; 2]> {
///         Ok([d0 + valve.flow(0.0, 0.0), 0.0])
///     }
///     fn rates(&self, _t: f64, s: [f64; 2], d: f64, co: f64) -> [f64; 2] {
///         [(d + co - s[0]) / 0.5, 0.0]
///     }
/// }
/// assert_eq!(Lagged.rates(0.0, [0.5, 0.0], 0.25, 0.25), [0.0, 0.0]);
/// ```
pub trait LoopPlant: Send + Sync + std::fmt::Debug {
    /// The states at rest for the upstream flow `d0` with the valve at `x = 0`.
    fn rest(&self, d0: f64, valve: &Valve) -> Result<[f64; 2]>;
    /// The rates of the states at `t` for the upstream flow `d` and the recycle flow `co`.
    fn rates(&self, t: f64, state: [f64; 2], d: f64, co: f64) -> [f64; 2];
    /// The upstream flows it accepts (checked when the loop is built).
    fn flow_range(&self) -> (f64, f64) {
        (0.0, f64::INFINITY)
    }
    /// How many states it carries beyond the first two (at most
    /// [`NETWORK_STATES`](crate::network::NETWORK_STATES), e.g. a rotor speed); 0 by default.
    fn extra_states(&self) -> usize {
        0
    }
    /// The extra states at rest, given the first two at rest (`extra` has
    /// [`LoopPlant::extra_states`] entries).
    fn extra_rest(&self, _d0: f64, _rest: [f64; 2], _extra: &mut [f64]) -> Result<()> {
        Ok(())
    }
    /// The rates of every state (`state` and `rates` have `2 + extra_states()` entries). By
    /// default the first two by [`LoopPlant::rates`] (a plant with extra states overrides it).
    fn rates_all(&self, t: f64, state: &[f64], d: f64, co: f64, rates: &mut [f64]) {
        let r = self.rates(t, [state[0], state[1]], d, co);
        rates[0] = r[0];
        rates[1] = r[1];
    }
    /// Its rotor speed (1 = design), where it has one: the loop's named output `n`.
    fn speed(&self, _state: &[f64]) -> Option<f64> {
        None
    }
    /// What the transmitter reads at `t`: by default the first state and its rate. A plant whose
    /// measured flow passes the recycle flow directly (the plenum outflow `phi_T + co`) says so
    /// with [`Measured::per_recycle`] `= ∂y/∂co`; the loop then solves the algebraic loop between
    /// the command and the measurement's rate, which needs the paper's valve (`co = x`,
    /// `x' = (u − x)/tau`; checked when the loop is built, see [`LoopPlant::measures_recycle`]).
    /// `d` is the upstream flow and its rate, `state`/`rates` have `2 + extra_states()` entries.
    fn measured(
        &self,
        _t: f64,
        state: &[f64],
        rates: &[f64],
        _d: (f64, f64),
        _co: f64,
    ) -> Measured {
        Measured {
            y: state[0],
            rate: rates[0],
            per_recycle: 0.0,
        }
    }
    /// Whether [`LoopPlant::measured`] passes the recycle flow directly (`per_recycle != 0`);
    /// false by default.
    fn measures_recycle(&self) -> bool {
        false
    }
    /// The names of its extra states, for outputs (`state_2`, `state_3`, … by default).
    fn extra_state_name(&self, i: usize) -> String {
        format!("state_{}", i + 2)
    }
}

/// What a plant's flow transmitter reads: the flow, its rate with the recycle flow held, and the
/// measurement's direct dependence on the recycle flow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// The measured flow `y`.
    pub y: f64,
    /// `∂y/∂t + ∂y/∂s · s'`: the rate of `y` with the recycle flow `co` held.
    pub rate: f64,
    /// `∂y/∂co` (0 for a flow that is a state).
    pub per_recycle: f64,
}

/// A shared [`LoopPlant`] (compared by identity).
#[derive(Debug, Clone)]
pub struct UserPlant(pub Arc<dyn LoopPlant>);

impl PartialEq for UserPlant {
    fn eq(&self, o: &Self) -> bool {
        Arc::ptr_eq(&self.0, &o.0)
    }
}

impl serde::Serialize for UserPlant {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{:?}", self.0))
    }
}
