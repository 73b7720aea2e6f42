//! The anti-surge loop as a hybrid ODE.

use super::faults::{FaultCause, FaultConfig, FaultRecord};
use super::metrics::{LoopMetrics, SurgeEvent, compute_metrics};
use super::surge_detector::{DetectedSurge, SurgeDetector, SurgeDetectorState};
use crate::control::ReferenceModel;
use crate::control::{
    CONTROLLER_STATES, Controller, Disturbance, LoopStart, Reference, Signals, Valve, ValveMode,
};
use crate::error::{Result, SurgeError, require_finite, require_non_negative, require_positive};
use crate::model::{Characteristic, Cubic, Shaft, SpeedFamily};
use crate::ode::{
    DenseSegment, Direction, Dopri5, Dopri5Options, Event, EventDetector, Integrator, OdeSystem,
    Rk4, Stats, find_root,
};

/// Number of loop states a run stores: `[x, y_m, y_m', ∫e², c0..c5, phi, psi, N, ∫(N_0 − N)]`
/// (a run without a shaft integrates the first 12 and stores the last two as zero).
pub const LOOP_STATES: usize = CORE_STATES + 2;
/// The states of a loop without a shaft.
pub(crate) const CORE_STATES: usize = 6 + CONTROLLER_STATES;
pub(crate) const X: usize = 0;
pub(crate) const YM: usize = 1;
const YMD: usize = 2;
const ISE: usize = 3;
pub(crate) const C0: usize = 4;
pub(crate) const PHI: usize = C0 + CONTROLLER_STATES;
pub(crate) const PSI: usize = PHI + 1;
pub(crate) const SPEED: usize = PSI + 1;
pub(crate) const GOV: usize = SPEED + 1;

/// The surge point of the paper's model (0.43498), computed once: the default surge line.
pub fn paper_surge_line() -> f64 {
    static LINE: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
    *LINE.get_or_init(|| {
        crate::model::Greitzer::new(Cubic::default(), 0.8, 1.0)
            .and_then(|m| crate::analysis::surge_point(&m))
            .map(|sp| sp.phi)
            .unwrap_or(0.43)
    })
}

/// Which flow the coupled plant's sensor measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum Measurement {
    /// The plenum outflow `phi_T + co` (steady state: the paper's `y = d + co`).
    Outflow,
    /// The compressor duct flow `phi`.
    Duct,
}

/// The compressor put back into the loop (docs/model.md §7).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CoupledPlant {
    /// Characteristic: the cubic (fan laws over speed) or a map (its speed lines).
    pub characteristic: SpeedFamily,
    /// Greitzer's B.
    pub b: f64,
    /// What the sensor measures.
    pub measure: Measurement,
    /// Normalised rotor speed at t = 0 (1 = design speed).
    pub speed0: f64,
    /// Speed profile `N(t)` from `speed0` (`None`: constant). The characteristic follows the
    /// fan laws, `psi_c(phi; N) = N² psi_c(phi/N)`, and `B ∝ N` (tip speed).
    pub speed: Option<Disturbance>,
    /// The rotor speed as a state (inertia, torques, drive, trip) instead of a profile.
    pub shaft: Option<Shaft>,
    /// Process back pressure `psi_out`: the process outflow passes a check valve,
    /// `phi_T = g sqrt(max(psi − psi_out, 0))` (0: the paper's throttle to ambient).
    pub back_pressure: f64,
}

impl Default for CoupledPlant {
    fn default() -> Self {
        CoupledPlant {
            characteristic: SpeedFamily::default(),
            b: 0.8,
            measure: Measurement::Outflow,
            speed0: 1.0,
            speed: None,
            shaft: None,
            back_pressure: 0.0,
        }
    }
}

impl CoupledPlant {
    /// The speed and its rate at `t`.
    #[inline]
    pub fn speed_at(&self, t: f64) -> (f64, f64) {
        match &self.speed {
            Some(p) => p.value(self.speed0, t),
            None => (self.speed0, 0.0),
        }
    }
}

/// The characteristic at normalised speed `n` by the fan laws: `N² psi_c(phi/N)`, which for the
/// cubic is the cubic with `psi_c0·N²`, `H·N²`, `W·N`.
///
/// ```
/// use surge::model::{Characteristic, Cubic};
/// let c = Cubic::default();
/// let c8 = surge::sim::scaled_characteristic(&c, 0.8);
/// assert!((c8.psi_c(0.4) - 0.64 * c.psi_c(0.5)).abs() < 1e-15);
/// ```
pub fn scaled_characteristic(c: &Cubic, n: f64) -> Cubic {
    crate::model::scaled_cubic(c, n)
}

/// The process the controller acts on.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
// One per run and read by reference in the right-hand side: its size costs nothing, a box would
// cost an indirection on the hot path.
#[allow(clippy::large_enum_variant)]
pub enum Plant {
    /// The paper's loop: `y = d + co` (the compressor left out, §IV).
    Paper,
    /// The Greitzer compressor with the recycle flow in the plenum balance.
    Coupled(CoupledPlant),
    /// A plant of your own ([`LoopPlant`](super::LoopPlant)); the sensor reads its first state.
    Custom(super::UserPlant),
}

/// Initial state of the loop (docs/model.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum StartPreset {
    /// At rest at the design point: `d0 = r`, `x = 0`, reference model and filters at steady state.
    Rest,
    /// Every state zero, `d0 = 0` (a block diagram started from zero). Gains start at their initial values.
    Zero,
}

/// Which integrator runs the loop.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Solver {
    /// Adaptive DOPRI5; valve switches located as events.
    Dopri5(Dopri5Options),
    /// Fixed-step RK4; the valve mode is read off the state at every evaluation (no events).
    Rk4 {
        /// Step.
        h: f64,
    },
}

/// A whole closed-loop case.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LoopConfig {
    /// Reference `r`.
    pub reference: Reference,
    /// Disturbance `d(t)`.
    pub disturbance: Disturbance,
    /// Start value of the disturbance (default: `r` for `Rest`, 0 for `Zero`).
    pub d0: Option<f64>,
    /// The valve.
    pub valve: Valve,
    /// The reference model `y_m = G_m r`.
    pub reference_model: ReferenceModel,
    /// The plant.
    pub plant: Plant,
    /// Start preset.
    pub start: StartPreset,
    /// Surge line for the metrics (default: the model's surge point, 0.43498).
    pub surge_line: f64,
    /// End time.
    pub t_end: f64,
    /// Integrator.
    pub solver: Solver,
    /// Controller scan time with a zero-order hold on `u` (0: continuous).
    pub sample_time: f64,
    /// Injected faults and fail-safe settings.
    pub faults: FaultConfig,
    /// A surge detector and counter (API 670 style) scanning the compressor flow; its count
    /// drives a controller's safety-on shift.
    pub detector: Option<SurgeDetector>,
}

