//! The anti-surge loop around the 3-state model, the paper's case: the recycle valve and any
//! [`Controller`] (PD, PID, MRAS) acting on a compressor that can also go into rotating stall,
//! run in the one loop with [`MooreGreitzer3Plant`](super::MooreGreitzer3Plant) as its plant,
//! and its verdict over the last third of the run.

use super::config::Measurement;
use crate::analysis::EndState;
use crate::control::{Controller, Valve};
use crate::error::{Result, SurgeError, require_positive};
use crate::model::MooreGreitzer3;
use crate::ode::Dopri5Options;

/// A loop around the 3-state model: the process throttle follows the disturbance
/// (`g(t) = d(t)/sqrt(psi_c(d(t)))`, as in the two-state coupled plant), the recycle flow enters
/// the plenum balance, `psi' = (phi − Phi_T − co)/(4 B² l_c)`, and the sensor measures the plenum
/// outflow `Phi_T + co` (or the duct flow). [`StallLoop::config`] is the case as a
/// [`LoopConfig`](super::LoopConfig) of the one loop, for everything else it can do.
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
    /// What the sensor measures.
    pub measure: Measurement,
    /// Initial stall amplitude (a small disturbance, to see whether stall grows).
    pub j0: f64,
    /// End time.
    pub t_end: f64,
}

impl StallLoop {
    /// The paper's loop values (`r = 0.55`, `tau_d = 1`, the paper's valve)
    /// around `model`, the disturbance lagging to `disturbance`, `J0 = 0.01`.
    pub fn new(model: MooreGreitzer3, disturbance: f64, t_end: f64) -> Result<Self> {
        require_positive("t_end", t_end)?;
        Ok(StallLoop {
            model,
            disturbance,
            tau_d: 1.0,
            r: 0.55,
            valve: Valve::default(),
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
    /// `phi` swings by more than 1e-3 over the last third without a surge cycle: the loop hunts.
    pub hunting: bool,
    /// Half the swing of `phi`.
    pub phi_amplitude: f64,
    /// Mean stall amplitude `J`.
    pub j_mean: f64,
    /// Measured flow at the end.
    pub final_y: f64,
    /// The state at the end, `[phi, psi, J]`, `psi` in the paper's convention `Δp/(½ rho U²)`
    /// (as every pressure the loop reports).
    pub last: [f64; 3],
    /// Recycle flow at the end.
    pub final_co: f64,
}

impl StallLoop {
    /// The case as a loop of the one simulator: the 3-state plant
    /// ([`MooreGreitzer3Plant`](super::MooreGreitzer3Plant)), the disturbance lagging from `r`,
    /// and the valve (an MRAS brings its reference model), DOPRI5 at `rtol = 1e-8`, `atol = 1e-10`. Events,
    /// faults, a transmitter, scans and trajectories are then the loop's.
    pub fn config(&self) -> super::LoopConfig {
        super::LoopConfig {
            reference: crate::control::Reference::Constant(self.r),
            disturbance: crate::control::Disturbance::Lag {
                target: self.disturbance,
                tau: self.tau_d,
            },
            valve: self.valve,
            plant: super::MooreGreitzer3Plant::new(self.model, self.measure, self.j0).into(),
            t_end: self.t_end,
            surge_line: super::MooreGreitzer3Plant::new(self.model, self.measure, self.j0)
                .surge_line(),
            solver: super::Solver::Dopri5(Dopri5Options::tolerances(1e-8, 1e-10)),
            ..Default::default()
        }
    }
}

/// The stall loop's verdict from a run of its plant (any case whose plant is the 3-state
/// model): over the last third, half the swing of `phi` (the run's
/// [`phi_oscillation_amplitude`](super::LoopMetrics::phi_oscillation_amplitude)) and the time
/// mean of `J` (on 1,000 equal intervals of the interpolant); surge where the swing exceeds 1e-3
/// and reaches left of the surge line there (as a sustained surge cycle of the one surge verdict
/// does), hunting where it swings right of the line, stall where the mean amplitude exceeds 1e-3.
pub fn stall_loop_result(run: &super::LoopResponse) -> Result<StallLoopResult> {
    let Some(u) = run.config.plant.user() else {
        return Err(SurgeError::InvalidData {
            name: "plant".into(),
            reason: "the stall loop's verdict needs the 3-state plant".into(),
        });
    };
    if u.states() < 3 {
        return Err(SurgeError::InvalidData {
            name: "plant".into(),
            reason: "the stall loop's verdict needs a plant with a stall amplitude J".into(),
        });
    }
    type W = super::layout::Layout<{ super::layout::LOOP_STATES }>;
    let j_of =
        |y: &[f64; super::layout::LOOP_STATES]| super::trajectory::user_extra_states(y, 1)[0];
    let end = &run
        .segments
        .last()
        .ok_or(SurgeError::InvalidData {
            name: "run".into(),
            reason: "no steps taken".into(),
        })?
        .seg
        .y1;
    if !run.kept {
        return Err(SurgeError::InvalidData {
            name: "run".into(),
            reason: "the stall verdict is read off a kept run (simulate_loop), not a streamed one"
                .into(),
        });
    }
    let mut phi_min = f64::INFINITY;
    let j_mean = {
        // The trapezoidal mean over the last third (and the smallest flow there).
        const INTERVALS: usize = 1000;
        let t_end = run.last.t;
        let from = 2.0 * t_end / 3.0;
        let (mut k, mut sum) = (0, 0.0);
        for i in 0..=INTERVALS {
            let t = from + (t_end - from) * i as f64 / INTERVALS as f64;
            while k + 1 < run.segments.len() && run.segments[k].seg.t1 < t {
                k += 1;
            }
            let w = if i == 0 || i == INTERVALS { 0.5 } else { 1.0 };
            let y = run.segments[k].seg.eval(t);
            sum += w * j_of(&y);
            phi_min = phi_min.min(y[W::PHI]);
        }
        sum / INTERVALS as f64
    };
    let amp = run.metrics.phi_oscillation_amplitude;
    // Surge at the end is a swing that reaches left of the surge line, as the one verdict's
    // sustained surge cycle is; a swing that stays right of it is the loop hunting, not surge.
    let swings = amp > crate::analysis::OSCILLATION;
    let surging = swings && phi_min < run.metrics.surge_line;
    let state = EndState::of(surging, j_mean > crate::analysis::STALL);
    Ok(StallLoopResult {
        state,
        hunting: swings && !surging,
        phi_amplitude: amp,
        j_mean,
        final_y: run.last.y,
        last: [end[W::PHI], end[W::PSI], j_of(end)],
        final_co: run.last.co,
    })
}

/// Run the stall loop from rest at `d(0) = r` (the plant at its equilibrium with the valve at its
/// minimum, `J = J0`) in the one loop and classify the end state ([`stall_loop_result`]).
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
pub fn run_stall_loop<K: Controller + Clone + 'static>(
    lp: &StallLoop,
    controller: &K,
) -> Result<StallLoopResult> {
    stall_loop_result(&super::simulate_loop(&lp.config(), controller)?)
}
