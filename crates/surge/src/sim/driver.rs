//! The integration driver: breakpoints, valve-switch events, restarts, fault monitors and
//! scans, for RK4 and DOPRI5.

use super::config::*;
use super::faults::FaultRecord;
use super::metrics::compute_metrics;
use super::monitors::{FaultMonitor, SensorMonitor, StuckValveMonitor};
use super::scans::*;
use super::surge_detector::DetectedSurge;
use super::system::*;
use super::trajectory::LoopSample;
use super::trajectory::*;
use crate::control::{Controller, ValveMode};
use crate::error::{Result, SurgeError};
use crate::ode::{
    AutoSwitch, DenseSegment, Direction, Dopri5, Event, EventDetector, OdeSystem, Rk4, Rk4Stepper,
    Rodas4, Stats, Stepper,
};

/// The most steps a run keeps (each ~1.4 KB in the stored layout, so about 2 GB): a run that
/// needs more stops with a named error instead of exhausting memory.
pub const MAX_STORED_STEPS: usize = 1_500_000;

pub(crate) fn check_stored(n: usize, t: f64) -> Result<()> {
    if n > MAX_STORED_STEPS {
        return Err(SurgeError::TooManySteps { t, steps: n });
    }
    Ok(())
}

pub(crate) fn check_gains(t: f64, k: [f64; 3]) -> Result<()> {
    for (name, v) in ["k1", "k2", "k3"].into_iter().zip(k) {
        if !v.is_finite() || v.abs() > 1e6 {
            return Err(SurgeError::ControllerDiverged {
                t,
                signal: name.into(),
                value: v,
            });
        }
    }
    Ok(())
}

/// Run the loop `cfg` with `controller`.
///
/// ```
/// use surge::control::Mras;
/// use surge::sim::{simulate_loop, LoopConfig};
/// let run = simulate_loop(&LoopConfig::paper(0.35), &Mras::new(1.0).unwrap()).unwrap();
/// assert!((run.metrics.final_y - 0.55).abs() < 0.01);
/// ```
pub fn simulate_loop<K: Controller + Clone + 'static>(
    cfg: &LoopConfig,
    controller: &K,
) -> Result<LoopResponse> {
    let mut raw = run_at_width(cfg, controller, Keep::All)?;
    let segments = std::mem::take(&mut raw.segments);
    kept_response(cfg, controller, raw, segments)
}

/// The response of a run whose every step is `segments`: its metrics and its last sample.
fn kept_response<K: Controller + Clone + 'static>(
    cfg: &LoopConfig,
    controller: &K,
    raw: RawRun,
    segments: Vec<LoopSegment>,
) -> Result<LoopResponse> {
    let td0 = raw.td0;
    let mode_at = |ls: &LoopSegment, t: f64| sample_at(cfg, controller, ls, t, td0);
    let last_seg = segments.last().ok_or(SurgeError::InvalidData {
        name: "run".into(),
        reason: "no steps taken".into(),
    })?;
    let last = mode_at(last_seg, last_seg.seg.t1);
    let measured = compute_metrics(
        cfg,
        &segments,
        &|ls, t| mode_at(ls, t),
        last_seg.seg.y1[ISE],
    )?;
    Ok(response(
        cfg,
        controller,
        RawRun { segments, ..raw },
        measured,
        last,
        true,
    ))
}

/// Run the loop `cfg` with `controller`, keeping every step as [`simulate_loop`] does, and tell
/// each observer every accepted step as it is taken (and the response at the end): see
/// [`StepObserver`](super::StepObserver). The response is [`simulate_loop`]'s, bit for bit.
pub fn simulate_loop_observed<K: Controller + Clone + 'static>(
    cfg: &LoopConfig,
    controller: &K,
    observers: &mut [&mut dyn super::StepObserver],
) -> Result<LoopResponse> {
    let mut segments: Vec<LoopSegment> = Vec::new();
    let mut sink = |ls: &LoopSegment, td0: f64| -> Result<()> {
        check_stored(segments.len() + 1, ls.seg.t1)?;
        let end = sample_at(cfg, controller, ls, ls.seg.t1, td0);
        for o in observers.iter_mut() {
            o.step(ls, &end)?;
        }
        segments.push(*ls);
        Ok(())
    };
    let raw = run_at_width(cfg, controller, Keep::Sink(&mut sink))?;
    let run = kept_response(cfg, controller, raw, segments)?;
    for o in observers.iter_mut() {
        o.done(&run)?;
    }
    Ok(run)
}

