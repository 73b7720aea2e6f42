//! Step-response metrics of a run: rise time, settling times and steady-state error, read off
//! the run's dense output.

use super::trajectory::LoopResponse;
use crate::error::Result;

/// How the measured flow answered a step.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StepResponse {
    /// The final value `y(t_end)`.
    pub final_value: f64,
    /// 10–90 % rise time of `y` (from its start, 0, to its final value; NaN if not crossed).
    pub rise_time: f64,
    /// Last time `y` left the ±2 % band around its final value (from the run's metrics).
    pub settling_time_2: Option<f64>,
    /// The same for the ±5 % band, read on the grid (0 if it never left it).
    pub settling_time_5: f64,
    /// `r − y` at the end.
    pub steady_state_error: f64,
}

impl StepResponse {
    /// Read off `run` on a grid of spacing `dt` (crossings interpolated linearly between grid
    /// points).
    ///
    /// ```
    /// use surge::control::{Pid, Reference, Valve};
    /// use surge::sim::{simulate_loop, LoopConfig, StartPreset, StepResponse};
    /// // The valve alone under a P controller: y = 1 − e^{−t (1 + K)/τ}/(…): first order.
    /// let cfg = LoopConfig {
    ///     reference: Reference::Constant(1.0),
    ///     disturbance: surge::control::Profile::Lag { target: 0.0, tau: 1.0 }, d0: Some(0.0),
    ///     valve: Valve { tau: 2.0, co_min: -1e6, co_max: 1e6, ..Valve::default() },
    ///     start: StartPreset::Zero, t_end: 20.0, ..LoopConfig::default() };
    /// let p = Pid { kp: 1.0, ..Pid::paper_pd() };
    /// let p = Pid { kd: 0.0, ..p };
    /// let run = simulate_loop(&cfg, &p).unwrap();
    /// let s = StepResponse::of(&run, 1e-4).unwrap();
    /// // y = (1 − e^{−t})/2: final 0.5, rise ln 9 = 2.1972.
    /// assert!((s.final_value - 0.5).abs() < 1e-6);
    /// assert!((s.rise_time - 9f64.ln()).abs() < 1e-3);
    /// assert!((s.steady_state_error - 0.5).abs() < 1e-6);
    /// ```
    pub fn of(run: &LoopResponse, dt: f64) -> Result<StepResponse> {
        let fine = run.sample(dt)?;
        let yf = run.metrics.final_y;
        let cross = |level: f64| -> f64 {
            fine.windows(2)
                .find(|w| w[0].y < level && w[1].y >= level)
                .map(|w| w[0].t + (w[1].t - w[0].t) * (level - w[0].y) / (w[1].y - w[0].y))
                .unwrap_or(f64::NAN)
        };
        let last_out = |band: f64| -> f64 {
            fine.iter()
                .rposition(|s| (s.y - yf).abs() > band * yf)
                .map(|i| fine[(i + 1).min(fine.len() - 1)].t)
                .unwrap_or(0.0)
        };
        Ok(StepResponse {
            final_value: yf,
            rise_time: cross(0.9 * yf) - cross(0.1 * yf),
            settling_time_2: run.metrics.settling_time,
            settling_time_5: last_out(0.05),
            steady_state_error: run.last.r - yf,
        })
    }
}
