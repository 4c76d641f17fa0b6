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
            last,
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
                last,
            };
            println!("{}", archtap::app::run_tap(&run)?);
        }
        Command::Analyze { snapshot, json } => {
            let (snap, obs) = archtap::app::analyze(&snapshot)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&obs)?);
            } else {
                print!("{}", archtap::app::analyze_report(&snap, &obs));
            }
        }
        Command::Render {
            snapshot,
            out,
            arches,
            crop,
        } => archtap::app::render_file(&snapshot, &out, arches, crop)?,
        Command::Export {
            snapshot,
            format,
            out,
        } => archtap::app::export_file(&snapshot, &format, &out)?,
        Command::Stats { series, last, json } => {
            if last == 0 {
                return Err(archtap::error::Error::param("--last", last, "an integer >= 1").into());
            }
            let s = archtap::app::Series::read(&series)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&s.steady_stats(last))?);
            } else {
                print!("{}", archtap::app::stats_table(&s, last));
            }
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