/// A run's response from its raw run, metrics and last sample; the surge detector's events
/// count as surge too (one verdict).
fn response<K: Controller + Clone + 'static>(
    cfg: &LoopConfig,
    controller: &K,
    raw: RawRun,
    (mut metrics, surge_events): (
        super::loop_metrics::LoopMetrics,
        Vec<super::loop_metrics::SurgeEvent>,
    ),
    last: LoopSample,
    kept: bool,
) -> LoopResponse {
    if cfg.detector.is_some() {
        metrics.detector_events = raw.detections.len();
    }
    metrics.surge_detected |= metrics.detector_events > 0;
    LoopResponse {
        config: std::sync::Arc::new(cfg.clone()),
        controller: std::sync::Arc::new(controller.clone()),
        segments: raw.segments,
        switches: raw.switches,
        stats: raw.stats,
        faults: raw.faults,
        metrics,
        surge_events,
        last,
        detections: raw.detections,
        latched_at: raw.latched_at,
        drive_torque0: raw.td0,
        kept,
    }
}

/// Runs longer than this (time units) are streamed where their trajectory is not needed
/// ([`simulate_loop_measured`]): kept, a run stores about 1.4 KB per step.
pub const STREAM_AFTER: f64 = 1e3;

/// A run whose trajectory is not needed beyond its end and metrics: kept and measured in one
/// integration where it is short (`t_end` at most [`STREAM_AFTER`]), streamed (two
/// integrations, memory independent of its length) where it is longer. The metrics are the
/// same either way.
pub fn simulate_loop_measured<K: Controller + Clone + 'static>(
    cfg: &LoopConfig,
    controller: &K,
) -> Result<LoopResponse> {
    if cfg.t_end > STREAM_AFTER {
        simulate_loop_streamed(cfg, controller, &mut [])
    } else {
        simulate_loop(cfg, controller)
    }
}

/// Watches a streamed run's signals on a grid: every [`dt`](SampleObserver::dt) from 0 (the
/// final time also), as [`LoopResponse::for_each_sample`] walks a kept run.
pub trait SampleObserver {
    /// Grid spacing (> 0).
    fn dt(&self) -> f64;
    /// The first integration is done: what the detector found (the second finds the same).
    fn first_pass(&mut self, _detections: &[DetectedSurge], _latched_at: Option<f64>) {}
    /// The signals at the next grid time, in order (during the second integration).
    fn sample(&mut self, s: &LoopSample) -> Result<()>;
    /// Whether grid point `index` (time `index · dt`) is wanted at all: the signals are not
    /// evaluated for the others (a decimated CSV); `sample` still sees every wanted one in order.
    fn wants(&self, _index: usize) -> bool {
        true
    }
}

