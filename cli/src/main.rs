//! `haptic`: run, record and analyse multirate wave-transform haptic experiments.
//!
//! Exit status: 0 ok, 1 the run itself failed (a device fault), 2 bad input, 130/143
//! interrupted by SIGINT/SIGTERM (the recording is finalized first).

#![forbid(unsafe_code)]

use clap::Parser;
use haptic_cli::args::{AnalyzeCommand, Cli, Command, SweepCommand};
use haptic_cli::commands::{analyze, device, export, impedance, inspect, plot, run, serve_ve, sweep};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // one line: clap's first line names the argument and the bad value
            let rendered = e.to_string();
            eprintln!("{}", rendered.lines().next().unwrap_or("error: invalid arguments"));
            return ExitCode::from(2);
        }
    };
    let result = match &cli.command {
        Command::Run(args) => run::run(args),
        Command::Inspect(args) => inspect::inspect(args),
        Command::Export(args) => export::export(args),
        Command::Plot(args) => plot::plot(args),
        Command::Analyze(AnalyzeCommand::Scattering(args)) => analyze::scattering(args),
        Command::Analyze(AnalyzeCommand::Energy(args)) => analyze::energy(args),
        Command::Analyze(AnalyzeCommand::Impedance(args)) => impedance::impedance(args),
        Command::Sweep(SweepCommand::Stability(args)) => sweep::stability(args),
        Command::Sweep(SweepCommand::Zwidth(args)) => sweep::zwidth(args),
        Command::Sweep(SweepCommand::Rendering(args)) => sweep::rendering(args),
        Command::ServeVe(args) => serve_ve::serve_ve(args),
        Command::Device(args) => device::device(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            if let Some(message) = failure.message() {
                eprintln!("error: {message}");
            }
            ExitCode::from(failure.exit_code())
        }
    }
}
