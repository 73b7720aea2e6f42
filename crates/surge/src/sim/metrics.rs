//! Metrics of a closed-loop run, read off the dense output as it goes (crossings located by root
//! finding on the steps at hand).
//!
//! Two passes over the steps, each holding only the last few: the first finds everything but
//! the settling time and the oscillation's period, which need the final value and the
//! oscillation's mid level; the second finds those. A run that keeps its trajectory makes both
//! passes over its stored steps; a streamed run integrates twice and keeps nothing, so its
//! memory does not grow with its length. Both give the same numbers, bit for bit.

use super::config::LoopConfig;
use super::loop_metrics::{LoopMetrics, SurgeEvent, SurgeEventKind};
use super::trajectory::{LoopSample, LoopSegment};
use crate::control::ValveMode;
use crate::error::{Result, SurgeError};
use crate::ode::find_root;

/// Sub-samples per step for locating extrema and crossings (each refined by root finding).
const SUB: usize = 4;

/// Steps kept for the root finding across a step boundary (zero-length steps at events
/// included).
const RECENT: usize = 4;

/// How a stored step's signals are read.
pub(crate) type Eval<'a> = &'a dyn Fn(&LoopSegment, f64) -> LoopSample;

/// The signals at `t` on the first of `segs` that ends at or after `t` (the last one past it).
fn at_in(segs: &[LoopSegment], eval: Eval<'_>, t: f64) -> LoopSample {
    let i = segs.partition_point(|s| s.seg.t1 < t).min(segs.len() - 1);
    eval(&segs[i], t)
}

/// The surge line at the current speed: the start speed's line moved by the fan laws
/// (`phi_s ∝ N`); at constant speed the line itself.
fn line_at(line: f64, first: Option<&LoopSample>, s: &LoopSample) -> f64 {
    let n0 = match first {
        Some(f) if f.n > 0.0 => f.n,
        _ => 1.0,
    };
    if s.n > 0.0 { line * s.n / n0 } else { line }
}

fn root(a: f64, b: f64, f: &dyn Fn(f64) -> f64) -> f64 {
    find_root(f, a, f(a), b, f(b), 1e-13 * b.max(1.0)).clamp(a, b)
}

/// The last few steps, oldest first, for a streamed run (a kept run passes slices of its
/// stored steps instead).
#[derive(Default)]
pub(crate) struct Recent {
    segs: Vec<LoopSegment>,
}

impl Recent {
    /// Add the newest step; the window to hand the passes.
    pub(crate) fn push(&mut self, ls: &LoopSegment) -> &[LoopSegment] {
        if self.segs.len() == RECENT {
            self.segs.remove(0);
        }
        self.segs.push(*ls);
        &self.segs
    }

    /// The window as it stands.
    pub(crate) fn window(&self) -> &[LoopSegment] {
        &self.segs
    }
}

/// The window of stored steps ending at step `i` (a kept run).
fn window_at(segments: &[LoopSegment], i: usize) -> &[LoopSegment] {
    &segments[i.saturating_sub(RECENT - 1)..=i]
}

/// The sub-samples of one step (the first step also its start), checked finite.
fn samples_of(
    n: usize,
    ls: &LoopSegment,
    eval: Eval<'_>,
) -> Result<([LoopSample; SUB + 1], usize)> {
    let (t0, t1) = (ls.seg.t0, ls.seg.t1);
    let start = if n == 0 { 0 } else { 1 };
    let mut out = [LoopSample::default(); SUB + 1];
    let mut k = 0;
    for j in start..=SUB {
        let t = t0 + (t1 - t0) * j as f64 / SUB as f64;
        let s = eval(ls, t);
        if [s.y, s.x, s.u, s.k1, s.k2, s.k3, s.phi, s.psi, s.ym]
            .iter()
            .any(|v| !v.is_finite())
        {
            return Err(SurgeError::NonFiniteState { t });
        }
        out[k] = s;
        k += 1;
    }
    Ok((out, k))
}

