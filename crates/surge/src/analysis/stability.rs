//! Linearisation at a point: Jacobian, eigenvalues, trace, determinant, discriminant (paper eqs. 6–11).

use super::equilibrium::{Equilibrium, throttle_for};
use crate::error::{Result, SurgeError, require_finite};
use crate::model::{Characteristic, Greitzer};

/// A complex number (eigenvalue).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Complex {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

/// The kind of fixed point, from trace, determinant and discriminant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Classification {
    /// Complex eigenvalues with negative real part.
    StableFocus,
    /// Complex eigenvalues with positive real part.
    UnstableFocus,
    /// Purely imaginary eigenvalues (the Hopf point itself).
    Center,
    /// Real eigenvalues, both negative.
    StableNode,
    /// Real eigenvalues, both positive.
    UnstableNode,
    /// Real eigenvalues of opposite sign.
    Saddle,
}

impl Classification {
    /// Plain words, e.g. `"unstable focus"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Classification::StableFocus => "stable focus",
            Classification::UnstableFocus => "unstable focus",
            Classification::Center => "center",
            Classification::StableNode => "stable node",
            Classification::UnstableNode => "unstable node",
            Classification::Saddle => "saddle",
        }
    }

    /// Whether the point is asymptotically stable.
    pub fn is_stable(self) -> bool {
        matches!(
            self,
            Classification::StableFocus | Classification::StableNode
        )
    }
}

impl std::fmt::Display for Classification {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The linearisation of the model at one point.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Linearization {
    /// The point.
    pub point: Equilibrium,
    /// Jacobian, row-major.
    pub jacobian: [[f64; 2]; 2],
    /// Trace (= Bendixson's `R` of eq. 12 on the equilibrium line).
    pub trace: f64,
    /// Determinant.
    pub determinant: f64,
    /// Discriminant `trace² − 4 det` of the characteristic polynomial (eq. 10).
    pub discriminant: f64,
    /// The two eigenvalues.
    pub eigenvalues: [Complex; 2],
    /// Classification.
    pub classification: Classification,
}

/// The analytic Jacobian of the model at `(phi, psi)` (paper eq. 6):
/// `[[a_phi psi_c'(phi), −a_phi], [a_psi, −a_psi g/(2 sqrt psi)]]`.
///
/// ```
/// use surge::analysis::jacobian;
/// use surge::model::{Cubic, Greitzer};
/// let m = Greitzer::new(Cubic::default(), 0.8, 0.5).unwrap();
/// let j = jacobian(&m, 0.25, 0.6);
/// assert!((j[0][0] - 0.864 * (1.0 - 0.0)).abs() < 1e-12); // 0.864 − 0.864 (4φ−1)², φ = 1/4
/// assert_eq!(j[0][1], -0.8);
/// assert_eq!(j[1][0], 1.25);
/// ```
pub fn jacobian<C: Characteristic>(model: &Greitzer<C>, phi: f64, psi: f64) -> [[f64; 2]; 2] {
    let a1 = model.flow_gain();
    let a2 = model.pressure_gain();
    [
        [a1 * model.characteristic.slope(phi), -a1],
        [a2, -a2 * model.throttle.slope(psi)],
    ]
}

/// Eigenvalues, trace, determinant, discriminant and classification at `point`.
///
/// ```
/// use surge::analysis::{linearize, throttle_for, Classification};
/// use surge::model::{Cubic, Greitzer};
/// let eq = throttle_for(&Cubic::default(), 0.4).unwrap();
/// let m = Greitzer::new(Cubic::default(), 0.8, eq.g).unwrap();
/// let lin = linearize(&m, eq).unwrap();
/// assert_eq!(lin.classification, Classification::UnstableFocus);
/// assert!((lin.eigenvalues[0].re - lin.trace / 2.0).abs() < 1e-15);
/// ```
pub fn linearize<C: Characteristic>(
    model: &Greitzer<C>,
    point: Equilibrium,
) -> Result<Linearization> {
    require_finite("phi", point.phi)?;
    require_finite("psi", point.psi)?;
    if point.psi <= 0.0 {
        return Err(SurgeError::invalid(
            "psi",
            point.psi,
            "the throttle slope g/(2 sqrt psi) needs psi > 0",
        ));
    }
    let j = jacobian(model, point.phi, point.psi);
    let trace = j[0][0] + j[1][1];
    let determinant = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let discriminant = trace * trace - 4.0 * determinant;
    let half = 0.5 * trace;
    let eigenvalues = if discriminant < 0.0 {
        let w = 0.5 * (-discriminant).sqrt();
        [Complex { re: half, im: w }, Complex { re: half, im: -w }]
    } else {
        let s = 0.5 * discriminant.sqrt();
        // Numerically stable pair: the larger-magnitude root first, then det / it.
        let big = half + s.copysign(half);
        let small = if big != 0.0 { determinant / big } else { 0.0 };
        let (l1, l2) = if big >= small {
            (big, small)
        } else {
            (small, big)
        };
        [Complex { re: l1, im: 0.0 }, Complex { re: l2, im: 0.0 }]
    };
    let classification = if determinant < 0.0 {
        Classification::Saddle
    } else if discriminant < 0.0 {
        if trace < 0.0 {
            Classification::StableFocus
        } else if trace > 0.0 {
            Classification::UnstableFocus
        } else {
            Classification::Center
        }
    } else if trace < 0.0 {
        Classification::StableNode
    } else {
        Classification::UnstableNode
    };
    Ok(Linearization {
        point,
        jacobian: j,
        trace,
        determinant,
        discriminant,
        eigenvalues,
        classification,
    })
}

/// Linearise at the equilibrium whose flow is `phi` (the throttle is chosen to put it there).
pub fn linearize_at_flow<C: Characteristic + Clone>(
    model: &Greitzer<C>,
    phi: f64,
) -> Result<Linearization> {
    let eq = throttle_for(&model.characteristic, phi)?;
    let m = model.with_throttle(eq.g)?;
    linearize(&m, eq)
}

/// The paper's printed eq. (10), with its rounded coefficient 0.39 (exact: 0.390625),
/// for the paper's own model only (B = 0.8, the cubic of eq. 1).
///
/// ```
/// let d = surge::analysis::paper_discriminant_eq10(0.4);
/// assert!(d < 0.0);
/// ```
pub fn paper_discriminant_eq10(phi: f64) -> f64 {
    let c = crate::model::Cubic::default();
    let q = phi / c.psi_c(phi);
    let m = -0.864 + 0.864 * (4.0 * phi - 1.0).powi(2);
    0.39 * q * q + m * (m - 1.25 * q) - 4.0
}

/// The paper's printed eq. (11), "real part" `−[0.625 φ/ψ_c − 0.864 + 0.864 (4φ−1)²]`: this is
/// the trace, twice the real part (docs/model.md §2). Same sign, so the same verdict.
///
/// ```
/// let r = surge::analysis::paper_real_part_eq11(0.4);
/// assert!(r > 0.0);
/// ```
pub fn paper_real_part_eq11(phi: f64) -> f64 {
    let c = crate::model::Cubic::default();
    -(0.625 * phi / c.psi_c(phi) - 0.864 + 0.864 * (4.0 * phi - 1.0).powi(2))
}
