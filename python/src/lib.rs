//! `import surge`: a thin PyO3 layer over the `surge` library and the scenario vocabulary of the
//! `surge` command line. Every run releases the GIL; arrays come back as numpy arrays; errors are
//! Python exceptions that name the field.

use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::Path;
use surge::analysis::{
    find_limit_cycle, linearize_at_flow, surge_point as lib_surge_point, throttle_for,
    LimitCycleOptions, LimitCycleOutcome,
};
use surge::model::{Characteristic, Cubic, Greitzer};
use surge::SurgeError;
use surge_scenario::Scenario;

mod monitor;
use monitor::py_monitors;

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

fn surge_err(e: &SurgeError) -> PyErr {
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
fn any_err(e: anyhow::Error) -> PyErr {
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
fn key_err(msg: String, key: &str, line: Option<usize>) -> PyErr {
    Python::attach(|py| {
        let err = ScenarioError::new_err(msg);
        let v = err.value(py);
        // Attributes on an exception instance cannot fail for str and int values.
        let _ = v.setattr("key", key);
        let _ = v.setattr("line", line);
        err
    })
}

fn lib<T>(r: surge::Result<T>) -> PyResult<T> {
    r.map_err(|e| surge_err(&e))
}

/// A Python value (dict, list, number, bool, str) as TOML, naming the key on failure.
/// How deep a scenario dict may nest (a scenario is three levels deep; a dict that contains
/// itself would recurse for ever).
const MAX_DEPTH: usize = 32;

fn to_toml(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    to_toml_at(obj, path, 0)
}

fn to_toml_at(obj: &Bound<'_, PyAny>, path: &str, depth: usize) -> PyResult<toml::Value> {
    if depth > MAX_DEPTH {
        return Err(ScenarioError::new_err(format!(
            "{}: nested more than {MAX_DEPTH} levels deep (a dict or list that contains itself?)",
            if path.is_empty() { "scenario" } else { path }
        )));
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(obj.extract()?));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(obj.extract()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::map::Map::new();
        for (k, v) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| ScenarioError::new_err(format!("{path}: keys must be strings")))?;
            let sub = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            if v.is_none() {
                continue;
            }
            t.insert(key, to_toml_at(&v, &sub, depth + 1)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = obj.try_iter()?.collect::<PyResult<_>>()?;
        return Ok(toml::Value::Array(
            items
                .iter()
                .map(|i| to_toml_at(i, path, depth + 1))
                .collect::<PyResult<_>>()?,
        ));
    }
    // numpy scalars and anything else that is a number
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(toml::Value::Float(v));
    }
    Err(ScenarioError::new_err(format!(
        "{path}: cannot use a value of type {} in a scenario",
        obj.get_type().name()?
    )))
}

/// JSON as Python objects.
fn to_py(py: Python<'_>, v: &serde_json::Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        serde_json::Value::Null => py.None(),
        serde_json::Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any().unbind(),
        serde_json::Value::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) if n.is_i64() || n.is_u64() => i.into_pyobject(py)?.into_any().unbind(),
            (_, Some(f)) => f.into_pyobject(py)?.into_any().unbind(),
            _ => py.None(),
        },
        serde_json::Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        serde_json::Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(to_py(py, x)?)?;
            }
            l.into_any().unbind()
        }
        serde_json::Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// Flows given as a numpy array, any sequence of numbers, or one number.
fn floats(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        return Ok(a.as_array().iter().copied().collect());
    }
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(vec![x]);
    }
    obj.extract::<Vec<f64>>().map_err(|_| {
        InvalidParameter::new_err(format!(
            "{name}: give a number, a sequence of numbers or a numpy array of float64"
        ))
    })
}

fn arr<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, v)
}

/// One closed-loop run: its signals as numpy arrays (by name, as the CSV's columns), its
/// metrics and its summary.
#[pyclass(module = "surge._surge", frozen)]
pub struct Run {
    /// The signals' names, in the CSV's order.
    names: Vec<String>,
    /// One column per name.
    columns: Vec<Vec<f64>>,
    summary: serde_json::Value,
}

impl Run {
    fn column(&self, name: &str) -> Option<&Vec<f64>> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| &self.columns[i])
    }
    fn get<'py>(&self, py: Python<'py>, name: &str) -> Bound<'py, PyArray1<f64>> {
        arr(py, self.column(name).cloned().unwrap_or_default())
    }
}

