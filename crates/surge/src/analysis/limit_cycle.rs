//! Limit cycles by a Poincaré section: the surge cycle's period, amplitude and flow reversal.

use super::equilibrium::{Equilibrium, equilibrium};
use crate::error::{Result, SurgeError, require_finite, require_positive};
use crate::model::{Characteristic, Greitzer};
use crate::ode::{
    Direction, Dopri5, Dopri5Options, Event, EventDetector, Integrator, OdeSystem, Stats,
};

/// How to search for a limit cycle.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimitCycleOptions {
    /// Give up after this time.
    pub t_max: f64,
    /// Section crossings before this time are ignored (transient).
    pub t_transient: f64,
    /// Converged when successive return points (psi on the section) differ by less than this.
    pub tol: f64,
    /// Converged to the equilibrium when a return point is this close to it.
    pub equilibrium_tol: f64,
    /// Integrator tolerances.
    pub solver: Dopri5Options,
}

impl Default for LimitCycleOptions {
    fn default() -> Self {
        LimitCycleOptions {
            t_max: 5000.0,
            t_transient: 0.0,
            tol: 1e-8,
            equilibrium_tol: 1e-7,
            solver: Dopri5Options::tolerances(1e-10, 1e-12),
        }
    }
}

/// A converged limit cycle.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LimitCycle {
    /// Period (time between returns to the section).
    pub period: f64,
    /// Smallest flow on the cycle.
    pub phi_min: f64,
    /// Largest flow on the cycle.
    pub phi_max: f64,
    /// Smallest pressure rise on the cycle.
    pub psi_min: f64,
    /// Largest pressure rise on the cycle.
    pub psi_max: f64,
    /// Half the peak-to-peak flow swing, `(phi_max − phi_min)/2`.
    pub phi_amplitude: f64,
    /// Half the peak-to-peak pressure swing.
    pub psi_amplitude: f64,
    /// `phi_min < 0`: the flow reverses (deep surge).
    pub flow_reversal: bool,
    /// Section crossings used.
    pub crossings: usize,
    /// Time at which the return map had converged.
    pub t_converged: f64,
    /// Last change of the return point.
    pub residual: f64,
    /// A point on the cycle (its section crossing): `[phi, psi]`.
    pub section_point: [f64; 2],
}

/// What the trajectory does in the long run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "outcome", rename_all = "snake_case")]
pub enum LimitCycleOutcome {
    /// It settles on a limit cycle.
    LimitCycle {
        /// The cycle.
        cycle: LimitCycle,
        /// The (unstable) equilibrium inside it.
        equilibrium: Equilibrium,
        /// Solver counters.
        stats: Stats,
    },
    /// It converges to the (stable) equilibrium.
    Equilibrium {
        /// The equilibrium.
        equilibrium: Equilibrium,
        /// Time at which it was within `equilibrium_tol`.
        t: f64,
        /// Solver counters.
        stats: Stats,
    },
}

#[derive(Clone, Copy)]
struct Extremes {
    phi_min: f64,
    phi_max: f64,
    psi_min: f64,
    psi_max: f64,
}

impl Extremes {
    fn new() -> Self {
        Extremes {
            phi_min: f64::INFINITY,
            phi_max: f64::NEG_INFINITY,
            psi_min: f64::INFINITY,
            psi_max: f64::NEG_INFINITY,
        }
    }
    fn add(&mut self, y: &[f64; 2]) {
        self.phi_min = self.phi_min.min(y[0]);
        self.phi_max = self.phi_max.max(y[0]);
        self.psi_min = self.psi_min.min(y[1]);
        self.psi_max = self.psi_max.max(y[1]);
    }
}

