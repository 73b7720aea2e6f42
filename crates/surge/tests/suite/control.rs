//! The control loop against docs/model.md §4–6 and independent results.

use approx::assert_relative_eq;
use surge::SurgeError;
use surge::control::*;
use surge::ode::Dopri5Options;
use surge::sim::*;

fn mras(gamma: f64) -> Mras {
    Mras::new(gamma).unwrap()
}

#[test]
fn linear_pd_loop_rise_settling_and_steady_state_error() {
    // y = G_v u with a unit step in r, Kp = 10, Kd = 0.7: y = 10/(2.7 s + 11) r.
    // Simulate it with the library's valve (no saturation: limits far away) and compare with
    // the closed form y(t) = (10/11)(1 - exp(-11 t / 2.7)).
    let cfg = LoopConfig {
        reference: Reference::Constant(1.0),
        disturbance: Disturbance::Lag {
            target: 0.0,
            tau: 1.0,
        },
        d0: Some(0.0),
        valve: Valve {
            tau: 2.0,
            co_min: -1e6,
            co_max: 1e6,
            ..Valve::default()
        },
        start: StartPreset::Zero,
        t_end: 5.0,
        ..Default::default()
    };
    let pd = Pid::pd(10.0, 0.7).unwrap();
    let run = simulate_loop(&cfg, &pd).unwrap();
    let samples = run.sample(0.01).unwrap();
    for s in &samples {
        let exact = 10.0 / 11.0 * (1.0 - (-11.0 * s.t / 2.7).exp());
        assert!(
            (s.y - exact).abs() < 1e-7,
            "t = {}: {} vs {exact}",
            s.t,
            s.y
        );
    }
    let yf = 10.0 / 11.0;
    // Rise time 10–90 %: (2.7/11) ln 9 = 0.539 s; 2 % settling (2.7/11) ln 50 = 0.960 s.
    let t10 = samples.iter().find(|s| s.y >= 0.1 * yf).unwrap().t;
    let t90 = samples.iter().find(|s| s.y >= 0.9 * yf).unwrap().t;
    assert!(((t90 - t10) - 2.7 / 11.0 * 9f64.ln()).abs() < 0.02);
    assert_relative_eq!(2.7 / 11.0 * 9f64.ln(), 0.539, epsilon = 5e-4);
    let settle = run.metrics.settling_time.unwrap();
    assert!((settle - 2.7 / 11.0 * 50f64.ln()).abs() < 1e-3, "{settle}");
    assert_relative_eq!(2.7 / 11.0 * 50f64.ln(), 0.960, epsilon = 5e-4);
    assert!((1.0 - run.metrics.final_y - 1.0 / 11.0).abs() < 1e-6);
    // The ISE, integrated over the steps' dense output by the metrics (Boole's rule): with
    // e = r − y = a + b exp(−t/tau), a = 1/11, b = 10/11, tau = 2.7/11, over [0, T],
    // ∫e² = a² T + 2 a b tau (1 − exp(−T/tau)) + b² tau/2 (1 − exp(−2T/tau)).
    assert_eq!(run.last.r, 1.0);
    let (a, b, tau, t): (f64, f64, f64, f64) = (1.0 / 11.0, 10.0 / 11.0, 2.7 / 11.0, 5.0);
    let ise = a * a * t
        + 2.0 * a * b * tau * (1.0 - (-t / tau).exp())
        + b * b * tau / 2.0 * (1.0 - (-2.0 * t / tau).exp());
    assert!(
        (run.metrics.ise - ise).abs() < 1e-9 * ise,
        "{} vs {ise}",
        run.metrics.ise
    );
}

