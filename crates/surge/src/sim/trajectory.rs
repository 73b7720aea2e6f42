//! What a run returns: its segments with the valve mode and discrete state they ran in, its
//! events, and every named signal read off them.

use super::config::*;
use super::faults::FaultRecord;
use super::loop_metrics::{LoopMetrics, SurgeEvent};
pub use super::loop_sample::LoopSample;
use super::surge_detector::DetectedSurge;
use super::system::*;
use crate::control::{Controller, ValveMode};
use crate::error::{Result, SurgeError, require_finite, require_positive};
use crate::ode::{DenseSegment, Stats};
use std::sync::Arc;

/// One accepted step of a run and the valve mode it ran in (`None`: read off the state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopSegment {
    /// The interpolant (over the stored width; read a step's signals through the run's
    /// [`LoopResponse::sample_at`]).
    pub(crate) seg: DenseSegment<LOOP_STATES>,
    /// The mode.
    pub mode: Option<ValveMode>,
    /// The held controller output (sampled-data control), if any.
    pub u_held: Option<f64>,
    /// The fault state.
    pub faults: FaultState,
    /// Surges the detector had counted when the step was taken.
    pub surges: u32,
}

impl LoopSegment {
    /// Where the step starts.
    pub fn t0(&self) -> f64 {
        self.seg.t0
    }
    /// Where the step ends.
    pub fn t1(&self) -> f64 {
        self.seg.t1
    }
}

/// A located valve switch.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SwitchEvent {
    /// Time.
    pub t: f64,
    /// Mode before.
    pub from: ValveMode,
    /// Mode after.
    pub to: ValveMode,
}

/// The result of a run: self-contained, it carries the case and the controller it ran, so every
/// signal can be read off it at any time with nothing else at hand.
#[derive(Clone)]
pub struct LoopResponse {
    /// The case that ran.
    pub config: Arc<LoopConfig>,
    /// The controller that ran it.
    pub controller: Arc<dyn Controller>,
    /// Every step.
    pub segments: Vec<LoopSegment>,
    /// Valve switches (DOPRI5 runs only).
    pub switches: Vec<SwitchEvent>,
    /// Integrator counters.
    pub stats: Stats,
    /// Faults declared during the run.
    pub faults: Vec<FaultRecord>,
    /// Metrics.
    pub metrics: LoopMetrics,
    /// Surge and flow-reversal events of the compressor flow, in time order.
    pub surge_events: Vec<SurgeEvent>,
    /// The final sample.
    pub last: LoopSample,
    /// Surges the loop's detector found (empty without one).
    pub detections: Vec<DetectedSurge>,
    /// When the detector's counter latched.
    pub latched_at: Option<f64>,
    /// The drive torque that holds the start at rest (0 without a shaft).
    pub drive_torque0: f64,
    /// Whether every step is kept (false for [`simulate_loop_streamed`](crate::sim::simulate_loop_streamed):
    /// then only the last step is, and reading signals elsewhere is an error).
    pub kept: bool,
}

impl std::fmt::Debug for LoopResponse {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LoopResponse")
            .field("controller", &self.controller.name())
            .field("steps", &self.segments.len())
            .field("stats", &self.stats)
            .field("metrics", &self.metrics)
            .field("last", &self.last)
            .finish_non_exhaustive()
    }
}

/// A stored segment widened to [`LOOP_STATES`] (a narrow loop's states moved to their places in
/// the wide layout).
pub(crate) fn widen<const N: usize>(seg: &DenseSegment<N>) -> DenseSegment<LOOP_STATES> {
    type W = Layout<LOOP_STATES>;
    let w = |a: &[f64; N]| {
        let mut o = [0.0; LOOP_STATES];
        if N == LOOP_STATES {
            o.copy_from_slice(a);
            return o;
        }
        o[..Layout::<N>::PHI].copy_from_slice(&a[..Layout::<N>::PHI]);
        if Layout::<N>::PLANT {
            o[W::PHI] = a[Layout::<N>::PHI];
            o[W::PSI] = a[Layout::<N>::PSI];
        }
        if Layout::<N>::SHAFT {
            o[W::SPEED] = a[Layout::<N>::SPEED];
            o[W::GOV] = a[Layout::<N>::GOV];
        }
        if Layout::<N>::NETWORK {
            let k = crate::network::NETWORK_STATES;
            o[W::NET0..W::NET0 + k].copy_from_slice(&a[Layout::<N>::NET0..Layout::<N>::NET0 + k]);
        }
        o
    };
    DenseSegment {
        t0: seg.t0,
        t1: seg.t1,
        h: seg.h,
        y0: w(&seg.y0),
        y1: w(&seg.y1),
        r: [
            w(&seg.r[0]),
            w(&seg.r[1]),
            w(&seg.r[2]),
            w(&seg.r[3]),
            w(&seg.r[4]),
        ],
    }
}

