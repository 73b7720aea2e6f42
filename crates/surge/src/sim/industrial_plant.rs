//! The loop around a plant with states of its own (docs/model.md §11–12, §16): the plant's
//! equations at `(t, s)` (the coupled compressor on its industrial path, a plant of your own;
//! `sim/plants/`), then one path for all of them: the transmitter, the command and the valve.

use super::loop_sample::LoopSample;
use super::plant::PlantInputs;
use super::plant::PlantOutputs;
use super::plants::PLANT_STATES;
use super::shared_plant::PlantKind;
use super::system::{Evaluated, Layout, LoopSystem, X, controller_states};
use crate::control::{Controller, Signals, ValveMode};

impl<K: Controller + ?Sized, const N: usize> LoopSystem<'_, K, N> {
    /// Every signal and rate of a plant with states of its own at `(t, s)` (out of line: the
    /// paper's loop, the hot path of the benchmarks, stays small).
    #[inline(never)]
    pub(crate) fn evaluate_industrial(&self, t: f64, s: &[f64; N]) -> Evaluated {
        let (at, r) = self.plant_inputs(t, s);
        let mut state = [0.0; PLANT_STATES];
        let k = self.slots.gather(s, &mut state);
        let mut rates = [0.0; PLANT_STATES];
        let out = match self.plant {
            PlantKind::Coupled(c) => c.evaluate_industrial(&at, &state[..k], &mut rates[..k]),
            PlantKind::Other(u) => u.evaluate(&at, &state[..k], &mut rates[..k]),
            // The industrial path is not taken on the paper's loop (LoopConfig::is_industrial).
            PlantKind::Paper => return self.unreachable_paper(t, s),
        };
        self.duct_measured(t, s, &at, r, &out, &rates)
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
        out: &PlantOutputs,
        rates: &[f64; PLANT_STATES],
    ) -> Evaluated {
        let cfg = self.cfg;
        let valve = &cfg.valve;
        let x = s[X];
        // The shaft's rates and the further states' (their unused slots are zero).
        const NS: usize = crate::network::NETWORK_STATES;
        let (dn, dgov, net): (f64, f64, [f64; NS]) = if self.slots.shaft && Layout::<N>::SHAFT {
            (rates[2], rates[3], rates[4..4 + NS].try_into().unwrap())
        } else {
            (0.0, 0.0, rates[2..2 + NS].try_into().unwrap())
        };
        let c = controller_states(self.controller, s);
        let (y_true, ydot_true) = (out.measured.y, out.measured.rate);
        let (y_read, ydot_read, per_read) = match &cfg.sensor {
            None => (y_true, ydot_true, out.measured.per_recycle),
            Some(sensor) => {
                let k = sensor.0.slope(t, y_true);
                (
                    sensor.0.measure(t, y_true),
                    k * ydot_true + sensor.0.time_rate(t, y_true),
                    k * out.measured.per_recycle,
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
            psi: out.psi,
            n: out.speed,
            surges: self.surges,
            scan: cfg.sample_time,
        };
        let (u, denominator) = if self.faults.failsafe {
            (cfg.faults.failsafe_command, 1.0)
        } else if out.valve_open {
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
        let ydot_true = if linear && out.measured.per_recycle != 0.0 {
            ydot_true + out.measured.per_recycle * xdot
        } else {
            ydot_true
        };
        let (k, ym) = self.named.read(c);
        Evaluated {
            sample: LoopSample {
                ym,
                t,
                d: at.d.0,
                x,
                co: out.co,
                y: y_true,
                u,
                k1: k[0],
                k2: k[1],
                k3: k[2],
                phi: out.phi,
                psi: out.psi,
                r,
                n: out.speed,
            },
            ydot: ydot_true,
            denominator,
            dphi: rates[0],
            dpsi: rates[1],
            signals,
            xdot,
            dn,
            dgov,
            net,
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
