//! The flow transmitter behind a trait: what the controller reads for the true flow (a
//! calibration error, a square-root extraction, a drift), the crate's [`Transmitter`] or your own.

use crate::error::{Result, require_finite, require_positive};
use std::sync::Arc;

/// What the controller reads for the true measured flow `y`. The loop hands the controller
/// `measure(t, y)` and, for its derivative terms, `slope(t, y) · y' + time_rate(t, y)`; a static
/// reading keeps the paper's algebraic loop exact (its `y' = p + q u` is scaled by the slope).
/// Runs record the true flow; injected sensor faults (NaN, dropout) act on the reading.
///
/// ```
/// use surge::control::Sensor;
/// /// A transmitter that reads 3 % high.
/// #[derive(Debug)]
/// struct High;
/// impl Sensor for High {
///     fn measure(&self, _t: f64, y: f64) -> f64 { 1.03 * y }
///     fn slope(&self, _t: f64, _y: f64) -> f64 { 1.03 }
/// }
/// assert_eq!(High.measure(0.0, 0.5), 0.515);
/// ```
pub trait Sensor: Send + Sync + std::fmt::Debug {
    /// The reading at `t` for the true flow `y`.
    fn measure(&self, t: f64, y: f64) -> f64;
    /// `∂ measure / ∂ y` at `(t, y)`.
    fn slope(&self, t: f64, y: f64) -> f64;
    /// `∂ measure / ∂ t` at `(t, y)` (a drift; 0 for a reading that does not change by itself).
    fn time_rate(&self, _t: f64, _y: f64) -> f64 {
        0.0
    }
}

/// A linear transmitter: `reading = gain · y + offset` (a span error is `gain ≠ 1`, a zero error
/// `offset ≠ 0`).
///
/// ```
/// use surge::control::{Sensor, Transmitter};
/// let t = Transmitter::new(1.05, -0.01).unwrap();
/// assert!((t.measure(0.0, 0.5) - 0.515).abs() < 1e-15);
/// assert!(Transmitter::new(0.0, 0.0).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Transmitter {
    /// Span factor.
    pub gain: f64,
    /// Zero offset.
    pub offset: f64,
}

impl Transmitter {
    /// A checked transmitter (`gain > 0`, both finite).
    pub fn new(gain: f64, offset: f64) -> Result<Self> {
        require_positive("sensor.gain", gain)?;
        require_finite("sensor.offset", offset)?;
        Ok(Transmitter { gain, offset })
    }
}

impl Sensor for Transmitter {
    #[inline]
    fn measure(&self, _t: f64, y: f64) -> f64 {
        self.gain * y + self.offset
    }
    #[inline]
    fn slope(&self, _t: f64, _y: f64) -> f64 {
        self.gain
    }
}

/// A shared [`Sensor`] in a loop case (compared by identity).
#[derive(Debug, Clone)]
pub struct UserSensor(pub Arc<dyn Sensor>);

impl PartialEq for UserSensor {
    fn eq(&self, o: &Self) -> bool {
        Arc::ptr_eq(&self.0, &o.0)
    }
}

impl serde::Serialize for UserSensor {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{:?}", self.0))
    }
}
