//! The loop's right-hand side: the paper's and the coupled plant's equations and the control
//! law solved in the loop (the industrial paths are in `industrial_plant.rs`).

use super::config::*;
pub(crate) use super::initial_state::initial_state;
pub(crate) use super::layout::*;
use super::loop_sample::LoopSample;
use super::plant::Plant;
use super::plants::PlantSlots;
use super::shared_plant::PlantKind;
use crate::control::{Controller, Signals, ValveMode};
use crate::ode::OdeSystem;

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
    /// The plant, recognised once, and where its states sit.
    pub plant: PlantKind<'a>,
    pub slots: PlantSlots,
    /// Where the controller's `k1, k2, k3` and `ym` sit among its states: found only for a
    /// system that reads stored steps ([`LoopSystem::reading`]); the integrating system's
    /// samples leave them NaN (nothing in a step reads them).
    pub named: NamedStates,
}

impl<'a, K: Controller + ?Sized, const N: usize> LoopSystem<'a, K, N> {
    /// The loop's right-hand side for `cfg` with `controller` from the upstream flow `d0` (and
    /// the drive's torque at rest `td0`), in the state-determined valve mode, without faults.
    pub(crate) fn new(cfg: &'a LoopConfig, controller: &'a K, d0: f64, td0: f64) -> Self {
        let plant = cfg.plant.kind();
        let industrial = cfg.is_industrial_plant(plant);
        LoopSystem {
            cfg,
            controller,
            mode: None,
            d0,
            u_held: None,
            faults: FaultState::default(),
            surges: 0,
            industrial,
            td0,
            inv: Inverses::of(cfg, industrial),
            plant,
            slots: plant_slots(plant),
            named: NamedStates::default(),
        }
    }

    /// [`LoopSystem::new`] for reading signals off stored steps: its samples carry the
    /// controller's `k1, k2, k3` and `ym` (found once, by name).
    pub(crate) fn reading(cfg: &'a LoopConfig, controller: &'a K, d0: f64, td0: f64) -> Self {
        LoopSystem {
            named: NamedStates::of(controller),
            ..Self::new(cfg, controller, d0, td0)
        }
    }
}

/// Where a plant's states sit in the loop's state.
pub(crate) fn plant_slots(plant: PlantKind<'_>) -> PlantSlots {
    match plant {
        PlantKind::Paper => PlantSlots::default(),
        PlantKind::Coupled(p) => PlantSlots::of(p.states(), p.shaft.is_some()),
        PlantKind::Other(u) => PlantSlots::of(u.states(), false),
    }
}

/// What the right-hand side reads of the case on every call, computed once when its system is
/// built: the reciprocals, a constant reference, whether the paper's lean path applies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Inverses {
    pub tau_v: f64,
    pub lag: Option<(f64, f64)>,
    /// The reference, where it is constant.
    pub r: Option<f64>,
    /// The paper's plant read directly (no transmitter) on the core path: the lean path's
    /// part that the case fixes ([`LoopSystem::is_lean`]).
    pub paper_direct: bool,
}

