//! A plant of your own, registered by name and run from a scenario file: Greitzer's compressor
//! written out (the plenum, the process throttle set by the upstream flow, the duct flow read),
//! its plenum parameter `B` from the scenario's `plant.params`. Against the same scenario on the
//! crate's coupled plant, and a bad parameter named.
//!
//! `cargo run -p surge-scenario --example registered_plant`

use anyhow::{Result, bail};
use std::collections::BTreeMap;
use std::sync::Arc;
use surge::model::{Characteristic, Cubic};
use surge::sim::{Plant, PlantInputs, PlantOutputs};
use surge_scenario::{Scenario, register_plant};

/// `phi' = B (psi_c(phi) − psi)`, `psi' = (phi − g sqrt(psi) − co)/B`, `g = d/sqrt(psi_c(d))`.
#[derive(Debug)]
struct WrittenGreitzer {
    c: Cubic,
    b: f64,
}

impl Plant for WrittenGreitzer {
    // Its rest is the default one: these rates solved for zero.
    fn evaluate(&self, at: &PlantInputs<'_>, s: &[f64], r: &mut [f64]) -> PlantOutputs {
        let (phi, psi, d) = (s[0], s[1], at.d());
        let co = at.recycle(psi);
        let g = d / self.c.psi_c(d).sqrt();
        r[0] = self.b * (self.c.psi_c(phi) - psi);
        r[1] = (phi - g * psi.abs().sqrt().copysign(psi) - co) / self.b;
        PlantOutputs::reading_first(s, r, co)
    }
    fn flow_range(&self) -> (f64, f64) {
        self.c.flow_range()
    }
}

/// Its factory: the scenario's `plant.params` by name, each checked.
fn written_greitzer(p: &BTreeMap<String, f64>) -> Result<Arc<dyn Plant>> {
    if let Some(k) = p.keys().find(|k| k.as_str() != "b") {
        bail!("params.{k}: written_greitzer takes b");
    }
    let b = p.get("b").copied().unwrap_or(0.8);
    if b.is_nan() || b <= 0.0 {
        bail!("params.b = {b} must be > 0");
    }
    Ok(Arc::new(WrittenGreitzer {
        c: Cubic::default(),
        b,
    }))
}

fn run(text: &str) -> Result<surge::sim::LoopResponse> {
    let s = Scenario::parse(text)?;
    let case = s.to_case(text)?;
    Ok(surge::sim::simulate_loop(&case.config, &case.controller)?)
}

fn main() -> Result<()> {
    register_plant("written_greitzer", written_greitzer)?;
    let common = "[disturbance]\nkind = \"lag\"\ntarget = 0.35\ntau = 1.0\n\
                  [controller]\nkind = \"mras\"\ngamma = 1.0\n[run]\nt_end = 30.0\n\
                  [solver]\nrtol = 1e-12\natol = 1e-14\n";
    let crate_s = run(&format!(
        "[plant]\nkind = \"coupled\"\nmeasure = \"duct\"\n[model]\nB = 1.2\n{common}"
    ))?;
    let mine = run(&format!(
        "[plant]\nkind = \"custom\"\nname = \"written_greitzer\"\nparams = {{ b = 1.2 }}\n{common}"
    ))?;
    let mut worst: f64 = 0.0;
    for k in 0..=300 {
        let t = k as f64 * 0.1;
        let (a, b) = (crate_s.sample_at(t)?, mine.sample_at(t)?);
        worst = worst
            .max((a.phi - b.phi).abs())
            .max((a.psi - b.psi).abs())
            .max((a.u - b.u).abs());
    }
    println!(
        "your plant from a scenario file: final phi {:.9}, psi {:.9}; the crate's coupled plant {:.9}, {:.9}; largest difference over the run {worst:.1e}",
        mine.last.phi, mine.last.psi, crate_s.last.phi, crate_s.last.psi
    );
    // The same equations in another order of operations (and the recycle flow held at the
    // valve's stops inside a step, where the crate's core path runs it on): the adaptive steps
    // differ and the runs agree to the tolerance (rtol 1e-12) times the loop's gain.
    assert!(worst < 1e-7, "{worst}");
    assert!(mine.metrics.surge_detected == crate_s.metrics.surge_detected);
    // A bad parameter is one line naming plant.params.
    let bad = format!(
        "[plant]\nkind = \"custom\"\nname = \"written_greitzer\"\nparams = {{ b = -1.0 }}\n{common}"
    );
    let err = match Scenario::parse(&bad)?.to_case(&bad) {
        Ok(_) => bail!("a negative B was accepted"),
        Err(e) => e.to_string(),
    };
    println!("a bad parameter: {err}");
    assert!(
        err.contains("plant.params") && err.contains("b = -1"),
        "{err}"
    );
    Ok(())
}