#[test]
fn d_0_6_from_rest_leaves_gains_unchanged_and_y_at_0_65() {
    let run = simulate_loop(&LoopConfig::paper(0.6), &mras(1.0)).unwrap();
    assert_eq!(run.metrics.final_k, [10.0, 10.0, 0.7]);
    assert_eq!(run.metrics.max_gain_change, 0.0);
    assert!((run.metrics.final_y - 0.65).abs() < 1e-9);
    assert_eq!(run.metrics.valve_saturated_fraction, 1.0);
    assert!(run.metrics.min_y >= 0.55);
}

/// The run's `k1, k2, k3` and `ym` are the controller's states of those names: the MRAS's
/// adapted gains and reference model (the same values as its named signals), nothing for a
/// fixed PD, whose gains are parameters.
#[test]
fn the_gain_and_reference_model_columns_are_the_controllers_named_states() {
    let cfg = LoopConfig::paper(0.35);
    let run = simulate_loop(&cfg, &mras(1.0)).unwrap();
    let t = run.last.t;
    let states = run.controller_states_at(t).unwrap();
    let named = |n: &str| states.iter().find(|(m, _)| m == n).unwrap().1;
    assert_eq!(
        [run.last.k1, run.last.k2, run.last.k3, run.last.ym],
        [named("k1"), named("k2"), named("k3"), named("ym")]
    );
    assert_eq!(run.metrics.final_k, [named("k1"), named("k2"), named("k3")]);
    assert!(run.metrics.max_gain_change > 0.0);
    let pd = simulate_loop(&cfg, &Pid::paper_pd()).unwrap();
    let s = pd.sample(0.5).unwrap();
    assert!(
        s.iter()
            .all(|p| [p.k1, p.k2, p.k3, p.ym].iter().all(|v| v.is_nan()))
    );
    assert!(pd.metrics.final_k.iter().all(|k| k.is_nan()));
    assert_eq!(pd.metrics.max_gain_change, 0.0);
}

#[test]
fn mras_d_0_35_reaches_0_55_for_gamma_at_least_1() {
    for gamma in [1.0, 2.0, 5.0, 10.0] {
        let run = simulate_loop(&LoopConfig::paper(0.35), &mras(gamma)).unwrap();
        assert!(
            (run.metrics.final_y - 0.55).abs() < 0.01,
            "gamma {gamma}: {}",
            run.metrics.final_y
        );
        assert_eq!(run.metrics.time_below_surge_line, 0.0);
    }
}

#[test]
fn gain_changes_smaller_for_d_0_45_than_0_35() {
    let a = simulate_loop(&LoopConfig::paper(0.35), &mras(1.0)).unwrap();
    let b = simulate_loop(&LoopConfig::paper(0.45), &mras(1.0)).unwrap();
    assert!(b.metrics.max_gain_change < a.metrics.max_gain_change);
    assert!((b.metrics.final_y - 0.55).abs() < 0.01);
}

#[test]
fn larger_gamma_converges_faster() {
    let errs: Vec<f64> = [0.5, 1.0, 2.0, 5.0]
        .iter()
        .map(|&g| {
            (simulate_loop(&LoopConfig::paper(0.35), &mras(g))
                .unwrap()
                .metrics
                .final_y
                - 0.55)
                .abs()
        })
        .collect();
    assert!(errs.windows(2).all(|w| w[1] < w[0]), "{errs:?}");
}

#[test]
fn pd_in_mras_form_equals_pd_in_kp_e_minus_kd_ydot_form() {
    // u = k1 r - k2 y - k3 y' with gamma = 0 and k = (Kp, Kp, Kd) is u = Kp e - Kd y'.
    for d in [0.35, 0.45, 0.6] {
        let cfg = LoopConfig::paper(d);
        let a = simulate_loop(&cfg, &mras(0.0)).unwrap();
        let b = simulate_loop(&cfg, &Pid::pd(10.0, 0.7).unwrap()).unwrap();
        let sa = a.sample(0.05).unwrap();
        let sb = b.sample(0.05).unwrap();
        for (x, y) in sa.iter().zip(&sb) {
            assert!(
                (x.y - y.y).abs() < 1e-8 && (x.u - y.u).abs() < 1e-6,
                "t {}",
                x.t
            );
        }
    }
}