#[pymethods]
impl Run {
    /// Time (model units; `t_s` in seconds with a machine).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, "t")
    }
    /// Measured flow.
    #[getter]
    fn y<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, "y")
    }
    /// Controller output (valve command).
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, "u")
    }
    /// Recycle flow.
    #[getter]
    fn co<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, "co")
    }
    /// Upstream flow (the disturbance).
    #[getter]
    fn d<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, "d")
    }
    /// Valve state.
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, "x")
    }
    /// Reference-model output.
    #[getter]
    fn ym<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, "ym")
    }
    /// Compressor flow (the coupled plant; `y` for the paper's loop).
    #[getter]
    fn phi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, "phi")
    }
    /// Plenum pressure rise (the coupled plant; 0 for the paper's loop).
    #[getter]
    fn psi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, "psi")
    }
    /// Rotor speed, a fraction of design (`speed_rpm` in rpm where the design speed is known).
    #[getter]
    fn n<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, "n")
    }
    /// Adapted gains `(k1, k2, k3)`, one row per sample: the controller's states of those names
    /// (the MRAS's); NaN for a controller without them (a fixed PD/PID).
    #[getter]
    fn k<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (a, b, c) = (
            self.column("k1").cloned().unwrap_or_default(),
            self.column("k2").cloned().unwrap_or_default(),
            self.column("k3").cloned().unwrap_or_default(),
        );
        let rows: Vec<Vec<f64>> = (0..a.len()).map(|i| vec![a[i], b[i], c[i]]).collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| SimulationError::new_err(e.to_string()))
    }
    /// The names of every signal: the trajectory CSV's columns (the loop's; a plant's own states
    /// such as the 3-state model's `J`; with lines on the map `sll_phi`, `scl_phi`, `dev`; with a
    /// machine the SI ones, `t_s`, `phi_kg_s`, `pr`, …), then the controller's states
    /// (`controller.k1`, `controller.integral`, …).
    #[getter]
    fn signals(&self) -> Vec<String> {
        self.names.clone()
    }
    /// One signal by name (see `signals`).
    fn signal<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
        match self.column(name) {
            Some(c) => Ok(arr(py, c.clone())),
            None => Err(InvalidParameter::new_err(format!(
                "signal {name:?}: not one of {}",
                self.names.join(", ")
            ))),
        }
    }
    /// Every signal as a dict of numpy arrays.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, c) in self.names.iter().zip(&self.columns) {
            d.set_item(n, arr(py, c.clone()))?;
        }
        Ok(d)
    }
    /// Every signal as a pandas `DataFrame` (needs pandas: `pip install surge[pandas]`).
    fn to_pandas(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let pd = py.import("pandas").map_err(|_| {
            pyo3::exceptions::PyImportError::new_err(
                "Run.to_pandas needs pandas: pip install 'surge[pandas]'",
            )
        })?;
        Ok(pd.call_method1("DataFrame", (self.to_dict(py)?,))?.unbind())
    }
    /// Every metric of the run (the same keys as `surge run --json`).
    #[getter]
    fn metrics(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.summary["metrics"])
    }
    /// The final state: `t`, `y`, `u`, `co`, `k`.
    #[getter]
    fn r#final(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let last = |n: &str| self.column(n).and_then(|c| c.last().copied());
        let v = serde_json::json!({"t": last("t"), "y": last("y"), "u": last("u"), "co": last("co"),
            "phi": last("phi"), "n": last("n"), "k": [last("k1"), last("k2"), last("k3")]});
        to_py(py, &v)
    }
    /// Surge and flow-reversal events: `[{"t": ..., "kind": "surge" | "flow_reversal"}, ...]`.
    #[getter]
    fn surge_events(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.summary["surge_events"])
    }
    /// Recorded faults: `[{"t": ..., "cause": "valve_stuck" | "sensor_not_finite" | ...}, ...]`
    /// (the summary's `metrics.faults`).
    #[getter]
    fn faults(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.summary["metrics"]["faults"])
    }
    /// The controller's name.
    #[getter]
    fn controller(&self) -> String {
        self.summary["controller"]
            .as_str()
            .unwrap_or("")
            .to_string()
    }
    /// The whole summary (what `surge run --json` prints).
    #[getter]
    fn summary(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_py(py, &self.summary)
    }
    fn __repr__(&self) -> String {
        let m = &self.summary["metrics"];
        format!(
            "Run(controller={:?}, final_y={}, min_y={}, surge_detected={}, samples={})",
            self.controller(),
            m["final_y"],
            m["min_y"],
            m["surge_detected"],
            self.column("t").map_or(0, Vec::len)
        )
    }
}

