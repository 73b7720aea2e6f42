//! RODAS4: Hairer and Wanner's stiffly accurate, L-stable Rosenbrock method of order 4 with an
//! embedded order-3 error estimate (six stages; E. Hairer, G. Wanner, *Solving Ordinary
//! Differential Equations II*, 2nd ed., Springer 1996, §IV.7), in the form of Sandu et al.'s
//! KPP Rosenbrock integrators (coefficients `A`, `C`, `M`, `alpha`, `gamma`).
//!
//! For stiff stretches of a run: where an explicit method's step is held down by stability
//! (a check valve's `sqrt` near zero pressure difference), a Rosenbrock step solves one linear
//! system per stage with the Jacobian (here by finite differences) and takes the steps the
//! accuracy allows. Each step costs `N + 8` evaluations of the right-hand side and one LU
//! factorisation, against DOPRI5's six evaluations.

use super::{DenseSegment, Dopri5Options, OdeSystem, Stats};
use crate::error::{Result, SurgeError};

/// `gamma`, the method's diagonal.
const GAMMA: f64 = 0.25;
/// `A(i, j)`, row by row (`A(2,1)`, `A(3,1)`, `A(3,2)`, ...).
const A: [f64; 15] = [
    1.544,
    0.946_678_528_081_582_6,
    0.255_701_169_898_328_4,
    3.314_825_187_068_521,
    2.896_124_015_972_201,
    0.998_641_913_997_781_7,
    1.221_224_509_226_641,
    6.019_134_481_288_629,
    12.537_083_329_320_87,
    -0.687_886_036_105_895,
    1.221_224_509_226_641,
    6.019_134_481_288_629,
    12.537_083_329_320_87,
    -0.687_886_036_105_895,
    1.0,
];
/// `C(i, j)`, row by row.
const C: [f64; 15] = [
    -5.6688,
    -2.430_093_356_833_875,
    -0.206_359_915_709_191_5,
    -0.107_352_905_815_137_5,
    -9.594_562_251_023_355,
    -20.470_286_148_096_16,
    7.496_443_313_967_647,
    -10.246_804_314_643_52,
    -33.999_903_528_199_05,
    11.708_908_932_061_6,
    8.083_246_795_921_522,
    -7.981_132_988_064_893,
    -31.521_594_328_743_71,
    16.319_305_431_231_36,
    -6.058_818_238_834_054,
];
/// The new solution's weights `M` (stiffly accurate: the last stage's `A` row plus its own).
const M: [f64; 6] = [
    1.221_224_509_226_641,
    6.019_134_481_288_629,
    12.537_083_329_320_87,
    -0.687_886_036_105_895,
    1.0,
    1.0,
];
/// Stage times, as fractions of the step.
const ALPHA: [f64; 6] = [0.0, 0.386, 0.21, 0.63, 1.0, 1.0];
/// `gamma_i = sum_j gamma(i, j)`: the weights of `df/dt` (the system is not autonomous).
const GAMMA_I: [f64; 6] = [0.25, -0.1043, 0.1035, -0.036_200_000_000_000_23, 0.0, 0.0];