#[test]
fn event_located_run_agrees_with_fine_fixed_step_rk4() {
    for (d, start) in [
        (0.35, StartPreset::Rest),
        (0.35, StartPreset::Zero),
        (0.45, StartPreset::Rest),
    ] {
        let base = LoopConfig {
            start,
            ..LoopConfig::paper(d)
        };
        let ev = simulate_loop(&base, &mras(1.0)).unwrap();
        let rk = simulate_loop(
            &LoopConfig {
                solver: Solver::Rk4 { h: 1e-4 },
                ..base.clone()
            },
            &mras(1.0),
        )
        .unwrap();
        let a = ev.sample(0.1).unwrap();
        let b = rk.sample(0.1).unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x.y - y.y).abs() < 1e-5,
                "D {d} t {}: {} vs {}",
                x.t,
                x.y,
                y.y
            );
            assert!((x.k1 - y.k1).abs() < 1e-5);
        }
        assert!(!ev.switches.is_empty());
        // Each switch is on the boundary to 1e-10.
        for sw in &ev.switches {
            let s = ev.sample(1e9).unwrap(); // only endpoints
            assert!(!s.is_empty());
            assert!(ev.segments.iter().any(|ls| ls.t1() == sw.t));
            let x = ev.sample_at(sw.t).unwrap().x;
            assert!(
                (x - 0.05).abs() < 1e-10 || (x - 0.25).abs() < 1e-10,
                "x = {x}"
            );
        }
    }
}

#[test]
fn tighter_tolerance_agrees() {
    let cfg = LoopConfig::paper(0.35);
    let a = simulate_loop(&cfg, &mras(1.0)).unwrap();
    let tight = LoopConfig {
        solver: Solver::Dopri5(Dopri5Options::tolerances(1e-12, 1e-14)),
        ..cfg
    };
    let b = simulate_loop(&tight, &mras(1.0)).unwrap();
    assert!((a.metrics.final_y - b.metrics.final_y).abs() < 1e-8);
    assert!((a.metrics.min_y - b.metrics.min_y).abs() < 1e-8);
    assert!((a.metrics.ise - b.metrics.ise).abs() < 1e-8);
}

#[test]
fn pid_every_anti_windup_variant_runs_and_none_dips_below_the_surge_line_from_rest() {
    // The paper's Fig. 15 claims the PID dips below 0.43 with D = 0.35. From the rest start
    // none of the variants does (recorded, not hidden: see the report's claim C18).
    let mut mins = Vec::new();
    for aw in [
        AntiWindup::None,
        AntiWindup::Clamp,
        AntiWindup::BackCalculation,
    ] {
        let pid = Pid {
            anti_windup: aw,
            ..Pid::pid(10.0, 24.0, 1.0).unwrap()
        };
        let run = simulate_loop(&LoopConfig::paper(0.35), &pid).unwrap();
        assert!((run.metrics.final_y - 0.55).abs() < 1e-3, "{aw:?}"); // integral action: no offset
        assert_eq!(run.metrics.time_below_surge_line, 0.0);
        mins.push(run.metrics.min_y);
    }
    assert!(mins.iter().all(|&m| m > 0.49 && m < 0.52), "{mins:?}");
}

