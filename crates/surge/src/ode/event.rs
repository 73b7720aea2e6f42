//! Event location: a scalar function of the state crossing zero, found on the dense interpolant.

use super::DenseSegment;

/// Which sign changes count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// From negative to positive.
    Rising,
    /// From positive to negative.
    Falling,
    /// Either.
    Either,
}

impl Direction {
    fn accepts(self, before: f64, after: f64) -> bool {
        match self {
            Direction::Rising => before < 0.0 && after >= 0.0,
            Direction::Falling => before > 0.0 && after <= 0.0,
            Direction::Either => (before < 0.0 && after >= 0.0) || (before > 0.0 && after <= 0.0),
        }
    }
}

/// An event: `g(t, y) = 0` crossed in `direction`; `terminal` stops the solve there.
///
/// ```
/// use surge::ode::{Direction, Dopri5Options, Event, Integrator, StopReason};
/// // y' = 1 from y = 0: y crosses 0.5 at t = 0.5.
/// let f = |_t: f64, _y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = 1.0;
/// let g = |_t: f64, y: &[f64; 1]| y[0] - 0.5;
/// let mut ev = [Event::new(&g, Direction::Rising, true)];
/// let sol = Dopri5Options::default().integrate(&f, 0.0, [0.0], 2.0, &mut ev, &mut |_| {}).unwrap();
/// assert!(matches!(sol.stop, StopReason::Event { index: 0, .. }));
/// assert!((sol.t - 0.5).abs() < 1e-12);
/// ```
pub struct Event<'a, const N: usize> {
    /// The event function.
    pub g: &'a dyn Fn(f64, &[f64; N]) -> f64,
    /// Which crossings count.
    pub direction: Direction,
    /// Stop the solve at the first counted crossing.
    pub terminal: bool,
}

impl<'a, const N: usize> Event<'a, N> {
    /// A new event.
    pub fn new(g: &'a dyn Fn(f64, &[f64; N]) -> f64, direction: Direction, terminal: bool) -> Self {
        Event {
            g,
            direction,
            terminal,
        }
    }
}

/// A located event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventHit<const N: usize> {
    /// Index of the event in the list.
    pub index: usize,
    /// Time of the crossing.
    pub t: f64,
    /// State at the crossing (from the interpolant).
    pub y: [f64; N],
}

/// Keeps the event functions' values at the end of the last step and finds crossings in the next.
#[derive(Debug, Clone)]
pub struct EventDetector {
    last: Vec<f64>,
    next: Vec<f64>,
}

