//! The loop's right-hand side: the state layout, the paper's and the coupled plant's
//! equations, the control law solved in the loop, and the initial state.

use super::config::*;
use super::trajectory::*;
use crate::control::{Controller, LoopStart, MAX_CONTROLLER_STATES, Signals, ValveMode};
use crate::error::{Result, SurgeError};
use crate::ode::{OdeSystem, find_root};

/// The width of a stored loop state: `[x, y_m, y_m', ∫e², c_0..c_15, phi, psi, N, ∫(N_0 − N)]`
/// (the controller's states from `c_0`, as many as it carries; unused entries are zero).
pub const LOOP_STATES: usize = C0 + MAX_CONTROLLER_STATES + 4;
/// The controller slots of a narrow loop (the built-in controllers carry at most 6).
const NARROW_SLOTS: usize = 6;
/// A narrow loop without a shaft: `[x, y_m, y_m', ∫e², c_0..c_5, phi, psi]`.
pub(crate) const CORE_STATES: usize = C0 + NARROW_SLOTS + 2;
/// A narrow loop with a shaft: `[.., phi, psi, N, ∫(N_0 − N)]`.
pub(crate) const SHAFT_STATES: usize = CORE_STATES + 2;
pub(crate) const X: usize = 0;
pub(crate) const YM: usize = 1;
pub(crate) const YMD: usize = 2;
pub(crate) const ISE: usize = 3;
pub(crate) const C0: usize = 4;

/// Where each state sits in a loop state of width `N` (a narrow loop, [`CORE_STATES`] or
/// [`SHAFT_STATES`], or the wide one, [`LOOP_STATES`], for a controller with more than 6 states
/// and for storage). A narrow loop keeps 6 controller slots whatever its controller carries:
/// DOPRI5's error norm is an RMS over the states, so the slots fix the step sequences (and every
/// number recorded from them) of the built-in controllers.
pub(crate) struct Layout<const N: usize>;

impl<const N: usize> Layout<N> {
    /// Slots for the controller's states.
    pub const SLOTS: usize = if N == LOOP_STATES {
        MAX_CONTROLLER_STATES
    } else {
        NARROW_SLOTS
    };
    pub const PHI: usize = C0 + Self::SLOTS;
    pub const PSI: usize = Self::PHI + 1;
    pub const SPEED: usize = Self::PSI + 1;
    pub const GOV: usize = Self::SPEED + 1;
    /// Whether the layout has the shaft's two states.
    pub const SHAFT: bool = N > Self::GOV;
}

/// The loop width for a controller with `states` states: narrow when it fits.
pub(crate) fn loop_width(states: usize, shaft: bool) -> Result<usize> {
    if states > MAX_CONTROLLER_STATES {
        return Err(SurgeError::invalid(
            "controller states",
            states as f64,
            format!("a controller may carry at most {MAX_CONTROLLER_STATES} states"),
        ));
    }
    Ok(match (states <= NARROW_SLOTS, shaft) {
        (true, false) => CORE_STATES,
        (true, true) => SHAFT_STATES,
        (false, _) => LOOP_STATES,
    })
}

/// The controller's states in a loop state.
#[inline(always)]
pub(crate) fn controller_states<'s, K: Controller + ?Sized>(
    controller: &K,
    s: &'s [f64],
) -> &'s [f64] {
    &s[C0..C0 + controller.states()]
}

/// The loop's right-hand side for one valve mode (or the state-determined mode).
pub(crate) struct LoopSystem<'a, K: ?Sized, const N: usize> {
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
    /// `1/tau_v`, and the lag disturbance's `(target, 1/tau)` (computed once per run).
    pub inv: Inverses,
}

/// The loop's reciprocals, computed once when its system is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Inverses {
    pub tau_v: f64,
    pub lag: Option<(f64, f64)>,
}

impl Inverses {
    pub fn of(cfg: &LoopConfig) -> Self {
        Inverses {
            tau_v: 1.0 / cfg.valve.tau,
            lag: match cfg.disturbance {
                crate::control::Profile::Lag { target, tau } => Some((target, 1.0 / tau)),
                _ => None,
            },
        }
    }
}

impl<K: ?Sized, const N: usize> Clone for LoopSystem<'_, K, N> {
    fn clone(&self) -> Self {
        *self
    }
}

// Every field is a reference or plain data, whatever `K` is.
impl<K: ?Sized, const N: usize> Copy for LoopSystem<'_, K, N> {}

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

/// The profiles and the valve at one instant; the valve's flow rate is `x_term + q u`.
#[derive(Clone, Copy)]
struct ValvePoint {
    d: f64,
    dd: f64,
    r: f64,
    x: f64,
    mode: ValveMode,
    co: f64,
    inv_tau: f64,
    q: f64,
    x_term: f64,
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

impl<K: Controller + ?Sized, const N: usize> LoopSystem<'_, K, N> {
    // Always inlined into the right-hand side, so that the signals it does not need are never built.
    #[inline(always)]
    pub fn evaluate(&self, t: f64, s: &[f64; N]) -> Evaluated {
        if self.industrial {
            return self.evaluate_industrial(t, s);
        }
        self.evaluate_core(t, s)
    }