#[test]
fn zero_start_begins_below_the_surge_line_and_time_below_matches_a_sampled_count() {
    let cfg = LoopConfig {
        start: StartPreset::Zero,
        ..LoopConfig::paper(0.35)
    };
    let line = paper_surge_line();
    let pid = Pid::pid(10.0, 24.0, 1.0).unwrap();
    for run_cfg in [&cfg] {
        let a = simulate_loop(run_cfg, &mras(1.0)).unwrap();
        let b = simulate_loop(run_cfg, &pid).unwrap();
        assert_eq!(a.metrics.min_y, 0.05);
        assert_eq!(a.metrics.min_y_time, 0.0);
        // Second method: count samples of a fine RK4 run on a 1e-4 grid.
        let rk = LoopConfig {
            solver: Solver::Rk4 { h: 1e-4 },
            t_end: 3.0,
            ..cfg.clone()
        };
        for (run, ctrl) in [
            (&a, AnyController::Mras(mras(1.0))),
            (&b, AnyController::Pid(pid)),
        ] {
            let r = simulate_loop(&rk, &ctrl).unwrap();
            let s = r.sample(1e-4).unwrap();
            let count = s.iter().filter(|p| p.y < line).count() as f64 * 1e-4;
            assert!(
                (run.metrics.time_below_surge_line - count).abs() < 1e-3,
                "{} vs {count}",
                run.metrics.time_below_surge_line
            );
        }
    }
}

#[test]
fn ziegler_nichols_from_paper_l_and_t() {
    let zn = ziegler_nichols(0.213, 1.79, 1.0).unwrap();
    assert_relative_eq!(zn.pid.kp, 1.2 * 1.79 / 0.213, epsilon = 1e-12);
    assert!((zn.pid.kp - 10.08).abs() < 0.005);
    assert_relative_eq!(zn.pid.kd, 0.5 * zn.pid.kp * 0.213, epsilon = 1e-12);
    assert!((zn.pid.kd - 1.07).abs() < 0.005);
    assert!((zn.pid.ki - 23.67).abs() < 0.01);
    assert_relative_eq!(zn.p.kp, 1.79 / 0.213, epsilon = 1e-12);
    assert_relative_eq!(zn.pi.ti.unwrap(), 0.213 / 0.3, epsilon = 1e-12);
}

#[test]
fn ziegler_nichols_degenerate_for_the_first_order_valve() {
    let rc = reaction_curve(&TransferFunction::parse("1/2,1").unwrap()).unwrap();
    assert_eq!(rc.l, 0.0);
    assert_relative_eq!(rc.t, 2.0, epsilon = 1e-6);
    assert_relative_eq!(rc.slope, 0.5, epsilon = 1e-9);
    let err = ziegler_nichols(rc.l, rc.t, rc.k).unwrap_err();
    assert!(matches!(err, SurgeError::DegenerateTuning { .. }));
    assert!(err.to_string().contains("L = 0"));
}

#[test]
fn reaction_curve_of_second_order_matches_analytic_inflection() {
    // 1/(s+1)^2: y = 1 - (1+t) e^-t, y' = t e^-t, steepest at t = 1 with slope 1/e, y(1) = 1 - 2/e.
    let rc = reaction_curve(&TransferFunction::parse("1/1,2,1").unwrap()).unwrap();
    let e = std::f64::consts::E;
    assert!((rc.t_inflection - 1.0).abs() < 2e-3);
    assert_relative_eq!(rc.slope, 1.0 / e, epsilon = 1e-6);
    let l_exact = 1.0 - (1.0 - 2.0 / e) * e; // t* - y*/m
    assert!((rc.l - l_exact).abs() < 1e-5, "{} vs {l_exact}", rc.l);
    assert!((rc.t - e).abs() < 1e-5);
    // From samples of the same response, with a dead time: same T, L shifted.
    let pts: Vec<(f64, f64)> = (0..=4000)
        .map(|i| {
            let t = i as f64 * 0.005;
            let s = (t - 0.3f64).max(0.0);
            (t, 1.0 - (1.0 + s) * (-s).exp())
        })
        .collect();
    let rs = reaction_curve_from_samples(&pts).unwrap();
    assert!((rs.l - (l_exact + 0.3)).abs() < 1e-3, "{}", rs.l);
    assert!((rs.t - e).abs() < 1e-3);
}

