//! What a run did, as numbers and events (the types; `metrics.rs` computes them from the
//! trajectory).

/// What a run did, in numbers.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LoopMetrics {
    /// Measured flow at the end.
    pub final_y: f64,
    /// Gains at the end.
    pub final_k: [f64; 3],
    /// Smallest measured flow.
    pub min_y: f64,
    /// When it occurred.
    pub min_y_time: f64,
    /// Time with `y` below the surge line.
    pub time_below_surge_line: f64,
    /// The surge line used.
    pub surge_line: f64,
    /// Last time `y` left the ±2 % band around its final value (`None`: still outside at the end).
    pub settling_time: Option<f64>,
    /// How far `y` rises above its final value after its minimum, in % of the final value.
    pub overshoot_percent: f64,
    /// `∫ (r − y)² dt`.
    pub ise: f64,
    /// Largest `|k_i(t) − k_i(0)|` over the run.
    pub max_gain_change: f64,
    /// Fraction of the run with the valve saturated (either end).
    pub valve_saturated_fraction: f64,
    /// Smallest compressor flow `phi` (coupled plant; `min_y` for the paper loop).
    pub min_phi: f64,
    /// Whether `phi` went negative.
    pub flow_reversal: bool,
    /// Half the peak-to-peak swing of `phi` over the last third of the run.
    pub phi_oscillation_amplitude: f64,
    /// Mean period of that oscillation (from crossings of its mid level), if it oscillates.
    pub phi_oscillation_period: Option<f64>,
    /// Surge: a sustained oscillation of `phi` (amplitude above 0.005 in the last third), or at
    /// least one surge event (a fall of `phi` through the surge line) or a flow reversal.
    pub surge_detected: bool,
    /// A sustained oscillation of `phi` in the last third (the limit cycle, deep or mild surge).
    pub sustained_surge: bool,
    /// Falls of `phi` through the surge line (each a surge event, transient or not).
    pub surge_count: usize,
    /// Falls of `phi` through zero (flow reversals).
    pub flow_reversal_count: usize,
    /// When `phi` first fell through the surge line.
    pub first_surge_time: Option<f64>,
    /// When `phi` was smallest.
    pub min_phi_time: f64,
    /// Surge margin at the smallest `phi`, as `(phi − phi_s)/phi_s` (flow margin relative to the
    /// surge flow; negative: left of the surge line).
    pub min_surge_margin: f64,
    /// The same as `(phi − phi_s)/phi` (API 617 style); `None` where `phi <= 0`.
    pub min_surge_margin_api: Option<f64>,
    /// Smallest `y` after `y` first reached the surge line (`None` if it never did): does the
    /// flow fall back below the line once it has recovered?
    pub min_y_after_line: Option<f64>,
    /// When that minimum occurred.
    pub min_y_after_line_time: Option<f64>,
}

/// What happened to the compressor flow, and when.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SurgeEventKind {
    /// `phi` fell through the surge line.
    Surge,
    /// `phi` fell through zero.
    FlowReversal,
}

/// One surge or flow-reversal event.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SurgeEvent {
    /// When (located by root finding on the dense output).
    pub t: f64,
    /// What.
    pub kind: SurgeEventKind,
}