/// The RODAS4 stepper: state, derivative, step size, and the last step's interpolant (the cubic
/// Hermite polynomial through both ends and their derivatives).
///
/// ```
/// use surge::ode::{Dopri5Options, Rodas4, Stepper};
/// // Stiff once its fast mode has died out: y0' = −y0, y1' = 50 y0 − 1e4 y1. Followed in a few
/// // hundred steps, where an explicit method is held below h = 3.3e-4 (30,000 steps).
/// let f = |_t: f64, y: &[f64; 2], dy: &mut [f64; 2]| {
///     dy[0] = -y[0];
///     dy[1] = 50.0 * y[0] - 1e4 * y[1];
/// };
/// let mut st = Rodas4::new(&f, 0.0, [1.0, 1.0], 10.0, Dopri5Options::tolerances(1e-8, 1e-12)).unwrap();
/// let mut y = [0.0; 2];
/// while st.t() < 10.0 {
///     y = st.step(&f, 10.0).unwrap().y1;
/// }
/// let c = 50.0 / (1e4 - 1.0); // y1 → c e^−t
/// assert!((y[0] / (-10f64).exp() - 1.0).abs() < 1e-6);
/// assert!((y[1] / (c * (-10f64).exp()) - 1.0).abs() < 1e-6);
/// assert!(st.stats().accepted_steps < 600);
/// ```
#[derive(Debug, Clone)]
pub struct Rodas4<const N: usize> {
    t: f64,
    y: [f64; N],
    f0: [f64; N],
    h: f64,
    opts: Dopri5Options,
    stats: Stats,
    last_rejected: bool,
    segment: DenseSegment<N>,
    t_end: f64,
    /// The last Jacobian's infinity norm (a bound on its eigenvalues' size).
    jac_norm: f64,
    /// `1 /` the number of live states (the norms are RMS over them; padding is skipped).
    inv_live: f64,
}

impl<const N: usize> Rodas4<N> {
    /// A stepper at `(t0, y0)` heading for `t_end` (the tolerances, first step, largest step and
    /// step budget as DOPRI5's).
    pub fn new<S: OdeSystem<N>>(
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        opts: Dopri5Options,
    ) -> Result<Self> {
        opts.validate()?;
        if !t0.is_finite() || !t_end.is_finite() || t_end <= t0 {
            return Err(SurgeError::invalid(
                "t_end",
                t_end,
                "must be finite and after t0",
            ));
        }
        if y0.iter().any(|v| !v.is_finite()) {
            return Err(SurgeError::NonFiniteState { t: t0 });
        }
        let mut s = Rodas4 {
            t: t0,
            y: y0,
            f0: [0.0; N],
            h: 0.0,
            opts,
            stats: Stats::default(),
            last_rejected: false,
            segment: DenseSegment {
                t0,
                t1: t0,
                h: 0.0,
                y0,
                y1: y0,
                r: [[0.0; N]; 5],
            },
            t_end,
            jac_norm: 0.0,
            inv_live: 1.0 / N as f64,
        };
        s.restart(sys, t0, y0, t_end)?;
        Ok(s)
    }