#[test]
fn averaging_eigenvalues_match_finite_differences_and_nalgebra() {
    for &(k1, k2, gamma, r) in &[
        (10.0, 10.0, 1.0, 0.55),
        (3.0, 1.0, 2.5, 1.0),
        (11.0, 10.0, 0.3, 0.55),
    ] {
        let a = averaging_analysis(k1, k2, gamma, r).unwrap();
        let h = 1e-6;
        for col in 0..2 {
            let (mut p, mut m) = ([k1, k2], [k1, k2]);
            p[col] += h;
            m[col] -= h;
            let fp = averaged_dynamics(p[0], p[1], gamma, r);
            let fm = averaged_dynamics(m[0], m[1], gamma, r);
            for row in 0..3 {
                assert!((a.jacobian[row][col] - (fp[row] - fm[row]) / (2.0 * h)).abs() < 1e-7);
            }
        }
        let j = nalgebra::Matrix3::from_fn(|i, k| a.jacobian[i][k]);
        let mut ev: Vec<f64> = j.complex_eigenvalues().iter().map(|c| c.re).collect();
        ev.sort_by(f64::total_cmp);
        let mut ours = a.eigenvalues.to_vec();
        ours.sort_by(f64::total_cmp);
        for (x, y) in ev.iter().zip(&ours) {
            assert!((x - y).abs() < 1e-9, "{ev:?} vs {ours:?}");
        }
        // The completed-square form of docs/model.md §6.
        let p1 = 1.0 + k2;
        let sq = -gamma * r * r * ((p1 - k1 / 2.0).powi(2) + 1.75 * k1 * k1) / p1.powi(3);
        assert_relative_eq!(a.eigenvalues[2], sq, max_relative = 1e-12);
        assert!(a.eigenvalues[2] < 0.0);
    }
    assert!(
        averaging_analysis(11.0, 10.0, 1.0, 0.55)
            .unwrap()
            .on_equilibrium_line
    );
    assert!(
        !averaging_analysis(10.0, 10.0, 1.0, 0.55)
            .unwrap()
            .on_equilibrium_line
    );
}

#[test]
fn bad_loop_input_is_a_named_error() {
    let bad_tau = LoopConfig {
        valve: Valve {
            tau: -1.0,
            ..Valve::default()
        },
        ..LoopConfig::paper(0.35)
    };
    let e = simulate_loop(&bad_tau, &mras(1.0)).unwrap_err();
    assert!(e.to_string().contains("tau_v"), "{e}");
    let bad_d = LoopConfig::paper(f64::NAN);
    assert!(
        simulate_loop(&bad_d, &mras(1.0))
            .unwrap_err()
            .to_string()
            .contains("disturbance.target")
    );
    assert!(Mras::new(-0.1).unwrap_err().to_string().contains("gamma"));
}

#[test]
fn singular_algebraic_loop_is_reported() {
    // k3 = -tau_v makes 1 + k3/tau_v = 0.
    let m = Mras {
        gamma: 0.0,
        k0: [10.0, 10.0, -2.0],
        ..Mras::new(0.0).unwrap()
    };
    let cfg = LoopConfig::paper(0.35);
    let e = simulate_loop(&cfg, &m).unwrap_err();
    assert!(
        matches!(
            e,
            SurgeError::SingularAlgebraicLoop { .. }
                | SurgeError::StepSizeUnderflow { .. }
                | SurgeError::NonFiniteState { .. }
        ),
        "{e:?}"
    );
}

