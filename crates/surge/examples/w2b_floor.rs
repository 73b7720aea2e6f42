//! Experiment: the W2b loop with a hand-specialised 9-state RHS on our RK4 (what numba runs),
//! the same with its parameters read at run time, and the crate's own loop on the same case,
//! each timed the same way in one process (`cargo run --release -p surge --example w2b_floor`).
use std::hint::black_box;
use surge::ode::Rk4;

struct Loop;
impl surge::ode::OdeSystem<9> for Loop {
    #[inline(always)]
    fn rhs(&self, t: f64, s: &[f64; 9], out: &mut [f64; 9]) {
        let [x, ym, ymd, s1, s2, s3, k1, k2, k3] = *s;
        let e_t = (-t).exp();
        let d = 0.35 * (1.0 - e_t);
        let dd = 0.35 * e_t;
        let (y, u, ydot, gate);
        if (0.05..=0.25).contains(&x) {
            y = d + x;
            u = (k1 * 0.55 - k2 * y - k3 * (dd - x * 0.5)) / (1.0 + k3 * 0.5);
            ydot = dd + (u - x) * 0.5;
            gate = 1.0;
        } else {
            y = d + if x < 0.05 { 0.05 } else { 0.25 };
            u = k1 * 0.55 - k2 * y - k3 * dd;
            ydot = dd;
            gate = 0.0;
        }
        let a = -(y - ym) * gate;
        *out = [
            (u - x) * 0.5,
            ymd,
            25.0 * (0.55 - ym) - 8.5 * ymd,
            (0.55 - s1) * 0.5,
            (-y - s2) * 0.5,
            (-ydot - s3) * 0.5,
            a * s1,
            a * s2,
            a * s3,
        ];
    }
}

/// The same loop with its parameters read at run time (what a library's loop must do: the
/// case is data, not constants), in the same arithmetic order.
struct Params {
    target: f64,
    inv_tau_d: f64,
    co: (f64, f64),
    r: f64,
    inv_tau_v: f64,
    gamma: f64,
    wn2: f64,
    two_zeta_wn: f64,
}

struct LoopOfParams(Params);
impl surge::ode::OdeSystem<9> for LoopOfParams {
    #[inline(always)]
    fn rhs(&self, t: f64, s: &[f64; 9], out: &mut [f64; 9]) {
        let p = &self.0;
        let [x, ym, ymd, s1, s2, s3, k1, k2, k3] = *s;
        let e_t = (-t * p.inv_tau_d).exp();
        let d = p.target * (1.0 - e_t);
        let dd = p.target * p.inv_tau_d * e_t;
        let (y, u, ydot, gate);
        if (p.co.0..=p.co.1).contains(&x) {
            y = d + x;
            u = (k1 * p.r - k2 * y - k3 * (dd - x * p.inv_tau_v)) / (1.0 + k3 * p.inv_tau_v);
            ydot = dd + (u - x) * p.inv_tau_v;
            gate = 1.0;
        } else {
            y = d + if x < p.co.0 { p.co.0 } else { p.co.1 };
            u = k1 * p.r - k2 * y - k3 * dd;
            ydot = dd;
            gate = 0.0;
        }
        let a = -p.gamma * (y - ym) * gate;
        *out = [
            (u - x) * p.inv_tau_v,
            ymd,
            p.wn2 * (p.r - ym) - p.two_zeta_wn * ymd,
            (p.r - s1) * p.inv_tau_v,
            (-y - s2) * p.inv_tau_v,
            (-ydot - s3) * p.inv_tau_v,
            a * s1,
            a * s2,
            a * s3,
        ];
    }
}

/// The best of 30 runs of `sys` for W2b's 30 time units, and its final state.
fn time_of<S: surge::ode::OdeSystem<9>>(sys: &S) -> (f64, [f64; 9]) {
    let y0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 10.0, 10.0, 0.7];
    let mut best = f64::INFINITY;
    let mut y = y0;
    for _ in 0..30 {
        let t = std::time::Instant::now();
        y = Rk4 { h: 1e-3 }
            .integrate_final(black_box(sys), 0.0, black_box(y0), 30.0)
            .unwrap()
            .0;
        best = best.min(t.elapsed().as_secs_f64());
    }
    (best, y)
}

fn main() {
    let (best, y) = time_of(&Loop);
    println!(
        "hand-specialised W2b: {:.3} ms, {:.1} ns/eval, final {:?}",
        best * 1e3,
        best * 1e9 / 120000.0,
        y
    );
    let params = black_box(Params {
        target: 0.35,
        inv_tau_d: 1.0,
        co: (0.05, 0.25),
        r: 0.55,
        inv_tau_v: 0.5,
        gamma: 1.0,
        wn2: 25.0,
        two_zeta_wn: 8.5,
    });
    let (best_p, y_p) = time_of(&LoopOfParams(params));
    let diff = y
        .iter()
        .zip(&y_p)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "the same, parameters read at run time: {:.3} ms, {:.1} ns/eval ({:.2}x), final states differ by {diff:.1e}",
        best_p * 1e3,
        best_p * 1e9 / 120000.0,
        best_p / best
    );
    // The crate's own loop on the same case, timed the same way in the same process.
    let cfg = surge::sim::LoopConfig {
        start: surge::sim::StartPreset::Zero,
        solver: surge::sim::Solver::Rk4 { h: 1e-3 },
        ..surge::sim::LoopConfig::paper(0.35)
    };
    let mras = surge::control::Mras::new(1.0).unwrap();
    let mut best_l = f64::INFINITY;
    let mut fin = None;
    for _ in 0..30 {
        let t = std::time::Instant::now();
        fin = surge::sim::simulate_loop_final(black_box(&cfg), &mras).ok();
        best_l = best_l.min(t.elapsed().as_secs_f64());
    }
    let fin = fin.expect("the loop runs");
    let ours = std::iter::once(fin.sample.x).chain(fin.controller_states.iter().copied());
    let diff = y
        .iter()
        .zip(ours)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!(
        "the crate's loop (simulate_loop_final): {:.3} ms ({:.2}x the floor), final states differ by {diff:.1e}",
        best_l * 1e3,
        best_l / best
    );
}