    /// Start again from `(t, y)`: re-evaluates the derivative; keeps the last step size unless it
    /// was never set.
    pub fn restart<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: [f64; N],
        t_end: f64,
    ) -> Result<()> {
        self.t_end = t_end;
        self.t = t;
        self.y = y;
        self.inv_live = super::inv_live_states(sys);
        sys.rhs(t, &y, &mut self.f0);
        self.stats.rhs_evals += 1;
        if self.f0.iter().any(|v| !v.is_finite()) {
            return Err(SurgeError::NonFiniteState { t });
        }
        self.last_rejected = false;
        if self.opts.h0 > 0.0 {
            self.h = self.opts.h0;
        } else if self.h <= 0.0 {
            // A first step from the derivative's size; the controller corrects it at once.
            let (rtol, atol) = (self.opts.rtol, self.opts.atol);
            let mut d = 0.0;
            for i in 0..N {
                let sk = atol + rtol * y[i].abs();
                d += (self.f0[i] / sk).powi(2);
            }
            let d = (d * self.inv_live).sqrt();
            self.h = if d > 1e-10 { 0.01 / d } else { 1e-6 };
        }
        let span = t_end - t;
        if span > 0.0 && self.h > span {
            self.h = span;
        }
        Ok(())
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.t
    }
    /// Current state.
    pub fn y(&self) -> &[f64; N] {
        &self.y
    }
    /// Counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }
    /// The end time it heads for.
    pub fn t_end(&self) -> f64 {
        self.t_end
    }
    /// The interpolant of the last accepted step.
    pub fn dense(&self) -> &DenseSegment<N> {
        &self.segment
    }
    /// The step size the controller proposes next.
    pub fn step_size(&self) -> f64 {
        self.h
    }
    /// Set the step size to try next (a driver switching integrators hands its step on).
    pub fn set_step_size(&mut self, h: f64) {
        if h.is_finite() && h > 0.0 {
            self.h = h;
        }
    }
    /// The last step's `h ‖J‖∞`: where it is below DOPRI5's stability bound, an explicit
    /// step of the same size would be stable.
    pub fn stiffness(&self) -> f64 {
        self.segment.h * self.jac_norm
    }

    /// Take one accepted step, not beyond `t_bound`; returns the step's interpolant.
    pub fn step<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Result<&DenseSegment<N>> {
        const SAFE: f64 = 0.9;
        const FAC_MIN: f64 = 0.2;
        const FAC_MAX: f64 = 6.0;
        let (rtol, atol) = (self.opts.rtol, self.opts.atol);
        let (t, y, f0) = (self.t, self.y, self.f0);
        // The Jacobian (forward differences) and df/dt at the step's start: kept over the
        // step's rejections (the point does not move).
        let mut jac = [[0.0; N]; N];
        let mut fy = [0.0; N];
        let mut columns = 0;
        for j in 0..N {
            if sys.no_rate_depends_on(j) {
                continue;
            }
            columns += 1;
            let d = (f64::EPSILON * y[j].abs().max(1e-5)).sqrt();
            let mut yj = y;
            yj[j] += d;
            let d = yj[j] - y[j];
            sys.rhs(t, &yj, &mut fy);
            for i in 0..N {
                jac[i][j] = (fy[i] - f0[i]) / d;
            }
        }
        // df/dt to second order by forward points only (a breakpoint may lie just behind t):
        // (−3 f(t) + 4 f(t + d) − f(t + 2d)) / 2d; a first-order difference spoils the stiff
        // components at tight tolerances.
        self.jac_norm = jac
            .iter()
            .map(|row| row.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let dt = f64::EPSILON.cbrt() * t.abs().max(1.0);
        let mut f2 = [0.0; N];
        sys.rhs(t + dt, &y, &mut fy);
        sys.rhs(t + 2.0 * dt, &y, &mut f2);
        let mut dfdt = [0.0; N];
        for i in 0..N {
            dfdt[i] = (4.0 * fy[i] - 3.0 * f0[i] - f2[i]) / (2.0 * dt);
        }
        self.stats.rhs_evals += columns + 2;
        // The live states: the linear systems are solved on them alone. Padding has a zero row
        // and column in the Jacobian, so the factors and solutions of the live block are those
        // of the whole matrix, bit for bit (a padding column's pivot is its own diagonal and
        // eliminates nothing; a padding row is never a pivot), and its stages stay zero.
        let mut live = [0usize; N];
        let mut n = 0;
        for i in 0..N {
            if !sys.is_padding(i) {
                live[n] = i;
                n += 1;
            }
        }
        let mut nonfinite = false;
        loop {
            if self.stats.accepted_steps + self.stats.rejected_steps >= self.opts.max_steps {
                return Err(SurgeError::TooManySteps {
                    t,
                    steps: self.stats.accepted_steps + self.stats.rejected_steps,
                });
            }
            let mut h = self.h;
            if self.opts.h_max > 0.0 {
                h = h.min(self.opts.h_max);
            }
            let mut last = false;
            if t + 1.01 * h >= t_bound {
                h = t_bound - t;
                last = true;
            }
            if h.abs() <= 16.0 * f64::EPSILON * t.abs().max(1.0) {
                if nonfinite {
                    return Err(SurgeError::NonFiniteState { t });
                }
                return Err(SurgeError::StepSizeUnderflow { t, h });
            }
            // (I/(h gamma) − J) on the live states, factorised.
            let mut lu = [[0.0; N]; N];
            for a in 0..n {
                for b in 0..n {
                    lu[a][b] = -jac[live[a]][live[b]];
                }
                lu[a][a] += 1.0 / (h * GAMMA);
            }
            let Some(piv) = lu_factor(&mut lu, n) else {
                self.stats.rejected_steps += 1;
                self.h = h * 0.5;
                self.last_rejected = true;
                continue;
            };
            let mut k = [[0.0; N]; 6];
            for s in 0..6 {
                let row = s * (s.max(1) - 1) / 2;
                let mut ks = if s == 0 {
                    f0
                } else {
                    let mut ys = y;
                    for (j, kj) in k.iter().enumerate().take(s) {
                        let a = A[row + j];
                        for i in 0..N {
                            ys[i] += a * kj[i];
                        }
                    }
                    let mut f = [0.0; N];
                    sys.rhs(t + ALPHA[s] * h, &ys, &mut f);
                    f
                };
                for (j, kj) in k.iter().enumerate().take(s) {
                    let c = C[row + j] / h;
                    for i in 0..N {
                        ks[i] += c * kj[i];
                    }
                }
                if GAMMA_I[s] != 0.0 {
                    let g = h * GAMMA_I[s];
                    for i in 0..N {
                        ks[i] += g * dfdt[i];
                    }
                }
                let mut b = [0.0; N];
                for a in 0..n {
                    b[a] = ks[live[a]];
                }
                lu_solve(&lu, &piv, &mut b, n);
                for a in 0..n {
                    ks[live[a]] = b[a];
                }
                k[s] = ks;
            }
            self.stats.rhs_evals += 5;
            let mut y_new = y;
            for (m, ks) in M.iter().zip(&k) {
                for i in 0..N {
                    y_new[i] += m * ks[i];
                }
            }
            // The embedded solution differs by the last stage (E = e_6).
            let mut err2 = 0.0;
            for i in 0..N {
                let sk = atol + rtol * y[i].abs().max(y_new[i].abs());
                err2 += (k[5][i] / sk).powi(2);
            }
            let err = (err2 * self.inv_live).sqrt();
            if !err.is_finite() {
                nonfinite = true;
                self.stats.rejected_steps += 1;
                self.h = h * FAC_MIN;
                self.last_rejected = true;
                continue;
            }
            let mut fac = (SAFE / err.max(1e-300).powf(0.25)).clamp(FAC_MIN, FAC_MAX);
            if err <= 1.0 {
                if self.last_rejected {
                    fac = fac.min(1.0);
                }
                let t_new = if last { t_bound } else { t + h };
                let mut f1 = [0.0; N];
                sys.rhs(t_new, &y_new, &mut f1);
                self.stats.rhs_evals += 1;
                if f1.iter().any(|v| !v.is_finite()) {
                    nonfinite = true;
                    self.stats.rejected_steps += 1;
                    self.h = h * FAC_MIN;
                    self.last_rejected = true;
                    continue;
                }
                self.stats.accepted_steps += 1;
                self.last_rejected = false;
                // Cubic Hermite: r2 = h f0 − Δ, r3 = 2Δ − h (f0 + f1), r4 = 0.
                let seg = &mut self.segment;
                seg.t0 = t;
                seg.t1 = t_new;
                seg.h = h;
                seg.y0 = y;
                seg.y1 = y_new;
                for i in 0..N {
                    let dy = y_new[i] - y[i];
                    seg.r[0][i] = y[i];
                    seg.r[1][i] = dy;
                    seg.r[2][i] = h * f0[i] - dy;
                    seg.r[3][i] = 2.0 * dy - h * (f0[i] + f1[i]);
                    seg.r[4][i] = 0.0;
                }
                self.t = t_new;
                self.y = y_new;
                self.f0 = f1;
                self.h = h * fac;
                return Ok(&self.segment);
            }
            self.stats.rejected_steps += 1;
            self.last_rejected = true;
            self.h = h * fac.min(1.0);
        }
    }
}