/// Run the loop without keeping its trajectory: memory does not grow with the run's length.
/// The metrics are those of [`simulate_loop`], bit for bit (the loop is integrated twice, see
/// the metrics' two passes); the signals are handed to `observers` on their grids during the
/// second integration. The response holds the last step only: reading signals off it
/// elsewhere than its end is an error.
///
/// ```
/// use surge::control::Mras;
/// use surge::sim::{simulate_loop, simulate_loop_streamed, LoopConfig, LoopSample, SampleObserver};
/// struct Ys(Vec<f64>);
/// impl SampleObserver for Ys {
///     fn dt(&self) -> f64 { 0.5 }
///     fn sample(&mut self, s: &LoopSample) -> surge::Result<()> { self.0.push(s.y); Ok(()) }
/// }
/// let cfg = LoopConfig::paper(0.35);
/// let k = Mras::new(1.0).unwrap();
/// let mut ys = Ys(vec![]);
/// let streamed = simulate_loop_streamed(&cfg, &k, &mut [&mut ys]).unwrap();
/// let kept = simulate_loop(&cfg, &k).unwrap();
/// assert_eq!(streamed.metrics, kept.metrics);
/// assert_eq!(ys.0, kept.sample(0.5).unwrap().iter().map(|s| s.y).collect::<Vec<_>>());
/// ```
pub fn simulate_loop_streamed<K: Controller + Clone + 'static>(
    cfg: &LoopConfig,
    controller: &K,
    observers: &mut [&mut dyn SampleObserver],
) -> Result<LoopResponse> {
    for o in observers.iter() {
        crate::error::require_positive("dt", o.dt())?;
    }
    let eval = |ls: &LoopSegment, t: f64, td0: f64| sample_at(cfg, controller, ls, t, td0);
    let mut first = super::metrics::FirstPass::new(cfg);
    let mut recent = super::metrics::Recent::default();
    let mut td_a = 0.0;
    let mut sink_a = |ls: &LoopSegment, td0: f64| {
        td_a = td0;
        first.push(recent.push(ls), &|l, t| eval(l, t, td0))
    };
    let raw_a = run_at_width(cfg, controller, Keep::Sink(&mut sink_a))?;
    first.end(recent.window(), &|l, t| eval(l, t, td_a));
    for o in observers.iter_mut() {
        o.first_pass(&raw_a.detections, raw_a.latched_at);
    }
    let mut second = super::metrics::SecondPass::new(first.second_pass_input());
    let t_end = cfg.t_end;
    let mut grid: Vec<Grid> = observers.iter().map(|o| Grid::new(o.dt(), t_end)).collect();
    let mut recent = super::metrics::Recent::default();
    let mut sink_b = |ls: &LoopSegment, td0: f64| -> Result<()> {
        let eval = |l: &LoopSegment, t: f64| eval(l, t, td0);
        second.push(recent.push(ls), &eval)?;
        for (o, g) in observers.iter_mut().zip(grid.iter_mut()) {
            g.take(ls.seg.t1, |k, t| {
                if o.wants(k) {
                    o.sample(&eval(ls, t))?;
                }
                Ok(())
            })?;
        }
        Ok(())
    };
    let raw = run_at_width(cfg, controller, Keep::Sink(&mut sink_b))?;
    let last_seg = raw.segments.last().ok_or(SurgeError::InvalidData {
        name: "run".into(),
        reason: "no steps taken".into(),
    })?;
    let td0 = raw.td0;
    let eval = |l: &LoopSegment, t: f64| eval(l, t, td0);
    let last = eval(last_seg, last_seg.seg.t1);
    for (o, g) in observers.iter_mut().zip(grid.iter()) {
        // The end, where it is off the grid (the point after the grid's last).
        if g.off_grid(last_seg.seg.t1) && o.wants(g.next) {
            o.sample(&last)?;
        }
    }
    let measured = super::metrics::finish(first, second, last_seg.seg.y1[ISE])?;
    Ok(response(cfg, controller, raw, measured, last, false))
}

/// The signals of a stored (or sunk) step at `t` within it.
fn sample_at<K: Controller>(
    cfg: &LoopConfig,
    controller: &K,
    ls: &LoopSegment,
    t: f64,
    td0: f64,
) -> LoopSample {
    stored_system(cfg, controller, ls, td0)
        .evaluate(t, &ls.seg.eval(t))
        .sample
}

/// A sampling grid `0, dt, 2 dt, …` up to `t_end`, walked step by step as a run goes.
struct Grid {
    dt: f64,
    t_end: f64,
    /// The next grid index.
    next: usize,
    /// The last grid index.
    last: usize,
    /// The last grid time visited.
    visited: f64,
}

impl Grid {
    fn new(dt: f64, t_end: f64) -> Grid {
        Grid {
            dt,
            t_end,
            next: 0,
            last: (t_end / dt + 1e-9).floor() as usize,
            visited: f64::NEG_INFINITY,
        }
    }

    /// Hand `f` every grid point `(index, t)` up to a step's end `t1`.
    fn take(&mut self, t1: f64, mut f: impl FnMut(usize, f64) -> Result<()>) -> Result<()> {
        while self.next <= self.last {
            let t = (self.next as f64 * self.dt).min(self.t_end);
            if t > t1 {
                break;
            }
            f(self.next, t)?;
            self.visited = t;
            self.next += 1;
        }
        Ok(())
    }

    /// Whether the run's end `t1` lies past the last grid point visited.
    fn off_grid(&self, t1: f64) -> bool {
        t1 - self.visited > 1e-9 * self.dt
    }
}

