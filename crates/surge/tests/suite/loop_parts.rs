//! A sensor and a valve actuator of your own in the loop, through the `Sensor` and `Actuator`
//! traits: the identity parts change nothing, a biased transmitter moves the true flow to where
//! the algebra says, and a sticky valve holds still inside its deadband. An observer of your own
//! watching a run step by step.

use std::sync::Arc;
use surge::SurgeError;
use surge::control::*;
use surge::sim::*;

fn transmitter(gain: f64, offset: f64) -> Option<UserSensor> {
    Some(UserSensor(Arc::new(
        Transmitter::new(gain, offset).unwrap(),
    )))
}

/// The coupled plant measured in the duct at d = 0.45 (above the surge point), with a PI that
/// settles it.
fn duct_case() -> (LoopConfig, Pid) {
    let cfg = LoopConfig {
        plant: SharedPlant::from(CoupledPlant {
            measure: Measurement::Duct,
            ..Default::default()
        }),
        t_end: 80.0,
        ..LoopConfig::paper(0.45)
    };
    (cfg, Pid::pid(0.5, 0.5, 0.0).unwrap())
}

#[test]
fn an_exact_transmitter_changes_nothing() {
    let cfg = LoopConfig::paper(0.35);
    let mras = Mras::new(1.0).unwrap();
    let a = simulate_loop(&cfg, &mras).unwrap();
    let with = LoopConfig {
        sensor: transmitter(1.0, 0.0),
        ..cfg
    };
    let b = simulate_loop(&with, &mras).unwrap();
    assert_eq!(a.stats, b.stats);
    for (p, q) in a.sample(0.1).unwrap().iter().zip(&b.sample(0.1).unwrap()) {
        assert_eq!((p.y, p.u, p.k3), (q.y, q.u, q.k3));
    }
}

#[test]
fn a_biased_transmitter_moves_the_true_flow_to_where_the_reading_is_r() {
    // With integral action the reading settles at r = 0.55, so the true flow settles at
    // (r − offset)/gain: 0.55/1.05 for a span error of +5 %, 0.53 for a zero error of +0.02.
    for (base, pid) in [
        (
            LoopConfig {
                t_end: 60.0,
                ..LoopConfig::paper(0.35)
            },
            Pid::paper_pid(),
        ),
        duct_case(),
    ] {
        for (gain, offset) in [(1.05, 0.0), (1.0, 0.02)] {
            let cfg = LoopConfig {
                sensor: transmitter(gain, offset),
                ..base.clone()
            };
            let run = simulate_loop(&cfg, &pid).unwrap();
            let want = (0.55 - offset) / gain;
            assert!(
                (run.metrics.final_y - want).abs() < 1e-5,
                "{:?} gain {gain} offset {offset}: final y {} vs {want}",
                base.plant,
                run.metrics.final_y
            );
        }
    }
}

#[test]
fn the_crates_valve_behind_the_actuator_trait_is_the_crates_valve() {
    let cfg = LoopConfig {
        valve: Valve {
            tau: 0.5,
            co_min: 0.0,
            co_max: 1.0,
            capacity: Some(0.5),
            open_time: Some(2.0),
            close_time: Some(60.0),
            ..Valve::default()
        },
        ..duct_case().0
    };
    let pid = duct_case().1;
    let a = simulate_loop(&cfg, &pid).unwrap();
    let with = LoopConfig {
        actuator: Some(UserActuator(Arc::new(cfg.valve))),
        ..cfg
    };
    let b = simulate_loop(&with, &pid).unwrap();
    assert_eq!(a.stats, b.stats);
    for (p, q) in a.sample(0.1).unwrap().iter().zip(&b.sample(0.1).unwrap()) {
        assert_eq!((p.y, p.x, p.co), (q.y, q.x, q.co));
    }
}

/// A valve that does not move while the command is within `band` of its position.
#[derive(Debug)]
struct Sticky {
    valve: Valve,
    band: f64,
}

impl Actuator for Sticky {
    fn rate(&self, _t: f64, x: f64, u: f64) -> f64 {
        if (u - x).abs() < self.band {
            0.0
        } else {
            (u - x) / self.valve.tau
        }
    }
    fn flow(&self, x: f64, psi: f64) -> f64 {
        self.valve.flow(x, psi)
    }
}

#[test]
fn a_sticky_valve_holds_still_inside_its_deadband_and_the_loop_still_settles_near_r() {
    let band = 0.01;
    let (cfg, pid) = duct_case();
    let cfg = LoopConfig {
        solver: Solver::Rk4 { h: 1e-3 },
        ..cfg
    };
    let sticky = LoopConfig {
        actuator: Some(UserActuator(Arc::new(Sticky {
            valve: cfg.valve,
            band,
        }))),
        ..cfg.clone()
    };
    let run = simulate_loop(&sticky, &pid).unwrap();
    let s = run.sample(1e-3).unwrap();
    let mut held = 0;
    for w in s.windows(2) {
        if (w[0].u - w[0].x).abs() < 0.9 * band && (w[1].u - w[1].x).abs() < 0.9 * band {
            assert_eq!(
                w[0].x, w[1].x,
                "moved inside the deadband at t = {}",
                w[0].t
            );
            held += 1;
        }
    }
    assert!(
        held > 1000,
        "the deadband was never tested ({held} samples)"
    );
    // It ends within the deadband's worth of flow of where the free valve ends.
    let free = simulate_loop(&cfg, &pid).unwrap();
    assert!((run.metrics.final_y - free.metrics.final_y).abs() < band);
}

