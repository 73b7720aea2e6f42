//! Equilibria: the crossing of the throttle line with the characteristic (paper eqs. 3–5).

use crate::error::{Result, SurgeError, require_finite, require_positive};
use crate::model::Characteristic;
use crate::ode::find_root;

/// The flow range the paper analyses, `0 < phi < 0.8`.
pub const PHI_RANGE: (f64, f64) = (0.0, 0.8);

/// An operating point: `psi = psi_c(phi)` and `phi = g sqrt(psi)`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Equilibrium {
    /// Flow.
    pub phi: f64,
    /// Pressure rise.
    pub psi: f64,
    /// Throttle setting.
    pub g: f64,
}

/// The throttle setting whose equilibrium is at flow `phi`: `g = phi / sqrt(psi_c(phi))`.
///
/// ```
/// use surge::analysis::throttle_for;
/// use surge::model::Cubic;
/// let eq = throttle_for(&Cubic::default(), 0.4).unwrap();
/// assert!((eq.psi - 0.67456).abs() < 1e-12);
/// assert!((eq.g - 0.4 / 0.67456f64.sqrt()).abs() < 1e-12);
/// ```
pub fn throttle_for<C: Characteristic + ?Sized>(c: &C, phi: f64) -> Result<Equilibrium> {
    require_positive("phi", phi)?;
    let psi = c.psi_c(phi);
    if !(psi > 0.0) {
        return Err(SurgeError::invalid(
            "phi",
            phi,
            "the characteristic is not positive there, so no throttle passes this flow",
        ));
    }
    Ok(Equilibrium {
        phi,
        psi,
        g: phi / psi.sqrt(),
    })
}

/// Residual of eq. (5), `psi_c(phi) - (phi/g)^2`.
fn residual<C: Characteristic + ?Sized>(c: &C, g: f64, phi: f64) -> f64 {
    c.psi_c(phi) - (phi / g) * (phi / g)
}

/// All equilibria of throttle `g` on `lo < phi < hi` (sign changes of eq. 5 on a fine grid,
/// each refined by Brent's method).
///
/// ```
/// use surge::analysis::equilibria;
/// use surge::model::Cubic;
/// let eqs = equilibria(&Cubic::default(), 0.5, (0.0, 0.8)).unwrap();
/// assert_eq!(eqs.len(), 1);
/// ```
pub fn equilibria<C: Characteristic + ?Sized>(
    c: &C,
    g: f64,
    range: (f64, f64),
) -> Result<Vec<Equilibrium>> {
    require_positive("g", g)?;
    let (lo, hi) = range;
    require_finite("phi_lo", lo)?;
    require_finite("phi_hi", hi)?;
    if hi <= lo {
        return Err(SurgeError::invalid(
            "phi_hi",
            hi,
            "must be greater than phi_lo",
        ));
    }
    const N: usize = 4096;
    let f = |phi: f64| residual(c, g, phi);
    let mut out = Vec::new();
    // Start just inside the open interval.
    let mut a = lo + (hi - lo) * 1e-12;
    let mut fa = f(a);
    if fa == 0.0 {
        out.push(Equilibrium {
            phi: a,
            psi: c.psi_c(a),
            g,
        });
    }
    for i in 1..=N {
        let b = if i == N {
            hi - (hi - lo) * 1e-12
        } else {
            lo + (hi - lo) * i as f64 / N as f64
        };
        let fb = f(b);
        let phi = if fb == 0.0 {
            Some(b)
        } else if fa != 0.0 && (fa > 0.0) != (fb > 0.0) {
            Some(find_root(&f, a, fa, b, fb, 1e-15))
        } else {
            None
        };
        if let Some(phi) = phi {
            out.push(Equilibrium {
                phi,
                psi: c.psi_c(phi),
                g,
            });
        }
        a = b;
        fa = fb;
    }
    Ok(out)
}

/// The equilibrium of throttle `g` on `0 < phi < 0.8` (paper §II: unique there for `g > 0`).
///
/// ```
/// use surge::analysis::{equilibrium, throttle_for};
/// use surge::model::Cubic;
/// let c = Cubic::default();
/// let g = throttle_for(&c, 0.51).unwrap().g;
/// let eq = equilibrium(&c, g).unwrap();
/// assert!((eq.phi - 0.51).abs() < 1e-12);
/// assert!(equilibrium(&c, 5.0).is_err()); // throttle so open that the crossing lies beyond 0.8
/// ```
pub fn equilibrium<C: Characteristic + ?Sized>(c: &C, g: f64) -> Result<Equilibrium> {
    let (lo, hi) = c.flow_range();
    let eqs = equilibria(c, g, (lo, hi))?;
    match eqs.len() {
        0 => Err(SurgeError::NoEquilibrium {
            g,
            phi_lo: lo,
            phi_hi: hi,
        }),
        1 => Ok(eqs[0]),
        count => Err(SurgeError::MultipleEquilibria {
            g,
            count,
            phi_lo: lo,
            phi_hi: hi,
        }),
    }
}
