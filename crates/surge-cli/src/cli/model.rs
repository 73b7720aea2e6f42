//! The compressor model's commands: `analyze`, `equilibrium`, `simulate`, `limit-cycle`,
//! `bifurcation`, `validate`.

use super::*;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// Model options shared by the compressor commands.
#[derive(Debug, Args, Clone)]
pub struct ModelArgs {
    /// model.B: Greitzer's B parameter [default 0.8; 0.5 with --model mg3].
    #[arg(long = "model-b", alias = "b", value_parser = positive, value_name = "B")]
    pub b: Option<f64>,
    /// model.psi_c0: characteristic shut-off head psi_c0, psi = Δp/(½ rho U²) [default 0.352;
    /// 0.6012 with --model mg3].
    #[arg(long = "model-psi-c0", alias = "psi-c0", value_parser = finite, value_name = "PSI_C0")]
    pub psi_c0: Option<f64>,
    /// model.H: characteristic semi-height H [default 0.18; 0.36 with --model mg3].
    #[arg(long = "model-h", alias = "H", value_parser = positive, value_name = "H")]
    pub h: Option<f64>,
    /// model.W: characteristic semi-width W [default 0.25].
    #[arg(long = "model-w", alias = "W", value_parser = positive, value_name = "W")]
    pub w: Option<f64>,
    /// speed.start: normalised rotor speed N: psi_c(phi; N) = N² psi_c(phi/N) with B = B_0 (fan laws, speed counted once).
    #[arg(long = "speed-start", alias = "speed", default_value = "1", value_parser = positive, value_name = "N")]
    pub speed: f64,
}

impl ModelArgs {
    /// `B` (the paper's 0.8 unless given).
    pub fn b(&self) -> f64 {
        self.b.unwrap_or(0.8)
    }
    /// `psi_c0` (the paper's 0.352 unless given).
    pub fn psi_c0(&self) -> f64 {
        self.psi_c0.unwrap_or(0.352)
    }
    /// `H` (the paper's 0.18 unless given).
    pub fn h(&self) -> f64 {
        self.h.unwrap_or(0.18)
    }
    /// `W` (0.25 unless given).
    pub fn w(&self) -> f64 {
        self.w.unwrap_or(0.25)
    }
    /// The 3-state model's documented set where nothing is given: `B = 0.5` and the stall
    /// literature's cubic in the paper's convention (`psi_c0 = 0.6012`, `H = 0.36`, `W = 0.25`).
    pub fn or_mg3_defaults(&self) -> ModelArgs {
        ModelArgs {
            b: Some(self.b.unwrap_or(0.5)),
            psi_c0: Some(self.psi_c0.unwrap_or(2.0 * 1.67 * 0.18)),
            h: Some(self.h.unwrap_or(0.36)),
            w: Some(self.w()),
            speed: self.speed,
        }
    }
}

/// Throttle: a setting or the equilibrium flow it should produce.
#[derive(Debug, Args, Clone)]
#[group(required = true, multiple = false)]
pub struct ThrottleArgs {
    /// Throttle setting g (> 0).
    #[arg(long, value_parser = positive)]
    pub g: Option<f64>,
    /// Choose g so that the equilibrium flow is PHI.
    #[arg(long, value_name = "PHI", value_parser = positive)]
    pub equilibrium: Option<f64>,
}

/// `surge analyze`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct AnalyzeArgs {
    /// Model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Smallest flow of the map [default: 1/80 of the characteristic's range, 0.01 for the paper].
    #[arg(long, value_parser = positive)]
    pub from: Option<f64>,
    /// Largest flow of the map [default: 79/80 of the characteristic's range, 0.79 for the paper].
    #[arg(long, value_parser = positive)]
    pub to: Option<f64>,
    /// Number of flows in the map.
    #[arg(long, default_value = "79")]
    pub points: usize,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the map as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
}

