//! Plants as parts of the one loop. The 3-state model (`MooreGreitzer3Plant`) against a loop
//! written out by hand (the plant, the valve and the controller in one right-hand side, the valve's mode read off its state, plain DOPRI5): the stall loop the crate
//! ran before the plant became a part; what the one loop adds to it (a transmitter, scans,
//! faults, trajectories); a user's plant's default rest point against the coupled plant's.

use surge::analysis::EndState;
use surge::control::{AnyController, Controller, LoopStart, Mras, Pid, Signals, ValveMode};
use surge::model::{Characteristic, Cubic, MooreGreitzer3};
use surge::ode::{Dopri5Options, Integrator, OdeSystem, find_root};
use surge::sim::{Measurement, StallLoop, run_stall_loop, simulate_loop, stall_loop_result};

const PHI: usize = 0;
const PSI: usize = 1;
const J: usize = 2;
const X: usize = 3;
const C0: usize = 4;
const SLOTS: usize = 8;
const STALL_LOOP_STATES: usize = C0 + SLOTS;

struct System<'a, K> {
    lp: &'a StallLoop,
    controller: &'a K,
}

impl<K: Controller> System<'_, K> {
    /// `(dy, y, co)`.
    fn eval(
        &self,
        t: f64,
        s: &[f64; STALL_LOOP_STATES],
        ds: &mut [f64; STALL_LOOP_STATES],
    ) -> (f64, f64) {
        let lp = self.lp;
        let m = &lp.model;
        let c = &m.cubic;
        let e = (-t / lp.tau_d).exp();
        let d = lp.disturbance + (lp.r - lp.disturbance) * e;
        let dd = (lp.disturbance - lp.r) * e / lp.tau_d;
        let psi_d = c.psi_c(d).max(1e-12);
        let g = d / psi_d.sqrt();
        let dg = dd / psi_d.sqrt() - d * c.slope(d) * dd / (2.0 * psi_d * psi_d.sqrt());
        let (phi, psi, j, x) = (s[PHI], s[PSI], s[J], s[X]);
        let mode = lp.valve.mode_of(x);
        let co = lp.valve.recycle_flow(x);
        let inv_tau = 1.0 / lp.valve.tau;
        let sq = psi.abs().sqrt().copysign(psi);
        let phi_t = g * sq;
        // The plant: the 3-state model with the recycle flow in the plenum balance.
        let mut f = [0.0; 3];
        m.with_throttle(g.max(1e-12))
            .map(|mm| mm.rhs(t, &[phi, psi, j], &mut f))
            .ok();
        let dpsi = f[1] - co / (4.0 * m.b * m.b * m.l_c);
        let linear = mode == ValveMode::Linear;
        let (q, x_term) = if linear {
            (inv_tau, -x * inv_tau)
        } else {
            (0.0, 0.0)
        };
        let (y, p, q) = match lp.measure {
            Measurement::Outflow => (
                phi_t + co,
                dg * sq + g * dpsi / (2.0 * psi.abs().sqrt().max(1e-12)) + x_term,
                q,
            ),
            Measurement::Duct => (phi, f[0], 0.0),
        };
        let k = self.controller.states();
        let cs = &s[C0..C0 + k];
        let sig = Signals {
            t,
            r: lp.r,
            y,
            x,
            mode,
            tau_v: lp.valve.tau,
            inv_tau_v: inv_tau,
            limits: (lp.valve.co_min, lp.valve.co_max),
            frozen: false,
            psi,
            n: 1.0,
            surges: 0,
            scan: 0.0,
        };
        let law = self.controller.law(&sig, cs);
        let den = 1.0 - law.slope * q;
        let u = (law.offset + law.slope * p) / den;
        let ydot = p + q * u;
        ds[PHI] = f[0];
        ds[PSI] = dpsi;
        ds[J] = f[2];
        ds[X] = (u - x) * inv_tau;
        let (dc, unused) = ds[C0..].split_at_mut(k);
        self.controller.derivatives(&sig, ydot, u, cs, dc);
        unused.fill(0.0);
        (y, co)
    }
}

impl<K: Controller> OdeSystem<STALL_LOOP_STATES> for System<'_, K> {
    fn rhs(&self, t: f64, s: &[f64; STALL_LOOP_STATES], ds: &mut [f64; STALL_LOOP_STATES]) {
        self.eval(t, s, ds);
    }
}

