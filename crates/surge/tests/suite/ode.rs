//! Integrators against analytic solutions, their convergence orders, event times, and an
//! independent solver crate (differential-equations) on a nonlinear problem.

use approx::assert_relative_eq;
use surge::SurgeError;
use surge::ode::*;

/// Harmonic oscillator y'' = -y: y = (cos t, -sin t).
fn oscillator(_t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
    dy[0] = y[1];
    dy[1] = -y[0];
}

fn rk4_error(h: f64) -> f64 {
    let sol = Rk4 { h }
        .integrate(&oscillator, 0.0, [1.0, 0.0], 2.0, &mut [], &mut |_| {})
        .unwrap();
    ((sol.y[0] - 2f64.cos()).powi(2) + (sol.y[1] + 2f64.sin()).powi(2)).sqrt()
}

#[test]
fn rk4_is_fourth_order() {
    let e1 = rk4_error(0.02);
    let e2 = rk4_error(0.01);
    let order = (e1 / e2).log2();
    assert!((order - 4.0).abs() < 0.1, "order {order}");
}

/// DOPRI5 with a fixed step (h0 = h_max, tolerances loose enough that nothing is rejected).
fn dopri_fixed_error(h: f64) -> f64 {
    let opts = Dopri5Options {
        rtol: 1.0,
        atol: 1.0,
        h0: h,
        h_max: h,
        ..Default::default()
    };
    let sol = opts
        .integrate(&oscillator, 0.0, [1.0, 0.0], 2.0, &mut [], &mut |_| {})
        .unwrap();
    assert_eq!(sol.stats.rejected_steps, 0);
    ((sol.y[0] - 2f64.cos()).powi(2) + (sol.y[1] + 2f64.sin()).powi(2)).sqrt()
}

#[test]
fn dopri5_is_fifth_order() {
    let e1 = dopri_fixed_error(0.1);
    let e2 = dopri_fixed_error(0.05);
    let order = (e1 / e2).log2();
    assert!((order - 5.0).abs() < 0.2, "order {order}");
}

#[test]
fn dopri5_meets_its_tolerance_and_error_shrinks_with_it() {
    let mut last = f64::INFINITY;
    for &tol in &[1e-4, 1e-6, 1e-8, 1e-10] {
        let sol = Dopri5Options::tolerances(tol, tol)
            .integrate(&oscillator, 0.0, [1.0, 0.0], 10.0, &mut [], &mut |_| {})
            .unwrap();
        let err = (sol.y[0] - 10f64.cos())
            .abs()
            .max((sol.y[1] + 10f64.sin()).abs());
        assert!(err < 200.0 * tol, "tol {tol}: err {err}");
        assert!(err < last);
        last = err;
        assert_eq!(
            sol.stats.rhs_evals,
            6 * (sol.stats.accepted_steps + sol.stats.rejected_steps) + 2
        );
    }
}

#[test]
fn dense_output_is_fourth_order_accurate_inside_steps() {
    let mut worst: f64 = 0.0;
    let opts = Dopri5Options::tolerances(1e-10, 1e-12);
    opts.integrate(&oscillator, 0.0, [1.0, 0.0], 10.0, &mut [], &mut |seg| {
        for k in 1..10 {
            let t = seg.t0 + (seg.t1 - seg.t0) * k as f64 / 10.0;
            let y = seg.eval(t);
            worst = worst.max((y[0] - t.cos()).abs());
        }
    })
    .unwrap();
    assert!(worst < 1e-8, "{worst}");
}

#[test]
fn event_times_match_analytic_crossings() {
    // cos t crosses 0 falling at pi/2 + 2 k pi and rising at 3 pi/2 + 2 k pi.
    let g = |_t: f64, y: &[f64; 2]| y[0];
    let mut ev = [Event::new(&g, Direction::Rising, false)];
    let sol = Dopri5Options::tolerances(1e-12, 1e-14)
        .integrate(&oscillator, 0.0, [1.0, 0.0], 30.0, &mut ev, &mut |_| {})
        .unwrap();
    let pi = std::f64::consts::PI;
    assert_eq!(sol.events.len(), 5);
    for (k, hit) in sol.events.iter().enumerate() {
        let exact = 1.5 * pi + 2.0 * pi * k as f64;
        assert!((hit.t - exact).abs() < 1e-11, "{} vs {exact}", hit.t);
    }
}

