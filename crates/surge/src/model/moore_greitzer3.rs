//! The 3-state Moore–Greitzer model: flow, pressure rise and the squared amplitude `J` of the
//! first rotating-stall mode.

use super::{Characteristic, Cubic, Greitzer, Throttle};
use crate::error::{Result, require_finite, require_positive};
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
    /// A close-coupled valve (Gravdahl & Egeland) with pressure drop `psi_v = phi|phi|/gamma_v²`,
    /// `Some(gamma_v)`; `None`: no valve.
    pub ccv: Option<f64>,
}

/// The compressor and a close-coupled valve as one characteristic, `psi_c(phi) − phi|phi|/gamma_v²`
/// (what the throttle sees in steady state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WithCloseCoupledValve {
    /// The compressor.
    pub cubic: Cubic,
    /// The valve gain `gamma_v`.
    pub gamma_v: f64,
}

impl Characteristic for WithCloseCoupledValve {
    fn psi_c(&self, phi: f64) -> f64 {
        self.cubic.psi_c(phi) - phi * phi.abs() / (self.gamma_v * self.gamma_v)
    }
    fn slope(&self, phi: f64) -> f64 {
        self.cubic.slope(phi) - 2.0 * phi.abs() / (self.gamma_v * self.gamma_v)
    }
    fn flow_range(&self) -> (f64, f64) {
        self.cubic.flow_range()
    }
}

impl MooreGreitzer3 {
    /// Checked: `l_c, B, m, a > 0`.
    pub fn new(cubic: Cubic, l_c: f64, b: f64, m: f64, a: f64, g: f64) -> Result<Self> {
        require_positive("l_c", l_c)?;
        require_positive("B", b)?;
        crate::error::require_within("B", b, 0.0, super::greitzer::MAX_B)?;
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
            ccv: None,
        })
    }

    /// The model from the paper's (Greitzer's) convention, `psi = Δp/(½ rho U²)`: the cubic
    /// `(psi_c0, H, W)` and the throttle `phi_T = g sqrt(psi)` in Greitzer units, `B` the physical
    /// `B` (the same number in both conventions). Inside, the model works in Moore–Greitzer's
    /// `psi = Δp/(rho U²)`: the cubic's `psi_c0` and `H` halved, the throttle `g·√2`; its time is
    /// `xi = 2 B l_c · (omega_H t)`. With `J = 0` it is the paper's model at the same `B`.
    ///
    /// ```
    /// use surge::model::{Cubic, MooreGreitzer3};
    /// let m = MooreGreitzer3::from_greitzer_units(Cubic::default(), 8.0, 0.8, 1.75, 1.0 / 3.5, 0.5).unwrap();
    /// assert!((m.cubic.psi_c0 - 0.176).abs() < 1e-15 && (m.cubic.h - 0.09).abs() < 1e-15);
    /// assert!((MooreGreitzer3::g_to_greitzer(m.throttle.g) - 0.5).abs() < 1e-15);
    /// ```
    pub fn from_greitzer_units(
        cubic: Cubic,
        l_c: f64,
        b: f64,
        m: f64,
        a: f64,
        g: f64,
    ) -> Result<Self> {
        Self::new(
            Cubic::new(0.5 * cubic.psi_c0, 0.5 * cubic.h, cubic.w)?,
            l_c,
            b,
            m,
            a,
            g * std::f64::consts::SQRT_2,
        )
    }

    /// Moore–Greitzer `psi` → Greitzer's (the paper's) `psi`: twice as large.
    pub fn psi_to_greitzer(psi: f64) -> f64 {
        2.0 * psi
    }

    /// Moore–Greitzer throttle `g` → Greitzer's: `phi_T = g sqrt(psi)` with `psi` twice as large.
    pub fn g_to_greitzer(g: f64) -> f64 {
        g / std::f64::consts::SQRT_2
    }

    /// Greitzer's throttle `g` → Moore–Greitzer's.
    pub fn g_from_greitzer(g: f64) -> f64 {
        g * std::f64::consts::SQRT_2
    }

    /// Moore–Greitzer time `xi` → Greitzer's `omega_H t`: `xi / (2 B l_c)`.
    pub fn time_to_greitzer(&self, xi: f64) -> f64 {
        xi / (2.0 * self.b * self.l_c)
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
        crate::error::require_within("B", b, 0.0, super::greitzer::MAX_B)?;
        Ok(MooreGreitzer3 { b, ..*self })
    }

    /// The same model with a close-coupled valve of gain `gamma_v` (Gravdahl & Egeland): its
    /// pressure drop `phi|phi|/gamma_v²` is in series with the compressor, so the flow equation
    /// sees `psi_e = psi_c − psi_v` and the stall mode's growth rate becomes
    /// `k (1 − x² − 4 W phi/(3 H gamma_v²) − J/4)` — the Galerkin projection of `psi_e`, whose slope
    /// `psi_e'` it is proportional to: the valve suppresses stall exactly where `psi_e' < 0`.
    pub fn with_close_coupled_valve(&self, gamma_v: f64) -> Result<Self> {
        require_positive("gamma_v", gamma_v)?;
        Ok(MooreGreitzer3 {
            ccv: Some(gamma_v),
            ..*self
        })
    }

    /// The characteristic the throttle sees: the cubic, or the cubic with the valve.
    pub fn equivalent(&self) -> WithCloseCoupledValve {
        WithCloseCoupledValve {
            cubic: self.cubic,
            gamma_v: self.ccv.unwrap_or(f64::INFINITY),
        }
    }

    /// The two-state model it reduces to at `J = 0` (without a close-coupled valve).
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
        let iv = self.ccv.map_or(0.0, |g| 1.0 / (g * g));
        let sgn = if y[0] >= 0.0 { 1.0 } else { -1.0 };
        [
            [
                lc * (c.h / w * (1.5 * (1.0 - j / 2.0) - 1.5 * x * x) - 2.0 * y[0].abs() * iv),
                -lc,
                lc * (c.h * (-0.75 * x) - 0.5 * w * w * iv * sgn),
            ],
            [kp, -kp * self.throttle.slope(y[1]), 0.0],
            [
                j * k * (-2.0 * x / w - 4.0 * w * iv * sgn / (3.0 * c.h)),
                0.0,
                k * (1.0 - x * x - 4.0 * w * y[0].abs() * iv / (3.0 * c.h) - j / 2.0),
            ],
        ]
    }
}

impl OdeSystem<3> for MooreGreitzer3 {
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64; 3], dy: &mut [f64; 3]) {
        let c = &self.cubic;
        let x = y[0] / c.w - 1.0;
        let j = y[2];
        // psi_c(phi) − (3/4) H x J: the cubic, then the stall mode's projection; with a
        // close-coupled valve its drop and the drop's projection (psi_v'' = 2/gamma_v²).
        let (drop, drop_j, drop_rate) = match self.ccv {
            None => (0.0, 0.0, 0.0),
            Some(g) => {
                let iv = 1.0 / (g * g);
                (
                    y[0] * y[0].abs() * iv,
                    0.5 * c.w * c.w * iv * j * y[0].signum(),
                    4.0 * c.w * y[0].abs() * iv / (3.0 * c.h),
                )
            }
        };
        dy[0] = (c.psi_c(y[0]) - 0.75 * c.h * x * j - drop - drop_j - y[1]) / self.l_c;
        dy[1] = (y[0] - self.throttle.flow(y[1])) / (4.0 * self.b * self.b * self.l_c);
        dy[2] = j * (1.0 - x * x - drop_rate - 0.25 * j) * self.stall_rate();
    }
}
