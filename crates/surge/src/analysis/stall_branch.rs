//! The 3-state model's equilibria — without stall (`J = 0`) and in rotating stall
//! (`J = 4 (1 − x²)`) — with their eigenvalues, and the stability of surge cycles against stall.

use super::bifurcation::BranchPoint;
use super::stability::Complex;
use crate::error::{Result, SurgeError};
use crate::model::{Characteristic, MooreGreitzer3};
use crate::ode::{Dopri5Options, Integrator, OdeSystem, find_root};

/// An equilibrium of the 3-state model and its eigenvalues.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Mg3Equilibrium {
    /// `(phi, psi, J)`.
    pub state: [f64; 3],
    /// The eigenvalues of the Jacobian.
    pub eigenvalues: [Complex; 3],
    /// Every eigenvalue has a negative real part.
    pub stable: bool,
}

/// The eigenvalues of a 3×3 matrix (its characteristic polynomial's roots: one real root by
/// bracketing, the other two from the deflated quadratic).
///
/// ```
/// use surge::analysis::eigenvalues3;
/// let e = eigenvalues3(&[[2.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]);
/// let re: Vec<f64> = e.iter().map(|c| c.re).collect();
/// assert!(re.iter().any(|r| (r - 2.0).abs() < 1e-12));
/// assert!(e.iter().filter(|c| (c.im.abs() - 1.0).abs() < 1e-12).count() == 2);
/// ```
pub fn eigenvalues3(a: &[[f64; 3]; 3]) -> [Complex; 3] {
    let tr = a[0][0] + a[1][1] + a[2][2];
    let minors = a[0][0] * a[1][1] - a[0][1] * a[1][0] + a[0][0] * a[2][2] - a[0][2] * a[2][0]
        + a[1][1] * a[2][2]
        - a[1][2] * a[2][1];
    let det = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
    // λ³ − tr λ² + minors λ − det
    let p = |l: f64| ((l - tr) * l + minors) * l - det;
    let r = 1.0 + tr.abs().max(minors.abs()).max(det.abs());
    let root = find_root(&p, -r, p(-r), r, p(r), 1e-15 * r);
    // Deflate: λ² + b λ + c with b = root − tr, c = minors + root b.
    let b = root - tr;
    let c = minors + root * b;
    let disc = b * b - 4.0 * c;
    let (z1, z2) = if disc >= 0.0 {
        let s = disc.sqrt();
        (
            Complex {
                re: 0.5 * (-b + s),
                im: 0.0,
            },
            Complex {
                re: 0.5 * (-b - s),
                im: 0.0,
            },
        )
    } else {
        let s = (-disc).sqrt();
        (
            Complex {
                re: -0.5 * b,
                im: 0.5 * s,
            },
            Complex {
                re: -0.5 * b,
                im: -0.5 * s,
            },
        )
    };
    [Complex { re: root, im: 0.0 }, z1, z2]
}

fn with_eigenvalues(m: &MooreGreitzer3, state: [f64; 3]) -> Mg3Equilibrium {
    let e = eigenvalues3(&m.jacobian(&state));
    Mg3Equilibrium {
        state,
        eigenvalues: e,
        stable: e.iter().all(|z| z.re < 0.0),
    }
}

/// The equilibrium without stall (`J = 0`) of the model's throttle.
pub fn unstalled_equilibrium(m: &MooreGreitzer3) -> Result<Mg3Equilibrium> {
    let eq = super::equilibrium(&m.equivalent(), m.throttle.g)?;
    Ok(with_eigenvalues(m, [eq.phi, eq.psi, 0.0]))
}

/// The rotating-stall equilibrium of the model's throttle, where the throttle line crosses the
/// stalled characteristic `psi_c(phi) − 3 H x (1 − x²)` (`J = 4 (1 − x²) > 0`, so `0 < phi < 2W`);
/// `None` if it does not.
pub fn stall_equilibrium(m: &MooreGreitzer3) -> Result<Option<Mg3Equilibrium>> {
    let c = &m.cubic;
    let g = m.throttle.g;
    let stalled = |phi: f64| {
        let x = phi / c.w - 1.0;
        c.psi_c(phi) - 3.0 * c.h * x * (1.0 - x * x)
    };
    let f = |phi: f64| stalled(phi) - (phi / g) * (phi / g);
    let (lo, hi) = (1e-9, 2.0 * c.w - 1e-9);
    const N: usize = 400;
    let mut a = lo;
    for i in 1..=N {
        let b = lo + (hi - lo) * i as f64 / N as f64;
        if f(a) * f(b) < 0.0 {
            let phi = find_root(&f, a, f(a), b, f(b), 1e-15);
            let psi = stalled(phi);
            if !(psi > 0.0) {
                return Err(SurgeError::invalid(
                    "g",
                    g,
                    "the stall equilibrium has a negative pressure rise",
                ));
            }
            return Ok(Some(with_eigenvalues(
                m,
                [phi, psi, m.stall_amplitude(phi)],
            )));
        }
        a = b;
    }
    Ok(None)
}