impl Default for LoopConfig {
    fn default() -> Self {
        LoopConfig {
            reference: Reference::Constant(0.55),
            disturbance: Disturbance::Lag {
                target: 0.35,
                tau: 1.0,
            },
            d0: None,
            valve: Valve::default(),
            reference_model: ReferenceModel::default(),
            plant: Plant::Paper,
            start: StartPreset::Rest,
            surge_line: paper_surge_line(),
            t_end: 30.0,
            solver: Solver::Dopri5(Dopri5Options::tolerances(1e-9, 1e-11)),
            sample_time: 0.0,
            faults: FaultConfig::default(),
            detector: None,
        }
    }
}

impl LoopConfig {
    /// The paper loop with a lag disturbance to `target`.
    ///
    /// ```
    /// let cfg = surge::sim::LoopConfig::paper(0.6);
    /// assert_eq!(cfg.t_end, 30.0);
    /// ```
    pub fn paper(target: f64) -> Self {
        LoopConfig {
            disturbance: Disturbance::Lag { target, tau: 1.0 },
            ..Default::default()
        }
    }

    /// Check every field; errors name the field.
    pub fn validate(&self) -> Result<()> {
        self.reference.validate()?;
        self.disturbance.validate()?;
        if let Some(d0) = self.d0 {
            require_finite("disturbance.start", d0)?;
        }
        // The upstream flow is a flow the compressor passes: 0 <= d <= the top of the
        // characteristic's flow range (0.8 for the paper's cubic).
        let hi = match &self.plant {
            Plant::Paper => Cubic::default().flow_range().1,
            Plant::Custom(u) => u.0.flow_range().1,
            Plant::Coupled(p) => match &p.characteristic {
                SpeedFamily::Cubic(c) => crate::model::scaled_cubic(c, p.speed0).flow_range().1,
                SpeedFamily::Map(m) => m.at_speed(p.speed0).flow_range().1,
                SpeedFamily::Custom(c) => c.flow_range().1 * p.speed0,
            },
        };
        let check = |name: &str, v: f64| -> Result<()> {
            if !(0.0..=hi).contains(&v) {
                return Err(SurgeError::invalid(
                    name,
                    v,
                    format!("the upstream flow must be in [0, {hi}] (the compressor's flow range)"),
                ));
            }
            Ok(())
        };
        if let Some(d0) = self.d0 {
            check("disturbance.start", d0)?;
        }
        match &self.disturbance {
            Disturbance::Lag { target, .. } | Disturbance::Ramp { to: target, .. } => {
                check("disturbance.target", *target)?
            }
            Disturbance::Table { points } => {
                for (i, p) in points.iter().enumerate() {
                    check(&format!("disturbance.points[{i}]"), p.1)?;
                }
            }
        }
        self.valve.validate()?;
        self.reference_model.validate()?;
        require_finite("surge_line", self.surge_line)?;
        require_positive("t_end", self.t_end)?;
        self.faults.validate()?;
        if !(self.sample_time.is_finite() && self.sample_time >= 0.0) {
            return Err(SurgeError::invalid(
                "sample_time",
                self.sample_time,
                "must be >= 0",
            ));
        }
        if self.sample_time > 0.0 && self.t_end / self.sample_time > 1e7 {
            return Err(SurgeError::invalid(
                "sample_time",
                self.sample_time,
                "gives more than 1e7 samples",
            ));
        }
        if let Plant::Coupled(p) = &self.plant {
            require_positive("B", p.b)?;
            require_positive("speed0", p.speed0)?;
            if let Some(sp) = &p.speed {
                sp.validate().map_err(|e| match e {
                    SurgeError::InvalidParameter {
                        name,
                        value,
                        reason,
                    } => SurgeError::InvalidParameter {
                        name: name.replace("disturbance", "speed"),
                        value,
                        reason,
                    },
                    other => other,
                })?;
            }
            if let SpeedFamily::Cubic(c) = &p.characteristic {
                Cubic::new(c.psi_c0, c.h, c.w)?;
            }
            if let Some(sh) = &p.shaft {
                sh.validate()?;
                if p.speed.is_some() {
                    return Err(SurgeError::invalid(
                        "speed",
                        p.speed0,
                        "with a shaft the speed is a state: give the drive, not a speed profile",
                    ));
                }
            }
            require_non_negative("plant.back_pressure", p.back_pressure)?;
            if self.is_industrial() && p.measure != Measurement::Duct {
                return Err(SurgeError::InvalidData {
                    name: "plant.measure".into(),
                    reason: "a shaft, a back pressure or an industrial valve needs measure = \"duct\" (the compressor's flow)".into(),
                });
            }
        }
        if let (Plant::Paper, Some((key, v))) = (&self.plant, self.valve.industrial_key()) {
            return Err(SurgeError::invalid(
                key,
                v,
                "the paper's loop takes the valve as a flow (co = x): stroke times, characteristic, capacity and dead time need the coupled plant",
            ));
        }
        if self.valve.dead_time > 0.0 && self.sample_time == 0.0 {
            return Err(SurgeError::invalid(
                "valve.dead_time",
                self.valve.dead_time,
                "a dead time needs a scanned controller (sample_time > 0)",
            ));
        }
        if let Some(d) = &self.detector {
            d.validate()?;
            if self.t_end / d.scan > 1e7 {
                return Err(SurgeError::invalid(
                    "surge_detector.scan",
                    d.scan,
                    "gives more than 1e7 scans",
                ));
            }
        }
        match self.solver {
            Solver::Dopri5(o) => o.validate()?,
            Solver::Rk4 { h } => {
                require_positive("h", h)?;
                if self.t_end / h > 1e9 {
                    return Err(SurgeError::invalid("h", h, "gives more than 1e9 steps"));
                }
            }
        }
        Ok(())
    }

