//! Bring your own parts into the loop: a characteristic of your own in the coupled compressor,
//! a whole plant of your own behind `Plant`, and one with a third state, its rotor speed,
//! that trips. Each is checked against the crate's own.
//!
//! `cargo run -p surge --example custom_plant`

use std::sync::Arc;
use surge::control::{AnyController, Disturbance, Mras};
use surge::map::SpeedFamily;
use surge::model::{Characteristic, CompressorTorque, Cubic, Drive, FanLaw, Greitzer, Shaft};
use surge::sim::{
    CoupledPlant, LoopBuilder, LoopConfig, Measurement, Plant, PlantInputs, PlantOutputs,
    PlantRest, SharedPlant, rest_of_rates, simulate_loop,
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
/// `psi' = (phi − phi_T − co)/B` with the throttle set by the upstream flow `d`; its rest point
/// is the default one, its rates solved for zero.
#[derive(Debug)]
struct MyGreitzer {
    c: Cubic,
    b: f64,
}

impl Plant for MyGreitzer {
    // No `rest`: the default solves these rates for zero (surge::sim::rest_of_rates).
    fn evaluate(&self, at: &PlantInputs<'_>, s: &[f64], rates: &mut [f64]) -> PlantOutputs {
        let (phi, psi, d) = (s[0], s[1], at.d());
        let co = at.recycle(psi);
        let g = d / self.c.psi_c(d).sqrt();
        let phi_t = g * psi.abs().sqrt().copysign(psi);
        rates[0] = self.b * (self.c.psi_c(phi) - psi);
        rates[1] = (phi - phi_t - co) / self.b;
        // The transmitter reads the duct flow, the first state.
        PlantOutputs::reading_first(s, rates, co)
    }
}

fn main() -> surge::Result<()> {
    // 1. Any characteristic in the coupled plant: without control, stable right of its surge
    //    point and surging left of it.
    let family = SpeedFamily::Custom(Arc::new(FanLaw(Parabola)));
    let sp = surge::analysis::surge_point(&Greitzer::new(family.at(1.0), 0.8, 1.0)?)?;
    for (d, surges) in [(0.45, false), (0.34, true)] {
        let cfg = LoopConfig {
            plant: SharedPlant::from(CoupledPlant {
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

    // 2. A whole plant of your own, against the crate's coupled plant (same equations), each
    //    put in the loop by the builder (the paper's other parts, checked once).
    let duct = CoupledPlant {
        measure: Measurement::Duct,
        ..Default::default()
    };
    let mine = SharedPlant::new(MyGreitzer {
        c: Cubic::default(),
        b: 0.8,
    });
    let mras = Mras::new(1.0)?;
    let run = |plant: SharedPlant| LoopBuilder::new(plant).controller(mras).build()?.simulate();
    let (a, b) = (run(duct.into())?, run(mine)?);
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

    // 3. A plant of your own with a third state, its rotor speed, that trips at t = 5: against
    //    the crate's coupled plant with a shaft.
    let d0 = 0.45;
    let mine = MyShaftPlant {
        c: Cubic::default(),
        b: 0.8,
        inertia: 50.0,
        efficiency: 0.8,
        trip: 5.0,
    };
    let shaft = Shaft {
        inertia: 50.0,
        torque: CompressorTorque::Head { efficiency: 0.8 },
        load: 0.0,
        windage: 0.0,
        drive: Drive {
            torque: None,
            governor: None,
            trip_time: Some(5.0),
            trip_decay: 0.0,
            recycle_open_delay: None,
        },
    };
    let run = |plant: SharedPlant| {
        LoopBuilder::new(plant)
            .disturbance(Disturbance::Lag {
                target: d0,
                tau: 1.0,
            })
            .with(|c| c.d0 = Some(d0))
            .t_end(60.0)
            .build()?
            .simulate()
    };
    let a = run(CoupledPlant {
        measure: Measurement::Duct,
        shaft: Some(shaft),
        ..Default::default()
    }
    .into())?;
    let b = run(SharedPlant::new(mine))?;
    let mut worst: f64 = 0.0;
    for k in 0..=60 {
        let t = k as f64;
        let (p, q) = (a.sample_at(t)?, b.sample_at(t)?);
        worst = worst
            .max((p.phi - q.phi).abs())
            .max((p.psi - q.psi).abs())
            .max((p.n - q.n).abs());
    }
    println!(
        "your 3-state plant with a shaft: speed after the trip {:.6} (the crate's {:.6}), largest difference {worst:.1e}",
        b.last.n, a.last.n
    );
    assert!(a.last.n < 0.95, "the rotor did not run down");
    // With the trip a breakpoint of both plants the runs agree to 2e-8 (3e-7 when the user
    // plant did not say where its drive torque drops).
    assert!(worst < 1e-6, "{worst}");
    Ok(())
}

/// Greitzer's compressor with its rotor speed as a third state: `phi' = B (N² psi_c(phi/N) − psi)`,
/// `psi' = (phi − phi_T − co)/B`, `I N' = T_d − |phi| psi_c(phi; N)/(eta N)`, the drive holding
/// the rest steady until it trips; the process throttle passes the upstream flow `d` at the
/// compressor's rise there at design speed, `g = d/sqrt(psi_c(d))`.
#[derive(Debug)]
struct MyShaftPlant {
    c: Cubic,
    b: f64,
    inertia: f64,
    efficiency: f64,
    trip: f64,
}

impl MyShaftPlant {
    fn psi_c(&self, phi: f64, n: f64) -> f64 {
        n * n * self.c.psi_c(phi / n)
    }
}

impl Plant for MyShaftPlant {
    fn states(&self) -> usize {
        3
    }
    // The rest is the default one (the first two states solved for zero rates at the guess's
    // speed, 1), and the drive's torque is the compressor's there: the loop hands it back in
    // every evaluation (`at.drive_torque()`).
    fn rest_guess(&self, at: &PlantInputs<'_>, s: &mut [f64]) {
        s[0] = at.d() + at.valve().recycle_flow(0.0);
        s[1] = 1.0;
        s[2] = 1.0;
    }
    fn rest(&self, at: &PlantInputs<'_>, s: &mut [f64]) -> surge::Result<PlantRest> {
        let rest = rest_of_rates(self, at, s)?;
        Ok(PlantRest {
            drive_torque: s[0] * self.psi_c(s[0], 1.0) / self.efficiency,
            ..rest
        })
    }
    fn evaluate(&self, at: &PlantInputs<'_>, s: &[f64], rates: &mut [f64]) -> PlantOutputs {
        let (phi, psi, n, d) = (s[0], s[1], s[2], at.d());
        let co = at.recycle(psi);
        let psi_c = self.psi_c(phi, n);
        let g = d / self.c.psi_c(d).sqrt();
        let phi_t = g * psi.max(0.0).sqrt();
        let drive = if at.t() >= self.trip {
            0.0
        } else {
            at.drive_torque()
        };
        rates[0] = self.b * (psi_c - psi);
        rates[1] = (phi - phi_t - co) / self.b;
        rates[2] = (drive - phi.abs() * psi_c / (self.efficiency * n)) / self.inertia;
        // The transmitter reads the duct flow; the loop's `n` is the rotor speed.
        PlantOutputs {
            speed: n,
            ..PlantOutputs::reading_first(s, rates, co)
        }
    }
    // The drive's torque drops at the trip: a step ends there.
    fn breakpoints(&self) -> Vec<f64> {
        vec![self.trip]
    }
}
