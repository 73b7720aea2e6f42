//! Metrics of a closed-loop run, read off the dense output (crossings located by root finding).

use super::config::LoopConfig;
use super::loop_metrics::{LoopMetrics, SurgeEvent, SurgeEventKind};
use super::trajectory::{LoopSample, LoopSegment};
use crate::control::ValveMode;
use crate::error::{Result, SurgeError};
use crate::ode::find_root;

/// Sub-samples per step for locating extrema and crossings (each refined by root finding).
const SUB: usize = 4;

pub(crate) fn compute_metrics(
    cfg: &LoopConfig,
    segments: &[LoopSegment],
    eval: &dyn Fn(&LoopSegment, f64) -> LoopSample,
    ise: f64,
) -> Result<(LoopMetrics, Vec<SurgeEvent>)> {
    let at = |t: f64| -> LoopSample {
        let i = segments
            .partition_point(|s| s.seg.t1 < t)
            .min(segments.len() - 1);
        eval(&segments[i], t)
    };
    // Sub-sampled series.
    let mut pts: Vec<LoopSample> = Vec::with_capacity(segments.len() * SUB + 1);
    let mut saturated = 0.0;
    for (n, ls) in segments.iter().enumerate() {
        let (t0, t1) = (ls.seg.t0, ls.seg.t1);
        let start = if n == 0 { 0 } else { 1 };
        for j in start..=SUB {
            let t = t0 + (t1 - t0) * j as f64 / SUB as f64;
            let s = eval(ls, t);
            if [s.y, s.x, s.u, s.k1, s.k2, s.k3, s.phi, s.psi, s.ym]
                .iter()
                .any(|v| !v.is_finite())
            {
                return Err(SurgeError::NonFiniteState { t });
            }
            pts.push(s);
        }
        let mode = ls
            .mode
            .unwrap_or_else(|| cfg.valve.mode_of(ls.seg.eval(0.5 * (t0 + t1))[0]));
        if mode != ValveMode::Linear {
            saturated += t1 - t0;
        }
    }
    let first = pts[0];
    let last = *pts.last().unwrap_or(&first);
    let t_total = last.t - first.t;
    let y_of = |t: f64| at(t).y;
    let root = |a: &LoopSample, b: &LoopSample, f: &dyn Fn(f64) -> f64| -> f64 {
        find_root(f, a.t, f(a.t), b.t, f(b.t), 1e-13 * b.t.max(1.0)).clamp(a.t, b.t)
    };
    // Minimum of y, refined by golden-section search around the best sample.
    let (imin, _) =
        pts.iter().enumerate().fold(
            (0, f64::INFINITY),
            |acc, (i, s)| if s.y < acc.1 { (i, s.y) } else { acc },
        );
    let (mut a, mut b) = (
        pts[imin.saturating_sub(1)].t,
        pts[(imin + 1).min(pts.len() - 1)].t,
    );
    let gr = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..80 {
        if b - a < 1e-13 {
            break;
        }
        let c = b - gr * (b - a);
        let d = a + gr * (b - a);
        if y_of(c) < y_of(d) {
            b = d;
        } else {
            a = c;
        }
    }
    let t_mid = 0.5 * (a + b);
    let (min_y_time, min_y) = if y_of(t_mid) < pts[imin].y {
        (t_mid, y_of(t_mid))
    } else {
        (pts[imin].t, pts[imin].y)
    };
    // Time below the surge line.
    let line = cfg.surge_line;
    let below = |t: f64| y_of(t) - line;
    let mut time_below = 0.0;
    for w in pts.windows(2) {
        let (fa, fb) = (w[0].y - line, w[1].y - line);
        if fa < 0.0 && fb < 0.0 {
            time_below += w[1].t - w[0].t;
        } else if (fa < 0.0) != (fb < 0.0) {
            let tc = root(&w[0], &w[1], &below);
            time_below += if fa < 0.0 { tc - w[0].t } else { w[1].t - tc };
        }
    }
    // Settling time: last exit from the 2 % band around the final value.
    let yf = last.y;
    let band = 0.02 * yf.abs();
    let outside = |t: f64| (y_of(t) - yf).abs() - band;
    let settling_time = match pts.iter().rposition(|s| (s.y - yf).abs() > band) {
        None => Some(0.0),
        Some(i) if i + 1 >= pts.len() => None,
        Some(i) => Some(root(&pts[i], &pts[i + 1], &outside)),
    };
    let peak_after = pts[imin..]
        .iter()
        .map(|s| s.y)
        .fold(f64::NEG_INFINITY, f64::max);
    let overshoot_percent = if yf != 0.0 {
        ((peak_after - yf).max(0.0) / yf.abs()) * 100.0
    } else {
        0.0
    };
    let k0 = [first.k1, first.k2, first.k3];
    let max_gain_change = pts
        .iter()
        .map(|s| {
            (s.k1 - k0[0])
                .abs()
                .max((s.k2 - k0[1]).abs())
                .max((s.k3 - k0[2]).abs())
        })
        .fold(0.0, f64::max);
    let min_phi = pts.iter().map(|s| s.phi).fold(f64::INFINITY, f64::min);
    let window: Vec<&LoopSample> = pts
        .iter()
        .filter(|s| s.t >= last.t - t_total / 3.0)
        .collect();
    let (wmin, wmax) = window
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |acc, s| {
            (acc.0.min(s.phi), acc.1.max(s.phi))
        });
    let amplitude = if window.is_empty() {
        0.0
    } else {
        0.5 * (wmax - wmin)
    };
    let mid = 0.5 * (wmax + wmin);
    // Crossings of the mid level in either direction: half periods.
    let crossings: Vec<f64> = window
        .windows(2)
        .filter(|w| (w[0].phi < mid) != (w[1].phi < mid))
        .map(|w| w[0].t + (w[1].t - w[0].t) * (mid - w[0].phi) / (w[1].phi - w[0].phi))
        .collect();
    let n = crossings.len();
    let period = (n >= 2 && amplitude > 1e-6)
        .then(|| 2.0 * (crossings[n - 1] - crossings[0]) / (n - 1) as f64);
    // The surge line at the current speed: the start speed's line moved by the fan laws
    // (`phi_s ∝ N`); at constant speed the line itself.
    let n0 = if pts[0].n > 0.0 { pts[0].n } else { 1.0 };
    let line_at = |s: &LoopSample| if s.n > 0.0 { line * s.n / n0 } else { line };
    // Excursions through the surge line (at the current speed) and flow reversals.
    let mut events = Vec::new();
    for w in pts.windows(2) {
        let (la, lb) = (line_at(&w[0]), line_at(&w[1]));
        if w[0].phi >= la && w[1].phi < lb {
            let f = |t: f64| {
                let s = at(t);
                s.phi - line_at(&s)
            };
            events.push(SurgeEvent {
                t: root(&w[0], &w[1], &f),
                kind: SurgeEventKind::Surge,
            });
        }
        if w[0].phi >= 0.0 && w[1].phi < 0.0 {
            let f = |t: f64| at(t).phi;
            events.push(SurgeEvent {
                t: root(&w[0], &w[1], &f),
                kind: SurgeEventKind::FlowReversal,
            });
        }
    }
    let (min_margin, min_margin_api) = pts.iter().fold((f64::INFINITY, f64::INFINITY), |acc, s| {
        let l = line_at(s);
        let api = if s.phi > 0.0 {
            (s.phi - l) / s.phi
        } else {
            f64::NEG_INFINITY
        };
        (acc.0.min((s.phi - l) / l), acc.1.min(api))
    });
    let count = |k: SurgeEventKind| events.iter().filter(|e| e.kind == k).count();
    let (surge_count, flow_reversal_count) = (
        count(SurgeEventKind::Surge),
        count(SurgeEventKind::FlowReversal),
    );
    let min_phi_time = pts
        .iter()
        .fold((f64::INFINITY, 0.0), |acc, s| {
            if s.phi < acc.0 { (s.phi, s.t) } else { acc }
        })
        .1;
    let after = pts.iter().position(|s| s.y >= line);
    let (min_y_after_line, min_y_after_line_time) = match after {
        Some(i) => {
            let m = pts[i..].iter().fold((f64::INFINITY, 0.0), |acc, s| {
                if s.y < acc.0 { (s.y, s.t) } else { acc }
            });
            (Some(m.0), Some(m.1))
        }
        None => (None, None),
    };
    // The surge detector (§11: a fast drop of the flow within its window, or a reversal): the
    // case's own runs in the loop (the driver counts it); without one, the default detector
    // scans the recorded samples here.
    let detector_events = if cfg.detector.is_none() {
        let mut det = super::surge_detector::SurgeDetectorState::new(
            super::surge_detector::SurgeDetector::default(),
        );
        // at the detector's scan time, as the instrument sees the flow
        let scan = det.settings.scan;
        let mut next = f64::NEG_INFINITY;
        let mut count = 0;
        for s in &pts {
            if s.t >= next {
                next = s.t + scan;
                count += usize::from(det.update(s.t, s.phi).is_some());
            }
        }
        count
    } else {
        0
    };
    // A sustained surge cycle: a periodic oscillation that reaches left of the surge line at the
    // current speed (a controller hunting right of the line is neither surge nor an excursion).
    let sustained = amplitude > 0.005 && period.is_some() && wmin < line_at(&last);
    events.sort_by(|a, b| a.t.total_cmp(&b.t));
    let metrics = LoopMetrics {
        final_y: yf,
        final_k: [last.k1, last.k2, last.k3],
        min_y,
        min_y_time,
        time_below_surge_line: time_below,
        surge_line: line,
        settling_time,
        overshoot_percent,
        ise,
        max_gain_change,
        valve_saturated_fraction: if t_total > 0.0 {
            saturated / t_total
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
        min_phi_time,
        min_surge_margin: min_margin,
        min_surge_margin_api: (min_phi > 0.0).then_some(min_margin_api),
        min_y_after_line,
        min_y_after_line_time,
    };
    Ok((metrics, events))
}
