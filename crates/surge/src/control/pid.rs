//! Fixed PD / PID (paper eq. 14) with optional anti-windup and derivative filter.

use super::{AffineLaw, Controller, LoopStart, Signals, ValveMode};
use crate::error::{Result, SurgeError, require_finite, require_non_negative, require_positive};

/// A PID's state names, in order (its `state_names`).
const PID_STATES: [&str; 2] = ["integral", "derivative_filter"];

/// How the PID integrator is kept from winding up while the valve saturates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum AntiWindup {
    /// Plain integrator (the paper).
    None,
    /// Conditional integration: stop integrating while the valve is saturated and the error
    /// pushes further into saturation.
    Clamp,
    /// Back-calculation on the command: `Ki z' = Ki e + (sat(u) − u)/T_t` with
    /// `T_t = sqrt(Ti Td)` (`Ti` when `Td = 0`), `sat` the valve's range.
    BackCalculation,
    /// Back-calculation on the valve's output: `Ki z' = Ki e + (co − x)/T_t`, the recycle flow
    /// `co = clamp(x)` against the valve state `x` — the saturation sits after the valve lag, as
    /// in the paper's loop, so this tracks what the valve actually delivers.
    #[serde(alias = "backcalc_valve")]
    BackCalculationValve,
}

impl AntiWindup {
    /// Parse `none | clamp | backcalc`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "none" => Some(AntiWindup::None),
            "clamp" => Some(AntiWindup::Clamp),
            "backcalc" | "back-calculation" | "back_calculation" => {
                Some(AntiWindup::BackCalculation)
            }
            "backcalc_valve" | "backcalc-valve" => Some(AntiWindup::BackCalculationValve),
            _ => None,
        }
    }
    /// Its name on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            AntiWindup::None => "none",
            AntiWindup::Clamp => "clamp",
            AntiWindup::BackCalculation => "backcalc",
            AntiWindup::BackCalculationValve => "backcalc_valve",
        }
    }
}

/// `u = Kp e + Ki ∫e + Kd e'`, `e = r − y` (eq. 14). The derivative acts on the measurement
/// (`e' = −y'` for a constant reference, no derivative kick on reference steps). With a
/// derivative filter `N`, the D term is `Kd s/(1 + s Td/N)` applied to `−y`.
///
/// States: `c[0]` the integral of `e`, `c[1]` the derivative filter state.
///
/// ```
/// use surge::control::Pid;
/// let pd = Pid::pd(10.0, 0.7).unwrap();   // the paper's PD (§IV.C)
/// let pid = Pid::pid(10.0, 24.0, 1.0).unwrap(); // the paper's PID (§VI)
/// assert_eq!(pd.ki, 0.0);
/// assert!(Pid::pd(f64::NAN, 0.7).is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Pid {
    /// Proportional gain.
    pub kp: f64,
    /// Integral gain.
    pub ki: f64,
    /// Derivative gain.
    pub kd: f64,
    /// Anti-windup scheme.
    pub anti_windup: AntiWindup,
    /// Derivative filter `N` (`None`: ideal derivative, solved exactly with the valve).
    pub derivative_filter: Option<f64>,
}

impl Pid {
    /// The paper's PD (§IV.C): `Kp = 10`, `Kd = 0.7`, from its Ziegler–Nichols table rounded.
    ///
    /// ```
    /// let pd = surge::control::Pid::paper_pd();
    /// assert_eq!((pd.kp, pd.ki, pd.kd), (10.0, 0.0, 0.7));
    /// ```
    pub fn paper_pd() -> Self {
        Pid {
            kp: 10.0,
            ki: 0.0,
            kd: 0.7,
            anti_windup: AntiWindup::None,
            derivative_filter: None,
        }
    }

    /// The paper's PID (§VI): `Kp = 10`, `Ki = 24`, `Kd = 1`, no anti-windup.
    ///
    /// ```
    /// let pid = surge::control::Pid::paper_pid();
    /// assert_eq!((pid.kp, pid.ki, pid.kd), (10.0, 24.0, 1.0));
    /// ```
    pub fn paper_pid() -> Self {
        Pid {
            ki: 24.0,
            kd: 1.0,
            ..Self::paper_pd()
        }
    }