/// Integrate from `y0` and classify the long-run behaviour. The section is `phi = phi_eq`
/// crossed with rising flow; the cycle's extremes are located by events on `phi' = 0` and
/// `psi' = 0` during its last period.
///
/// ```
/// use surge::analysis::{find_limit_cycle, throttle_for, LimitCycleOptions, LimitCycleOutcome};
/// use surge::model::{Cubic, Greitzer};
/// let eq = throttle_for(&Cubic::default(), 0.4).unwrap();
/// let m = Greitzer::new(Cubic::default(), 0.8, eq.g).unwrap();
/// let out = find_limit_cycle(&m, [0.41, 0.6746], &LimitCycleOptions::default()).unwrap();
/// assert!(matches!(out, LimitCycleOutcome::LimitCycle { .. }));
/// ```
pub fn find_limit_cycle<C: Characteristic + Clone>(
    model: &Greitzer<C>,
    y0: [f64; 2],
    opts: &LimitCycleOptions,
) -> Result<LimitCycleOutcome> {
    require_finite("phi0", y0[0])?;
    require_finite("psi0", y0[1])?;
    require_positive("t_max", opts.t_max)?;
    require_positive("tol", opts.tol)?;
    require_positive("equilibrium_tol", opts.equilibrium_tol)?;
    let eq = equilibrium(&model.characteristic, model.throttle.g)?;
    // Started on an unstable equilibrium the trajectory never leaves it (a fixed point): that
    // says nothing about a limit cycle, so it is refused rather than reported as convergence.
    let j = super::stability::jacobian(model, eq.phi, eq.psi);
    let on_eq = (y0[0] - eq.phi).abs().max((y0[1] - eq.psi).abs()) < opts.equilibrium_tol;
    if on_eq && j[0][0] + j[1][1] > 0.0 {
        return Err(crate::error::SurgeError::InvalidData {
            name: "phi0, psi0".into(),
            reason: format!(
                "({}, {}) is the equilibrium itself, which is unstable: a trajectory from exactly there stays there; start off it (e.g. phi0 = {})",
                y0[0],
                y0[1],
                eq.phi + 0.01
            ),
        });
    }
    let section = |_t: f64, y: &[f64; 2]| y[0] - eq.phi;
    let dphi = |t: f64, y: &[f64; 2]| {
        let mut d = [0.0; 2];
        model.rhs(t, y, &mut d);
        d[0]
    };
    let dpsi = |t: f64, y: &[f64; 2]| {
        let mut d = [0.0; 2];
        model.rhs(t, y, &mut d);
        d[1]
    };
    let events = [
        Event::new(&section, Direction::Rising, false),
        Event::new(&dphi, Direction::Either, false),
        Event::new(&dpsi, Direction::Either, false),
    ];
    let mut stepper = Dopri5::new(model, 0.0, y0, opts.t_max, opts.solver)?;
    let mut detector = EventDetector::new(&events, 0.0, &y0);
    let mut hits = Vec::new();
    let mut crossings: Vec<(f64, f64)> = Vec::new();
    let mut extremes = Extremes::new();
    let mut last_residual = f64::INFINITY;
    let dist = |y: &[f64; 2]| (y[0] - eq.phi).abs().max((y[1] - eq.psi).abs());
    while stepper.t() < opts.t_max {
        let seg = *stepper.step(model, opts.t_max)?;
        hits.clear();
        detector.process(&events, &seg, &mut hits);
        for hit in &hits {
            if hit.index != 0 {
                extremes.add(&hit.y);
                continue;
            }
            if hit.t < opts.t_transient {
                continue;
            }
            if dist(&hit.y) < opts.equilibrium_tol {
                return Ok(LimitCycleOutcome::Equilibrium {
                    equilibrium: eq,
                    t: hit.t,
                    stats: stepper.stats(),
                });
            }
            crossings.push((hit.t, hit.y[1]));
            let n = crossings.len();
            if n >= 3 {
                let residual = (crossings[n - 1].1 - crossings[n - 2].1).abs();
                let p1 = crossings[n - 1].0 - crossings[n - 2].0;
                let p0 = crossings[n - 2].0 - crossings[n - 3].0;
                last_residual = residual;
                let scale = 1.0 + hit.y[1].abs();
                if residual < opts.tol * scale && (p1 - p0).abs() < opts.tol * (1.0 + p1) * 100.0 {
                    // The last period's extremes include the section point itself.
                    extremes.add(&hit.y);
                    let e = extremes;
                    return Ok(LimitCycleOutcome::LimitCycle {
                        cycle: LimitCycle {
                            period: p1,
                            phi_min: e.phi_min,
                            phi_max: e.phi_max,
                            psi_min: e.psi_min,
                            psi_max: e.psi_max,
                            phi_amplitude: 0.5 * (e.phi_max - e.phi_min),
                            psi_amplitude: 0.5 * (e.psi_max - e.psi_min),
                            flow_reversal: e.phi_min < 0.0,
                            crossings: n,
                            t_converged: hit.t,
                            residual,
                            section_point: hit.y,
                        },
                        equilibrium: eq,
                        stats: stepper.stats(),
                    });
                }
            }
            // A new period starts at this crossing.
            extremes = Extremes::new();
            extremes.add(&hit.y);
        }
        extremes.add(&seg.y1);
        if dist(&seg.y1) < opts.equilibrium_tol * 1e-2 {
            return Ok(LimitCycleOutcome::Equilibrium {
                equilibrium: eq,
                t: seg.t1,
                stats: stepper.stats(),
            });
        }
    }
    Err(SurgeError::LimitCycleNotConverged {
        t: stepper.t(),
        crossings: crossings.len(),
        residual: last_residual,
    })
}