/// The hand-written loop: the plant's rest and its states' rates in one function, the mode read
/// off the valve's state, plain DOPRI5 integration. Returns the final `[phi, psi_MG, J]`, `y`, `co`.
fn hand_written<K: Controller>(lp: &StallLoop, controller: &K) -> ([f64; 3], f64, f64) {
    let m = &lp.model;
    let c = &m.cubic;
    let d0 = lp.r;
    let psi_d = c.psi_c(d0);
    assert!(psi_d > 0.0);
    let g0 = d0 / psi_d.sqrt();
    let co0 = lp.valve.recycle_flow(0.0);
    let f = |phi: f64| phi - g0 * c.psi_c(phi).max(0.0).sqrt() - co0;
    let (a, b) = (1e-6, 4.0 * c.w);
    assert!(f(a) < 0.0 && f(b) > 0.0);
    let phi0 = find_root(&f, a, f(a), b, f(b), 1e-15);
    let mut s = [0.0; STALL_LOOP_STATES];
    s[PHI] = phi0;
    s[PSI] = c.psi_c(phi0);
    s[J] = lp.j0;
    let y0 = g0 * s[PSI].sqrt() + co0;
    let k = controller.states();
    assert!(k <= SLOTS);
    controller.initial_state(
        &LoopStart {
            r: lp.r,
            y: y0,
            zero: false,
            limits: (lp.valve.co_min, lp.valve.co_max),
        },
        &mut s[C0..C0 + k],
    );
    let sys = System { lp, controller };
    let sol = Dopri5Options::tolerances(1e-8, 1e-10)
        .integrate(&sys, 0.0, s, lp.t_end, &mut [], &mut |_| {})
        .unwrap();
    let mut ds = [0.0; STALL_LOOP_STATES];
    let (y, co) = sys.eval(sol.t, &sol.y, &mut ds);
    ([sol.y[PHI], sol.y[PSI], sol.y[J]], y, co)
}

#[test]
fn the_one_loop_runs_the_3_state_model_as_the_hand_written_loop_does() {
    for b in [0.5, 2.0] {
        for (name, c) in [
            ("none", AnyController::Off),
            ("PD", AnyController::Pid(Pid::paper_pd())),
            ("MRAS", AnyController::Mras(Mras::new(5.0).unwrap())),
        ] {
            for measure in [Measurement::Outflow, Measurement::Duct] {
                let lp = StallLoop {
                    measure,
                    ..StallLoop::new(MooreGreitzer3::xiao(b, 0.6).unwrap(), 0.35, 600.0).unwrap()
                };
                let (last, y, co) = hand_written(&lp, &c);
                let one = run_stall_loop(&lp, &c).unwrap();
                let what = format!(
                    "B = {b}, {name}, {measure:?}: {one:?} against {last:?}, y {y}, co {co}"
                );
                if one.phi_amplitude > 1e-3 {
                    // Both end on a cycle (surge, or the loop hunting), whose phase at the end
                    // is not a number to compare: the flows are within the cycle's swing.
                    assert!(
                        (one.last[0] - last[0]).abs() < 4.0 * one.phi_amplitude,
                        "{what}"
                    );
                    continue;
                }
                // The hand-written loop keeps the model's psi, half the paper's.
                let last = [last[0], 2.0 * last[1], last[2]];
                for (a, h) in one.last.iter().zip(last) {
                    assert!((a - h).abs() < 2e-7 * (1.0 + h.abs()), "{what}");
                }
                assert!((one.final_y - y).abs() < 2e-8, "{what}");
                assert!((one.final_co - co).abs() < 2e-8, "{what}");
            }
        }
    }
}

