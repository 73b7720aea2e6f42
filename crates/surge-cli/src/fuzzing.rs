//! The bodies of the fuzz targets (`fuzz/`), kept here so that the regression corpus runs as
//! ordinary tests (`tests/fuzz_regressions.rs`). Each must never panic on any input.

use crate::cli::{finite, finite_list, non_negative, positive};
use crate::commands::control::parse_step_csv;
use crate::scenario::Scenario;
use surge::sim::{Solver, simulate_loop};

/// Scenario parser: parse, validate, and run a short simulation of whatever is valid.
pub fn scenario(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(s) = Scenario::parse(text) else { return };
    let Ok(mut case) = s.to_case(text) else {
        return;
    };
    case.config.t_end = case.config.t_end.min(2.0);
    if case.config.sample_time > 0.0 {
        case.config.sample_time = case.config.sample_time.max(0.01);
    }
    match &mut case.config.solver {
        Solver::Dopri5(o) | Solver::Rodas4(o) | Solver::Auto(o) => {
            o.max_steps = o.max_steps.min(20_000)
        }
        Solver::Rk4 { h } => *h = h.max(1e-3),
    }
    if let Ok(run) = simulate_loop(&case.config, &case.controller) {
        let m = run.metrics;
        assert!(
            m.final_y.is_finite() && m.min_y.is_finite() && m.ise.is_finite(),
            "non-finite metric from an Ok run"
        );
    }
}

/// The CSV step-response reader and the reaction curve.
pub fn step_csv(data: &[u8]) {
    if let Ok(points) = parse_step_csv(data) {
        if let Ok(rc) = surge::control::reaction_curve_from_samples(&points) {
            assert!(
                rc.l.is_finite() && rc.t.is_finite(),
                "non-finite reaction curve"
            );
            let _ = surge::control::ziegler_nichols(rc.l, rc.t, rc.k);
        }
    }
}

/// Number and list parsing of CLI values, and transfer-function strings.
pub fn numbers(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for f in [finite, positive, non_negative] {
        if let Ok(v) = f(text) {
            assert!(v.is_finite());
        }
    }
    if let Ok(v) = finite_list(text) {
        assert!(v.iter().all(|x| x.is_finite()));
    }
    if let Ok(tf) = surge::control::TransferFunction::parse(text) {
        if tf.den.len() <= 4 && tf.num.len() <= 4 {
            let _ = tf.dc_gain();
        }
    }
}

/// The map readers (GasTurb `.map` and long-form CSV): read, interpolate, evaluate and analyse
/// whatever is valid; every number that comes out of a valid map is finite.
pub fn map_files(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    use surge::map::*;
    use surge::model::Characteristic;
    for map in [
        read_gasturb_map(text, "fuzz.map"),
        read_csv_map(text, "fuzz.csv"),
    ]
    .into_iter()
    .flatten()
    {
        let text_again = write_csv_map(&map);
        let again =
            read_csv_map(&text_again, "again.csv").expect("a valid map written as CSV reads back");
        assert_eq!(
            again.lines.len(),
            map.lines.len(),
            "CSV round trip lost speed lines"
        );
        let Ok(mc) = MapCharacteristic::new(map, None, MapOptions::default()) else {
            continue;
        };
        for l in mc.lines() {
            let n = l.speed;
            let line = mc.at_speed(n);
            let (_, hi) = line.flow_range();
            for k in 0..=20 {
                let phi = hi * (k as f64 / 10.0 - 0.5);
                let (p, s) = (line.psi_c(phi), line.slope(phi));
                assert!(
                    p.is_finite() && s.is_finite(),
                    "non-finite characteristic at {phi}"
                );
            }
            let _ = surge::analysis::surge_point(
                &surge::model::Greitzer::new(line, 0.8, 1.0).expect("valid B"),
            );
        }
    }
}
