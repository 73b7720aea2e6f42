//! Compressor characteristics `psi_c(phi)`.

use crate::error::{Result, require_finite, require_positive};

/// A compressor characteristic: pressure rise `psi_c` as a function of flow `phi`, and its slope.
pub trait Characteristic: Send + Sync {
    /// Pressure rise `psi_c(phi)`.
    fn psi_c(&self, phi: f64) -> f64;
    /// Slope `d psi_c / d phi`.
    fn slope(&self, phi: f64) -> f64;
    /// `gain · (psi_c(phi) − psi)`, the right-hand side of the flow equation. Implementations
    /// may arrange it for a short dependency chain (the hot path of every simulation).
    #[inline]
    fn scaled_gap(&self, gain: f64, phi: f64, psi: f64) -> f64 {
        gain * (self.psi_c(phi) - psi)
    }
    /// The flows on which equilibria and the surge point are searched, `(lo, hi)`. The default is
    /// the paper's `0 < phi < 0.8`; the cubic scales it with its width, a map uses its own data.
    fn flow_range(&self) -> (f64, f64) {
        (0.0, 0.8)
    }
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
        // 1/W does not depend on phi, so the division stays off the dependency chain.
        let x = phi * (1.0 / self.w) - 1.0;
        self.psi_c0 + self.h * (1.0 + x * (1.5 - 0.5 * x * x))
    }

    #[inline]
    fn slope(&self, phi: f64) -> f64 {
        let x = phi * (1.0 / self.w) - 1.0;
        1.5 * self.h / self.w * (1.0 - x * x)
    }

    /// `0 < phi < 3.2 W`: the paper's `0 < phi < 0.8` for `W = 0.25`, scaled with the width.
    ///
    /// ```
    /// use surge::model::{Characteristic, Cubic};
    /// assert_eq!(Cubic::default().flow_range(), (0.0, 0.8));
    /// ```
    fn flow_range(&self) -> (f64, f64) {
        (0.0, 3.2 * self.w)
    }

    /// With `a = 1/W` the cubic is exactly `psi_c0 + phi² (1.5 H a² − 0.5 H a³ phi)` (the constant
    /// and linear terms of `1 + 1.5x − 0.5x³`, `x = a phi − 1`, cancel), so
    /// `gain (psi_c − psi) = (gain psi_c0 − gain psi) + phi² (c2 + c3 phi)`: the coefficients do
    /// not depend on the state and the chain from `phi` is four operations.
    #[inline]
    fn scaled_gap(&self, gain: f64, phi: f64, psi: f64) -> f64 {
        let a = 1.0 / self.w;
        let gh = gain * self.h;
        let c2 = 1.5 * gh * a * a;
        let c3 = -0.5 * gh * a * a * a;
        (gain * self.psi_c0 - gain * psi) + (phi * phi) * (c2 + c3 * phi)
    }
}

/// The cubic at normalised speed `n` by the fan laws: `N² psi_c(phi/N)`, which for the cubic is
/// the cubic with `psi_c0·N²`, `H·N²`, `W·N`.
pub(crate) fn scaled_cubic(c: &Cubic, n: f64) -> Cubic {
    Cubic {
        psi_c0: c.psi_c0 * n * n,
        h: c.h * n * n,
        w: c.w * n,
    }
}
