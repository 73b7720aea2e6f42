//! The 3-state Moore–Greitzer compressor in the loop: flow, pressure rise and the stall mode's
//! squared amplitude `J`, with the recycle flow in the plenum balance and the process throttle
//! set by the upstream flow.

use crate::control::Valve;
use crate::error::{Result, SurgeError};
use crate::model::{Characteristic, MooreGreitzer3, Throttle};
use crate::ode::{OdeSystem, find_root};
use crate::sim::{LoopPlant, Measured, Measurement};

/// The 3-state model ([`MooreGreitzer3`]) as a loop plant. The process throttle follows the
/// upstream flow, `g(t) = d(t)/sqrt(psi_c(d(t)))` (it passes `d` at the compressor's rise there,
/// as in the two-state coupled plant), and the recycle flow leaves the plenum:
/// `psi' = (phi − Phi_T − co)/(4 B² l_c)`. The rest point is the model's own equilibrium, on the
/// compressor with its close-coupled valve where it has one.
///
/// Its states are `[phi, psi, J]` with `psi` in the paper's (Greitzer's) convention,
/// `Δp/(½ rho U²)`, twice the model's own `Δp/(rho U²)`, so that every pressure the loop reports
/// is in one convention; its time is the model's `xi` (rotor radius over tip speed). The sensor
/// reads the plenum outflow `Phi_T + co` (which passes the recycle flow directly: the paper's
/// valve only) or the duct flow `phi`.
///
/// ```
/// use surge::model::MooreGreitzer3;
/// use surge::sim::{LoopPlant, Measurement, MooreGreitzer3Plant};
/// let p = MooreGreitzer3Plant::new(MooreGreitzer3::xiao(0.5, 0.6).unwrap(), Measurement::Outflow, 0.01);
/// let valve = surge::control::Valve::default();
/// let rest = p.rest(0.55, &valve).unwrap();
/// // At rest with the valve at its minimum and no stall: no state moves.
/// let mut rates = [0.0; 3];
/// p.rates_all(0.0, &[rest[0], rest[1], 0.0], 0.55, valve.recycle_flow(0.0), &mut rates);
/// assert!(rates.iter().all(|r| r.abs() < 1e-12), "{rates:?}");
/// // The sensor reads the plenum outflow, throttle and recycle: at rest the compressor's flow.
/// let y = p.measured(0.0, &[rest[0], rest[1], 0.0], &rates, (0.55, 0.0), valve.recycle_flow(0.0));
/// assert!((y.y - rest[0]).abs() < 1e-12 && y.per_recycle == 1.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MooreGreitzer3Plant {
    /// The compressor (its throttle setting is replaced by the one the upstream flow gives).
    pub model: MooreGreitzer3,
    /// What the sensor measures.
    pub measure: Measurement,
    /// The stall amplitude `J` at the start (a small disturbance, to see whether stall grows).
    pub j0: f64,
}

impl MooreGreitzer3Plant {
    /// The plant around `model`.
    pub fn new(model: MooreGreitzer3, measure: Measurement, j0: f64) -> Self {
        MooreGreitzer3Plant { model, measure, j0 }
    }

    /// Its surge line: the two-state reduction's surge point (`J = 0`; `phi` is the same number
    /// in both psi conventions), or the cubic's peak `2W` where it has none.
    ///
    /// ```
    /// use surge::model::MooreGreitzer3;
    /// use surge::sim::{Measurement, MooreGreitzer3Plant};
    /// let p = MooreGreitzer3Plant::new(MooreGreitzer3::xiao(0.5, 0.6).unwrap(), Measurement::Duct, 0.0);
    /// assert!((p.surge_line() - 0.455662).abs() < 1e-6);
    /// ```
    pub fn surge_line(&self) -> f64 {
        self.model
            .two_state()
            .and_then(|m| crate::analysis::surge_point(&m))
            .map(|sp| sp.phi)
            .unwrap_or(2.0 * self.model.cubic.w)
    }

