//! Least-squares fit of the Moore–Greitzer cubic to the points of a speed line.

use crate::error::{Result, SurgeError};
use crate::model::Cubic;

/// A fitted cubic and how well it fits.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CubicFit {
    /// The fitted cubic `(psi_c0, H, W)`.
    pub cubic: Cubic,
    /// Root-mean-square residual of `psi`, in the units of the data.
    pub rms: f64,
    /// Largest absolute residual.
    pub max_residual: f64,
}

/// Fit `psi_c(phi) = psi_c0 + H (1 + 1.5 (phi/W − 1) − 0.5 (phi/W − 1)³)` to `(phi, psi)` points
/// in the least-squares sense.
///
/// With `a = 1/W` the cubic is exactly `psi_c0 + 1.5 H a² phi² − 0.5 H a³ phi³` (its constant and
/// linear terms cancel), so the fit is linear in `(c0, c2, c3)` of `c0 + c2 phi² + c3 phi³`,
/// solved by Householder QR; then `W = −c2/(3 c3)`, `H = c2 W²/1.5`, `psi_c0 = c0`. Data whose
/// best cubic has no peak at positive flow (`c2 <= 0` or `c3 >= 0`) are an error.
///
/// ```
/// use surge::map::fit_cubic;
/// use surge::model::{Characteristic, Cubic};
/// let c = Cubic::default();
/// let phi: Vec<f64> = (0..8).map(|i| 0.45 + 0.05 * i as f64).collect();
/// let psi: Vec<f64> = phi.iter().map(|&p| c.psi_c(p)).collect();
/// let f = fit_cubic(&phi, &psi).unwrap();
/// assert!((f.cubic.w - 0.25).abs() < 1e-10 && (f.cubic.h - 0.18).abs() < 1e-10);
/// assert!(f.rms < 1e-12);
/// ```
pub fn fit_cubic(phi: &[f64], psi: &[f64]) -> Result<CubicFit> {
    let n = phi.len();
    if n < 3 || psi.len() != n {
        return Err(SurgeError::InvalidData {
            name: "speed line".into(),
            reason: format!("a cubic fit needs at least 3 points, got {n}"),
        });
    }
    // Scale phi to O(1) so the columns are comparable (conditioning).
    let s = phi.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(s > 0.0) || !s.is_finite() {
        return Err(SurgeError::InvalidData {
            name: "speed line".into(),
            reason: "flows are all zero or not finite".into(),
        });
    }
    let mut a: Vec<[f64; 3]> = phi
        .iter()
        .map(|&p| {
            let x = p / s;
            [1.0, x * x, x * x * x]
        })
        .collect();
    let mut b: Vec<f64> = psi.to_vec();
    let c = householder_solve(&mut a, &mut b).ok_or_else(|| SurgeError::InvalidData {
        name: "speed line".into(),
        reason: "the points do not determine a cubic (too few distinct flows)".into(),
    })?;
    let (c0, c2, c3) = (c[0], c[1] / (s * s), c[2] / (s * s * s));
    if !(c2 > 0.0) || !(c3 < 0.0) {
        return Err(SurgeError::InvalidData {
            name: "speed line".into(),
            reason: format!(
                "the best cubic c0 + c2 phi² + c3 phi³ has c2 = {c2:.6e}, c3 = {c3:.6e}: no Moore–Greitzer peak at positive flow"
            ),
        });
    }
    let w = -c2 / (3.0 * c3);
    let h = c2 * w * w / 1.5;
    let cubic = Cubic::new(c0, h, w)?;
    let (mut ss, mut mx) = (0.0f64, 0.0f64);
    for (&p, &q) in phi.iter().zip(psi) {
        let r = q - (c0 + p * p * (c2 + c3 * p));
        ss += r * r;
        mx = mx.max(r.abs());
    }
    Ok(CubicFit {
        cubic,
        rms: (ss / n as f64).sqrt(),
        max_residual: mx,
    })
}

/// Least squares `min |A c − b|` for an `n × 3` matrix by Householder reflections.
fn householder_solve(a: &mut [[f64; 3]], b: &mut [f64]) -> Option<[f64; 3]> {
    let n = a.len();
    for k in 0..3 {
        let norm = (k..n).map(|i| a[i][k] * a[i][k]).sum::<f64>().sqrt();
        if !(norm > 0.0) {
            return None;
        }
        let alpha = if a[k][k] > 0.0 { -norm } else { norm };
        let mut v: Vec<f64> = (k..n).map(|i| a[i][k]).collect();
        v[0] -= alpha;
        let vv: f64 = v.iter().map(|x| x * x).sum();
        if !(vv > 0.0) {
            continue;
        }
        for j in k..3 {
            let dot: f64 = (k..n).map(|i| v[i - k] * a[i][j]).sum();
            let f = 2.0 * dot / vv;
            for i in k..n {
                a[i][j] -= f * v[i - k];
            }
        }
        let dot: f64 = (k..n).map(|i| v[i - k] * b[i]).sum();
        let f = 2.0 * dot / vv;
        for i in k..n {
            b[i] -= f * v[i - k];
        }
    }
    let mut c = [0.0; 3];
    for k in (0..3).rev() {
        let r = a[k][k];
        if r.abs() < 1e-13 * a[0][0].abs().max(1e-300) {
            return None;
        }
        let mut s = b[k];
        for j in k + 1..3 {
            s -= a[k][j] * c[j];
        }
        c[k] = s / r;
    }
    Some(c)
}