    /// Whether the loop runs the industrial plant path (a shaft, a back pressure or an industrial
    /// valve on the coupled plant).
    pub fn is_industrial(&self) -> bool {
        match &self.plant {
            Plant::Paper => false,
            Plant::Custom(_) => true,
            Plant::Coupled(p) => {
                p.shaft.is_some() || p.back_pressure != 0.0 || !self.valve.is_paper()
            }
        }
    }

    pub(crate) fn d0(&self) -> f64 {
        self.d0.unwrap_or(match self.start {
            StartPreset::Rest => self.reference.value(0.0),
            StartPreset::Zero => 0.0,
        })
    }
}

/// One instant of a run, every named signal.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LoopSample {
    /// Time.
    pub t: f64,
    /// Disturbance (upstream flow).
    pub d: f64,
    /// Valve linear state.
    pub x: f64,
    /// Recycle flow.
    pub co: f64,
    /// Measured flow.
    pub y: f64,
    /// Reference-model output.
    pub ym: f64,
    /// Controller output.
    pub u: f64,
    /// Gain k1.
    pub k1: f64,
    /// Gain k2.
    pub k2: f64,
    /// Gain k3.
    pub k3: f64,
    /// Compressor flow (coupled plant; `y` for the paper loop).
    pub phi: f64,
    /// Plenum pressure (coupled plant; 0 for the paper loop).
    pub psi: f64,
    /// Reference.
    pub r: f64,
    /// Normalised rotor speed.
    pub n: f64,
}

/// One accepted step of a run and the valve mode it ran in (`None`: read off the state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopSegment {
    /// The interpolant.
    pub seg: DenseSegment<LOOP_STATES>,
    /// The mode.
    pub mode: Option<ValveMode>,
    /// The held controller output (sampled-data control), if any.
    pub u_held: Option<f64>,
    /// The fault state.
    pub faults: FaultState,
    /// Surges the detector had counted when the step was taken.
    pub surges: u32,
}

/// A located valve switch.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SwitchEvent {
    /// Time.
    pub t: f64,
    /// Mode before.
    pub from: ValveMode,
    /// Mode after.
    pub to: ValveMode,
}

/// The result of a run.
#[derive(Debug, Clone)]
pub struct LoopResponse {
    /// Every step.
    pub segments: Vec<LoopSegment>,
    /// Valve switches (DOPRI5 runs only).
    pub switches: Vec<SwitchEvent>,
    /// Integrator counters.
    pub stats: Stats,
    /// Faults declared during the run.
    pub faults: Vec<FaultRecord>,
    /// Metrics.
    pub metrics: LoopMetrics,
    /// Surge and flow-reversal events of the compressor flow, in time order.
    pub surge_events: Vec<SurgeEvent>,
    /// The final sample.
    pub last: LoopSample,
    /// Surges the loop's detector found (empty without one).
    pub detections: Vec<DetectedSurge>,
    /// When the detector's counter latched.
    pub latched_at: Option<f64>,
    /// The drive torque that holds the start at rest (0 without a shaft).
    pub drive_torque0: f64,
}

/// The loop's right-hand side for one valve mode (or the state-determined mode).
pub(crate) struct LoopSystem<'a, K, const N: usize> {
    pub cfg: &'a LoopConfig,
    pub controller: &'a K,
    pub mode: Option<ValveMode>,
    pub d0: f64,
    pub u_held: Option<f64>,
    pub faults: FaultState,
    /// Surges counted by the detector (for the safety-on shift).
    pub surges: u32,
    /// The industrial plant path ([`LoopConfig::is_industrial`]).
    pub industrial: bool,
    /// Steady drive torque (shaft runs).
    pub td0: f64,
}

impl<K, const N: usize> Clone for LoopSystem<'_, K, N> {
    fn clone(&self) -> Self {
        *self
    }
}

// Every field is a reference or plain data, whatever `K` is.
impl<K, const N: usize> Copy for LoopSystem<'_, K, N> {}

/// The loop's fault state over one segment.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FaultState {
    /// The measurement held at this value (a missing measurement, bridged).
    pub hold: Option<f64>,
    /// Fail-safe: valve commanded fully open, controller frozen.
    pub failsafe: bool,
    /// The valve is stuck.
    pub stuck: bool,
}

pub(crate) struct Evaluated {
    pub sample: LoopSample,
    pub ydot: f64,
    pub denominator: f64,
    pub dphi: f64,
    pub dpsi: f64,
    pub signals: Signals,
    /// Industrial path: the valve's rate, the speed's rate and the governor error.
    pub xdot: f64,
    pub dn: f64,
    pub dgov: f64,
}

