//! Where the 3-state model ends: at the equilibrium, in rotating stall, in surge, or both; and
//! the critical `B` between stall and surge.

use crate::error::{Result, SurgeError, require_positive};
use crate::model::MooreGreitzer3;
use crate::ode::{Dopri5Options, Integrator};

/// The long-run state of the 3-state model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndState {
    /// Converges to an equilibrium without stall (`J → 0`, no oscillation).
    Stable,
    /// `J` settles at a positive constant, the flow does not oscillate.
    RotatingStall,
    /// The flow oscillates (a surge cycle) with `J → 0`.
    Surge,
    /// The flow oscillates and `J` stays positive (stall during the surge cycle).
    SurgeAndStall,
}

impl EndState {
    /// The state from its two facts: whether the flow surges, whether the compressor stalls.
    ///
    /// ```
    /// use surge::analysis::EndState;
    /// assert_eq!(EndState::of(true, false), EndState::Surge);
    /// assert_eq!(EndState::of(false, true), EndState::RotatingStall);
    /// ```
    pub fn of(surging: bool, stalled: bool) -> EndState {
        match (surging, stalled) {
            (true, true) => EndState::SurgeAndStall,
            (true, false) => EndState::Surge,
            (false, true) => EndState::RotatingStall,
            (false, false) => EndState::Stable,
        }
    }

    /// As printed.
    pub fn as_str(self) -> &'static str {
        match self {
            EndState::Stable => "stable",
            EndState::RotatingStall => "rotating stall",
            EndState::Surge => "surge",
            EndState::SurgeAndStall => "surge and stall",
        }
    }
}

/// What a run of the 3-state model did over its last third.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Mg3Outcome {
    /// The classification.
    pub state: EndState,
    /// Half the peak-to-peak swing of `phi`.
    pub phi_amplitude: f64,
    /// Mean of `J`.
    pub j_mean: f64,
    /// Largest `J`.
    pub j_max: f64,
    /// The state at the end.
    pub last: [f64; 3],
}

/// Thresholds: an oscillation is a `phi` swing above `1e-3`; stall a mean `J` above `1e-3`.
/// Half a swing of `phi` above this over the last third is an oscillation.
pub(crate) const OSCILLATION: f64 = 1e-3;
/// A mean stall amplitude `J` above this over the last third is rotating stall.
pub(crate) const STALL: f64 = 1e-3;

/// Integrate from `y0` to `t_end` and classify the last third.
///
/// ```
/// use surge::analysis::{classify_end_state, EndState};
/// use surge::model::MooreGreitzer3;
/// let big_b = MooreGreitzer3::xiao(2.0, 0.6).unwrap();
/// let o = classify_end_state(&big_b, [0.51, 0.66, 0.1], 3000.0).unwrap();
/// assert_eq!(o.state, EndState::Surge);
/// ```
pub fn classify_end_state(model: &MooreGreitzer3, y0: [f64; 3], t_end: f64) -> Result<Mg3Outcome> {
    require_positive("t_end", t_end)?;
    if !(y0[2] >= 0.0) {
        return Err(SurgeError::invalid(
            "J0",
            y0[2],
            "the stall amplitude must be >= 0",
        ));
    }
    let from = 2.0 * t_end / 3.0;
    let (mut pmin, mut pmax, mut jsum, mut jmax, mut n) =
        (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0f64, 0usize);
    let sol = Dopri5Options::tolerances(1e-9, 1e-11).integrate(
        model,
        0.0,
        y0,
        t_end,
        &mut [],
        &mut |s| {
            if s.t1 >= from {
                for k in 0..=4 {
                    let t = s.t0 + (s.t1 - s.t0) * k as f64 / 4.0;
                    if t < from {
                        continue;
                    }
                    let y = s.eval(t);
                    pmin = pmin.min(y[0]);
                    pmax = pmax.max(y[0]);
                    jsum += y[2];
                    jmax = jmax.max(y[2]);
                    n += 1;
                }
            }
        },
    )?;
    let amp = 0.5 * (pmax - pmin);
    let j_mean = if n > 0 { jsum / n as f64 } else { sol.y[2] };
    let state = EndState::of(amp > OSCILLATION, j_mean > STALL);
    Ok(Mg3Outcome {
        state,
        phi_amplitude: amp,
        j_mean,
        j_max: jmax,
        last: sol.y,
    })
}

/// The critical `B` between rotating stall (below) and surge (above) for the model's throttle
/// and start `y0`, bracketed by bisection to `tol`: returns `(B_stall, B_surge)`, the bracket.
pub fn critical_b(
    model: &MooreGreitzer3,
    y0: [f64; 3],
    b_lo: f64,
    b_hi: f64,
    t_end: f64,
    tol: f64,
) -> Result<(f64, f64)> {
    require_positive("tol", tol)?;
    let surges = |b: f64| -> Result<bool> {
        let o = classify_end_state(&model.with_b(b)?, y0, t_end)?;
        Ok(matches!(o.state, EndState::Surge | EndState::SurgeAndStall))
    };
    let (mut lo, mut hi) = (b_lo, b_hi);
    if surges(lo)? || !surges(hi)? {
        return Err(SurgeError::InvalidData {
            name: "B bracket".into(),
            reason: format!("B = {lo} must not surge and B = {hi} must surge"),
        });
    }
    while hi - lo > tol {
        let mid = 0.5 * (lo + hi);
        if surges(mid)? {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Ok((lo, hi))
}
