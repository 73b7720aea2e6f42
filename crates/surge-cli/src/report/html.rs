//! The report page: one self-contained HTML file with inline SVG.

use super::claims::{Claim, Verdict};
use super::results::Results;
use crate::output::num;
use crate::plot::Figure;
use std::fmt::Write;
use surge::sim::StartPreset;

pub(super) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

pub(super) const STYLE: &str = r#"
body { font-family: "DejaVu Sans", "Helvetica Neue", Arial, sans-serif; max-width: 980px; margin: 0 auto; padding: 1.2em; color: #1a1a1a; line-height: 1.45; }
h1 { font-size: 1.7em; margin-bottom: 0.2em; } h2 { margin-top: 2em; border-bottom: 2px solid #ddd; padding-bottom: 0.2em; }
.sub { color: #555; margin-top: 0; }
table { border-collapse: collapse; width: 100%; font-size: 0.88em; margin: 0.8em 0; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.5em; vertical-align: top; text-align: left; }
th { background: #f2f2f2; }
td.num { font-family: "DejaVu Sans Mono", monospace; }
.v-reproduced { background: #e3f4e8; } .v-reproduced-within-rounding { background: #eef7e3; }
.v-differs { background: #fdebd8; } .v-paper-erratum { background: #fbe0e6; }
figure { margin: 1.2em 0; page-break-inside: avoid; }
figure svg { width: 100%; height: auto; max-width: 900px; display: block; }
figcaption { font-size: 0.9em; color: #333; margin-top: 0.3em; }
.note { background: #f7f7f2; border-left: 4px solid #c9c28f; padding: 0.5em 0.8em; }
span.note { display: block; margin: 0.6em 0; }
.placeholder { background: #f4f4f4; border: 2px dashed #bbb; padding: 1em; color: #555; }
code { background: #f3f3f3; padding: 0 0.2em; }
@media print { body { max-width: none; } h2 { page-break-before: auto; } }
"#;

/// The font the figures were laid out with (a subset of the bundled DejaVu Sans: Latin, Greek,
/// punctuation, arrows, mathematical operators), embedded once so that a browser draws the
/// inline figures' text at the widths the layout measured, whatever its own sans-serif is.
pub(super) fn figure_font_css() -> String {
    static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans-report.ttf");
    format!(
        "@font-face {{ font-family: \"surge-dejavu\"; src: url(data:font/ttf;base64,{}) format(\"truetype\"); }}\nfigure svg text {{ font-family: \"surge-dejavu\", \"DejaVu Sans\", sans-serif; }}\n",
        base64(FONT)
    )
}

/// Standard base64 (RFC 4648, with padding).
///
/// ```
/// assert_eq!(surge_cli::report::base64(b"Man"), "TWFu");
/// assert_eq!(surge_cli::report::base64(b"Ma"), "TWE=");
/// assert_eq!(surge_cli::report::base64(b"M"), "TQ==");
/// ```
pub fn base64(data: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(data.len().div_ceil(3) * 4);
    for c in data.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= c.len() {
                out.push(A[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

const CHECK_SCRIPT: &str = r#"<script>
window.addEventListener('load', function () {
  var figs = document.querySelectorAll('figure svg'), ok = 0;
  figs.forEach(function (s) { var r = s.getBoundingClientRect(); if (r.width > 100 && r.height > 50) ok++; });
  document.body.setAttribute('data-figures', String(figs.length));
  document.body.setAttribute('data-figures-ok', String(ok));
  document.body.setAttribute('data-claims', String(document.querySelectorAll('#claims tbody tr').length));
  // Every label inside its figure: the text is laid out with the font the page embeds.
  document.fonts.ready.then(function () {
    var over = 0, where = [];
    figs.forEach(function (s) {
      var b = s.getBoundingClientRect();
      s.querySelectorAll('text').forEach(function (t) {
        var r = t.getBoundingClientRect();
        if (r.width > 0 && (r.right > b.right + 1 || r.bottom > b.bottom + 1 || r.left < b.left - 1)) {
          over++; if (where.length < 5) where.push(s.parentNode.id + ': ' + t.textContent);
        }
      });
    });
    document.body.setAttribute('data-text-overflow', String(over));
    document.body.setAttribute('data-text-overflow-where', where.join(' | ').replace(/"/g, "'"));
    var loaded = 0;
    document.fonts.forEach(function (f) { if (f.family.replace(/"/g, '') === 'surge-dejavu' && f.status === 'loaded') loaded = 1; });
    document.body.setAttribute('data-font', String(loaded));
  });
});
</script>"#;

/// The whole page.
pub fn page(
    r: &Results,
    claims: &[Claim],
    figures: &[Figure],
    svgs: &[(String, String)],
) -> String {
    let fig = |name: &str, caption: &str| -> String {
        let svg = svgs
            .iter()
            .find(|s| s.0 == name)
            .map(|s| s.1.as_str())
            .unwrap_or("");
        let title = figures
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.title.clone())
            .unwrap_or_default();
        // The figure keeps its own viewBox (its whole drawing); the page only scales it.
        let svg = svg.replacen("<svg ", "<svg role=\"img\" ", 1);
        format!(
            "<figure id=\"fig-{name}\">{svg}<figcaption><b>{}</b> {} <a href=\"figures/{name}.png\">PNG</a> · <a href=\"figures/{name}.svg\">SVG</a> · <a href=\"data/{name}.csv\">data</a></figcaption></figure>\n",
            esc(&title),
            caption
        )
    };
    let mut h = String::new();
    let _ = writeln!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>surge — reproduction report</title><style>{STYLE}{}</style></head><body>",
        figure_font_css()
    );
    let _ = writeln!(
        h,
        "<h1>Compressor surge and anti-surge control — the paper, recomputed</h1>\n<p class=\"sub\">Every figure and claim of Hosseindokht, <i>Stability analysis for nonlinear compressor system and active adaptive controller against surge with antisurge valve</i>, recomputed by <code>surge reproduce</code> (surge {}). Verdicts are computed from the numbers at run time. Where the paper is wrong (docs/model.md), both values are shown.</p>",
        env!("CARGO_PKG_VERSION")
    );
    let counts = |v: Verdict| claims.iter().filter(|c| c.verdict == v).count();
    let _ = writeln!(
        h,
        "<h2 id=\"claims-heading\">Claims</h2>\n<p>{} reproduced, {} within rounding, {} differ, {} paper errata.</p>",
        counts(Verdict::Reproduced),
        counts(Verdict::WithinRounding),
        counts(Verdict::Differs),
        counts(Verdict::Erratum)
    );
    h.push_str("<table id=\"claims\"><thead><tr><th>#</th><th>claim (paper)</th><th>paper</th><th>ours</th><th>verdict</th></tr></thead><tbody>\n");
    for c in claims {
        let cls = format!("v-{}", c.verdict.as_str().replace(' ', "-"));
        let reason = if c.reason.is_empty() {
            String::new()
        } else {
            format!("<br><small>{}</small>", esc(&c.reason))
        };
        let _ = writeln!(
            h,
            "<tr class=\"{cls}\"><td>{}</td><td>{} <small>({})</small></td><td>{}</td><td class=\"num\">{}</td><td><b>{}</b>{reason}</td></tr>",
            c.id,
            esc(c.claim),
            esc(c.source),
            esc(&c.paper),
            esc(&c.ours),
            c.verdict.as_str()
        );
    }
    h.push_str("</tbody></table>\n");

    let sp = &r.surge_point;
    h.push_str("<h2>1. The model and its map (§II)</h2>\n");
    let _ = writeln!(
        h,
        "<p>Greitzer's model with B = 0.8: φ' = 0.8 (ψ_c(φ) − ψ), ψ' = 1.25 (φ − g√ψ), the cubic ψ_c(φ) = 0.352 + 0.18 (1 + 1.5 (4φ − 1) − 0.5 (4φ − 1)³) (eq. 1), ψ_c(0.4) = {:.5}. The throttle uses sign(ψ)√|ψ| so deep surge (ψ &lt; 0) stays defined. The surge point is at φ = <b>{:.5}</b> (ψ = {:.5}, g = {:.5}); left of it the equilibrium is an unstable focus and the state settles on the surge limit cycle.</p>",
        r.psi_c_04, sp.phi, sp.psi, sp.g
    );
    h.push_str(&fig("limit_cycle_map", "The characteristic, the throttle line through the unstable equilibrium φ = 0.40, and the limit cycle the trajectory settles on."));
    h.push_str("<h2>2. Stability along the equilibrium line (Figs. 1, 2, 5)</h2>\n");
    let _ = writeln!(
        h,
        "<p>Jacobian (eq. 6) [[0.8 ψ_c'(φ), −0.8], [1.25, −1.25 g/(2√ψ)]], checked against finite differences in the tests. The discriminant stays negative (max {:.4} at φ = {:.4}), so the eigenvalues are complex everywhere. <span class=\"note\">Paper eq. 11 prints the trace as the real part; the real part is half of it. Same sign, same verdict.</span></p>",
        r.disc_max.1, r.disc_max.0
    );
    h.push_str(&fig(
        "fig1_discriminant",
        "Ours (exact coefficients) and eq. 10 as printed (0.39 for 0.390625) overlap.",
    ));
    h.push_str(&fig("fig2_real_part", "Re λ = trace/2 crosses zero at the surge point; the paper's eq. 11 (dashed) is twice as large."));
    h.push_str(&fig("fig5_bendixson", "R equals the trace on the equilibrium line: negative right of the surge point, so no closed orbit there; it changes sign at the surge point."));
    h.push_str("<h2>3. The unstable region and the limit cycle (Figs. 3, 4, 6)</h2>\n");
    let c = &r.cycle;
    let _ = writeln!(
        h,
        "<p>From [0.41, 0.6746] with the throttle whose equilibrium is φ = 0.40, the oscillation grows and the return map through the section φ = 0.40 converges (change {:.1e} after {} crossings): period <b>{:.4}</b>, φ ∈ [{:.4}, {:.4}], ψ ∈ [{:.4}, {:.4}], {}.</p>",
        c.residual,
        c.crossings,
        c.period,
        c.phi_min,
        c.phi_max,
        c.psi_min,
        c.psi_max,
        if c.flow_reversal {
            "the flow reverses (deep surge)"
        } else {
            "the flow does not reverse (mild surge, B = 0.8)"
        }
    );
    h.push_str(&fig("fig3_flow", ""));
    h.push_str(&fig("fig4_pressure", ""));
    h.push_str(&fig("fig6_phase", ""));
    h.push_str("<h2>4. Validation against Koff (§III)</h2>\n");
    let _ = writeln!(
        h,
        "<p>Koff's measured unstalled performance ends at Φ = 0.48; the model's instability begins at φ = {:.5}, {:.3} lower, consistent with the paper's \"about 0.43\" and its explanation (the lumped model merges surge and stall inception; the true stall point lies left of the measured one).</p>",
        sp.phi,
        0.48 - sp.phi
    );
    h.push_str("<h2>5. Transient convergence (§IV.A)</h2>\n");
    let _ = writeln!(
        h,
        "<p>From [0.63, 0.62] with the throttle of φ_eq = 0.51 the state spirals into [{:.5}, {:.5}] (paper: [0.51, 0.71]).</p>",
        r.stable_final[0], r.stable_final[1]
    );
    h.push_str(&fig("fig7_transient", ""));
    h.push_str(&fig("fig7_transient_phase", ""));
    h.push_str("<h2>6. The control loop (§IV.B)</h2>\n<p>Reference r = 0.55; upstream flow d(t) a first-order lag (τ_d = 1 s) from d0 to D; valve x = u/(2s + 1) (eq. 13) with recycle flow co = clamp(x, 0.05, 0.25) (eq. 21); measured flow y = d + co (eq. 22). The paper gives no initial states: the <b>rest</b> start (docs/model.md §4: d0 = r, x = 0, reference model and filters at steady state) is the default; the <b>zero</b> start (all states 0) is shown where it differs. The valve's switches at x = 0.05 and 0.25 are located as events and y' is solved exactly with the control law in the valve's linear region.</p>\n");
    h.push_str("<h2>7. Ziegler–Nichols (Table 1, eq. 15, Fig. 8)</h2>\n");
    let zc = &r.zn_curve;
    let zp = &r.zn_paper;
    let _ = writeln!(
        h,
        "<p class=\"note\">For the valve 1/(2s + 1) the steepest slope of the step response is at t = 0: L = {:.3}, T = {:.3}, and Table 1 degenerates (Kp = 1.2 T/L is infinite). The paper's T = 1.79, L = 0.213 cannot be read off its own valve (docs/model.md §5). Applied to them, Table 1 gives Kp = {:.3}, Ti = {:.3}, Td = {:.4}, i.e. Ki = {:.2}, Kd = {:.3} — the paper's Kp = 10, Kd = 1 (and the §VI PID's Ki = 24).</p>",
        zc.l,
        zc.t,
        zp.pid.kp,
        zp.pid.ti.unwrap_or(0.0),
        zp.pid.td,
        zp.pid.ki,
        zp.pid.kd
    );
    h.push_str(&fig("fig8_zn", ""));
    h.push_str("<h2>8. The fixed PD (§IV.C)</h2>\n");
    let pl = &r.pd_linear;
    let _ = writeln!(
        h,
        "<p>With Kp = 10, Kd = 0.7 on the linear valve, y = 10/(2.7s + 11) r: rise time (10–90 %) <b>{:.3} s</b> (paper 0.5), 2 % settling <b>{:.3} s</b> (5 %: {:.3} s; paper 0.9), steady-state error <b>{:.4}</b> (paper 0.09).</p>",
        pl.rise, pl.settle, pl.settle5, pl.ess
    );
    h.push_str(&fig("pd_linear", ""));
    h.push_str("<h2>9. The adaptive PD: MRAS with the MIT rule (§V, Figs. 10–14)</h2>\n");
    let _ = writeln!(
        h,
        "<p>u = k1 r − k2 y − k3 y' (eq. 17), reference model 25/(s² + 8.5 s + 25) (eq. 16), k_i' = −γ (y − y_m) s_i with the sensitivity filters s1 = r/(2s+1), s2 = −y/(2s+1), s3 = −y'/(2s+1), gated off while the valve saturates (eqs. 24–26). The paper does not give γ; the figures use γ = {}.</p>",
        r.report_gamma
    );
    h.push_str("<table><thead><tr><th>case</th><th>y(30 s)</th><th>min y</th><th>below surge line (s)</th><th>2 % settling (s)</th><th>max |Δk|</th><th>k(30 s)</th><th>valve saturated</th></tr></thead><tbody>\n");
    for m in &r.mras {
        let x = &m.run.metrics;
        let _ = writeln!(
            h,
            "<tr><td>D = {}, γ = {}, {:?} start</td><td class=\"num\">{:.5}</td><td class=\"num\">{:.4}</td><td class=\"num\">{:.3}</td><td class=\"num\">{}</td><td class=\"num\">{:.4}</td><td class=\"num\">({:.4}, {:.4}, {:.4})</td><td class=\"num\">{:.1} %</td></tr>",
            m.d,
            m.gamma,
            m.start,
            x.final_y,
            x.min_y,
            x.time_below_surge_line,
            x.settling_time
                .map(|t| format!("{t:.2}"))
                .unwrap_or_else(|| "—".into()),
            x.max_gain_change,
            x.final_k[0],
            x.final_k[1],
            x.final_k[2],
            100.0 * x.valve_saturated_fraction
        );
    }
    h.push_str("</tbody></table>\n");
    for (name, cap) in [
        (
            "mras_d035",
            "D = 0.35 lies left of the surge line: the valve opens and y returns to 0.55.",
        ),
        ("gains_d035", ""),
        ("mras_d045", ""),
        ("gains_d045", "Smaller changes than for D = 0.35."),
        (
            "mras_d060",
            "D = 0.6: y exceeds r, u is negative, the valve stays at its minimum 0.05 and the gate keeps the gains fixed.",
        ),
        ("gains_d060", "Exactly zero from the rest start."),
        (
            "mras_start_presets",
            "The zero start begins with d = 0: y is below the surge line until the valve and the upstream flow rise.",
        ),
    ] {
        h.push_str(&fig(name, cap));
    }
    h.push_str("<h2>10. Averaging analysis (§V.C, eqs. 32–36)</h2>\n");
    let _ = writeln!(
        h,
        "<p>With s = 0 and q = k1/(1 + k2): k1' = −γr²(q − 1), k2' = γr²(q − 1)q, k3' = 0. The Jacobian (eq. 35) has a zero determinant in its (k1, k2) block; its eigenvalues are 0, 0 and −γr²((1 + k2)² − k1(1 + k2) + 2k1²)/(1 + k2)³ = −γr²((1 + k2 − k1/2)² + 7k1²/4)/(1 + k2)³ &lt; 0. <span class=\"note\">Paper erratum: eq. 36 as printed does not match its own matrix; its conclusion holds.</span> The equilibria are the line k1 = 1 + k2.</p>"
    );
    h.push_str("<table><thead><tr><th>k1</th><th>k2</th><th>eigenvalue (ours, γ = 1, r = 0.55)</th><th>paper eq. 36</th><th>on k1 = 1 + k2</th></tr></thead><tbody>\n");
    for a in &r.averaging {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td class=\"num\">{:.6}</td><td class=\"num\">{}</td><td>{}</td></tr>",
            a.k1,
            a.k2,
            a.eigenvalues[2],
            a.paper_eq36
                .map(|p| format!("{p:.6}"))
                .unwrap_or_else(|| "—".into()),
            if a.on_equilibrium_line { "yes" } else { "no" }
        );
    }
    h.push_str("</tbody></table>\n");
    h.push_str(&fig("averaging", ""));
    h.push_str("<h2>11. The PID comparison (§VI, Fig. 15)</h2>\n");
    h.push_str("<table><thead><tr><th>anti-windup</th><th>start</th><th>min y</th><th>at t (s)</th><th>below surge line (s)</th><th>y(30 s)</th><th>ISE</th></tr></thead><tbody>\n");
    for (aw, start, run) in &r.pid {
        let m = &run.metrics;
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{:?}</td><td class=\"num\">{:.4}</td><td class=\"num\">{:.3}</td><td class=\"num\">{:.3}</td><td class=\"num\">{:.5}</td><td class=\"num\">{:.5}</td></tr>",
            aw.as_str(),
            start,
            m.min_y,
            m.min_y_time,
            m.time_below_surge_line,
            m.final_y,
            m.ise
        );
    }
    h.push_str("</tbody></table>\n<p class=\"note\">The paper's Fig. 15 shows the PID dipping below 0.43. The question is whether the flow falls back below the line once it has reached it. It does for one variant only: back-calculation that tracks the valve's output, I' = e + (co − x)/(K<sub>i</sub> T<sub>t</sub>) — the saturation sits after the valve lag in the paper's loop — from the zero start. Back-calculation on the clamped command (clamp(u) − u), conditional integration and the plain integrator stay above it; from the rest start none dips.</p>\n");
    h.push_str(&fig("fig15_pid", ""));
    h.push_str(&fig("fig15_pid_zero", ""));
    h.push_str("<h2>12. Beyond the paper</h2>\n<h3>Surge point vs B</h3>\n");
    h.push_str(&fig("surge_point_vs_b", "Larger B (faster compressor, larger plenum) moves the surge point towards the peak of the characteristic at φ = 0.5."));
    h.push_str("<h3>The paper's cubic as a compressor map</h3>\n");
    h.push_str(&fig("paper_cubic_as_map", "The cubic at N = 0.8, 0.9, 1 by the fan laws, sampled right of each peak as a vendor map would be and read back: PCHIP through the points, the Moore–Greitzer extension (dashed) left of each peak through the fitted shut-off rise — which recovers the cubic there exactly — and the surge cycle of φ_eq = 0.40 drawn on it. <code>surge map FILE</code> draws any map this way."));
    h.push_str("<h3>The limit cycle vs the throttle</h3>\n");
    h.push_str(&fig(
        "lc_amplitude_vs_throttle",
        "The cycle grows from zero at the surge point (a Hopf bifurcation).",
    ));
    h.push_str(&fig(
        "lc_period_vs_throttle",
        "Near the surge point the period tends to 2π/ω of the linearisation.",
    ));
    h.push_str("<h3>The adaptation gain</h3>\n<p>The paper claims that a larger γ converges faster. It does, over the whole range tried:</p>\n<table><thead><tr><th>γ</th><th>y(30 s)</th><th>|r − y(30 s)|</th><th>ISE</th><th>max |Δk|</th></tr></thead><tbody>\n");
    for (g, m) in &r.gamma_sweep {
        let _ = writeln!(
            h,
            "<tr><td>{g}</td><td class=\"num\">{:.6}</td><td class=\"num\">{:.2e}</td><td class=\"num\">{:.5}</td><td class=\"num\">{:.4}</td></tr>",
            m.final_y,
            (0.55 - m.final_y).abs(),
            m.ise,
            m.max_gain_change
        );
    }
    h.push_str("</tbody></table>\n");
    h.push_str(&fig("gamma_sweep", ""));
    h.push_str(&fig("gamma_sweep_y", ""));
    h.push_str("<h3>The compressor back in the loop (docs/model.md §7)</h3>\n<p>The paper leaves the compressor out of the loop. Here the recycle flow enters the plenum balance, ψ' = (φ − φ_T(ψ) − co)/B, and the process throttle follows the disturbance, g(t) = d(t)/√ψ_c(d(t)).</p>\n<table><thead><tr><th>case (D = 0.35, 80 s)</th><th>min φ</th><th>φ oscillation amplitude (last third)</th><th>period</th><th>surge</th><th>y(80 s)</th></tr></thead><tbody>\n");
    for super::results::CoupledRun { run, .. } in &r.coupled {
        let m = &run.metrics;
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td class=\"num\">{:.4}</td><td class=\"num\">{:.5}</td><td class=\"num\">{}</td><td>{}</td><td class=\"num\">{:.4}</td></tr>",
            esc(&run.label),
            m.min_phi,
            m.phi_oscillation_amplitude,
            m.phi_oscillation_period
                .map(|p| format!("{p:.3}"))
                .unwrap_or_else(|| "—".into()),
            if m.surge_detected { "<b>yes</b>" } else { "no" },
            m.final_y
        );
    }
    h.push_str("</tbody></table>\n");
    h.push_str(&fig("coupled_phi", "Without control the compressor surges; with the PD or the MRAS measuring the plenum outflow it settles."));
    h.push_str(&fig("coupled_duct", "Measuring the duct flow φ instead, the same controllers do not stop the surge: the valve saturates and φ keeps oscillating. This is the paper's own argument (§IV.A) for measuring the inlet flow, tested."));
    h.push_str("<h3>Sampled-data control</h3>\n<p>The controller runs at a scan time T_s: its output is held (zero-order hold) while the plant is integrated continuously, stopping exactly at every scan; the derivative term uses the backward difference over one scan; the controller's own states (integrator, MIT-rule filters and gains) integrate the continuous signals.</p>\n<table><thead><tr><th>controller</th><th>T_s (ms)</th><th>min y</th><th>below surge line (s)</th><th>ISE</th><th>y(30 s)</th></tr></thead><tbody>\n");
    for s in &r.sampled {
        let m = &s.run.metrics;
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td class=\"num\">{:.4}</td><td class=\"num\">{:.3}</td><td class=\"num\">{:.5}</td><td class=\"num\">{:.5}</td></tr>",
            s.controller.name(),
            (s.scan * 1000.0).round(),
            m.min_y,
            m.time_below_surge_line,
            m.ise,
            m.final_y
        );
    }
    h.push_str("</tbody></table>\n");
    h.push_str(&fig("sampled_y", ""));
    h.push_str(&fig(
        "sampled_ise",
        "The ISE grows with the scan time as the held command lags the valve.",
    ));
    h.push_str("<h3>Speed changes</h3>\n<p>The characteristic follows the fan laws, ψ_c(φ; N) = N² ψ_c(φ/N), and B ∝ N. A lower speed lowers both the peak and B, so the surge point moves to lower flow (and below N ≈ 0.8 every equilibrium is stable for this B).</p>\n");
    h.push_str(&fig("surge_point_vs_speed", ""));
    h.push_str("<table><thead><tr><th>speed ramp 1.0 → 0.8, D = 0.35</th><th>min φ</th><th>surge at the end</th><th>y(60 s)</th><th>recycle flow co(60 s)</th></tr></thead><tbody>\n");
    for run in &r.speed_ramp {
        let m = &run.metrics;
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td class=\"num\">{:.4}</td><td>{}</td><td class=\"num\">{:.4}</td><td class=\"num\">{:.4}</td></tr>",
            esc(&run.label),
            m.min_phi,
            if m.surge_detected { "yes" } else { "no" },
            m.final_y,
            run.samples.last().map(|s| s.co).unwrap_or(0.0)
        );
    }
    h.push_str("</tbody></table>\n<p>Without control the compressor surges until the speed is down, then settles (the lower B is stable). Both loops keep it out of surge throughout; the MRAS holds y = 0.55 by recycling almost the valve's maximum, the PD accepts a lower flow with less recycle: the fixed reference r = 0.55 is expensive at low speed, where the surge line is far lower.</p>\n");
    h.push_str(&fig("speed_ramp", ""));
    h.push_str("<h2>13. Beyond two states: rotating stall, bifurcations, cases from the literature</h2>\n<p>The paper's model has two states and can only surge. With the squared amplitude J of the first rotating-stall mode as a third state (Moore–Greitzer), small B ends in rotating stall and large B in surge. How the operating point loses stability as the throttle closes: a Hopf point where the trace of the Jacobian crosses zero, and from it a branch of surge cycles, continued by pseudo-arclength on a Poincaré return map; each cycle's Floquet multiplier (the return map's slope, checked against Liouville's formula) says whether it is stable. In the 3-state model the J = 0 plane holds the same cycles; their multiplier in J says whether stall grows on them.</p>\n");
    let bf = &r.bifurcation;
    let _ = writeln!(
        h,
        "<p>Hopf point of the paper's model: g = {:.10}, φ = {:.6}, ω = {:.6}; the branch's smallest cycle has period {:.6} (2π/ω = {:.6}).</p>",
        bf.hopf.g,
        bf.hopf.phi,
        bf.hopf.omega,
        bf.branch.last().map(|p| p.period).unwrap_or(f64::NAN),
        2.0 * std::f64::consts::PI / bf.hopf.omega
    );
    h.push_str(&fig("bifurcation", "The continued branch agrees with the direct return-map search (black markers) and with the brute-force amplitude-vs-throttle figure above; it ends at the Hopf point with vanishing amplitude (supercritical: every cycle is stable)."));
    for (g, e) in &r.bifurcation_mg3.stall_hopf {
        let _ = writeln!(
            h,
            "<p>In the 3-state model (l<sub>c</sub> = 8, m = 1.75, a = 1/3.5, B = 2; throttle in the paper's units) the stall equilibrium J = 4(1 − x²) changes stability at a Hopf point of its own, g = {g:.10} (φ = {:.6}, J = {:.6}); the surge cycles of the J = 0 plane have stall multipliers far below 1 at this B, so they are stable in the full model.</p>",
            e.state[0], e.state[2]
        );
    }
    h.push_str(&fig("bifurcation_mg3", "Relaxation-type surge cycles of the slow (l_c = 8) 3-state model: large amplitude right up to the Hopf point."));
    h.push_str("<h3>Controllers on the 3-state model</h3>\n<p>The paper's loop around the 3-state compressor (the process throttle follows the disturbance D = 0.35 from r, the recycle flow enters the plenum balance, the sensor measures the plenum outflow), beside a close-coupled valve (Gravdahl &amp; Egeland) with no recycle control. Without control the compressor stalls (B = 0.5) or surges (B = 2); the PD and the MRAS keep it out of both through the recycle valve, the MRAS at y = r; the close-coupled valve does it by making the slope of the equivalent characteristic negative, at a lower flow and pressure.</p>\n<table><thead><tr><th>B</th><th>controller</th><th>end state</th><th>y at the end</th><th>φ, ψ (the paper's), J at the end</th><th>recycle flow</th></tr></thead><tbody>\n");
    for (b, name, res) in &r.stall_loop {
        let _ = writeln!(
            h,
            "<tr><td>{b}</td><td>{}</td><td><b>{}</b></td><td class=\"num\">{:.5}</td><td class=\"num\">{:.4}, {:.4}, {:.2e}</td><td class=\"num\">{:.4}</td></tr>",
            esc(name),
            res.state.as_str(),
            res.final_y,
            res.last[0],
            res.last[1],
            res.last[2],
            res.final_co
        );
    }
    h.push_str("</tbody></table>\n");
    h.push_str("<h3>Published cases, reproduced (<code>surge validate</code>)</h3>\n<table id=\"validation\"><thead><tr><th>#</th><th>case</th><th>reference</th><th>ours</th><th>tolerance</th><th>verdict</th></tr></thead><tbody>\n");
    for c in &r.validation {
        let _ = writeln!(
            h,
            "<tr class=\"{}\"><td>{}</td><td>{}<br><small>{}</small></td><td class=\"num\">{}<br><small>{}</small></td><td class=\"num\">{}</td><td>{}</td><td><b>{}</b></td></tr>",
            if c.agrees {
                "v-reproduced"
            } else {
                "v-differs"
            },
            c.id,
            esc(&c.quantity),
            esc(c.source),
            esc(&c.reference),
            esc(c.reference_kind),
            esc(&c.ours),
            esc(&c.tolerance),
            if c.agrees { "agrees" } else { "differs" }
        );
    }
    h.push_str("</tbody></table>\n<p class=\"note\">V3 (the reachability tools' jet-engine benchmark): the published enclosures are over-approximations and are not reproduced here; two integrators on 10⁴ sampled trajectories give the hull they must contain.</p>\n");
    h.push_str("<h2>14. Industrial anti-surge control</h2>\n<p>Plants do not regulate a flow to a setpoint: they keep the operating point right of a surge control line (SCL) drawn at a margin from the surge limit line (SLL). The industrial controller is a PI on the deviation DEV from the SCL, its output clamped just below closed so that it opens the moment the line is crossed, with an open-loop recycle trip on a trip line or a fast fall of DEV; a detector counts surges (a fast drop of flow within a window, or a reversal) and each one moves the SCL further right (safety-on). The plant here is the compressor in the loop with a recycle valve that has a capacity (flow ∝ opening × √ψ), opens in 2 and closes in 60 time units. The cases below are the shipped scenarios in <code>examples/scenarios</code>, run now.</p>\n<table><thead><tr><th>scenario</th><th>controller</th><th>smallest margin from the SLL</th><th>at t (model time)</th><th>smallest φ (non-dimensional)</th><th>surges detected</th><th>falls through the surge line</th><th>smallest speed</th></tr></thead><tbody>\n");
    for run in &r.industrial {
        let _ = writeln!(
            h,
            "<tr><td>{}<br><small>{}</small></td><td>{}</td><td class=\"num\">{:.4}</td><td class=\"num\">{:.2}</td><td class=\"num\">{:.4}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{:.4}</td></tr>",
            esc(&run.name),
            esc(run.file),
            run.controller,
            run.map.min_sll_margin,
            run.map.min_sll_margin_time,
            run.metrics.min_phi,
            run.map.detected_surges,
            run.metrics.surge_count,
            run.map.min_speed
        );
    }
    h.push_str("</tbody></table>\n<p class=\"note\">Margins are (Q − Q_SLL)/Q_SLL at the operating point's pressure, read every 1/2000 of the run. The MRAS regulates the flow to r = 0.55 and so recycles more than the PI, which only holds the SCL.</p>\n");
    h.push_str(&fig("industrial_pi_vs_mras", "The paper's disturbance (to 0.35, τ 1) on the map: the PI holds the operating point at the SCL; the MRAS brings it back to r = 0.55; the slow PI surges once, after which the safety-on shift moves the SCL from 10 % to 20 % and the surge does not return."));
    h.push_str(&fig("industrial_trip", "A drive trip at t = 5 against a process back pressure: with the recycle shut the compressor surges; a valve commanded open at the trip but stroking in 300 time units is too slow; stroking in 20 it keeps the compressor out of surge while the rotor runs down. <code>surge study trip examples/scenarios/trip_fast_valve.toml</code> brackets the slowest safe stroke, the smallest capacity and the smallest inertia."));
    h.push_str("<h2>16. ESD on a network</h2>\n<p>A trip is decided by the piping. On the vendor map bigfanc (U = 400 m/s, A_c = 0.25 m², L_c = 2 m), the standard layout: a 3 m³ suction header fed through an inlet duct, 1 m³ between the compressor and the check valve, 40 m³ of process piping behind it to the process at 1.3 bar, and the recycle line from between compressor and check valve through the anti-surge valve and 2 m³ of cooler back to the suction. The drive trips at 0.05 s. The four shipped cases in <code>examples/scenarios/esd_*.toml</code>, run now:</p>\n<table><thead><tr><th>scenario</th><th>opens at the trip</th><th>verdict</th><th>smallest SLL margin</th><th>largest reverse flow, check valve</th><th>largest reverse flow, compressor</th><th>first surge after the trip</th></tr></thead><tbody>\n");
    for e in r.esd.iter().filter(|e| e.file != super::results::ESD_IDEAL) {
        let m = &e.metrics;
        let f = |k: &str| m[k].as_f64().unwrap_or(f64::NAN);
        let first = e
            .first_detection_s
            .map(|t| format!("{} s", num(t - e.trip_s)))
            .unwrap_or_else(|| "—".into());
        let verdict = if m["surge"] == true {
            format!("surges ({} detector event(s))", m["detected_surges"])
        } else if m["sll_excursion"] == true {
            "no surge, an SLL excursion".into()
        } else {
            "stays out".into()
        };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{:.1} %</td><td class=\"num\">{} kg/s</td><td class=\"num\">{} kg/s</td><td class=\"num\">{}</td></tr>",
            esc(e.file),
            esc(e.opens),
            verdict,
            100.0 * f("min_sll_margin"),
            num(f("max_check_valve_reverse_flow_kg_s")),
            num(f("max_compressor_reverse_flow_kg_s")),
            first
        );
    }
    h.push_str("</tbody></table>\n<p class=\"note\">Margins are (Q − Q_SLL)/Q_SLL at the compressor's pressure rise. With nothing opened the 1 m³ between compressor and check valve has no way out but back through the compressor; the recycle through the cooler or the short hot-gas bypass empties it. With the check valve's disc closing in 1.5 s the process gas flows back into the discharge volume and holds its pressure up while the rotor slows: the compressor surges although the recycle valve opened. <code>surge study trip examples/scenarios/esd_check_valve_slow.toml --criterion surge-only</code> brackets the slowest closing that keeps it out of surge.</p>\n");
    h.push_str(&fig("esd_compressor_flow", "The compressor's mass flow after the trip in the four networks: it reverses where nothing opens and where the slow check valve lets the process push back."));
    h.push_str(&fig("esd_check_valve", "The flow through the check valve in esd_check_valve_slow.toml, and in the same case with an ideal check valve: the ideal one shuts when the flow would reverse and the compressor stays out of surge; the slow one passes tens of kg/s backwards while it closes."));
    {
        let lin = &r.linear;
        let _ = writeln!(
            h,
            "<h2>15. The loop as a linear model</h2>\n<p><code>surge linearize FILE</code> writes the scenario's loop at its operating point as a state-space model, x' = A x + B u, y = C x + D u, with named states, inputs and outputs, in SI with a machine (python-control reads it: <code>surge.linearize(...)</code> returns a <code>control.StateSpace</code>). Here the compressor in the loop on a machine (U = 350 m/s, V = 4 m³, A = 0.05 m², L = 3 m: B = {}, Helmholtz frequency {} Hz), open, at the characteristic's peak: there the plant's two poles have natural frequency ω_H exactly (det J = 1 in eq. 6) and light damping, and the flow's response to the throttle resonates at f_H. Poles: {}.</p>",
            num(lin.machine.b()),
            num(lin.machine.helmholtz_hz()),
            lin.model
                .poles()
                .iter()
                .filter(|p| p.im >= 0.0)
                .map(|p| if p.im == 0.0 {
                    format!("{} 1/s", num(p.re))
                } else {
                    format!(
                        "{} ± {}i 1/s (natural {} Hz, damping {})",
                        num(p.re),
                        num(p.im),
                        num(p.norm() / (2.0 * std::f64::consts::PI)),
                        num(-p.re / p.norm())
                    )
                })
                .collect::<Vec<_>>()
                .join("; ")
        );
        h.push_str(&fig("linear_bode", "The open loop's frequency response from the process throttle (as the flow d it passes) to the compressor flow φ, in kg/s per kg/s: a resonance at the Helmholtz frequency, marked. The valve's own lag (τ_v) is the real pole."));
    }
    let _ = writeln!(
        h,
        "<h2>Reproduce</h2>\n<p><code>cargo run --release -p surge-cli -- reproduce --out report</code> rewrites this directory: <code>index.html</code>, <code>figures/*.svg|png</code>, <code>data/*.csv</code> and <code>claims.json</code>. Rest-start MRAS runs used: {} of {}.</p>",
        r.mras
            .iter()
            .filter(|m| m.start == StartPreset::Rest)
            .count(),
        r.mras.len()
    );
    h.push_str(CHECK_SCRIPT);
    h.push_str("\n</body></html>\n");
    h
}