impl<K: Controller, const N: usize> LoopSystem<'_, K, N> {
    // Always inlined into the right-hand side, so that the signals it does not need are never built.
    #[inline(always)]
    pub fn evaluate(&self, t: f64, s: &[f64; N]) -> Evaluated {
        if self.industrial {
            return self.evaluate_industrial(t, s);
        }
        let cfg = self.cfg;
        let valve = &cfg.valve;
        let (d, dd) = cfg.disturbance.value(self.d0, t);
        let r = cfg.reference.value(t);
        let x = s[X];
        let mode = self.mode.unwrap_or_else(|| valve.mode_of(x));
        let linear = mode == ValveMode::Linear;
        let co = match mode {
            ValveMode::Low => valve.co_min,
            ValveMode::High => valve.co_max,
            ValveMode::Linear => x,
        };
        let inv_tau = 1.0 / valve.tau;
        let (q, x_term) = if linear {
            (inv_tau, -x * inv_tau)
        } else {
            (0.0, 0.0)
        };
        // y' = p + q u
        let (y, p, phi, psi, dphi, dpsi) = match &cfg.plant {
            Plant::Paper | Plant::Custom(_) => (d + co, dd + x_term, d + co, 0.0, 0.0, 0.0),
            Plant::Coupled(plant) => {
                let (n, dn) = plant.speed_at(t);
                let family = &plant.characteristic;
                let b = plant.b * n;
                let (phi, psi) = (s[PHI], s[PSI]);
                // Process throttle g(t) = d / sqrt(psi_c(d; N)); its rate through d and N.
                let (psi_d, slope_d) = family.eval(d, n);
                let psi_d = psi_d.max(1e-12);
                let g = d / psi_d.sqrt();
                let dpsi_dn = family.speed_derivative(d, n);
                let dpsi_d = slope_d * dd + dpsi_dn * dn;
                let dg = dd / psi_d.sqrt() - d * dpsi_d / (2.0 * psi_d * psi_d.sqrt());
                let sq = psi.abs().sqrt();
                let phi_t = g * sq.copysign(psi);
                let dphi = b * (family.eval(phi, n).0 - psi);
                let dpsi = (phi - phi_t - co) / b;
                match plant.measure {
                    Measurement::Outflow => {
                        let p = dg * sq.copysign(psi) + g * dpsi / (2.0 * sq.max(1e-12)) + x_term;
                        (phi_t + co, p, phi, psi, dphi, dpsi)
                    }
                    Measurement::Duct => (phi, dphi, phi, psi, dphi, dpsi),
                }
            }
        };
        let q = match &cfg.plant {
            Plant::Coupled(CoupledPlant {
                measure: Measurement::Duct,
                ..
            }) => 0.0,
            _ => q,
        };
        let c: &[f64; CONTROLLER_STATES] = s[C0..C0 + CONTROLLER_STATES]
            .try_into()
            .unwrap_or(&[0.0; CONTROLLER_STATES]);
        // What the controller sees: the measurement, or the held last good value.
        let (y_meas, p, q) = match self.faults.hold {
            Some(v) => (v, 0.0, 0.0),
            None => (y, p, q),
        };
        let signals = Signals {
            t,
            r,
            y: y_meas,
            ym: s[YM],
            x,
            mode,
            tau_v: valve.tau,
            inv_tau_v: inv_tau,
            limits: (valve.co_min, valve.co_max),
            frozen: self.faults.failsafe,
            psi,
            n: match &cfg.plant {
                Plant::Paper | Plant::Custom(_) => 1.0,
                Plant::Coupled(p) => p.speed_at(t).0,
            },
            surges: self.surges,
            scan: cfg.sample_time,
        };
        let held = if self.faults.failsafe {
            Some(cfg.faults.failsafe_command)
        } else {
            self.u_held
        };
        let (u, denominator) = match held {
            Some(u) => (u, 1.0),
            None => {
                let law = self.controller.law(&signals, c);
                let denominator = 1.0 - law.slope * q;
                ((law.offset + law.slope * p) / denominator, denominator)
            }
        };
        let ydot = p + q * u;
        let k = self.controller.gains(c);
        Evaluated {
            sample: LoopSample {
                t,
                d,
                x,
                co,
                y,
                ym: s[YM],
                u,
                k1: k[0],
                k2: k[1],
                k3: k[2],
                phi,
                psi,
                r,
                n: signals.n,
            },
            ydot,
            denominator,
            dphi,
            dpsi,
            signals,
            xdot: 0.0,
            dn: 0.0,
            dgov: 0.0,
        }
    }
}

impl<K: Controller, const N: usize> OdeSystem<N> for LoopSystem<'_, K, N> {
    #[inline]
    fn rhs(&self, t: f64, s: &[f64; N], ds: &mut [f64; N]) {
        let ev = self.evaluate(t, s);
        let u = if ev.denominator.abs() < 1e-9 {
            f64::NAN
        } else {
            ev.sample.u
        };
        let rm = &self.cfg.reference_model;
        ds[X] = if self.faults.stuck {
            0.0
        } else if self.industrial {
            ev.xdot
        } else {
            (u - s[X]) * ev.signals.inv_tau_v
        };
        ds[YM] = s[YMD];
        ds[YMD] = rm.wn2 * (ev.sample.r - s[YM]) - rm.two_zeta_wn * s[YMD];
        let e = ev.sample.r - ev.sample.y;
        ds[ISE] = e * e;
        let c: &[f64; CONTROLLER_STATES] = s[C0..C0 + CONTROLLER_STATES]
            .try_into()
            .unwrap_or(&[0.0; CONTROLLER_STATES]);
        let mut dc = [0.0; CONTROLLER_STATES];
        self.controller
            .derivatives(&ev.signals, ev.ydot, u, c, &mut dc);
        ds[C0..C0 + CONTROLLER_STATES].copy_from_slice(&dc);
        ds[PHI] = ev.dphi;
        ds[PSI] = ev.dpsi;
        if N > GOV {
            ds[SPEED] = ev.dn;
            ds[GOV] = ev.dgov;
        }
    }
}

/// The most steps a run keeps (each ~1 KB with its metrics samples, so about 2 GB): a run that
/// needs more stops with a named error instead of exhausting memory.
pub const MAX_STORED_STEPS: usize = 2_000_000;

fn check_stored(n: usize, t: f64) -> Result<()> {
    if n > MAX_STORED_STEPS {
        return Err(SurgeError::TooManySteps { t, steps: n });
    }
    Ok(())
}