/// The system a stored segment ran under (for reading signals off it).
pub(crate) fn stored_system<'a, K: Controller + ?Sized>(
    cfg: &'a LoopConfig,
    controller: &'a K,
    ls: &LoopSegment,
    td0: f64,
) -> LoopSystem<'a, K, LOOP_STATES> {
    LoopSystem {
        mode: ls.mode,
        u_held: ls.u_held,
        faults: ls.faults,
        surges: ls.surges,
        ..LoopSystem::reading(cfg, controller, cfg.d0(), td0)
    }
}

/// The systems stored segments ran under, for reading many signals off them: the case's part
/// ([`LoopSystem::reading`]) built once, each segment's discrete state laid over it.
pub(crate) struct StoredSystems<'a, K: ?Sized> {
    cfg: &'a LoopConfig,
    controller: &'a K,
    base: std::cell::Cell<Option<LoopSystem<'a, K, LOOP_STATES>>>,
}

impl<'a, K: Controller + ?Sized> StoredSystems<'a, K> {
    pub fn new(cfg: &'a LoopConfig, controller: &'a K) -> Self {
        StoredSystems {
            cfg,
            controller,
            base: std::cell::Cell::new(None),
        }
    }

    /// The system `ls` ran under, with the drive's torque at rest `td0`.
    #[inline]
    pub fn at(&self, ls: &LoopSegment, td0: f64) -> LoopSystem<'a, K, LOOP_STATES> {
        let base = match self.base.get() {
            Some(b) if b.td0.to_bits() == td0.to_bits() => b,
            _ => {
                let b = LoopSystem::reading(self.cfg, self.controller, self.cfg.d0(), td0);
                self.base.set(Some(b));
                b
            }
        };
        LoopSystem {
            mode: ls.mode,
            u_held: ls.u_held,
            faults: ls.faults,
            surges: ls.surges,
            ..base
        }
    }
}

/// A network's pressures and flows at `t` within a stored (or sunk) step `ls`, run under `sys`
/// (`None` without a network).
pub(crate) fn network_point_at<K: Controller + ?Sized>(
    sys: &LoopSystem<'_, K, LOOP_STATES>,
    ls: &LoopSegment,
    t: f64,
) -> Option<crate::network::NetworkPoint> {
    let plant = sys.cfg.plant.coupled()?;
    let net = plant.network.as_ref()?;
    let s = ls.seg.eval(t);
    let (at, _) = sys.plant_inputs(t, &s);
    let mut c = [0.0; crate::sim::plants::PLANT_STATES];
    let k = sys.slots.gather(&s, &mut c);
    let state = &c[..k];
    Some(plant.network_point(net, &at, state, plant.speeds(t, state)))
}

/// A user plant's extra states in a stored (wide) loop state.
pub(crate) fn user_extra_states(y: &[f64; LOOP_STATES], k: usize) -> &[f64] {
    let net0 = Layout::<LOOP_STATES>::NET0;
    &y[net0..net0 + k.min(crate::network::NETWORK_STATES)]
}

/// The end of a run without its trajectory or metrics (the fast path of benchmarks and sweeps
/// that need only the final state): the same integration as [`simulate_loop`](crate::sim::simulate_loop).
///
/// ```
/// use surge::control::{Controller, Mras};
/// let k = Mras::new(1.0).unwrap();
/// let fin = surge::sim::simulate_loop_final(&surge::sim::LoopConfig::paper(0.35), &k).unwrap();
/// assert_eq!(fin.controller_states.len(), k.states());
/// // The MRAS's states are [ym, ym', s1, s2, s3, k1, k2, k3].
/// assert_eq!((fin.controller_states[0], fin.controller_states[5]), (fin.sample.ym, fin.sample.k1));
/// assert!(fin.plant_states.is_empty());
/// ```
#[derive(Debug, Clone)]
pub struct LoopFinal {
    /// Final signals (the valve position `x`, `phi`, `psi` and the speed among them).
    pub sample: LoopSample,
    /// The controller's final states, in its order ([`Controller::state_names`]).
    pub controller_states: Vec<f64>,
    /// A plant of your own's final extra states, by name
    /// ([`Plant::state_name`](super::Plant::state_name)); empty for the
    /// crate's paper and coupled plants.
    pub plant_states: Vec<(String, f64)>,
    /// Counters.
    pub stats: Stats,
    /// Number of located valve switches.
    pub switches: usize,
}

