//! The compressor model on its own: the surge point, the stability map, the limit cycle and
//! a trajectory.

use crate::convert::{arr, floats};
use crate::errors::{lib, surge_err, InvalidParameter};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use surge::analysis::{
    find_limit_cycle, linearize_at_flow, surge_point as lib_surge_point, throttle_for,
    LimitCycleOptions, LimitCycleOutcome,
};
use surge::model::{Characteristic, Cubic, Greitzer};
use surge::SurgeError;

fn model(b: f64, psi_c0: f64, h: f64, w: f64, g: f64) -> PyResult<Greitzer> {
    lib(Cubic::new(psi_c0, h, w).and_then(|c| Greitzer::new(c, b, g)))
}

/// The surge point `phi` of the cubic model (`None` where every equilibrium is stable).
#[pyfunction]
#[pyo3(signature = (b = 0.8, psi_c0 = 0.352, h = 0.18, w = 0.25))]
pub(crate) fn surge_point(b: f64, psi_c0: f64, h: f64, w: f64) -> PyResult<Option<f64>> {
    let m = model(b, psi_c0, h, w, 1.0)?;
    match lib_surge_point(&m) {
        Ok(sp) => Ok(Some(sp.phi)),
        Err(SurgeError::NoSurgePoint { .. }) => Ok(None),
        Err(e) => Err(surge_err(&e)),
    }
}

/// The stability map at the equilibria of the given flows: `phi`, `psi`, `g`, `trace`,
/// `determinant`, `discriminant`, `real_part`, `imag_part` (arrays) and `stable` (bool array).
#[pyfunction]
#[pyo3(signature = (phi, b = 0.8, psi_c0 = 0.352, h = 0.18, w = 0.25))]
pub(crate) fn stability_map<'py>(
    py: Python<'py>,
    phi: &Bound<'py, PyAny>,
    b: f64,
    psi_c0: f64,
    h: f64,
    w: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let m = model(b, psi_c0, h, w, 1.0)?;
    let phis: Vec<f64> = floats(phi, "phi")?;
    let rows = py
        .detach(|| {
            phis.iter()
                .map(|&p| linearize_at_flow(&m, p))
                .collect::<surge::Result<Vec<_>>>()
        })
        .map_err(|e| surge_err(&e))?;
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&surge::analysis::Linearization) -> f64| {
        rows.iter().map(f).collect::<Vec<f64>>()
    };
    d.set_item("phi", arr(py, col(&|r| r.point.phi)))?;
    d.set_item("psi", arr(py, col(&|r| r.point.psi)))?;
    d.set_item("g", arr(py, col(&|r| r.point.g)))?;
    d.set_item("trace", arr(py, col(&|r| r.trace)))?;
    d.set_item("determinant", arr(py, col(&|r| r.determinant)))?;
    d.set_item("discriminant", arr(py, col(&|r| r.discriminant)))?;
    d.set_item("real_part", arr(py, col(&|r| r.eigenvalues[0].re)))?;
    d.set_item("imag_part", arr(py, col(&|r| r.eigenvalues[0].im.abs())))?;
    let stable: Vec<bool> = rows.iter().map(|r| r.classification.is_stable()).collect();
    d.set_item("stable", PyArray1::from_vec(py, stable))?;
    Ok(d)
}