#[test]
fn disturbance_profiles() {
    let ramp = Disturbance::Ramp {
        to: 0.35,
        t_start: 1.0,
        duration: 2.0,
    };
    assert_eq!(ramp.value(0.55, 0.5), (0.55, 0.0));
    let (d, dd) = ramp.value(0.55, 2.0);
    assert_relative_eq!(d, 0.45, epsilon = 1e-15);
    assert_relative_eq!(dd, -0.1, epsilon = 1e-15);
    let table = Disturbance::Table {
        points: vec![(0.0, 0.55), (1.0, 0.35), (5.0, 0.35)],
    };
    assert_relative_eq!(table.value(0.0, 0.25).0, 0.5, epsilon = 1e-15);
    let bad = Disturbance::Table {
        points: vec![(1.0, 0.5), (0.5, 0.4)],
    };
    assert!(bad.validate().is_err());
    // A loop under a ramp runs and its valve switches are located.
    let cfg = LoopConfig {
        disturbance: ramp,
        ..LoopConfig::paper(0.35)
    };
    let run = simulate_loop(&cfg, &mras(1.0)).unwrap();
    assert!((run.metrics.final_y - 0.55).abs() < 0.02);
}

#[test]
fn back_calculation_on_the_valve_output_lets_the_flow_fall_back_below_the_line() {
    // Zero start, D = 0.35, the paper's PID: once y has risen through the surge line, tracking
    // the valve's output (co − x) lets it fall back to about 0.389 near t = 2.7; tracking the
    // clamped command, clamping or no anti-windup keep it at or above the line (the lowest y
    // from the crossing on is the line itself, where y crossed it).
    let cfg = LoopConfig {
        start: StartPreset::Zero,
        ..LoopConfig::paper(0.35)
    };
    let run = |aw: AntiWindup| {
        let pid = Pid {
            anti_windup: aw,
            ..Pid::pid(10.0, 24.0, 1.0).unwrap()
        };
        simulate_loop(&cfg, &pid).unwrap().metrics
    };
    let m = run(AntiWindup::BackCalculationValve);
    let (y, t) = (
        m.min_y_after_line.unwrap(),
        m.min_y_after_line_time.unwrap(),
    );
    assert!(
        (y - 0.389).abs() < 3e-3 && (t - 2.7).abs() < 0.1,
        "{y} at {t}"
    );
    for aw in [
        AntiWindup::None,
        AntiWindup::Clamp,
        AntiWindup::BackCalculation,
    ] {
        let m = run(aw);
        assert!(
            m.min_y_after_line.unwrap() >= m.surge_line,
            "{aw:?}: {:?}",
            m.min_y_after_line
        );
    }
    assert_eq!(
        AntiWindup::parse("backcalc_valve"),
        Some(AntiWindup::BackCalculationValve)
    );
}

#[test]
fn a_transfer_function_with_an_empty_coefficient_is_refused() {
    use surge::control::TransferFunction;
    for bad in ["1/2,,1", "1/,2,1", "1,/2,1", "1/2,1,"] {
        let e = TransferFunction::parse(bad).unwrap_err().to_string();
        assert!(e.contains("empty"), "{bad}: {e}");
    }
    // the documented forms still read
    for good in ["1/2,1", "1/2 1", "(1)/(2, 1)"] {
        let g = TransferFunction::parse(good).unwrap();
        assert_eq!(g.den, vec![2.0, 1.0], "{good}");
    }
}

#[test]
fn the_mras_brings_its_reference_model_through_any_wrapper() {
    // The reference model is the MRAS's: `ym` is its first state, directly, inside
    // `AnyController` (what scenarios, sweeps and Python run) and inside a user's `Arc`; a
    // PD carries none. A fixed step must resolve the model's 1/omega_n = 0.2 whoever wraps it.
    let cfg = LoopConfig::paper(0.35);
    let m = Mras::new(1.0).unwrap();
    let direct = simulate_loop(&cfg, &m).unwrap();
    for k in [
        AnyController::Mras(m),
        AnyController::User(UserController(std::sync::Arc::new(m))),
    ] {
        let run = simulate_loop(&cfg, &k).unwrap();
        assert!(run.last.ym.is_finite());
        assert_eq!(run.last.ym, direct.last.ym);
        let ym = run.signal("ym", 0.5).unwrap();
        let own = run.signal("controller.ym", 0.5).unwrap();
        assert_eq!(ym, own);
        let rk4 = LoopConfig {
            solver: Solver::Rk4 { h: 0.15 },
            ..cfg.clone()
        };
        let e = simulate_loop(&rk4, &k).unwrap_err().to_string();
        assert!(e.contains("1/omega_n"), "{e}");
    }
    let pd = simulate_loop(&cfg, &AnyController::Pid(Pid::paper_pd())).unwrap();
    assert!(pd.last.ym.is_nan());
}

