use surge::analysis::*;
use surge::control::*;
use surge::model::*;
use surge::sim::*;
fn main() {
    for n in [0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2] {
        let m = Greitzer::new(scaled_characteristic(&Cubic::default(), n), 0.8 * n, 1.0).unwrap();
        println!("N={n}: {:?}", surge_point(&m).map(|s| s.phi));
    }
    let ramp = Disturbance::Ramp {
        to: 0.8,
        t_start: 5.0,
        duration: 5.0,
    };
    for d in [0.35, 0.45] {
        let mk = |speed: Option<Disturbance>| LoopConfig {
            plant: SharedPlant::from(CoupledPlant {
                speed,
                ..CoupledPlant::default()
            }),
            disturbance: Disturbance::Lag {
                target: d,
                tau: 1.0,
            },
            t_end: 60.0,
            ..LoopConfig::default()
        };
        for (name, c) in [
            ("none", AnyController::Pid(Pid::pd(0.0, 0.0).unwrap())),
            ("pd", AnyController::Pid(Pid::pd(10.0, 0.7).unwrap())),
            ("mras", AnyController::Mras(Mras::new(5.0).unwrap())),
        ] {
            for sp in [None, Some(ramp.clone())] {
                let r = simulate_loop(&mk(sp.clone()), &c).unwrap();
                println!(
                    "D={d} {name} ramp={} min_phi {:.4} amp {:.4} surge {} final co {:.4} y {:.4} phi {:.4} k {:?}",
                    sp.is_some(),
                    r.metrics.min_phi,
                    r.metrics.phi_oscillation_amplitude,
                    r.metrics.surge_detected,
                    r.last.co,
                    r.last.y,
                    r.last.phi,
                    r.metrics.final_k
                );
            }
        }
    }
}
