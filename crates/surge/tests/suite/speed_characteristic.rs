//! A speed characteristic of your own in the coupled plant: the fan-law wrapper of the cubic is
//! the built-in fan-law cubic, and a family that does not follow the fan laws sets the plant's
//! rest point by its own law.

use std::sync::Arc;
use surge::control::{AnyController, Disturbance};
use surge::map::SpeedFamily;
use surge::model::{Characteristic, Cubic, FanLaw, SpeedCharacteristic};
use surge::sim::{CoupledPlant, LoopConfig, Measurement, SharedPlant, simulate_loop};

fn case(family: SpeedFamily, speed0: f64) -> LoopConfig {
    LoopConfig {
        plant: SharedPlant::from(CoupledPlant {
            characteristic: family,
            measure: Measurement::Duct,
            speed0,
            ..Default::default()
        }),
        disturbance: Disturbance::Lag {
            target: 0.3,
            tau: 1.0,
        },
        d0: Some(0.45),
        t_end: 40.0,
        ..LoopConfig::default()
    }
}

#[test]
fn the_fan_law_wrapper_of_the_cubic_is_the_built_in_fan_law_cubic() {
    let a = simulate_loop(
        &case(SpeedFamily::Cubic(Cubic::default()), 0.9),
        &AnyController::Off,
    )
    .unwrap();
    let b = simulate_loop(
        &case(SpeedFamily::Custom(Arc::new(FanLaw(Cubic::default()))), 0.9),
        &AnyController::Off,
    )
    .unwrap();
    for k in 0..=40 {
        let t = k as f64;
        let (p, q) = (a.sample_at(t).unwrap(), b.sample_at(t).unwrap());
        assert!(
            (p.phi - q.phi).abs() < 1e-9 && (p.psi - q.psi).abs() < 1e-9,
            "t = {t}"
        );
    }
}

/// Head falling as N^1.8 at the same flow.
struct Steep(Cubic);
impl SpeedCharacteristic for Steep {
    fn eval(&self, phi: f64, n: f64) -> (f64, f64) {
        let k = n.powf(1.8);
        (k * self.0.psi_c(phi), k * self.0.slope(phi))
    }
    fn flow_range(&self, _n: f64) -> (f64, f64) {
        self.0.flow_range()
    }
}

#[test]
fn a_family_of_your_own_sets_the_rest_point_by_its_own_law() {
    let c = Cubic::default();
    let n = 0.8;
    let r = simulate_loop(
        &case(SpeedFamily::Custom(Arc::new(Steep(c))), n),
        &AnyController::Off,
    )
    .unwrap();
    let s0 = r.sample_at(0.0).unwrap();
    // At rest on its own speed line: psi = N^1.8 psi_c(phi), not the fan laws' N² psi_c(phi/N).
    assert!((s0.psi - n.powf(1.8) * c.psi_c(s0.phi)).abs() < 1e-10);
    assert!((s0.psi - n * n * c.psi_c(s0.phi / n)).abs() > 1e-3);
    // And the compressor follows the upstream flow down.
    let end = r.sample_at(40.0).unwrap();
    assert!(end.phi < s0.phi);
}
