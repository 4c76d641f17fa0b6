//! Run directories a user can trust: one writer, checked resumes, write errors that say what
//! failed, and faults injected at exact points (`ARCHTAP_FAULT=<file>@<n>` kills the process
//! with SIGKILL half-way through its n-th write of that file).

use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

mod common;
use common::{archtap, archtap_ok, files};

/// A short checkpointed run: 20 taps, checkpoints at 5, 10, 15, a snapshot at tap 5.
fn run_args(out: &Path) -> Vec<String> {
    [
        "tap",
        "--shape",
        "pentagon",
        "--grains",
        "200",
        "--width",
        "10",
        "--taps",
        "20",
        "--delta",
        "0.02",
        "--checkpoint-every",
        "5",
        "--snapshot-at",
        "5",
        "--last",
        "10",
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([out.display().to_string()])
    .collect()
}

fn archtap_with(env: &[(&str, &str)], args: &[String]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_archtap"))
        .args(args)
        .envs(env.iter().copied())
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Temporary files (`.name.tmp-pid`) anywhere below `dir`.
fn temps(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let name = e.file_name().to_string_lossy().into_owned();
            if p.is_dir() {
                stack.push(p);
            } else if name.contains(".tmp-") {
                out.push(p.display().to_string());
            }
        }
    }
    out
}

/// The finished reference run, computed once per test that needs it.
fn reference(root: &Path) -> (PathBuf, std::collections::BTreeMap<String, Vec<u8>>) {
    let whole = root.join("whole");
    let o = archtap_with(&[], &run_args(&whole));
    assert!(o.status.success(), "{}", stderr(&o));
    let f = files(&whole);
    assert!(f.contains_key("snapshots/tap-000005.json") && f.contains_key("summary.json"));
    (whole, f)
}

/// Asserts two file maps are equal, naming the files that differ (never printing bytes).
fn assert_same(
    got: &std::collections::BTreeMap<String, Vec<u8>>,
    want: &std::collections::BTreeMap<String, Vec<u8>>,
    ctx: &str,
) {
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        want.keys().collect::<Vec<_>>(),
        "{ctx}"
    );
    let differ: Vec<&String> = want.keys().filter(|k| got[*k] != want[*k]).collect();
    assert!(differ.is_empty(), "{ctx}: {differ:?} differ");
}