/// The initial loop state for a preset, and the steady drive torque (0 without a shaft).
fn initial_state<K: Controller, const N: usize>(
    cfg: &LoopConfig,
    controller: &K,
    d0: f64,
) -> Result<([f64; N], f64)> {
    let mut s = [0.0; N];
    let zero = cfg.start == StartPreset::Zero;
    let r0 = cfg.reference.value(0.0);
    s[X] = 0.0;
    s[YM] = if zero { 0.0 } else { r0 };
    let co0 = cfg.valve.recycle_flow(0.0);
    let industrial = cfg.is_industrial();
    let mut td0 = 0.0;
    let y0 = match &cfg.plant {
        Plant::Paper => d0 + co0,
        Plant::Custom(u) => {
            let rest = if zero {
                [0.0; 2]
            } else {
                u.0.rest(d0, &cfg.valve)?
            };
            s[PHI] = rest[0];
            s[PSI] = rest[1];
            rest[0]
        }
        Plant::Coupled(p) => {
            let n0 = p.speed0;
            if N > GOV {
                s[SPEED] = n0;
            }
            // At rest: psi = psi_c(phi), phi = g(d0) sqrt(psi) + co. Zero start: phi = psi = 0.
            if zero {
                0.0
            } else {
                let psi_at = |phi: f64| p.characteristic.eval(phi, n0).0;
                let psi_d = psi_at(d0);
                let pb = p.back_pressure;
                if !(psi_d > pb) || !(d0 > 0.0) {
                    return Err(SurgeError::invalid(
                        "d0",
                        d0,
                        "the coupled plant needs a positive start flow on the characteristic (above the back pressure)",
                    ));
                }
                let (a, b) = (1e-6, p.characteristic.rest_search_limit(n0));
                let phi = if industrial {
                    // The rest point with the recycle shut is phi = d0; an open recycle moves it
                    // right (f(d0) = −co <= 0).
                    let g = d0 / (psi_d - pb).sqrt();
                    let f = |phi: f64| {
                        let psi = psi_at(phi);
                        phi - g * (psi - pb).max(0.0).sqrt() - cfg.valve.flow(0.0, psi)
                    };
                    let (fa, fb) = (f(d0), f(b));
                    if fa > 0.0 || fb < 0.0 {
                        return Err(SurgeError::invalid(
                            "d0",
                            d0,
                            "no rest point of the coupled plant",
                        ));
                    }
                    if fa == 0.0 {
                        d0
                    } else {
                        find_root(&f, d0, fa, b, fb, 1e-15)
                    }
                } else {
                    let g = d0 / psi_d.sqrt();
                    let f = |phi: f64| phi - g * psi_at(phi).max(0.0).sqrt() - co0;
                    let (fa, fb) = (f(a), f(b));
                    if fa > 0.0 || fb < 0.0 {
                        return Err(SurgeError::invalid(
                            "d0",
                            d0,
                            "no rest point of the coupled plant",
                        ));
                    }
                    find_root(&f, a, fa, b, fb, 1e-15)
                };
                s[PHI] = phi;
                s[PSI] = psi_at(phi);
                if let Some(sh) = &p.shaft {
                    td0 = sh.compressor_torque(phi, s[PSI], n0) + sh.load_torque(n0);
                }
                if industrial {
                    phi
                } else {
                    let g = d0 / psi_d.sqrt();
                    g * s[PSI].sqrt() + co0
                }
            }
        }
    };
    let start = LoopStart {
        r: r0,
        y: y0,
        zero,
        limits: (cfg.valve.co_min, cfg.valve.co_max),
    };
    let c = controller.initial_state(&start);
    s[C0..C0 + CONTROLLER_STATES].copy_from_slice(&c);
    Ok((s, td0))
}

fn check_gains(t: f64, k: [f64; 3]) -> Result<()> {
    if k.iter().any(|v| !v.is_finite() || v.abs() > 1e6) {
        return Err(SurgeError::GainsDiverged {
            t,
            k1: k[0],
            k2: k[1],
            k3: k[2],
        });
    }
    Ok(())
}

/// A stored segment widened to [`LOOP_STATES`] (a run without a shaft integrates fewer).
fn widen<const N: usize>(seg: &DenseSegment<N>) -> DenseSegment<LOOP_STATES> {
    let w = |a: &[f64; N]| {
        let mut o = [0.0; LOOP_STATES];
        o[..N].copy_from_slice(a);
        o
    };
    DenseSegment {
        t0: seg.t0,
        t1: seg.t1,
        h: seg.h,
        y0: w(&seg.y0),
        y1: w(&seg.y1),
        r: [
            w(&seg.r[0]),
            w(&seg.r[1]),
            w(&seg.r[2]),
            w(&seg.r[3]),
            w(&seg.r[4]),
        ],
    }
}

/// The system a stored segment ran under (for reading signals off it).
fn stored_system<'a, K: Controller>(
    cfg: &'a LoopConfig,
    controller: &'a K,
    ls: &LoopSegment,
    td0: f64,
) -> LoopSystem<'a, K, LOOP_STATES> {
    LoopSystem {
        cfg,
        controller,
        mode: ls.mode,
        d0: cfg.d0(),
        u_held: ls.u_held,
        faults: ls.faults,
        surges: ls.surges,
        industrial: cfg.is_industrial(),
        td0,
    }
}

fn has_shaft(cfg: &LoopConfig) -> bool {
    matches!(&cfg.plant, Plant::Coupled(p) if p.shaft.is_some())
}

/// Run the loop `cfg` with `controller`.
///
/// ```
/// use surge::control::Mras;
/// use surge::sim::{simulate_loop, LoopConfig};
/// let run = simulate_loop(&LoopConfig::paper(0.35), &Mras::new(1.0).unwrap()).unwrap();
/// assert!((run.metrics.final_y - 0.55).abs() < 0.01);
/// ```
pub fn simulate_loop<K: Controller>(cfg: &LoopConfig, controller: &K) -> Result<LoopResponse> {
    let raw = if has_shaft(cfg) {
        run_loop::<K, LOOP_STATES>(cfg, controller, true)?
    } else {
        run_loop::<K, CORE_STATES>(cfg, controller, true)?
    };
    let td0 = raw.td0;
    let segments = raw.segments;
    let mode_at = |ls: &LoopSegment, t: f64| {
        stored_system(cfg, controller, ls, td0)
            .evaluate(t, &ls.seg.eval(t))
            .sample
    };
    let last_seg = segments.last().ok_or(SurgeError::InvalidData {
        name: "run".into(),
        reason: "no steps taken".into(),
    })?;
    let last = mode_at(last_seg, last_seg.seg.t1);
    let (metrics, surge_events) = compute_metrics(
        cfg,
        &segments,
        &|ls, t| mode_at(ls, t),
        last_seg.seg.y1[ISE],
    )?;
    Ok(LoopResponse {
        segments,
        switches: raw.switches,
        stats: raw.stats,
        faults: raw.faults,
        metrics,
        surge_events,
        last,
        detections: raw.detections,
        latched_at: raw.latched_at,
        drive_torque0: td0,
    })
}

/// The end of a run without its trajectory or metrics (the fast path of benchmarks and sweeps
/// that need only the final state): the same integration as [`simulate_loop`].
#[derive(Debug, Clone)]
pub struct LoopFinal {
    /// Final state `[x, y_m, y_m', ∫e², c0..c5, phi, psi, N, ∫(N_0 − N)]`.
    pub state: [f64; LOOP_STATES],
    /// Final signals.
    pub sample: LoopSample,
    /// Counters.
    pub stats: Stats,
    /// Number of located valve switches.
    pub switches: usize,
}