/// The minimum of y between the samples either side of the lowest, refined by golden-section
/// search; `(t, y)`.
fn refine_min(
    window: &[LoopSegment],
    eval: Eval<'_>,
    (a, b): (f64, f64),
    (t_s, y_s): (f64, f64),
) -> (f64, f64) {
    let y_of = |t: f64| at_in(window, eval, t).y;
    let (mut lo, mut hi) = (a, b);
    let gr = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..80 {
        if hi - lo < 1e-13 {
            break;
        }
        let c = hi - gr * (hi - lo);
        let d = lo + gr * (hi - lo);
        if y_of(c) < y_of(d) {
            hi = d;
        } else {
            lo = c;
        }
    }
    let t_mid = 0.5 * (lo + hi);
    if y_of(t_mid) < y_s {
        (t_mid, y_of(t_mid))
    } else {
        (t_s, y_s)
    }
}

/// The first pass: everything but the settling time and the period.
pub(crate) struct FirstPass<'c> {
    cfg: &'c LoopConfig,
    steps: usize,
    first: Option<LoopSample>,
    prev: Option<LoopSample>,
    saturated: f64,
    // The minimum of y: its sample, the sample before it, and (once the sample after it is
    // seen) its refinement between the two.
    min_y: f64,
    min_t: f64,
    min_a: f64,
    min_pending: bool,
    min_refined: Option<(f64, f64)>,
    peak_after: f64,
    time_below: f64,
    max_gain_change: f64,
    min_phi: f64,
    min_phi_time: f64,
    window_from: f64,
    wmin: f64,
    wmax: f64,
    in_window: usize,
    events: Vec<SurgeEvent>,
    min_margin: f64,
    min_margin_api: f64,
    after_line: Option<(f64, f64)>,
    detector: Option<(super::surge_detector::SurgeDetectorState, f64, usize)>,
    /// A kept run's samples `(t, y, phi, step)` for the second pass (none when streamed: the
    /// second integration evaluates them again).
    stash: Option<Vec<(f64, f64, f64, u32)>>,
}

/// What the first pass hands the second.
#[derive(Clone, Copy)]
pub(crate) struct SecondPassInput {
    yf: f64,
    band: f64,
    mid: f64,
    window_from: f64,
}

