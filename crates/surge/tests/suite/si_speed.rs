//! Speed enters once: the dimensional (SI) plant integrated directly, below design speed,
//! against the tool's design-speed form (`B = B_0`, the characteristic by the fan laws).
//!
//! The SI plant (Greitzer 1976, in physical variables) at rotor tip speed `U = N U_0`:
//! `m' = (A_c/L_c)(Δp_c(m, U) − Δp)`, `Δp' = (a²/V_p)(m − k_t sqrt(Δp))`, with the compressor's
//! pressure rise by the fan laws `Δp_c(m, U) = ½ rho U² psi_c(m/(rho A_c U))` (the paper's cubic
//! in Greitzer's `psi`) and a fixed throttle `k_t` through the design-speed point `phi = 0.4`.
//! Nothing of the crate is used on the SI side: a classic RK4 in seconds, and the analytic
//! Jacobian trace of the SI equations.

use surge::analysis::surge_point_vs_speed;
use surge::control::{Disturbance, Pid, Valve};
use surge::machine::Machine;
use surge::map::SpeedFamily;
use surge::model::{Characteristic, Cubic};
use surge::sim::{CoupledPlant, LoopConfig, SharedPlant, simulate_loop};

struct Si {
    rho: f64,
    area: f64,
    length: f64,
    volume: f64,
    a: f64,
    u0: f64,
    k_t: f64,
}

impl Si {
    fn new(m: &Machine) -> Si {
        let c = Cubic::default();
        let rho = m.density();
        let (area, u0) = (m.duct_area, m.tip_speed);
        let m0 = 0.4 * rho * area * u0;
        let dp0 = 0.5 * rho * u0 * u0 * c.psi_c(0.4);
        Si {
            rho,
            area,
            length: m.duct_length,
            volume: m.plenum_volume,
            a: m.sound_speed,
            u0,
            k_t: m0 / dp0.sqrt(),
        }
    }
    /// `(Δp_c, dΔp_c/dm)` at mass flow `m` and speed `n`.
    fn compressor(&self, m: f64, n: f64) -> (f64, f64) {
        let c = Cubic::default();
        let u = n * self.u0;
        let phi = m / (self.rho * self.area * u);
        let q = 0.5 * self.rho * u * u;
        (
            q * c.psi_c(phi),
            q * c.slope(phi) / (self.rho * self.area * u),
        )
    }
    fn rates(&self, y: [f64; 2], n: f64) -> [f64; 2] {
        let (dpc, _) = self.compressor(y[0], n);
        [
            self.area / self.length * (dpc - y[1]),
            self.a * self.a / self.volume * (y[0] - self.k_t * y[1].max(0.0).sqrt()),
        ]
    }
    /// The equilibrium at speed `n`: `Δp_c(m) = (m/k_t)²` (bisection on the flow).
    fn equilibrium(&self, n: f64) -> [f64; 2] {
        let f = |m: f64| self.compressor(m, n).0 - (m / self.k_t).powi(2);
        let (mut lo, mut hi) = (
            0.3 * n * self.rho * self.area * self.u0,
            0.6 * n * self.rho * self.area * self.u0,
        );
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(lo) * f(mid) <= 0.0 {
                hi = mid
            } else {
                lo = mid
            }
        }
        let m = 0.5 * (lo + hi);
        [m, (m / self.k_t).powi(2)]
    }
    /// Trace of the SI Jacobian at the equilibrium (its sign is stability: the determinant is
    /// positive right of the throttle's tangency).
    fn trace(&self, n: f64) -> f64 {
        let [m, dp] = self.equilibrium(n);
        self.area / self.length * self.compressor(m, n).1
            - self.a * self.a / self.volume * self.k_t / (2.0 * dp.sqrt())
    }
    /// Half the peak-to-peak mass-flow swing over the last quarter of `t_end` seconds, from
    /// the equilibrium nudged by 1 %.
    fn cycle_amplitude(&self, n: f64, t_end: f64) -> f64 {
        let mut y = self.equilibrium(n);
        y[0] *= 1.01;
        let h = 1e-4;
        let steps = (t_end / h) as usize;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..steps {
            let add = |y: [f64; 2], k: [f64; 2], s: f64| [y[0] + s * k[0], y[1] + s * k[1]];
            let k1 = self.rates(y, n);
            let k2 = self.rates(add(y, k1, h / 2.0), n);
            let k3 = self.rates(add(y, k2, h / 2.0), n);
            let k4 = self.rates(add(y, k3, h), n);
            for j in 0..2 {
                y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            if i > 3 * steps / 4 {
                lo = lo.min(y[0]);
                hi = hi.max(y[0]);
            }
        }
        (hi - lo) / 2.0
    }
}

