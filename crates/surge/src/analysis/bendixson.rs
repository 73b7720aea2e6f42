//! Bendixson's criterion over a region of the phase plane (paper eq. 12).

use crate::error::{Result, SurgeError, require_finite};
use crate::model::{Characteristic, Greitzer};

/// The divergence `df1/dphi + df2/dpsi` sampled over a `(phi, psi)` box.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DivergenceTest {
    /// Smallest divergence seen.
    pub min: f64,
    /// Largest divergence seen.
    pub max: f64,
    /// `true` when the divergence has one strict sign on the whole box: then, by Bendixson's
    /// criterion, no closed orbit lies entirely inside it.
    pub single_sign: bool,
    /// Grid points per side.
    pub points: usize,
}

/// Sample the divergence of `model` on an `n × n` grid over `phi` in `phi_range`, `psi` in
/// `psi_range` (`psi > 0`: the throttle slope is singular at 0).
///
/// ```
/// use surge::analysis::divergence_test;
/// use surge::model::{Cubic, Greitzer};
/// let m = Greitzer::new(Cubic::default(), 0.8, 0.6).unwrap();
/// // Right of the peak the slope is negative, so the divergence is negative: no cycle there.
/// let t = divergence_test(&m, (0.55, 0.75), (0.3, 0.7), 50).unwrap();
/// assert!(t.single_sign && t.max < 0.0);
/// ```
pub fn divergence_test<C: Characteristic>(
    model: &Greitzer<C>,
    phi_range: (f64, f64),
    psi_range: (f64, f64),
    n: usize,
) -> Result<DivergenceTest> {
    for (name, v) in [
        ("phi_min", phi_range.0),
        ("phi_max", phi_range.1),
        ("psi_min", psi_range.0),
        ("psi_max", psi_range.1),
    ] {
        require_finite(name, v)?;
    }
    if phi_range.1 <= phi_range.0 {
        return Err(SurgeError::invalid(
            "phi_max",
            phi_range.1,
            "must exceed phi_min",
        ));
    }
    if psi_range.1 <= psi_range.0 {
        return Err(SurgeError::invalid(
            "psi_max",
            psi_range.1,
            "must exceed psi_min",
        ));
    }
    if psi_range.0 <= 0.0 {
        return Err(SurgeError::invalid(
            "psi_min",
            psi_range.0,
            "must be positive",
        ));
    }
    if n < 2 {
        return Err(SurgeError::invalid(
            "points",
            n as f64,
            "must be at least 2",
        ));
    }
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..n {
        let phi = phi_range.0 + (phi_range.1 - phi_range.0) * i as f64 / (n - 1) as f64;
        let a = model.flow_gain() * model.characteristic.slope(phi);
        for j in 0..n {
            let psi = psi_range.0 + (psi_range.1 - psi_range.0) * j as f64 / (n - 1) as f64;
            let div = a - model.pressure_gain() * model.throttle.slope(psi);
            min = min.min(div);
            max = max.max(div);
        }
    }
    Ok(DivergenceTest {
        min,
        max,
        single_sign: max < 0.0 || min > 0.0,
        points: n,
    })
}

/// Where Bendixson's `R` (= the trace on the equilibrium line, eq. 12) changes sign on
/// `[from, to]`: sign changes on an `n`-point grid, each refined by Brent's method.
///
/// ```
/// use surge::analysis::bendixson_sign_changes;
/// use surge::model::{Cubic, Greitzer};
/// let m = Greitzer::new(Cubic::default(), 0.8, 1.0).unwrap();
/// let z = bendixson_sign_changes(&m, 0.01, 0.79, 200).unwrap();
/// assert_eq!(z.len(), 1);
/// assert!((z[0] - 0.43498).abs() < 1e-5);
/// ```
pub fn bendixson_sign_changes<C: Characteristic>(
    model: &Greitzer<C>,
    from: f64,
    to: f64,
    n: usize,
) -> Result<Vec<f64>> {
    require_finite("from", from)?;
    require_finite("to", to)?;
    if !(from > 0.0 && to > from) {
        return Err(SurgeError::invalid("to", to, "need 0 < from < to"));
    }
    if n < 2 {
        return Err(SurgeError::invalid(
            "points",
            n as f64,
            "must be at least 2",
        ));
    }
    let f = |phi: f64| {
        if model.characteristic.psi_c(phi) > 0.0 {
            super::trace_on_equilibrium_line(model, phi)
        } else {
            f64::NAN
        }
    };
    let mut out = Vec::new();
    let mut a = from;
    let mut fa = f(a);
    for i in 1..n {
        let b = from + (to - from) * i as f64 / (n - 1) as f64;
        let fb = f(b);
        if fa.is_finite() && fb.is_finite() && (fa > 0.0) != (fb > 0.0) {
            out.push(crate::ode::find_root(&f, a, fa, b, fb, 1e-15));
        }
        a = b;
        fa = fb;
    }
    Ok(out)
}