fn execute(
    py: Python<'_>,
    value: toml::Value,
    dt: f64,
    dir: &Path,
    monitors: Vec<surge::sim::UserMonitor>,
) -> PyResult<Run> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(InvalidParameter::new_err(format!(
            "invalid dt = {dt}: must be positive"
        )));
    }
    // The scenario's text is only for the checks that look for a key; line numbers in messages
    // would point into text the caller never saw, so they are removed.
    let src = toml::to_string(&value).map_err(|e| ScenarioError::new_err(e.to_string()))?;
    let scenario = Scenario::from_value(value).map_err(|e| {
        let msg = without_lines(&format!("{e:#}"));
        match e
            .chain()
            .find_map(|c| c.downcast_ref::<surge_scenario::KeyError>())
        {
            Some(k) => key_err(msg, &k.key, None),
            None => ScenarioError::new_err(msg),
        }
    })?;
    execute_scenario(py, scenario, src, dt, dir, monitors).map_err(|e| {
        Python::attach(|py| {
            let msg = without_lines(&e.value(py).to_string());
            let new = PyErr::from_type(e.get_type(py), msg);
            // The key stays; the line was in text the caller never saw.
            if let Ok(key) = e.value(py).getattr("key") {
                let v = new.value(py);
                let _ = v.setattr("key", key);
                let _ = v.setattr("line", py.None());
            }
            new
        })
    })
}

/// A message without " (line N)" / "line N, " references.
fn without_lines(msg: &str) -> String {
    let mut out = String::with_capacity(msg.len());
    let mut rest = msg;
    while let Some(i) = rest.find("line ") {
        let after = &rest[i + 5..];
        let digits = after.chars().take_while(|c| c.is_ascii_digit()).count();
        if digits == 0 {
            out.push_str(&rest[..i + 5]);
            rest = after;
            continue;
        }
        let mut head = &rest[..i];
        let mut tail = &after[digits..];
        if head.ends_with(" (") && tail.starts_with(')') {
            head = &head[..head.len() - 2];
            tail = &tail[1..];
        } else if tail.starts_with(", ") {
            tail = &tail[2..];
        }
        out.push_str(head);
        rest = tail;
    }
    out.push_str(rest);
    out
}

fn execute_scenario(
    py: Python<'_>,
    scenario: Scenario,
    src: String,
    dt: f64,
    dir: &Path,
    monitors: Vec<surge::sim::UserMonitor>,
) -> PyResult<Run> {
    let dir = dir.to_path_buf();
    let out = py.detach(move || -> anyhow::Result<Run> {
        let (case, run, summary) =
            surge_scenario::run::run_scenario_with(&scenario, &src, &dir, monitors)?;
        let t_end = case.config.t_end;
        if t_end / dt > 5e7 {
            anyhow::bail!(
                "dt = {dt} gives {:.2e} samples over t_end = {t_end}: raise dt",
                t_end / dt
            );
        }
        let n = (t_end / dt) as usize + 2;
        let cols = surge_scenario::trajectory::CsvColumns::of(&case);
        // The trajectory's columns, then the controller's states by name (`controller.k1`).
        let mut names: Vec<String> = cols.header().split(',').map(str::to_string).collect();
        names.extend(
            surge::control::Controller::state_names(&case.controller)
                .into_iter()
                .map(|n| format!("controller.{n}")),
        );
        let mut r = Run {
            columns: vec![Vec::with_capacity(n); names.len()],
            names,
            summary,
        };
        let detections: Vec<f64> = run.detections.iter().map(|d| d.t).collect();
        let mut row = Vec::with_capacity(r.names.len());
        run.for_each_sample(dt, |s| {
            let surges = detections.iter().filter(|t| **t <= s.t).count() as u32;
            let at = surge_scenario::trajectory::RowState::of(&run, s.t)?;
            cols.row(s, surges, &at, &mut row);
            row.extend(run.controller_states_at(s.t)?.into_iter().map(|(_, v)| v));
            debug_assert_eq!(row.len(), r.names.len());
            for (c, v) in r.columns.iter_mut().zip(&row) {
                c.push(*v);
            }
            Ok(())
        })?;
        Ok(r)
    });
    out.map_err(any_err)
}