/// One period of a converged cycle as `points + 1` states, evenly spaced in time, from its section
/// point (for drawing it, e.g. on a map).
///
/// ```
/// use surge::analysis::{cycle_orbit, find_limit_cycle, throttle_for, LimitCycleOptions, LimitCycleOutcome};
/// use surge::model::{Cubic, Greitzer};
/// let eq = throttle_for(&Cubic::default(), 0.4).unwrap();
/// let m = Greitzer::new(Cubic::default(), 0.8, eq.g).unwrap();
/// let LimitCycleOutcome::LimitCycle { cycle, .. } = find_limit_cycle(&m, [0.41, 0.6746], &LimitCycleOptions::default()).unwrap() else { panic!() };
/// let orbit = cycle_orbit(&m, &cycle, 200).unwrap();
/// assert_eq!(orbit.len(), 201);
/// let top = orbit.iter().map(|y| y[0]).fold(f64::MIN, f64::max);
/// assert!((top - cycle.phi_max).abs() < 1e-3);
/// ```
pub fn cycle_orbit<C: Characteristic + Clone>(
    model: &Greitzer<C>,
    cycle: &LimitCycle,
    points: usize,
) -> Result<Vec<[f64; 2]>> {
    if points == 0 {
        return Err(SurgeError::invalid("points", 0.0, "must be at least 1"));
    }
    let mut segs = Vec::new();
    LimitCycleOptions::default().solver.integrate(
        model,
        0.0,
        cycle.section_point,
        cycle.period,
        &mut [],
        &mut |s| segs.push(*s),
    )?;
    let dt = cycle.period / points as f64;
    let mut out: Vec<[f64; 2]> = crate::ode::sample_uniform(&segs, dt)
        .into_iter()
        .map(|p| p.1)
        .collect();
    out.truncate(points + 1);
    Ok(out)
}

/// How an oscillation grows or decays: at each upward crossing of `phi = phi_eq` along a sampled
/// trajectory `(t, [phi, psi])`, the distance `|psi − psi_eq|` from the equilibrium (growing
/// returns: an unstable focus spiralling out to its limit cycle).
///
/// ```
/// use surge::analysis::section_returns;
/// // A spiral out of (0, 0): r = e^{0.1 t}, one turn per 2π.
/// let traj: Vec<(f64, [f64; 2])> = (0..4000).map(|k| {
///     let t = k as f64 * 0.01;
///     let r = (0.1 * t).exp();
///     (t, [r * (t - 1.5).cos(), r * (t - 1.5).sin()])
/// }).collect();
/// let g = section_returns(&traj, 0.0, 0.0);
/// assert!(g.len() >= 5 && g.windows(2).all(|w| w[1] > w[0]));
/// ```
pub fn section_returns(traj: &[(f64, [f64; 2])], phi_eq: f64, psi_eq: f64) -> Vec<f64> {
    traj.windows(2)
        .filter(|w| w[0].1[0] < phi_eq && w[1].1[0] >= phi_eq)
        .map(|w| (w[1].1[1] - psi_eq).abs())
        .collect()
}
