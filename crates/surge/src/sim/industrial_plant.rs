//! The coupled plant's industrial path (docs/model.md §11–12): the rotor speed as a state, the
//! process outflow through a check valve against a back pressure, and the industrial recycle
//! valve (stroke rates, characteristic, capacity). The sensor measures the compressor flow.

use super::config::Plant;
use super::loop_sample::LoopSample;
use super::system::{Evaluated, Layout, LoopSystem, X, controller_states};
use crate::control::{Controller, Signals, ValveMode};
use crate::network::NETWORK_STATES;

/// The process outflow through the check valve at a pressure difference `dp` over it:
/// `g sqrt(dp)`, laminar below `laminar` (see [`CoupledPlant::check_valve_laminar`](super::CoupledPlant::check_valve_laminar)), none
/// when `dp <= 0`.
///
/// ```
/// use surge::sim::check_valve_flow;
/// assert_eq!(check_valve_flow(2.0, 0.25, 0.0), 1.0);
/// assert_eq!(check_valve_flow(2.0, -0.25, 0.0), 0.0);
/// // Laminar below 0.01: half the difference passes 2 sqrt(0.01) · 0.5 · 2.5/2.
/// assert!((check_valve_flow(2.0, 0.005, 0.01) - 0.125).abs() < 1e-15);
/// ```
#[inline]
pub fn check_valve_flow(g: f64, dp: f64, laminar: f64) -> f64 {
    if dp <= 0.0 {
        0.0
    } else if dp >= laminar {
        g * dp.sqrt()
    } else {
        let x = dp / laminar;
        g * laminar.sqrt() * x * (3.0 - x) * 0.5
    }
}

/// The process throttle's opening `g`: it passes the upstream flow `d` at the compressor's rise
/// at `d` (speed `n`) against the process pressure `sink`.
#[inline]
fn throttle_opening(family: &crate::map::SpeedFamily, d: f64, n: f64, sink: f64) -> f64 {
    d / (family.eval(d, n).0 - sink).max(1e-12).sqrt()
}

/// Whether the shutdown logic holds the recycle valve open at `t` (after the trip and its delay).
#[inline]
fn recycle_held_open(plant: &super::CoupledPlant, t: f64) -> bool {
    plant
        .shaft
        .as_ref()
        .and_then(|sh| sh.drive.recycle_open_time())
        .is_some_and(|t_open| t >= t_open)
}

