//! Bring your own parts into the loop: a characteristic of your own in the coupled compressor,
//! and a whole plant of your own behind `LoopPlant`. Each is checked against the crate's own.
//!
//! `cargo run -p surge --example custom_plant`

use std::sync::Arc;
use surge::control::{AnyController, Mras};
use surge::model::{Characteristic, Cubic, FanLaw, Greitzer, SpeedFamily};
use surge::sim::{
    CoupledPlant, LoopConfig, LoopPlant, Measurement, Plant, UserPlant, simulate_loop,
};

/// A parabolic characteristic peaking at `phi = 0.5`: `psi_c = 0.35 + 0.36 (1 − 4 (phi − 0.5)²)`.
struct Parabola;

impl Characteristic for Parabola {
    fn psi_c(&self, phi: f64) -> f64 {
        0.35 + 0.36 * (1.0 - 4.0 * (phi - 0.5) * (phi - 0.5))
    }
    fn slope(&self, phi: f64) -> f64 {
        -2.88 * (phi - 0.5)
    }
}

/// The Greitzer compressor written out by hand: `phi' = B (psi_c(phi) − psi)`,
/// `psi' = (phi − phi_T − co)/B` with the throttle set by the upstream flow `d`.
#[derive(Debug)]
struct MyGreitzer {
    c: Cubic,
    b: f64,
}

impl LoopPlant for MyGreitzer {
    fn rest(&self, d0: f64, valve: &surge::control::Valve) -> surge::Result<[f64; 2]> {
        // At rest phi = g sqrt(psi_c(phi)) + co with g = d0/sqrt(psi_c(d0)): bisection.
        let g = d0 / self.c.psi_c(d0).sqrt();
        let co = valve.flow(0.0, 0.0);
        let f = |phi: f64| phi - g * self.c.psi_c(phi).max(0.0).sqrt() - co;
        let (mut a, mut b) = (d0, 2.0);
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if f(m) > 0.0 { b = m } else { a = m }
        }
        let phi = 0.5 * (a + b);
        Ok([phi, self.c.psi_c(phi)])
    }
    fn rates(&self, _t: f64, s: [f64; 2], d: f64, co: f64) -> [f64; 2] {
        let [phi, psi] = s;
        let g = d / self.c.psi_c(d).sqrt();
        let phi_t = g * psi.abs().sqrt().copysign(psi);
        [
            self.b * (self.c.psi_c(phi) - psi),
            (phi - phi_t - co) / self.b,
        ]
    }
}

fn main() -> surge::Result<()> {
    // 1. Any characteristic in the coupled plant: without control, stable right of its surge
    //    point and surging left of it.
    let family = SpeedFamily::Custom(Arc::new(FanLaw(Parabola)));
    let sp = surge::analysis::surge_point(&Greitzer::new(family.at(1.0), 0.8, 1.0)?)?;
    for (d, surges) in [(0.45, false), (0.34, true)] {
        let cfg = LoopConfig {
            plant: Plant::Coupled(CoupledPlant {
                characteristic: family.clone(),
                measure: Measurement::Duct,
                ..Default::default()
            }),
            surge_line: sp.phi,
            t_end: 100.0,
            ..LoopConfig::paper(d)
        };
        let run = simulate_loop(&cfg, &AnyController::Off)?;
        println!(
            "your characteristic (surge point phi = {:.6}), no control, d -> {d}: final phi = {:.6}, oscillation amplitude {:.4}, surge {}",
            sp.phi, run.last.phi, run.metrics.phi_oscillation_amplitude, run.metrics.surge_detected
        );
        assert_eq!(run.metrics.surge_detected, surges);
    }

    // 2. A whole plant of your own, against the crate's coupled plant (same equations).
    let built_in = LoopConfig {
        plant: Plant::Coupled(CoupledPlant {
            measure: Measurement::Duct,
            ..Default::default()
        }),
        ..LoopConfig::paper(0.35)
    };
    let mine = LoopConfig {
        plant: Plant::Custom(UserPlant(Arc::new(MyGreitzer {
            c: Cubic::default(),
            b: 0.8,
        }))),
        ..LoopConfig::paper(0.35)
    };
    let mras = Mras::new(1.0)?;
    let a = simulate_loop(&built_in, &mras)?;
    let b = simulate_loop(&mine, &mras)?;
    let diff = (a.last.phi - b.last.phi)
        .abs()
        .max((a.last.psi - b.last.psi).abs())
        .max((a.last.u - b.last.u).abs());
    println!(
        "your plant: final phi = {:.9}, psi = {:.9}; the crate's: {:.9}, {:.9}; largest difference {diff:.1e}",
        b.last.phi, b.last.psi, a.last.phi, a.last.psi
    );
    // The same equations in another order of operations: the adaptive steps differ in the last
    // bits and the runs agree to the integrator's tolerance (rtol 1e-9) times the loop's gain.
    assert!(diff < 1e-5, "{diff}");
    Ok(())
}
