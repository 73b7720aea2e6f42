//! Property tests over the valid parameter space (proptest).

use proptest::prelude::*;
use surge::analysis::*;
use surge::control::*;
use surge::model::{Characteristic, Cubic, Greitzer};
use surge::ode::OdeSystem;
use surge::sim::*;

fn cubic() -> impl Strategy<Value = Cubic> {
    (0.2f64..0.5, 0.05f64..0.3, 0.15f64..0.35).prop_map(|(a, h, w)| Cubic { psi_c0: a, h, w })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn equilibria_satisfy_the_model_equations(c in cubic(), frac in 0.01f64..0.99) {
        // The valid space: a characteristic that stays positive on the flow range.
        prop_assume!(c.psi_c(0.8) > 0.05);
        let g_max = 0.8 / c.psi_c(0.8).sqrt();
        let g = g_max * frac;
        for e in equilibria(&c, g, PHI_RANGE).unwrap() {
            prop_assert!((e.psi - c.psi_c(e.phi)).abs() <= 1e-12 * e.psi.abs().max(1e-3));
            prop_assert!((e.phi - g * e.psi.sqrt()).abs() <= 1e-12 * e.phi.abs().max(1e-3));
        }
    }

    #[test]
    fn jacobian_matches_finite_differences(c in cubic(), b in 0.2f64..3.0, g in 0.1f64..1.5, phi in -0.2f64..0.9, psi in 0.05f64..1.2) {
        let m = Greitzer::new(c, b, g).unwrap();
        let j = jacobian(&m, phi, psi);
        let h = 1e-6;
        for col in 0..2 {
            let (mut yp, mut ym) = ([phi, psi], [phi, psi]);
            yp[col] += h;
            ym[col] -= h;
            let (mut fp, mut fm) = ([0.0; 2], [0.0; 2]);
            m.rhs(0.0, &yp, &mut fp);
            m.rhs(0.0, &ym, &mut fm);
            for row in 0..2 {
                let fd = (fp[row] - fm[row]) / (2.0 * h);
                prop_assert!((j[row][col] - fd).abs() <= 1e-6 * (1.0 + fd.abs()), "J[{}][{}] = {} vs {}", row, col, j[row][col], fd);
            }
        }
    }

    #[test]
    fn every_loop_run_is_finite_or_a_typed_error(
        d in -0.5f64..1.5, gamma in 0.0f64..50.0, tau_v in 0.1f64..10.0, zero in any::<bool>(), coupled in any::<bool>(), ts in prop_oneof![Just(0.0), 0.01f64..0.5],
    ) {
        let cfg = LoopConfig {
            valve: Valve { tau: tau_v, ..Valve::default() },
            start: if zero { StartPreset::Zero } else { StartPreset::Rest },
            plant: if coupled { SharedPlant::from(CoupledPlant::default()) } else { SharedPlant::paper() },
            t_end: 10.0,
            sample_time: ts,
            ..LoopConfig::paper(d)
        };
        let m = Mras::new(gamma).unwrap();
        match simulate_loop(&cfg, &m) {
            Ok(run) => {
                for s in run.sample(0.05).unwrap() {
                    prop_assert!([s.t, s.d, s.x, s.co, s.y, s.ym, s.u, s.k1, s.k2, s.k3, s.phi, s.psi].iter().all(|v| v.is_finite()));
                }
                let mm = run.metrics;
                prop_assert!(mm.final_y.is_finite() && mm.min_y.is_finite() && mm.ise.is_finite());
            }
            Err(e) => {
                // A typed error with a message, never a panic.
                prop_assert!(!e.to_string().is_empty());
            }
        }
    }

    #[test]
    fn located_switches_lie_on_the_valve_limits(d in 0.2f64..0.7, gamma in 0.0f64..10.0, zero in any::<bool>()) {
        let cfg = LoopConfig { start: if zero { StartPreset::Zero } else { StartPreset::Rest }, ..LoopConfig::paper(d) };
        let run = simulate_loop(&cfg, &Mras::new(gamma).unwrap()).unwrap();
        for sw in &run.switches {
            prop_assert!(run.segments.iter().any(|ls| ls.t1() == sw.t));
            let x = run.sample_at(sw.t).unwrap().x;
            prop_assert!((x - 0.05).abs() < 1e-10 || (x - 0.25).abs() < 1e-10, "x = {} at t = {}", x, sw.t);
        }
    }

    #[test]
    fn output_sampling_does_not_change_results(d in 0.3f64..0.6, gamma in 0.0f64..10.0) {
        let cfg = LoopConfig::paper(d);
        let m = Mras::new(gamma).unwrap();
        let a = simulate_loop(&cfg, &m).unwrap();
        let b = simulate_loop(&cfg, &m).unwrap();
        prop_assert_eq!(a.metrics, b.metrics);
        let coarse = a.sample(0.1).unwrap();
        let fine = b.sample(0.05).unwrap();
        for (i, s) in coarse.iter().enumerate() {
            let f = &fine[2 * i];
            prop_assert_eq!(s.y.to_bits(), f.y.to_bits());
            prop_assert_eq!(s.k1.to_bits(), f.k1.to_bits());
        }
    }
}

#[test]
fn stability_map_is_bit_identical_on_1_and_2_threads() {
    let m = Greitzer::new(Cubic::default(), 0.8, 1.0).unwrap();
    let run = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| stability_map(&m, 0.001, 0.799, 50_000).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.real_part.to_bits(), y.real_part.to_bits());
        assert_eq!(x.discriminant.to_bits(), y.discriminant.to_bits());
    }
}
