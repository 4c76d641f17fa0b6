//! The `archtap` command: parse, run, exit status (0 ok, 1 failure, 2 bad input).

mod cli;
mod flag_words;

use archtap::error::Error;
use archtap::names;
use archtap::run::Segment;
use archtap::shape::ShapeSpec;
use cli::{Cli, Command};
use std::io::Write;
use std::process::ExitCode;

/// `println!` that returns the write's error instead of panicking: a reader that closes the
/// pipe early (`archtap stats s.csv | head`) ends the command quietly ([`quiet_pipe`]).
macro_rules! outln {
    ($($t:tt)*) => {
        writeln!(std::io::stdout().lock(), $($t)*)?
    };
}

/// `print!` likewise.
macro_rules! out {
    ($($t:tt)*) => {
        write!(std::io::stdout().lock(), $($t)*)?
    };
}

/// True when `e` is a write to standard output closed by its reader (the `out!` macros'
/// errors, not a file's, which the library wraps naming the file): the reader stopped early,
/// which ends the command quietly and successfully, as command-line tools end. What a
/// command writes to files is written before it prints, whole.
fn quiet_pipe(e: &anyhow::Error) -> bool {
    e.downcast_ref::<std::io::Error>()
        .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Deposit { bed, out, force } => {
            let spec = ShapeSpec::lookup(&bed.shape)?;
            let line = archtap::app::run_deposit(&spec, &bed.params(), &out, force)?;
            outln!("{line}");
        }
        Command::Tap {
            bed,
            amplitude,
            taps,
            run,
        } => {
            let seg = Segment::constant(amplitude, taps);
            protocol(&run, run.spec("constant", &bed, seg)?)?
        }
        Command::Anneal {
            bed,
            from_amplitude,
            to_amplitude,
            step,
            taps,
            run,
        } => {
            let seg = Segment::anneal_checked(from_amplitude, to_amplitude, step, taps)?;
            protocol(&run, run.spec("anneal", &bed, seg)?)?
        }
        Command::Quench {
            bed,
            a1,
            t1,
            a2,
            t2,
            run,
        } => {
            let seg = Segment::quench(a1, t1, a2, t2);
            protocol(&run, run.spec("quench", &bed, seg)?)?
        }
        Command::Seqlimit { bed, taps, run } => {
            let seg = Segment::seqlimit(taps);
            protocol(&run, run.spec("seqlimit", &bed, seg)?)?
        }
        Command::Sweep {
            bed,
            amplitudes,
            taps,
            jobs,
            run,
        } => sweep(&bed, &amplitudes, taps, jobs, &run)?,
        Command::Plan {
            campaign,
            runs,
            binary,
            slurm,
            time,
            mem,
        } => {
            let limits = slurm.then_some(archtap::campaign::SlurmLimits { time, mem });
            plan(&campaign, &runs, binary, limits)?
        }
        Command::Figures {
            preset,
            campaign,
            runs,
            from,
            out,
            jobs,
        } => figures(&preset, campaign, runs, from, out, jobs)?,
        Command::Converge(c) => converge(&c)?,
        Command::Lag(l) => lag(&l)?,
        Command::Analyze { snapshot, json } => analyze(&snapshot, json)?,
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
        Command::Stats {
            series,
            last,
            segment,
            json,
        } => stats(&series, last, segment, json)?,
    }
    Ok(())
}

/// `converge`: the ladders of steps, the table printed as each ladder ends.
fn converge(c: &cli::ConvergeArgs) -> anyhow::Result<()> {
    // The header with the first ladder's rows: bad input prints nothing but the error.
    let mut header = Some(archtap::converge::TABLE_HEADER);
    let orders: Vec<_> = c.orders.iter().map(|o| o.order()).collect();
    archtap::converge::run_ladders(
        &c.shapes,
        &c.bed.params(),
        c.model.model()?,
        &orders,
        c.amplitude,
        c.taps,
        &c.deltas,
        c.seeds,
        &c.out,
        &mut |rows| {
            // The table is also written to converge.csv: a closed pipe loses nothing of it,
            // so the ladders go on.
            let mut o = std::io::stdout().lock();
            if let Some(h) = header.take() {
                let _ = writeln!(o, "{h}");
            }
            let _ = write!(o, "{rows}");
        },
    )?;
    outln!("{}", c.out.join("converge.svg").display());
    Ok(())
}