#[test]
fn the_3_state_loop_takes_a_transmitter_scans_and_faults_and_names_its_stall_state() {
    use surge::control::UserSensor;
    use surge::sim::{FaultConfig, SensorFault, SensorFaultKind};
    let lp = StallLoop::new(MooreGreitzer3::xiao(0.5, 0.6).unwrap(), 0.35, 600.0).unwrap();
    let k = Mras::new(5.0).unwrap();
    let plain = simulate_loop(&lp.config(), &k).unwrap();
    assert_eq!(stall_loop_result(&plain).unwrap().state, EndState::Stable);
    // J by name, at the start J0 and decaying under control.
    let j0 = plain.plant_states_at(0.0).unwrap();
    assert_eq!(j0, vec![("J".to_string(), 0.01)]);
    assert!(plain.plant_states_at(600.0).unwrap()[0].1 < 1e-9);
    // As a named signal on a grid, beside the loop's.
    assert!(plain.signal_names().contains(&"J".to_string()));
    let j = plain.signal("J", 100.0).unwrap();
    let t = plain.signal("t", 100.0).unwrap();
    assert_eq!(t, vec![0.0, 100.0, 200.0, 300.0, 400.0, 500.0, 600.0]);
    assert_eq!(j[0], 0.01);
    assert_eq!(j[3], plain.plant_states_at(300.0).unwrap()[0].1);
    // A scanned controller (0.1 time units, a zero-order hold on u) holds the loop too.
    let scanned = surge::sim::LoopConfig {
        sample_time: 0.1,
        ..lp.config()
    };
    let run = simulate_loop(&scanned, &k).unwrap();
    assert_eq!(stall_loop_result(&run).unwrap().state, EndState::Stable);
    assert!((run.last.y - 0.55).abs() < 1e-6, "{:?}", run.last);
    // A transmitter reading 2 % high: the loop holds the reading at r, the flow 2 % lower.
    let sensor = surge::sim::LoopConfig {
        sensor: Some(UserSensor(std::sync::Arc::new(
            surge::control::Transmitter::new(1.02, 0.0).unwrap(),
        ))),
        ..lp.config()
    };
    let run = simulate_loop(&sensor, &k).unwrap();
    assert!((1.02 * run.last.y - 0.55).abs() < 1e-6, "{:?}", run.last);
    // No measurement from t = 50 on: held for 0.5, then the fault is declared and the valve
    // fails open.
    let frozen = surge::sim::LoopConfig {
        faults: FaultConfig {
            sensor: Some(SensorFault {
                kind: SensorFaultKind::Missing,
                t_start: 50.0,
                duration: 1e3,
            }),
            ..Default::default()
        },
        ..lp.config()
    };
    let run = simulate_loop(&frozen, &k).unwrap();
    assert!(!run.faults.is_empty(), "no fault declared");
    assert!(
        (run.last.co - lp.valve.co_max).abs() < 1e-9,
        "{:?}",
        run.last
    );
}

#[test]
fn a_plant_measuring_its_recycle_flow_refuses_an_industrial_valve_by_name() {
    let lp = StallLoop::new(MooreGreitzer3::xiao(0.5, 0.6).unwrap(), 0.35, 10.0).unwrap();
    let mut cfg = lp.config();
    cfg.valve.open_time = Some(2.0);
    match simulate_loop(&cfg, &Mras::new(5.0).unwrap()) {
        Err(surge::SurgeError::InvalidData { name, reason }) => {
            assert_eq!(name, "valve.open_time");
            assert!(reason.contains("paper's valve"), "{reason}");
        }
        other => panic!("expected a named error, got {other:?}"),
    }
}

/// Greitzer's compressor written out as a plant of one's own (the duct flow read), with no rest
/// of its own: `WrittenGreitzer(characteristic, B)`.
#[derive(Debug)]
pub(crate) struct WrittenGreitzer(pub Cubic, pub f64);

impl surge::sim::Plant for WrittenGreitzer {
    fn evaluate(
        &self,
        at: &surge::sim::PlantInputs<'_>,
        s: &[f64],
        r: &mut [f64],
    ) -> surge::sim::PlantOutputs {
        let (d, co) = (at.d(), at.recycle(s[1]));
        let g = d / self.0.psi_c(d).sqrt();
        r[0] = self.1 * (self.0.psi_c(s[0]) - s[1]);
        r[1] = (s[0] - g * s[1].abs().sqrt().copysign(s[1]) - co) / self.1;
        surge::sim::PlantOutputs::reading_first(s, r, co)
    }
}