/// What [`simulate_loop_sampled`] returns besides its samples.
pub(crate) struct SampledRun {
    pub detections: Vec<DetectedSurge>,
    pub latched_at: Option<f64>,
    pub flow_reversals: usize,
    pub last: LoopSample,
}

/// One integration whose trajectory is never stored: the signals on the grid of spacing `dt`
/// (and the end, where it is off the grid) handed to `sample` as the run goes, as
/// [`LoopResponse::for_each_sample`] would hand them; the detector's surges and the flow
/// reversals at the end. What a trip study's many runs need, at one integration each.
pub(crate) fn simulate_loop_sampled<K: Controller + Clone + 'static>(
    cfg: &LoopConfig,
    controller: &K,
    dt: f64,
    sample: &mut dyn FnMut(&LoopSample, Option<&crate::network::NetworkPoint>),
) -> Result<SampledRun> {
    crate::error::require_positive("dt", dt)?;
    let eval = |ls: &LoopSegment, t: f64, td0: f64| sample_at(cfg, controller, ls, t, td0);
    let mut first = super::metrics::FirstPass::new(cfg);
    let mut recent = super::metrics::Recent::default();
    let mut grid = Grid::new(dt, cfg.t_end);
    let mut td_a = 0.0;
    let mut sink = |ls: &LoopSegment, td0: f64| -> Result<()> {
        td_a = td0;
        let ev = |l: &LoopSegment, t: f64| eval(l, t, td0);
        first.push(recent.push(ls), &ev)?;
        grid.take(ls.seg.t1, |_, t| {
            let net = network_point_at(cfg, controller, ls, t, td0);
            sample(&ev(ls, t), net.as_ref());
            Ok(())
        })
    };
    let raw = run_at_width(cfg, controller, Keep::Sink(&mut sink))?;
    first.end(recent.window(), &|l, t| eval(l, t, td_a));
    let last_seg = raw.segments.last().ok_or(SurgeError::InvalidData {
        name: "run".into(),
        reason: "no steps taken".into(),
    })?;
    let last = eval(last_seg, last_seg.seg.t1, raw.td0);
    if grid.off_grid(last_seg.seg.t1) {
        let net = network_point_at(cfg, controller, last_seg, last_seg.seg.t1, raw.td0);
        sample(&last, net.as_ref());
    }
    Ok(SampledRun {
        detections: raw.detections,
        latched_at: raw.latched_at,
        flow_reversals: first.flow_reversals(),
        last,
    })
}

/// Run the loop and return only its end.
///
/// ```
/// use surge::control::Mras;
/// use surge::sim::{simulate_loop, simulate_loop_final, LoopConfig};
/// let cfg = LoopConfig::paper(0.35);
/// let a = simulate_loop_final(&cfg, &Mras::new(1.0).unwrap()).unwrap();
/// let b = simulate_loop(&cfg, &Mras::new(1.0).unwrap()).unwrap();
/// assert_eq!(a.sample.y, b.last.y);
/// ```
pub fn simulate_loop_final<K: Controller>(cfg: &LoopConfig, controller: &K) -> Result<LoopFinal> {
    let raw = run_at_width(cfg, controller, Keep::End)?;
    let ls = raw.segments.last().ok_or(SurgeError::InvalidData {
        name: "run".into(),
        reason: "no steps taken".into(),
    })?;
    let sample = stored_system(cfg, controller, ls, raw.td0)
        .evaluate(ls.seg.t1, &ls.seg.y1)
        .sample;
    Ok(LoopFinal::of(
        cfg,
        controller,
        &ls.seg.y1,
        sample,
        raw.stats,
        raw.switches.len(),
    ))
}

pub(crate) struct RawRun {
    pub(crate) segments: Vec<LoopSegment>,
    pub(crate) switches: Vec<SwitchEvent>,
    pub(crate) stats: Stats,
    pub(crate) faults: Vec<FaultRecord>,
    pub(crate) detections: Vec<DetectedSurge>,
    pub(crate) latched_at: Option<f64>,
    pub(crate) td0: f64,
}