/// Run the loop and return only its end.
///
/// ```
/// use surge::control::Mras;
/// use surge::sim::{simulate_loop, simulate_loop_final, LoopConfig};
/// let cfg = LoopConfig::paper(0.35);
/// let a = simulate_loop_final(&cfg, &Mras::new(1.0).unwrap()).unwrap();
/// let b = simulate_loop(&cfg, &Mras::new(1.0).unwrap()).unwrap();
/// assert_eq!(a.sample.y, b.last.y);
/// ```
pub fn simulate_loop_final<K: Controller>(cfg: &LoopConfig, controller: &K) -> Result<LoopFinal> {
    let raw = if has_shaft(cfg) {
        run_loop::<K, LOOP_STATES>(cfg, controller, false)?
    } else {
        run_loop::<K, CORE_STATES>(cfg, controller, false)?
    };
    let ls = raw.segments.last().ok_or(SurgeError::InvalidData {
        name: "run".into(),
        reason: "no steps taken".into(),
    })?;
    let sample = stored_system(cfg, controller, ls, raw.td0)
        .evaluate(ls.seg.t1, &ls.seg.y1)
        .sample;
    Ok(LoopFinal {
        state: ls.seg.y1,
        sample,
        stats: raw.stats,
        switches: raw.switches.len(),
    })
}

struct RawRun {
    segments: Vec<LoopSegment>,
    switches: Vec<SwitchEvent>,
    stats: Stats,
    faults: Vec<FaultRecord>,
    detections: Vec<DetectedSurge>,
    latched_at: Option<f64>,
    td0: f64,
}

/// Breakpoint flags: a controller scan, a detector scan.
const SAMPLE: u8 = 1;
const DETECT: u8 = 2;

/// What happens at a scan: the detector reads the flow, the controller updates its discrete
/// states and computes the command, which a dead time delays by whole scans.
struct Scans {
    ts: f64,
    y_prev: f64,
    delay: usize,
    queue: std::collections::VecDeque<f64>,
    detector: Option<SurgeDetectorState>,
}

impl Scans {
    fn new(cfg: &LoopConfig) -> Self {
        let ts = cfg.sample_time;
        Scans {
            ts,
            y_prev: 0.0,
            delay: if ts > 0.0 {
                (cfg.valve.dead_time / ts).round() as usize
            } else {
                0
            },
            queue: std::collections::VecDeque::new(),
            detector: cfg.detector.map(SurgeDetectorState::new),
        }
    }

    /// A sampled-data command from the state at a scan, derivative by backward difference.
    fn command<K: Controller, const N: usize>(
        &self,
        sys: &LoopSystem<'_, K, N>,
        t: f64,
        s: &[f64; N],
    ) -> f64 {
        let free = LoopSystem {
            u_held: None,
            ..*sys
        };
        let ev = free.evaluate(t, s);
        let c: &[f64; CONTROLLER_STATES] = s[C0..C0 + CONTROLLER_STATES]
            .try_into()
            .unwrap_or(&[0.0; CONTROLLER_STATES]);
        let law = sys.controller.law(&ev.signals, c);
        law.offset + law.slope * (ev.signals.y - self.y_prev) / self.ts
    }

    fn at<K: Controller, const N: usize>(
        &mut self,
        sys: &mut LoopSystem<'_, K, N>,
        t: f64,
        s: &mut [f64; N],
        flags: u8,
        first: bool,
    ) {
        if flags & DETECT != 0
            && let Some(det) = &mut self.detector
        {
            let phi = sys.evaluate(t, s).sample.phi;
            if det.update(t, phi).is_some() {
                sys.surges += 1;
            }
        }
        if flags & SAMPLE != 0 {
            if first {
                self.y_prev = sys.evaluate(t, s).signals.y;
            }
            let signals = sys.evaluate(t, s).signals;
            let mut c: [f64; CONTROLLER_STATES] = s[C0..C0 + CONTROLLER_STATES]
                .try_into()
                .unwrap_or([0.0; CONTROLLER_STATES]);
            sys.controller.on_scan(&signals, &mut c);
            s[C0..C0 + CONTROLLER_STATES].copy_from_slice(&c);
            let mut u = self.command(sys, t, s);
            if self.delay > 0 {
                if first {
                    self.queue.extend(std::iter::repeat_n(u, self.delay));
                }
                self.queue.push_back(u);
                u = self.queue.pop_front().unwrap_or(u);
            }
            sys.u_held = Some(u);
            self.y_prev = sys.evaluate(t, s).signals.y;
        }
    }
}