fn machine() -> Machine {
    // B = (300/680) sqrt(2/(0.1·5)) = 0.882353
    Machine::builder(300.0, 2.0, 0.1, 5.0)
        .sound_speed(340.0)
        .build()
        .unwrap()
}

fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if (f(lo) < 0.0) == (f(mid) < 0.0) {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn the_equilibrium_loses_stability_at_the_speed_the_si_equations_give() {
    let m = machine();
    assert!((m.b() - 0.882353).abs() < 1e-6);
    let si = Si::new(&m);
    let n_si = bisect(|n| si.trace(n), 0.5, 1.0);
    // The tool: the surge point at speed N (design-speed units, B = B_0) against the scaled
    // equilibrium 0.4 N.
    let family = SpeedFamily::Cubic(Cubic::default());
    let tool = |n: f64| {
        let sp = surge_point_vs_speed(&family, m.b(), &[n]).unwrap()[0].1;
        sp.map_or(-1.0, |phi| phi - 0.4 * n)
    };
    let n_tool = bisect(tool, 0.5, 1.0);
    assert!((n_si - 0.74).abs() < 0.01, "SI onset at N = {n_si}");
    assert!(
        (n_tool - n_si).abs() < 1e-6,
        "tool {n_tool} vs SI {n_si}: speed counted twice would give about 0.86"
    );
    // Below the onset stable, above it a surge cycle, on both sides.
    assert!(si.trace(0.7) < 0.0 && tool(0.7) < 0.0);
    assert!(si.trace(0.8) > 0.0 && tool(0.8) > 0.0);
}

#[test]
fn the_coupled_loops_surge_cycle_below_design_speed_matches_the_si_equations() {
    let m = machine();
    let si = Si::new(&m);
    let ref_flow = m.reference_flow();
    for n in [0.8, 0.9] {
        let amp_si = si.cycle_amplitude(n, 8.0) / ref_flow; // in phi (design-speed units)
        let cfg = LoopConfig {
            plant: SharedPlant::from(CoupledPlant {
                b: m.b(),
                speed0: n,
                ..CoupledPlant::default()
            }),
            valve: Valve {
                co_min: 0.0,
                ..Valve::default()
            },
            disturbance: Disturbance::Lag {
                target: 0.4 * n,
                tau: 1.0,
            },
            d0: Some(0.404 * n),
            // 8 s in model time (omega_H = 34 rad/s)
            t_end: m.seconds_to_model_time(8.0),
            ..LoopConfig::default()
        };
        let run = simulate_loop(&cfg, &Pid::pd(0.0, 0.0).unwrap()).unwrap();
        let amp = run.metrics.phi_oscillation_amplitude;
        assert!(amp_si > 0.05, "N = {n}: SI amplitude {amp_si}");
        assert!(
            (amp - amp_si).abs() < 0.01 * amp_si,
            "N = {n}: loop {amp} vs SI {amp_si}"
        );
    }
    // At N = 0.7 both settle.
    let amp_si = si.cycle_amplitude(0.7, 8.0) / ref_flow;
    assert!(amp_si < 1e-3, "{amp_si}");
}