#[test]
fn a_valve_of_your_own_on_the_papers_loop_is_a_named_error() {
    let cfg = LoopConfig {
        actuator: Some(UserActuator(Arc::new(Valve::default()))),
        ..LoopConfig::paper(0.35)
    };
    match simulate_loop(&cfg, &Pid::paper_pd()) {
        Err(SurgeError::InvalidData { name, reason }) => {
            assert_eq!(name, "actuator");
            assert!(reason.contains("measure = duct"), "{reason}");
        }
        other => panic!("expected a named error, got {other:?}"),
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 12, ..Default::default() })]

    /// Any span error from −3 % to +10 % and zero error from −0.01 to +0.02 (so that the true
    /// flow asked for, at most 0.56/0.97 = 0.577, stays within the valve's reach, d + co ≤ 0.6):
    /// with integral action the reading settles at r, the true flow at (r − offset)/gain, and the
    /// sensor's slope keeps the algebraic loop exact (the paper's PID, its derivative term on the
    /// reading solved in the loop).
    #[test]
    fn any_transmitter_error_moves_the_true_flow_to_r_minus_offset_over_gain(
        gain in 0.97f64..1.1, offset in -0.01f64..0.02
    ) {
        let cfg = LoopConfig {
            t_end: 60.0,
            sensor: transmitter(gain, offset),
            ..LoopConfig::paper(0.35)
        };
        let run = simulate_loop(&cfg, &Pid::paper_pid()).unwrap();
        let want = (0.55 - offset) / gain;
        proptest::prop_assert!((run.metrics.final_y - want).abs() < 1e-5, "{} vs {want}", run.metrics.final_y);
    }
}

#[test]
fn a_step_observer_sees_every_step_in_order_and_can_stop_the_run() {
    use surge::sim::{StepObserver, StepView, simulate_loop_observed};
    /// Stops the run at t = 5 with an error of its own; checks the steps join up.
    struct StopAt5 {
        t: f64,
        steps: usize,
    }
    impl StepObserver for StopAt5 {
        fn step(&mut self, step: &StepView) -> surge::Result<()> {
            let (seg, end) = (step.segment(), step.end());
            assert_eq!(seg.t0(), self.t, "steps out of order");
            assert_eq!(end.t, seg.t1());
            // The view reads the signals anywhere on the step as the run does.
            let mid = 0.5 * (seg.t0() + seg.t1());
            assert!(step.from() <= seg.t0());
            assert_eq!(step.at(mid).t, mid);
            self.t = seg.t1();
            self.steps += 1;
            if self.t > 5.0 {
                return Err(surge::SurgeError::InvalidData {
                    name: "observer".into(),
                    reason: "stopped at t = 5".into(),
                });
            }
            Ok(())
        }
    }
    let cfg = surge::sim::LoopConfig::paper(0.35);
    let mut stop = StopAt5 { t: 0.0, steps: 0 };
    let err = simulate_loop_observed(&cfg, &surge::control::Pid::paper_pd(), &mut [&mut stop])
        .unwrap_err();
    assert!(err.to_string().contains("stopped at t = 5"), "{err}");
    assert!(stop.t > 5.0 && stop.t < 30.0 && stop.steps > 1);
}

#[test]
fn a_controllers_states_are_signals_by_name_and_the_pids_integral_is_the_error_integrated() {
    // The paper's PID, no anti-windup: its state `integral` is ∫(r − y) dt, here against the
    // trapezoidal rule over the measured flow on a fine grid.
    let run = LoopBuilder::new(PaperPlant)
        .t_end(10.0)
        .controller(Pid::paper_pid())
        .build()
        .unwrap()
        .simulate()
        .unwrap();
    assert!(
        run.signal_names()
            .contains(&"controller.integral".to_string())
    );
    let dt = 1e-3;
    let y = run.signal("y", dt).unwrap();
    let r = run.signal("r", dt).unwrap();
    let e: Vec<f64> = r.iter().zip(&y).map(|(r, y)| r - y).collect();
    let trapezoid: f64 = e.windows(2).map(|w| 0.5 * (w[0] + w[1]) * dt).sum();
    let integral = run.signal("controller.integral", 10.0).unwrap();
    assert_eq!(integral[0], 0.0);
    assert!(
        (integral[1] - trapezoid).abs() < 1e-6,
        "{} against {trapezoid}",
        integral[1]
    );
    // The MRAS's adapted gains are its states k1..k3, the loop's k1..k3 signals.
    let mras = LoopBuilder::new(PaperPlant)
        .controller(Mras::new(1.0).unwrap())
        .build()
        .unwrap()
        .simulate()
        .unwrap();
    assert_eq!(
        mras.signal("controller.k2", 1.0).unwrap(),
        mras.signal("k2", 1.0).unwrap()
    );
}