/// The paper's lag and ramp written as profiles of one's own, with the crate's arithmetic.
#[derive(Debug)]
enum MyProfile {
    Lag {
        target: f64,
        tau: f64,
    },
    Ramp {
        to: f64,
        t_start: f64,
        duration: f64,
    },
    Swing,
}

impl TimeProfile for MyProfile {
    fn value(&self, v0: f64, t: f64) -> (f64, f64) {
        match *self {
            MyProfile::Lag { target, tau } => {
                let inv = 1.0 / tau;
                let d = target + (v0 - target) * (-t * inv).exp();
                (d, (target - d) * inv)
            }
            MyProfile::Ramp {
                to,
                t_start,
                duration,
            } => {
                if t < t_start {
                    (v0, 0.0)
                } else if t < t_start + duration {
                    let slope = (to - v0) / duration;
                    (v0 + slope * (t - t_start), slope)
                } else {
                    (to, 0.0)
                }
            }
            // Leaves the paper's flow range (0.8) at t = π/2.
            MyProfile::Swing => (0.45 + 0.5 * t.sin(), 0.5 * t.cos()),
        }
    }
    fn breakpoints(&self) -> Vec<f64> {
        match *self {
            MyProfile::Ramp {
                t_start, duration, ..
            } => vec![t_start, t_start + duration],
            _ => vec![],
        }
    }
}

fn user(p: MyProfile) -> Disturbance {
    Disturbance::Custom(UserProfile(std::sync::Arc::new(p)))
}

#[test]
fn the_lean_loop_integrates_the_same_bits_as_the_loops_own_rates() {
    // The built-in lag runs the lean loop the driver hands the stepper (its values at hand); the
    // same lag as a user's profile runs the loop's own rates, which read it per evaluation. Both
    // are the same arithmetic: a final-state RK4 run (one jump) and a DOPRI5 run (step by step) end in the
    // same bits.
    let k = Mras::new(5.0).unwrap();
    for solver in [
        Solver::Rk4 { h: 1e-3 },
        Solver::Dopri5(Dopri5Options::tolerances(1e-6, 1e-9)),
    ] {
        let lean = LoopConfig {
            solver,
            ..LoopConfig::paper(0.35)
        };
        let own = LoopConfig {
            disturbance: user(MyProfile::Lag {
                target: 0.35,
                tau: 1.0,
            }),
            ..lean.clone()
        };
        let (a, b) = (
            simulate_loop_final(&lean, &k).unwrap(),
            simulate_loop_final(&own, &k).unwrap(),
        );
        assert_eq!(a.sample.y.to_bits(), b.sample.y.to_bits(), "{solver:?}");
        assert_eq!(a.controller_states, b.controller_states, "{solver:?}");
        assert_eq!(a.stats, b.stats, "{solver:?}");
    }
}

