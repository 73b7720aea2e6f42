//! `import surge`: a thin PyO3 layer over the `surge` library and the scenario vocabulary of the
//! `surge` command line. Every run releases the GIL; arrays come back as numpy arrays; errors are
//! Python exceptions that name the field.

mod convert;
mod errors;
mod map;
mod model;
mod monitor;
mod run;
mod studies;
mod sweep;

use errors::{InvalidParameter, MapError, ScenarioError, SimulationError};
use map::Map;
use model::{limit_cycle, simulate, stability_map, surge_point};
use pyo3::prelude::*;
use run::{control, run_scenario, Run};
use studies::{linearize, machine, trip_study};

/// The native module; `surge/__init__.py` re-exports it.
#[pymodule]
fn _surge(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InvalidParameter", m.py().get_type::<InvalidParameter>())?;
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("MapError", m.py().get_type::<MapError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add_class::<Run>()?;
    m.add_class::<Map>()?;
    m.add_function(wrap_pyfunction!(surge_point, m)?)?;
    m.add_function(wrap_pyfunction!(trip_study, m)?)?;
    m.add_function(wrap_pyfunction!(stability_map, m)?)?;
    m.add_function(wrap_pyfunction!(limit_cycle, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(control, m)?)?;
    m.add_function(wrap_pyfunction!(run_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(machine, m)?)?;
    m.add_function(wrap_pyfunction!(linearize, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
