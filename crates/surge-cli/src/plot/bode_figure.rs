//! The Bode magnitude plot of a linear model (`surge linearize --plot`, the report's linear
//! section).

use super::{BLUE, Figure, Kind};
use crate::output::num;
use anyhow::Result;
use surge::sim::StateSpace;

/// The Bode magnitude of `G(i w)` from input `i` to output `o`, over four decades around the
/// model's poles; frequency in Hz with SI, else in rad per model time unit.
pub fn bode_figure(
    ss: &StateSpace,
    (i, o): (usize, usize),
    title: &str,
    helmholtz_hz: Option<f64>,
) -> Result<Figure> {
    let si = ss.units.time == "s";
    let poles = ss.poles();
    let mags: Vec<f64> = poles
        .iter()
        .map(|p| p.norm())
        .filter(|m| *m > 0.0)
        .collect();
    let lo = mags.iter().copied().fold(f64::INFINITY, f64::min).min(1e9);
    let hi = mags.iter().copied().fold(0.0, f64::max).max(lo);
    let (w0, w1) = (lo / 30.0, hi * 30.0);
    let scale = if si {
        1.0 / (2.0 * std::f64::consts::PI)
    } else {
        1.0
    };
    let mut pts = vec![];
    let n = 600;
    for k in 0..=n {
        let w = w0 * (w1 / w0).powf(k as f64 / n as f64);
        let g = ss.frequency_response(i, o, w)?;
        pts.push(((w * scale).log10(), 20.0 * g.norm().max(1e-300).log10()));
    }
    let x_label = if si {
        "frequency, log10 of Hz"
    } else {
        "frequency, log10 of rad per model time unit"
    };
    let y_unit = format!(
        "|G| (dB of {} per {})",
        ss.units.outputs[o], ss.units.inputs[i]
    );
    let mut fig = Figure::new("bode", title, x_label, &y_unit).add(
        &format!("{} → {}", ss.inputs[i], ss.outputs[o]),
        pts,
        BLUE,
        Kind::Solid,
    );
    if let (true, Some(f)) = (si, helmholtz_hz) {
        fig = fig.vline(f.log10(), &format!("Helmholtz {} Hz", num(f)));
    }
    // Each complex pair's natural frequency, marked.
    for p in poles.iter().filter(|p| p.im > 0.0) {
        let f = p.norm() * scale;
        if si && helmholtz_hz.is_some_and(|h| (f - h).abs() < 1e-3 * h) {
            continue; // the Helmholtz line marks it
        }
        fig = fig.vline(
            f.log10(),
            &format!(
                "pole pair at {} {}",
                num(f),
                if si { "Hz" } else { "rad/unit" }
            ),
        );
    }
    Ok(fig)
}