/// `figures --from root`, whose only run is left out: it exits 2 (nothing to draw), and says
/// it skipped the run and why (`why` in its message).
fn figures_skip_only(root: &Path, why: &str) {
    let fig = root.join("fig");
    let o = archtap(&[
        "figures",
        "--from",
        root.to_str().unwrap(),
        "--out",
        fig.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("skipped") && stderr(&o).contains(why),
        "{}",
        stderr(&o)
    );
}

/// Keeps the header and the first `rows` rows of a series.
fn keep_rows(series: &Path, rows: usize) {
    let text = std::fs::read_to_string(series).unwrap();
    let kept: String = text.split_inclusive('\n').take(rows + 1).collect();
    std::fs::write(series, kept).unwrap();
}

#[test]
fn a_kill_at_any_write_resumes_to_the_uninterrupted_result() {
    let d = tempfile::tempdir().unwrap();
    let (_, want) = reference(d.path());
    // The header is series.csv's first write, so @8 dies in the middle of tap 7's row.
    let points = [
        "series.csv@8",
        "tap-000005.json@1",
        "checkpoint.json@2",
        "final.json@1",
        "final.svg@1",
        "summary.json@1",
        "run.json@1",
    ];
    for (k, point) in points.iter().enumerate() {
        let dir = d.path().join(format!("killed{k}"));
        let o = archtap_with(&[("ARCHTAP_FAULT", point)], &run_args(&dir));
        assert_eq!(
            o.status.signal(),
            Some(9),
            "{point}: the fault must kill the run, got {:?}: {}",
            o.status,
            stderr(&o)
        );
        // A kill before run.json exists leaves nothing to resume: the run starts again.
        let again = if dir.join("run.json").exists() {
            archtap(&["tap", "--resume", dir.to_str().unwrap()])
        } else {
            archtap_with(&[], &run_args(&dir))
        };
        assert!(again.status.success(), "{point}: {}", stderr(&again));
        assert_eq!(temps(&dir), Vec::<String>::new(), "{point}");
        let got = files(&dir);
        assert_eq!(
            got.keys().collect::<Vec<_>>(),
            want.keys().collect::<Vec<_>>(),
            "{point}"
        );
        for (name, bytes) in &want {
            assert!(
                got[name] == *bytes,
                "{name} differs after a kill at {point}"
            );
        }
    }
}

#[test]
fn a_series_short_of_its_checkpoint_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("run");
    // Killed while writing final.json: the checkpoint at tap 15 stays, the series has 20 rows.
    let o = archtap_with(&[("ARCHTAP_FAULT", "final.json@1")], &run_args(&dir));
    assert_eq!(o.status.signal(), Some(9));
    keep_rows(&dir.join("series.csv"), 14);
    // The kill's half-written temporary file is no data: a resume may remove it.
    let mut before = files(&dir);
    before.retain(|k, _| !k.contains(".tmp-"));
    let o = archtap(&["tap", "--resume", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let msg = stderr(&o);
    assert!(
        msg.contains("checkpoint is at tap 15") && msg.contains("14 complete rows"),
        "{msg}"
    );
    assert_same(&files(&dir), &before, "a refused resume must touch nothing");
    // A row missing in the middle is found too.
    let text = std::fs::read_to_string(dir.join("series.csv")).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.remove(4);
    std::fs::write(dir.join("series.csv"), lines.join("\n") + "\n").unwrap();
    let o = archtap(&["tap", "--resume", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("row 4 is not tap 4"), "{}", stderr(&o));
}

#[test]
fn an_edited_specification_is_refused_on_resume() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("run");
    let o = archtap_with(&[("ARCHTAP_FAULT", "final.json@1")], &run_args(&dir));
    assert_eq!(o.status.signal(), Some(9));
    let spec = std::fs::read_to_string(dir.join("run.json")).unwrap();
    let edited = spec.replacen("\"delta\": 0.02", "\"delta\": 0.01", 1);
    assert_ne!(edited, spec);
    std::fs::write(dir.join("run.json"), &edited).unwrap();
    let o = archtap(&["tap", "--resume", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("run.json was changed"),
        "{}",
        stderr(&o)
    );
    // Restored, it resumes.
    std::fs::write(dir.join("run.json"), &spec).unwrap();
    archtap_ok(&["tap", "--resume", dir.to_str().unwrap()]);
}

#[test]
fn a_finished_run_short_of_its_taps_is_reported_not_declared_done() {
    let d = tempfile::tempdir().unwrap();
    let (whole, _) = reference(d.path());
    keep_rows(&whole.join("series.csv"), 13);
    let o = archtap(&["tap", "--resume", whole.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let msg = stderr(&o);
    assert!(
        msg.contains("marked finished") && msg.contains("13 rows for the 20 taps"),
        "{msg}"
    );
    // A reader leaves it out, and says why.
    // It was the only run: nothing is left to draw, which is an error.
    figures_skip_only(d.path(), "13 rows for the 20 taps");
}

#[test]
fn a_second_writer_is_refused_and_readers_skip_the_run_in_progress() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("busy");
    let mut long = run_args(&dir);
    let taps = long.iter().position(|a| a == "--taps").unwrap();
    long[taps + 1] = "100000".into();
    let mut first = Command::new(env!("CARGO_BIN_EXE_archtap"))
        .args(&long)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while archtap::lock::holder(&dir).is_none() {
        assert!(
            t.elapsed() < Duration::from_secs(30),
            "the run never took its lock"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let holder = format!("process {}", first.id());
    // Same --out, another seed: refused with and without --force, naming the holder.
    for force in [false, true] {
        let mut args = run_args(&dir);
        args.extend(["--seed".into(), "2".into()]);
        if force {
            args.push("--force".into());
        }
        let o = archtap_with(&[], &args);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(&holder), "{}", stderr(&o));
    }
    let o = archtap(&["tap", "--resume", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains(&holder), "{}", stderr(&o));
    // A reader says which run it skipped.
    figures_skip_only(d.path(), "in progress");
    // The directory still belongs to the first run (seed 1).
    let spec = std::fs::read_to_string(dir.join("run.json")).unwrap();
    assert!(spec.contains("\"seed\": 1,"), "{spec}");
    let _ = first.kill();
    let _ = first.wait();
    // Once its writer is gone (killed), the lock is free again.
    assert!(archtap::lock::holder(&dir).is_none());
}

#[test]
fn a_writer_on_another_host_is_not_joined_and_a_finished_run_leaves_no_lock() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().join("shared");
    let o = archtap_with(&[], &run_args(&dir));
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let lock = dir.join(archtap::lock::LOCK_FILE);
    assert!(!lock.exists(), "a finished run removes its lock file");
    // As on a cluster's shared file system that does not forward locks: a writer on another
    // node holds the run, and this host sees no kernel lock.
    std::fs::write(
        &lock,
        "process 777 on compute-42 since unix time 1: archtap tap --resume shared\n",
    )
    .unwrap();
    std::fs::remove_file(dir.join("summary.json")).unwrap();
    let o = archtap(&["tap", "--resume", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("compute-42") && stderr(&o).contains("cannot see"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_file_size_limit_fails_with_a_message_and_a_resumable_run() {
    let d = tempfile::tempdir().unwrap();
    let (_, want) = reference(d.path());
    let dir = d.path().join("limited");
    let o = archtap_with(&[("ARCHTAP_FAULT", "final.json@1")], &run_args(&dir));
    assert_eq!(o.status.signal(), Some(9));
    let checkpoint = std::fs::read(dir.join("checkpoint.json")).unwrap();
    let final_size = want["final.json"].len() as u64;
    // A limit below final.json's size (in 512-byte blocks, as sh's ulimit -f counts them
    // when it counts in 1024 the limit is only larger) but above the series'.
    let blocks = final_size / 1024 / 2;
    assert!(blocks * 512 > want["series.csv"].len() as u64 * 2);
    let cmd = format!("ulimit -f {blocks} && exec \"$0\" tap --resume \"$1\"",);
    let o = Command::new("sh")
        .args([
            "-c",
            &cmd,
            env!("CARGO_BIN_EXE_archtap"),
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.signal(),
        None,
        "killed by a signal: {}",
        stderr(&o)
    );
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let msg = stderr(&o);
    assert!(
        msg.contains("cannot write") && msg.contains("final.json"),
        "{msg}"
    );
    assert_eq!(temps(&dir), Vec::<String>::new());
    assert!(!dir.join("final.json").exists());
    assert_eq!(
        std::fs::read(dir.join("checkpoint.json")).unwrap(),
        checkpoint
    );
    // Without the limit it ends as the uninterrupted run did.
    archtap_ok(&["tap", "--resume", dir.to_str().unwrap()]);
    assert_same(&files(&dir), &want, "resumed after the limit");
}

#[test]
fn an_unwritable_out_fails_with_exit_1_naming_it() {
    let d = tempfile::tempdir().unwrap();
    let ro = d.path().join("ro");
    std::fs::create_dir(&ro).unwrap();
    let mut perms = std::fs::metadata(&ro).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perms, 0o555);
    std::fs::set_permissions(&ro, perms).unwrap();
    // Root writes through permissions: there, a directory nobody can write stands in.
    let target = if std::fs::write(ro.join("probe"), b"").is_ok() {
        PathBuf::from("/proc/archtap-unwritable")
    } else {
        ro.join("run")
    };
    let o = archtap_with(&[], &run_args(&target));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("cannot write") && stderr(&o).contains(&target.display().to_string()),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_figure_rendering_killed_mid_write_is_redone_by_a_rerun() {
    let d = tempfile::tempdir().unwrap();
    let runs = d.path().join("runs");
    std::fs::create_dir(&runs).unwrap();
    let o = archtap_with(&[], &run_args(&runs.join("one")));
    assert!(o.status.success(), "{}", stderr(&o));
    let fig = |out: &Path, env: &[(&str, &str)]| {
        archtap_with(
            env,
            &[
                "figures".to_string(),
                "--from".into(),
                runs.display().to_string(),
                "--out".into(),
                out.display().to_string(),
            ],
        )
    };
    // The same --out both times: the README names it.
    let out = d.path().join("fig");
    assert!(fig(&out, &[]).status.success());
    let want = files(&out);
    assert!(want.contains_key("README.md"));
    std::fs::remove_dir_all(&out).unwrap();
    let o = fig(&out, &[("ARCHTAP_FAULT", "README.md@1")]);
    assert_eq!(o.status.signal(), Some(9), "{}", stderr(&o));
    assert!(
        !temps(&out).is_empty(),
        "the kill should leave a temporary file"
    );
    assert!(fig(&out, &[]).status.success());
    assert_eq!(temps(&out), Vec::<String>::new());
    assert_same(&files(&out), &want, "figures rerun");
}