#[test]
fn a_profile_of_ones_own_drives_the_loop_as_the_crates_own_does() {
    // The lag as a user's profile: the same run to the last bit as the built-in lag.
    let k = Mras::new(5.0).unwrap();
    let built_in = simulate_loop(&LoopConfig::paper(0.35), &k).unwrap();
    let cfg = LoopConfig {
        disturbance: user(MyProfile::Lag {
            target: 0.35,
            tau: 1.0,
        }),
        ..LoopConfig::paper(0.35)
    };
    let mine = simulate_loop(&cfg, &k).unwrap();
    assert_eq!(mine.metrics, built_in.metrics);
    assert_eq!(mine.stats, built_in.stats);
    // A ramp with breakpoints, as the speed of the coupled plant: the integrator stops at them,
    // so the run is the built-in ramp's, bit for bit.
    let ramp = |speed: Disturbance| LoopConfig {
        plant: SharedPlant::from(CoupledPlant {
            speed: Some(speed),
            ..CoupledPlant::default()
        }),
        t_end: 30.0,
        ..LoopConfig::paper(0.35)
    };
    let a = simulate_loop(
        &ramp(Disturbance::Ramp {
            to: 0.8,
            t_start: 5.0,
            duration: 5.0,
        }),
        &k,
    )
    .unwrap();
    let b = simulate_loop(
        &ramp(user(MyProfile::Ramp {
            to: 0.8,
            t_start: 5.0,
            duration: 5.0,
        })),
        &k,
    )
    .unwrap();
    assert_eq!(a.metrics, b.metrics);
    assert_eq!(a.sample_at(7.5).unwrap().n, b.sample_at(7.5).unwrap().n);
    assert!((b.sample_at(7.5).unwrap().n - 0.9).abs() < 1e-12);
    // A profile that leaves the compressor's flow range is refused before the run, naming the
    // first time it is seen out of it: 0.45 + 0.5 sin t passes 0.8 at t = 0.7754, first seen at
    // 0.78 on the run's grid of 1,001 points over 10.
    let out = LoopConfig {
        disturbance: user(MyProfile::Swing),
        t_end: 10.0,
        ..LoopConfig::paper(0.35)
    };
    let e = simulate_loop(&out, &k).unwrap_err().to_string();
    assert!(e.contains("disturbance(t = 0.78)"), "{e}");
    // A speed of one's own that reaches zero is refused, naming the time.
    let stop = ramp(user(MyProfile::Ramp {
        to: 0.0,
        t_start: 5.0,
        duration: 5.0,
    }));
    let e = simulate_loop(&stop, &k).unwrap_err().to_string();
    assert!(e.contains("speed(t = 10"), "{e}");
}

/// A reference of one's own: steps, or a NaN after t = 2.
#[derive(Debug)]
struct MyReference {
    nan: bool,
}

impl TimeProfile for MyReference {
    fn value(&self, v0: f64, t: f64) -> (f64, f64) {
        assert!(v0.is_nan(), "a reference has no start value");
        match (self.nan, t < 5.0) {
            (true, _) if t > 2.0 => (f64::NAN, 0.0),
            (_, true) => (0.55, 0.0),
            _ => (0.6, 0.0),
        }
    }
    fn breakpoints(&self) -> Vec<f64> {
        vec![5.0]
    }
}

#[test]
fn a_reference_of_ones_own_drives_the_loop_as_the_crates_steps_do() {
    let k = Mras::new(5.0).unwrap();
    let steps = LoopConfig {
        reference: Reference::Steps {
            initial: 0.55,
            steps: vec![(5.0, 0.6)],
        },
        ..LoopConfig::paper(0.35)
    };
    let mine = LoopConfig {
        reference: Reference::Custom(UserProfile(std::sync::Arc::new(MyReference { nan: false }))),
        ..steps.clone()
    };
    let (a, b) = (
        simulate_loop(&steps, &k).unwrap(),
        simulate_loop(&mine, &k).unwrap(),
    );
    assert_eq!(a.metrics, b.metrics);
    assert_eq!(a.stats, b.stats);
    assert_eq!(b.sample_at(6.0).unwrap().r, 0.6);
    // Not finite somewhere in the run: refused before it, naming the first time seen
    // (2.01 on the grid of 1,001 points over the run's 30).
    let bad = LoopConfig {
        reference: Reference::Custom(UserProfile(std::sync::Arc::new(MyReference { nan: true }))),
        ..steps
    };
    let e = simulate_loop(&bad, &k).unwrap_err().to_string();
    assert!(e.contains("reference(t = 2.01)"), "{e}");
}
