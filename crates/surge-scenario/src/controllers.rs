//! Controllers of your own, registered by name, for scenario files: `[controller] kind = "custom"`,
//! `name = "..."`, `params = { ... }` builds one through its factory.

use crate::registry::Registry;
use anyhow::Result;
use std::collections::BTreeMap;
use std::sync::Arc;
use surge::control::Controller;

/// Builds a registered controller from its scenario's `params` table (numbers by name). Its
/// errors name the parameter; they are reported with the scenario's `controller.params` key.
pub type ControllerFactory = fn(params: &BTreeMap<String, f64>) -> Result<Arc<dyn Controller>>;

static REGISTRY: Registry<ControllerFactory> = Registry::new("controller");

/// The built-in kinds, which a registered name may not shadow.
const BUILT_IN: [&str; 6] = ["pd", "pid", "mras", "none", "antisurge_pi", "custom"];

/// Register a controller under `name` for scenario files (`kind = "custom"`, `name = "..."`).
/// Refused: a built-in kind's name, a name already registered, an empty one.
///
/// ```
/// use std::{collections::BTreeMap, sync::Arc};
/// use surge::control::{Controller, Pid};
/// fn pd(p: &BTreeMap<String, f64>) -> anyhow::Result<Arc<dyn Controller>> {
///     let mut k = Pid::paper_pd();
///     if let Some(kp) = p.get("kp") { k.kp = *kp; }
///     Ok(Arc::new(k))
/// }
/// surge_scenario::register_controller("my_pd", pd).unwrap();
/// assert!(surge_scenario::register_controller("my_pd", pd).is_err());
/// assert!(surge_scenario::register_controller("mras", pd).is_err());
/// let text = "[disturbance]\nkind = \"lag\"\ntarget = 0.35\ntau = 1.0\n\
///             [controller]\nkind = \"custom\"\nname = \"my_pd\"\nparams = { kp = 8.0 }\n";
/// let s = surge_scenario::Scenario::parse(text).unwrap();
/// let case = s.to_case(text).unwrap();
/// assert_eq!(case.controller_name(), "pd");
/// ```
pub fn register_controller(name: &str, factory: ControllerFactory) -> Result<()> {
    REGISTRY.register(name, factory, &BUILT_IN)
}

/// The registered names, sorted.
pub fn registered_controllers() -> Vec<String> {
    REGISTRY.names()
}

/// Build the controller registered as `name` from `params`.
pub(crate) fn build(name: &str, params: &BTreeMap<String, f64>) -> Result<Arc<dyn Controller>> {
    REGISTRY.get(name)?(params)
}
