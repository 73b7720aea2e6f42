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

impl LoopSample {
    /// The names of its signals, in the order of its fields.
    pub const NAMES: [&'static str; 14] = [
        "t", "d", "x", "co", "y", "ym", "u", "k1", "k2", "k3", "phi", "psi", "r", "n",
    ];

    /// A signal by name ([`LoopSample::NAMES`]); `None` for another name.
    ///
    /// ```
    /// let s = surge::sim::LoopSample { phi: 0.4, n: 0.9, ..Default::default() };
    /// assert_eq!(s.get("phi"), Some(0.4));
    /// assert_eq!(s.get("n"), Some(0.9));
    /// assert_eq!(s.get("speed"), None);
    /// ```
    pub fn get(&self, name: &str) -> Option<f64> {
        Some(match name {
            "t" => self.t,
            "d" => self.d,
            "x" => self.x,
            "co" => self.co,
            "y" => self.y,
            "ym" => self.ym,
            "u" => self.u,
            "k1" => self.k1,
            "k2" => self.k2,
            "k3" => self.k3,
            "phi" => self.phi,
            "psi" => self.psi,
            "r" => self.r,
            "n" => self.n,
            _ => return None,
        })
    }
}