impl EventDetector {
    /// Evaluate every event at the start point.
    pub fn new<const N: usize>(events: &[Event<'_, N>], t0: f64, y0: &[f64; N]) -> Self {
        let last: Vec<f64> = events.iter().map(|e| (e.g)(t0, y0)).collect();
        EventDetector {
            next: vec![0.0; last.len()],
            last,
        }
    }

    /// Override the remembered value of event `index` (e.g. after a mode switch at its zero,
    /// to say which side the trajectory now leaves towards).
    pub fn set_last(&mut self, index: usize, value: f64) {
        self.last[index] = value;
    }

    /// Look for crossings inside `seg`. Pushes every counted crossing up to (and including)
    /// the first terminal one onto `hits`, in time order, and returns that terminal hit.
    pub fn process<const N: usize>(
        &mut self,
        events: &[Event<'_, N>],
        seg: &DenseSegment<N>,
        hits: &mut Vec<EventHit<N>>,
    ) -> Option<EventHit<N>> {
        if !self.crossed(events, seg.t1, &seg.y1) {
            return None;
        }
        self.locate(events, seg, hits)
    }

    /// Evaluate every event at a step's end `(t1, y1)`: whether any crossed inside the step
    /// (then [`EventDetector::locate`] finds where, on the step's interpolant); if none did, the
    /// end becomes the reference for the next step. A stepper whose interpolant costs work
    /// builds it only when this says so.
    pub fn crossed<const N: usize>(
        &mut self,
        events: &[Event<'_, N>],
        t1: f64,
        y1: &[f64; N],
    ) -> bool {
        let mut any = false;
        for (i, ev) in events.iter().enumerate() {
            let after = (ev.g)(t1, y1);
            self.next[i] = after;
            any |= ev.direction.accepts(self.last[i], after);
        }
        if !any {
            std::mem::swap(&mut self.last, &mut self.next);
        }
        any
    }

    /// After [`EventDetector::crossed`] said yes: the crossings inside `seg`, as
    /// [`EventDetector::process`] returns them.
    ///
    /// ```
    /// use surge::ode::{DenseSegment, Direction, Event, EventDetector};
    /// let g = |_t: f64, y: &[f64; 1]| y[0] - 0.5;
    /// let events = [Event::new(&g, Direction::Either, true)];
    /// // y = t on [0, 1]: a straight interpolant.
    /// let seg = DenseSegment { t0: 0.0, t1: 1.0, h: 1.0, y0: [0.0], y1: [1.0], r: [[0.0], [1.0], [0.0], [0.0], [0.0]] };
    /// let mut d = EventDetector::new(&events, 0.0, &[0.0]);
    /// assert!(d.crossed(&events, 1.0, &[1.0]));
    /// let hit = d.locate(&events, &seg, &mut Vec::new()).unwrap();
    /// assert!((hit.t - 0.5).abs() < 1e-12);
    /// ```
    pub fn locate<const N: usize>(
        &mut self,
        events: &[Event<'_, N>],
        seg: &DenseSegment<N>,
        hits: &mut Vec<EventHit<N>>,
    ) -> Option<EventHit<N>> {
        // No allocation unless something crossed.
        let mut found: Vec<EventHit<N>> = Vec::new();
        for (i, ev) in events.iter().enumerate() {
            let before = self.last[i];
            let after = self.next[i];
            if ev.direction.accepts(before, after) {
                let f = |t: f64| (ev.g)(t, &seg.eval(t));
                let t = find_root(
                    &f,
                    seg.t0,
                    before,
                    seg.t1,
                    after,
                    1e-13 * seg.t1.abs().max(1.0),
                );
                found.push(EventHit {
                    index: i,
                    t,
                    y: seg.eval(t),
                });
            }
        }
        found.sort_by(|a, b| a.t.total_cmp(&b.t));
        let mut terminal = None;
        for hit in found {
            hits.push(hit);
            if events[hit.index].terminal {
                terminal = Some(hit);
                break;
            }
        }
        match terminal {
            Some(hit) => {
                // Values at the stop become the new reference (event function values at the event).
                for (i, ev) in events.iter().enumerate() {
                    self.last[i] = (ev.g)(hit.t, &hit.y);
                }
                // The terminal function sits at zero; keep the side it crossed to.
                self.last[hit.index] = match events[hit.index].direction {
                    Direction::Rising => f64::MIN_POSITIVE,
                    Direction::Falling => -f64::MIN_POSITIVE,
                    Direction::Either => 0.0,
                };
                Some(hit)
            }
            None => {
                std::mem::swap(&mut self.last, &mut self.next);
                None
            }
        }
    }
}

/// Brent's method for a root of `f` on `[a, b]` where `f(a) = fa` and `f(b) = fb` differ in sign
/// (or one is zero). Returns the root to within `tol` in `t`.
///
/// ```
/// let f = |x: f64| x * x - 2.0;
/// let r = surge::ode::find_root(&f, 0.0, -2.0, 2.0, 2.0, 1e-14);
/// assert!((r - 2f64.sqrt()).abs() < 1e-13);
/// ```
pub fn find_root(f: &dyn Fn(f64) -> f64, a: f64, fa: f64, b: f64, fb: f64, tol: f64) -> f64 {
    let (mut a, mut fa, mut b, mut fb) = (a, fa, b, fb);
    if fa == 0.0 {
        return a;
    }
    if fb == 0.0 {
        return b;
    }
    let mut c = a;
    let mut fc = fa;
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if (fb > 0.0) == (fc > 0.0) {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return b;
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            let min1 = 3.0 * xm * q - (tol1 * q).abs();
            let min2 = (e * q).abs();
            if 2.0 * p < min1.min(min2) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b);
    }
    b
}
