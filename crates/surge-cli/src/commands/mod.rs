//! One function per top-level command.

mod bench;
pub mod beyond;
pub mod control;
mod core;
pub mod industrial;
pub mod linearize;
pub mod machine;
pub mod scenario;
pub mod schema;
pub mod sweep;

use crate::cli::{Cli, Command, ModelArgs, ThrottleArgs};
use anyhow::Result;
use surge::analysis::throttle_for;
use surge::model::{Cubic, Greitzer};

/// Run the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Analyze(a) => core::analyze(a),
        Command::Equilibrium(a) => core::equilibrium(a),
        Command::Simulate(a) => core::simulate(a),
        Command::LimitCycle(a) => core::limit_cycle(a),
        Command::Control(a) => control::control(a),
        Command::Tune(a) => control::tune(a),
        Command::Averaging(a) => control::averaging(a),
        Command::GammaSweep(a) => control::gamma_sweep(a),
        Command::Reproduce(a) => reproduce(a),
        Command::Run(a) => scenario::run(a),
        Command::Sweep(a) => scenario::sweep(a),
        Command::Bench(a) => bench::bench(a),
        Command::Machine(a) => machine::machine(a),
        Command::Map(a) => machine::map(a),
        Command::Schema(a) => schema::schema(a),
        Command::Bifurcation(a) => beyond::bifurcation(a),
        Command::Validate(a) => beyond::validate(a),
        Command::Linearize(a) => linearize::linearize(a),
        Command::Study(crate::cli::StudyCommand::Trip(a)) => industrial::trip(a),
        Command::Manual(a) => manual(a),
    }
}

fn reproduce(a: crate::cli::ReproduceArgs) -> Result<()> {
    let start = std::time::Instant::now();
    let report = crate::report::reproduce(&a.out)?;
    if a.json {
        return crate::output::print_json(&crate::report::claims_json(&report.claims));
    }
    let mut s = String::new();
    use std::fmt::Write;
    writeln!(s, "#    verdict                      ours")?;
    for c in &report.claims {
        let ours: String = c.ours.chars().take(90).collect();
        writeln!(s, "{:<4} {:<28} {}", c.id, c.verdict.as_str(), ours)?;
    }
    writeln!(
        s,
        "\n{} figures, {} claims in {:.2} s",
        report.figures,
        report.claims.len(),
        start.elapsed().as_secs_f64()
    )?;
    writeln!(s, "report: {}", report.index.display())?;
    crate::output::print(&s)
}

/// The characteristic and a model with throttle `g`.
pub fn model(m: &ModelArgs, g: f64) -> Result<Greitzer> {
    let c = characteristic(m)?;
    // speed enters once: through the fan-law characteristic, B stays B_0
    Ok(Greitzer::new(c, m.b(), g)?)
}

/// The characteristic at the requested speed.
pub fn characteristic(m: &ModelArgs) -> Result<Cubic> {
    let c = Cubic::new(m.psi_c0(), m.h(), m.w())?;
    Ok(surge::sim::scaled_characteristic(&c, m.speed))
}

/// The throttle setting from `--g` or `--equilibrium PHI`.
pub fn throttle(m: &ModelArgs, t: &ThrottleArgs) -> Result<f64> {
    match (t.g, t.equilibrium) {
        (Some(g), _) => Ok(g),
        (None, Some(phi)) => {
            let c = characteristic(m)?;
            Ok(throttle_for(&c, phi)
                .map_err(|e| anyhow::anyhow!("--equilibrium: {e}"))?
                .g)
        }
        (None, None) => anyhow::bail!("give --g G or --equilibrium PHI"),
    }
}

/// Refuse absurdly large outputs unless forced.
pub fn check_rows(rows: f64, force: bool, what: &str) -> Result<()> {
    const LIMIT: f64 = 1e8;
    if rows > LIMIT && !force {
        anyhow::bail!(
            "{what} would have {rows:.3e} rows (more than 1e8); raise --dt or pass --force"
        );
    }
    Ok(())
}

fn manual(a: crate::cli::ManualArgs) -> Result<()> {
    use clap::CommandFactory;
    let mut cmd = crate::cli::Cli::command();
    let mut out = Vec::new();
    match a.completions {
        Some(shell) => clap_complete::generate(shell, &mut cmd, "surge", &mut out),
        None => clap_mangen::Man::new(cmd).render(&mut out)?,
    }
    crate::output::print(&String::from_utf8_lossy(&out))
}
