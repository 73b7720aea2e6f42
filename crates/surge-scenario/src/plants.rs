//! Plants of your own, registered by name, for scenario files: `[plant] kind = "custom"`,
//! `name = "..."`, `params = { ... }` builds one through its factory, and the loop runs it as it
//! runs the crate's plants (every other section applies: the disturbance, the valve, the
//! controller, faults, scans, outputs).

use crate::registry::Registry;
use anyhow::Result;
use std::collections::BTreeMap;
use std::sync::Arc;
use surge::sim::Plant;

/// Builds a registered plant from its scenario's `plant.params` table (numbers by name). Its
/// errors name the parameter; they are reported with the scenario's `plant.params` key.
pub type PlantFactory = fn(params: &BTreeMap<String, f64>) -> Result<Arc<dyn Plant>>;

static REGISTRY: Registry<PlantFactory> = Registry::new("plant");

/// The built-in kinds, which a registered name may not shadow.
const BUILT_IN: [&str; 3] = ["paper", "coupled", "custom"];

/// Register a plant under `name` for scenario files (`[plant] kind = "custom"`,
/// `name = "..."`). Refused: a built-in kind's name, a name already registered, an empty one.
///
/// ```
/// use std::{collections::BTreeMap, sync::Arc};
/// use surge::sim::{Plant, PlantInputs, PlantOutputs};
/// /// A flow that lags `d + co` by `tau`.
/// #[derive(Debug)]
/// struct Lagged(f64);
/// impl Plant for Lagged {
///     fn evaluate(&self, at: &PlantInputs<'_>, s: &[f64], r: &mut [f64]) -> PlantOutputs {
///         let co = at.recycle(s[1]);
///         r[0] = (at.d() + co - s[0]) / self.0;
///         r[1] = 0.0;
///         PlantOutputs::reading_first(s, r, co)
///     }
///     fn rest_guess(&self, at: &PlantInputs<'_>, s: &mut [f64]) {
///         s[0] = at.d() + at.valve().recycle_flow(0.0);
///         s[1] = 0.0;
///     }
/// }
/// fn lagged(p: &BTreeMap<String, f64>) -> anyhow::Result<Arc<dyn Plant>> {
///     let tau = p.get("tau").copied().unwrap_or(0.5);
///     if !(tau > 0.0) {
///         anyhow::bail!("tau = {tau} must be > 0");
///     }
///     Ok(Arc::new(Lagged(tau)))
/// }
/// surge_scenario::register_plant("lagged", lagged).unwrap();
/// assert!(surge_scenario::register_plant("lagged", lagged).is_err());
/// assert!(surge_scenario::register_plant("coupled", lagged).is_err());
/// let text = "[plant]\nkind = \"custom\"\nname = \"lagged\"\nparams = { tau = 0.25 }\n\
///             [disturbance]\nkind = \"lag\"\ntarget = 0.35\ntau = 1.0\n\
///             [controller]\nkind = \"mras\"\n";
/// let s = surge_scenario::Scenario::parse(text).unwrap();
/// let case = s.to_case(text).unwrap();
/// assert_eq!(format!("{:?}", case.config.plant), "Lagged(0.25)");
/// ```
pub fn register_plant(name: &str, factory: PlantFactory) -> Result<()> {
    REGISTRY.register(name, factory, &BUILT_IN)
}

/// The registered names, sorted.
pub fn registered_plants() -> Vec<String> {
    REGISTRY.names()
}

/// The factory registered as `name`, or why there is none.
pub(crate) fn factory(name: &str) -> Result<PlantFactory> {
    REGISTRY.get(name)
}

#[cfg(test)]
mod tests {
    use crate::{KeyError, Scenario};

    /// The key and message of the error a scenario text gives.
    fn error_of(text: &str) -> (String, String) {
        let e = match Scenario::parse(text).and_then(|s| s.to_case(text).map(|_| ())) {
            Ok(()) => panic!("accepted: {text}"),
            Err(e) => e,
        };
        let key = e
            .downcast_ref::<KeyError>()
            .map(|k| k.key.clone())
            .unwrap_or_default();
        (key, e.to_string())
    }

    const TAIL: &str =
        "[disturbance]\nkind = \"lag\"\ntarget = 0.35\ntau = 1.0\n[controller]\nkind = \"none\"\n";

    #[test]
    fn a_registered_plant_s_keys_are_checked_and_named() {
        // No name, an unknown name, the crate's keys with it, its keys with the crate's plants.
        let (k, m) = error_of(&format!("[plant]\nkind = \"custom\"\n{TAIL}"));
        assert_eq!(k, "plant.name", "{m}");
        let (k, m) = error_of(&format!(
            "[plant]\nkind = \"custom\"\nname = \"nobody\"\n{TAIL}"
        ));
        assert!(
            k == "plant.name" && m.contains("no plant is registered as 'nobody'"),
            "{m}"
        );
        assert!(m.contains("(line 3)"), "{m}");
        let (k, m) = error_of(&format!(
            "[plant]\nkind = \"custom\"\nname = \"nobody\"\nmeasure = \"duct\"\n{TAIL}"
        ));
        assert_eq!(k, "plant.measure", "{m}");
        for key in ["name = \"x\"", "params = { b = 1.0 }"] {
            let (k, m) = error_of(&format!("[plant]\nkind = \"coupled\"\n{key}\n{TAIL}"));
            assert!(k.starts_with("plant.") && m.contains("belongs to plant.kind = \"custom\""));
        }
        // The crate's own kinds cannot be shadowed.
        fn none(
            _: &std::collections::BTreeMap<String, f64>,
        ) -> anyhow::Result<std::sync::Arc<dyn surge::sim::Plant>> {
            anyhow::bail!("never built")
        }
        assert!(super::register_plant("paper", none).is_err());
        assert!(super::register_plant(" ", none).is_err());
        // A factory's refusal is keyed plant.params.
        super::register_plant("refuses", none).unwrap();
        let (k, m) = error_of(&format!(
            "[plant]\nkind = \"custom\"\nname = \"refuses\"\nparams = {{ b = 1.0 }}\n{TAIL}"
        ));
        assert!(k == "plant.params" && m.contains("never built"), "{m}");
    }
}
