use surge::control::*;
use surge::sim::*;
fn main() {
    let coupled = |m: Measurement| LoopConfig {
        plant: Plant::Coupled(CoupledPlant {
            measure: m,
            ..Default::default()
        }),
        t_end: 80.0,
        ..LoopConfig::paper(0.35)
    };
    let none = Pid::pd(0.0, 0.0).unwrap();
    for (name, c) in [
        ("none", AnyController::Pid(none)),
        ("pd", AnyController::Pid(Pid::pd(10.0, 0.7).unwrap())),
        ("mras5", AnyController::Mras(Mras::new(5.0).unwrap())),
        ("mras1", AnyController::Mras(Mras::new(1.0).unwrap())),
    ] {
        for m in [Measurement::Outflow, Measurement::Duct] {
            match simulate_loop(&coupled(m), &c) {
                Ok(r) => println!("{name} {m:?}: final_y {:.5} min_phi {:.5} amp {:.5} period {:?} surge {} rev {} k {:?} co {:.4} evals {}", r.metrics.final_y, r.metrics.min_phi, r.metrics.phi_oscillation_amplitude, r.metrics.phi_oscillation_period, r.metrics.surge_detected, r.metrics.flow_reversal, r.metrics.final_k, r.last.co, r.stats.rhs_evals),
                Err(e) => println!("{name} {m:?}: error {e}"),
            }
        }
    }
}
