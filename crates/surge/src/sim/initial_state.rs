//! The loop's state at t = 0: at rest (the plant's equilibrium with the valve at its minimum,
//! the controller's own start) or every state at zero.

use super::config::*;
use super::layout::*;
use crate::control::{Controller, LoopStart};
use crate::error::{Result, SurgeError};
use crate::ode::find_root;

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
            let k = u.0.extra_states();
            if k > crate::network::NETWORK_STATES {
                return Err(SurgeError::invalid(
                    "plant.extra_states",
                    k as f64,
                    format!(
                        "a plant of your own may carry at most {} states beyond its first two",
                        crate::network::NETWORK_STATES
                    ),
                ));
            }
            if k > 0 && Layout::<N>::NETWORK && !zero {
                let net = Layout::<N>::NET0;
                u.0.extra_rest(d0, rest, &mut s[net..net + k])?;
            }
            rest[0]
        }
        Plant::Coupled(p) => {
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
                        phi - super::industrial_plant::check_valve_flow(
                            g,
                            psi - pb,
                            p.check_valve_laminar,
                        ) - cfg.recycle_flow(cfg.valve.mode_of(0.0), 0.0, psi)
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