    /// The profiles and the valve at `(t, s)`: what every non-industrial path starts from.
    #[inline(always)]
    fn valve_point(&self, t: f64, s: &[f64; N]) -> ValvePoint {
        let cfg = self.cfg;
        let valve = &cfg.valve;
        let (d, dd) = match self.inv.lag {
            Some((target, inv)) => crate::control::Profile::lag_at(target, inv, self.d0, t),
            None => cfg.disturbance.value(self.d0, t),
        };
        let x = s[X];
        let mode = self.mode.unwrap_or_else(|| valve.mode_of(x));
        let inv_tau = self.inv.tau_v;
        let (q, x_term) = if mode == ValveMode::Linear {
            (inv_tau, -x * inv_tau)
        } else {
            (0.0, 0.0)
        };
        ValvePoint {
            d,
            dd,
            r: cfg.reference.value(t),
            x,
            mode,
            co: match mode {
                ValveMode::Low => valve.co_min,
                ValveMode::High => valve.co_max,
                ValveMode::Linear => x,
            },
            inv_tau,
            q,
            x_term,
        }
    }

    /// What the controller sees at `(t, s)`, reading `y`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn signals(
        &self,
        t: f64,
        s: &[f64; N],
        vp: &ValvePoint,
        y: f64,
        psi: f64,
        n: f64,
        frozen: bool,
    ) -> Signals {
        let valve = &self.cfg.valve;
        Signals {
            t,
            r: vp.r,
            y,
            ym: s[YM],
            x: vp.x,
            mode: vp.mode,
            tau_v: valve.tau,
            inv_tau_v: vp.inv_tau,
            limits: (valve.co_min, valve.co_max),
            frozen,
            psi,
            n,
            surges: self.surges,
            scan: self.cfg.sample_time,
        }
    }

    /// The paper's loop and the coupled plant (kept free of the industrial branches).
    #[inline(always)]
    fn evaluate_core(&self, t: f64, s: &[f64; N]) -> Evaluated {
        let cfg = self.cfg;
        let vp = self.valve_point(t, s);
        let ValvePoint {
            d,
            dd,
            r,
            x,
            co,
            q,
            x_term,
            ..
        } = vp;
        // y' = p + q u
        let (y, p, phi, psi, dphi, dpsi) = match &cfg.plant {
            Plant::Paper | Plant::Custom(_) => (d + co, dd + x_term, d + co, 0.0, 0.0, 0.0),
            Plant::Coupled(plant) => {
                let (n, dn) = plant.speed_at(t);
                let family = &plant.characteristic;
                let b = plant.b * n;
                let (phi, psi) = (s[Layout::<N>::PHI], s[Layout::<N>::PSI]);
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
        let c = controller_states(self.controller, s);
        // What the controller sees: the transmitter's reading of y (its y' through the reading's
        // slope), or the held last good value.
        let (y_read, p, q) = match &cfg.sensor {
            None => (y, p, q),
            Some(sensor) => {
                let k = sensor.0.slope(t, y);
                (
                    sensor.0.measure(t, y),
                    k * p + sensor.0.time_rate(t, y),
                    k * q,
                )
            }
        };
        let (y_meas, p, q) = match self.faults.hold {
            Some(v) => (v, 0.0, 0.0),
            None => (y_read, p, q),
        };
        let n = match &cfg.plant {
            Plant::Paper | Plant::Custom(_) => 1.0,
            Plant::Coupled(p) => p.speed_at(t).0,
        };
        let signals = self.signals(t, s, &vp, y_meas, psi, n, self.faults.failsafe);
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

impl<K: Controller + ?Sized, const N: usize> OdeSystem<N> for LoopSystem<'_, K, N> {
    // Inlined into the steppers: the paper's loop is small; the other paths stay out of line.
    #[inline(always)]
    fn rhs(&self, t: f64, s: &[f64; N], ds: &mut [f64; N]) {
        if !self.industrial && self.is_lean() {
            self.rhs_paper(t, s, ds)
        } else {
            self.rhs_general(t, s, ds)
        }
    }
}

impl<K: Controller + ?Sized, const N: usize> LoopSystem<'_, K, N> {
    /// Every path but [`LoopSystem::rhs_paper`]'s.
    #[inline(never)]
    fn rhs_general(&self, t: f64, s: &[f64; N], ds: &mut [f64; N]) {
        if self.industrial {
            return self.rhs_of(self.evaluate_industrial(t, s), s, ds);
        }
        let ev = self.evaluate_core(t, s);
        let u = if ev.denominator.abs() < 1e-9 {
            f64::NAN
        } else {
            ev.sample.u
        };
        let rm = &self.cfg.reference_model;
        ds[X] = if self.faults.stuck {
            0.0
        } else {
            (u - s[X]) * ev.signals.inv_tau_v
        };
        ds[YM] = s[YMD];
        ds[YMD] = rm.wn2 * (ev.sample.r - s[YM]) - rm.two_zeta_wn * s[YMD];
        let e = ev.sample.r - ev.sample.y;
        ds[ISE] = e * e;
        self.controller_rates(&ev, u, s, ds);
    }
}

impl<K: Controller + ?Sized, const N: usize> LoopSystem<'_, K, N> {
    /// The paper's loop under continuous control with a live, direct measurement: the
    /// benchmarks' hot path, which needs no signal but the rates.
    #[inline(always)]
    fn is_lean(&self) -> bool {
        matches!(self.cfg.plant, Plant::Paper)
            && self.cfg.sensor.is_none()
            && self.u_held.is_none()
            && self.faults.hold.is_none()
            && !self.faults.failsafe
    }

    /// The rates of [`LoopSystem::is_lean`]'s loop: the same arithmetic as
    /// [`LoopSystem::evaluate_core`] for the paper's plant, in the same order (so the same bits),
    /// without the signals only a recorded sample needs.
    #[inline(always)]
    fn rhs_paper(&self, t: f64, s: &[f64; N], ds: &mut [f64; N]) {
        let cfg = self.cfg;
        let vp = self.valve_point(t, s);
        let ValvePoint {
            d,
            dd,
            r,
            x,
            co,
            inv_tau,
            q,
            x_term,
            ..
        } = vp;
        let (y, p) = (d + co, dd + x_term);
        let k = self.controller.states();
        let c = &s[C0..C0 + k];
        let signals = self.signals(t, s, &vp, y, 0.0, 1.0, false);
        let law = self.controller.law(&signals, c);
        let denominator = 1.0 - law.slope * q;
        let u = (law.offset + law.slope * p) / denominator;
        let ydot = p + q * u;
        let u = if denominator.abs() < 1e-9 {
            f64::NAN
        } else {
            u
        };
        ds[X] = if self.faults.stuck {
            0.0
        } else {
            (u - x) * inv_tau
        };
        let rm = &cfg.reference_model;
        ds[YM] = s[YMD];
        ds[YMD] = rm.wn2 * (r - s[YM]) - rm.two_zeta_wn * s[YMD];
        let e = r - y;
        ds[ISE] = e * e;
        let (dc, unused) = ds[C0..C0 + Layout::<N>::SLOTS].split_at_mut(k);
        self.controller.derivatives(&signals, ydot, u, c, dc);
        unused.fill(0.0);
        ds[Layout::<N>::PHI] = 0.0;
        ds[Layout::<N>::PSI] = 0.0;
    }

    /// The rates of the industrial paths (the valve's own rate, the shaft's states).
    #[inline(never)]
    fn rhs_of(&self, ev: Evaluated, s: &[f64; N], ds: &mut [f64; N]) {
        let rm = &self.cfg.reference_model;
        ds[X] = if self.faults.stuck { 0.0 } else { ev.xdot };
        ds[YM] = s[YMD];
        ds[YMD] = rm.wn2 * (ev.sample.r - s[YM]) - rm.two_zeta_wn * s[YMD];
        let e = ev.sample.r - ev.sample.y;
        ds[ISE] = e * e;
        self.controller_rates(&ev, ev.sample.u, s, ds);
        if Layout::<N>::SHAFT {
            ds[Layout::<N>::SPEED] = ev.dn;
            ds[Layout::<N>::GOV] = ev.dgov;
        }
    }

    /// The controller's rates (its unused slots at zero) and the plant's two.
    #[inline(always)]
    fn controller_rates(&self, ev: &Evaluated, u: f64, s: &[f64; N], ds: &mut [f64; N]) {
        let k = self.controller.states();
        let (c, dc) = (&s[C0..C0 + k], &mut ds[C0..C0 + Layout::<N>::SLOTS]);
        let (dc, unused) = dc.split_at_mut(k);
        self.controller.derivatives(&ev.signals, ev.ydot, u, c, dc);
        unused.fill(0.0);
        ds[Layout::<N>::PHI] = ev.dphi;
        ds[Layout::<N>::PSI] = ev.dpsi;
    }
}

/// The initial loop state for a preset, and the steady drive torque (0 without a shaft).
pub(crate) fn initial_state<K: Controller, const N: usize>(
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
            s[Layout::<N>::PHI] = rest[0];
            s[Layout::<N>::PSI] = rest[1];
            rest[0]
        }
        Plant::Coupled(p) => {
            let n0 = p.speed0;
            if Layout::<N>::SHAFT && p.shaft.is_some() {
                s[Layout::<N>::SPEED] = n0;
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
                        phi - g * (psi - pb).max(0.0).sqrt()
                            - cfg.recycle_flow(cfg.valve.mode_of(0.0), 0.0, psi)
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
                s[Layout::<N>::PHI] = phi;
                s[Layout::<N>::PSI] = psi_at(phi);
                if let Some(sh) = &p.shaft {
                    td0 = sh.compressor_torque(phi, s[Layout::<N>::PSI], n0) + sh.load_torque(n0);
                }
                if industrial {
                    phi
                } else {
                    let g = d0 / psi_d.sqrt();
                    g * s[Layout::<N>::PSI].sqrt() + co0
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
    let k = controller.states();
    controller.initial_state(&start, &mut s[C0..C0 + k]);
    Ok((s, td0))
}