impl<K: Controller + ?Sized, const N: usize> LoopSystem<'_, K, N> {
    /// Every signal and rate of the industrial plant at `(t, s)` (out of line: the paper's
    /// loop, the hot path of the benchmarks, stays small).
    #[inline(never)]
    pub(crate) fn evaluate_industrial(&self, t: f64, s: &[f64; N]) -> Evaluated {
        let cfg = self.cfg;
        let ((d, _), r, x, mode) = self.inputs(t, s);
        let (phi, psi) = (s[Layout::<N>::PHI], s[Layout::<N>::PSI]);
        let plant = match &cfg.plant {
            Plant::Coupled(p) => p,
            Plant::Custom(u) => return self.evaluate_user(t, s, u),
            // The industrial path is not taken on the paper's loop (LoopConfig::is_industrial).
            Plant::Paper => return self.unreachable_paper(t, s),
        };
        // With a shaft the speed is a state and the process throttle keeps the opening it had
        // at the start speed; otherwise the speed follows its profile.
        let (n, n_throttle) = self.speeds(t, s, plant);
        let family = &plant.characteristic;
        if let Some(net) = &plant.network {
            return self.evaluate_network(t, s, plant, net, (n, n_throttle));
        }
        let b = plant.b; // speed enters once: through the fan-law family, B stays B_0
        let psi_c = family.eval(phi, n).0;
        let pb = plant.back_pressure;
        let g = throttle_opening(family, d, n_throttle, pb);
        let phi_t = check_valve_flow(g, psi - pb, plant.check_valve_laminar);
        let co = cfg.recycle_flow(mode, x, psi);
        let dphi = b * (psi_c - psi);
        let dpsi = (phi - phi_t - co) / b;
        let esd_open = recycle_held_open(plant, t);
        let (dn, dgov) = self.shaft_rates(t, s, plant, (phi, psi_c, n));
        self.duct_measured(
            t,
            s,
            DuctPoint {
                d,
                r,
                mode,
                co,
                phi,
                psi,
                n,
                rates: [dphi, dpsi, dn, dgov],
                open_valve: esd_open,
                net: [0.0; NETWORK_STATES],
                measured: (phi, dphi),
                per_recycle: 0.0,
            },
        )
    }

    /// The coupled plant on a network (docs/model.md §16): the network's balances in place of
    /// the plenum's; what the controller and the metrics see is the compressor's operating point
    /// (its flow and its pressure rise).
    #[inline(never)]
    fn evaluate_network(
        &self,
        t: f64,
        s: &[f64; N],
        plant: &super::CoupledPlant,
        net: &crate::network::Network,
        (n, n_throttle): (f64, f64),
    ) -> Evaluated {
        let ((d, _), r, _, mode) = self.inputs(t, s);
        let phi = s[Layout::<N>::PHI];
        let p = self.network_point(t, s, plant, net, (n, n_throttle));
        let esd_open = recycle_held_open(plant, t);
        let (dn, dgov) = self.shaft_rates(t, s, plant, (phi, p.psi_c, n));
        self.duct_measured(
            t,
            s,
            DuctPoint {
                d,
                r,
                mode,
                co: p.recycle,
                phi,
                psi: p.rise,
                n,
                rates: [p.dphi, p.dpsi, dn, dgov],
                open_valve: esd_open,
                net: p.own_rates,
                measured: p.measured,
                per_recycle: 0.0,
            },
        )
    }

    /// The network's pressures, flows and rates at `(t, s)` at the speed `n` (the throttle's
    /// opening at `n_throttle`).
    pub(crate) fn network_point(
        &self,
        t: f64,
        s: &[f64; N],
        plant: &super::CoupledPlant,
        net: &crate::network::Network,
        (n, n_throttle): (f64, f64),
    ) -> crate::network::NetworkPoint {
        let cfg = self.cfg;
        let ((d, _), _, x, mode) = self.inputs(t, s);
        let family = &plant.characteristic;
        let g = throttle_opening(family, d, n_throttle, net.sink_pressure());
        let none = [0.0; NETWORK_STATES];
        let own: &[f64] = if Layout::<N>::NETWORK {
            &s[Layout::<N>::NET0..Layout::<N>::NET0 + NETWORK_STATES]
        } else {
            &none
        };
        let at = crate::network::NetworkInputs {
            t,
            phi: s[Layout::<N>::PHI],
            psi: s[Layout::<N>::PSI],
            own,
            b: plant.b,
            throttle: g,
            trip: plant.shaft.as_ref().and_then(|sh| sh.drive.trip_time),
            laminar: plant.check_valve_laminar,
        };
        net.evaluate(
            &at,
            |q| family.eval(q, n).0,
            |dp| cfg.recycle_flow(mode, x, dp),
        )
    }

    /// The shaft's rates `(N', N_0 − N)` at the compressor's flow `phi`, rise `psi_c` and speed
    /// `n` (zeros without a shaft).
    #[inline]
    fn shaft_rates(
        &self,
        t: f64,
        s: &[f64; N],
        plant: &super::CoupledPlant,
        (phi, psi_c, n): (f64, f64, f64),
    ) -> (f64, f64) {
        match &plant.shaft {
            Some(sh) => {
                let gov = s.get(Layout::<N>::GOV).copied().unwrap_or(0.0);
                let tc = sh.compressor_torque(phi, psi_c, n);
                let td = sh.drive_torque(t, n, plant.speed0, gov, self.td0);
                (sh.speed_rate(td, tc, n), plant.speed0 - n)
            }
            None => (0.0, 0.0),
        }
    }

    /// The speed at `(t, s)` and the speed the process throttle's opening is set at.
    pub(crate) fn speeds(&self, t: f64, s: &[f64; N], plant: &super::CoupledPlant) -> (f64, f64) {
        match &plant.shaft {
            Some(_) => (
                s.get(Layout::<N>::SPEED).copied().unwrap_or(plant.speed0),
                plant.speed0,
            ),
            None => {
                let n = plant.speed_at(t).0;
                (n, n)
            }
        }
    }

    /// The upstream flow and its rate, the reference, the valve's position and its mode at
    /// `(t, s)`.
    #[inline(always)]
    fn inputs(&self, t: f64, s: &[f64; N]) -> ((f64, f64), f64, f64, ValveMode) {
        let cfg = self.cfg;
        let x = s[X];
        (
            cfg.disturbance.value(self.d0, t),
            cfg.reference.value(t),
            x,
            self.mode.unwrap_or_else(|| cfg.valve.mode_of(x)),
        )
    }

    /// A plant of your own: its first state is measured, its second is the valve's pressure,
    /// its extra states (if any) in the network slots.
    #[inline(never)]
    fn evaluate_user(&self, t: f64, s: &[f64; N], u: &super::UserPlant) -> Evaluated {
        let cfg = self.cfg;
        let ((d, dd), r, x, mode) = self.inputs(t, s);
        let k = if Layout::<N>::NETWORK {
            u.0.extra_states().min(NETWORK_STATES)
        } else {
            0
        };
        let mut state = [0.0; 2 + NETWORK_STATES];
        state[0] = s[Layout::<N>::PHI];
        state[1] = s[Layout::<N>::PSI];
        if k > 0 {
            state[2..2 + k].copy_from_slice(&s[Layout::<N>::NET0..Layout::<N>::NET0 + k]);
        }
        let co = cfg.recycle_flow(mode, x, state[1]);
        let mut rates = [0.0; 2 + NETWORK_STATES];
        u.0.rates_all(t, &state[..2 + k], d, co, &mut rates[..2 + k]);
        let mut net = [0.0; NETWORK_STATES];
        net[..k].copy_from_slice(&rates[2..2 + k]);
        let m =
            u.0.measured(t, &state[..2 + k], &rates[..2 + k], (d, dd), co);
        self.duct_measured(
            t,
            s,
            DuctPoint {
                d,
                r,
                mode,
                co,
                phi: state[0],
                psi: state[1],
                n: u.0.speed(&state[..2 + k]).unwrap_or(1.0),
                rates: [rates[0], rates[1], 0.0, 0.0],
                open_valve: false,
                net,
                measured: (m.y, m.rate),
                per_recycle: m.per_recycle,
            },
        )
    }

    /// What follows a duct-measured plant's rates: what the controller sees (the measured flow,
    /// or the value a dropout holds), the command (fail-safe, shutdown-open, held or the law),
    /// the valve's rate, and every signal.
    #[inline(always)]
    fn duct_measured(&self, t: f64, s: &[f64; N], p: DuctPoint) -> Evaluated {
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
        let linear = p.mode == ValveMode::Linear;
        let (p_meas, q_meas) = if linear && per_meas != 0.0 {
            (ydot - per_meas * x * inv_tau, per_meas * inv_tau)
        } else {
            (ydot, 0.0)
        };
        let signals = Signals {
            t,
            r: p.r,
            y: y_meas,
            x,
            mode: p.mode,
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
                d: p.d,
                x,
                co: p.co,
                y: y_true,
                u,
                k1: k[0],
                k2: k[1],
                k3: k[2],
                phi: p.phi,
                psi: p.psi,
                r: p.r,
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

/// A duct-measured plant at one instant: its flow, pressure, speed and rates.
struct DuctPoint {
    d: f64,
    r: f64,
    mode: ValveMode,
    co: f64,
    phi: f64,
    psi: f64,
    n: f64,
    /// `[phi', psi', N', (N_0 − N)]`.
    rates: [f64; 4],
    /// The shutdown logic holds the valve open.
    open_valve: bool,
    /// The rates of a network's own states.
    net: [f64; NETWORK_STATES],
    /// The flow the transmitter sits in and its rate with the recycle flow held (the
    /// compressor's, or a network's flow element).
    measured: (f64, f64),
    /// The measured flow's direct dependence on the recycle flow, `∂y/∂co` (a plant of your own
    /// that measures its outflow; the paper's valve, checked when the loop is built).
    per_recycle: f64,
}

#[cfg(test)]
mod tests {
    use super::check_valve_flow;

    #[test]
    fn the_laminar_check_valve_is_the_square_root_above_its_region_and_smooth_at_its_edge() {
        let (g, l) = (4.5, 1e-7);
        // The square-root law unchanged at and above the edge; no flow backwards.
        for dp in [1e-7, 2e-7, 1e-4, 0.3] {
            assert_eq!(check_valve_flow(g, dp, l), g * f64::sqrt(dp));
        }
        assert_eq!(check_valve_flow(g, -1e-3, l), 0.0);
        assert_eq!(check_valve_flow(g, 0.0, l), 0.0);
        assert_eq!(check_valve_flow(g, 0.5, 0.0), g * f64::sqrt(0.5));
        // Value and slope continuous at the edge: the slope of g sqrt(dp) there is g/(2 sqrt l).
        let h = 1e-13;
        let below = (check_valve_flow(g, l, l) - check_valve_flow(g, l - h, l)) / h;
        let slope = g / (2.0 * l.sqrt());
        assert!(
            (below / slope - 1.0).abs() < 1e-4,
            "{below} against {slope}"
        );
        // Increasing through the region, with a finite slope at zero (1.5 g/sqrt(l)).
        let mut last = 0.0;
        for k in 1..=100 {
            let q = check_valve_flow(g, l * k as f64 / 100.0, l);
            assert!(q > last);
            last = q;
        }
        let at_zero = check_valve_flow(g, 1e-15, l) / 1e-15;
        assert!((at_zero / (1.5 * g / l.sqrt()) - 1.0).abs() < 1e-6);
    }
}
