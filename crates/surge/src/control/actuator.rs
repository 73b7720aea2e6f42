//! The recycle valve's actuator behind a trait: a valve of your own (stiction, a positioner, a
//! quick-opening trim) in place of the crate's [`Valve`] dynamics.

use super::Valve;
use std::sync::Arc;

/// What the loop needs of the recycle valve's actuator: how its position moves for a command,
/// and the flow it passes. The loop keeps the position `x` as a state and reads the valve's
/// range, its mode and `tau_v` (which the controllers' filters use) from the [`Valve`] of the
/// case; the position handed to [`Actuator::flow`] is clamped to that range.
///
/// A valve of your own needs a loop whose sensor reads a state (a duct-measured coupled plant or
/// a plant of your own): the paper's loop solves its algebraic loop through the first-order
/// lag of [`Valve`].
///
/// ```
/// use surge::control::{Actuator, Valve};
/// /// A valve that does not move until the command is 0.01 away (stiction), then as a lag.
/// #[derive(Debug)]
/// struct Sticky(Valve);
/// impl Actuator for Sticky {
///     fn rate(&self, _t: f64, x: f64, u: f64) -> f64 {
///         if (u - x).abs() < 0.01 { 0.0 } else { (u - x) / self.0.tau }
///     }
///     fn flow(&self, x: f64, psi: f64) -> f64 {
///         self.0.flow(x, psi)
///     }
/// }
/// let v = Sticky(Valve::default());
/// assert_eq!(v.rate(0.0, 0.1, 0.105), 0.0);
/// assert_eq!(v.rate(0.0, 0.1, 0.2), 0.05);
/// ```
pub trait Actuator: Send + Sync + std::fmt::Debug {
    /// The position's rate `x'` at `t` for the command `u` at position `x`.
    fn rate(&self, t: f64, x: f64, u: f64) -> f64;
    /// The recycle flow at position `x` (within the valve's range) with plenum pressure `psi`.
    fn flow(&self, x: f64, psi: f64) -> f64;
}

/// The crate's valve: its lag, stroke times, characteristic and capacity.
impl Actuator for Valve {
    #[inline]
    fn rate(&self, _t: f64, x: f64, u: f64) -> f64 {
        Valve::rate(self, u, x).0
    }
    #[inline]
    fn flow(&self, x: f64, psi: f64) -> f64 {
        Valve::flow(self, x, psi)
    }
}

/// A shared [`Actuator`] in a loop case (compared by identity).
#[derive(Debug, Clone)]
pub struct UserActuator(pub Arc<dyn Actuator>);

impl PartialEq for UserActuator {
    fn eq(&self, o: &Self) -> bool {
        Arc::ptr_eq(&self.0, &o.0)
    }
}

impl serde::Serialize for UserActuator {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{:?}", self.0))
    }
}