fn run_loop<K: Controller, const N: usize>(
    cfg: &LoopConfig,
    controller: &K,
    keep: bool,
) -> Result<RawRun> {
    cfg.validate()?;
    let d0 = cfg.d0();
    let (mut s0, td0) = initial_state::<K, N>(cfg, controller, d0)?;
    // Breakpoints: profile kinks, reference steps, fault changes, (sampled-data) scan instants and
    // the detector's scans.
    let mut breaks: Vec<(f64, u8)> = cfg
        .disturbance
        .breakpoints()
        .into_iter()
        .chain(cfg.reference.breakpoints())
        .chain(match &cfg.plant {
            Plant::Coupled(p) => p
                .speed
                .as_ref()
                .map(|s| s.breakpoints())
                .unwrap_or_default(),
            Plant::Paper | Plant::Custom(_) => vec![],
        })
        .chain(match &cfg.plant {
            Plant::Coupled(p) => p
                .shaft
                .as_ref()
                .map(|s| [s.drive.trip_time, s.drive.recycle_open_time()])
                .into_iter()
                .flatten()
                .flatten()
                .collect(),
            Plant::Paper | Plant::Custom(_) => vec![],
        })
        .chain(cfg.faults.breakpoints())
        .filter(|&t| t > 0.0 && t < cfg.t_end)
        .map(|t| (t, 0))
        .collect();
    let ts = cfg.sample_time;
    for (period, flag) in [
        (ts, SAMPLE),
        (cfg.detector.map(|d| d.scan).unwrap_or(0.0), DETECT),
    ] {
        if period > 0.0 {
            let n = (cfg.t_end / period).floor() as usize;
            breaks.extend(
                (1..=n)
                    .map(|k| (k as f64 * period, flag))
                    .filter(|&(t, _)| t < cfg.t_end),
            );
        }
    }
    breaks.sort_by(|a, b| a.0.total_cmp(&b.0));
    breaks.dedup_by(|b, a| {
        if (a.0 - b.0).abs() <= 1e-12 * a.0.abs().max(1.0) {
            a.1 |= b.1;
            true
        } else {
            false
        }
    });
    breaks.push((cfg.t_end, 0));
    let mut segments: Vec<LoopSegment> = Vec::new();
    let mut switches = Vec::new();
    let mut faults: Vec<FaultRecord> = Vec::new();
    let mut stats = Stats::default();
    // The fault state from `t` on (a function of time, plus the value held at the dropout).
    let fault_state = |t: f64,
                       s: &[f64; N],
                       sys: &LoopSystem<'_, K, N>,
                       faults: &mut Vec<FaultRecord>|
     -> FaultState {
        let f = &cfg.faults;
        let mut st = sys.faults;
        let eps = 1e-12 * t.abs().max(1.0);
        if let Some((t_fail, cause)) = f.failsafe_time() {
            let reading = f.sensor_reading(t, sys.evaluate(t, s).sample.y);
            let detected = match cause {
                FaultCause::SensorNotFinite => !reading.is_finite(),
                _ => t + eps >= t_fail,
            };
            if detected && !st.failsafe {
                st.failsafe = true;
                st.hold = None;
                faults.push(FaultRecord { t, cause });
            }
        }
        match f.hold_interval() {
            Some((a, b)) if t + eps >= a && t + eps < b && !st.failsafe => {
                if st.hold.is_none() {
                    st.hold = Some(
                        LoopSystem {
                            faults: FaultState::default(),
                            ..*sys
                        }
                        .evaluate(t, s)
                        .signals
                        .y,
                    );
                }
            }
            _ => st.hold = None,
        }
        if let Some(t_stuck) = f.valve_stuck_at {
            st.stuck = t + eps >= t_stuck;
        }
        st
    };
    let mut sys = LoopSystem::<K, N> {
        cfg,
        controller,
        mode: None,
        d0,
        u_held: None,
        faults: FaultState::default(),
        surges: 0,
        industrial: cfg.is_industrial(),
        td0,
    };
    sys.faults = fault_state(0.0, &s0, &sys, &mut faults);
    let mut scans = Scans::new(cfg);
    let flags0 =
        (if ts > 0.0 { SAMPLE } else { 0 }) | (if cfg.detector.is_some() { DETECT } else { 0 });
    scans.at(&mut sys, 0.0, &mut s0, flags0, true);
    // Stuck-valve detection: command and position disagree for longer than detect_time.
    let mut disagree_since: Option<f64> = None;
    let mut stuck_declared = false;
    let mut watch = |t: f64, ev: &Evaluated, faults: &mut Vec<FaultRecord>| {
        if stuck_declared {
            return;
        }
        let target = ev.sample.u.clamp(cfg.valve.co_min, cfg.valve.co_max);
        let position = ev.sample.x.clamp(cfg.valve.co_min, cfg.valve.co_max);
        if (target - position).abs() > cfg.faults.disagreement
            && cfg.faults.valve_stuck_at.is_some_and(|ts| t >= ts)
        {
            let since = *disagree_since.get_or_insert(t);
            if t - since >= cfg.faults.detect_time {
                faults.push(FaultRecord {
                    t,
                    cause: FaultCause::ValveStuck,
                });
                stuck_declared = true;
            }
        } else {
            disagree_since = None;
        }
    };
    let gains_of = |y: &[f64; N]| {
        controller.gains(
            y[C0..C0 + CONTROLLER_STATES]
                .try_into()
                .unwrap_or(&[0.0; CONTROLLER_STATES]),
        )
    };
    let segment = |seg: &DenseSegment<N>, sys: &LoopSystem<'_, K, N>, mode| LoopSegment {
        seg: widen(seg),
        mode,
        u_held: sys.u_held,
        faults: sys.faults,
        surges: sys.surges,
    };
    match cfg.solver {
        Solver::Rk4 { h } => {
            let mut t = 0.0;
            let mut s = s0;
            for &(tb, flags) in &breaks {
                if !keep {
                    // Final-state-only path: no dense output, gains checked at the breakpoints.
                    let (y, st) = Rk4 { h }.integrate_final(&sys, t, s, tb)?;
                    stats += st;
                    check_gains(tb, gains_of(&y))?;
                    let seg = DenseSegment {
                        t0: t,
                        t1: tb,
                        h: tb - t,
                        y0: s,
                        y1: y,
                        r: [y, [0.0; N], [0.0; N], [0.0; N], [0.0; N]],
                    };
                    segments.clear();
                    segments.push(segment(&seg, &sys, None));
                    t = tb;
                    s = y;
                } else {
                    let mut err = None;
                    let frozen = sys;
                    let sol = Rk4 { h }.integrate(&sys, t, s, tb, &mut [], &mut |seg| {
                        if err.is_none() {
                            err = check_gains(seg.t1, gains_of(&seg.y1)).err();
                        }
                        segments.push(segment(seg, &frozen, None));
                        if err.is_none() {
                            err = check_stored(segments.len(), seg.t1).err();
                        }
                    })?;
                    if let Some(e) = err {
                        return Err(e);
                    }
                    stats += sol.stats;
                    t = sol.t;
                    s = sol.y;
                }
                let ev = sys.evaluate(t, &s);
                watch(t, &ev, &mut faults);
                sys.faults = fault_state(t, &s, &sys, &mut faults);
                scans.at(&mut sys, t, &mut s, flags, false);
            }
        }
        Solver::Dopri5(opts) => {
            let lo = cfg.valve.co_min;
            let hi = cfg.valve.co_max;
            let g_lo = move |_t: f64, s: &[f64; N]| s[X] - lo;
            let g_hi = move |_t: f64, s: &[f64; N]| s[X] - hi;
            let all_events = [
                Event::new(&g_lo, Direction::Either, true),
                Event::new(&g_hi, Direction::Either, true),
            ];
            // A stroke-limited valve's command is clamped to its range, so its position never
            // crosses the ends: no switches to locate, the mode is read off the state.
            let stroked = cfg.valve.open_time.is_some() || cfg.valve.close_time.is_some();
            let events: &[Event<'_, N>] = if stroked { &[] } else { &all_events };
            let mut mode = cfg.valve.mode_of(s0[X]);
            sys.mode = if stroked { None } else { Some(mode) };
            // No algebraic loop where the sensor reads a state (the duct flow, a user's plant).
            let duct = matches!(
                cfg.plant,
                Plant::Coupled(CoupledPlant {
                    measure: Measurement::Duct,
                    ..
                }) | Plant::Custom(_)
            );
            let mut stepper = Dopri5::new(&sys, 0.0, s0, cfg.t_end, opts)?;
            let mut detector = EventDetector::new(events, 0.0, &s0);
            let mut hits = Vec::new();
            let mut bi = 0;
            while stepper.t() < cfg.t_end {
                let (tb, flags) = breaks[bi];
                let seg = *stepper.step(&sys, tb)?;
                let c_end: &[f64; CONTROLLER_STATES] = seg.y1[C0..C0 + CONTROLLER_STATES]
                    .try_into()
                    .unwrap_or(&[0.0; CONTROLLER_STATES]);
                let k_end = controller.gains(c_end);
                check_gains(seg.t1, k_end)?;
                // The algebraic loop u (1 − slope q) = …: only in the valve's linear region with a
                // live measurement; cheap when the controller tells its slope.
                let in_loop = mode == ValveMode::Linear
                    && sys.u_held.is_none()
                    && !sys.faults.failsafe
                    && sys.faults.hold.is_none()
                    && !duct;
                if in_loop {
                    let denominator = match controller.ydot_slope(c_end) {
                        Some(slope) => 1.0 - slope / cfg.valve.tau,
                        None => sys.evaluate(seg.t1, &seg.y1).denominator,
                    };
                    if denominator.abs() < 1e-6 {
                        return Err(SurgeError::SingularAlgebraicLoop {
                            t: seg.t1,
                            denominator,
                            k3: k_end[2],
                        });
                    }
                }
                hits.clear();
                if let Some(hit) = detector.process(events, &seg, &mut hits) {
                    if !keep {
                        segments.clear();
                    }
                    segments.push(segment(&seg.truncated(hit.t), &sys, Some(mode)));
                    let new_mode = match (hit.index, mode) {
                        (0, ValveMode::Low) => ValveMode::Linear,
                        (0, _) => ValveMode::Low,
                        (_, ValveMode::High) => ValveMode::Linear,
                        (_, _) => ValveMode::High,
                    };
                    switches.push(SwitchEvent {
                        t: hit.t,
                        from: mode,
                        to: new_mode,
                    });
                    mode = new_mode;
                    sys.mode = Some(mode);
                    let mut y = hit.y;
                    // Put x exactly on the boundary it crossed.
                    y[X] = if hit.index == 0 { lo } else { hi };
                    stepper.restart(&sys, hit.t, y, cfg.t_end)?;
                    detector = EventDetector::new(events, hit.t, &y);
                    let side = match (hit.index, mode) {
                        (0, ValveMode::Low) | (1, ValveMode::Linear) => -f64::MIN_POSITIVE,
                        _ => f64::MIN_POSITIVE,
                    };
                    detector.set_last(hit.index, side);
                    continue;
                }
                if !keep {
                    segments.clear();
                }
                segments.push(segment(&seg, &sys, Some(mode)));
                check_stored(segments.len(), seg.t1)?;
                if cfg.faults.valve_stuck_at.is_some() {
                    watch(seg.t1, &sys.evaluate(seg.t1, &seg.y1), &mut faults);
                }
                if seg.t1 >= tb && bi + 1 < breaks.len() {
                    bi += 1;
                    let mut y = seg.y1;
                    sys.faults = fault_state(seg.t1, &y, &sys, &mut faults);
                    scans.at(&mut sys, seg.t1, &mut y, flags, false);
                    stepper.restart(&sys, seg.t1, y, cfg.t_end)?;
                }
            }
            stats = stepper.stats();
        }
    }
    let (detections, latched_at) = match scans.detector {
        Some(d) => (d.detections, d.latched_at),
        None => (vec![], None),
    };
    Ok(RawRun {
        segments,
        switches,
        stats,
        faults,
        detections,
        latched_at,
        td0,
    })
}

