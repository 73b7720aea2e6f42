//! Ziegler–Nichols reaction-curve tuning (paper §IV.C, Table 1, eq. 15; docs/model.md §5).

use crate::error::{Result, SurgeError, require_finite, require_non_negative, require_positive};
use crate::ode::{DenseSegment, Dopri5Options, Integrator};

/// Largest transfer-function order supported.
pub const MAX_ORDER: usize = 8;

/// A proper rational transfer function `num(s)/den(s)` with optional dead time.
/// Coefficients are listed from the highest power down: `1/(2s+1)` is `num = [1]`, `den = [2, 1]`.
///
/// ```
/// use surge::control::TransferFunction;
/// let g = TransferFunction::parse("1/2,1").unwrap();
/// assert_eq!(g.den, vec![2.0, 1.0]);
/// assert_eq!(g.dc_gain().unwrap(), 1.0);
/// assert!(TransferFunction::parse("1,0,0/1,1").is_err()); // improper
/// ```
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TransferFunction {
    /// Numerator coefficients, highest power first.
    pub num: Vec<f64>,
    /// Denominator coefficients, highest power first.
    pub den: Vec<f64>,
    /// Dead time.
    pub delay: f64,
}

fn parse_poly(s: &str, what: &str) -> Result<Vec<f64>> {
    let s = s
        .trim()
        .trim_start_matches(['(', '['])
        .trim_end_matches([')', ']']);
    let mut out = Vec::new();
    // Comma-separated (every entry present: "2,,1" and a trailing comma are errors) or, without
    // a comma, space-separated.
    let toks: Vec<&str> = if s.contains(',') {
        s.split(',').map(str::trim).collect()
    } else {
        s.split_whitespace().collect()
    };
    for (i, tok) in toks.iter().enumerate() {
        if tok.is_empty() {
            return Err(SurgeError::InvalidData {
                name: format!("tf {what}"),
                reason: format!("coefficient {} of '{s}' is empty", i + 1),
            });
        }
        let v: f64 = tok.parse().map_err(|_| SurgeError::InvalidData {
            name: format!("tf {what}"),
            reason: format!("'{tok}' is not a number (write coefficients, highest power first, e.g. \"1/2,1\" for 1/(2s+1))"),
        })?;
        require_finite(&format!("tf {what} coefficient"), v)?;
        out.push(v);
    }
    // Drop leading zeros.
    while out.len() > 1 && out[0] == 0.0 {
        out.remove(0);
    }
    if out.is_empty() {
        return Err(SurgeError::InvalidData {
            name: format!("tf {what}"),
            reason: "no coefficients".into(),
        });
    }
    Ok(out)
}

impl TransferFunction {
    /// A checked transfer function.
    pub fn new(num: Vec<f64>, den: Vec<f64>, delay: f64) -> Result<Self> {
        require_non_negative("delay", delay)?;
        if den.iter().all(|&v| v == 0.0) {
            return Err(SurgeError::InvalidData {
                name: "tf denominator".into(),
                reason: "is zero".into(),
            });
        }
        if den.len() < num.len() {
            return Err(SurgeError::InvalidData {
                name: "tf".into(),
                reason: format!(
                    "improper: numerator degree {} exceeds denominator degree {}",
                    num.len() - 1,
                    den.len() - 1
                ),
            });
        }
        if den.len() - 1 > MAX_ORDER {
            return Err(SurgeError::InvalidData {
                name: "tf denominator".into(),
                reason: format!("order {} exceeds the supported {MAX_ORDER}", den.len() - 1),
            });
        }
        if den.len() == 1 {
            return Err(SurgeError::InvalidData {
                name: "tf denominator".into(),
                reason: "a static gain has no reaction curve; give a dynamic denominator".into(),
            });
        }
        Ok(TransferFunction { num, den, delay })
    }

    /// Parse `"NUM/DEN"`, each a comma- or space-separated coefficient list.
    pub fn parse(s: &str) -> Result<Self> {
        let (n, d) = s.split_once('/').ok_or_else(|| SurgeError::InvalidData {
            name: "tf".into(),
            reason: format!("'{s}' has no '/': write NUM/DEN, e.g. \"1/2,1\" for 1/(2s+1)"),
        })?;
        Self::new(
            parse_poly(n, "numerator")?,
            parse_poly(d, "denominator")?,
            0.0,
        )
    }