impl<'c> FirstPass<'c> {
    pub(crate) fn new(cfg: &'c LoopConfig) -> FirstPass<'c> {
        // The oscillation is measured over the run's last third (its steps end at t_end).
        let window_from = cfg.t_end - cfg.t_end / 3.0;
        let detector = cfg.detector.is_none().then(|| {
            (
                super::surge_detector::SurgeDetectorState::new(
                    super::surge_detector::SurgeDetector::default(),
                ),
                f64::NEG_INFINITY,
                0,
            )
        });
        FirstPass {
            cfg,
            steps: 0,
            first: None,
            prev: None,
            saturated: 0.0,
            min_y: f64::INFINITY,
            min_t: 0.0,
            min_a: 0.0,
            min_pending: false,
            min_refined: None,
            peak_after: f64::NEG_INFINITY,
            time_below: 0.0,
            max_gain_change: 0.0,
            min_phi: f64::INFINITY,
            min_phi_time: 0.0,
            window_from,
            wmin: f64::INFINITY,
            wmax: f64::NEG_INFINITY,
            in_window: 0,
            events: Vec::new(),
            min_margin: f64::INFINITY,
            min_margin_api: f64::INFINITY,
            after_line: None,
            detector,
            stash: None,
        }
    }

    /// The surge line at the current speed (see [`line_at`]).
    fn line_at(&self, s: &LoopSample) -> f64 {
        line_at(self.cfg.surge_line, self.first.as_ref(), s)
    }

    /// Take the next step: `window` ends with it, after up to three before it.
    pub(crate) fn push(&mut self, window: &[LoopSegment], eval: Eval<'_>) -> Result<()> {
        let Some(ls) = window.last() else {
            return Ok(());
        };
        let n = self.steps;
        self.steps += 1;
        let (pts, k) = samples_of(n, ls, eval)?;
        for s in &pts[..k] {
            self.point(*s, window, eval);
            if let Some(st) = &mut self.stash {
                st.push((s.t, s.y, s.phi, n as u32));
            }
        }
        let (t0, t1) = (ls.seg.t0, ls.seg.t1);
        let mode = ls
            .mode
            .unwrap_or_else(|| self.cfg.valve.mode_of(ls.seg.eval(0.5 * (t0 + t1))[0]));
        if mode != ValveMode::Linear {
            self.saturated += t1 - t0;
        }
        Ok(())
    }

    fn point(&mut self, s: LoopSample, window: &[LoopSegment], eval: Eval<'_>) {
        let first = *self.first.get_or_insert(s);
        let line = self.cfg.surge_line;
        let y_of = |t: f64| at_in(window, eval, t).y;
        if let Some(p) = self.prev {
            // Time below the surge line.
            let (fa, fb) = (p.y - line, s.y - line);
            if fa < 0.0 && fb < 0.0 {
                self.time_below += s.t - p.t;
            } else if (fa < 0.0) != (fb < 0.0) {
                let tc = root(p.t, s.t, &|t| y_of(t) - line);
                self.time_below += if fa < 0.0 { tc - p.t } else { s.t - tc };
            }
            // Excursions through the surge line (at the current speed) and flow reversals.
            let (la, lb) = (self.line_at(&p), self.line_at(&s));
            if p.phi >= la && s.phi < lb {
                let f0 = self.first;
                let f = |t: f64| {
                    let x = at_in(window, eval, t);
                    x.phi - line_at(line, f0.as_ref(), &x)
                };
                let t = root(p.t, s.t, &f);
                self.events.push(SurgeEvent {
                    t,
                    kind: SurgeEventKind::Surge,
                });
            }
            if p.phi >= 0.0 && s.phi < 0.0 {
                let t = root(p.t, s.t, &|t| at_in(window, eval, t).phi);
                self.events.push(SurgeEvent {
                    t,
                    kind: SurgeEventKind::FlowReversal,
                });
            }
            // The lowest sample so far was the previous one: refine it between its neighbours
            // now, while their steps are at hand (a lower one later starts over).
            if self.min_pending && s.y >= self.min_y {
                self.min_pending = false;
                self.min_refined = Some(refine_min(
                    window,
                    eval,
                    (self.min_a, s.t),
                    (self.min_t, self.min_y),
                ));
            }
        }
        // The minimum of y (the first sample that attains it) and the peak after it.
        if s.y < self.min_y {
            self.min_y = s.y;
            self.min_t = s.t;
            self.min_a = self.prev.map(|p| p.t).unwrap_or(s.t);
            self.min_pending = true;
            self.min_refined = None;
            self.peak_after = s.y;
        } else {
            self.peak_after = self.peak_after.max(s.y);
        }
        let k0 = [first.k1, first.k2, first.k3];
        self.max_gain_change = self.max_gain_change.max(
            (s.k1 - k0[0])
                .abs()
                .max((s.k2 - k0[1]).abs())
                .max((s.k3 - k0[2]).abs()),
        );
        if s.phi < self.min_phi {
            self.min_phi = s.phi;
            self.min_phi_time = s.t;
        }
        if s.t >= self.window_from {
            self.wmin = self.wmin.min(s.phi);
            self.wmax = self.wmax.max(s.phi);
            self.in_window += 1;
        }
        let l = self.line_at(&s);
        let api = if s.phi > 0.0 {
            (s.phi - l) / s.phi
        } else {
            f64::NEG_INFINITY
        };
        self.min_margin = self.min_margin.min((s.phi - l) / l);
        self.min_margin_api = self.min_margin_api.min(api);
        if self.after_line.is_none() && s.y >= line {
            self.after_line = Some((f64::INFINITY, 0.0));
        }
        if let Some(m) = &mut self.after_line {
            if s.y < m.0 {
                *m = (s.y, s.t);
            }
        }
        // The default surge detector (§11) at its scan time, as the instrument sees the flow.
        if let Some((det, next, count)) = &mut self.detector {
            if s.t >= *next {
                *next = s.t + det.settings.scan;
                *count += usize::from(det.update(s.t, s.phi).is_some());
            }
        }
        self.prev = Some(s);
    }

    /// What the second pass needs.
    /// The flow reversals found so far (after [`FirstPass::end`]: all of them).
    pub(crate) fn flow_reversals(&self) -> usize {
        self.events
            .iter()
            .filter(|e| e.kind == SurgeEventKind::FlowReversal)
            .count()
    }

    pub(crate) fn second_pass_input(&self) -> SecondPassInput {
        let yf = self.prev.map(|p| p.y).unwrap_or(0.0);
        SecondPassInput {
            yf,
            band: 0.02 * yf.abs(),
            mid: 0.5 * (self.wmax + self.wmin),
            window_from: self.window_from,
        }
    }

    /// The end of the run: a minimum at its last sample is refined up to it.
    pub(crate) fn end(&mut self, window: &[LoopSegment], eval: Eval<'_>) {
        if self.min_pending {
            self.min_pending = false;
            self.min_refined = Some(refine_min(
                window,
                eval,
                (self.min_a, self.min_t),
                (self.min_t, self.min_y),
            ));
        }
    }
}

/// The second pass: the settling time (the last exit from the 2 % band around the final
/// value) and the oscillation's half periods (crossings of its mid level).
pub(crate) struct SecondPass {
    input: SecondPassInput,
    steps: usize,
    prev: Option<(f64, f64)>,
    prev_outside: bool,
    ever_outside: bool,
    settling: Option<f64>,
    crossings: usize,
    first_crossing: f64,
    last_crossing: f64,
}

impl SecondPass {
    pub(crate) fn new(input: SecondPassInput) -> SecondPass {
        SecondPass {
            input,
            steps: 0,
            prev: None,
            prev_outside: false,
            ever_outside: false,
            settling: None,
            crossings: 0,
            first_crossing: 0.0,
            last_crossing: 0.0,
        }
    }

