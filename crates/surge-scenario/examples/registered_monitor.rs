//! A fault monitor of your own, registered by name and run from a scenario file: a surge
//! counter's trip. Once the loop's surge detector has counted `after` surges, the monitor sends
//! the loop fail-safe (the recycle valve commanded fully open), as an operator's surge counter
//! would; the compressor then leaves surge for the open-valve operating point.
//!
//! `cargo run -p surge-scenario --example registered_monitor`

use anyhow::{Result, bail};
use std::collections::BTreeMap;
use std::sync::Arc;
use surge::sim::{FaultCause, FaultMonitor, FaultRecord, FaultState, MonitorPoint};
use surge_scenario::{Scenario, register_monitor};

/// Fail-safe once the detector has counted `after` surges.
#[derive(Debug, Clone)]
struct SurgeCounterTrip {
    after: u32,
}

impl FaultMonitor for SurgeCounterTrip {
    fn fresh(&self) -> Box<dyn FaultMonitor> {
        Box::new(self.clone())
    }
    // The detector counts at its scans, which are breakpoints: the monitor looks there, after
    // the scan, so it trips at the scan that counted.
    fn at_breakpoint(
        &mut self,
        at: &MonitorPoint,
        st: &mut FaultState,
        rec: &mut Vec<FaultRecord>,
    ) -> surge::Result<()> {
        if at.surges >= self.after && !st.failsafe {
            st.failsafe = true;
            rec.push(FaultRecord {
                t: at.sample.t,
                cause: FaultCause::Monitor("surge_counter"),
            });
        }
        Ok(())
    }
}

/// Its factory: the scenario's `params`, each checked.
fn surge_counter_trip(p: &BTreeMap<String, f64>) -> Result<Arc<dyn FaultMonitor>> {
    for k in p.keys() {
        if k != "after" {
            bail!("params.{k}: surge_counter_trip takes after (the surges it trips on)");
        }
    }
    let after = p.get("after").copied().unwrap_or(3.0);
    if !(after >= 1.0 && after.fract() == 0.0) {
        bail!("params.after = {after}: a count of surges, 1 or more");
    }
    Ok(Arc::new(SurgeCounterTrip {
        after: after as u32,
    }))
}

/// The compressor in the loop with no control, the upstream flow falling to 0.35: it surges.
const CASE: &str = "[plant]\nkind = \"coupled\"\n\
    [disturbance]\nkind = \"lag\"\ntarget = 0.35\ntau = 1.0\n\
    [controller]\nkind = \"none\"\n\
    [surge_detector]\n\
    [run]\nt_end = 80.0\n";

fn main() -> Result<()> {
    register_monitor("surge_counter_trip", surge_counter_trip)?;
    let run = |text: &str| -> Result<surge::sim::LoopResponse> {
        let case = Scenario::parse(text)?.to_case(text)?;
        Ok(surge::sim::simulate_loop(&case.config, &case.controller)?)
    };
    let free = run(CASE)?;
    println!(
        "no monitor: {} surges detected, final phi {:.4} (surging: {})",
        free.detections.len(),
        free.last.phi,
        free.metrics.sustained_surge
    );
    assert!(free.detections.len() >= 3 && free.metrics.surge_detected);
    let tripped = run(&format!(
        "{CASE}[[monitor]]\nname = \"surge_counter_trip\"\nparams = {{ after = 2 }}\n"
    ))?;
    let trip = tripped.faults[0];
    println!(
        "surge counter (after 2): {} at t = {:.3} (the second detection at t = {:.3}), final phi {:.6}, co {}",
        trip.cause, trip.t, free.detections[1].t, tripped.last.phi, tripped.last.co
    );
    assert_eq!(trip.cause, FaultCause::Monitor("surge_counter"));
    assert_eq!(trip.t, free.detections[1].t);
    // Out of surge at the valve's maximum: the last third is steady and the flow forward.
    assert!(tripped.metrics.phi_oscillation_amplitude < 1e-6 && tripped.last.phi > 0.5);
    assert!(!tripped.metrics.sustained_surge);
    // A bad parameter is an error naming it and its table.
    let err = run(&format!(
        "{CASE}[[monitor]]\nname = \"surge_counter_trip\"\nparams = {{ after = 0.5 }}\n"
    ))
    .unwrap_err();
    assert!(format!("{err:#}").contains("monitor[0].params"), "{err:#}");
    Ok(())
}