    /// Whether every pole lies strictly left of the imaginary axis (the Routh–Hurwitz test on
    /// the denominator).
    ///
    /// ```
    /// use surge::control::TransferFunction;
    /// assert!(TransferFunction::parse("1/2,1").unwrap().is_stable());
    /// assert!(!TransferFunction::parse("1/2,0,1").unwrap().is_stable()); // undamped
    /// assert!(!TransferFunction::parse("1/1,-1").unwrap().is_stable());
    /// assert!(TransferFunction::parse("1/1,3,3,1").unwrap().is_stable()); // (s+1)³
    /// ```
    pub fn is_stable(&self) -> bool {
        let n = self.den.len();
        if n == 0 || self.den.iter().any(|c| !c.is_finite()) {
            return false;
        }
        // Routh array, row by row; stable iff the first column keeps one strict sign.
        let mut prev: Vec<f64> = self.den.iter().step_by(2).copied().collect();
        let mut cur: Vec<f64> = self.den.iter().skip(1).step_by(2).copied().collect();
        let sign = self.den[0].signum();
        if sign == 0.0 {
            return false;
        }
        for _ in 1..n {
            let Some(&c0) = cur.first() else {
                return false;
            };
            if c0 == 0.0 || c0.signum() != sign {
                return false;
            }
            let next: Vec<f64> = (0..prev.len().saturating_sub(1))
                .map(|j| {
                    let a = prev.get(j + 1).copied().unwrap_or(0.0);
                    let b = cur.get(j + 1).copied().unwrap_or(0.0);
                    (c0 * a - prev[0] * b) / c0
                })
                .collect();
            prev = cur;
            cur = next;
        }
        true
    }

    /// The steady-state gain `num(0)/den(0)`.
    pub fn dc_gain(&self) -> Result<f64> {
        let a0 = *self.den.last().unwrap_or(&0.0);
        let b0 = *self.num.last().unwrap_or(&0.0);
        if a0 == 0.0 {
            return Err(SurgeError::DegenerateTuning {
                reason: "the process has a pole at s = 0 (integrating): its step response has no steady state".into(),
            });
        }
        Ok(b0 / a0)
    }
}

/// The unit-step response of `tf` on `[0, horizon]`: samples `(t, y, y')` at `n` evenly spaced
/// times (`y'` exact, from the state-space form).
///
/// ```
/// use surge::control::{step_response_tf, TransferFunction};
/// let g = TransferFunction::parse("1/2,1").unwrap();
/// let s = step_response_tf(&g, 10.0, 101).unwrap();
/// let (t, y, dy) = s[50];
/// assert!((y - (1.0 - (-t / 2.0f64).exp())).abs() < 1e-9);
/// assert!((dy - 0.5 * (-t / 2.0f64).exp()).abs() < 1e-9);
/// ```
pub fn step_response_tf(
    tf: &TransferFunction,
    horizon: f64,
    n: usize,
) -> Result<Vec<(f64, f64, f64)>> {
    require_positive("horizon", horizon)?;
    if n < 3 {
        return Err(SurgeError::invalid(
            "points",
            n as f64,
            "must be at least 3",
        ));
    }
    let order = tf.den.len() - 1;
    let lead = tf.den[0];
    // Monic denominator s^n + a_{n-1} s^{n-1} + ... + a_0, a[i] multiplies s^i.
    let a: Vec<f64> = (0..order).map(|i| tf.den[order - i] / lead).collect();
    let mut b = vec![0.0; order + 1];
    for (k, &c) in tf.num.iter().rev().enumerate() {
        b[k] = c / lead;
    }
    let dfeed = b[order];
    let c: Vec<f64> = (0..order).map(|i| b[i] - dfeed * a[i]).collect();
    let rhs = |_t: f64, x: &[f64; MAX_ORDER], dx: &mut [f64; MAX_ORDER]| {
        *dx = [0.0; MAX_ORDER];
        dx[..order - 1].copy_from_slice(&x[1..order]);
        let mut last = 1.0; // unit step input
        for i in 0..order {
            last -= a[i] * x[i];
        }
        dx[order - 1] = last;
    };
    let output = |x: &[f64; MAX_ORDER]| -> (f64, f64) {
        let mut dx = [0.0; MAX_ORDER];
        rhs(0.0, x, &mut dx);
        let y: f64 = (0..order).map(|i| c[i] * x[i]).sum::<f64>() + dfeed;
        let dy: f64 = (0..order).map(|i| c[i] * dx[i]).sum();
        (y, dy)
    };
    let mut segs: Vec<DenseSegment<MAX_ORDER>> = Vec::new();
    Dopri5Options::tolerances(1e-11, 1e-13).integrate(
        &rhs,
        0.0,
        [0.0; MAX_ORDER],
        horizon,
        &mut [],
        &mut |s| segs.push(*s),
    )?;
    let mut out = Vec::with_capacity(n);
    let mut k = 0;
    for i in 0..n {
        let t = horizon * i as f64 / (n - 1) as f64;
        let ts = t - tf.delay;
        if ts < 0.0 {
            out.push((t, 0.0, 0.0));
            continue;
        }
        while k + 1 < segs.len() && segs[k].t1 < ts {
            k += 1;
        }
        let (y, dy) = output(&segs[k].eval(ts));
        out.push((t, y, dy));
    }
    Ok(out)
}

