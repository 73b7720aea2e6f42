//! The throttle `phi_T = g sqrt(psi)`.

use crate::error::{Result, require_positive};

/// Throttle line `phi_T(psi) = g · sign(psi) · sqrt(|psi|)` (paper eq. 2, docs/model.md §1).
///
/// The signed square root keeps the throttle defined in deep surge (`psi < 0`, reverse
/// flow through the throttle) instead of producing NaN.
///
/// ```
/// use surge::model::Throttle;
/// let t = Throttle::new(0.5).unwrap();
/// assert_eq!(t.flow(0.25), 0.25);
/// assert_eq!(t.flow(-0.25), -0.25);
/// assert!(Throttle::new(0.0).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Throttle {
    /// Throttle setting `g > 0`.
    pub g: f64,
}

impl Throttle {
    /// A throttle with `g > 0`.
    pub fn new(g: f64) -> Result<Self> {
        require_positive("g", g)?;
        Ok(Throttle { g })
    }

    /// Flow through the throttle at plenum pressure `psi`.
    #[inline]
    pub fn flow(&self, psi: f64) -> f64 {
        self.g * psi.abs().sqrt().copysign(psi)
    }

    /// `d phi_T / d psi = g / (2 sqrt|psi|)` (infinite at `psi = 0`).
    #[inline]
    pub fn slope(&self, psi: f64) -> f64 {
        self.g / (2.0 * psi.abs().sqrt())
    }
}