/// Run a scenario: TOML text, or a dict with the same sections and keys. Files it names (a
/// `[map]`'s) are read relative to `dir` (default: the current directory), as `surge run` reads
/// them relative to the scenario file's folder.
#[pyfunction]
#[pyo3(signature = (scenario, dt = 0.01, dir = None, monitors = None))]
fn run_scenario(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    dt: f64,
    dir: Option<std::path::PathBuf>,
    monitors: Option<Vec<Bound<'_, PyAny>>>,
) -> PyResult<Run> {
    let dir = dir.unwrap_or_else(|| std::path::PathBuf::from("."));
    let monitors = py_monitors(monitors)?;
    if let Ok(text) = scenario.extract::<String>() {
        let s = Scenario::parse(&text).map_err(any_err)?;
        return execute_scenario(py, s, text, dt, &dir, monitors);
    }
    execute(py, to_toml(scenario, "")?, dt, &dir, monitors)
}

/// The keywords `control` took before they were scenario key paths, and the key each is.
const OLD_KEYWORDS: &[(&str, &str)] = &[
    ("gamma", "controller.gamma"),
    ("kp", "controller.kp"),
    ("ki", "controller.ki"),
    ("kd", "controller.kd"),
    ("anti_windup", "controller.anti_windup"),
    ("filter", "controller.filter"),
    ("start", "run.start"),
    ("t_end", "run.t_end"),
    ("sample_time", "run.sample_time"),
    ("tau_d", "disturbance.tau"),
    ("d0", "disturbance.start"),
    ("r", "reference.r"),
    ("tau_v", "valve.tau"),
    ("plant", "plant.kind"),
    ("measure", "plant.measure"),
    ("b", "model.B"),
    ("solver", "solver.method"),
    ("h", "solver.h"),
    ("rtol", "solver.rtol"),
    ("atol", "solver.atol"),
];

/// A keyword as a scenario key path: `valve.tau` as it is, `valve_tau` (the command line's
/// `--valve-tau`) by its section, an old name by [`OLD_KEYWORDS`] (with a deprecation warning).
fn key_path(py: Python<'_>, kw: &str) -> PyResult<String> {
    // The scenario schema names every key (built once per process).
    static SCHEMA: std::sync::OnceLock<serde_json::Value> = std::sync::OnceLock::new();
    let schema = SCHEMA.get_or_init(surge_scenario::schema::scenario_schema);
    let section_keys = |section: &str| -> Vec<String> {
        let props = &schema["properties"][section];
        let def = props
            .get("$ref")
            .or_else(|| {
                props["anyOf"]
                    .as_array()
                    .and_then(|a| a.iter().find_map(|x| x.get("$ref")))
            })
            .and_then(|r| r.as_str())
            .map(|r| r.trim_start_matches("#/$defs/").to_string())
            .unwrap_or_default();
        schema["$defs"][def]["properties"]
            .as_object()
            .map(|o| o.keys().cloned().collect())
            .unwrap_or_default()
    };
    let sections: Vec<String> = schema["properties"]
        .as_object()
        .map(|o| o.keys().cloned().collect())
        .unwrap_or_default();
    let resolve = |section: &str, rest: &str| -> Option<String> {
        section_keys(section)
            .into_iter()
            .find(|k| k == rest || k.eq_ignore_ascii_case(rest))
            .map(|k| format!("{section}.{k}"))
    };
    if let Some((sec, rest)) = kw.split_once('.') {
        if let Some(k) = resolve(sec, rest) {
            return Ok(k);
        }
    }
    // `surge_detector_scan`: the longest section that prefixes it.
    let mut best: Option<String> = None;
    for sec in &sections {
        if let Some(rest) = kw
            .strip_prefix(sec.as_str())
            .and_then(|r| r.strip_prefix('_'))
        {
            if let Some(k) = resolve(sec, rest) {
                if best.as_ref().is_none_or(|b| b.len() < k.len()) {
                    best = Some(k);
                }
            }
        }
    }
    if let Some(k) = best {
        return Ok(k);
    }
    if let Some((_, k)) = OLD_KEYWORDS.iter().find(|(o, _)| *o == kw) {
        let warnings = py.import("warnings")?;
        warnings.call_method1(
            "warn",
            (
                format!(
                    "control({kw}=...) is deprecated: use {}=... (the scenario key {k})",
                    k.replace('.', "_")
                ),
                py.get_type::<pyo3::exceptions::PyDeprecationWarning>(),
                2,
            ),
        )?;
        return Ok(k.to_string());
    }
    Err(InvalidParameter::new_err(format!(
        "control({kw}=...): not a scenario key (write it as section_key or \"section.key\", e.g. valve_tau or controller_gamma; see docs/scenarios.md)"
    )))
}