impl LoopFinal {
    /// Its parts read off a stored final state.
    pub(crate) fn of<K: Controller + ?Sized>(
        cfg: &LoopConfig,
        controller: &K,
        y: &[f64; LOOP_STATES],
        sample: LoopSample,
        stats: Stats,
        switches: usize,
    ) -> LoopFinal {
        LoopFinal {
            sample,
            controller_states: controller_states(controller, y).to_vec(),
            plant_states: named_plant_states(cfg, y),
            stats,
            switches,
        }
    }
}

/// A plant of your own's extra states in a stored state, by name (empty for the crate's plants).
fn named_plant_states(cfg: &LoopConfig, y: &[f64; LOOP_STATES]) -> Vec<(String, f64)> {
    let Some(u) = cfg.plant.user() else {
        return vec![];
    };
    user_extra_states(y, u.states().saturating_sub(2))
        .iter()
        .enumerate()
        .map(|(i, v)| (u.state_name(i + 2), *v))
        .collect()
}

impl LoopResponse {
    /// The controller's states at the end of the run.
    pub fn final_controller_state(&self) -> Vec<f64> {
        self.segments
            .last()
            .map(|s| controller_states(self.controller.as_ref(), &s.seg.y1).to_vec())
            .unwrap_or_default()
    }

    /// Every signal on a uniform grid of spacing `dt` (plus the final time).
    pub fn sample(&self, dt: f64) -> Result<Vec<LoopSample>> {
        let mut out = Vec::new();
        self.for_each_sample(dt, |s| {
            out.push(*s);
            Ok(())
        })?;
        Ok(out)
    }

    /// Visit every signal on a uniform grid of spacing `dt` (plus the final time) without
    /// collecting them (for streaming a long trajectory to a file). `f` may stop the walk with
    /// an error.
    pub fn for_each_sample(
        &self,
        dt: f64,
        mut f: impl FnMut(&LoopSample) -> Result<()>,
    ) -> Result<()> {
        let (cfg, controller) = (&*self.config, &*self.controller);
        require_positive("dt", dt)?;
        self.require_kept()?;
        let t_end = self.segments.last().map(|s| s.seg.t1).unwrap_or(0.0);
        let n = (t_end / dt + 1e-9).floor() as usize;
        let mut k = 0;
        let mut last_t = f64::NEG_INFINITY;
        let systems = StoredSystems::new(cfg, controller);
        for i in 0..=n {
            let t = (i as f64 * dt).min(t_end);
            while k + 1 < self.segments.len() && self.segments[k].seg.t1 < t {
                k += 1;
            }
            let ls = &self.segments[k];
            let sys = systems.at(ls, self.drive_torque0);
            f(&sys.evaluate(t, &ls.seg.eval(t)).sample)?;
            last_t = t;
        }
        if t_end - last_t > 1e-9 * dt {
            f(&self.last)?;
        }
        Ok(())
    }

    fn require_kept(&self) -> Result<()> {
        if self.kept {
            Ok(())
        } else {
            Err(SurgeError::InvalidData {
                name: "run".into(),
                reason: "a streamed run keeps only its end: run it with simulate_loop to read its trajectory".into(),
            })
        }
    }

    /// The stored step holding `t`, and `t` clamped into it.
    fn segment_at(&self, t: f64) -> Result<(&LoopSegment, f64)> {
        self.require_kept()?;
        require_finite("t", t)?;
        let k = self
            .segments
            .partition_point(|s| s.seg.t1 < t)
            .min(self.segments.len().saturating_sub(1));
        let ls = self.segments.get(k).ok_or(SurgeError::InvalidData {
            name: "run".into(),
            reason: "no steps".into(),
        })?;
        Ok((ls, t.clamp(ls.seg.t0, ls.seg.t1)))
    }

    /// The signals at time `t` (any time within the run).
    pub fn sample_at(&self, t: f64) -> Result<LoopSample> {
        let (ls, t) = self.segment_at(t)?;
        let sys = stored_system(
            &self.config,
            self.controller.as_ref(),
            ls,
            self.drive_torque0,
        );
        Ok(sys.evaluate(t, &ls.seg.eval(t)).sample)
    }

