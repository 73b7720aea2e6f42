//! A controller of your own, registered by name and run from a scenario file: a PI on the error
//! less a dead zone (no action, and no integration, while `|r − y| < band`). With no band it is
//! the crate's PI; with one, the loop settles anywhere inside the band.
//!
//! `cargo run -p surge-scenario --example registered_controller`

use anyhow::{Result, bail};
use std::collections::BTreeMap;
use std::sync::Arc;
use surge::control::{AffineLaw, Controller, LoopStart, Signals};
use surge_scenario::{Scenario, register_controller};

#[derive(Clone)]
struct DeadbandPi {
    kp: f64,
    ki: f64,
    band: f64,
}

impl DeadbandPi {
    /// The error less the band, continuous at its edges (a dead zone).
    fn error(&self, s: &Signals) -> f64 {
        let e = s.r - s.y;
        (e.abs() - self.band).max(0.0).copysign(e)
    }
}

impl Controller for DeadbandPi {
    fn name(&self) -> &'static str {
        "deadband_pi"
    }
    fn states(&self) -> usize {
        1
    }
    fn initial_state(&self, _start: &LoopStart, c: &mut [f64]) {
        c[0] = 0.0;
    }
    fn law(&self, s: &Signals, c: &[f64]) -> AffineLaw {
        AffineLaw {
            offset: self.kp * self.error(s) + self.ki * c[0],
            slope: 0.0,
        }
    }
    fn derivatives(&self, s: &Signals, _ydot: f64, _u: f64, _c: &[f64], dc: &mut [f64]) {
        dc[0] = if s.frozen { 0.0 } else { self.error(s) };
    }
}

/// Its factory: the scenario's `controller.params` by name, each checked.
fn deadband_pi(p: &BTreeMap<String, f64>) -> Result<Arc<dyn Controller>> {
    for k in p.keys() {
        if !["kp", "ki", "band"].contains(&k.as_str()) {
            bail!("params.{k}: deadband_pi takes kp, ki and band");
        }
    }
    let get = |k: &str, default: f64| p.get(k).copied().unwrap_or(default);
    let (kp, ki, band) = (get("kp", 10.0), get("ki", 24.0), get("band", 0.0));
    if !(band >= 0.0 && ki >= 0.0) {
        bail!("params: band and ki must be >= 0");
    }
    Ok(Arc::new(DeadbandPi { kp, ki, band }))
}

fn final_y(text: &str) -> Result<(f64, f64)> {
    let s = Scenario::parse(text)?;
    let case = s.to_case(text)?;
    let run = surge::sim::simulate_loop(&case.config, &case.controller)?;
    Ok((run.metrics.final_y, run.metrics.min_y))
}

fn main() -> Result<()> {
    register_controller("deadband_pi", deadband_pi)?;
    let shipped = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/scenarios/paper_mras_d035.toml"),
    )?;
    let head = &shipped[..shipped.find("[controller]").expect("a [controller]")];
    let tail = "[run]\nt_end = 60.0\n";
    let builtin = format!("{head}[controller]\nkind = \"pid\"\nkd = 0.0\n{tail}");
    let mine = |band: f64| {
        format!(
            "{head}[controller]\nkind = \"custom\"\nname = \"deadband_pi\"\nparams = {{ kp = 10.0, ki = 24.0, band = {band} }}\n{tail}"
        )
    };
    let (a, _) = final_y(&builtin)?;
    let (b, b_min) = final_y(&mine(0.0))?;
    println!("no band: yours final y = {b:.9} (min {b_min:.6}), the crate's PI {a:.9}");
    assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    let (c, _) = final_y(&mine(0.02))?;
    println!("band 0.02: final y = {c:.6} (r = 0.55): held at the dead zone's edge, not at r");
    assert!((c - 0.55).abs() <= 0.02 + 1e-6 && (c - 0.55).abs() > 1e-4);
    // A name nobody registered is an error naming it.
    let err = final_y(&mine(0.0).replace("deadband_pi", "nobody")).unwrap_err();
    assert!(format!("{err:#}").contains("nobody"));
    Ok(())
}