    /// A PD controller.
    pub fn pd(kp: f64, kd: f64) -> Result<Self> {
        Self::pid(kp, 0.0, kd)
    }

    /// A PID controller without anti-windup or filter.
    #[allow(clippy::self_named_constructors)]
    pub fn pid(kp: f64, ki: f64, kd: f64) -> Result<Self> {
        let p = Pid {
            kp,
            ki,
            kd,
            anti_windup: AntiWindup::None,
            derivative_filter: None,
        };
        p.validate()?;
        Ok(p)
    }

    /// Check the gains.
    pub fn validate(&self) -> Result<()> {
        require_finite("kp", self.kp)?;
        require_non_negative("ki", self.ki)?;
        require_non_negative("kd", self.kd)?;
        if let Some(n) = self.derivative_filter {
            require_positive("derivative_filter", n)?;
            if !(self.kp > 0.0) {
                return Err(SurgeError::invalid(
                    "kp",
                    self.kp,
                    "must be positive when a derivative filter is used (Td = Kd/Kp)",
                ));
            }
        }
        Ok(())
    }

    fn filter_time(&self) -> Option<f64> {
        self.derivative_filter.map(|n| self.kd / (self.kp * n))
    }

    fn tracking_time(&self) -> f64 {
        if self.ki <= 0.0 {
            return f64::INFINITY;
        }
        let ti = self.kp / self.ki;
        if self.kd > 0.0 && self.kp > 0.0 {
            (ti * self.kd / self.kp).sqrt()
        } else {
            ti
        }
    }
}

impl Controller for Pid {
    fn name(&self) -> &'static str {
        if self.ki == 0.0 { "pd" } else { "pid" }
    }

    /// `[∫e, derivative filter]`.
    #[inline]
    fn states(&self) -> usize {
        2
    }

    fn state_names(&self) -> Vec<String> {
        PID_STATES.map(String::from).to_vec()
    }

    fn state_index(&self, name: &str) -> Option<usize> {
        PID_STATES.iter().position(|n| *n == name)
    }

    fn initial_state(&self, start: &LoopStart, c: &mut [f64]) {
        // The derivative filter starts at the steady state of its input, −y.
        c[1] = if start.zero { 0.0 } else { -start.y };
    }

    #[inline]
    fn law(&self, s: &Signals, c: &[f64]) -> AffineLaw {
        let e = s.r - s.y;
        let pi = self.kp * e + self.ki * c[0];
        match self.filter_time() {
            Some(tf) if tf > 0.0 => AffineLaw {
                offset: pi + self.kd * (-s.y - c[1]) / tf,
                slope: 0.0,
            },
            _ => AffineLaw {
                offset: pi,
                slope: -self.kd,
            },
        }
    }

    #[inline]
    fn derivatives(&self, s: &Signals, _ydot: f64, u: f64, c: &[f64], dc: &mut [f64]) {
        if s.frozen {
            dc.fill(0.0);
            return;
        }
        let e = s.r - s.y;
        dc[0] = match self.anti_windup {
            AntiWindup::None => e,
            AntiWindup::Clamp => {
                let pushing_out =
                    (s.mode == ValveMode::High && e > 0.0) || (s.mode == ValveMode::Low && e < 0.0);
                if pushing_out { 0.0 } else { e }
            }
            AntiWindup::BackCalculation => {
                if self.ki > 0.0 {
                    let u_sat = u.clamp(s.limits.0, s.limits.1);
                    e + (u_sat - u) / (self.ki * self.tracking_time())
                } else {
                    e
                }
            }
            AntiWindup::BackCalculationValve => {
                if self.ki > 0.0 {
                    let co = s.x.clamp(s.limits.0, s.limits.1);
                    e + (co - s.x) / (self.ki * self.tracking_time())
                } else {
                    e
                }
            }
        };
        dc[1] = match self.filter_time() {
            Some(tf) if tf > 0.0 => (-s.y - c[1]) / tf,
            _ => 0.0,
        };
    }

    fn ydot_slope(&self, _c: &[f64]) -> Option<f64> {
        Some(match self.filter_time() {
            Some(tf) if tf > 0.0 => 0.0,
            _ => -self.kd,
        })
    }
}
