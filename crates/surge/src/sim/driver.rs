//! The integration driver: breakpoints, valve-switch events, restarts, fault monitors and
//! scans, for RK4 and DOPRI5.

use super::config::*;
use super::faults::{FaultCause, FaultRecord};
use super::metrics::compute_metrics;
use super::scans::*;
use super::surge_detector::DetectedSurge;
use super::system::*;
use super::trajectory::*;
use crate::control::{CONTROLLER_STATES, Controller, ValveMode};
use crate::error::{Result, SurgeError};
use crate::ode::{DenseSegment, Direction, Dopri5, Event, EventDetector, Integrator, Rk4, Stats};

/// The most steps a run keeps (each ~1 KB with its metrics samples, so about 2 GB): a run that
/// needs more stops with a named error instead of exhausting memory.
pub const MAX_STORED_STEPS: usize = 2_000_000;

pub(crate) fn check_stored(n: usize, t: f64) -> Result<()> {
    if n > MAX_STORED_STEPS {
        return Err(SurgeError::TooManySteps { t, steps: n });
    }
    Ok(())
}

pub(crate) fn check_gains(t: f64, k: [f64; 3]) -> Result<()> {
    if k.iter().any(|v| !v.is_finite() || v.abs() > 1e6) {
        return Err(SurgeError::GainsDiverged {
            t,
            k1: k[0],
            k2: k[1],
            k3: k[2],
        });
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
pub fn simulate_loop<K: Controller>(cfg: &LoopConfig, controller: &K) -> Result<LoopResponse> {
    let raw = if has_shaft(cfg) {
        run_loop::<K, LOOP_STATES>(cfg, controller, true)?
    } else {
        run_loop::<K, CORE_STATES>(cfg, controller, true)?
    };
    let td0 = raw.td0;
    let segments = raw.segments;
    let mode_at = |ls: &LoopSegment, t: f64| {
        stored_system(cfg, controller, ls, td0)
            .evaluate(t, &ls.seg.eval(t))
            .sample
    };
    let last_seg = segments.last().ok_or(SurgeError::InvalidData {
        name: "run".into(),
        reason: "no steps taken".into(),
    })?;
    let last = mode_at(last_seg, last_seg.seg.t1);
    let (metrics, surge_events) = compute_metrics(
        cfg,
        &segments,
        &|ls, t| mode_at(ls, t),
        last_seg.seg.y1[ISE],
    )?;
    Ok(LoopResponse {
        segments,
        switches: raw.switches,
        stats: raw.stats,
        faults: raw.faults,
        metrics,
        surge_events,
        last,
        detections: raw.detections,
        latched_at: raw.latched_at,
        drive_torque0: td0,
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
    let raw = if has_shaft(cfg) {
        run_loop::<K, LOOP_STATES>(cfg, controller, false)?
    } else {
        run_loop::<K, CORE_STATES>(cfg, controller, false)?
    };
    let ls = raw.segments.last().ok_or(SurgeError::InvalidData {
        name: "run".into(),
        reason: "no steps taken".into(),
    })?;
    let sample = stored_system(cfg, controller, ls, raw.td0)
        .evaluate(ls.seg.t1, &ls.seg.y1)
        .sample;
    Ok(LoopFinal {
        state: ls.seg.y1,
        sample,
        stats: raw.stats,
        switches: raw.switches.len(),
    })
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

pub(crate) fn run_loop<K: Controller, const N: usize>(
    cfg: &LoopConfig,
    controller: &K,
    keep: bool,
) -> Result<RawRun> {
    cfg.validate()?;
    let d0 = cfg.d0();
    let (mut s0, td0) = initial_state::<K, N>(cfg, controller, d0)?;
    // Breakpoints: profile kinks, reference steps, fault changes, (sampled-data) scan instants and
    // the detector's scans.
    let mut breaks: Vec<(f64, u8)> = cfg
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
                .collect(),
            Plant::Paper | Plant::Custom(_) => vec![],
        })
        .chain(cfg.faults.breakpoints())
        .filter(|&t| t > 0.0 && t < cfg.t_end)
        .map(|t| (t, 0))
        .collect();
    let ts = cfg.sample_time;
    for (period, flag) in [
        (ts, SAMPLE),
        (cfg.detector.map(|d| d.scan).unwrap_or(0.0), DETECT),
    ] {
        if period > 0.0 {
            let n = (cfg.t_end / period).floor() as usize;
            breaks.extend(
                (1..=n)
                    .map(|k| (k as f64 * period, flag))
                    .filter(|&(t, _)| t < cfg.t_end),
            );
        }
    }
    breaks.sort_by(|a, b| a.0.total_cmp(&b.0));
    breaks.dedup_by(|b, a| {
        if (a.0 - b.0).abs() <= 1e-12 * a.0.abs().max(1.0) {
            a.1 |= b.1;
            true
        } else {
            false
        }
    });
    breaks.push((cfg.t_end, 0));
    let mut segments: Vec<LoopSegment> = Vec::new();
    let mut switches = Vec::new();
    let mut faults: Vec<FaultRecord> = Vec::new();
    let mut stats = Stats::default();
    // The fault state from `t` on (a function of time, plus the value held at the dropout).
    let fault_state = |t: f64,
                       s: &[f64; N],
                       sys: &LoopSystem<'_, K, N>,
                       faults: &mut Vec<FaultRecord>|
     -> FaultState {
        let f = &cfg.faults;
        let mut st = sys.faults;
        let eps = 1e-12 * t.abs().max(1.0);
        if let Some((t_fail, cause)) = f.failsafe_time() {
            let reading = f.sensor_reading(t, sys.evaluate(t, s).sample.y);
            let detected = match cause {
                FaultCause::SensorNotFinite => !reading.is_finite(),
                _ => t + eps >= t_fail,
            };
            if detected && !st.failsafe {
                st.failsafe = true;
                st.hold = None;
                faults.push(FaultRecord { t, cause });
            }
        }
        match f.hold_interval() {
            Some((a, b)) if t + eps >= a && t + eps < b && !st.failsafe => {
                if st.hold.is_none() {
                    st.hold = Some(
                        LoopSystem {
                            faults: FaultState::default(),
                            ..*sys
                        }
                        .evaluate(t, s)
                        .signals
                        .y,
                    );
                }
            }
            _ => st.hold = None,
        }
        if let Some(t_stuck) = f.valve_stuck_at {
            st.stuck = t + eps >= t_stuck;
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
    };
    sys.faults = fault_state(0.0, &s0, &sys, &mut faults);
    let mut scans = Scans::new(cfg);
    let flags0 =
        (if ts > 0.0 { SAMPLE } else { 0 }) | (if cfg.detector.is_some() { DETECT } else { 0 });
    scans.at(&mut sys, 0.0, &mut s0, flags0, true);
    // Stuck-valve detection: command and position disagree for longer than detect_time.
    let mut disagree_since: Option<f64> = None;
    let mut stuck_declared = false;
    let mut watch = |t: f64, ev: &Evaluated, faults: &mut Vec<FaultRecord>| {
        if stuck_declared {
            return;
        }
        let target = ev.sample.u.clamp(cfg.valve.co_min, cfg.valve.co_max);
        let position = ev.sample.x.clamp(cfg.valve.co_min, cfg.valve.co_max);
        if (target - position).abs() > cfg.faults.disagreement
            && cfg.faults.valve_stuck_at.is_some_and(|ts| t >= ts)
        {
            let since = *disagree_since.get_or_insert(t);
            if t - since >= cfg.faults.detect_time {
                faults.push(FaultRecord {
                    t,
                    cause: FaultCause::ValveStuck,
                });
                stuck_declared = true;
            }
        } else {
            disagree_since = None;
        }
    };
    let gains_of = |y: &[f64; N]| {
        controller.gains(
            y[C0..C0 + CONTROLLER_STATES]
                .try_into()
                .unwrap_or(&[0.0; CONTROLLER_STATES]),
        )
    };
    let segment = |seg: &DenseSegment<N>, sys: &LoopSystem<'_, K, N>, mode| LoopSegment {
        seg: widen(seg),
        mode,
        u_held: sys.u_held,
        faults: sys.faults,
        surges: sys.surges,
    };
    match cfg.solver {
        Solver::Rk4 { h } => {
            let mut t = 0.0;
            let mut s = s0;
            for &(tb, flags) in &breaks {
                if !keep {
                    // Final-state-only path: no dense output, gains checked at the breakpoints.
                    let (y, st) = Rk4 { h }.integrate_final(&sys, t, s, tb)?;
                    stats += st;
                    check_gains(tb, gains_of(&y))?;
                    let seg = DenseSegment {
                        t0: t,
                        t1: tb,
                        h: tb - t,
                        y0: s,
                        y1: y,
                        r: [y, [0.0; N], [0.0; N], [0.0; N], [0.0; N]],
                    };
                    segments.clear();
                    segments.push(segment(&seg, &sys, None));
                    t = tb;
                    s = y;
                } else {
                    let mut err = None;
                    let frozen = sys;
                    let sol = Rk4 { h }.integrate(&sys, t, s, tb, &mut [], &mut |seg| {
                        if err.is_none() {
                            err = check_gains(seg.t1, gains_of(&seg.y1)).err();
                        }
                        segments.push(segment(seg, &frozen, None));
                        if err.is_none() {
                            err = check_stored(segments.len(), seg.t1).err();
                        }
                    })?;
                    if let Some(e) = err {
                        return Err(e);
                    }
                    stats += sol.stats;
                    t = sol.t;
                    s = sol.y;
                }
                let ev = sys.evaluate(t, &s);
                watch(t, &ev, &mut faults);
                sys.faults = fault_state(t, &s, &sys, &mut faults);
                scans.at(&mut sys, t, &mut s, flags, false);
            }
        }
        Solver::Dopri5(opts) => {
            let lo = cfg.valve.co_min;
            let hi = cfg.valve.co_max;
            let g_lo = move |_t: f64, s: &[f64; N]| s[X] - lo;
            let g_hi = move |_t: f64, s: &[f64; N]| s[X] - hi;
            let all_events = [
                Event::new(&g_lo, Direction::Either, true),
                Event::new(&g_hi, Direction::Either, true),
            ];
            // A stroke-limited valve's command is clamped to its range, so its position never
            // crosses the ends: no switches to locate, the mode is read off the state.
            let stroked = cfg.valve.open_time.is_some() || cfg.valve.close_time.is_some();
            let events: &[Event<'_, N>] = if stroked { &[] } else { &all_events };
            let mut mode = cfg.valve.mode_of(s0[X]);
            sys.mode = if stroked { None } else { Some(mode) };
            // No algebraic loop where the sensor reads a state (the duct flow, a user's plant).
            let duct = matches!(
                cfg.plant,
                Plant::Coupled(CoupledPlant {
                    measure: Measurement::Duct,
                    ..
                }) | Plant::Custom(_)
            );
            let mut stepper = Dopri5::new(&sys, 0.0, s0, cfg.t_end, opts)?;
            let mut detector = EventDetector::new(events, 0.0, &s0);
            let mut hits = Vec::new();
            let mut bi = 0;
            while stepper.t() < cfg.t_end {
                let (tb, flags) = breaks[bi];
                let seg = *stepper.step(&sys, tb)?;
                let c_end: &[f64; CONTROLLER_STATES] = seg.y1[C0..C0 + CONTROLLER_STATES]
                    .try_into()
                    .unwrap_or(&[0.0; CONTROLLER_STATES]);
                let k_end = controller.gains(c_end);
                check_gains(seg.t1, k_end)?;
                // The algebraic loop u (1 − slope q) = …: only in the valve's linear region with a
                // live measurement; cheap when the controller tells its slope.
                let in_loop = mode == ValveMode::Linear
                    && sys.u_held.is_none()
                    && !sys.faults.failsafe
                    && sys.faults.hold.is_none()
                    && !duct;
                if in_loop {
                    let denominator = match controller.ydot_slope(c_end) {
                        Some(slope) => 1.0 - slope / cfg.valve.tau,
                        None => sys.evaluate(seg.t1, &seg.y1).denominator,
                    };
                    if denominator.abs() < 1e-6 {
                        return Err(SurgeError::SingularAlgebraicLoop {
                            t: seg.t1,
                            denominator,
                            k3: k_end[2],
                        });
                    }
                }
                hits.clear();
                if let Some(hit) = detector.process(events, &seg, &mut hits) {
                    if !keep {
                        segments.clear();
                    }
                    segments.push(segment(&seg.truncated(hit.t), &sys, Some(mode)));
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
                    stepper.restart(&sys, hit.t, y, cfg.t_end)?;
                    detector = EventDetector::new(events, hit.t, &y);
                    let side = match (hit.index, mode) {
                        (0, ValveMode::Low) | (1, ValveMode::Linear) => -f64::MIN_POSITIVE,
                        _ => f64::MIN_POSITIVE,
                    };
                    detector.set_last(hit.index, side);
                    continue;
                }
                if !keep {
                    segments.clear();
                }
                segments.push(segment(&seg, &sys, Some(mode)));
                check_stored(segments.len(), seg.t1)?;
                if cfg.faults.valve_stuck_at.is_some() {
                    watch(seg.t1, &sys.evaluate(seg.t1, &seg.y1), &mut faults);
                }
                if seg.t1 >= tb && bi + 1 < breaks.len() {
                    bi += 1;
                    let mut y = seg.y1;
                    sys.faults = fault_state(seg.t1, &y, &sys, &mut faults);
                    scans.at(&mut sys, seg.t1, &mut y, flags, false);
                    stepper.restart(&sys, seg.t1, y, cfg.t_end)?;
                }
            }
            stats = stepper.stats();
        }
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
