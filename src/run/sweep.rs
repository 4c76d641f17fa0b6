use super::files::{io_err, read_spec};
use super::runner::{resume, run};
use super::spec::{RunSpec, Segment};
use crate::error::{Error, Result};
use crate::names;
use crate::output::Summary;
use crate::snapshot::ensure_dir;
use std::path::{Path, PathBuf};

/// Directory name of one amplitude's run inside a sweep (`A1.500`).
pub fn amplitude_dir(a: f64) -> String {
    format!("A{a:.3}")
}

/// Runs one constant-tapping run per amplitude into `out/A<a>/`, `jobs` at a time
/// (results do not depend on `jobs`). With `resume`, continues the runs found there.
pub fn sweep(
    base: &RunSpec,
    amplitudes: &[f64],
    out: &Path,
    jobs: usize,
    resume_existing: bool,
) -> Result<Vec<Summary>> {
    if amplitudes.is_empty() {
        return Err(Error::param(
            "amplitudes",
            "empty",
            "a comma-separated list of numbers > 1",
        ));
    }
    // Each amplitude has its own directory, named to three decimals.
    for (k, &a) in amplitudes.iter().enumerate() {
        if amplitudes[..k]
            .iter()
            .any(|&b| amplitude_dir(b) == amplitude_dir(a))
        {
            return Err(Error::param(
                "amplitudes",
                format!("{a} listed twice"),
                "amplitudes that differ in their first three decimals, each listed once",
            ));
        }
    }
    let specs: Vec<(RunSpec, PathBuf)> = amplitudes
        .iter()
        .map(|&a| {
            let mut s = base.clone();
            s.protocol = "constant".into();
            let taps = s.total_taps();
            s.schedule = vec![Segment {
                amplitude: Some(a),
                taps,
            }];
            (s, out.join(amplitude_dir(a)))
        })
        .collect();
    for (s, _) in &specs {
        s.validate()?;
    }
    ensure_dir(out)?;
    run_many(&specs, jobs, resume_existing)
}

/// Continues every run of the sweep in `dir` (its `A*/run.json`), `jobs` at a time.
pub fn resume_sweep(dir: &Path, jobs: usize) -> Result<Vec<Summary>> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io_err("cannot read --resume sweep", dir))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join(names::RUN).exists())
        .collect();
    dirs.sort();
    if dirs.is_empty() {
        return Err(Error::param(
            "resume",
            dir.display(),
            "a sweep's directory, holding one run per amplitude (A*/run.json); tap 'resume' continues a single run",
        ));
    }
    let specs = dirs
        .into_iter()
        .map(|d| Ok((read_spec(&d)?, d)))
        .collect::<Result<Vec<_>>>()?;
    run_many(&specs, jobs, true)
}

/// The line that tells, without a terminal, that the `k`-th of `total` runs to end (in
/// `dir`, after `took`) is finished or failed (its error is reported after every run ends).
fn run_ended(k: usize, total: usize, dir: &Path, ok: bool, took: std::time::Duration) -> String {
    format!(
        "archtap: run {k}/{total} {} in {:.0} s: {}",
        if ok { "finished" } else { "failed" },
        took.as_secs_f64(),
        dir.display()
    )
}

/// Runs independent runs `jobs` at a time, longest first (taps times grains); each resumes
/// when `resume_existing` and its directory holds a run with the same specification.
/// Results come in the order of `specs`, and each run's output is the same whatever `jobs`.
/// Progress goes to standard error: a bar on a terminal, else one line as each run ends.
pub fn run_many(
    specs: &[(RunSpec, PathBuf)],
    jobs: usize,
    resume_existing: bool,
) -> Result<Vec<Summary>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| {
            Error::param(
                "jobs",
                jobs,
                format!("a thread count this machine can start ({e})"),
            )
        })?;
    // Progress over runs on a terminal (each run's own bar would interleave); without one
    // (a log file, a pipe), a line on standard error as each run ends.
    let pb = crate::output::progress_bar(specs.len() as u64, true);
    let lines = !std::io::IsTerminal::is_terminal(&std::io::stderr());
    // Runs ended so far, counted and told under one lock, so that the lines come in order.
    let ended = std::sync::Mutex::new(0usize);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{bar:40} {pos}/{len} runs  elapsed {elapsed}  ETA {eta}",
    ) {
        pb.set_style(style);
    }
    // Longest runs first (taps times grains), so that one long run does not start last.
    let mut order: Vec<usize> = (0..specs.len()).collect();
    order.sort_by_key(|&k| {
        let s = &specs[k].0;
        std::cmp::Reverse(s.total_taps().saturating_mul(s.deposit.grains as u64))
    });
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<std::sync::Mutex<Option<Result<Summary>>>> =
        specs.iter().map(|_| std::sync::Mutex::new(None)).collect();
    pool.scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|_| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&idx) = order.get(k) else { break };
                    let (s, dir) = &specs[idx];
                    let began = std::time::Instant::now();
                    let r = if resume_existing && read_spec(dir).is_ok_and(|old| s.same_run(&old)) {
                        resume(dir, false)
                    } else {
                        run(s, dir, false)
                    };
                    pb.inc(1);
                    if lines {
                        let mut k = ended.lock().unwrap_or_else(|e| e.into_inner());
                        *k += 1;
                        eprintln!(
                            "{}",
                            run_ended(*k, specs.len(), dir, r.is_ok(), began.elapsed())
                        );
                    }
                    *results[idx].lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
                }
            });
        }
    });
    let out = results
        .into_iter()
        .map(|m| {
            m.into_inner()
                .unwrap_or_else(|e| e.into_inner())
                .unwrap_or_else(|| Err(Error::param("jobs", jobs, "at least 1")))
        })
        .collect::<Result<Vec<_>>>();
    pb.finish_and_clear();
    out
}
