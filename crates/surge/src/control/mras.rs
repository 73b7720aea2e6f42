//! The adaptive PD of paper §V: MRAS with the MIT rule (eqs. 16–26).

use super::{AffineLaw, Controller, LoopStart, Signals, ValveMode};
use crate::error::{Result, require_finite, require_non_negative, require_positive};

/// The MRAS's state names, in order (its `state_names`).
const MRAS_STATES: [&str; 8] = ["ym", "ym_rate", "s1", "s2", "s3", "k1", "k2", "k3"];

/// The largest adapted gain a run takes before it calls the MRAS diverged (the averaging
/// analysis takes the same range).
pub const GAIN_BOUND: f64 = 1e6;

/// The reference model `y_m = wn² / (s² + 2ζωn s + wn²) r`; the paper's is `25/(s² + 8.5 s + 25)` (eq. 16).
///
/// ```
/// let m = surge::control::ReferenceModel::default();
/// assert_eq!((m.wn2, m.two_zeta_wn), (25.0, 8.5));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReferenceModel {
    /// `ωn²`.
    pub wn2: f64,
    /// `2ζωn`.
    pub two_zeta_wn: f64,
}

impl Default for ReferenceModel {
    fn default() -> Self {
        ReferenceModel {
            wn2: 25.0,
            two_zeta_wn: 8.5,
        }
    }
}

impl ReferenceModel {
    /// Check the coefficients (both positive: a stable model).
    pub fn validate(&self) -> Result<()> {
        require_positive("reference_model.wn2", self.wn2)?;
        require_positive("reference_model.two_zeta_wn", self.two_zeta_wn)?;
        Ok(())
    }
}

/// `u = k1 r − k2 y − k3 y'` (eq. 17) with the MIT rule (eq. 19)
/// `k_i' = −γ e s_i · gate`, `e = y − y_m`, gate = 1 in the valve's linear region (eqs. 24–26),
/// and the sensitivity filters `s1 = r/(τ_v s+1)`, `s2 = −y/(τ_v s+1)`, `s3 = −y'/(τ_v s+1)`.
///
/// States: `c = [y_m, y_m', s1, s2, s3, k1, k2, k3]`: the controller carries its reference
/// model (eq. 16), which starts at rest at `r` (at 0 from the zero start) and runs on while the
/// adaptation is frozen.
///
/// ```
/// use surge::control::{Controller, Mras};
/// let m = Mras::new(1.0).unwrap();
/// assert_eq!(m.k0, [10.0, 10.0, 0.7]);
/// assert_eq!(m.reference.wn2, 25.0);
/// assert_eq!(m.state_names()[0], "ym");
/// assert!(Mras::new(-1.0).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Mras {
    /// Adaptation gain γ (not given in the paper).
    pub gamma: f64,
    /// Initial gains `(k1, k2, k3)`; the paper's are `(10, 10, 0.7)`.
    pub k0: [f64; 3],
    /// The reference model (the paper's `25/(s² + 8.5 s + 25)` by default).
    pub reference: ReferenceModel,
}

impl Mras {
    /// The paper's MRAS with adaptation gain `gamma`.
    pub fn new(gamma: f64) -> Result<Self> {
        let m = Mras {
            gamma,
            k0: [10.0, 10.0, 0.7],
            reference: ReferenceModel::default(),
        };
        m.validate()?;
        Ok(m)
    }

    /// Check the parameters.
    pub fn validate(&self) -> Result<()> {
        require_non_negative("gamma", self.gamma)?;
        require_finite("k1", self.k0[0])?;
        require_finite("k2", self.k0[1])?;
        require_finite("k3", self.k0[2])?;
        self.reference.validate()?;
        Ok(())
    }
}

impl Controller for Mras {
    fn name(&self) -> &'static str {
        "mras"
    }

    /// `[s1, s2, s3, k1, k2, k3]`: the three sensitivity filters and the three adapted gains.
    #[inline]
    fn states(&self) -> usize {
        8
    }

    fn state_names(&self) -> Vec<String> {
        MRAS_STATES.map(String::from).to_vec()
    }

    fn state_index(&self, name: &str) -> Option<usize> {
        MRAS_STATES.iter().position(|n| *n == name)
    }

    fn initial_state(&self, start: &LoopStart, c: &mut [f64]) {
        let (ym, s1, s2) = if start.zero {
            (0.0, 0.0, 0.0)
        } else {
            (start.r, start.r, -start.y)
        };
        c.copy_from_slice(&[ym, 0.0, s1, s2, 0.0, self.k0[0], self.k0[1], self.k0[2]]);
    }

    #[inline]
    fn law(&self, s: &Signals, c: &[f64]) -> AffineLaw {
        AffineLaw {
            offset: c[5] * s.r - c[6] * s.y,
            slope: -c[7],
        }
    }

    #[inline]
    fn derivatives(&self, s: &Signals, ydot: f64, _u: f64, c: &[f64], dc: &mut [f64]) {
        // The reference model (eq. 16), frozen or not.
        let rm = &self.reference;
        dc[0] = c[1];
        dc[1] = rm.wn2 * (s.r - c[0]) - rm.two_zeta_wn * c[1];
        if s.frozen {
            dc[2..].fill(0.0);
            return;
        }
        let inv_tau = s.inv_tau_v;
        dc[2] = (s.r - c[2]) * inv_tau;
        dc[3] = (-s.y - c[3]) * inv_tau;
        dc[4] = (-ydot - c[4]) * inv_tau;
        let gate = if s.mode == ValveMode::Linear {
            1.0
        } else {
            0.0
        };
        let a = -self.gamma * (s.y - c[0]) * gate;
        dc[5] = a * c[2];
        dc[6] = a * c[3];
        dc[7] = a * c[4];
    }

    /// A gain beyond [`GAIN_BOUND`] (or not finite).
    fn diverged(&self, c: &[f64]) -> Option<usize> {
        (5..8).find(|&i| !(c[i].abs() <= GAIN_BOUND))
    }

    fn time_scale(&self) -> Option<(f64, &'static str)> {
        Some((
            1.0 / self.reference.wn2.sqrt(),
            "the reference model's 1/omega_n",
        ))
    }

    fn ydot_slope(&self, c: &[f64]) -> Option<f64> {
        Some(-c[7])
    }
}