/// LU factorisation with partial pivoting of the leading `n × n` block, in place; `None` for a
/// singular matrix.
fn lu_factor<const N: usize>(a: &mut [[f64; N]; N], n: usize) -> Option<[usize; N]> {
    let mut piv = [0usize; N];
    for k in 0..n {
        let mut p = k;
        let mut best = a[k][k].abs();
        for (i, row) in a.iter().enumerate().take(n).skip(k + 1) {
            if row[k].abs() > best {
                best = row[k].abs();
                p = i;
            }
        }
        if best == 0.0 || !best.is_finite() {
            return None;
        }
        piv[k] = p;
        a.swap(k, p);
        let inv = 1.0 / a[k][k];
        for i in k + 1..n {
            let l = a[i][k] * inv;
            a[i][k] = l;
            if l != 0.0 {
                for j in k + 1..n {
                    a[i][j] -= l * a[k][j];
                }
            }
        }
    }
    Some(piv)
}

/// Solve `A x = b` with [`lu_factor`]'s factors of the leading `n × n` block, the first `n`
/// entries of `b` overwritten by `x`.
fn lu_solve<const N: usize>(lu: &[[f64; N]; N], piv: &[usize; N], b: &mut [f64; N], n: usize) {
    for k in 0..n {
        b.swap(k, piv[k]);
    }
    for i in 0..n {
        let mut s = b[i];
        for j in 0..i {
            s -= lu[i][j] * b[j];
        }
        b[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in i + 1..n {
            s -= lu[i][j] * b[j];
        }
        b[i] = s / lu[i][i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The stiff pair of the type's example, alone and with padding around it.
    struct Stiff;
    impl OdeSystem<2> for Stiff {
        fn rhs(&self, _t: f64, y: &[f64; 2], dy: &mut [f64; 2]) {
            dy[0] = -y[0];
            dy[1] = 50.0 * y[0] - 1e4 * y[1];
        }
    }
    struct Padded;
    impl OdeSystem<5> for Padded {
        fn rhs(&self, _t: f64, y: &[f64; 5], dy: &mut [f64; 5]) {
            *dy = [0.0, -y[1], 0.0, 50.0 * y[1] - 1e4 * y[3], 0.0];
        }
        fn is_padding(&self, i: usize) -> bool {
            i % 2 == 0
        }
    }

    #[test]
    fn padding_changes_no_step_and_no_bit() {
        let opts = Dopri5Options::tolerances(1e-8, 1e-12);
        let mut a = Rodas4::new(&Stiff, 0.0, [1.0, 1.0], 10.0, opts).unwrap();
        let mut b = Rodas4::new(&Padded, 0.0, [0.0, 1.0, 0.0, 1.0, 0.0], 10.0, opts).unwrap();
        while a.t() < 10.0 {
            let ya = a.step(&Stiff, 10.0).unwrap().y1;
            let yb = b.step(&Padded, 10.0).unwrap().y1;
            assert_eq!((ya[0], ya[1]), (yb[1], yb[3]));
            assert_eq!((yb[0], yb[2], yb[4]), (0.0, 0.0, 0.0));
            assert_eq!(a.t(), b.t());
        }
        let (sa, sb) = (a.stats(), b.stats());
        assert_eq!(
            (sa.accepted_steps, sa.rejected_steps),
            (sb.accepted_steps, sb.rejected_steps)
        );
    }

    #[test]
    fn lu_solves_a_pivoted_system() {
        let mut a = [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]];
        let orig = a;
        let piv = lu_factor(&mut a, 3).unwrap();
        let mut b = [3.0, 2.0, 4.0];
        lu_solve(&a, &piv, &mut b, 3);
        for (row, rhs) in orig.iter().zip([3.0, 2.0, 4.0]) {
            let v: f64 = row.iter().zip(&b).map(|(a, x)| a * x).sum();
            assert!((v - rhs).abs() < 1e-14);
        }
    }
}
