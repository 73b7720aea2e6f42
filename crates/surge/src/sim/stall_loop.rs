//! The anti-surge loop around the 3-state model: the paper's recycle valve and any
//! [`Controller`] (PD, PID, MRAS) acting on a compressor that can also go into rotating stall.

use super::config::Measurement;
use crate::analysis::EndState;
use crate::control::{Controller, LoopStart, ReferenceModel, Signals, Valve, ValveMode};
use crate::error::{Result, SurgeError, require_positive};
use crate::model::{Characteristic, MooreGreitzer3};
use crate::ode::{Dopri5Options, Integrator, OdeSystem, find_root};

const PHI: usize = 0;
const PSI: usize = 1;
const J: usize = 2;
const X: usize = 3;
const YM: usize = 4;
const YMD: usize = 5;
const C0: usize = 6;
/// Controller slots of the stall loop (its controller may carry up to 6 states).
const SLOTS: usize = 6;
/// States: `[phi, psi, J, x, y_m, y_m', c_0..c_5]` (the controller's from `c_0`, at most 6).
pub const STALL_LOOP_STATES: usize = C0 + SLOTS;

/// A loop around the 3-state model: the process throttle follows the disturbance
/// (`g(t) = d(t)/sqrt(psi_c(d(t)))`, as in the two-state coupled plant), the recycle flow enters
/// the plenum balance, `psi' = (phi − Phi_T − co)/(4 B² l_c)`, and the sensor measures the plenum
/// outflow `Phi_T + co` (or the duct flow).
#[derive(Debug, Clone, PartialEq)]
pub struct StallLoop {
    /// The compressor (its throttle setting is replaced by the one the disturbance gives).
    pub model: MooreGreitzer3,
    /// Final value of the upstream flow (a first-order lag from `r`).
    pub disturbance: f64,
    /// Time constant of the disturbance lag.
    pub tau_d: f64,
    /// Reference flow.
    pub r: f64,
    /// The valve.
    pub valve: Valve,
    /// The MRAS reference model.
    pub reference_model: ReferenceModel,
    /// What the sensor measures.
    pub measure: Measurement,
    /// Initial stall amplitude (a small disturbance, to see whether stall grows).
    pub j0: f64,
    /// End time.
    pub t_end: f64,
}

impl StallLoop {
    /// The paper's loop values (`r = 0.55`, `tau_d = 1`, the paper's valve and reference model)
    /// around `model`, the disturbance lagging to `disturbance`, `J0 = 0.01`.
    pub fn new(model: MooreGreitzer3, disturbance: f64, t_end: f64) -> Result<Self> {
        require_positive("t_end", t_end)?;
        Ok(StallLoop {
            model,
            disturbance,
            tau_d: 1.0,
            r: 0.55,
            valve: Valve::default(),
            reference_model: ReferenceModel::default(),
            measure: Measurement::Outflow,
            j0: 0.01,
            t_end,
        })
    }
}

/// What a run of the stall loop did over its last third.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StallLoopResult {
    /// Stable, stall, surge or both.
    pub state: EndState,
    /// Half the swing of `phi`.
    pub phi_amplitude: f64,
    /// Mean stall amplitude `J`.
    pub j_mean: f64,
    /// Measured flow at the end.
    pub final_y: f64,
    /// The state at the end.
    pub last: [f64; 3],
    /// Recycle flow at the end.
    pub final_co: f64,
}

struct System<'a, K> {
    lp: &'a StallLoop,
    controller: &'a K,
}

impl<K: Controller> System<'_, K> {
    /// `(dy, y, co)`.
    fn eval(
        &self,
        t: f64,
        s: &[f64; STALL_LOOP_STATES],
        ds: &mut [f64; STALL_LOOP_STATES],
    ) -> (f64, f64) {
        let lp = self.lp;
        let m = &lp.model;
        let c = &m.cubic;
        let e = (-t / lp.tau_d).exp();
        let d = lp.disturbance + (lp.r - lp.disturbance) * e;
        let dd = (lp.disturbance - lp.r) * e / lp.tau_d;
        let psi_d = c.psi_c(d).max(1e-12);
        let g = d / psi_d.sqrt();
        let dg = dd / psi_d.sqrt() - d * c.slope(d) * dd / (2.0 * psi_d * psi_d.sqrt());
        let (phi, psi, j, x) = (s[PHI], s[PSI], s[J], s[X]);
        let mode = lp.valve.mode_of(x);
        let co = lp.valve.recycle_flow(x);
        let inv_tau = 1.0 / lp.valve.tau;
        let sq = psi.abs().sqrt().copysign(psi);
        let phi_t = g * sq;
        // The plant: the 3-state model with the recycle flow in the plenum balance.
        let mut f = [0.0; 3];
        m.with_throttle(g.max(1e-12))
            .map(|mm| mm.rhs(t, &[phi, psi, j], &mut f))
            .ok();
        let dpsi = f[1] - co / (4.0 * m.b * m.b * m.l_c);
        let linear = mode == ValveMode::Linear;
        let (q, x_term) = if linear {
            (inv_tau, -x * inv_tau)
        } else {
            (0.0, 0.0)
        };
        let (y, p, q) = match lp.measure {
            Measurement::Outflow => (
                phi_t + co,
                dg * sq + g * dpsi / (2.0 * psi.abs().sqrt().max(1e-12)) + x_term,
                q,
            ),
            Measurement::Duct => (phi, f[0], 0.0),
        };
        let k = self.controller.states();
        let cs = &s[C0..C0 + k];
        let sig = Signals {
            t,
            r: lp.r,
            y,
            ym: s[YM],
            x,
            mode,
            tau_v: lp.valve.tau,
            inv_tau_v: inv_tau,
            limits: (lp.valve.co_min, lp.valve.co_max),
            frozen: false,
            psi,
            n: 1.0,
            surges: 0,
            scan: 0.0,
        };
        let law = self.controller.law(&sig, cs);
        let den = 1.0 - law.slope * q;
        let u = (law.offset + law.slope * p) / den;
        let ydot = p + q * u;
        ds[PHI] = f[0];
        ds[PSI] = dpsi;
        ds[J] = f[2];
        ds[X] = (u - x) * inv_tau;
        let rm = &lp.reference_model;
        ds[YM] = s[YMD];
        ds[YMD] = rm.wn2 * (lp.r - s[YM]) - rm.two_zeta_wn * s[YMD];
        let (dc, unused) = ds[C0..].split_at_mut(k);
        self.controller.derivatives(&sig, ydot, u, cs, dc);
        unused.fill(0.0);
        (y, co)
    }
}