/// The surge limit cycle through the equilibrium `phi_eq = equilibrium` (or throttle `g`).
#[pyfunction]
#[pyo3(signature = (equilibrium = None, *, g = None, b = 0.8, psi_c0 = 0.352, h = 0.18, w = 0.25, phi0 = None, psi0 = None, t_max = 5000.0))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn limit_cycle<'py>(
    py: Python<'py>,
    equilibrium: Option<f64>,
    g: Option<f64>,
    b: f64,
    psi_c0: f64,
    h: f64,
    w: f64,
    phi0: Option<f64>,
    psi0: Option<f64>,
    t_max: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let c = lib(Cubic::new(psi_c0, h, w))?;
    // One of the two, as the CLI's --equilibrium / --g (default: the equilibrium at 0.4).
    let g = match (g, equilibrium) {
        (Some(_), Some(e)) => {
            return Err(InvalidParameter::new_err(format!(
                "give equilibrium ({e}) or g, not both"
            )));
        }
        (Some(g), None) => g,
        (None, e) => lib(throttle_for(&c, e.unwrap_or(0.4)))?.g,
    };
    let m = model(b, psi_c0, h, w, g)?;
    let eq = lib(surge::analysis::equilibrium(&c, g))?;
    let y0 = [
        phi0.unwrap_or(eq.phi + 0.01),
        psi0.unwrap_or(c.psi_c(eq.phi)),
    ];
    let opts = LimitCycleOptions {
        t_max,
        ..Default::default()
    };
    let out = py
        .detach(|| find_limit_cycle(&m, y0, &opts))
        .map_err(|e| surge_err(&e))?;
    let d = PyDict::new(py);
    d.set_item("g", g)?;
    d.set_item("phi_eq", eq.phi)?;
    d.set_item("psi_eq", eq.psi)?;
    match out {
        LimitCycleOutcome::LimitCycle { cycle, .. } => {
            d.set_item("converged", true)?;
            d.set_item("outcome", "limit_cycle")?;
            for (k, v) in [
                ("period", cycle.period),
                ("phi_min", cycle.phi_min),
                ("phi_max", cycle.phi_max),
                ("psi_min", cycle.psi_min),
                ("psi_max", cycle.psi_max),
                ("phi_amplitude", cycle.phi_amplitude),
                ("psi_amplitude", cycle.psi_amplitude),
            ] {
                d.set_item(k, v)?;
            }
            d.set_item("flow_reversal", cycle.flow_reversal)?;
        }
        LimitCycleOutcome::Equilibrium { t, .. } => {
            d.set_item("converged", false)?;
            d.set_item("outcome", "equilibrium")?;
            d.set_item("t_reached", t)?;
            d.set_item("period", py.None())?;
        }
    }
    Ok(d)
}

/// A trajectory of the compressor model from `(phi0, psi0)`: `t`, `phi`, `psi` arrays.
#[pyfunction]
#[pyo3(signature = (phi0, psi0, *, g = None, equilibrium = None, t_end = 100.0, dt = 0.05, b = 0.8, psi_c0 = 0.352, h = 0.18, w = 0.25, rtol = 1e-9, atol = 1e-11))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate<'py>(
    py: Python<'py>,
    phi0: f64,
    psi0: f64,
    g: Option<f64>,
    equilibrium: Option<f64>,
    t_end: f64,
    dt: f64,
    b: f64,
    psi_c0: f64,
    h: f64,
    w: f64,
    rtol: f64,
    atol: f64,
) -> PyResult<Bound<'py, PyDict>> {
    use surge::ode::{sample_uniform, Dopri5Options, Integrator};
    let c = lib(Cubic::new(psi_c0, h, w))?;
    let g = match (g, equilibrium) {
        (Some(g), None) => g,
        (None, Some(e)) => lib(throttle_for(&c, e))?.g,
        _ => {
            return Err(InvalidParameter::new_err(
                "give exactly one of g or equilibrium",
            ))
        }
    };
    for (n, v) in [("t_end", t_end), ("dt", dt)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(InvalidParameter::new_err(format!(
                "invalid {n} = {v}: must be positive"
            )));
        }
    }
    if t_end / dt > 5e7 {
        return Err(InvalidParameter::new_err(format!(
            "invalid dt = {dt}: more than 5e7 samples"
        )));
    }
    let m = model(b, psi_c0, h, w, g)?;
    let opts = Dopri5Options::tolerances(rtol, atol);
    let pts = py
        .detach(|| -> surge::Result<Vec<(f64, [f64; 2])>> {
            lib_validate(&opts)?;
            let mut segs = Vec::new();
            opts.integrate(&m, 0.0, [phi0, psi0], t_end, &mut [], &mut |s| {
                segs.push(*s)
            })?;
            Ok(sample_uniform(&segs, dt))
        })
        .map_err(|e| surge_err(&e))?;
    let d = PyDict::new(py);
    d.set_item("t", arr(py, pts.iter().map(|p| p.0).collect()))?;
    d.set_item("phi", arr(py, pts.iter().map(|p| p.1[0]).collect()))?;
    d.set_item("psi", arr(py, pts.iter().map(|p| p.1[1]).collect()))?;
    Ok(d)
}

fn lib_validate(o: &surge::ode::Dopri5Options) -> surge::Result<()> {
    o.validate_user()
}