/// The reaction curve read off a step response: the steepest tangent and its intersections.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ReactionCurve {
    /// Steady-state gain (final change per unit step).
    pub k: f64,
    /// Apparent dead time `L`: where the tangent crosses the initial level.
    pub l: f64,
    /// Apparent time constant `T`: from `L` to where the tangent reaches the final level.
    pub t: f64,
    /// Time of the steepest slope (the inflection point).
    pub t_inflection: f64,
    /// Response there.
    pub y_inflection: f64,
    /// The steepest slope.
    pub slope: f64,
    /// Initial level.
    pub y0: f64,
}

fn curve_from(samples: &[(f64, f64, f64)], y0: f64, y_final: f64) -> Result<ReactionCurve> {
    let k = y_final - y0;
    if !(k.abs() > 0.0) {
        return Err(SurgeError::DegenerateTuning {
            reason: "the response does not change (zero gain)".into(),
        });
    }
    // Steepest slope in the direction of the change.
    let sign = k.signum();
    let mut best = 0;
    for (i, s) in samples.iter().enumerate() {
        if s.2 * sign > samples[best].2 * sign {
            best = i;
        }
    }
    let (ti, yi, m) = samples[best];
    if !(m * sign > 0.0) {
        return Err(SurgeError::DegenerateTuning {
            reason: "the response never moves towards its final value".into(),
        });
    }
    let l = ti - (yi - y0) / m;
    let t_end = ti + (y_final - yi) / m;
    Ok(ReactionCurve {
        k,
        l: if l.abs() < 1e-9 * (t_end - l).abs() {
            0.0
        } else {
            l
        },
        t: t_end - l,
        t_inflection: ti,
        y_inflection: yi,
        slope: m,
        y0,
    })
}

/// The reaction curve of a simulated transfer function (exact derivative from the state).
///
/// ```
/// use surge::control::{reaction_curve, TransferFunction};
/// // The paper's valve 1/(2s+1): steepest slope at t = 0, so L = 0 and T = 2.
/// let rc = reaction_curve(&TransferFunction::parse("1/2,1").unwrap()).unwrap();
/// assert_eq!(rc.l, 0.0);
/// assert!((rc.t - 2.0).abs() < 1e-9);
/// ```
pub fn reaction_curve(tf: &TransferFunction) -> Result<ReactionCurve> {
    let k = tf.dc_gain()?;
    require_finite("delay", tf.delay)?;
    if !tf.is_stable() {
        return Err(SurgeError::DegenerateTuning {
            reason: "the process is not stable (a pole on or right of the imaginary axis): its step response has no steady state".into(),
        });
    }
    // A dead time shifts the response: the curve of the process without it, moved by the delay
    // (the delay never dilutes the sampling of the response).
    if tf.delay != 0.0 {
        let mut rc = reaction_curve(&TransferFunction {
            delay: 0.0,
            ..tf.clone()
        })?;
        rc.l += tf.delay;
        rc.t_inflection += tf.delay;
        return Ok(rc);
    }
    // Horizon: long enough to settle. Grow it until the response is within 1e-6 of its final value.
    let mut horizon = 10.0
        * (tf.den[0].abs() / tf.den.last().map(|v| v.abs()).unwrap_or(1.0))
            .max(1e-3)
            .powf(1.0 / (tf.den.len() - 1) as f64)
        + tf.delay;
    for _ in 0..20 {
        let s = step_response_tf(tf, horizon, 20_001)?;
        let last = s[s.len() - 1];
        if (last.1 - k).abs() <= 1e-6 * k.abs().max(1e-12) {
            return curve_from(&s, 0.0, k);
        }
        horizon *= 2.0;
    }
    Err(SurgeError::DegenerateTuning {
        reason: "the step response does not settle (unstable process?)".into(),
    })
}