/// The anti-surge loop: `controller` is `controller.kind`, `disturbance` the lag's
/// `disturbance.target`; every other keyword is a scenario key path, written `valve_tau` (the
/// command line's `--valve-tau`) or `**{"valve.tau": 3}`. The old short names (`tau_v`, `b`, …)
/// still work, with a `DeprecationWarning` each.
#[pyfunction]
#[pyo3(signature = (controller = "mras", disturbance = 0.35, *, dt = 0.01, monitors = None, **keys))]
fn control(
    py: Python<'_>,
    controller: &str,
    disturbance: f64,
    dt: f64,
    monitors: Option<Vec<Bound<'_, PyAny>>>,
    keys: Option<&Bound<'_, PyDict>>,
) -> PyResult<Run> {
    let monitors = py_monitors(monitors)?;
    let mut root = toml::map::Map::new();
    let mut set = |path: &str, v: toml::Value| {
        let (sec, key) = path.split_once('.').unwrap_or((path, ""));
        let t = root
            .entry(sec.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
        if let Some(t) = t.as_table_mut() {
            t.insert(key.to_string(), v);
        }
    };
    set("controller.kind", toml::Value::String(controller.into()));
    set("disturbance.kind", toml::Value::String("lag".into()));
    set("disturbance.target", toml::Value::Float(disturbance));
    if let Some(kw) = keys {
        for (k, v) in kw.iter() {
            let name: String = k.extract()?;
            let path = key_path(py, &name)?;
            set(&path, to_toml(&v, &path)?);
        }
    }
    execute(py, toml::Value::Table(root), dt, Path::new("."), monitors)
}

fn model(b: f64, psi_c0: f64, h: f64, w: f64, g: f64) -> PyResult<Greitzer> {
    lib(Cubic::new(psi_c0, h, w).and_then(|c| Greitzer::new(c, b, g)))
}

/// The surge point `phi` of the cubic model (`None` where every equilibrium is stable).
#[pyfunction]
#[pyo3(signature = (b = 0.8, psi_c0 = 0.352, h = 0.18, w = 0.25))]
fn surge_point(b: f64, psi_c0: f64, h: f64, w: f64) -> PyResult<Option<f64>> {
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
fn stability_map<'py>(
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
fn limit_cycle<'py>(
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
fn simulate<'py>(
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

/// A base scenario (TOML text or dict) over a grid `{ "dotted.key": [values...] }`, every
/// combination, in parallel: a dict of columns (`case`, each parameter, each metric, `error`).
#[pyfunction]
#[pyo3(signature = (base, grid, threads = 0))]
fn sweep<'py>(
    py: Python<'py>,
    base: &Bound<'py, PyAny>,
    grid: &Bound<'py, PyDict>,
    threads: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let base_value: toml::Value = match base.extract::<String>() {
        Ok(text) => toml::from_str(&text).map_err(|e| ScenarioError::new_err(e.to_string()))?,
        Err(_) => to_toml(base, "")?,
    };
    let mut names = Vec::new();
    let mut axes: Vec<Vec<f64>> = Vec::new();
    for (k, v) in grid.iter() {
        let name: String = k.extract()?;
        let vals: Vec<f64> = v.extract().map_err(|_| {
            InvalidParameter::new_err(format!("grid {name}: give a list of numbers"))
        })?;
        if vals.is_empty() {
            return Err(InvalidParameter::new_err(format!(
                "grid {name}: the list is empty"
            )));
        }
        names.push(name);
        axes.push(vals);
    }
    let mut cases: Vec<Vec<f64>> = vec![vec![]];
    for axis in &axes {
        cases = cases
            .into_iter()
            .flat_map(|c| axis.iter().map(move |v| [c.clone(), vec![*v]].concat()))
            .collect();
    }
    if cases.len() > 10_000_000 {
        return Err(InvalidParameter::new_err(format!(
            "the grid has {} cases (more than 1e7)",
            cases.len()
        )));
    }
    // The base alone must be a valid scenario; and every parameter must be a scenario key.
    let s = surge_scenario::Scenario::from_value(base_value.clone())
        .map_err(|e| ScenarioError::new_err(format!("{e:#}")))?;
    s.to_case_in("", Path::new(".")).map_err(any_err)?;
    if let Some(first) = cases.first() {
        let mut v = base_value.clone();
        for (n, x) in names.iter().zip(first) {
            v = surge_scenario::with_parameter(&v, n, *x).map_err(any_err)?;
        }
        let _: Scenario = v.try_into().map_err(|e: toml::de::Error| {
            ScenarioError::new_err(format!(
                "a grid parameter is not a scenario key: {}",
                e.to_string().trim_end()
            ))
        })?;
    }
    let results = py
        .detach(|| {
            surge_scenario::sweep::run_sweep(
                &base_value,
                Path::new("."),
                &names,
                &cases,
                0,
                threads,
                &|| {},
            )
        })
        .map_err(any_err)?;
    let d = PyDict::new(py);
    d.set_item(
        "case",
        PyArray1::from_vec(py, results.iter().map(|r| r.index as u64).collect()),
    )?;
    for (i, n) in names.iter().enumerate() {
        d.set_item(n, arr(py, results.iter().map(|r| r.params[i]).collect()))?;
    }
    for c in surge_scenario::sweep::sweep_columns() {
        let col: Vec<f64> = results
            .iter()
            .map(|r| match &r.outcome {
                Ok(m) => match &m[*c] {
                    serde_json::Value::Bool(b) => f64::from(u8::from(*b)),
                    serde_json::Value::Number(x) => x.as_f64().unwrap_or(f64::NAN),
                    _ => f64::NAN,
                },
                Err(_) => f64::NAN,
            })
            .collect();
        d.set_item(*c, arr(py, col))?;
    }
    let errors: Vec<Option<String>> = results
        .iter()
        .map(|r| r.outcome.as_ref().err().cloned())
        .collect();
    d.set_item("error", errors)?;
    Ok(d)
}

fn machine_from(kw: &Bound<'_, PyDict>) -> PyResult<surge::machine::Machine> {
    let v = to_toml(kw, "machine")?;
    let section: surge_scenario::MachineSection = v.try_into().map_err(|e: toml::de::Error| {
        ScenarioError::new_err(format!("machine: {}", e.to_string().trim_end()))
    })?;
    section.build("").map_err(any_err)
}

/// A machine's `B`, Helmholtz frequency and unit scales, from the `[machine]` keys:
/// `tip_speed` (or `rpm` and `tip_diameter`), `plenum_volume`, `duct_area`, `duct_length`,
/// optional `sound_speed`, `p1`, `t1`, `gas`.
#[pyfunction]
#[pyo3(signature = (**kwargs))]
fn machine(py: Python<'_>, kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Py<PyAny>> {
    let kw = kwargs.cloned().unwrap_or_else(|| PyDict::new(py));
    let m = machine_from(&kw)?;
    to_py(py, &surge_scenario::summary::machine_json(&m))
}

/// The trip (emergency shutdown) study of a scenario with a tripping `[shaft]` and a valve
/// `capacity`: does it surge, and the brackets of the slowest opening stroke, the smallest
/// capacity and the smallest inertia that keep it out (the JSON of `surge study trip --json`).
/// Relative paths in the scenario (a `[map]` file) are found from `dir` (default: the working
/// directory).
#[pyfunction]
#[pyo3(signature = (scenario, iterations = 5, dir = None))]
fn trip_study(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    iterations: usize,
    dir: Option<std::path::PathBuf>,
) -> PyResult<Py<PyAny>> {
    if !(1..=30).contains(&iterations) {
        return Err(InvalidParameter::new_err(format!(
            "invalid iterations = {iterations}: must be 1 to 30"
        )));
    }
    let text = match scenario.extract::<String>() {
        Ok(t) => t,
        Err(_) => {
            toml::to_string(&to_toml(scenario, "")?).map_err(|e| any_err(anyhow::anyhow!("{e}")))?
        }
    };
    let sc = Scenario::parse(&text).map_err(any_err)?;
    let opts = surge::sim::TripStudyOptions {
        iterations,
        ..Default::default()
    };
    let dir = dir.unwrap_or_else(|| std::path::PathBuf::from("."));
    let v = py
        .detach(|| surge_scenario::trip::trip_study_json(&sc, &text, &dir, &opts))
        .map_err(any_err)?;
    to_py(py, &v)
}

/// The scenario's loop linearised at its operating point (what `surge linearize --json`
/// prints), with `a`, `b`, `c`, `d` as 2-D numpy arrays; `surge.linearize` wraps it.
#[pyfunction]
#[pyo3(signature = (scenario, closed = false, units = None, tf = None, dir = None))]
fn linearize(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    closed: bool,
    units: Option<&str>,
    tf: Option<(String, String)>,
    dir: Option<std::path::PathBuf>,
) -> PyResult<Py<PyAny>> {
    let text = match scenario.extract::<String>() {
        Ok(t) => t,
        Err(_) => {
            toml::to_string(&to_toml(scenario, "")?).map_err(|e| any_err(anyhow::anyhow!("{e}")))?
        }
    };
    let sc = Scenario::parse(&text).map_err(any_err)?;
    let units = match units {
        None => None,
        Some("si") => Some(surge_scenario::linear::Units::Si),
        Some("model") => Some(surge_scenario::linear::Units::Model),
        Some(u) => {
            return Err(InvalidParameter::new_err(format!(
                "invalid units = {u:?}: \"si\" or \"model\""
            )));
        }
    };
    let dir = dir.unwrap_or_else(|| std::path::PathBuf::from("."));
    let ss = py
        .detach(|| surge_scenario::linear::linear_model(&sc, &text, &dir, closed, units))
        .map_err(any_err)?;
    let pair = match &tf {
        None => (0, 0),
        Some((i, o)) => (
            ss.input(i).map_err(|e| surge_err(&e))?,
            ss.output(o).map_err(|e| surge_err(&e))?,
        ),
    };
    let v = surge_scenario::linear::linear_json(&ss, pair);
    let d = to_py(py, &v)?;
    let dict = d.bind(py).cast::<PyDict>()?;
    for (k, m) in [("a", &ss.a), ("b", &ss.b), ("c", &ss.c), ("d", &ss.d)] {
        let rows: Vec<Vec<f64>> = (0..m.nrows())
            .map(|r| m.row(r).iter().copied().collect())
            .collect();
        let a = if m.nrows() == 0 || m.ncols() == 0 {
            numpy::PyArray2::<f64>::zeros(py, [m.nrows(), m.ncols()], false)
        } else {
            PyArray2::from_vec2(py, &rows).map_err(|e| SimulationError::new_err(e.to_string()))?
        };
        dict.set_item(k, a)?;
    }
    Ok(d)
}

/// A compressor map (CSV or GasTurb `.map`), interpolated into a characteristic.
#[pyclass(module = "surge._surge", frozen)]
pub struct Map {
    inner: surge::map::MapCharacteristic,
    machine: Option<surge::machine::Machine>,
}

#[pymethods]
impl Map {
    /// Read a map file; with `machine` (a dict of `[machine]` keys) in Greitzer units.
    /// `shut_off`: the extension's shut-off pressure (map units) at design speed, scaled by N²;
    /// `shut_off_lines`: `[(speed, pressure), ...]` per speed line (the `[map] shut_off_lines`
    /// key); `onset_on_surge_line`: shape the extension so that the model's onset lies on the
    /// map's surge line (needs `machine`).
    #[staticmethod]
    #[pyo3(signature = (path, machine = None, shut_off = None, shut_off_lines = None, onset_on_surge_line = false))]
    fn from_file(
        path: &str,
        machine: Option<&Bound<'_, PyDict>>,
        shut_off: Option<f64>,
        shut_off_lines: Option<Vec<(f64, f64)>>,
        onset_on_surge_line: bool,
    ) -> PyResult<Map> {
        let raw = lib(surge::map::read_map_file(Path::new(path)))?;
        let mach = machine.map(machine_from).transpose()?;
        let so = shut_off.map(|p| match &mach {
            Some(m) => surge::map::Scaling::greitzer(&raw, m).psi(p),
            None => surge::map::Scaling::map_units(&raw).psi(p),
        });
        let inner = lib(surge::map::MapCharacteristic::new(
            raw,
            mach.as_ref(),
            surge::map::MapOptions {
                shut_off: so,
                shut_off_lines: shut_off_lines.unwrap_or_default(),
                onset_on_surge_line: if onset_on_surge_line {
                    Some(
                        mach.as_ref()
                            .ok_or_else(|| {
                                PyValueError::new_err(
                                    "onset_on_surge_line: the onset depends on B, so give machine",
                                )
                            })?
                            .b(),
                    )
                } else {
                    None
                },
            },
        ))?;
        Ok(Map {
            inner,
            machine: mach,
        })
    }

    /// Speeds of the speed lines.
    #[getter]
    fn speeds(&self) -> Vec<f64> {
        self.inner.lines().iter().map(|l| l.speed).collect()
    }

    /// The units `psi_c`, `surge_margins` and the fits are in: with a machine the model's,
    /// `"model: phi = m/(rho1 U A_c), psi = dp/(rho1 U^2/2)"`; without, the map's own,
    /// e.g. `"map: flow in kg/s, psi = PR - 1"`.
    #[getter]
    fn units(&self) -> String {
        if self.machine.is_some() {
            "model: phi = m/(rho1 U A_c), psi = dp/(rho1 U^2/2)".into()
        } else {
            format!(
                "map: flow in {}, psi = {}",
                self.inner.map.flow_unit.as_str(),
                match self.inner.map.pressure {
                    surge::map::PressureQuantity::PressureRatio => "PR - 1".to_string(),
                    q => surge_scenario::summary::pressure_key(q).to_string(),
                }
            )
        }
    }

    /// Each speed line: `speed`, `flow`, `pressure`, `efficiency` (arrays, map units), `surge`
    /// (`(flow, pressure)`), `surge_source`, `fit` (`psi_c0`, `h`, `w`, `rms`, or `None`).
    #[getter]
    fn speed_lines(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let sc = self.inner.scaling;
        let l = PyList::empty(py);
        for (c, raw) in self.inner.lines().iter().zip(&self.inner.map.lines) {
            let d = PyDict::new(py);
            d.set_item("speed", c.speed)?;
            d.set_item("flow", arr(py, raw.flow.clone()))?;
            d.set_item("pressure", arr(py, raw.pressure.clone()))?;
            d.set_item("efficiency", raw.efficiency.clone().map(|e| arr(py, e)))?;
            d.set_item("surge", (sc.flow(c.surge.0), sc.pressure(c.surge.1)))?;
            d.set_item(
                "surge_source",
                match c.surge_source {
                    surge::map::SurgeSource::SurgeLine => "surge_line",
                    surge::map::SurgeSource::Peak => "peak",
                    surge::map::SurgeSource::LineEnd => "line_end",
                },
            )?;
            match &c.fit {
                Some(f) => {
                    let fd = PyDict::new(py);
                    fd.set_item("psi_c0", f.cubic.psi_c0)?;
                    fd.set_item("h", f.cubic.h)?;
                    fd.set_item("w", f.cubic.w)?;
                    fd.set_item("rms", f.rms)?;
                    d.set_item("fit", fd)?;
                }
                None => d.set_item("fit", py.None())?,
            }
            l.append(d)?;
        }
        Ok(l.into_any().unbind())
    }

    /// The characteristic `psi_c(phi)` at a speed (in the map's scaling units).
    #[pyo3(signature = (phi, speed = 1.0))]
    fn psi_c<'py>(
        &self,
        py: Python<'py>,
        phi: &Bound<'py, PyAny>,
        speed: f64,
    ) -> PyResult<Py<PyAny>> {
        if !(speed.is_finite() && speed > 0.0) {
            return Err(InvalidParameter::new_err(format!(
                "invalid speed = {speed}: must be positive (a fraction of design speed)"
            )));
        }
        let line = self.inner.at_speed(speed);
        if let Ok(x) = phi.extract::<f64>() {
            return Ok(PyFloat::new(py, line.psi_c(x)).into_any().unbind());
        }
        let v = floats(phi, "phi")?;
        Ok(arr(py, v.iter().map(|&p| line.psi_c(p)).collect())
            .into_any()
            .unbind())
    }

    /// Surge margins of the operating point `(flow, pressure)` (map units) at `speed`.
    fn surge_margins(
        &self,
        py: Python<'_>,
        speed: f64,
        flow: f64,
        pressure: f64,
    ) -> PyResult<Py<PyAny>> {
        if !(speed.is_finite() && speed > 0.0) {
            return Err(InvalidParameter::new_err(format!(
                "invalid speed = {speed}: must be positive (a fraction of design speed)"
            )));
        }
        let m = surge::map::surge_margins(&self.inner, speed, flow, pressure);
        to_py(
            py,
            &serde_json::to_value(m).map_err(|e| SimulationError::new_err(e.to_string()))?,
        )
    }

    /// The operating point at `flow` on the speed line `speed`: margins, stability, and its surge
    /// cycle in seconds and kg/s (needs the map built with a machine).
    #[pyo3(signature = (flow, speed = 1.0))]
    fn operating_point(&self, py: Python<'_>, flow: f64, speed: f64) -> PyResult<Py<PyAny>> {
        let m = self.machine.as_ref().ok_or_else(|| {
            InvalidParameter::new_err("operating_point needs the map read with a machine (Map.from_file(path, machine={...}))")
        })?;
        let op = py
            .detach(|| surge::map::operating_point(&self.inner, m, speed, flow))
            .map_err(|e| surge_err(&e))?;
        let mut v =
            serde_json::to_value(&op).map_err(|e| SimulationError::new_err(e.to_string()))?;
        v["classification"] = serde_json::Value::String(op.classification.as_str().into());
        to_py(py, &v)
    }

    fn __repr__(&self) -> String {
        format!(
            "Map({:?}, speeds={:?}, units={:?})",
            self.inner.map.source,
            self.speeds(),
            self.units()
        )
    }
}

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
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(machine, m)?)?;
    m.add_function(wrap_pyfunction!(linearize, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
