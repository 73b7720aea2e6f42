//! One instant of a closed-loop run: every named signal.

/// One instant of a run, every named signal.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct LoopSample {
    /// Time.
    pub t: f64,
    /// Disturbance (upstream flow).
    pub d: f64,
    /// Valve linear state.
    pub x: f64,
    /// Recycle flow.
    pub co: f64,
    /// Measured flow.
    pub y: f64,
    /// Reference-model output.
    pub ym: f64,
    /// Controller output.
    pub u: f64,
    /// Gain k1.
    pub k1: f64,
    /// Gain k2.
    pub k2: f64,
    /// Gain k3.
    pub k3: f64,
    /// Compressor flow (coupled plant; `y` for the paper loop).
    pub phi: f64,
    /// Plenum pressure (coupled plant; 0 for the paper loop).
    pub psi: f64,
    /// Reference.
    pub r: f64,
    /// Normalised rotor speed.
    pub n: f64,
}
