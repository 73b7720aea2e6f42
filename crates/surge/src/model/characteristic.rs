//! Compressor characteristics `psi_c(phi)`.

use crate::error::{require_finite, require_positive, Result};

/// A compressor characteristic: pressure rise `psi_c` as a function of flow `phi`, and its slope.
pub trait Characteristic: Send + Sync {
    /// Pressure rise `psi_c(phi)`.
    fn psi_c(&self, phi: f64) -> f64;
    /// Slope `d psi_c / d phi`.
    fn slope(&self, phi: f64) -> f64;
}

/// The Moore–Greitzer cubic
/// `psi_c(phi) = psi_c0 + H (1 + 1.5 (phi/W - 1) - 0.5 (phi/W - 1)^3)` — paper eq. (1).
///
/// Its peak is at `phi = 2W`, `psi_c = psi_c0 + 2H`.
///
/// ```
/// use surge::model::{Characteristic, Cubic};
/// let c = Cubic::default(); // the paper's psi_c0 = 0.352, H = 0.18, W = 0.25
/// assert!((c.psi_c(0.4) - 0.67456).abs() < 1e-12);
/// assert!((c.psi_c(0.5) - 0.712).abs() < 1e-12);
/// assert!(c.slope(0.5).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cubic {
    /// Shut-off head `psi_c0`.
    pub psi_c0: f64,
    /// Semi-height `H`.
    pub h: f64,
    /// Semi-width `W`.
    pub w: f64,
}

impl Default for Cubic {
    fn default() -> Self {
        Cubic {
            psi_c0: 0.352,
            h: 0.18,
            w: 0.25,
        }
    }
}

impl Cubic {
    /// A checked cubic: `psi_c0` finite, `H > 0`, `W > 0`.
    ///
    /// ```
    /// assert!(surge::model::Cubic::new(0.3, 0.2, -1.0).is_err());
    /// ```
    pub fn new(psi_c0: f64, h: f64, w: f64) -> Result<Self> {
        require_finite("psi_c0", psi_c0)?;
        require_positive("H", h)?;
        require_positive("W", w)?;
        Ok(Cubic { psi_c0, h, w })
    }

    /// The flow at the peak of the characteristic, `2W`.
    pub fn peak_flow(&self) -> f64 {
        2.0 * self.w
    }
}

impl Characteristic for Cubic {
    #[inline]
    fn psi_c(&self, phi: f64) -> f64 {
        let x = phi / self.w - 1.0;
        self.psi_c0 + self.h * (1.0 + 1.5 * x - 0.5 * x * x * x)
    }

    #[inline]
    fn slope(&self, phi: f64) -> f64 {
        let x = phi / self.w - 1.0;
        1.5 * self.h / self.w * (1.0 - x * x)
    }
}