/// Run the loop at the width its controller and plant need.
fn run_at_width<K: Controller>(cfg: &LoopConfig, controller: &K, keep: Keep<'_>) -> Result<RawRun> {
    if let (Solver::Rk4 { h }, Some((fastest, what))) = (cfg.solver, controller.time_scale()) {
        super::config::check_fixed_step(h, fastest, what)?;
    }
    let paper = matches!(cfg.plant, Plant::Paper);
    match loop_width(
        controller.states(),
        has_shaft(cfg),
        has_plant_slots(cfg),
        paper,
    )? {
        PAPER_STATES => run_loop::<K, PAPER_STATES>(cfg, controller, keep),
        CORE_STATES => run_loop::<K, CORE_STATES>(cfg, controller, keep),
        NETWORK_WIDTH => run_loop::<K, NETWORK_WIDTH>(cfg, controller, keep),
        SHAFT_STATES => run_loop::<K, SHAFT_STATES>(cfg, controller, keep),
        _ => run_loop::<K, LOOP_STATES>(cfg, controller, keep),
    }
}

/// What a run does with its steps.
pub(crate) enum Keep<'a> {
    /// Store every step (the trajectory).
    All,
    /// Only the end.
    End,
    /// Hand every step to a sink as it is taken, store none (the last is returned).
    /// (The sink is also told the drive torque that holds the start at rest.)
    Sink(&'a mut dyn FnMut(&LoopSegment, f64) -> Result<()>),
}