impl<K: Controller> OdeSystem<STALL_LOOP_STATES> for System<'_, K> {
    fn rhs(&self, t: f64, s: &[f64; STALL_LOOP_STATES], ds: &mut [f64; STALL_LOOP_STATES]) {
        self.eval(t, s, ds);
    }
}

/// Run the stall loop from rest at `d(0) = r` (the plant at its equilibrium with the valve at its
/// minimum, `J = J0`) and classify the end state. The valve's mode is read off the state (the
/// adaptive steps resolve its switches; no event location).
///
/// ```
/// use surge::control::{AnyController, Mras};
/// use surge::model::MooreGreitzer3;
/// use surge::sim::{run_stall_loop, StallLoop};
/// use surge::analysis::EndState;
/// let lp = StallLoop::new(MooreGreitzer3::xiao(0.5, 0.6).unwrap(), 0.35, 600.0).unwrap();
/// let open = run_stall_loop(&lp, &AnyController::Off).unwrap();
/// assert_ne!(open.state, EndState::Stable);
/// ```
pub fn run_stall_loop<K: Controller>(lp: &StallLoop, controller: &K) -> Result<StallLoopResult> {
    let m = &lp.model;
    let c = &m.cubic;
    let d0 = lp.r;
    let psi_d = c.psi_c(d0);
    if !(psi_d > 0.0) {
        return Err(SurgeError::invalid(
            "r",
            d0,
            "no positive pressure rise on the characteristic there",
        ));
    }
    let g0 = d0 / psi_d.sqrt();
    let co0 = lp.valve.recycle_flow(0.0);
    let f = |phi: f64| phi - g0 * c.psi_c(phi).max(0.0).sqrt() - co0;
    let (a, b) = (1e-6, 4.0 * c.w);
    if f(a) > 0.0 || f(b) < 0.0 {
        return Err(SurgeError::invalid(
            "r",
            d0,
            "no rest point of the plant with the valve at its minimum",
        ));
    }
    let phi0 = find_root(&f, a, f(a), b, f(b), 1e-15);
    let mut s = [0.0; STALL_LOOP_STATES];
    s[PHI] = phi0;
    s[PSI] = c.psi_c(phi0);
    s[J] = lp.j0;
    s[YM] = lp.r;
    let y0 = g0 * s[PSI].sqrt() + co0;
    let k = controller.states();
    if k > SLOTS {
        return Err(SurgeError::invalid(
            "controller states",
            k as f64,
            format!("the stall loop carries at most {SLOTS} controller states"),
        ));
    }
    controller.initial_state(
        &LoopStart {
            r: lp.r,
            y: y0,
            zero: false,
            limits: (lp.valve.co_min, lp.valve.co_max),
        },
        &mut s[C0..C0 + k],
    );
    let sys = System { lp, controller };
    let from = 2.0 * lp.t_end / 3.0;
    let (mut pmin, mut pmax, mut jsum, mut n) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0usize);
    let sol = Dopri5Options::tolerances(1e-8, 1e-10).integrate(
        &sys,
        0.0,
        s,
        lp.t_end,
        &mut [],
        &mut |seg| {
            if seg.t1 >= from {
                let y = seg.y1;
                pmin = pmin.min(y[PHI]);
                pmax = pmax.max(y[PHI]);
                jsum += y[J];
                n += 1;
            }
        },
    )?;
    let amp = 0.5 * (pmax - pmin);
    let j_mean = if n > 0 { jsum / n as f64 } else { sol.y[J] };
    let state = match (amp > 1e-3, j_mean > 1e-3) {
        (true, true) => EndState::SurgeAndStall,
        (true, false) => EndState::Surge,
        (false, true) => EndState::RotatingStall,
        (false, false) => EndState::Stable,
    };
    let mut ds = [0.0; STALL_LOOP_STATES];
    let (y, co) = sys.eval(sol.t, &sol.y, &mut ds);
    Ok(StallLoopResult {
        state,
        phi_amplitude: amp,
        j_mean,
        final_y: y,
        last: [sol.y[PHI], sol.y[PSI], sol.y[J]],
        final_co: co,
    })
}
