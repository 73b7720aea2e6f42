//! The module's exceptions, and the library's and the scenario layer's errors as them.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use surge::SurgeError;

create_exception!(
    _surge,
    InvalidParameter,
    PyValueError,
    "A parameter is not finite or out of its range; the message names it and the value."
);
create_exception!(
    _surge,
    ScenarioError,
    InvalidParameter,
    "A scenario (dict or TOML text) is malformed: an unknown key, a wrong type, a key its kind does not use."
);
create_exception!(
    _surge,
    MapError,
    InvalidParameter,
    "A compressor map cannot be used; the message names the file, table and line."
);
create_exception!(
    _surge,
    SimulationError,
    PyRuntimeError,
    "A run failed numerically (step-size underflow, too many steps, non-finite state, ...)."
);

pub(crate) fn surge_err(e: &SurgeError) -> PyErr {
    let msg = e.to_string();
    match e {
        SurgeError::InvalidParameter { .. } | SurgeError::InvalidData { .. } => {
            InvalidParameter::new_err(msg)
        }
        SurgeError::InvalidMap { .. } => MapError::new_err(msg),
        SurgeError::NoEquilibrium { .. }
        | SurgeError::MultipleEquilibria { .. }
        | SurgeError::DegenerateTuning { .. } => InvalidParameter::new_err(msg),
        _ => SimulationError::new_err(msg),
    }
}

/// Classify an error from the scenario path: the library's typed error where there is one.
pub(crate) fn any_err(e: anyhow::Error) -> PyErr {
    let msg = format!("{e:#}");
    if let Some(k) = e
        .chain()
        .find_map(|c| c.downcast_ref::<surge_scenario::KeyError>())
    {
        return key_err(msg, &k.key, k.line);
    }
    for cause in e.chain() {
        if let Some(s) = cause.downcast_ref::<SurgeError>() {
            let err = surge_err(s);
            return Python::attach(|py| {
                let t = err.get_type(py);
                PyErr::from_type(t, msg.clone())
            });
        }
    }
    ScenarioError::new_err(msg)
}

/// A `ScenarioError` that names its key: `err.key` (the dotted key path) and `err.line` (its line
/// in the scenario's text, or `None`).
pub(crate) fn key_err(msg: String, key: &str, line: Option<usize>) -> PyErr {
    Python::attach(|py| {
        let err = ScenarioError::new_err(msg);
        let v = err.value(py);
        // Attributes on an exception instance cannot fail for str and int values.
        let _ = v.setattr("key", key);
        let _ = v.setattr("line", line);
        err
    })
}

pub(crate) fn lib<T>(r: surge::Result<T>) -> PyResult<T> {
    r.map_err(|e| surge_err(&e))
}
