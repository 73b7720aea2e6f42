//! `surge map FILE --report DIR`: one self-contained page for a map and its machine.

use super::html::{STYLE, esc};
use crate::map_study::MapStudy;
use crate::output::{num, write_atomic};
use anyhow::{Context, Result};
use std::fmt::Write;
use std::path::{Path, PathBuf};
use surge_scenario::summary::pressure_key;

/// Write `index.html` (inline SVG), `map.svg`, `map.png` and `map.json` into `dir` (created if
/// missing); returns the page's path.
pub fn map_page(st: &MapStudy, dir: &Path) -> Result<PathBuf> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("--report {}: cannot create it", dir.display()))?;
    let fig = crate::plot::map_figure(st, "map");
    let svg = fig.svg()?;
    write_atomic(&dir.join("map.svg"), svg.as_bytes())?;
    crate::plot::write_figure(&fig, &dir.join("map.png"))?;
    write_atomic(
        &dir.join("map.json"),
        (serde_json::to_string_pretty(&st.json)? + "\n").as_bytes(),
    )?;
    let m = &st.map;
    let sc = m.scaling;
    let pk = pressure_key(m.map.pressure);
    let unit = m.map.flow_unit.as_str();
    let mut h = String::new();
    writeln!(
        h,
        "<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>surge — {}</title><style>{STYLE}{}</style></head><body>",
        esc(&m.map.source),
        super::html::figure_font_css()
    )?;
    writeln!(
        h,
        "<h1>Compressor map</h1><p class=\"sub\">{} — {} speed lines, flow in {unit}, {}; surge line {}.</p>",
        esc(&m.map.source),
        m.lines().len(),
        esc(pk),
        if m.map.surge_line.is_some() {
            "from the map"
        } else {
            "through each speed line's peak"
        }
    )?;
    writeln!(
        h,
        "<figure>{svg}<figcaption>Speed lines (PCHIP through the points, markers), the extension left of each surge point to shut-off (dashed: a Moore–Greitzer cubic joining the data with its slope), the surge line{}.</figcaption></figure>",
        if st.op.as_ref().is_some_and(|o| o.cycle.is_some()) {
            ", the operating point and its surge cycle"
        } else {
            ""
        }
    )?;
    writeln!(
        h,
        "<h2>Speed lines</h2><table><thead><tr><th>speed</th><th>points</th><th>surge flow ({unit})</th><th>surge {pk}</th><th>from</th><th>shut-off {pk}</th><th>model onset flow ({unit})</th><th>onset vs surge line</th><th>cubic fit ψc0, H, W ({})</th><th>fit rms</th></tr></thead><tbody>",
        sc.units
    )?;
    for (l, raw) in m.lines().iter().zip(&m.map.lines) {
        let fit = match &l.fit {
            Some(f) => (
                format!(
                    "{}, {}, {}",
                    num(f.cubic.psi_c0),
                    num(f.cubic.h),
                    num(f.cubic.w)
                ),
                format!("{:.2e}", f.rms),
            ),
            None => ("no Moore–Greitzer peak".into(), "–".into()),
        };
        writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td><td class=\"num\">{}{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td></tr>",
            l.speed,
            raw.flow.len(),
            num(sc.flow(l.surge.0)),
            num(sc.pressure(l.surge.1)),
            l.surge_source.as_str(),
            num(sc.pressure(l.extension[0])),
            if l.shut_off_source.is_default() {
                " (default)"
            } else {
                " (given)"
            },
            onset_cells(st, l.speed).0,
            onset_cells(st, l.speed).1,
            fit.0,
            fit.1
        )?;
    }
    writeln!(h, "</tbody></table>")?;
    if let Some(mach) = &st.machine {
        writeln!(h, "<h2>Machine</h2><table><tbody>")?;
        for (k, v, u) in [
            ("tip speed U", mach.tip_speed, "m/s"),
            ("speed of sound a", mach.sound_speed, "m/s"),
            ("plenum volume V<sub>p</sub>", mach.plenum_volume, "m³"),
            ("duct area A<sub>c</sub>", mach.duct_area, "m²"),
            ("duct length L<sub>c</sub>", mach.duct_length, "m"),
            ("inlet p<sub>1</sub>", mach.p1, "Pa"),
            ("inlet T<sub>1</sub>", mach.t1, "K"),
            ("Greitzer B", mach.b(), "–"),
            ("Helmholtz frequency", mach.helmholtz_hz(), "Hz"),
            ("model time unit 1/ω<sub>H</sub>", mach.time_scale(), "s"),
            ("flow of φ = 1", mach.reference_flow(), "kg/s"),
            ("pressure rise of ψ = 1", mach.reference_pressure(), "Pa"),
        ] {
            writeln!(
                h,
                "<tr><th>{k}</th><td class=\"num\">{} {u}</td></tr>",
                num(v)
            )?;
        }
        writeln!(h, "</tbody></table>")?;
    }
    let opj = &st.json["operating_point"];
    if !opj.is_null() {
        let mg = &opj["margins"];
        let pct = |k: &str| {
            mg[k]
                .as_f64()
                .map(|v| format!("{:.2} %", 100.0 * v))
                .unwrap_or_else(|| "n/a".into())
        };
        writeln!(h, "<h2>Operating point</h2><table><tbody>")?;
        writeln!(
            h,
            "<tr><th>speed, flow, {pk}</th><td class=\"num\">{}, {} {unit}, {}</td></tr>",
            opj["speed"],
            num(opj["flow"].as_f64().unwrap_or(f64::NAN)),
            num(opj[pk].as_f64().unwrap_or(f64::NAN))
        )?;
        writeln!(
            h,
            "<tr><th>flow margin (Q − Q<sub>s</sub>)/Q (API 617 style)</th><td class=\"num\">{}</td></tr>",
            pct("flow_margin_of_operating")
        )?;
        writeln!(
            h,
            "<tr><th>flow margin (Q − Q<sub>s</sub>)/Q<sub>s</sub></th><td class=\"num\">{}</td></tr>",
            pct("flow_margin_of_surge")
        )?;
        writeln!(
            h,
            "<tr><th>pressure margin at constant flow</th><td class=\"num\">{}</td></tr>",
            pct("pressure_margin")
        )?;
        if let Some(op) = &st.op {
            writeln!(
                h,
                "<tr><th>equilibrium</th><td>{}</td></tr>",
                op.classification
            )?;
            if let Some(c) = &op.cycle {
                writeln!(
                    h,
                    "<tr><th>surge cycle period</th><td class=\"num\">{} s ({} Hz; {} model units)</td></tr>",
                    num(c.period_s),
                    num(c.frequency_hz),
                    num(c.cycle.period)
                )?;
                writeln!(
                    h,
                    "<tr><th>mass flow on the cycle</th><td class=\"num\">{} to {} kg/s, amplitude {} kg/s{}</td></tr>",
                    num(c.mass_flow_range.0),
                    num(c.mass_flow_range.1),
                    num(c.mass_flow_amplitude),
                    if c.cycle.flow_reversal {
                        " — the flow reverses (deep surge)"
                    } else {
                        ""
                    }
                )?;
            }
        }
        writeln!(h, "</tbody></table>")?;
    }
    writeln!(
        h,
        "<p class=\"note\">Written by <code>surge map</code>. The data of this page are in <code>map.json</code>; the figure in <code>map.svg</code> and <code>map.png</code>.</p></body></html>"
    )?;
    let index = dir.join("index.html");
    write_atomic(&index, h.as_bytes())?;
    Ok(index)
}

/// The model-onset flow and its gap to the surge line at `speed`, as table cells ("–" without a
/// machine or where the model is stable everywhere on the line).
fn onset_cells(st: &MapStudy, speed: f64) -> (String, String) {
    match st.onsets.iter().find(|o| o.speed == speed) {
        Some(o) => match (o.onset_flow, o.gap_percent()) {
            (Some(q), Some(gap)) => (
                num(st.map.scaling.flow(q)),
                format!("{gap:.2} % left of it"),
            ),
            _ => ("stable".into(), "–".into()),
        },
        None => ("–".into(), "needs a machine".into()),
    }
}