impl Inverses {
    pub fn of(cfg: &LoopConfig, industrial: bool) -> Self {
        Inverses {
            tau_v: 1.0 / cfg.valve.tau,
            lag: match cfg.disturbance {
                crate::control::Profile::Lag { target, tau } => Some((target, 1.0 / tau)),
                _ => None,
            },
            r: match cfg.reference {
                crate::control::Reference::Constant(r) => Some(r),
                _ => None,
            },
            paper_direct: !industrial && cfg.plant.is_paper() && cfg.sensor.is_none(),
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
    /// The rates of a network's own states.
    pub net: [f64; crate::network::NETWORK_STATES],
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
        let (d, dd) = match self.inv.lag {
            Some((target, inv)) => crate::control::Profile::lag_at(target, inv, self.d0, t),
            None => cfg.disturbance.value(self.d0, t),
        };
        let r = match self.inv.r {
            Some(r) => r,
            None => cfg.reference.value(t),
        };
        self.valve_point_at(d, dd, r, s)
    }

    /// [`LoopSystem::valve_point`] given the profiles' values: the upstream flow and its rate
    /// `(d, dd)` and the reference `r`.
    #[inline(always)]
    fn valve_point_at(&self, d: f64, dd: f64, r: f64, s: &[f64; N]) -> ValvePoint {
        let valve = &self.cfg.valve;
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
            r,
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
    fn signals(&self, t: f64, vp: &ValvePoint, y: f64, psi: f64, n: f64, frozen: bool) -> Signals {
        let valve = &self.cfg.valve;
        Signals {
            t,
            r: vp.r,
            y,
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
        let (y, p, q, phi, psi, dphi, dpsi, n) = match self.plant {
            PlantKind::Coupled(plant) => {
                let at = (s[Layout::<N>::PHI], s[Layout::<N>::PSI]);
                let c = plant.core_point(t, at, (d, dd), co, x_term, q);
                (c.y, c.p, c.q, c.phi, c.psi, c.dphi, c.dpsi, c.n)
            }
            _ => (d + co, dd + x_term, q, d + co, 0.0, 0.0, 0.0, 1.0),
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
        let signals = self.signals(t, &vp, y_meas, psi, n, self.faults.failsafe);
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
        let (k, ym) = self.named.read(c);
        Evaluated {
            sample: LoopSample {
                ym,
                t,
                d,
                x,
                co,
                y,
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
            net: [0.0; crate::network::NETWORK_STATES],
        }
    }
}

impl<K: Controller + ?Sized, const N: usize> OdeSystem<N> for LoopSystem<'_, K, N> {
    // Inlined into the steppers: the paper's loop is small; the other paths stay out of line.
    #[inline(always)]
    fn rhs(&self, t: f64, s: &[f64; N], ds: &mut [f64; N]) {
        if self.is_lean() {
            self.rhs_paper(t, s, ds)
        } else {
            self.rhs_general(t, s, ds)
        }
    }

    /// The slots the loop pads with: a controller's unused slots, the shaft's without a shaft, a
    /// network's beyond its own states, and the plant's two on the paper's loop.
    fn is_padding(&self, i: usize) -> bool {
        let k = C0 + self.controller.states();
        if (k..C0 + Layout::<N>::SLOTS).contains(&i) {
            return true;
        }
        let PlantSlots { shaft, own } = self.slots;
        let paper = matches!(self.plant, PlantKind::Paper);
        if paper && (i == Layout::<N>::PHI || i == Layout::<N>::PSI) {
            return true;
        }
        if Layout::<N>::SHAFT && !shaft && (i == Layout::<N>::SPEED || i == Layout::<N>::GOV) {
            return true;
        }
        N == NETWORK_WIDTH && i >= Layout::<N>::NET0 + own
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
        ds[X] = if self.faults.stuck {
            0.0
        } else {
            (u - s[X]) * ev.signals.inv_tau_v
        };
        self.controller_rates(&ev, u, s, ds);
    }
}

/// The paper's lean loop as the steppers integrate it ([`LoopSystem::is_lean`], its upstream
/// flow a lag and its reference constant): its rates alone, the profiles' values at hand. The
/// driver chooses it for a step or a jump while the loop is lean (what makes it so changes only
/// between steps). A branch inside the stepper's loop to code kept out of line (the general
/// rates, a profile of one's own), even one never taken, costs the lean rates their registers:
/// W2b 1.4x the hand-written floor with the branches, 1.1–1.2x without. The same arithmetic in
/// the same order as [`LoopSystem::rhs_paper`], so the same bits.
pub(crate) struct LeanPaper<'s, 'a, K: ?Sized, const N: usize> {
    sys: &'s LoopSystem<'a, K, N>,
    /// The lag's target and `1/tau`.
    lag: (f64, f64),
    r: f64,
}

impl<'s, 'a, K: Controller + ?Sized, const N: usize> LeanPaper<'s, 'a, K, N> {
    /// The lean loop of `sys`, if it is lean with a lag for its upstream flow and a constant
    /// reference.
    #[inline]
    pub(crate) fn of(sys: &'s LoopSystem<'a, K, N>) -> Option<Self> {
        match (sys.is_lean(), sys.inv.lag, sys.inv.r) {
            (true, Some(lag), Some(r)) => Some(LeanPaper { sys, lag, r }),
            _ => None,
        }
    }
}

impl<K: Controller + ?Sized, const N: usize> OdeSystem<N> for LeanPaper<'_, '_, K, N> {
    #[inline(always)]
    fn rhs(&self, t: f64, s: &[f64; N], ds: &mut [f64; N]) {
        let sys = self.sys;
        let (d, dd) = crate::control::Profile::lag_at(self.lag.0, self.lag.1, sys.d0, t);
        sys.paper_rates(t, sys.valve_point_at(d, dd, self.r, s), s, ds)
    }

    fn no_rate_depends_on(&self, i: usize) -> bool {
        self.sys.no_rate_depends_on(i)
    }

    fn is_padding(&self, i: usize) -> bool {
        self.sys.is_padding(i)
    }
}

impl<K: Controller + ?Sized, const N: usize> LoopSystem<'_, K, N> {
    /// The paper's loop under continuous control with a live, direct measurement: the
    /// benchmarks' hot path, which needs no signal but the rates.
    #[inline(always)]
    pub(crate) fn is_lean(&self) -> bool {
        self.inv.paper_direct
            && self.u_held.is_none()
            && self.faults.hold.is_none()
            && !self.faults.failsafe
    }

    /// The rates of [`LoopSystem::is_lean`]'s loop: the same arithmetic as
    /// [`LoopSystem::evaluate_core`] for the paper's plant, in the same order (so the same bits),
    /// without the signals only a recorded sample needs.
    #[inline(always)]
    fn rhs_paper(&self, t: f64, s: &[f64; N], ds: &mut [f64; N]) {
        self.paper_rates(t, self.valve_point(t, s), s, ds)
    }

    /// [`LoopSystem::rhs_paper`] from the valve's point `vp` at `(t, s)`.
    #[inline(always)]
    fn paper_rates(&self, t: f64, vp: ValvePoint, s: &[f64; N], ds: &mut [f64; N]) {
        let ValvePoint {
            d,
            dd,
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
        let signals = self.signals(t, &vp, y, 0.0, 1.0, false);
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
        let (dc, unused) = ds[C0..C0 + Layout::<N>::SLOTS].split_at_mut(k);
        self.controller.derivatives(&signals, ydot, u, c, dc);
        unused.fill(0.0);
        if Layout::<N>::PLANT {
            ds[Layout::<N>::PHI] = 0.0;
            ds[Layout::<N>::PSI] = 0.0;
        }
    }

    /// The rates of the industrial paths (the valve's own rate, the shaft's states).
    #[inline(never)]
    fn rhs_of(&self, ev: Evaluated, s: &[f64; N], ds: &mut [f64; N]) {
        ds[X] = if self.faults.stuck { 0.0 } else { ev.xdot };
        let u = if ev.denominator.abs() < 1e-9 {
            f64::NAN
        } else {
            ev.sample.u
        };
        self.controller_rates(&ev, u, s, ds);
        if Layout::<N>::SHAFT {
            ds[Layout::<N>::SPEED] = ev.dn;
            ds[Layout::<N>::GOV] = ev.dgov;
        }
        if N == NETWORK_WIDTH {
            ds[Layout::<N>::NET0..Layout::<N>::NET0 + crate::network::NETWORK_STATES]
                .copy_from_slice(&ev.net);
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
        if Layout::<N>::PLANT {
            ds[Layout::<N>::PHI] = ev.dphi;
            ds[Layout::<N>::PSI] = ev.dpsi;
        }
    }
}
