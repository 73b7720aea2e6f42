//! The surge point: where the eigenvalue real part crosses zero along the equilibrium line.

use super::equilibrium::throttle_for;
use crate::error::{Result, SurgeError};
use crate::model::{Characteristic, Greitzer};
use crate::ode::find_root;

/// The surge point (the Hopf point of the Greitzer model).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SurgePoint {
    /// Flow at the surge point.
    pub phi: f64,
    /// Pressure rise there (`psi_c(phi)`).
    pub psi: f64,
    /// Throttle setting that puts the equilibrium there.
    pub g: f64,
    /// Imaginary part of the eigenvalues there (the surge frequency at onset, rad/time).
    pub frequency: f64,
}

/// The trace of the Jacobian at the equilibrium with flow `phi`:
/// `a_phi psi_c'(phi) − a_psi phi / (2 psi_c(phi))` (paper eq. 11 / eq. 12 on the equilibrium line).
///
/// ```
/// use surge::analysis::trace_on_equilibrium_line;
/// use surge::model::{Cubic, Greitzer};
/// let m = Greitzer::new(Cubic::default(), 0.8, 1.0).unwrap();
/// assert!(trace_on_equilibrium_line(&m, 0.40) > 0.0);
/// assert!(trace_on_equilibrium_line(&m, 0.45) < 0.0);
/// ```
pub fn trace_on_equilibrium_line<C: Characteristic>(model: &Greitzer<C>, phi: f64) -> f64 {
    let c = &model.characteristic;
    model.flow_gain() * c.slope(phi) - model.pressure_gain() * phi / (2.0 * c.psi_c(phi))
}

/// The surge point of `model` on the characteristic's flow range (`0 < phi < 0.8` for the paper): the largest flow at which the trace changes
/// from positive (unstable, left) to negative (stable, right). The throttle of `model` is ignored.
///
/// ```
/// use surge::analysis::surge_point;
/// use surge::model::{Cubic, Greitzer};
/// let m = Greitzer::new(Cubic::default(), 0.8, 1.0).unwrap();
/// let sp = surge_point(&m).unwrap();
/// assert!((sp.phi - 0.43498).abs() < 1e-5);
/// ```
pub fn surge_point<C: Characteristic + Clone>(model: &Greitzer<C>) -> Result<SurgePoint> {
    let (lo, hi) = model.characteristic.flow_range();
    const N: usize = 2000;
    // Only where the characteristic is positive (no throttle passes a flow elsewhere, and the
    // trace has a pole where psi_c crosses zero).
    let f = |phi: f64| {
        if model.characteristic.psi_c(phi) > 0.0 {
            trace_on_equilibrium_line(model, phi)
        } else {
            f64::NAN
        }
    };
    let mut best = None;
    let mut a = lo + (hi - lo) / N as f64 * 1e-3;
    let mut fa = f(a);
    for i in 1..=N {
        let b = lo + (hi - lo) * i as f64 / N as f64 - if i == N { 1e-12 } else { 0.0 };
        let fb = f(b);
        if fa.is_finite() && fb.is_finite() && fa > 0.0 && fb <= 0.0 {
            best = Some(find_root(&f, a, fa, b, fb, 1e-15));
        }
        a = b;
        fa = fb;
    }
    let phi = best.ok_or(SurgeError::NoSurgePoint {
        phi_lo: lo,
        phi_hi: hi,
    })?;
    let eq = throttle_for(&model.characteristic, phi)?;
    let lin = super::linearize(&model.with_throttle(eq.g)?, eq)?;
    Ok(SurgePoint {
        phi,
        psi: eq.psi,
        g: eq.g,
        frequency: lin.eigenvalues[0].im.abs(),
    })
}