    /// Take the next step: `window` ends with it, after up to three before it.
    pub(crate) fn push(&mut self, window: &[LoopSegment], eval: Eval<'_>) -> Result<()> {
        let Some(ls) = window.last() else {
            return Ok(());
        };
        let n = self.steps;
        self.steps += 1;
        let (pts, k) = samples_of(n, ls, eval)?;
        for s in &pts[..k] {
            self.point(s.t, s.y, s.phi, window, eval);
        }
        Ok(())
    }

    /// The next sample (`window`: the steps around it, for the root at a band exit).
    fn point(&mut self, t: f64, y: f64, phi: f64, window: &[LoopSegment], eval: Eval<'_>) {
        let SecondPassInput {
            yf,
            band,
            mid,
            window_from,
        } = self.input;
        let outside_now = (y - yf).abs() > band;
        if let Some((pt, pphi)) = self.prev {
            // An exit from the band (the last one is the settling time).
            if self.prev_outside && !outside_now {
                let outside = |t: f64| (at_in(window, eval, t).y - yf).abs() - band;
                self.settling = Some(root(pt, t, &outside));
            }
            if pt >= window_from && (pphi < mid) != (phi < mid) {
                let c = pt + (t - pt) * (mid - pphi) / (phi - pphi);
                if self.crossings == 0 {
                    self.first_crossing = c;
                }
                self.last_crossing = c;
                self.crossings += 1;
            }
        }
        self.prev_outside = outside_now;
        self.ever_outside |= outside_now;
        self.prev = Some((t, phi));
    }
}

/// Both passes' results as the run's metrics and its surge events.
pub(crate) fn finish(
    a: FirstPass<'_>,
    b: SecondPass,
    ise: f64,
) -> Result<(LoopMetrics, Vec<SurgeEvent>)> {
    let (Some(first), Some(last)) = (a.first, a.prev) else {
        return Err(SurgeError::InvalidData {
            name: "run".into(),
            reason: "no steps taken".into(),
        });
    };
    let t_total = last.t - first.t;
    let (min_y_time, min_y) = a.min_refined.unwrap_or((a.min_t, a.min_y));
    let yf = last.y;
    let settling_time = if !b.ever_outside {
        Some(0.0)
    } else if b.prev_outside {
        None
    } else {
        b.settling
    };
    let overshoot_percent = if yf != 0.0 {
        ((a.peak_after - yf).max(0.0) / yf.abs()) * 100.0
    } else {
        0.0
    };
    let amplitude = if a.in_window == 0 {
        0.0
    } else {
        0.5 * (a.wmax - a.wmin)
    };
    let n = b.crossings;
    let period = (n >= 2 && amplitude > 1e-6)
        .then(|| 2.0 * (b.last_crossing - b.first_crossing) / (n - 1) as f64);
    let mut events = a.events;
    let count = |k: SurgeEventKind| events.iter().filter(|e| e.kind == k).count();
    let (surge_count, flow_reversal_count) = (
        count(SurgeEventKind::Surge),
        count(SurgeEventKind::FlowReversal),
    );
    let detector_events = a.detector.map(|d| d.2).unwrap_or(0);
    // A sustained surge cycle: a periodic oscillation that reaches left of the surge line at the
    // current speed (a controller hunting right of the line is neither surge nor an excursion).
    let line_last = line_at(a.cfg.surge_line, Some(&first), &last);
    let sustained = amplitude > 0.005 && period.is_some() && a.wmin < line_last;
    events.sort_by(|x, y| x.t.total_cmp(&y.t));
    let min_phi = a.min_phi;
    let metrics = LoopMetrics {
        final_y: yf,
        final_k: [last.k1, last.k2, last.k3],
        min_y,
        min_y_time,
        time_below_surge_line: a.time_below,
        surge_line: a.cfg.surge_line,
        settling_time,
        overshoot_percent,
        ise,
        max_gain_change: a.max_gain_change,
        valve_saturated_fraction: if t_total > 0.0 {
            a.saturated / t_total
        } else {
            0.0
        },
        min_phi,
        flow_reversal: min_phi < 0.0,
        phi_oscillation_amplitude: amplitude,
        phi_oscillation_period: period,
        // The headline (one verdict): a sustained surge cycle or a flow reversal here; the
        // driver adds the surge detector's events. A fall through the surge line alone is an
        // excursion (`surge_count`, `min_surge_margin`), not surge.
        surge_detected: sustained
            || detector_events > 0
            || flow_reversal_count > 0
            || min_phi < 0.0,
        detector_events,
        sustained_surge: sustained,
        surge_count,
        flow_reversal_count,
        first_surge_time: events
            .iter()
            .find(|e| e.kind == SurgeEventKind::Surge)
            .map(|e| e.t),
        min_phi_time: a.min_phi_time,
        min_surge_margin: a.min_margin,
        min_surge_margin_api: (min_phi > 0.0).then_some(a.min_margin_api),
        min_y_after_line: a.after_line.map(|m| m.0),
        min_y_after_line_time: a.after_line.map(|m| m.1),
    };
    Ok((metrics, events))
}

/// The metrics of a run whose steps are all stored: both passes over them, each step read
/// with the three before it (no copies).
pub(crate) fn compute_metrics(
    cfg: &LoopConfig,
    segments: &[LoopSegment],
    eval: Eval<'_>,
    ise: f64,
) -> Result<(LoopMetrics, Vec<SurgeEvent>)> {
    let mut a = FirstPass::new(cfg);
    a.stash = Some(Vec::with_capacity(segments.len() * SUB + 1));
    for i in 0..segments.len() {
        a.push(window_at(segments, i), eval)?;
    }
    if let Some(i) = segments.len().checked_sub(1) {
        a.end(window_at(segments, i), eval);
    }
    // The second pass over the first's samples (the same numbers as evaluating them again).
    let mut b = SecondPass::new(a.second_pass_input());
    let stash = a.stash.take().unwrap_or_default();
    for &(t, y, phi, i) in &stash {
        b.point(t, y, phi, window_at(segments, i as usize), eval);
    }
    finish(a, b, ise)
}