/// `surge equilibrium`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct EquilibriumArgs {
    /// Equilibrium flow PHI (the throttle is chosen to put it there).
    #[arg(long = "equilibrium", alias = "phi", value_name = "PHI", value_parser = finite, conflicts_with = "g", required_unless_present = "g")]
    pub phi: Option<f64>,
    /// Throttle setting g.
    #[arg(long, value_parser = finite)]
    pub g: Option<f64>,
    /// Model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `surge simulate`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct SimulateArgs {
    /// Throttle.
    #[command(flatten)]
    pub throttle: ThrottleArgs,
    /// Initial flow.
    #[arg(long, value_parser = finite)]
    pub phi0: f64,
    /// Initial pressure rise.
    #[arg(long, value_parser = finite)]
    pub psi0: f64,
    /// End time.
    #[arg(long, default_value = "100", value_parser = positive)]
    pub t_end: f64,
    /// Relative tolerance.
    #[arg(long, default_value = "1e-9", value_parser = positive)]
    pub rtol: f64,
    /// Absolute tolerance.
    #[arg(long, default_value = "1e-11", value_parser = positive)]
    pub atol: f64,
    /// Output spacing of the CSV trajectory.
    #[arg(long, default_value = "0.05", value_parser = positive)]
    pub dt: f64,
    /// Model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the trajectory t,phi,psi (and J for mg3) as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Allow very large outputs.
    #[arg(long)]
    pub force: bool,
    /// The 3-state model's options (`--model mg3`).
    #[command(flatten)]
    pub stall: StallArgs,
}

/// Which compressor model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum ModelKind {
    /// Two states (phi, psi): Greitzer's model, the paper's.
    #[default]
    Mg2,
    /// Three states (phi, psi, J): Moore–Greitzer with the first rotating-stall mode.
    Mg3,
}

/// The 3-state model's options. With `--model mg3`, `--model-b` is the Moore–Greitzer B of
/// `psi' = (phi − Phi_T)/(4 B² l_c)`.
#[derive(Debug, Args, Clone)]
pub struct StallArgs {
    /// Model: mg2 (the paper's two states) or mg3 (with rotating stall).
    #[arg(long, value_enum, default_value = "mg2")]
    pub model: ModelKind,
    /// mg3: initial stall amplitude J0 (>= 0) [default 0.1].
    #[arg(long, value_parser = non_negative)]
    pub j0: Option<f64>,
    /// mg3: duct length l_c [default 8].
    #[arg(long, value_parser = positive)]
    pub lc: Option<f64>,
    /// mg3: inlet-duct parameter m [default 1.75].
    #[arg(long = "mg-m", value_parser = positive)]
    pub mg_m: Option<f64>,
    /// mg3: rotor-lag parameter a [default 1/3.5].
    #[arg(long = "mg-a", value_parser = positive)]
    pub mg_a: Option<f64>,
    /// mg3: a close-coupled valve of gain gamma_v (pressure drop phi|phi|/gamma_v²).
    #[arg(long, value_parser = positive)]
    pub ccv: Option<f64>,
}

/// `surge bifurcation`.
#[derive(Debug, Args)]
pub struct BifurcationArgs {
    /// mg2: the paper's model (B-form B); mg3: the rotating-stall set (Moore–Greitzer B).
    #[arg(long, value_enum, default_value = "mg2")]
    pub model: ModelKind,
    /// Greitzer's B, the physical B of either model [default 0.8 for mg2, 2 for mg3].
    #[arg(long = "model-b", alias = "b", value_parser = positive)]
    pub b: Option<f64>,
    /// The cubic's shut-off psi_c0 in the paper's units, psi = Δp/(½ rho U²) [default 0.352 for
    /// mg2; 0.6012 for mg3 (1.67 H of the stall literature's H = 0.18, doubled into these units)].
    #[arg(long = "model-psi-c0", value_parser = finite)]
    pub psi_c0: Option<f64>,
    /// The cubic's semi-height H in the paper's units [default 0.18 for mg2, 0.36 for mg3].
    #[arg(long = "model-h", value_parser = positive)]
    pub h: Option<f64>,
    /// The cubic's semi-width W [default 0.25].
    #[arg(long = "model-w", value_parser = positive)]
    pub w: Option<f64>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Draw amplitude vs throttle (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

/// `surge validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `surge limit-cycle`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct LimitCycleArgs {
    /// Throttle.
    #[command(flatten)]
    pub throttle: ThrottleArgs,
    /// Initial flow (default: the equilibrium flow + 0.01).
    #[arg(long, value_parser = finite)]
    pub phi0: Option<f64>,
    /// Initial pressure rise (default: the equilibrium pressure).
    #[arg(long, value_parser = finite)]
    pub psi0: Option<f64>,
    /// Give up after this time.
    #[arg(long, default_value = "5000", value_parser = positive)]
    pub t_max: f64,
    /// Model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}