    /// The names of every signal a run carries: the loop's ([`LoopSample::NAMES`]) and its
    /// plant's own states (the 3-state model's `J`), for [`LoopResponse::signal`].
    ///
    /// ```
    /// let run = surge::sim::LoopBuilder::new(surge::sim::PaperPlant).t_end(1.0).build().unwrap().simulate().unwrap();
    /// assert!(run.signal_names().iter().any(|n| n == "phi"));
    /// ```
    pub fn signal_names(&self) -> Vec<String> {
        let mut names: Vec<String> = LoopSample::NAMES.iter().map(|s| s.to_string()).collect();
        if let Some(u) = self.config.plant.user() {
            names.extend((2..u.states()).map(|i| u.state_name(i)));
        }
        names.extend(
            self.controller
                .state_names()
                .into_iter()
                .map(|n| format!("controller.{n}")),
        );
        names
    }

    /// The controller's states at time `t`, by name ([`Controller::state_names`]).
    ///
    /// ```
    /// use surge::control::Mras;
    /// let run = surge::sim::LoopBuilder::new(surge::sim::PaperPlant)
    ///     .controller(Mras::new(1.0).unwrap())
    ///     .build().unwrap().simulate().unwrap();
    /// let c = run.controller_states_at(30.0).unwrap();
    /// assert_eq!(c[5], ("k1".to_string(), run.last.k1));
    /// assert_eq!(c[0], ("ym".to_string(), run.last.ym));
    /// ```
    pub fn controller_states_at(&self, t: f64) -> Result<Vec<(String, f64)>> {
        let (ls, t) = self.segment_at(t)?;
        let y = ls.seg.eval(t);
        Ok(self
            .controller
            .state_names()
            .into_iter()
            .zip(
                controller_states(self.controller.as_ref(), &y)
                    .iter()
                    .copied(),
            )
            .collect())
    }

    /// One signal by name on the uniform grid of spacing `dt` that [`LoopResponse::sample`]
    /// walks (the end included); an unknown name is an error that lists the names.
    ///
    /// ```
    /// use surge::control::Mras;
    /// let run = surge::sim::LoopBuilder::new(surge::sim::PaperPlant)
    ///     .controller(Mras::new(1.0).unwrap())
    ///     .build().unwrap().simulate().unwrap();
    /// let y = run.signal("y", 0.5).unwrap();
    /// assert_eq!(y.len(), run.sample(0.5).unwrap().len());
    /// assert_eq!(*y.last().unwrap(), run.last.y);
    /// assert!(run.signal("speed", 0.5).unwrap_err().to_string().contains("phi"));
    /// ```
    pub fn signal(&self, name: &str, dt: f64) -> Result<Vec<f64>> {
        let extra = self.config.plant.user().and_then(|u| {
            (2..u.states())
                .find(|&i| u.state_name(i) == name)
                .map(|i| i - 2)
        });
        if LoopSample::NAMES.contains(&name) {
            let mut out = Vec::new();
            self.for_each_sample(dt, |s| {
                out.push(s.get(name).unwrap_or(f64::NAN));
                Ok(())
            })?;
            return Ok(out);
        }
        if let Some(own) = name.strip_prefix("controller.") {
            if let Some(i) = self.controller.state_names().iter().position(|n| n == own) {
                let mut out = Vec::new();
                self.for_each_sample(dt, |s| {
                    out.push(self.controller_states_at(s.t)?[i].1);
                    Ok(())
                })?;
                return Ok(out);
            }
        }
        let Some(i) = extra else {
            return Err(SurgeError::InvalidData {
                name: format!("signal {name:?}"),
                reason: format!("not one of {}", self.signal_names().join(", ")),
            });
        };
        let mut out = Vec::new();
        self.for_each_sample(dt, |s| {
            out.push(self.plant_states_at(s.t)?[i].1);
            Ok(())
        })?;
        Ok(out)
    }

    /// A plant of your own's extra states at time `t`, by name ([`Plant::state_name`](super::Plant::state_name));
    /// empty for the crate's paper and coupled plants.
    pub fn plant_states_at(&self, t: f64) -> Result<Vec<(String, f64)>> {
        if self.config.plant.user().is_none() {
            return Ok(vec![]);
        }
        let (ls, t) = self.segment_at(t)?;
        Ok(named_plant_states(&self.config, &ls.seg.eval(t)))
    }

    /// A network plant's pressures and flows at time `t` (`None` without a network).
    pub fn network_at(&self, t: f64) -> Result<Option<crate::network::NetworkPoint>> {
        if self.config.plant.network().is_none() {
            return Ok(None);
        }
        let (ls, t) = self.segment_at(t)?;
        let sys = stored_system(
            &self.config,
            self.controller.as_ref(),
            ls,
            self.drive_torque0,
        );
        Ok(network_point_at(&sys, ls, t))
    }
}
