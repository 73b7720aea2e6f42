//! The 3-state Moore–Greitzer model: flow, pressure rise and the squared amplitude `J` of the
//! first rotating-stall mode.

use super::{Characteristic, Cubic, Greitzer, Throttle};
use crate::error::{require_finite, require_positive, Result};
use crate::ode::OdeSystem;

/// Moore and Greitzer's three-state model with the cubic characteristic:
///
/// `phi' = (1/l_c) (−psi + psi_c0 + H (1 + 1.5 x (1 − J/2) − 0.5 x³))`, `x = phi/W − 1`
/// `psi' = (phi − Phi_T(psi)) / (4 B² l_c)`
/// `J'   = J (1 − x² − J/4) · 3 a H / ((1 + m a) W)`
///
/// With `J = 0` it is the two-state model ([`Greitzer::moore_greitzer`]). The `J` terms are the
/// Galerkin projection of the stall mode: `(J/4) W² psi_c''` in the flow equation and
/// `(2a/((1 + ma) W)) J (W psi_c' + (J/8) W³ psi_c''')` for `J`, which for the cubic are the
/// expressions above.
///
/// ```
/// use surge::model::{Cubic, MooreGreitzer3};
/// use surge::ode::OdeSystem;
/// let m = MooreGreitzer3::xiao(0.5, 0.572).unwrap(); // l_c = 8, m = 1.75, a = 1/3.5
/// // the stall equilibrium's J on the characteristic's left half: J = 4 (1 − x²)
/// let x: f64 = 0.3 / 0.25 - 1.0;
/// let mut d = [0.0; 3];
/// m.rhs(0.0, &[0.3, 0.5, 4.0 * (1.0 - x * x)], &mut d);
/// assert!(d[2].abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MooreGreitzer3 {
    /// The cubic `(psi_c0, H, W)`.
    pub cubic: Cubic,
    /// Duct length `l_c` (in rotor radii).
    pub l_c: f64,
    /// Greitzer's `B` (of the Moore–Greitzer form).
    pub b: f64,
    /// Inlet-duct inertia parameter `m`.
    pub m: f64,
    /// Rotor-inertia parameter `a` (reciprocal time lag of the blade passages).
    pub a: f64,
    /// The throttle `Phi_T = g sign(psi) sqrt|psi|`.
    pub throttle: Throttle,
}

impl MooreGreitzer3 {
    /// Checked: `l_c, B, m, a > 0`.
    pub fn new(cubic: Cubic, l_c: f64, b: f64, m: f64, a: f64, g: f64) -> Result<Self> {
        require_positive("l_c", l_c)?;
        require_positive("B", b)?;
        require_positive("m", m)?;
        require_positive("a", a)?;
        require_finite("psi_c0", cubic.psi_c0)?;
        Ok(MooreGreitzer3 {
            cubic: Cubic::new(cubic.psi_c0, cubic.h, cubic.w)?,
            l_c,
            b,
            m,
            a,
            throttle: Throttle::new(g)?,
        })
    }

    /// The parameter set of the rotating-stall literature (Xiao 2008 style): `l_c = 8`, `m = 1.75`,
    /// `a = 1/3.5`, `H = 0.18`, `W = 0.25`, `psi_c0 = 1.67 H`, with `B` and throttle `g`.
    pub fn xiao(b: f64, g: f64) -> Result<Self> {
        Self::new(
            Cubic {
                psi_c0: 1.67 * 0.18,
                h: 0.18,
                w: 0.25,
            },
            8.0,
            b,
            1.75,
            1.0 / 3.5,
            g,
        )
    }

    /// The same model with another throttle.
    pub fn with_throttle(&self, g: f64) -> Result<Self> {
        Ok(MooreGreitzer3 {
            throttle: Throttle::new(g)?,
            ..*self
        })
    }

    /// The same model with another `B`.
    pub fn with_b(&self, b: f64) -> Result<Self> {
        require_positive("B", b)?;
        Ok(MooreGreitzer3 { b, ..*self })
    }

    /// The two-state model it reduces to at `J = 0`.
    pub fn two_state(&self) -> Result<Greitzer> {
        Greitzer::moore_greitzer(self.cubic, self.l_c, self.b, self.throttle.g)
    }

    /// `3 a H / ((1 + m a) W)`, the growth-rate scale of `J`.
    pub fn stall_rate(&self) -> f64 {
        3.0 * self.a * self.cubic.h / ((1.0 + self.m * self.a) * self.cubic.w)
    }

    /// The stall equilibrium's amplitude at flow `phi`: `J = 4 (1 − x²)` (where positive).
    pub fn stall_amplitude(&self, phi: f64) -> f64 {
        let x = phi / self.cubic.w - 1.0;
        4.0 * (1.0 - x * x)
    }

    /// The analytic Jacobian at `y = (phi, psi, J)`.
    pub fn jacobian(&self, y: &[f64; 3]) -> [[f64; 3]; 3] {
        let (c, w) = (&self.cubic, self.cubic.w);
        let x = y[0] / w - 1.0;
        let lc = 1.0 / self.l_c;
        let kp = 1.0 / (4.0 * self.b * self.b * self.l_c);
        let k = self.stall_rate();
        let j = y[2];
        [
            [
                lc * c.h / w * (1.5 * (1.0 - j / 2.0) - 1.5 * x * x),
                -lc,
                lc * c.h * (-0.75 * x),
            ],
            [kp, -kp * self.throttle.slope(y[1]), 0.0],
            [j * k * (-2.0 * x / w), 0.0, k * (1.0 - x * x - j / 2.0)],
        ]
    }
}

impl OdeSystem<3> for MooreGreitzer3 {
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64; 3], dy: &mut [f64; 3]) {
        let c = &self.cubic;
        let x = y[0] / c.w - 1.0;
        let j = y[2];
        // psi_c(phi) − (3/4) H x J: the cubic, then the stall mode's projection.
        dy[0] = (c.psi_c(y[0]) - 0.75 * c.h * x * j - y[1]) / self.l_c;
        dy[1] = (y[0] - self.throttle.flow(y[1])) / (4.0 * self.b * self.b * self.l_c);
        dy[2] = j * (1.0 - x * x - 0.25 * j) * self.stall_rate();
    }
}
