//! Shape-preserving piecewise-cubic Hermite interpolation (PCHIP, Fritsch–Carlson).

use crate::error::{Result, SurgeError};

/// A C¹ piecewise cubic through `(x_i, y_i)` whose slopes are chosen so that it is monotone on
/// every interval where the data are, and never leaves `[min(y_i, y_i+1), max(y_i, y_i+1)]`
/// between two knots (no overshoot). Slopes: the weighted harmonic mean of the neighbouring
/// secants (zero where they differ in sign), the shape-preserving three-point formula at the ends.
///
/// ```
/// use surge::map::Pchip;
/// let p = Pchip::new(vec![0.0, 1.0, 2.0, 3.0], vec![0.0, 1.0, 1.0, 0.5]).unwrap();
/// assert_eq!(p.eval(1.0), 1.0);
/// let v = p.eval(1.5);
/// assert!(v <= 1.0 && v >= 1.0 - 1e-15); // flat data stay flat
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Pchip {
    x: Vec<f64>,
    y: Vec<f64>,
    d: Vec<f64>,
}

impl Pchip {
    /// Interpolate strictly increasing, finite `x` (at least two points) and finite `y`.
    pub fn new(x: Vec<f64>, y: Vec<f64>) -> Result<Self> {
        let n = x.len();
        if n < 2 || y.len() != n {
            return Err(SurgeError::InvalidData {
                name: "pchip".into(),
                reason: format!(
                    "needs at least two points and as many y as x ({n} x, {} y)",
                    y.len()
                ),
            });
        }
        if let Some(i) = (0..n).find(|&i| !x[i].is_finite() || !y[i].is_finite()) {
            return Err(SurgeError::InvalidData {
                name: "pchip".into(),
                reason: format!("point {} is not finite ({}, {})", i + 1, x[i], y[i]),
            });
        }
        if let Some(i) = (1..n).find(|&i| !(x[i] > x[i - 1])) {
            return Err(SurgeError::InvalidData {
                name: "pchip".into(),
                reason: format!(
                    "x is not strictly increasing at point {}: {} after {}",
                    i + 1,
                    x[i],
                    x[i - 1]
                ),
            });
        }
        let h: Vec<f64> = (0..n - 1).map(|i| x[i + 1] - x[i]).collect();
        let del: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
        let mut d = vec![0.0; n];
        if n == 2 {
            d[0] = del[0];
            d[1] = del[0];
        } else {
            for k in 1..n - 1 {
                if del[k - 1] * del[k] > 0.0 {
                    let w1 = 2.0 * h[k] + h[k - 1];
                    let w2 = h[k] + 2.0 * h[k - 1];
                    d[k] = (w1 + w2) / (w1 / del[k - 1] + w2 / del[k]);
                }
            }
            d[0] = end_slope(h[0], h[1], del[0], del[1]);
            d[n - 1] = end_slope(h[n - 2], h[n - 3], del[n - 2], del[n - 3]);
        }
        Ok(Pchip { x, y, d })
    }

    /// The knots.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The values at the knots.
    pub fn y(&self) -> &[f64] {
        &self.y
    }

    /// The slopes at the knots.
    pub fn slopes(&self) -> &[f64] {
        &self.d
    }

    #[inline]
    fn segment(&self, t: f64) -> usize {
        // The last knot index i with x[i] <= t, kept inside [0, n-2].
        let n = self.x.len();
        let i = self.x.partition_point(|&xi| xi <= t);
        i.saturating_sub(1).min(n - 2)
    }

    /// Value and slope at `t` (the end cubics continue outside the knots).
    #[inline]
    pub fn eval_with_slope(&self, t: f64) -> (f64, f64) {
        let i = self.segment(t);
        let h = self.x[i + 1] - self.x[i];
        let s = (t - self.x[i]) / h;
        let (y0, y1, d0, d1) = (self.y[i], self.y[i + 1], self.d[i] * h, self.d[i + 1] * h);
        // Hermite basis in s.
        let s2 = s * s;
        let s3 = s2 * s;
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        let v = h00 * y0 + h10 * d0 + h01 * y1 + h11 * d1;
        let dh00 = 6.0 * s2 - 6.0 * s;
        let dh10 = 3.0 * s2 - 4.0 * s + 1.0;
        let dh01 = -6.0 * s2 + 6.0 * s;
        let dh11 = 3.0 * s2 - 2.0 * s;
        let dv = (dh00 * y0 + dh10 * d0 + dh01 * y1 + dh11 * d1) / h;
        (v, dv)
    }

    /// Value at `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> f64 {
        self.eval_with_slope(t).0
    }
}

/// The shape-preserving one-sided three-point slope at an end (as in Fritsch–Carlson / MATLAB's
/// `pchip`): the quadratic's slope, set to zero when it has the wrong sign, capped at three times
/// the end secant when the secants change sign.
fn end_slope(h0: f64, h1: f64, del0: f64, del1: f64) -> f64 {
    let d = ((2.0 * h0 + h1) * del0 - h0 * del1) / (h0 + h1);
    if d.signum() != del0.signum() || del0 == 0.0 {
        0.0
    } else if del0.signum() != del1.signum() && d.abs() > 3.0 * del0.abs() {
        3.0 * del0
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_a_line_exactly_and_is_c1_at_knots() {
        let x = vec![0.0, 0.5, 1.5, 2.0];
        let y: Vec<f64> = x.iter().map(|v| 3.0 * v - 1.0).collect();
        let p = Pchip::new(x, y).unwrap();
        for t in [0.1, 0.7, 1.9] {
            let (v, dv) = p.eval_with_slope(t);
            assert!((v - (3.0 * t - 1.0)).abs() < 1e-14);
            assert!((dv - 3.0).abs() < 1e-13);
        }
        let (a, da) = p.eval_with_slope(0.5 - 1e-12);
        let (b, db) = p.eval_with_slope(0.5 + 1e-12);
        assert!((a - b).abs() < 1e-10 && (da - db).abs() < 1e-9);
    }

    #[test]
    fn rejects_unsorted_and_nan() {
        assert!(Pchip::new(vec![0.0, 0.0], vec![1.0, 2.0]).is_err());
        assert!(Pchip::new(vec![0.0, f64::NAN], vec![1.0, 2.0]).is_err());
        assert!(Pchip::new(vec![0.0], vec![1.0]).is_err());
    }
}
