//! Bring your own parts into the loop: a characteristic of your own in the coupled compressor,
//! a whole plant of your own behind `LoopPlant`, and one with a third state, its rotor speed,
//! that trips. Each is checked against the crate's own.
//!
//! `cargo run -p surge --example custom_plant`

use std::sync::Arc;
use surge::control::{AnyController, Disturbance, Mras};
use surge::map::SpeedFamily;
use surge::model::{Characteristic, CompressorTorque, Cubic, Drive, FanLaw, Greitzer, Shaft};
use surge::sim::{
    CoupledPlant, LoopBuilder, LoopConfig, LoopPlant, Measurement, Plant, simulate_loop,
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

impl LoopPlant for MyGreitzer {
    // No `rest`: the default solves these rates for zero (surge::sim::rest_of_rates).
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

    // 2. A whole plant of your own, against the crate's coupled plant (same equations), each
    //    put in the loop by the builder (the paper's other parts, checked once).
    let duct = CoupledPlant {
        measure: Measurement::Duct,
        ..Default::default()
    };
    let mine = Plant::custom(MyGreitzer {
        c: Cubic::default(),
        b: 0.8,
    });
    let mras = Mras::new(1.0)?;
    let run = |plant: Plant| LoopBuilder::new(plant).controller(mras).build()?.simulate();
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
    let mine = MyShaftPlant::new(Cubic::default(), 0.8, 50.0, 0.8, 5.0, d0);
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
    let run = |plant: Plant| {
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
    let b = run(Plant::custom(mine))?;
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
/// the rest steady until it trips.
#[derive(Debug)]
struct MyShaftPlant {
    c: Cubic,
    b: f64,
    inertia: f64,
    efficiency: f64,
    trip: f64,
    /// The throttle's opening and the drive's torque, both set at rest.
    g: f64,
    drive: f64,
    rest: [f64; 2],
}

impl MyShaftPlant {
    fn new(c: Cubic, b: f64, inertia: f64, efficiency: f64, trip: f64, d0: f64) -> Self {
        // At rest phi = g sqrt(psi_c(phi)) + co, co = 0.05 (the valve's minimum), by bisection.
        let g = d0 / c.psi_c(d0).sqrt();
        let f = |phi: f64| phi - g * c.psi_c(phi).max(0.0).sqrt() - 0.05;
        let (mut lo, mut hi) = (d0, 2.0);
        for _ in 0..200 {
            let m = 0.5 * (lo + hi);
            if f(m) > 0.0 { hi = m } else { lo = m }
        }
        let phi = 0.5 * (lo + hi);
        let psi = c.psi_c(phi);
        MyShaftPlant {
            c,
            b,
            inertia,
            efficiency,
            trip,
            g,
            drive: phi * psi / efficiency,
            rest: [phi, psi],
        }
    }
    fn psi_c(&self, phi: f64, n: f64) -> f64 {
        n * n * self.c.psi_c(phi / n)
    }
}

impl LoopPlant for MyShaftPlant {
    fn rest(&self, _d0: f64, _valve: &surge::control::Valve) -> surge::Result<[f64; 2]> {
        Ok(self.rest)
    }
    fn rates(&self, t: f64, s: [f64; 2], d: f64, co: f64) -> [f64; 2] {
        let mut r = [0.0; 3];
        self.rates_all(t, &[s[0], s[1], 1.0], d, co, &mut r);
        [r[0], r[1]]
    }
    fn extra_states(&self) -> usize {
        1
    }
    fn extra_rest(&self, _d0: f64, _rest: [f64; 2], extra: &mut [f64]) -> surge::Result<()> {
        extra[0] = 1.0;
        Ok(())
    }
    fn rates_all(&self, t: f64, s: &[f64], _d: f64, co: f64, rates: &mut [f64]) {
        let (phi, psi, n) = (s[0], s[1], s[2]);
        let psi_c = self.psi_c(phi, n);
        let phi_t = self.g * psi.max(0.0).sqrt();
        let drive = if t >= self.trip { 0.0 } else { self.drive };
        rates[0] = self.b * (psi_c - psi);
        rates[1] = (phi - phi_t - co) / self.b;
        rates[2] = (drive - phi.abs() * psi_c / (self.efficiency * n)) / self.inertia;
    }
    fn speed(&self, s: &[f64]) -> Option<f64> {
        Some(s[2])
    }
    // The drive's torque drops at the trip: a step ends there.
    fn breakpoints(&self) -> Vec<f64> {
        vec![self.trip]
    }
}