/// The reaction curve of measured samples `(t, y)` of a unit step applied at the first sample.
/// Slopes are central differences; the last sample is taken as the final value.
///
/// ```
/// use surge::control::reaction_curve_from_samples;
/// let pts: Vec<(f64, f64)> = (0..=2000).map(|i| { let t = i as f64 * 0.01; (t, 1.0 - (-(t - 0.5).max(0.0) / 2.0).exp()) }).collect();
/// let rc = reaction_curve_from_samples(&pts).unwrap();
/// assert!((rc.l - 0.5).abs() < 0.01);
/// ```
pub fn reaction_curve_from_samples(points: &[(f64, f64)]) -> Result<ReactionCurve> {
    if points.len() < 3 {
        return Err(SurgeError::InvalidData {
            name: "step response".into(),
            reason: format!("needs at least 3 samples, got {}", points.len()),
        });
    }
    for (i, &(t, y)) in points.iter().enumerate() {
        if !t.is_finite() || !y.is_finite() {
            return Err(SurgeError::InvalidData {
                name: "step response".into(),
                reason: format!("row {} is not finite (t = {t}, y = {y})", i + 1),
            });
        }
        if i > 0 && t <= points[i - 1].0 {
            return Err(SurgeError::InvalidData {
                name: "step response".into(),
                reason: format!("time is not increasing at row {} (t = {t})", i + 1),
            });
        }
    }
    let n = points.len();
    let mut samples = Vec::with_capacity(n);
    for i in 0..n {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        let slope = (points[b].1 - points[a].1) / (points[b].0 - points[a].0);
        samples.push((points[i].0, points[i].1, slope));
    }
    let mut rc = curve_from(&samples, points[0].1, points[n - 1].1)?;
    // Times relative to the step at the first sample.
    rc.l -= points[0].0;
    rc.t_inflection -= points[0].0;
    Ok(rc)
}

/// One row of Table 1.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ZnGains {
    /// Proportional gain.
    pub kp: f64,
    /// Integral time (`None`: no integral action).
    pub ti: Option<f64>,
    /// Derivative time.
    pub td: f64,
    /// Integral gain `Kp/Ti`.
    pub ki: f64,
    /// Derivative gain `Kp Td`.
    pub kd: f64,
}

/// Table 1 applied to `(L, T, K)`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ZieglerNichols {
    /// Dead time.
    pub l: f64,
    /// Time constant.
    pub t: f64,
    /// Process gain (Table 1 assumes 1; the gains are divided by it).
    pub k: f64,
    /// P controller.
    pub p: ZnGains,
    /// PI controller.
    pub pi: ZnGains,
    /// PID controller.
    pub pid: ZnGains,
}

/// Ziegler–Nichols' first (reaction-curve) method, Table 1: P `Kp = T/(KL)`; PI `0.9 T/(KL)`,
/// `Ti = L/0.3`; PID `1.2 T/(KL)`, `Ti = 2L`, `Td = 0.5 L`. `L = 0` is an error, not an infinite gain.
///
/// ```
/// use surge::control::ziegler_nichols;
/// let zn = ziegler_nichols(0.213, 1.79, 1.0).unwrap(); // the paper's eq. (15)
/// assert!((zn.pid.kp - 10.08).abs() < 0.005);
/// assert!(ziegler_nichols(0.0, 2.0, 1.0).is_err());
/// ```
pub fn ziegler_nichols(l: f64, t: f64, k: f64) -> Result<ZieglerNichols> {
    require_finite("L", l)?;
    require_positive("T", t)?;
    require_finite("K", k)?;
    if l < 0.0 {
        return Err(SurgeError::invalid("L", l, "must not be negative"));
    }
    if l == 0.0 {
        return Err(SurgeError::DegenerateTuning {
            reason:
                "L = 0: the steepest slope of the step response is at t = 0 (a first-order process \
                     without dead time), so Table 1 would give infinite gains"
                    .into(),
        });
    }
    if k == 0.0 {
        return Err(SurgeError::invalid("K", k, "must not be zero"));
    }
    let base = t / (k * l);
    let p = ZnGains {
        kp: base,
        ti: None,
        td: 0.0,
        ki: 0.0,
        kd: 0.0,
    };
    let pi_kp = 0.9 * base;
    let pi_ti = l / 0.3;
    let pi = ZnGains {
        kp: pi_kp,
        ti: Some(pi_ti),
        td: 0.0,
        ki: pi_kp / pi_ti,
        kd: 0.0,
    };
    let pid_kp = 1.2 * base;
    let pid = ZnGains {
        kp: pid_kp,
        ti: Some(2.0 * l),
        td: 0.5 * l,
        ki: pid_kp / (2.0 * l),
        kd: pid_kp * 0.5 * l,
    };
    // Gains that overflow (or vanish) are no tuning: name the inputs that gave them.
    for (name, v) in [
        ("P Kp", p.kp),
        ("PI Kp", pi.kp),
        ("PI Ti", pi_ti),
        ("PI Ki", pi.ki),
        ("PID Kp", pid.kp),
        ("PID Ti", 2.0 * l),
        ("PID Ki", pid.ki),
        ("PID Kd", pid.kd),
    ] {
        if !v.is_finite() || v == 0.0 {
            return Err(SurgeError::invalid(
                "L",
                l,
                format!("with T = {t} and K = {k} it gives {name} = {v} (out of range)"),
            ));
        }
    }
    Ok(ZieglerNichols {
        l,
        t,
        k,
        p,
        pi,
        pid,
    })
}