#[test]
fn the_default_rest_of_a_users_plant_is_the_coupled_plants_rest() {
    use surge::sim::{
        CoupledPlant, LoopConfig, Plant, PlantInputs, PlantOutputs, SharedPlant, rest_of_rates,
    };
    let valve = surge::control::Valve::default();
    for d0 in [0.35, 0.45, 0.55, 0.7] {
        let cfg = LoopConfig::paper(d0);
        let mut rest = [0.0; 2];
        rest_of_rates(
            &WrittenGreitzer(Cubic::default(), 0.8),
            &PlantInputs::at_rest(&cfg, d0),
            &mut rest,
        )
        .unwrap();
        // The rest solved independently: phi = g sqrt(psi_c(phi)) + co by bisection.
        let c = Cubic::default();
        let (g, co) = (d0 / c.psi_c(d0).sqrt(), valve.recycle_flow(0.0));
        let (mut lo, mut hi) = (d0, 2.0);
        for _ in 0..200 {
            let m = 0.5 * (lo + hi);
            if m - g * c.psi_c(m).max(0.0).sqrt() - co > 0.0 {
                hi = m
            } else {
                lo = m
            }
        }
        assert!(
            (rest[0] - lo).abs() < 1e-12,
            "d0 = {d0}: {rest:?} against {lo}"
        );
        assert!((rest[1] - c.psi_c(lo)).abs() < 1e-12, "d0 = {d0}");
        // And the loop starts there, as the crate's coupled plant does.
        let case = |plant| LoopConfig {
            plant,
            t_end: 1.0,
            ..LoopConfig::paper(d0)
        };
        let mine = simulate_loop(
            &case(SharedPlant::new(WrittenGreitzer(c, 0.8))),
            &AnyController::Off,
        )
        .unwrap();
        let crate_s = simulate_loop(
            &case(SharedPlant::from(CoupledPlant {
                measure: Measurement::Duct,
                ..Default::default()
            })),
            &AnyController::Off,
        )
        .unwrap();
        let (a, b) = (
            mine.sample_at(0.0).unwrap(),
            crate_s.sample_at(0.0).unwrap(),
        );
        assert!((a.phi - b.phi).abs() < 1e-12 && (a.psi - b.psi).abs() < 1e-12);
    }
    // A plant whose rates have no zero says so, naming d0.
    #[derive(Debug)]
    struct Leaking;
    impl Plant for Leaking {
        fn evaluate(&self, at: &PlantInputs<'_>, s: &[f64], r: &mut [f64]) -> PlantOutputs {
            r[0] = 1.0;
            r[1] = 0.0;
            PlantOutputs::reading_first(s, r, at.recycle(s[1]))
        }
    }
    let cfg = LoopConfig::paper(0.5);
    match Leaking.rest(&PlantInputs::at_rest(&cfg, 0.5), &mut [0.0; 2]) {
        Err(surge::SurgeError::InvalidParameter { name, .. }) => assert_eq!(name, "d0"),
        other => panic!("expected a named error, got {other:?}"),
    }
}

#[test]
fn a_3_state_loop_hunting_right_of_the_surge_line_is_no_surge() {
    // The paper's PD reading the duct flow at B = 0.5: the loop swings (half swing about 0.05)
    // around phi = 0.54, right of the surge line 0.4557 all through the last third.
    let lp = StallLoop {
        measure: Measurement::Duct,
        ..StallLoop::new(MooreGreitzer3::xiao(0.5, 0.6).unwrap(), 0.35, 600.0).unwrap()
    };
    let run = simulate_loop(&lp.config(), &Pid::paper_pd()).unwrap();
    let r = stall_loop_result(&run).unwrap();
    assert!(r.phi_amplitude > 0.01, "{r:?}");
    assert!(r.hunting && r.state == EndState::Stable, "{r:?}");
    // One verdict: the headline agrees.
    assert!(!run.metrics.surge_detected && !run.metrics.sustained_surge);
    // Without control at B = 2 the swing reaches left of the line: surge, in both.
    let lp2 = StallLoop::new(MooreGreitzer3::xiao(2.0, 0.6).unwrap(), 0.35, 600.0).unwrap();
    let run = simulate_loop(&lp2.config(), &AnyController::Off).unwrap();
    let r = stall_loop_result(&run).unwrap();
    assert!(!r.hunting && r.state == EndState::Surge, "{r:?}");
    assert!(run.metrics.surge_detected);
}