/// The multiplier of a surge cycle of the `J = 0` plane against stall: the cycle's linearisation
/// in `J` is `J' = k (1 − x(t)²) J`, so the multiplier is `exp(k ∮ (1 − x²) dt)`; above 1, a
/// small stall disturbance grows over each cycle.
pub fn stall_multiplier(m: &MooreGreitzer3, cycle: &BranchPoint) -> Result<f64> {
    let two = m.two_state()?.with_throttle(cycle.g)?;
    struct Aug<'a>(&'a crate::model::Greitzer, f64, f64);
    impl OdeSystem<3> for Aug<'_> {
        fn rhs(&self, t: f64, y: &[f64; 3], dy: &mut [f64; 3]) {
            let mut d = [0.0; 2];
            self.0.rhs(t, &[y[0], y[1]], &mut d);
            let x = y[0] / self.1 - 1.0;
            dy[0] = d[0];
            dy[1] = d[1];
            dy[2] = self.2 * (1.0 - x * x);
        }
    }
    let sys = Aug(&two, m.cubic.w, m.stall_rate());
    let sol = Dopri5Options::tolerances(1e-11, 1e-13).integrate(
        &sys,
        0.0,
        [cycle.phi_eq, cycle.psi_section, 0.0],
        cycle.period,
        &mut [],
        &mut |_| {},
    )?;
    Ok(sol.y[2].exp())
}

/// Every Hopf point of the stall branch in `(g_lo, g_hi)`: each sign change of the stall
/// equilibrium's complex pair's real part on a grid of 400, bisected to `1e-12`.
///
/// ```
/// use surge::analysis::stall_hopf_points;
/// use surge::model::MooreGreitzer3;
/// let m = MooreGreitzer3::xiao(2.0, 0.6).unwrap();
/// let pts = stall_hopf_points(&m, 0.05, 0.9).unwrap();
/// assert!(!pts.is_empty());
/// ```
pub fn stall_hopf_points(
    m: &MooreGreitzer3,
    g_lo: f64,
    g_hi: f64,
) -> Result<Vec<(f64, Mg3Equilibrium)>> {
    let re = |g: f64| -> Result<Option<f64>> {
        Ok(stall_equilibrium(&m.with_throttle(g)?)?.and_then(|e| {
            e.eigenvalues
                .iter()
                .filter(|z| z.im != 0.0)
                .map(|z| z.re)
                .reduce(f64::max)
        }))
    };
    const N: usize = 400;
    let mut out = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    for i in 0..=N {
        let g = g_lo + (g_hi - g_lo) * i as f64 / N as f64;
        let r = re(g)?;
        if let (Some((gp, rp)), Some(r)) = (prev, r) {
            if rp * r < 0.0 {
                let (mut lo, mut hi, mut flo) = (gp, g, rp);
                let mut ok = true;
                while hi - lo > 1e-12 {
                    let mid = 0.5 * (lo + hi);
                    match re(mid)? {
                        Some(v) if v * flo > 0.0 => {
                            lo = mid;
                            flo = v;
                        }
                        Some(_) => hi = mid,
                        None => {
                            ok = false;
                            break;
                        }
                    }
                }
                let gh = 0.5 * (lo + hi);
                if ok {
                    if let Some(e) = stall_equilibrium(&m.with_throttle(gh)?)? {
                        out.push((gh, e));
                    }
                }
            }
        }
        prev = r.map(|r| (g, r));
    }
    Ok(out)
}

/// A Hopf point on the stall branch: the throttle in `(g_lo, g_hi)` where the stall
/// equilibrium's complex pair of eigenvalues crosses the imaginary axis, by bisection to `1e-12`;
/// `None` if the branch's stability does not change there through a complex pair.
pub fn stall_hopf_point(
    m: &MooreGreitzer3,
    g_lo: f64,
    g_hi: f64,
) -> Result<Option<(f64, Mg3Equilibrium)>> {
    // the first of them
    Ok(stall_hopf_points(m, g_lo, g_hi)?.into_iter().next())
}
