//! Greitzer's lumped compression-system model.

use super::{Characteristic, Cubic, Throttle};
use crate::error::{Result, require_positive};
use crate::ode::OdeSystem;

/// Greitzer's two-state model (paper eq. 2):
///
/// `phi' = a_phi (psi_c(phi) - psi)`, `psi' = a_psi (phi - phi_T(psi))`
///
/// with `a_phi = B`, `a_psi = 1/B` in the B-parameter form ([`Greitzer::new`], paper: `B = 0.8`),
/// or `a_phi = 1/l_c`, `a_psi = 1/(4 B_mg² l_c)` in the Moore–Greitzer form
/// ([`Greitzer::moore_greitzer`]; paper: `l_c = 1.25`, `B_mg = 0.4`, which is the same system).
///
/// ```
/// use surge::model::{Cubic, Greitzer};
/// use surge::ode::OdeSystem;
/// let m = Greitzer::new(Cubic::default(), 0.8, 0.5).unwrap();
/// let mg = Greitzer::moore_greitzer(Cubic::default(), 1.25, 0.4, 0.5).unwrap();
/// let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
/// m.rhs(0.0, &[0.4, 0.6], &mut a);
/// mg.rhs(0.0, &[0.4, 0.6], &mut b);
/// assert!((a[0] - b[0]).abs() < 1e-15 && (a[1] - b[1]).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Greitzer<C = Cubic> {
    /// The compressor characteristic.
    pub characteristic: C,
    /// The throttle.
    pub throttle: Throttle,
    flow_gain: f64,
    pressure_gain: f64,
}

/// The largest Greitzer `B` taken (real machines have 0.1–5; beyond 1e4 the rates overflow).
pub const MAX_B: f64 = 1e4;

impl<C: Characteristic> Greitzer<C> {
    /// B-parameter form: `phi' = B (psi_c - psi)`, `psi' = (phi - phi_T)/B`.
    pub fn new(characteristic: C, b: f64, g: f64) -> Result<Self> {
        require_positive("B", b)?;
        crate::error::require_within("B", b, 0.0, MAX_B)?;
        Ok(Greitzer {
            characteristic,
            throttle: Throttle::new(g)?,
            flow_gain: b,
            pressure_gain: 1.0 / b,
        })
    }

    /// Moore–Greitzer form: `phi' = (psi_c - psi)/l_c`, `psi' = (phi - phi_T)/(4 B_mg² l_c)`.
    pub fn moore_greitzer(characteristic: C, l_c: f64, b_mg: f64, g: f64) -> Result<Self> {
        require_positive("l_c", l_c)?;
        require_positive("B_mg", b_mg)?;
        Ok(Greitzer {
            characteristic,
            throttle: Throttle::new(g)?,
            flow_gain: 1.0 / l_c,
            pressure_gain: 1.0 / (4.0 * b_mg * b_mg * l_c),
        })
    }

    /// The same model with another throttle setting.
    pub fn with_throttle(&self, g: f64) -> Result<Self>
    where
        C: Clone,
    {
        Ok(Greitzer {
            throttle: Throttle::new(g)?,
            characteristic: self.characteristic.clone(),
            ..*self
        })
    }

    /// `a_phi`, the factor of the flow equation (`B`).
    pub fn flow_gain(&self) -> f64 {
        self.flow_gain
    }

    /// `a_psi`, the factor of the pressure equation (`1/B`).
    pub fn pressure_gain(&self) -> f64 {
        self.pressure_gain
    }
}

impl<C: Characteristic> OdeSystem<2> for Greitzer<C> {
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
        dy[0] = self.characteristic.scaled_gap(self.flow_gain, y[0], y[1]);
        // a_psi phi − (a_psi g) sign(psi) sqrt|psi|: the sqrt is the longest link of the chain.
        let root = y[1].abs().sqrt().copysign(y[1]);
        dy[1] = self.pressure_gain * y[0] - (self.pressure_gain * self.throttle.g) * root;
    }
}
