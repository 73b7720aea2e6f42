//! Fault monitors of your own (trips, interlocks), registered by name, for scenario files:
//! each `[[monitor]]` table, `name = "..."` and `params = { ... }`, builds one through its
//! factory; they act in the loop in the file's order, after the loop's own fault monitors.

use crate::registry::Registry;
use anyhow::Result;
use std::collections::BTreeMap;
use std::sync::Arc;
use surge::sim::FaultMonitor;

/// Builds a registered monitor from its `[[monitor]]` table's `params` (numbers by name). Its
/// errors name the parameter; they are reported with the table's `monitor[i].params` key.
pub type MonitorFactory = fn(params: &BTreeMap<String, f64>) -> Result<Arc<dyn FaultMonitor>>;

static REGISTRY: Registry<MonitorFactory> = Registry::new("monitor");

/// Register a fault monitor under `name` for scenario files (`[[monitor]] name = "..."`).
/// Refused: a name already registered, an empty one.
///
/// ```
/// use std::{collections::BTreeMap, sync::Arc};
/// use surge::sim::{FaultMonitor, FaultState, FaultRecord, MonitorPoint};
/// #[derive(Debug, Clone)]
/// struct StickAt(f64);
/// impl FaultMonitor for StickAt {
///     fn fresh(&self) -> Box<dyn FaultMonitor> { Box::new(self.clone()) }
///     fn breakpoints(&self) -> Vec<f64> { vec![self.0] }
///     fn at_breakpoint(&mut self, at: &MonitorPoint, st: &mut FaultState, _: &mut Vec<FaultRecord>) -> surge::Result<()> {
///         st.stuck = at.sample.t >= self.0;
///         Ok(())
///     }
/// }
/// fn stick(p: &BTreeMap<String, f64>) -> anyhow::Result<Arc<dyn FaultMonitor>> {
///     let Some(&t) = p.get("t") else { anyhow::bail!("needs t, the time the valve sticks") };
///     Ok(Arc::new(StickAt(t)))
/// }
/// surge_scenario::register_monitor("stick_at", stick).unwrap();
/// assert!(surge_scenario::register_monitor("stick_at", stick).is_err());
/// let text = "[disturbance]\nkind = \"lag\"\ntarget = 0.35\ntau = 1.0\n\
///             [controller]\nkind = \"mras\"\n\
///             [[monitor]]\nname = \"stick_at\"\nparams = { t = 3.0 }\n";
/// let s = surge_scenario::Scenario::parse(text).unwrap();
/// let case = s.to_case(text).unwrap();
/// assert_eq!(case.config.monitors.len(), 1);
/// ```
pub fn register_monitor(name: &str, factory: MonitorFactory) -> Result<()> {
    REGISTRY.register(name, factory, &[])
}

/// The registered names, sorted.
pub fn registered_monitors() -> Vec<String> {
    REGISTRY.names()
}

/// Build the monitor registered as `name` from `params`.
pub(crate) fn build(name: &str, params: &BTreeMap<String, f64>) -> Result<Arc<dyn FaultMonitor>> {
    REGISTRY.get(name)?(params)
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::bail;
    use surge::sim::{FaultCause, FaultRecord, FaultState, MonitorPoint};

    /// Fail-safe once the transmitter reads below `limit`.
    #[derive(Debug, Clone)]
    struct LowFlow(f64);

    impl FaultMonitor for LowFlow {
        fn fresh(&self) -> Box<dyn FaultMonitor> {
            Box::new(self.clone())
        }
        fn watches_steps(&self) -> bool {
            true
        }
        fn after_step(
            &mut self,
            at: &MonitorPoint,
            st: &mut FaultState,
            r: &mut Vec<FaultRecord>,
        ) -> surge::Result<()> {
            if at.reading < self.0 && !st.failsafe {
                st.failsafe = true;
                r.push(FaultRecord {
                    t: at.sample.t,
                    cause: FaultCause::Monitor("low_flow"),
                });
            }
            Ok(())
        }
    }

    fn low_flow(p: &BTreeMap<String, f64>) -> Result<Arc<dyn FaultMonitor>> {
        match p.get("limit") {
            Some(&l) if l > 0.0 => Ok(Arc::new(LowFlow(l))),
            Some(l) => bail!("limit = {l}: a flow limit must be positive"),
            None => bail!("needs limit, the flow it trips below"),
        }
    }

    const BASE: &str = "[disturbance]\nkind = \"lag\"\ntarget = 0.35\ntau = 1.0\n[controller]\nkind = \"none\"\n[run]\nt_end = 5.0\n";

    fn refusal(text: &str) -> crate::KeyError {
        let s = crate::Scenario::parse(text).unwrap();
        let err = s.to_case(text).err().expect("refused");
        err.downcast_ref::<crate::KeyError>()
            .cloned()
            .expect("a KeyError")
    }

    #[test]
    fn a_registered_monitor_acts_in_a_scenario_run_and_its_record_is_in_the_summary() {
        register_monitor("test_low_flow", low_flow).unwrap();
        assert!(registered_monitors().contains(&"test_low_flow".to_string()));
        let text =
            format!("{BASE}[[monitor]]\nname = \"test_low_flow\"\nparams = {{ limit = 0.5 }}\n");
        let s = crate::Scenario::parse(&text).unwrap();
        let (_, run, summary) =
            crate::run::run_scenario(&s, &text, std::path::Path::new(".")).unwrap();
        // No controller: y = d + 0.05 crosses 0.5 at t = ln 2; the trip is the first step past it.
        let t = run.faults[0].t;
        assert!(t > 2f64.ln() && t < 2f64.ln() + 0.5, "{t}");
        let faults = &summary["metrics"]["faults"];
        assert_eq!(faults[0]["cause"]["monitor"], "low_flow", "{summary}");
        assert_eq!(faults[0]["t"], t);
        // The same run without the monitor does not trip.
        let plain = crate::Scenario::parse(BASE).unwrap();
        let (_, free, _) =
            crate::run::run_scenario(&plain, BASE, std::path::Path::new(".")).unwrap();
        assert!(free.faults.is_empty());
    }

    #[test]
    fn an_unknown_monitor_or_a_bad_parameter_is_refused_naming_its_table_and_line() {
        register_monitor("test_low_flow_2", low_flow).unwrap();
        let text = format!("{BASE}[[monitor]]\nname = \"nobody\"\n");
        let e = refusal(&text);
        assert_eq!((e.key.as_str(), e.line), ("monitor[0].name", Some(9)));
        assert!(
            e.message.contains("no monitor is registered as 'nobody'"),
            "{}",
            e.message
        );
        let text = format!(
            "{BASE}[[monitor]]\nname = \"test_low_flow_2\"\nparams = {{ limit = 0.5 }}\n\n[[monitor]]\nname = \"test_low_flow_2\"\nparams = {{ limit = -1 }}\n"
        );
        let e = refusal(&text);
        assert_eq!((e.key.as_str(), e.line), ("monitor[1].params", Some(13)));
        assert!(e.message.contains("limit = -1"), "{}", e.message);
        // An unknown key in the table is a TOML error naming it.
        let text = format!("{BASE}[[monitor]]\nname = \"x\"\nlimit = 3\n");
        let err = crate::Scenario::parse(&text).unwrap_err().to_string();
        assert!(err.contains("limit"), "{err}");
        assert!(register_monitor("test_low_flow_2", low_flow).is_err());
        assert!(register_monitor(" ", low_flow).is_err());
    }
}
