//! `haptic`: run, record and analyse multirate wave-transform haptic experiments.
//!
//! Exit status: 0 ok, 1 the run itself failed (a device fault), 2 bad input.

use clap::Parser;
use haptic_cli::args::{Cli, Command, RunArgs};
use haptic_cli::report;
use haptic_cli::simulate::simulate;
use std::process::ExitCode;

/// A failure, with the exit status it maps to.
enum Failure {
    BadInput(String),
    RunFailed(String),
}

fn run(args: &RunArgs) -> Result<(), Failure> {
    let scenario = args
        .scenario()
        .map_err(|e| Failure::BadInput(e.to_string()))?;
    let resolved = scenario
        .resolve()
        .map_err(|e| Failure::BadInput(e.to_string()))?;
    let experiment =
        simulate(&resolved).map_err(|e| Failure::RunFailed(format!("run failed: {e}")))?;
    let s = &experiment.summary;
    if args.json {
        let json =
            serde_json::to_string_pretty(s).map_err(|e| Failure::RunFailed(e.to_string()))?;
        println!("{json}");
    } else {
        let downsample = match scenario.downsample {
            haptic_driver::rate::DownsampleRule::First => "first",
            haptic_driver::rate::DownsampleRule::Mean => "mean",
        };
        print!(
            "{}",
            report::readable(s, downsample, scenario.b, scenario.damping_nms_per_rad)
        );
    }
    Ok(())
}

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
            eprintln!(
                "{}",
                rendered
                    .lines()
                    .next()
                    .unwrap_or("error: invalid arguments")
            );
            return ExitCode::from(2);
        }
    };
    let result = match &cli.command {
        Command::Run(args) => run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::BadInput(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(2)
        }
        Err(Failure::RunFailed(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(1)
        }
    }
}
