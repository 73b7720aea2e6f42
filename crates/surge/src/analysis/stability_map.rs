//! The stability map: every linear quantity sampled over `phi`, and the surge point over `B`.

use super::{Classification, linearize_at_flow, surge_point};
use crate::error::{Result, SurgeError, require_finite};
use crate::model::{Characteristic, Greitzer};
use rayon::prelude::*;

/// One row of the stability map.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StabilityRow {
    /// Equilibrium flow.
    pub phi: f64,
    /// Equilibrium pressure rise.
    pub psi: f64,
    /// Throttle setting.
    pub g: f64,
    /// Trace (= Bendixson `R` on the equilibrium line, eq. 12).
    pub trace: f64,
    /// Determinant.
    pub determinant: f64,
    /// Discriminant (eq. 10, exact coefficients).
    pub discriminant: f64,
    /// Real part of the eigenvalues (`trace/2`).
    pub real_part: f64,
    /// |Imaginary part| (0 for real eigenvalues).
    pub imag_part: f64,
    /// Classification.
    pub classification: Classification,
}

/// Sample `points` equilibria evenly on `[from, to]` (in parallel).
///
/// ```
/// use surge::analysis::stability_map;
/// use surge::model::{Cubic, Greitzer};
/// let m = Greitzer::new(Cubic::default(), 0.8, 1.0).unwrap();
/// let rows = stability_map(&m, 0.01, 0.79, 80).unwrap();
/// assert_eq!(rows.len(), 80);
/// assert!(rows.iter().all(|r| r.discriminant < 0.0));
/// ```
pub fn stability_map<C: Characteristic + Clone>(
    model: &Greitzer<C>,
    from: f64,
    to: f64,
    points: usize,
) -> Result<Vec<StabilityRow>> {
    require_finite("from", from)?;
    require_finite("to", to)?;
    if from <= 0.0 {
        return Err(SurgeError::invalid("from", from, "must be positive"));
    }
    if to <= from {
        return Err(SurgeError::invalid("to", to, "must be greater than from"));
    }
    if points < 2 {
        return Err(SurgeError::invalid(
            "points",
            points as f64,
            "must be at least 2",
        ));
    }
    (0..points)
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| {
            let phi = from + (to - from) * i as f64 / (points - 1) as f64;
            let lin = linearize_at_flow(model, phi)?;
            Ok(StabilityRow {
                phi,
                psi: lin.point.psi,
                g: lin.point.g,
                trace: lin.trace,
                determinant: lin.determinant,
                discriminant: lin.discriminant,
                real_part: lin.eigenvalues[0].re,
                imag_part: lin.eigenvalues[0].im.abs(),
                classification: lin.classification,
            })
        })
        .collect()
}

/// The surge point as a function of Greitzer's `B` (one row per `B`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SurgePointVsB {
    /// Greitzer's B.
    pub b: f64,
    /// Surge-point flow (`None` when every equilibrium on the range is stable).
    pub phi: Option<f64>,
    /// Surge-point pressure rise.
    pub psi: Option<f64>,
}

/// The surge point for each `B` in `bs`.
///
/// ```
/// use surge::analysis::surge_point_vs_b;
/// use surge::model::Cubic;
/// let rows = surge_point_vs_b(&Cubic::default(), &[0.5, 0.8, 2.0]).unwrap();
/// // Larger B moves the surge point towards the peak at 0.5.
/// assert!(rows[0].phi.unwrap() < rows[2].phi.unwrap());
/// ```
pub fn surge_point_vs_b<C: Characteristic + Clone>(
    c: &C,
    bs: &[f64],
) -> Result<Vec<SurgePointVsB>> {
    bs.iter()
        .map(|&b| {
            let m = Greitzer::new(c.clone(), b, 1.0)?;
            match surge_point(&m) {
                Ok(sp) => Ok(SurgePointVsB {
                    b,
                    phi: Some(sp.phi),
                    psi: Some(sp.psi),
                }),
                Err(SurgeError::NoSurgePoint { .. }) => Ok(SurgePointVsB {
                    b,
                    phi: None,
                    psi: None,
                }),
                Err(e) => Err(e),
            }
        })
        .collect()
}

/// The surge point at each normalised speed `n` of `speeds`: the family at that speed with
/// Greitzer's `B n` (the tip speed scales `B`); `None` where every equilibrium is stable.
///
/// ```
/// use surge::analysis::surge_point_vs_speed;
/// use surge::map::SpeedFamily;
/// let rows = surge_point_vs_speed(&SpeedFamily::default(), 0.8, &[1.0]).unwrap();
/// assert!((rows[0].1.unwrap() - 0.43498).abs() < 1e-5);
/// ```
pub fn surge_point_vs_speed(
    family: &crate::map::SpeedFamily,
    b: f64,
    speeds: &[f64],
) -> Result<Vec<(f64, Option<f64>)>> {
    speeds
        .iter()
        .map(|&n| {
            let m = Greitzer::new(family.at(n), b, 1.0)?;
            Ok((n, surge_point(&m).ok().map(|s| s.phi)))
        })
        .collect()
}
