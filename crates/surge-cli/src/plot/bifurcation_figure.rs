//! Amplitude of the surge cycles against the throttle: the continued branch (stable solid,
//! unstable dashed), the equilibria (amplitude 0), the Hopf point, and brute-force checks.

use super::{BLUE, Figure, GREY, INK, Kind, ORANGE, RED};
use surge::analysis::{BranchPoint, HopfPoint};

/// The bifurcation diagram; `direct` are `(g, amplitude)` from direct simulation.
pub fn bifurcation_figure(
    name: &str,
    title: &str,
    branch: &[BranchPoint],
    hopf: &HopfPoint,
    direct: &[(f64, f64)],
    g_range: (f64, f64),
) -> Figure {
    let mut fig = Figure::new(
        name,
        title,
        "throttle setting g (–)",
        "flow amplitude of the cycle (–)",
    );
    // Split the branch into runs of equal stability.
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut stable = branch.first().map(|p| p.stable).unwrap_or(true);
    let (mut said_stable, mut said_unstable) = (false, false);
    let flush = |fig: Figure,
                 run: &mut Vec<(f64, f64)>,
                 stable: bool,
                 ss: &mut bool,
                 su: &mut bool|
     -> Figure {
        if run.len() < 2 {
            run.clear();
            return fig;
        }
        let label = match (stable, *ss, *su) {
            (true, false, _) => {
                *ss = true;
                "stable surge cycles (Floquet |μ| < 1)"
            }
            (false, _, false) => {
                *su = true;
                "unstable cycles"
            }
            _ => "",
        };
        fig.add(
            label,
            std::mem::take(run),
            if stable { BLUE } else { RED },
            if stable { Kind::Solid } else { Kind::Dashed },
        )
    };
    for p in branch {
        if p.stable != stable {
            if let Some(&last) = run.last() {
                fig = flush(fig, &mut run, stable, &mut said_stable, &mut said_unstable);
                run.push(last);
            }
            stable = p.stable;
        }
        run.push((p.g, p.phi_amplitude));
    }
    fig = flush(fig, &mut run, stable, &mut said_stable, &mut said_unstable);
    fig = fig
        .add(
            "unstable equilibria",
            vec![(g_range.0, 0.0), (hopf.g, 0.0)],
            GREY,
            Kind::Dashed,
        )
        .add(
            "stable equilibria",
            vec![(hopf.g, 0.0), (g_range.1, 0.0)],
            INK,
            Kind::Solid,
        )
        .add(
            &format!("Hopf point g = {:.6}", hopf.g),
            vec![(hopf.g, 0.0)],
            ORANGE,
            Kind::Markers,
        );
    if !direct.is_empty() {
        fig = fig.add(
            "direct simulation (return-map search)",
            direct.to_vec(),
            INK,
            Kind::Markers,
        );
    }
    fig.xr(g_range.0, g_range.1)
}
