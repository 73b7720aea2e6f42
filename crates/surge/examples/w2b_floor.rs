//! Experiment: the W2b loop with a hand-specialised 9-state RHS on our RK4 (what numba runs).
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

fn main() {
    let y0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 10.0, 10.0, 0.7];
    let mut best = f64::INFINITY;
    let mut y = y0;
    for _ in 0..30 {
        let t = std::time::Instant::now();
        y = Rk4 { h: 1e-3 }
            .integrate_final(black_box(&Loop), 0.0, black_box(y0), 30.0)
            .unwrap()
            .0;
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "hand-specialised W2b: {:.3} ms, {:.1} ns/eval, final {:?}",
        best * 1e3,
        best * 1e9 / 120000.0,
        y
    );
}
