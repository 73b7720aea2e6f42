//! The lowest value of a signal over a run, and when: later dips count only when they are
//! lower by more than a tie tolerance, so a repeating cycle reports its first dip (not
//! whichever of equal dips the solver's last digits favour).

/// How much lower a later dip must be to replace the earlier one: `1e-9 + 1e-7 |v|` (far below
/// the six significant digits the outputs print; far above the differences the solver's
/// tolerances leave between the dips of one cycle); 0 before the first sample (`v` infinite).
#[inline]
pub(crate) fn tie(v: f64) -> f64 {
    if v.is_finite() {
        1e-9 + 1e-7 * v.abs()
    } else {
        0.0
    }
}

/// The lowest value seen and when (the first time it was attained, to [`tie`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Lowest {
    /// The value (at most [`tie`] above the lowest sample: a later equal dip keeps the first).
    pub value: f64,
    /// When.
    pub time: f64,
}

impl Default for Lowest {
    fn default() -> Self {
        Lowest {
            value: f64::INFINITY,
            time: 0.0,
        }
    }
}

impl Lowest {
    /// Take a sample; true when it is the new lowest.
    #[inline]
    pub(crate) fn push(&mut self, t: f64, v: f64) -> bool {
        if v < self.value - tie(self.value) {
            *self = Lowest { value: v, time: t };
            return true;
        }
        false
    }
}

/// The lowest value of a signal located between the samples by golden-section search on the
/// dense output (see [`Lowest`] for repeated dips).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct LocatedMin {
    lowest: Lowest,
    /// The sample before the lowest (the bracket's left end).
    before: f64,
    /// Whether the lowest sample waits for the next one to close its bracket.
    pending: bool,
}

impl LocatedMin {
    /// A minimum that starts at a crossing `(t, v)` (nothing before it counts).
    pub(crate) fn from_crossing(t: f64, v: f64) -> Self {
        LocatedMin {
            lowest: Lowest { value: v, time: t },
            before: t,
            pending: false,
        }
    }

    /// Take a sample `(t, v)` after one at `prev` (its time; `None` for the first); `refine`
    /// locates the minimum in a bracket `(a, b)` given the lowest sample. True when this
    /// sample starts a new dip.
    #[inline]
    pub(crate) fn push(
        &mut self,
        t: f64,
        v: f64,
        prev: Option<f64>,
        refine: impl FnOnce((f64, f64), (f64, f64)) -> (f64, f64),
    ) -> bool {
        // The next sample that is not lower by more than the tie closes the dip: its minimum
        // lies between the samples either side of its lowest (both still at hand).
        if self.pending && v >= self.lowest.value - tie(self.lowest.value) {
            self.close(t, refine);
        }
        if self.lowest.push(t, v) {
            self.before = prev.unwrap_or(t);
            self.pending = true;
            return true;
        }
        false
    }

    /// The end of the run: a dip still open is located up to its lowest sample.
    pub(crate) fn end(&mut self, refine: impl FnOnce((f64, f64), (f64, f64)) -> (f64, f64)) {
        if self.pending {
            let t = self.lowest.time;
            self.close(t, refine);
        }
    }

    fn close(&mut self, b: f64, refine: impl FnOnce((f64, f64), (f64, f64)) -> (f64, f64)) {
        self.pending = false;
        let (t, v) = refine((self.before, b), (self.lowest.time, self.lowest.value));
        if v < self.lowest.value {
            self.lowest = Lowest { value: v, time: t };
        }
    }

    /// The value and its time (located once the dip has closed).
    pub(crate) fn get(&self) -> Lowest {
        self.lowest
    }
}

/// The minimum of `f` on `(lo, hi)` by golden-section search, one evaluation per iteration, to
/// 1e-7 of the bracket (the value's error is then of order 1e-14 of its curvature times the
/// bracket squared), no finer than the times' own resolution and in at most 60 iterations; the
/// lowest value evaluated wins, `(t_s, v_s)` (a sample) if none is lower.
pub(crate) fn golden_min(
    f: &dyn Fn(f64) -> f64,
    (mut lo, mut hi): (f64, f64),
    (t_s, v_s): (f64, f64),
) -> (f64, f64) {
    let gr = 0.5 * (5f64.sqrt() - 1.0);
    let tol = (1e-7 * (hi - lo)).max(8.0 * f64::EPSILON * hi.abs().max(lo.abs()));
    let mut best = (t_s, v_s);
    let mut keep = |t: f64, v: f64| {
        if v < best.1 {
            best = (t, v);
        }
        v
    };
    let (mut c, mut d) = (hi - gr * (hi - lo), lo + gr * (hi - lo));
    let (mut fc, mut fd) = (keep(c, f(c)), keep(d, f(d)));
    for _ in 0..60 {
        if hi - lo <= tol {
            break;
        }
        if fc < fd {
            (hi, d, fd) = (d, c, fc);
            c = hi - gr * (hi - lo);
            fc = keep(c, f(c));
        } else {
            (lo, c, fc) = (c, d, fd);
            d = lo + gr * (hi - lo);
            fd = keep(d, f(d));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_repeated_equal_dip_keeps_the_first_and_a_deeper_one_replaces_it() {
        let mut m = Lowest::default();
        assert!(m.push(1.0, 0.5));
        assert!(!m.push(2.0, 0.5 - 1e-12));
        assert_eq!(
            m,
            Lowest {
                value: 0.5,
                time: 1.0
            }
        );
        assert!(m.push(3.0, 0.49));
        assert_eq!(m.time, 3.0);
    }

    #[test]
    fn the_search_ends_on_a_bracket_as_narrow_as_the_times_resolution() {
        // A bracket of a few ULPs at t = 280 (a step squeezed by an event): before, the search
        // never reached its tolerance there and ran for ever.
        let (lo, hi) = (280.0, 280.0 + 4.0 * 280f64 * f64::EPSILON);
        let (t, v) = golden_min(&|t| (t - lo) * (t - lo), (lo, hi), (hi, 1.0));
        assert!((lo..=hi).contains(&t) && v < 1.0);
        let (t, _) = golden_min(&|t| (t - 1.3) * (t - 1.3), (1.0, 2.0), (1.0, 0.09));
        assert!((t - 1.3).abs() < 1e-6, "{t}");
    }

    #[test]
    fn a_dip_is_located_between_its_samples() {
        // v(t) = (t − 1.3)² sampled at integers: the lowest sample is t = 1, the minimum 1.3.
        let f = |t: f64| (t - 1.3) * (t - 1.3);
        let golden = |(a, b): (f64, f64), _s: (f64, f64)| {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..100 {
                let (c, d) = (hi - 0.618 * (hi - lo), lo + 0.618 * (hi - lo));
                if f(c) < f(d) { hi = d } else { lo = c }
            }
            (0.5 * (lo + hi), f(0.5 * (lo + hi)))
        };
        let mut m = LocatedMin::default();
        let mut prev = None;
        for t in [0.0, 1.0, 2.0, 3.0] {
            m.push(t, f(t), prev, golden);
            prev = Some(t);
        }
        let l = m.get();
        assert!((l.time - 1.3).abs() < 1e-6 && l.value < 1e-12, "{l:?}");
    }
}