impl LoopResponse {
    /// The controller's states at the end of the run.
    pub fn final_controller_state(&self) -> [f64; CONTROLLER_STATES] {
        self.segments
            .last()
            .map(|s| {
                s.seg.y1[C0..C0 + CONTROLLER_STATES]
                    .try_into()
                    .unwrap_or([0.0; CONTROLLER_STATES])
            })
            .unwrap_or([0.0; CONTROLLER_STATES])
    }

    /// Every signal on a uniform grid of spacing `dt` (plus the final time).
    pub fn sample<K: Controller>(
        &self,
        cfg: &LoopConfig,
        controller: &K,
        dt: f64,
    ) -> Result<Vec<LoopSample>> {
        let mut out = Vec::new();
        self.for_each_sample(cfg, controller, dt, |s| {
            out.push(*s);
            Ok(())
        })?;
        Ok(out)
    }

    /// Visit every signal on a uniform grid of spacing `dt` (plus the final time) without
    /// collecting them (for streaming a long trajectory to a file). `f` may stop the walk with
    /// an error.
    pub fn for_each_sample<K: Controller>(
        &self,
        cfg: &LoopConfig,
        controller: &K,
        dt: f64,
        mut f: impl FnMut(&LoopSample) -> Result<()>,
    ) -> Result<()> {
        require_positive("dt", dt)?;
        let t_end = self.segments.last().map(|s| s.seg.t1).unwrap_or(0.0);
        let n = (t_end / dt + 1e-9).floor() as usize;
        let mut k = 0;
        let mut last_t = f64::NEG_INFINITY;
        for i in 0..=n {
            let t = (i as f64 * dt).min(t_end);
            while k + 1 < self.segments.len() && self.segments[k].seg.t1 < t {
                k += 1;
            }
            let ls = &self.segments[k];
            let sys = stored_system(cfg, controller, ls, self.drive_torque0);
            f(&sys.evaluate(t, &ls.seg.eval(t)).sample)?;
            last_t = t;
        }
        if t_end - last_t > 1e-9 * dt {
            f(&self.last)?;
        }
        Ok(())
    }

    /// Every signal at one time `t` of the run (clamped to the run).
    pub fn sample_at<K: Controller>(
        &self,
        cfg: &LoopConfig,
        controller: &K,
        t: f64,
    ) -> Result<LoopSample> {
        require_finite("t", t)?;
        let k = self
            .segments
            .partition_point(|s| s.seg.t1 < t)
            .min(self.segments.len().saturating_sub(1));
        let ls = self.segments.get(k).ok_or(SurgeError::InvalidData {
            name: "run".into(),
            reason: "no steps".into(),
        })?;
        let t = t.clamp(ls.seg.t0, ls.seg.t1);
        let sys = stored_system(cfg, controller, ls, self.drive_torque0);
        Ok(sys.evaluate(t, &ls.seg.eval(t)).sample)
    }
}