pub(crate) fn run_loop<K: Controller, const N: usize>(
    cfg: &LoopConfig,
    controller: &K,
    mut keep_mode: Keep<'_>,
) -> Result<RawRun> {
    // Dense output is built where steps are stored or handed on.
    let keep = !matches!(keep_mode, Keep::End);
    let mut sunk: Option<LoopSegment> = None;
    cfg.validate()?;
    let d0 = cfg.d0();
    let (mut s0, td0) = initial_state::<K, N>(cfg, controller, d0)?;
    // Breakpoints: profile kinks, reference steps, fault changes, (sampled-data) scan instants and
    // the detector's scans.
    let fixed: Vec<(f64, u8)> = cfg
        .disturbance
        .breakpoints()
        .into_iter()
        .chain(cfg.reference.breakpoints())
        .chain(match &cfg.plant {
            Plant::Coupled(p) => p
                .speed
                .as_ref()
                .map(|s| s.breakpoints())
                .unwrap_or_default(),
            Plant::Paper | Plant::Custom(_) => vec![],
        })
        .chain(match &cfg.plant {
            Plant::Coupled(p) => p
                .shaft
                .as_ref()
                .map(|s| [s.drive.trip_time, s.drive.recycle_open_time()])
                .into_iter()
                .flatten()
                .flatten()
                .chain(p.network.as_ref().map_or(vec![], |n| {
                    n.breakpoints(p.shaft.as_ref().and_then(|s| s.drive.trip_time))
                }))
                .collect(),
            Plant::Paper | Plant::Custom(_) => vec![],
        })
        .chain(cfg.faults.breakpoints())
        .map(|t| (t, 0))
        .collect();
    let ts = cfg.sample_time;
    let mut breaks = super::breakpoints::Breakpoints::new(
        fixed,
        &[
            (ts, SAMPLE),
            (cfg.detector.map(|d| d.scan).unwrap_or(0.0), DETECT),
        ],
        cfg.t_end,
    );
    let mut segments: Vec<LoopSegment> = Vec::new();
    let mut switches = Vec::new();
    let mut faults: Vec<FaultRecord> = Vec::new();
    // The fault monitors, in the order they act at a breakpoint.
    let mut sensor = SensorMonitor {
        faults: &cfg.faults,
    };
    let mut valve_monitor = StuckValveMonitor {
        last: None,
        faults: &cfg.faults,
        valve: &cfg.valve,
        disagree_since: None,
        declared: false,
    };
    let mut monitors: [&mut dyn FaultMonitor<K, N>; 2] = [&mut sensor, &mut valve_monitor];
    let at_breakpoint = |monitors: &mut [&mut dyn FaultMonitor<K, N>; 2],
                         sys: &LoopSystem<'_, K, N>,
                         t: f64,
                         s: &[f64; N],
                         faults: &mut Vec<FaultRecord>|
     -> FaultState {
        let mut st = sys.faults;
        for m in monitors.iter_mut() {
            m.at_breakpoint(sys, t, s, &mut st, faults);
        }
        st
    };
    let mut sys = LoopSystem::<K, N> {
        cfg,
        controller,
        mode: None,
        d0,
        u_held: None,
        faults: FaultState::default(),
        surges: 0,
        industrial: cfg.is_industrial(),
        td0,
        inv: Inverses::of(cfg),
    };
    sys.faults = at_breakpoint(&mut monitors, &sys, 0.0, &s0, &mut faults);
    let mut scans = Scans::new(cfg);
    let flags0 =
        (if ts > 0.0 { SAMPLE } else { 0 }) | (if cfg.detector.is_some() { DETECT } else { 0 });
    scans.at(&mut sys, 0.0, &mut s0, flags0, true);
    let gains_of = |y: &[f64; N]| controller.gains(controller_states(controller, y));
    // A run that keeps its trajectory stores every step (widened to the stored width); one
    // that needs only its end keeps the last step as integrated and widens it once.
    let mut last: Option<LastStep<N>> = None;
    // (`seg`, the step's interpolant, is asked for only where the run keeps its trajectory.)
    let mut store = |segments: &mut Vec<LoopSegment>,
                     (t1, y1): (f64, &[f64; N]),
                     seg: Option<&DenseSegment<N>>,
                     sys: &LoopSystem<'_, K, N>,
                     mode: Option<ValveMode>|
     -> Result<()> {
        match seg {
            Some(seg) if keep => {
                let ls = LoopSegment {
                    seg: widen(seg),
                    mode,
                    u_held: sys.u_held,
                    faults: sys.faults,
                    surges: sys.surges,
                };
                match &mut keep_mode {
                    Keep::Sink(sink) => {
                        sink(&ls, td0)?;
                        sunk = Some(ls);
                    }
                    _ => segments.push(ls),
                }
            }
            _ => {
                last = Some(LastStep {
                    t1,
                    y1: *y1,
                    mode,
                    u_held: sys.u_held,
                    faults: sys.faults,
                    surges: sys.surges,
                })
            }
        }
        Ok(())
    };
    // The valve's switches at co_min and co_max are located as events on DOPRI5's interpolant
    // (the mode is carried); RK4, and a stroke-limited valve whose command is clamped to its
    // range, read the mode off the state.
    let lo = cfg.valve.co_min;
    let hi = cfg.valve.co_max;
    let g_lo = move |_t: f64, s: &[f64; N]| s[X] - lo;
    let g_hi = move |_t: f64, s: &[f64; N]| s[X] - hi;
    let all_events = [
        Event::new(&g_lo, Direction::Either, true),
        Event::new(&g_hi, Direction::Either, true),
    ];
    let stroked = cfg.valve.open_time.is_some() || cfg.valve.close_time.is_some();
    let located = matches!(cfg.solver, Solver::Dopri5(_)) && !stroked;
    let events: &[Event<'_, N>] = if located { &all_events } else { &[] };
    let mut mode = cfg.valve.mode_of(s0[X]);
    sys.mode = if located { Some(mode) } else { None };
    // No algebraic loop where the sensor reads a state (the duct flow, a user's plant that does
    // not measure its recycle flow directly).
    let duct = match &cfg.plant {
        Plant::Coupled(p) => p.measure == Measurement::Duct,
        Plant::Custom(u) => !u.0.measures_recycle(),
        Plant::Paper => false,
    };
    let custom = matches!(cfg.plant, Plant::Custom(_));
    let mut stepper: AnyStepper<N> = match cfg.solver {
        Solver::Rk4 { h } => AnyStepper::Rk4(Rk4Stepper::new(Rk4 { h }, 0.0, s0)),
        Solver::Dopri5(opts) => AnyStepper::Dopri5(Dopri5::new(&sys, 0.0, s0, cfg.t_end, opts)?),
        Solver::Rodas4(opts) => AnyStepper::Rodas4(Rodas4::new(&sys, 0.0, s0, cfg.t_end, opts)?),
        Solver::Auto(opts) => {
            AnyStepper::Auto(Box::new(AutoSwitch::new(&sys, 0.0, s0, cfg.t_end, opts)?))
        }
    };
    let mut detector = EventDetector::new(events, 0.0, &s0);
    let mut hits = Vec::new();
    // The state the driver last stood at, and when.
    let (mut t_at, mut y_at) = (0.0, s0);
    while stepper.t() < cfg.t_end {
        let (tb, flags) = breaks.current();
        let jumped = if keep { None } else { stepper.jump(&sys, tb) };
        if let Some(y) = jumped {
            // Final-state-only path: no dense output, gains checked at the breakpoints.
            let y = y?;
            check_gains(tb, gains_of(&y))?;
            let seg = DenseSegment {
                t0: t_at,
                t1: tb,
                h: tb - t_at,
                y0: y_at,
                y1: y,
                r: [y, [0.0; N], [0.0; N], [0.0; N], [0.0; N]],
            };
            store(&mut segments, (tb, &y), Some(&seg), &sys, sys.mode)?;
            (t_at, y_at) = (tb, y);
        } else {
            let (t1, y1) = stepper.advance(&sys, tb)?;
            let k_end = gains_of(&y1);
            check_gains(t1, k_end)?;
            // The algebraic loop u (1 − slope q) = …: only in the valve's linear region with a
            // live measurement; cheap when the controller tells its slope.
            let in_loop = located
                && mode == ValveMode::Linear
                && sys.u_held.is_none()
                && !sys.faults.failsafe
                && sys.faults.hold.is_none()
                && !duct;
            if in_loop {
                let c_end = controller_states(controller, &y1);
                let denominator = match controller.ydot_slope(c_end) {
                    Some(slope) if !custom => 1.0 - slope / cfg.valve.tau,
                    _ => sys.evaluate(t1, &y1).denominator,
                };
                if denominator.abs() < 1e-6 {
                    return Err(SurgeError::SingularAlgebraicLoop {
                        t: t1,
                        denominator,
                        k3: k_end[2],
                    });
                }
            }
            hits.clear();
            // The interpolant is built only where an event crossed or the run keeps it.
            let hit = if detector.crossed(events, t1, &y1) {
                detector.locate(events, stepper.dense(), &mut hits)
            } else {
                None
            };
            if let Some(hit) = hit {
                let cut = stepper.dense().truncated(hit.t);
                store(
                    &mut segments,
                    (cut.t1, &cut.y1),
                    Some(&cut),
                    &sys,
                    Some(mode),
                )?;
                let new_mode = match (hit.index, mode) {
                    (0, ValveMode::Low) => ValveMode::Linear,
                    (0, _) => ValveMode::Low,
                    (_, ValveMode::High) => ValveMode::Linear,
                    (_, _) => ValveMode::High,
                };
                switches.push(SwitchEvent {
                    t: hit.t,
                    from: mode,
                    to: new_mode,
                });
                mode = new_mode;
                sys.mode = Some(mode);
                let mut y = hit.y;
                // Put x exactly on the boundary it crossed.
                y[X] = if hit.index == 0 { lo } else { hi };
                stepper.restart(&sys, hit.t, y)?;
                (t_at, y_at) = (hit.t, y);
                detector = EventDetector::new(events, hit.t, &y);
                let side = match (hit.index, mode) {
                    (0, ValveMode::Low) | (1, ValveMode::Linear) => -f64::MIN_POSITIVE,
                    _ => f64::MIN_POSITIVE,
                };
                detector.set_last(hit.index, side);
                continue;
            }
            let seg = if keep { Some(stepper.dense()) } else { None };
            store(&mut segments, (t1, &y1), seg, &sys, sys.mode)?;
            check_stored(segments.len(), t1)?;
            (t_at, y_at) = (t1, y1);
            if cfg.faults.valve_stuck_at.is_some() {
                let ev = sys.evaluate(t1, &y1);
                for m in monitors.iter_mut() {
                    m.after_step(t1, &ev, &mut faults);
                }
            }
            if t1 < tb {
                continue;
            }
        }
        // At the breakpoint: the monitors, then the scans; the stepper restarts from there.
        if !breaks.is_last() {
            breaks.advance();
            let mut y = y_at;
            sys.faults = at_breakpoint(&mut monitors, &sys, tb, &y, &mut faults);
            scans.at(&mut sys, tb, &mut y, flags, false);
            y_at = y;
            stepper.restart(&sys, tb, y)?;
        }
    }
    let stats = stepper.stats();
    if let Some(ls) = sunk {
        segments.push(ls);
    }
    if let Some(l) = last {
        // Only its end is read (the final state and the signals there).
        let end = DenseSegment {
            t0: l.t1,
            t1: l.t1,
            h: 0.0,
            y0: l.y1,
            y1: l.y1,
            r: [l.y1, [0.0; N], [0.0; N], [0.0; N], [0.0; N]],
        };
        segments.push(LoopSegment {
            seg: widen(&end),
            mode: l.mode,
            u_held: l.u_held,
            faults: l.faults,
            surges: l.surges,
        });
    }
    let (detections, latched_at) = match scans.detector {
        Some(d) => (d.detections, d.latched_at),
        None => (vec![], None),
    };
    Ok(RawRun {
        segments,
        switches,
        stats,
        faults,
        detections,
        latched_at,
        td0,
    })
}

/// The loop's integrator: RK4, DOPRI5, RODAS4 or the switch between the last two, each driven through [`Stepper`].
enum AnyStepper<const N: usize> {
    Rk4(Rk4Stepper<N>),
    Dopri5(Dopri5<N>),
    Rodas4(Rodas4<N>),
    Auto(Box<AutoSwitch<N>>),
}

impl<const N: usize> Stepper<N> for AnyStepper<N> {
    fn t(&self) -> f64 {
        match self {
            AnyStepper::Rk4(s) => s.t(),
            AnyStepper::Dopri5(s) => Stepper::t(s),
            AnyStepper::Rodas4(s) => Stepper::t(s),
            AnyStepper::Auto(s) => Stepper::t(s.as_ref()),
        }
    }
    #[inline]
    fn step<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Result<&DenseSegment<N>> {
        match self {
            AnyStepper::Rk4(s) => s.step(sys, t_bound),
            AnyStepper::Dopri5(s) => Stepper::step(s, sys, t_bound),
            AnyStepper::Rodas4(s) => Stepper::step(s, sys, t_bound),
            AnyStepper::Auto(s) => Stepper::step(s.as_mut(), sys, t_bound),
        }
    }
    #[inline]
    fn advance<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Result<(f64, [f64; N])> {
        match self {
            AnyStepper::Rk4(s) => s.advance(sys, t_bound),
            AnyStepper::Dopri5(s) => Stepper::advance(s, sys, t_bound),
            AnyStepper::Rodas4(s) => Stepper::advance(s, sys, t_bound),
            AnyStepper::Auto(s) => Stepper::advance(s.as_mut(), sys, t_bound),
        }
    }
    fn dense(&mut self) -> &DenseSegment<N> {
        match self {
            AnyStepper::Rk4(s) => s.dense(),
            AnyStepper::Dopri5(s) => Stepper::dense(s),
            AnyStepper::Rodas4(s) => Stepper::dense(s),
            AnyStepper::Auto(s) => Stepper::dense(s.as_mut()),
        }
    }
    fn restart<S: OdeSystem<N>>(&mut self, sys: &S, t: f64, y: [f64; N]) -> Result<()> {
        match self {
            AnyStepper::Rk4(s) => s.restart(sys, t, y),
            AnyStepper::Dopri5(s) => Stepper::restart(s, sys, t, y),
            AnyStepper::Rodas4(s) => Stepper::restart(s, sys, t, y),
            AnyStepper::Auto(s) => Stepper::restart(s.as_mut(), sys, t, y),
        }
    }
    fn stats(&self) -> Stats {
        match self {
            AnyStepper::Rk4(s) => s.stats(),
            AnyStepper::Dopri5(s) => Stepper::stats(s),
            AnyStepper::Rodas4(s) => Stepper::stats(s),
            AnyStepper::Auto(s) => Stepper::stats(s.as_ref()),
        }
    }
    fn jump<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Option<Result<[f64; N]>> {
        match self {
            AnyStepper::Rk4(s) => s.jump(sys, t_bound),
            AnyStepper::Dopri5(_) | AnyStepper::Rodas4(_) | AnyStepper::Auto(_) => None,
        }
    }
}

/// The end of the last step of a final-state run, at the width it was integrated.
struct LastStep<const N: usize> {
    t1: f64,
    y1: [f64; N],
    mode: Option<ValveMode>,
    u_held: Option<f64>,
    faults: FaultState,
    surges: u32,
}
