//! The coupled plant's industrial path (docs/model.md §11–12): the rotor speed as a state, the
//! process outflow through a check valve against a back pressure, and the industrial recycle
//! valve (stroke rates, characteristic, capacity). The sensor measures the compressor flow.

use super::config::Plant;
use super::system::{C0, Evaluated, GOV, LoopSystem, PHI, PSI, SPEED, X, YM};
use super::trajectory::LoopSample;
use crate::control::{CONTROLLER_STATES, Controller, Signals, ValveMode};

impl<K: Controller + ?Sized, const N: usize> LoopSystem<'_, K, N> {
    /// Every signal and rate of the industrial plant at `(t, s)` (out of line: the paper's
    /// loop, the hot path of the benchmarks, stays small).
    #[inline(never)]
    pub(crate) fn evaluate_industrial(&self, t: f64, s: &[f64; N]) -> Evaluated {
        let cfg = self.cfg;
        let valve = &cfg.valve;
        let (d, _) = cfg.disturbance.value(self.d0, t);
        let r = cfg.reference.value(t);
        let x = s[X];
        let mode = self.mode.unwrap_or_else(|| valve.mode_of(x));
        let (phi, psi) = (s[PHI], s[PSI]);
        let plant = match &cfg.plant {
            Plant::Coupled(p) => p,
            Plant::Custom(u) => return self.evaluate_user(t, s, u),
            // The industrial path is not taken on the paper's loop (LoopConfig::is_industrial).
            Plant::Paper => return self.unreachable_paper(t, s),
        };
        // With a shaft the speed is a state and the process throttle keeps the opening it had
        // at the start speed; otherwise the speed follows its profile.
        let (n, n_throttle) = match &plant.shaft {
            Some(_) => (s.get(SPEED).copied().unwrap_or(plant.speed0), plant.speed0),
            None => {
                let n = plant.speed_at(t).0;
                (n, n)
            }
        };
        let family = &plant.characteristic;
        let b = plant.b * n;
        let psi_c = family.eval(phi, n).0;
        let pb = plant.back_pressure;
        let psi_d = family.eval(d, n_throttle).0;
        let g = d / (psi_d - pb).max(1e-12).sqrt();
        let phi_t = g * (psi - pb).max(0.0).sqrt();
        let co = match mode {
            ValveMode::Low => valve.flow(valve.co_min, psi),
            ValveMode::High => valve.flow(valve.co_max, psi),
            ValveMode::Linear => valve.flow(x, psi),
        };
        let dphi = b * (psi_c - psi);
        let dpsi = (phi - phi_t - co) / b;
        let c: &[f64; CONTROLLER_STATES] = s[C0..C0 + CONTROLLER_STATES]
            .try_into()
            .unwrap_or(&[0.0; CONTROLLER_STATES]);
        let (y_meas, p) = match self.faults.hold {
            Some(v) => (v, 0.0),
            None => (phi, dphi),
        };
        let inv_tau = 1.0 / valve.tau;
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
            n,
            surges: self.surges,
            scan: cfg.sample_time,
        };
        let esd_open = plant
            .shaft
            .as_ref()
            .and_then(|sh| sh.drive.recycle_open_time())
            .is_some_and(|t_open| t >= t_open);
        let u = if self.faults.failsafe {
            cfg.faults.failsafe_command
        } else if esd_open {
            valve.co_max
        } else {
            match self.u_held {
                Some(u) => u,
                None => {
                    let law = self.controller.law(&signals, c);
                    law.offset + law.slope * p
                }
            }
        };
        let xdot = valve.rate(u, x).0;
        let (dn, dgov) = match &plant.shaft {
            Some(sh) => {
                let gov = s.get(GOV).copied().unwrap_or(0.0);
                let tc = sh.compressor_torque(phi, psi_c, n);
                let td = sh.drive_torque(t, n, plant.speed0, gov, self.td0);
                (sh.speed_rate(td, tc, n), plant.speed0 - n)
            }
            None => (0.0, 0.0),
        };
        let k = self.controller.gains(c);
        Evaluated {
            sample: LoopSample {
                t,
                d,
                x,
                co,
                y: phi,
                ym: s[YM],
                u,
                k1: k[0],
                k2: k[1],
                k3: k[2],
                phi,
                psi,
                r,
                n,
            },
            ydot: dphi,
            denominator: 1.0,
            dphi,
            dpsi,
            signals,
            xdot,
            dn,
            dgov,
        }
    }

    /// A plant of your own: its first state is measured, its second is the valve's pressure.
    #[inline(never)]
    fn evaluate_user(&self, t: f64, s: &[f64; N], u: &super::UserPlant) -> Evaluated {
        let cfg = self.cfg;
        let valve = &cfg.valve;
        let (d, _) = cfg.disturbance.value(self.d0, t);
        let r = cfg.reference.value(t);
        let x = s[X];
        let mode = self.mode.unwrap_or_else(|| valve.mode_of(x));
        let state = [s[PHI], s[PSI]];
        let co = match mode {
            ValveMode::Low => valve.flow(valve.co_min, state[1]),
            ValveMode::High => valve.flow(valve.co_max, state[1]),
            ValveMode::Linear => valve.flow(x, state[1]),
        };
        let rates = u.0.rates(t, state, d, co);
        let c: &[f64; CONTROLLER_STATES] = s[C0..C0 + CONTROLLER_STATES]
            .try_into()
            .unwrap_or(&[0.0; CONTROLLER_STATES]);
        let (y_meas, p) = match self.faults.hold {
            Some(v) => (v, 0.0),
            None => (state[0], rates[0]),
        };
        let signals = Signals {
            t,
            r,
            y: y_meas,
            ym: s[YM],
            x,
            mode,
            tau_v: valve.tau,
            inv_tau_v: 1.0 / valve.tau,
            limits: (valve.co_min, valve.co_max),
            frozen: self.faults.failsafe,
            psi: state[1],
            n: 1.0,
            surges: self.surges,
            scan: cfg.sample_time,
        };
        let command = if self.faults.failsafe {
            cfg.faults.failsafe_command
        } else {
            match self.u_held {
                Some(u) => u,
                None => {
                    let law = self.controller.law(&signals, c);
                    law.offset + law.slope * p
                }
            }
        };
        let k = self.controller.gains(c);
        Evaluated {
            sample: LoopSample {
                t,
                d,
                x,
                co,
                y: state[0],
                ym: s[YM],
                u: command,
                k1: k[0],
                k2: k[1],
                k3: k[2],
                phi: state[0],
                psi: state[1],
                r,
                n: 1.0,
            },
            ydot: rates[0],
            denominator: 1.0,
            dphi: rates[0],
            dpsi: rates[1],
            signals,
            xdot: valve.rate(command, x).0,
            dn: 0.0,
            dgov: 0.0,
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
