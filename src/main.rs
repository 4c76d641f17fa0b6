//! The `archtap` command: parse, run, exit status (0 ok, 1 failure, 2 bad input).

mod cli;

use archtap::shape::ShapeSpec;
use clap::Parser;
use cli::{Cli, Command};
use std::process::ExitCode;

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Deposit { bed, out } => {
            let spec = ShapeSpec::lookup(&bed.shape)?;
            let line = archtap::app::run_deposit(&spec, &bed.params(), &out)?;
            println!("{line}");
        }
        Command::Tap {
            bed,
            tap,
            from,
            out,
        } => {
            let spec = if from.is_some() {
                ShapeSpec::disk()
            } else {
                ShapeSpec::lookup(&bed.shape)?
            };
            let run = archtap::app::TapRun {
                spec,
                deposit: bed.params(),
                tap: tap.params(),
                taps: tap.taps,
                from,
                out,
                progress: true,
            };
            println!("{}", archtap::app::run_tap(&run)?);
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("archtap: error: {e}");
            let input = e
                .downcast_ref::<archtap::error::Error>()
                .is_some_and(|e| e.is_input_error());
            ExitCode::from(if input { 2 } else { 1 })
        }
    }
}
