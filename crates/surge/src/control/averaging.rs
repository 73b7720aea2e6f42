//! Averaging analysis of the MIT-rule adaptation (paper §V.C, eqs. 32–36, docs/model.md §6).

use crate::error::{Result, SurgeError, require_non_negative};

/// The averaged parameter dynamics at `s = 0` (eqs. 32–34), `q = k1/(1 + k2)`:
/// `k1' = −γ r² (q − 1)`, `k2' = γ r² (q − 1) q`, `k3' = 0`.
///
/// ```
/// let d = surge::control::averaged_dynamics(11.0, 10.0, 1.0, 0.55);
/// assert_eq!(d, [0.0, 0.0, 0.0]); // k1 = 1 + k2 is an equilibrium
/// ```
pub fn averaged_dynamics(k1: f64, k2: f64, gamma: f64, r: f64) -> [f64; 3] {
    let q = k1 / (1.0 + k2);
    let g = gamma * r * r;
    [-g * (q - 1.0), g * (q - 1.0) * q, 0.0]
}

/// The averaged dynamics' Jacobian, eigenvalues, and the paper's eq. (36) beside the correct value.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AveragingAnalysis {
    /// `k1`.
    pub k1: f64,
    /// `k2`.
    pub k2: f64,
    /// Adaptation gain.
    pub gamma: f64,
    /// Reference.
    pub r: f64,
    /// `(k1', k2', k3')` at this point.
    pub dynamics: [f64; 3],
    /// Jacobian of eq. (35), row-major.
    pub jacobian: [[f64; 3]; 3],
    /// Eigenvalues `(0, 0, λ)`, with `λ = −γ r² ((1+k2)² − k1(1+k2) + 2k1²)/(1+k2)³` (docs/model.md §6).
    pub eigenvalues: [f64; 3],
    /// The third eigenvalue as the paper prints it (eq. 36), which does not match its own matrix
    /// (`None` at `k1 = 0`, where the printed formula divides by zero).
    pub paper_eq36: Option<f64>,
    /// Whether `(k1, k2)` lies on the equilibrium line `k1 = 1 + k2`.
    pub on_equilibrium_line: bool,
}

/// Analyse the averaged adaptation at `(k1, k2)`.
///
/// ```
/// let a = surge::control::averaging_analysis(10.0, 10.0, 1.0, 0.55).unwrap();
/// assert!(a.eigenvalues[2] < 0.0);
/// assert!((a.eigenvalues[2] - (a.jacobian[0][0] + a.jacobian[1][1])).abs() < 1e-15);
/// assert!((a.paper_eq36.unwrap() - a.eigenvalues[2]).abs() > 1e-3); // the erratum
/// ```
pub fn averaging_analysis(k1: f64, k2: f64, gamma: f64, r: f64) -> Result<AveragingAnalysis> {
    // The loop calls gains beyond GAIN_BOUND diverged; the averaged dynamics take the same range.
    let bound = super::mras::GAIN_BOUND;
    crate::error::require_within("k1", k1, -bound, bound)?;
    crate::error::require_within("k2", k2, -bound, bound)?;
    require_non_negative("gamma", gamma)?;
    crate::error::require_within("gamma", gamma, 0.0, 1e6)?;
    crate::error::require_within("r", r, -1e3, 1e3)?;
    let p = 1.0 + k2;
    if p.abs() < 1e-12 {
        return Err(SurgeError::invalid("k2", k2, "k2 = -1 makes 1 + k2 zero"));
    }
    let g = gamma * r * r;
    let jacobian = [
        [-g / p, g * k1 / (p * p), 0.0],
        [
            g * (2.0 * k1 / (p * p) - 1.0 / p),
            g * (k1 / (p * p) - 2.0 * k1 * k1 / (p * p * p)),
            0.0,
        ],
        [0.0, 0.0, 0.0],
    ];
    let lambda = -g * (p * p - k1 * p + 2.0 * k1 * k1) / (p * p * p);
    let paper_eq36 = (k1 != 0.0)
        .then(|| -((k2 - 1.0 / (5.0 * k1) + 1.0).powi(2) + k1 * k1 / 75.0) / (p * p * p) * g);
    Ok(AveragingAnalysis {
        k1,
        k2,
        gamma,
        r,
        dynamics: averaged_dynamics(k1, k2, gamma, r),
        jacobian,
        eigenvalues: [0.0, 0.0, lambda],
        paper_eq36,
        on_equilibrium_line: (k1 - p).abs() <= 1e-9 * (1.0 + k1.abs()),
    })
}
