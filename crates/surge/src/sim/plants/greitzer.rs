//! Greitzer's compressor on its industrial path (docs/model.md §11–12, §16): the rotor speed as
//! a state, the process outflow through a check valve against a back pressure (or the piping
//! network in place of the one plenum), and the recycle valve's flow at its pressure. The sensor
//! measures the compressor flow.

use super::equations::{PlantEquations, PlantInputs, PlantPoint, PlantRest, PlantSlots};
use crate::error::{Result, SurgeError};
use crate::network::{NETWORK_STATES, Network, NetworkPoint};
use crate::ode::find_root;
use crate::sim::layout::Layout;
use crate::sim::{CoupledPlant, LoopConfig, Measurement};

/// The process outflow through the check valve at a pressure difference `dp` over it:
/// `g sqrt(dp)`, laminar below `laminar` (see [`CoupledPlant::check_valve_laminar`]), none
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

impl CoupledPlant {
    /// Whether the shutdown logic holds the recycle valve open at `t` (after the trip and its
    /// delay).
    #[inline]
    fn recycle_held_open(&self, t: f64) -> bool {
        self.shaft
            .as_ref()
            .and_then(|sh| sh.drive.recycle_open_time())
            .is_some_and(|t_open| t >= t_open)
    }

    /// The speed at `(t, s)` and the speed the process throttle's opening is set at: with a
    /// shaft the speed is a state and the throttle keeps the opening it had at the start speed;
    /// otherwise the speed follows its profile.
    #[inline]
    pub(crate) fn speeds<const N: usize>(&self, t: f64, s: &[f64; N]) -> (f64, f64) {
        match &self.shaft {
            Some(_) => (
                s.get(Layout::<N>::SPEED).copied().unwrap_or(self.speed0),
                self.speed0,
            ),
            None => {
                let n = self.speed_at(t).0;
                (n, n)
            }
        }
    }

    /// The shaft's rates `(N', N_0 − N)` at the compressor's flow `phi`, rise `psi_c` and speed
    /// `n` (zeros without a shaft).
    #[inline]
    fn shaft_rates<const N: usize>(
        &self,
        at: &PlantInputs<'_>,
        s: &[f64; N],
        (phi, psi_c, n): (f64, f64, f64),
    ) -> (f64, f64) {
        match &self.shaft {
            Some(sh) => {
                let gov = s.get(Layout::<N>::GOV).copied().unwrap_or(0.0);
                let tc = sh.compressor_torque(phi, psi_c, n);
                let td = sh.drive_torque(at.t, n, self.speed0, gov, at.td0);
                (sh.speed_rate(td, tc, n), self.speed0 - n)
            }
            None => (0.0, 0.0),
        }
    }

    /// The network's pressures, flows and rates at `(at.t, s)` at the speed `n` (the throttle's
    /// opening at `n_throttle`).
    pub(crate) fn network_point<const N: usize>(
        &self,
        net: &Network,
        at: &PlantInputs<'_>,
        s: &[f64; N],
        (n, n_throttle): (f64, f64),
    ) -> NetworkPoint {
        let family = &self.characteristic;
        let g = throttle_opening(family, at.d.0, n_throttle, net.sink_pressure());
        let none = [0.0; NETWORK_STATES];
        let own: &[f64] = if Layout::<N>::NETWORK {
            &s[Layout::<N>::NET0..Layout::<N>::NET0 + NETWORK_STATES]
        } else {
            &none
        };
        let inputs = crate::network::NetworkInputs {
            t: at.t,
            phi: s[Layout::<N>::PHI],
            psi: s[Layout::<N>::PSI],
            own,
            b: self.b,
            throttle: g,
            trip: self.shaft.as_ref().and_then(|sh| sh.drive.trip_time),
            laminar: self.check_valve_laminar,
        };
        net.evaluate(&inputs, |q| family.eval(q, n).0, |dp| at.recycle(dp))
    }

    /// On a network (docs/model.md §16): the network's balances in place of the plenum's; what
    /// the controller and the metrics see is the compressor's operating point (its flow and its
    /// pressure rise).
    #[inline(never)]
    fn network_plant_point<const N: usize>(
        &self,
        net: &Network,
        at: &PlantInputs<'_>,
        s: &[f64; N],
        speeds: (f64, f64),
    ) -> PlantPoint {
        let phi = s[Layout::<N>::PHI];
        let n = speeds.0;
        let p = self.network_point(net, at, s, speeds);
        let (dn, dgov) = self.shaft_rates(at, s, (phi, p.psi_c, n));
        PlantPoint {
            co: p.recycle,
            phi,
            psi: p.rise,
            n,
            rates: [p.dphi, p.dpsi, dn, dgov],
            open_valve: self.recycle_held_open(at.t),
            net: p.own_rates,
            measured: p.measured,
            per_recycle: 0.0,
        }
    }
}

impl PlantEquations for CoupledPlant {
    fn point<const N: usize>(&self, at: &PlantInputs<'_>, s: &[f64; N]) -> PlantPoint {
        let (phi, psi) = (s[Layout::<N>::PHI], s[Layout::<N>::PSI]);
        let (n, n_throttle) = self.speeds(at.t, s);
        if let Some(net) = &self.network {
            return self.network_plant_point(net, at, s, (n, n_throttle));
        }
        let family = &self.characteristic;
        let b = self.b; // speed enters once: through the fan-law family, B stays B_0
        let psi_c = family.eval(phi, n).0;
        let pb = self.back_pressure;
        let g = throttle_opening(family, at.d.0, n_throttle, pb);
        let phi_t = check_valve_flow(g, psi - pb, self.check_valve_laminar);
        let co = at.recycle(psi);
        let dphi = b * (psi_c - psi);
        let dpsi = (phi - phi_t - co) / b;
        let (dn, dgov) = self.shaft_rates(at, s, (phi, psi_c, n));
        PlantPoint {
            co,
            phi,
            psi,
            n,
            rates: [dphi, dpsi, dn, dgov],
            open_valve: self.recycle_held_open(at.t),
            net: [0.0; NETWORK_STATES],
            measured: (phi, dphi),
            per_recycle: 0.0,
        }
    }

