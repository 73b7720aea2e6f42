//! The 3-state Moore–Greitzer compressor in the loop: flow, pressure rise and the stall mode's
//! squared amplitude `J`, with the recycle flow in the plenum balance and the process throttle
//! set by the upstream flow.

use crate::error::{Result, SurgeError};
use crate::model::{Characteristic, MooreGreitzer3, Throttle};
use crate::ode::{OdeSystem, find_root};
use crate::sim::{Measured, Measurement, Plant, PlantInputs, PlantOutputs, PlantRest};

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
/// use surge::sim::{LoopConfig, Measurement, MooreGreitzer3Plant, Plant, PlantInputs};
/// let p = MooreGreitzer3Plant::new(MooreGreitzer3::xiao(0.5, 0.6).unwrap(), Measurement::Outflow, 0.0);
/// let cfg = LoopConfig::paper(0.55);
/// let at = PlantInputs::at_rest(&cfg, 0.55);
/// let mut s = [0.0; 3];
/// p.rest(&at, &mut s).unwrap();
/// // At rest with the valve at its minimum and no stall: no state moves.
/// let mut rates = [0.0; 3];
/// let out = p.evaluate(&at, &s, &mut rates);
/// assert!(rates.iter().all(|r| r.abs() < 1e-12), "{rates:?}");
/// // The sensor reads the plenum outflow, throttle and recycle: at rest the compressor's flow.
/// assert!((out.measured.y - s[0]).abs() < 1e-12 && out.measured.per_recycle == 1.0);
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

impl Plant for MooreGreitzer3Plant {
    fn evaluate(&self, at: &PlantInputs<'_>, state: &[f64], rates: &mut [f64]) -> PlantOutputs {
        let m = &self.model;
        let co = at.recycle(state[1]);
        let psi = 0.5 * state[1];
        let mut f = [0.0; 3];
        self.with_throttle(self.throttle(at.d(), 0.0).0).rhs(
            at.t(),
            &[state[0], psi, state[2]],
            &mut f,
        );
        rates[0] = f[0];
        rates[1] = MooreGreitzer3::psi_to_greitzer(f[1] - co / (4.0 * m.b * m.b * m.l_c));
        rates[2] = f[2];
        let measured = match self.measure {
            Measurement::Duct => Measured {
                y: state[0],
                rate: rates[0],
                per_recycle: 0.0,
            },
            Measurement::Outflow => {
                // Phi_T = g sign(psi) sqrt|psi| in the model's psi, half the state.
                let (g, dg) = self.throttle(at.d(), at.d_rate());
                let sq = psi.abs().sqrt();
                Measured {
                    y: g * sq.copysign(psi) + co,
                    rate: dg * sq.copysign(psi) + g * 0.5 * rates[1] / (2.0 * sq.max(1e-12)),
                    per_recycle: 1.0,
                }
            }
        };
        PlantOutputs {
            co,
            phi: state[0],
            psi: state[1],
            speed: 1.0,
            measured,
            valve_open: false,
        }
    }

    fn states(&self) -> usize {
        3
    }

    /// At rest for `d0` with the valve at `x = 0`: `phi = g sqrt(psi_e(phi)) + co`,
    /// `psi = psi_e(phi)` (`psi_e`: the compressor and its close-coupled valve, if any), the
    /// stall amplitude at its start value `J0`.
    fn rest(&self, at: &PlantInputs<'_>, state: &mut [f64]) -> Result<PlantRest> {
        let d0 = at.d();
        let e = self.model.equivalent();
        if !(self.model.cubic.psi_c(d0) > 0.0) {
            return Err(SurgeError::invalid(
                "r",
                d0,
                "no positive pressure rise on the characteristic there",
            ));
        }
        let g = self.throttle(d0, 0.0).0;
        let co = at.valve().recycle_flow(0.0);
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
        state[0] = phi;
        state[1] = MooreGreitzer3::psi_to_greitzer(e.psi_c(phi));
        state[2] = self.j0;
        Ok(PlantRest {
            y: phi,
            drive_torque: 0.0,
        })
    }

    fn flow_range(&self) -> (f64, f64) {
        self.model.cubic.flow_range()
    }

    fn measures_recycle(&self) -> bool {
        self.measure == Measurement::Outflow
    }

    fn state_name(&self, i: usize) -> String {
        match i {
            0 => "phi".into(),
            1 => "psi".into(),
            2 => "J".into(),
            _ => format!("state_{i}"),
        }
    }
}