#[test]
fn event_location_is_exact_on_the_interpolant() {
    // y' = 1: the interpolant is exact, so the event time is found to ~1e-12.
    let f = |_t: f64, _y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = 1.0;
    let g = |_t: f64, y: &[f64; 1]| y[0] - 0.123456789;
    let mut ev = [Event::new(&g, Direction::Either, true)];
    let sol = Dopri5Options::default()
        .integrate(&f, 0.0, [0.0], 5.0, &mut ev, &mut |_| {})
        .unwrap();
    assert!((sol.t - 0.123456789).abs() < 1e-12);
    assert!(matches!(sol.stop, StopReason::Event { index: 0, .. }));
}

#[test]
fn falling_direction_filters_crossings() {
    let g = |_t: f64, y: &[f64; 2]| y[0];
    let mut ev = [Event::new(&g, Direction::Falling, true)];
    let sol = Rk4 { h: 1e-3 }
        .integrate(&oscillator, 0.0, [1.0, 0.0], 10.0, &mut ev, &mut |_| {})
        .unwrap();
    assert!((sol.t - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
}

#[test]
fn typed_errors_instead_of_garbage() {
    // Blow-up y' = y^2 from 1 has a singularity at t = 1.
    let f = |_t: f64, y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = y[0] * y[0];
    let err = Dopri5Options::default()
        .integrate(&f, 0.0, [1.0], 2.0, &mut [], &mut |_| {})
        .unwrap_err();
    assert!(
        matches!(
            err,
            SurgeError::StepSizeUnderflow { .. }
                | SurgeError::NonFiniteState { .. }
                | SurgeError::TooManySteps { .. }
        ),
        "{err:?}"
    );
    let small = Dopri5Options {
        max_steps: 10,
        ..Default::default()
    };
    let err = small
        .integrate(&oscillator, 0.0, [1.0, 0.0], 1000.0, &mut [], &mut |_| {})
        .unwrap_err();
    assert!(matches!(err, SurgeError::TooManySteps { steps: 10, .. }));
    let nan = |_t: f64, _y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = f64::NAN;
    let err = Dopri5Options::default()
        .integrate(&nan, 0.0, [1.0], 1.0, &mut [], &mut |_| {})
        .unwrap_err();
    assert!(matches!(err, SurgeError::NonFiniteState { .. }));
    let err = Rk4 { h: 0.1 }
        .integrate(&f, 0.0, [1.0], 2.0, &mut [], &mut |_| {})
        .unwrap_err();
    assert!(matches!(err, SurgeError::NonFiniteState { .. }));
    assert!(
        Rk4 { h: -1.0 }
            .integrate(&oscillator, 0.0, [1.0, 0.0], 1.0, &mut [], &mut |_| {})
            .is_err()
    );
    assert!(
        Dopri5Options::tolerances(f64::NAN, 1e-6)
            .integrate(&oscillator, 0.0, [1.0, 0.0], 1.0, &mut [], &mut |_| {})
            .is_err()
    );
}

/// Van der Pol, mu = 1: a nonlinear problem with no closed form.
fn vdp(_t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
    dy[0] = y[1];
    dy[1] = (1.0 - y[0] * y[0]) * y[1] - y[0];
}

#[test]
fn agrees_with_differential_equations_crate_on_van_der_pol() {
    use differential_equations::prelude::*;
    struct Vdp;
    impl ODE<f64, [f64; 2]> for Vdp {
        fn diff(&self, t: f64, y: &[f64; 2], dydt: &mut [f64; 2]) {
            vdp(t, y, dydt)
        }
    }
    let theirs = IVP::ode(&Vdp, 0.0, 20.0, [2.0, 0.0])
        .method(ExplicitRungeKutta::dop853().rtol(1e-12).atol(1e-12))
        .solve()
        .unwrap();
    let yref = *theirs.y.last().unwrap();
    let ours = Dopri5Options::tolerances(1e-11, 1e-13)
        .integrate(&vdp, 0.0, [2.0, 0.0], 20.0, &mut [], &mut |_| {})
        .unwrap();
    assert_relative_eq!(ours.y[0], yref[0], epsilon = 1e-8);
    assert_relative_eq!(ours.y[1], yref[1], epsilon = 1e-8);
    // And RK4 with a fine step converges to the same point.
    let rk = Rk4 { h: 1e-3 }
        .integrate(&vdp, 0.0, [2.0, 0.0], 20.0, &mut [], &mut |_| {})
        .unwrap();
    assert_relative_eq!(rk.y[0], yref[0], epsilon = 1e-9);
}

#[test]
fn hairer_step_counts_on_van_der_pol() {
    // The research note's reference: rtol = atol = 1e-6 on [0, 1000] takes 7219 accepted and
    // 1559 rejected steps in Hairer's DOPRI5 (52,670 evaluations); ours is a port of it.
    let sol = Dopri5Options::tolerances(1e-6, 1e-6)
        .integrate(&vdp, 0.0, [2.0, 0.0], 1000.0, &mut [], &mut |_| {})
        .unwrap();
    let acc = sol.stats.accepted_steps as f64;
    assert!((acc - 7219.0).abs() / 7219.0 < 0.01, "{:?}", sol.stats);
    assert!((sol.y[0] - 1.8362727630925348).abs() < 2e-3);
}

#[test]
fn sample_uniform_hits_the_grid() {
    let mut segs = Vec::new();
    Dopri5Options::default()
        .integrate(&oscillator, 0.0, [1.0, 0.0], 3.0, &mut [], &mut |s| {
            segs.push(*s)
        })
        .unwrap();
    let pts = sample_uniform(&segs, 0.1);
    assert_eq!(pts.len(), 31);
    for (t, y) in pts {
        assert!((y[0] - t.cos()).abs() < 1e-7);
    }
}

/// RODAS4 with a fixed step (h0 = h_max = h, tolerances loose enough that nothing is rejected).
fn rodas_fixed_error(h: f64) -> f64 {
    let opts = Dopri5Options {
        rtol: 1.0,
        atol: 1.0,
        h0: h,
        h_max: h,
        ..Default::default()
    };
    let mut st = Rodas4::new(&oscillator, 0.0, [1.0, 0.0], 2.0, opts).unwrap();
    let mut y = [1.0, 0.0];
    while st.t() < 2.0 {
        y = Stepper::step(&mut st, &oscillator, 2.0).unwrap().y1;
    }
    assert_eq!(st.stats().rejected_steps, 0);
    ((y[0] - 2f64.cos()).powi(2) + (y[1] + 2f64.sin()).powi(2)).sqrt()
}

#[test]
fn rodas4_is_fourth_order() {
    let e1 = rodas_fixed_error(0.04);
    let e2 = rodas_fixed_error(0.02);
    let order = (e1 / e2).log2();
    assert!((order - 4.0).abs() < 0.15, "order {order}");
}

/// A stiff linear system whose solution is known: `y0' = −y0`, `y1' = 50 y0 − 1e4 y1` from
/// `(1, 1)`: `y0 = e^−t`, `y1 = c e^−t + (1 − c) e^−1e4 t` with `c = 50/(1e4 − 1)`. An explicit
/// method's step is held below 3.3e-4 by stability long after the fast mode has died out.
fn stiff(_t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
    dy[0] = -y[0];
    dy[1] = 50.0 * y[0] - 1e4 * y[1];
}

fn stiff_exact(t: f64) -> [f64; 2] {
    let c = 50.0 / (1e4 - 1.0);
    [(-t).exp(), c * (-t).exp() + (1.0 - c) * (-1e4 * t).exp()]
}

#[test]
fn rodas4_follows_a_stiff_system_in_a_fraction_of_dopri5s_steps() {
    let opts = Dopri5Options::tolerances(1e-8, 1e-12);
    let t_end = 10.0;
    let mut ro = Rodas4::new(&stiff, 0.0, [1.0, 1.0], t_end, opts).unwrap();
    let mut worst: f64 = 0.0;
    while ro.t() < t_end {
        let seg = *Stepper::step(&mut ro, &stiff, t_end).unwrap();
        // The step's end and its interpolant inside it, against the exact solution (relative
        // to the solution's size, once the fast transient is over).
        if seg.t0 > 1e-2 {
            for t in [seg.t0 + 0.5 * (seg.t1 - seg.t0), seg.t1] {
                let (y, e) = (seg.eval(t), stiff_exact(t));
                worst = worst.max(
                    ((y[0] - e[0]) / e[0])
                        .abs()
                        .max(((y[1] - e[1]) / e[1]).abs()),
                );
            }
        }
    }
    assert!(worst < 1e-6, "largest relative error {worst:e}");
    let dp = opts
        .integrate(&stiff, 0.0, [1.0, 1.0], t_end, &mut [], &mut |_| {})
        .unwrap();
    assert_relative_eq!(dp.y[0], stiff_exact(t_end)[0], max_relative = 1e-6);
    let (r, d) = (ro.stats().accepted_steps, dp.stats.accepted_steps);
    assert!(r * 20 < d, "RODAS4 {r} steps, DOPRI5 {d}");
}

#[test]
fn rodas4_agrees_with_dopri5_on_van_der_pol() {
    // Mildly stiff (mu = 10 in `vdp`'s scaling is not stiff; the same problem either way): the
    // two methods, independent in every coefficient, agree to their tolerances.
    let opts = Dopri5Options::tolerances(1e-10, 1e-12);
    let mut ro = Rodas4::new(&vdp, 0.0, [2.0, 0.0], 2.0, opts).unwrap();
    let mut y = [0.0; 2];
    while ro.t() < 2.0 {
        y = Stepper::step(&mut ro, &vdp, 2.0).unwrap().y1;
    }
    let dp = opts
        .integrate(&vdp, 0.0, [2.0, 0.0], 2.0, &mut [], &mut |_| {})
        .unwrap();
    assert_relative_eq!(y[0], dp.y[0], max_relative = 1e-7);
    assert_relative_eq!(y[1], dp.y[1], max_relative = 1e-7);
}

/// Van der Pol (mu = 5) in the first two of `N` states; the rest is padding.
struct PaddedVdp<const N: usize>;

impl<const N: usize> OdeSystem<N> for PaddedVdp<N> {
    fn rhs(&self, _t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        dy.fill(0.0);
        dy[0] = y[1];
        dy[1] = 5.0 * (1.0 - y[0] * y[0]) * y[1] - y[0];
    }
    fn is_padding(&self, i: usize) -> bool {
        i >= 2
    }
}

#[test]
fn padding_does_not_change_the_steps_of_either_adaptive_solver() {
    // The error norms are RMS over the live states: the same system carried in 2, 5 or 12
    // states takes the same steps to the same bits (before, the norm divided by N).
    let opts = Dopri5Options::tolerances(1e-8, 1e-10);
    fn pad<const N: usize>(y: [f64; 2]) -> [f64; N] {
        let mut o = [0.0; N];
        o[..2].copy_from_slice(&y);
        o
    }
    let dopri = |y: [f64; 2]| {
        let d2 = opts
            .integrate(&PaddedVdp::<2>, 0.0, y, 10.0, &mut [], &mut |_| {})
            .unwrap();
        let d5 = opts
            .integrate(
                &PaddedVdp::<5>,
                0.0,
                pad::<5>(y),
                10.0,
                &mut [],
                &mut |_| {},
            )
            .unwrap();
        let d12 = opts
            .integrate(
                &PaddedVdp::<12>,
                0.0,
                pad::<12>(y),
                10.0,
                &mut [],
                &mut |_| {},
            )
            .unwrap();
        assert_eq!(d2.stats, d5.stats);
        assert_eq!(d2.stats, d12.stats);
        assert_eq!(d2.y[..], d5.y[..2]);
        assert_eq!(d2.y[..], d12.y[..2]);
        assert!(d12.y[2..].iter().all(|v| *v == 0.0));
    };
    dopri([2.0, 0.0]);
    fn rodas<const N: usize>(opts: Dopri5Options) -> (Stats, [f64; 2]) {
        let mut y0 = [0.0; N];
        y0[0] = 2.0;
        let mut st = Rodas4::new(&PaddedVdp::<N>, 0.0, y0, 2.0, opts).unwrap();
        while st.t() < 2.0 {
            st.step(&PaddedVdp::<N>, 2.0).unwrap();
        }
        (st.stats(), [st.y()[0], st.y()[1]])
    }
    assert_eq!(rodas::<2>(opts), rodas::<7>(opts));
}