    fn rest<const N: usize>(
        &self,
        cfg: &LoopConfig,
        d0: f64,
        zero: bool,
        s: &mut [f64; N],
    ) -> Result<PlantRest> {
        let p = self;
        let co0 = cfg.valve.recycle_flow(0.0);
        let industrial = cfg.is_industrial();
        let mut td0 = 0.0;
        let y = {
            let n0 = p.speed0;
            if Layout::<N>::SHAFT && p.shaft.is_some() {
                s[Layout::<N>::SPEED] = n0;
            }
            // At rest: psi = psi_c(phi), phi = g(d0) sqrt(psi) + co. Zero start: phi = psi = 0.
            if let Some(net) = &p.network {
                if zero {
                    return Err(SurgeError::InvalidData {
                        name: "start".into(),
                        reason: "a network starts at rest (start = \"rest\")".into(),
                    });
                }
                let psi_at = |phi: f64| p.characteristic.eval(phi, n0).0;
                let pb = net.sink_pressure();
                let psi_d = psi_at(d0);
                if !(psi_d > pb) || !(d0 > 0.0) {
                    return Err(SurgeError::invalid(
                        "d0",
                        d0,
                        "the network needs a positive start flow on the characteristic (above the process sink's pressure)",
                    ));
                }
                let g = d0 / (psi_d - pb).sqrt();
                let mode = cfg.valve.mode_of(0.0);
                let rest = net.rest(p.b, g, p.check_valve_laminar, d0, psi_at, |dp| {
                    cfg.recycle_flow(mode, 0.0, dp)
                })?;
                s[Layout::<N>::PHI] = rest.phi;
                s[Layout::<N>::PSI] = rest.psi;
                if Layout::<N>::NETWORK {
                    let k = crate::network::NETWORK_STATES;
                    s[Layout::<N>::NET0..Layout::<N>::NET0 + k].copy_from_slice(&rest.own);
                }
                if let Some(sh) = &p.shaft {
                    td0 = sh.compressor_torque(rest.phi, rest.psi_c, n0) + sh.load_torque(n0);
                }
                rest.phi
            } else if zero {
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
                        phi - check_valve_flow(g, psi - pb, p.check_valve_laminar)
                            - cfg.recycle_flow(cfg.valve.mode_of(0.0), 0.0, psi)
                    };
                    rest_flow(&f, d0, b, d0)?
                } else {
                    let g = d0 / psi_d.sqrt();
                    let f = |phi: f64| phi - g * psi_at(phi).max(0.0).sqrt() - co0;
                    rest_flow(&f, a, b, d0)?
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
        };
        Ok(PlantRest {
            y,
            drive_torque: td0,
        })
    }

    fn slots(&self) -> PlantSlots {
        PlantSlots {
            shaft: self.shaft.is_some(),
            own: self.network.as_ref().map_or(0, |n| n.own_states()),
        }
    }
}

/// The rest flow: the root of `f` (the plenum's flow balance, increasing) on `[a, b]`.
fn rest_flow(f: &impl Fn(f64) -> f64, a: f64, b: f64, d0: f64) -> Result<f64> {
    let (fa, fb) = (f(a), f(b));
    if fa > 0.0 || fb < 0.0 {
        return Err(SurgeError::invalid(
            "d0",
            d0,
            "no rest point of the coupled plant",
        ));
    }
    Ok(if fa == 0.0 {
        a
    } else {
        find_root(f, a, fa, b, fb, 1e-15)
    })
}

/// Greitzer's plant on the core path at one instant: the measured flow `y` and its rate
/// `y' = p + q u`, the plenum's state and rates, the speed.
pub(crate) struct CorePoint {
    pub y: f64,
    pub p: f64,
    pub q: f64,
    pub phi: f64,
    pub psi: f64,
    pub dphi: f64,
    pub dpsi: f64,
    pub n: f64,
}

impl CoupledPlant {
    /// On the core path (docs/model.md §7: the paper's valve, the process throttle to ambient,
    /// the speed a profile): the plant at `(t, s)` for the upstream flow `d` and its rate, the
    /// recycle flow `co` and the valve's rate `x_term + q u`.
    #[inline(always)]
    pub(crate) fn core_point<const N: usize>(
        &self,
        t: f64,
        s: &[f64; N],
        (d, dd): (f64, f64),
        co: f64,
        x_term: f64,
        q: f64,
    ) -> CorePoint {
        let (n, dn) = self.speed_at(t);
        let family = &self.characteristic;
        let b = self.b; // speed enters once: through the fan-law family, B stays B_0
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
        let (y, p, q) = match self.measure {
            Measurement::Outflow => {
                let p = dg * sq.copysign(psi) + g * dpsi / (2.0 * sq.max(1e-12)) + x_term;
                (phi_t + co, p, q)
            }
            // The duct flow does not pass the command: no algebraic loop.
            Measurement::Duct => (phi, dphi, 0.0),
        };
        CorePoint {
            y,
            p,
            q,
            phi,
            psi,
            dphi,
            dpsi,
            n,
        }
    }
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