/// `lag`: the lag law of random picks, its table printed.
fn lag(l: &cli::LagArgs) -> anyhow::Result<()> {
    let params = l.bed.params();
    let source = archtap::app::LagSource {
        from: l.from.as_deref(),
        params: &params,
        taps: l.taps,
        amplitude: l.amplitude,
        delta: l.delta,
    };
    let spec = ShapeSpec::lookup(&l.bed.shape)?;
    let table = archtap::app::run_lag(&spec, &source, l.expand, &l.deltas, &l.heights, &l.out)?;
    out!("{table}");
    outln!("{}", l.out.join("lag.svg").display());
    Ok(())
}

/// `analyze`: the observables of a snapshot, as a report or JSON.
fn analyze(snapshot: &std::path::Path, json: bool) -> anyhow::Result<()> {
    let (snap, obs) = archtap::app::analyze(snapshot)?;
    if json {
        outln!("{}", serde_json::to_string_pretty(&obs)?);
    } else {
        out!("{}", archtap::app::analyze_report(&snap, &obs));
    }
    Ok(())
}

/// `stats`: the steady statistics of a series (or of one of its segments of constant
/// amplitude) over its last `last` rows (default: half of them, at most 1000, as `tap`).
fn stats(
    series: &std::path::Path,
    last: Option<usize>,
    segment: Option<usize>,
    json: bool,
) -> anyhow::Result<()> {
    if last == Some(0) {
        return Err(Error::param("--last", 0, "an integer >= 1").into());
    }
    let all = archtap::output::Series::read(series)?;
    let segs = all.segments();
    // The tap numbers of a segment's rows (a run from a tapped snapshot counts on from it).
    let tap_of = |row: usize| all.rows.get(row).map_or(row as f64 + 1.0, |r| r[0]);
    let s = match segment {
        Some(k) => all.segment(k).ok_or_else(|| {
            Error::param("--segment", k, format!("an integer in [1, {}]", segs.len()))
        })?,
        None if segs.len() > 1 => {
            let named: Vec<String> = segs
                .iter()
                .enumerate()
                .map(|(k, (a, first, n))| {
                    format!(
                        "{}: taps {}-{} at A = {a}",
                        k + 1,
                        tap_of(*first),
                        tap_of(first + n - 1)
                    )
                })
                .collect();
            return Err(Error::param(
                "--segment",
                "none",
                format!(
                    "a segment of constant amplitude, for this series holds {}: {}",
                    segs.len(),
                    named.join("; ")
                ),
            )
            .into());
        }
        None => all,
    };
    // As the run averaged it: half the shortest segment of the whole series, at most 1000.
    let last = last.unwrap_or_else(|| {
        let schedule: Vec<archtap::run::Segment> = segs
            .iter()
            .map(|&(_, _, n)| archtap::run::Segment {
                amplitude: None,
                taps: n as u64,
            })
            .collect();
        archtap::run::default_last(&schedule)
    });
    if json {
        outln!("{}", serde_json::to_string_pretty(&s.steady_stats(last))?);
    } else {
        out!("{}", archtap::app::stats_table(&s, last));
    }
    Ok(())
}

/// `--jobs`: the given count (at least 1), or the number of cores.
fn jobs_or_cores(jobs: Option<usize>) -> Result<usize, Error> {
    match jobs {
        Some(0) => Err(Error::param("--jobs", 0, "an integer >= 1")),
        Some(j) => Ok(j),
        None => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
    }
}

fn protocol(run: &cli::RunArgs, spec: archtap::run::RunSpec) -> anyhow::Result<()> {
    run.check_out()?;
    let dir = run.dir();
    let line = if run.resume.is_some() {
        if !dir.join(names::CHECKPOINT).exists() && !dir.join(names::FINAL).exists() {
            eprintln!(
                "archtap: {} has no checkpoint yet: the run starts again from tap 1",
                dir.display()
            );
        }
        archtap::app::run_protocol(None, &dir, true, true)?
    } else {
        archtap::app::run_protocol(Some(&spec), &dir, false, true)?
    };
    outln!("{line}");
    Ok(())
}

