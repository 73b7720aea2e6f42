//! `surge`: find where a compression system surges, see its limit cycle, and design and compare
//! anti-surge controllers.
//!
//! A thin `main`: parse, run one command, turn any error into one line on stderr and exit 2.

use surge_cli::{cli, commands, output};

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            if output::is_broken_pipe(&err) {
                return ExitCode::SUCCESS;
            }
            eprintln!("surge: error: {err:#}");
            ExitCode::from(2)
        }
    }
}