#[test]
fn a_user_plant_s_breakpoints_end_a_step_at_its_kink_and_the_run_follows_the_analytic_lag() {
    use surge::sim::{LoopConfig, Plant, PlantInputs, PlantOutputs, SharedPlant};
    // y' = d + co + 0.1 H(t − 1) − y from rest: y = y0 + 0.1 (1 − e^{−(t − 1)}) after t = 1.
    #[derive(Debug)]
    struct Step(f64);
    impl Plant for Step {
        fn evaluate(&self, at: &PlantInputs<'_>, s: &[f64], r: &mut [f64]) -> PlantOutputs {
            let co = at.recycle(s[1]);
            let extra = if at.t() >= 1.0 { 0.1 } else { 0.0 };
            r[0] = at.d() + co + extra - s[0];
            r[1] = 0.0;
            PlantOutputs::reading_first(s, r, co)
        }
        fn rest_guess(&self, at: &PlantInputs<'_>, s: &mut [f64]) {
            s[0] = at.d() + at.valve().recycle_flow(0.0);
            s[1] = 0.0;
        }
        fn breakpoints(&self) -> Vec<f64> {
            vec![self.0]
        }
    }
    let case = |at: f64| LoopConfig {
        plant: SharedPlant::new(Step(at)),
        t_end: 4.0,
        d0: Some(0.5), // the upstream flow held at 0.5
        ..LoopConfig::paper(0.5)
    };
    let run = simulate_loop(&case(1.0), &AnyController::Off).unwrap();
    assert!(
        run.segments.iter().any(|s| s.t1() == 1.0),
        "no step ends at the kink"
    );
    let y0 = run.sample_at(0.0).unwrap().y;
    for t in [0.5, 1.5, 2.0, 4.0] {
        let exact = if t < 1.0 {
            y0
        } else {
            y0 + 0.1 * (1.0 - f64::exp(-(t - 1.0)))
        };
        let y = run.sample_at(t).unwrap().y;
        // DOPRI5 at rtol 1e-9, read off its dense output.
        assert!((y - exact).abs() < 1e-8, "t = {t}: {y} against {exact}");
    }
    // A breakpoint that is not a time is refused, naming the key.
    match simulate_loop(&case(f64::NAN), &AnyController::Off) {
        Err(surge::SurgeError::InvalidParameter { name, .. }) => {
            assert_eq!(name, "plant.breakpoints")
        }
        other => panic!("expected a named error, got {other:?}"),
    }
}

#[test]
fn the_coupled_plant_as_a_plant_gives_greitzer_s_equations_written_out() {
    use surge::model::{Characteristic, Cubic};
    use surge::sim::{CoupledPlant, LoopConfig, Plant, PlantInputs};
    let c = Cubic::default();
    let (b, phi, psi, d, dd, x) = (0.8, 0.55, 0.62, 0.5, 0.1, 0.1);
    // The core path: the throttle to ambient, the sensor on the outflow phi_T + co.
    let plant = CoupledPlant::default();
    let cfg = LoopConfig {
        plant: plant.clone().into(),
        ..LoopConfig::paper(d)
    };
    let at = PlantInputs::new(&cfg, 0.0, (d, dd), x);
    let mut r = [0.0; 2];
    let out = plant.evaluate(&at, &[phi, psi], &mut r);
    let psi_d = c.psi_c(d);
    let g = d / psi_d.sqrt();
    let dg = dd / psi_d.sqrt() - d * c.slope(d) * dd / (2.0 * psi_d * psi_d.sqrt());
    let (dphi, dpsi) = (b * (c.psi_c(phi) - psi), (phi - g * psi.sqrt() - x) / b);
    let close = |a: f64, e: f64| (a - e).abs() <= 1e-14 * (1.0 + e.abs());
    assert!(close(r[0], dphi) && close(r[1], dpsi), "{r:?}");
    assert!(close(out.co, x) && close(out.measured.y, g * psi.sqrt() + x));
    let rate = dg * psi.sqrt() + g * dpsi / (2.0 * psi.sqrt());
    assert!(
        close(out.measured.rate, rate),
        "{} against {rate}",
        out.measured.rate
    );
    assert_eq!(out.measured.per_recycle, 1.0);
    // The industrial path (a back pressure): the check valve against it, the duct flow read.
    let plant = CoupledPlant {
        back_pressure: 0.2,
        measure: surge::sim::Measurement::Duct,
        ..CoupledPlant::default()
    };
    let cfg = LoopConfig {
        plant: plant.clone().into(),
        ..LoopConfig::paper(d)
    };
    let at = PlantInputs::new(&cfg, 0.0, (d, dd), x);
    let out = plant.evaluate(&at, &[phi, psi], &mut r);
    let g = d / (psi_d - 0.2).sqrt();
    assert!(close(r[0], dphi), "{r:?}");
    assert!(close(r[1], (phi - g * (psi - 0.2).sqrt() - x) / b), "{r:?}");
    assert!(out.measured.y == phi && out.measured.rate == r[0] && out.measured.per_recycle == 0.0);
    assert_eq!(plant.states(), 2);
    assert_eq!(plant.state_name(1), "psi");
}