fn main() -> ExitCode {
    // A file size limit (ulimit -f) must fail a write with an error that names the file,
    // not end the process with SIGXFSZ.
    // SAFETY: setting a signal's disposition to SIG_IGN before any thread starts.
    unsafe {
        libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
    }
    let matches = <Cli as clap::CommandFactory>::command().get_matches();
    let checked = cli::check_applicable(&matches)
        .map_err(anyhow::Error::from)
        .and_then(|()| {
            <Cli as clap::FromArgMatches>::from_arg_matches(&matches).map_err(|e| e.exit())
        });
    match checked.and_then(run) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if quiet_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            // A library error without context is told in the command line's words.
            let lib = e.downcast_ref::<archtap::error::Error>();
            match lib {
                Some(le) if e.chain().count() == 1 => {
                    eprintln!("archtap: error: {}", flag_words::in_flag_words(le));
                }
                _ => eprintln!("archtap: error: {e}"),
            }
            let input = lib.is_some_and(|e| e.is_input_error());
            ExitCode::from(if input { 2 } else { 1 })
        }
    }
}

/// `archtap sweep`: constant tapping at each amplitude (or `--resume` of a sweep), one line
/// per amplitude.
fn sweep(
    bed: &cli::BedArgs,
    amplitudes: &[f64],
    taps: u64,
    jobs: Option<usize>,
    run: &cli::RunArgs,
) -> anyhow::Result<()> {
    let jobs = jobs_or_cores(jobs)?;
    run.check_out()?;
    let dir = run.dir();
    let resume = run.resume.is_some();
    let summaries = if resume {
        archtap::run::resume_sweep(&dir, jobs)?
    } else {
        let seg = Segment::constant(1.5, taps);
        let base = run.spec("constant", bed, seg)?;
        archtap::run::sweep(&base, amplitudes, &dir, jobs, false)?
    };
    for s in summaries {
        let phi = s.mean_text("phi");
        outln!(
            "A = {}: phi {phi} over the last {} of {} taps",
            s.amplitude.unwrap_or(f64::NAN),
            s.last.min(s.taps),
            s.taps
        );
    }
    Ok(())
}

/// `archtap plan`: one command per run of a campaign, or a Slurm job-array script.
fn plan(
    campaign: &std::path::Path,
    runs: &std::path::Path,
    binary: Option<String>,
    slurm: Option<archtap::campaign::SlurmLimits>,
) -> anyhow::Result<()> {
    if let Some(l) = &slurm {
        l.validate()?;
    }
    // A preset by name, unless a file of that name is there.
    let preset = campaign.to_str().filter(|name| {
        !campaign.exists() && archtap::campaign::PRESETS.iter().any(|p| p.0 == *name)
    });
    let c = match preset {
        Some(name) => archtap::campaign::Campaign::preset(name)?,
        None => archtap::campaign::Campaign::read(campaign)?,
    };
    let binary = binary.unwrap_or_else(|| {
        std::env::current_exe().map_or_else(|_| "archtap".into(), |p| p.display().to_string())
    });
    let text = if let Some(limits) = &slurm {
        // Compute nodes may start a task in another directory: the runs by absolute path.
        let root = std::path::absolute(runs).map_err(|e| Error::Io {
            what: "cannot resolve the path of --runs",
            path: runs.to_path_buf(),
            source: e,
        })?;
        archtap::campaign::slurm_script(&c, &root, &binary, limits)
    } else {
        c.runs
            .iter()
            .map(|r| archtap::campaign::command(r, runs, &binary) + "\n")
            .collect()
    };
    // A reader that stops early (`| head`) closes the pipe: stop quietly.
    if let Err(e) = std::io::stdout().lock().write_all(text.as_bytes())
        && e.kind() != std::io::ErrorKind::BrokenPipe
    {
        return Err(e.into());
    }
    Ok(())
}

/// `archtap figures`: runs (or reuses) a campaign, or reads finished runs, and renders.
fn figures(
    preset: &str,
    campaign: Option<std::path::PathBuf>,
    runs: Option<std::path::PathBuf>,
    from: Option<std::path::PathBuf>,
    out: Option<std::path::PathBuf>,
    jobs: Option<usize>,
) -> anyhow::Result<()> {
    let jobs = jobs_or_cores(jobs)?;
    let source = match from {
        Some(dir) => archtap::app::FigureSource::Finished(dir),
        None => archtap::app::FigureSource::Campaign {
            campaign: match &campaign {
                Some(p) => archtap::campaign::Campaign::read(p)?,
                None => archtap::campaign::Campaign::preset(preset)?,
            },
            what: match &campaign {
                Some(p) => format!("--campaign {}", p.display()),
                None => format!("--preset {preset}"),
            },
            runs,
        },
    };
    let (out, written) =
        archtap::app::make_figures(source, out, jobs, &mut |m| eprintln!("archtap: {m}"))?;
    for w in &written {
        outln!("{}", out.join(&w.svg).display());
    }
    Ok(())
}