    /// The throttle opening (model units) that passes `d` at the compressor's rise there, and its
    /// rate for the upstream flow's rate `dd` (the compressor's cubic: a close-coupled valve
    /// moves the operating point away from `d`, as it does on a real machine).
    #[inline]
    fn throttle(&self, d: f64, dd: f64) -> (f64, f64) {
        let e = &self.model.cubic;
        let p = e.psi_c(d).max(1e-12);
        let sp = p.sqrt();
        (d / sp, dd / sp - d * e.slope(d) * dd / (2.0 * p * sp))
    }

    /// The model with the throttle `g` (unchecked: the loop's `g` is positive by construction).
    #[inline]
    fn with_throttle(&self, g: f64) -> MooreGreitzer3 {
        MooreGreitzer3 {
            throttle: Throttle { g: g.max(1e-12) },
            ..self.model
        }
    }
}

impl LoopPlant for MooreGreitzer3Plant {
    /// At rest for `d0` with the valve at `x = 0`: `phi = g sqrt(psi_e(phi)) + co`,
    /// `psi = psi_e(phi)` (`psi_e`: the compressor and its close-coupled valve, if any).
    fn rest(&self, d0: f64, valve: &Valve) -> Result<[f64; 2]> {
        let e = self.model.equivalent();
        if !(self.model.cubic.psi_c(d0) > 0.0) {
            return Err(SurgeError::invalid(
                "r",
                d0,
                "no positive pressure rise on the characteristic there",
            ));
        }
        let g = self.throttle(d0, 0.0).0;
        let co = valve.recycle_flow(0.0);
        let f = |phi: f64| phi - g * e.psi_c(phi).max(0.0).sqrt() - co;
        let (a, b) = (1e-6, 4.0 * self.model.cubic.w);
        if f(a) > 0.0 || f(b) < 0.0 {
            return Err(SurgeError::invalid(
                "r",
                d0,
                "no rest point of the plant with the valve at its minimum",
            ));
        }
        let phi = find_root(&f, a, f(a), b, f(b), 1e-15);
        Ok([phi, MooreGreitzer3::psi_to_greitzer(e.psi_c(phi))])
    }

    fn rates(&self, t: f64, state: [f64; 2], d: f64, co: f64) -> [f64; 2] {
        let mut r = [0.0; 3];
        self.rates_all(t, &[state[0], state[1], 0.0], d, co, &mut r);
        [r[0], r[1]]
    }

    fn rates_all(&self, t: f64, state: &[f64], d: f64, co: f64, rates: &mut [f64]) {
        let m = &self.model;
        let psi = 0.5 * state[1];
        let mut f = [0.0; 3];
        self.with_throttle(self.throttle(d, 0.0).0)
            .rhs(t, &[state[0], psi, state[2]], &mut f);
        rates[0] = f[0];
        rates[1] = MooreGreitzer3::psi_to_greitzer(f[1] - co / (4.0 * m.b * m.b * m.l_c));
        rates[2] = f[2];
    }

    fn flow_range(&self) -> (f64, f64) {
        self.model.cubic.flow_range()
    }

    fn extra_states(&self) -> usize {
        1
    }

    fn extra_rest(&self, _d0: f64, _rest: [f64; 2], extra: &mut [f64]) -> Result<()> {
        extra[0] = self.j0;
        Ok(())
    }

    fn measured(&self, _t: f64, state: &[f64], rates: &[f64], d: (f64, f64), co: f64) -> Measured {
        match self.measure {
            Measurement::Duct => Measured {
                y: state[0],
                rate: rates[0],
                per_recycle: 0.0,
            },
            Measurement::Outflow => {
                // Phi_T = g sign(psi) sqrt|psi| in the model's psi, half the state.
                let (g, dg) = self.throttle(d.0, d.1);
                let psi = 0.5 * state[1];
                let sq = psi.abs().sqrt();
                Measured {
                    y: g * sq.copysign(psi) + co,
                    rate: dg * sq.copysign(psi) + g * 0.5 * rates[1] / (2.0 * sq.max(1e-12)),
                    per_recycle: 1.0,
                }
            }
        }
    }

    fn measures_recycle(&self) -> bool {
        self.measure == Measurement::Outflow
    }

    fn extra_state_name(&self, i: usize) -> String {
        match i {
            0 => "J".into(),
            _ => format!("state_{}", i + 2),
        }
    }
}
