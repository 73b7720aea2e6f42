//! A plant of your own in the loop: two states (the measured flow and the pressure the recycle
//! valve sees) and up to nine more of its own (a rotor speed, a second volume), driven by the
//! upstream flow and the recycle flow.

use crate::control::Valve;
use crate::error::{Result, SurgeError};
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
    /// The states at rest for the upstream flow `d0` with the valve at `x = 0`. By default the
    /// plant's rates solved for zero ([`rest_of_rates`]) from [`LoopPlant::rest_guess`], the
    /// extra states at theirs ([`LoopPlant::extra_rest`]) held while the first two are solved.
    fn rest(&self, d0: f64, valve: &Valve) -> Result<[f64; 2]> {
        rest_of_rates(self, d0, valve)
    }
    /// Where the default [`LoopPlant::rest`] starts its search: `[d0 + co, 1]` by default (the
    /// flow through the plant and a pressure of the order of the paper's), given the recycle
    /// flow `co` at `x = 0`.
    fn rest_guess(&self, d0: f64, co: f64) -> [f64; 2] {
        [d0 + co, 1.0]
    }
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
    /// The times at which its rates change course (a trip, a valve it switches, a step in a
    /// profile of its own): the loop ends a step at each, so the integrator never steps across a
    /// kink. None by default.
    ///
    /// ```
    /// use surge::sim::{LoopBuilder, LoopPlant, Plant};
    /// /// A flow that lags `d + co`, and from t = 1 an extra 0.1.
    /// #[derive(Debug)]
    /// struct Step;
    /// impl LoopPlant for Step {
    ///     fn rates(&self, t: f64, s: [f64; 2], d: f64, co: f64) -> [f64; 2] {
    ///         let extra = if t >= 1.0 { 0.1 } else { 0.0 };
    ///         [d + co + extra - s[0], 0.0]
    ///     }
    ///     fn rest_guess(&self, d0: f64, co: f64) -> [f64; 2] {
    ///         [d0 + co, 0.0]
    ///     }
    ///     fn breakpoints(&self) -> Vec<f64> {
    ///         vec![1.0]
    ///     }
    /// }
    /// assert_eq!(Plant::custom(Step).breakpoints(), [1.0]);
    /// ```
    fn breakpoints(&self) -> Vec<f64> {
        vec![]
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

/// A plant's first two states at rest for the upstream flow `d0` with the valve at `x = 0`: its
/// rates ([`LoopPlant::rates_all`]) solved for zero by damped Newton iteration on a difference
/// Jacobian, from [`LoopPlant::rest_guess`], the extra states held at
/// [`LoopPlant::extra_rest`]'s values for the guess. Converged when both rates are below 1e-13
/// times the states' scale; an error names `d0` where it does not converge in 100 iterations.
///
/// ```
/// use surge::control::Valve;
/// use surge::sim::{LoopPlant, rest_of_rates};
/// /// A plenum filled by `d + co` and emptied by a throttle `sqrt(psi)`; the flow lags.
/// #[derive(Debug)]
/// struct Tank;
/// impl LoopPlant for Tank {
///     fn rates(&self, _t: f64, s: [f64; 2], d: f64, co: f64) -> [f64; 2] {
///         [d + co - s[0], s[0] - s[1].max(0.0).sqrt()]
///     }
/// }
/// let v = Valve::default();
/// let rest = rest_of_rates(&Tank, 0.5, &v).unwrap();
/// let q = 0.5 + v.recycle_flow(0.0);
/// assert!((rest[0] - q).abs() < 1e-12 && (rest[1] - q * q).abs() < 1e-12);
/// assert_eq!(Tank.rest(0.5, &v).unwrap(), rest); // the default rest
/// ```
pub fn rest_of_rates<P: LoopPlant + ?Sized>(plant: &P, d0: f64, valve: &Valve) -> Result<[f64; 2]> {
    let co = valve.recycle_flow(0.0);
    let k = plant.extra_states().min(crate::network::NETWORK_STATES);
    let mut x = plant.rest_guess(d0, co);
    let mut state = [0.0; 2 + crate::network::NETWORK_STATES];
    if k > 0 {
        plant.extra_rest(d0, x, &mut state[2..2 + k])?;
    }
    let residual = |x: [f64; 2], state: &mut [f64; 2 + crate::network::NETWORK_STATES]| {
        state[0] = x[0];
        state[1] = x[1];
        let mut r = [0.0; 2 + crate::network::NETWORK_STATES];
        plant.rates_all(0.0, &state[..2 + k], d0, co, &mut r[..2 + k]);
        [r[0], r[1]]
    };
    let norm = |r: [f64; 2]| r[0].abs().max(r[1].abs());
    let guess = x;
    let fail = |why: &str| {
        SurgeError::invalid(
            "d0",
            d0,
            format!(
                "no rest point of the plant found from [{}, {}]: {why} (give the plant a rest or a rest_guess)",
                guess[0], guess[1]
            ),
        )
    };
    let mut r = residual(x, &mut state);
    for _ in 0..100 {
        let scale = 1.0 + x[0].abs().max(x[1].abs());
        if !(norm(r).is_finite()) {
            return Err(fail("the rates are not finite there"));
        }
        if norm(r) <= 1e-13 * scale {
            return Ok(x);
        }
        // The Jacobian by forward differences.
        let mut j = [[0.0; 2]; 2];
        for c in 0..2 {
            let h = 1e-7 * (1.0 + x[c].abs());
            let mut xp = x;
            xp[c] += h;
            let rp = residual(xp, &mut state);
            j[0][c] = (rp[0] - r[0]) / h;
            j[1][c] = (rp[1] - r[1]) / h;
        }
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if !(det.abs() > 1e-300) || !det.is_finite() {
            return Err(fail("its Jacobian is singular"));
        }
        let dx = [
            (j[1][1] * r[0] - j[0][1] * r[1]) / det,
            (j[0][0] * r[1] - j[1][0] * r[0]) / det,
        ];
        // Halve the step until the residual falls.
        let mut lambda = 1.0;
        loop {
            let xn = [x[0] - lambda * dx[0], x[1] - lambda * dx[1]];
            let rn = residual(xn, &mut state);
            if norm(rn) < norm(r) || lambda < 1e-6 {
                x = xn;
                r = rn;
                break;
            }
            lambda *= 0.5;
        }
    }
    Err(fail("Newton's iteration did not converge in 100 steps"))
}
