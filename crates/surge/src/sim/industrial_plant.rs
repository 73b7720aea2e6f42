//! The loop around a plant with states of its own (docs/model.md §11–12, §16): the plant's
//! equations at `(t, s)` (the coupled compressor on its industrial path, a plant of your own;
//! `sim/plants/`), then one path for all of them: the transmitter, the command and the valve.

use super::config::Plant;
use super::loop_sample::LoopSample;
use super::plants::{PlantEquations, PlantInputs, PlantPoint};
use super::system::{Evaluated, LoopSystem, X, controller_states};
use crate::control::{Controller, Signals, ValveMode};

impl<K: Controller + ?Sized, const N: usize> LoopSystem<'_, K, N> {
    /// Every signal and rate of a plant with states of its own at `(t, s)` (out of line: the
    /// paper's loop, the hot path of the benchmarks, stays small).
    #[inline(never)]
    pub(crate) fn evaluate_industrial(&self, t: f64, s: &[f64; N]) -> Evaluated {
        let (at, r) = self.plant_inputs(t, s);
        let p = match &self.cfg.plant {
            Plant::Coupled(p) => p.point(&at, s),
            Plant::Custom(u) => u.point(&at, s),
            // The industrial path is not taken on the paper's loop (LoopConfig::is_industrial).
            Plant::Paper => return self.unreachable_paper(t, s),
        };
        self.duct_measured(t, s, &at, r, p)
    }

    /// What the plant is handed at `(t, s)` (the upstream flow and its rate, the valve's
    /// position and its mode), and the reference.
    #[inline(always)]
    pub(crate) fn plant_inputs(&self, t: f64, s: &[f64; N]) -> (PlantInputs<'_>, f64) {
        let cfg = self.cfg;
        let x = s[X];
        (
            PlantInputs {
                t,
                d: cfg.disturbance.value(self.d0, t),
                x,
                mode: self.mode.unwrap_or_else(|| cfg.valve.mode_of(x)),
                cfg,
                td0: self.td0,
            },
            cfg.reference.value(t),
        )
    }

    /// What follows a duct-measured plant's rates: what the controller sees (the measured flow,
    /// or the value a dropout holds), the command (fail-safe, shutdown-open, held or the law),
    /// the valve's rate, and every signal.
    #[inline(always)]
    fn duct_measured(
        &self,
        t: f64,
        s: &[f64; N],
        at: &PlantInputs<'_>,
        r: f64,
        p: PlantPoint,
    ) -> Evaluated {
        let cfg = self.cfg;
        let valve = &cfg.valve;
        let x = s[X];
        let [dphi, dpsi, dn, dgov] = p.rates;
        let c = controller_states(self.controller, s);
        let (y_true, ydot_true) = p.measured;
        let (y_read, ydot_read, per_read) = match &cfg.sensor {
            None => (y_true, ydot_true, p.per_recycle),
            Some(sensor) => {
                let k = sensor.0.slope(t, y_true);
                (
                    sensor.0.measure(t, y_true),
                    k * ydot_true + sensor.0.time_rate(t, y_true),
                    k * p.per_recycle,
                )
            }
        };
        let (y_meas, ydot, per_meas) = match self.faults.hold {
            Some(v) => (v, 0.0, 0.0),
            None => (y_read, ydot_read, per_read),
        };
        // A measurement that passes the recycle flow: with the paper's valve in its linear range
        // `co' = x' = (u − x)/tau`, so `y' = p + q u` as in the paper's loop.
        let inv_tau = 1.0 / valve.tau;
        let linear = at.mode == ValveMode::Linear;
        let (p_meas, q_meas) = if linear && per_meas != 0.0 {
            (ydot - per_meas * x * inv_tau, per_meas * inv_tau)
        } else {
            (ydot, 0.0)
        };
        let signals = Signals {
            t,
            r,
            y: y_meas,
            x,
            mode: at.mode,
            tau_v: valve.tau,
            inv_tau_v: inv_tau,
            limits: (valve.co_min, valve.co_max),
            frozen: self.faults.failsafe,
            psi: p.psi,
            n: p.n,
            surges: self.surges,
            scan: cfg.sample_time,
        };
        let (u, denominator) = if self.faults.failsafe {
            (cfg.faults.failsafe_command, 1.0)
        } else if p.open_valve {
            (valve.co_max, 1.0)
        } else {
            match self.u_held {
                Some(u) => (u, 1.0),
                None => {
                    let law = self.controller.law(&signals, c);
                    let den = 1.0 - law.slope * q_meas;
                    ((law.offset + law.slope * p_meas) / den, den)
                }
            }
        };
        // A singular algebraic loop has no command: the rates go NaN and the step is refused.
        let u_rate = if denominator.abs() < 1e-9 {
            f64::NAN
        } else {
            u
        };
        let xdot = match &cfg.actuator {
            None => valve.rate(u_rate, x).0,
            Some(a) => a.0.rate(t, x, u_rate),
        };
        // The true flow's rate, the recycle flow's part included.
        let ydot_true = if linear && p.per_recycle != 0.0 {
            ydot_true + p.per_recycle * xdot
        } else {
            ydot_true
        };
        let k = self.controller.gains(c);
        Evaluated {
            sample: LoopSample {
                ym: self.controller.reference_output(c),
                t,
                d: at.d.0,
                x,
                co: p.co,
                y: y_true,
                u,
                k1: k[0],
                k2: k[1],
                k3: k[2],
                phi: p.phi,
                psi: p.psi,
                r,
                n: p.n,
            },
            ydot: ydot_true,
            denominator,
            dphi,
            dpsi,
            signals,
            xdot,
            dn,
            dgov,
            net: p.net,
        }
    }

    /// The paper's path, for a configuration that is not industrial after all.
    #[cold]
    fn unreachable_paper(&self, t: f64, s: &[f64; N]) -> Evaluated {
        LoopSystem {
            industrial: false,
            ..*self
        }
        .evaluate(t, s)
    }
}
