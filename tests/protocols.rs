//! Protocols: schedules, parallel sweeps, checkpoints and resume after a kill.

use std::process::Command;

mod common;
use common::{archtap, archtap_ok, files};
use std::time::{Duration, Instant};

const RUN: &[&str] = &[
    "tap",
    "--shape",
    "pentagon",
    "--grains",
    "300",
    "--width",
    "12",
    "--taps",
    "40",
    "--delta",
    "0.02",
    "--checkpoint-every",
    "2",
    "--snapshot-at",
    "5,40",
    "--last",
    "10",
];

#[test]
fn a_run_killed_at_random_moments_and_resumed_ends_byte_identical() {
    let d = tempfile::tempdir().unwrap();
    let whole = d.path().join("whole");
    let mut args = RUN.to_vec();
    args.extend_from_slice(&["--out", whole.to_str().unwrap()]);
    let t0 = Instant::now();
    archtap_ok(&args);
    let full = t0.elapsed();
    let reference = files(&whole);
    assert!(
        reference.contains_key("snapshots/tap-000005.json")
            && reference.contains_key("snapshots/tap-000040.json")
            && reference.contains_key("summary.json")
    );
    assert!(!reference.contains_key("checkpoint.json"));
    // Kill at pseudo-random fractions of the run's length (fixed, so the test is repeatable).
    for (k, frac) in [0.15f64, 0.5, 0.83].iter().enumerate() {
        let dir = d.path().join(format!("killed{k}"));
        let mut args = RUN.to_vec();
        args.extend_from_slice(&["--out", dir.to_str().unwrap()]);
        let mut child = Command::new(env!("CARGO_BIN_EXE_archtap"))
            .args(&args)
            .spawn()
            .unwrap();
        // Kill once the run has started (its run.json is written before the first tap).
        let started = Instant::now();
        while !dir.join("run.json").exists() && started.elapsed() < Duration::from_secs(20) {
            std::thread::sleep(Duration::from_millis(1));
        }
        std::thread::sleep(Duration::from_secs_f64(full.as_secs_f64() * frac));
        let _ = child.kill();
        let _ = child.wait();
        archtap_ok(&["tap", "--resume", dir.to_str().unwrap()]);
        let got = files(&dir);
        assert_eq!(
            got.keys().collect::<Vec<_>>(),
            reference.keys().collect::<Vec<_>>(),
            "kill at {frac}"
        );
        for (name, bytes) in &reference {
            assert!(
                got[name] == *bytes,
                "{name} differs after a kill at {frac} of the run"
            );
        }
    }
    // Resuming a finished run changes nothing, and removes the temporary files that a kill
    // in the middle of a write leaves.
    std::fs::write(whole.join(".final.json.tmp-999"), "{").unwrap();
    std::fs::write(whole.join("snapshots/.tap-000040.json.tmp-7"), "").unwrap();
    archtap_ok(&["tap", "--resume", whole.to_str().unwrap()]);
    assert_eq!(files(&whole), reference);
}

#[test]
fn sweeps_do_not_depend_on_the_number_of_jobs() {
    let d = tempfile::tempdir().unwrap();
    let run = |name: &str, jobs: &str| {
        let out = d.path().join(name);
        let o = archtap(&[
            "sweep",
            "--shape",
            "disk",
            "--grains",
            "120",
            "--width",
            "8",
            "--taps",
            "5",
            "--delta",
            "0.05",
            "--amplitudes",
            "1.2,2,3",
            "--jobs",
            jobs,
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{err}");
        (files(&out), err)
    };
    let (one, _) = run("one", "1");
    let (two, err) = run("two", "2");
    assert_eq!(one, two);
    assert!(one.contains_key("A1.200/summary.json") && one.contains_key("A3.000/series.csv"));

    // Without a terminal (here a pipe), one line on standard error as each run ends.
    let ended: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("archtap: run "))
        .collect();
    assert_eq!(ended.len(), 3, "{err}");
    for (k, line) in ended.iter().enumerate() {
        assert!(
            line.starts_with(&format!("archtap: run {}/3 finished in ", k + 1)),
            "{line}"
        );
    }
    for dir in ["A1.200", "A2.000", "A3.000"] {
        assert_eq!(
            ended.iter().filter(|l| l.ends_with(dir)).count(),
            1,
            "{err}"
        );
    }
}

#[test]
fn anneal_quench_and_sequential_limit_schedules() {
    let d = tempfile::tempdir().unwrap();
    let base = [
        "--shape", "disk", "--grains", "150", "--width", "8", "--delta", "0.05", "--last", "3",
    ];
    let an = d.path().join("anneal");
    let mut args = vec![
        "anneal",
        "--from-amplitude",
        "1.1",
        "--to-amplitude",
        "1.4",
        "--step",
        "0.1",
        "--taps",
        "3",
    ];
    args.extend_from_slice(&base);
    args.extend_from_slice(&["--out", an.to_str().unwrap()]);
    archtap_ok(&args);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(an.join("summary.json")).unwrap()).unwrap();
    let amps: Vec<f64> = s["segments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["amplitude"].as_f64().unwrap())
        .collect();
    assert_eq!(amps, vec![1.1, 1.2, 1.3, 1.4, 1.3, 1.2, 1.1]);
    assert_eq!(s["protocol"], "anneal");
    let series = std::fs::read_to_string(an.join("series.csv")).unwrap();
    assert_eq!(series.lines().count(), 1 + 21);
    assert!(series.lines().nth(10).unwrap().split(',').nth(1) == Some("1.4"));

    let q = d.path().join("quench");
    let mut args = vec![
        "quench",
        "--a1",
        "1.5",
        "--t1",
        "4",
        "--a2",
        "1.1",
        "--t2",
        "3",
        "--snapshot-at",
        "4,7",
    ];
    args.extend_from_slice(&base);
    args.extend_from_slice(&["--out", q.to_str().unwrap()]);
    archtap_ok(&args);
    assert!(
        q.join("snapshots/tap-000004.json").exists()
            && q.join("snapshots/tap-000007.json").exists()
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(q.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["segments"].as_array().unwrap().len(), 2);
    assert_eq!(s["amplitude"], 1.1);

    let sl = d.path().join("seq");
    let mut args = vec!["seqlimit", "--taps", "3"];
    args.extend_from_slice(&base);
    args.extend_from_slice(&["--out", sl.to_str().unwrap()]);
    archtap_ok(&args);
    let series = std::fs::read_to_string(sl.join("series.csv")).unwrap();
    for row in series.lines().skip(1) {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(f[1], "inf");
        assert_eq!(f[11], "0", "the sequential limit has no arches: {row}");
    }
}

#[test]
fn bad_protocol_input_exits_2() {
    let d = tempfile::tempdir().unwrap();
    let o = d.path().join("o");
    let o = o.to_str().unwrap();
    for (args, needle) in [
        (vec!["anneal", "--step", "0", "--out", o], "--step"),
        (
            vec!["quench", "--a2", "0.9", "--out", o],
            "invalid --a2 = 0.9",
        ),
        (
            vec!["sweep", "--amplitudes", "1.2,0.5", "--out", o],
            "--amplitude",
        ),
        (
            vec!["tap", "--snapshot-at", "200", "--taps", "10", "--out", o],
            "--snapshot-at",
        ),
        (vec!["tap", "--resume", "/nonexistent/run"], "--resume"),
        (vec!["sweep", "--jobs", "0", "--out", o], "--jobs"),
        (
            vec!["converge", "--deltas", "0.01,1e-9", "--out", o],
            "--delta = 1e-9: must be a number in [1e-6, 10]",
        ),
        (
            vec!["converge", "--shapes", "disk,blob", "--out", o],
            "blob",
        ),
    ] {
        let r = archtap(&args);
        assert_eq!(r.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!std::path::Path::new(o).exists(), "{args:?} left {o}");
        assert!(r.stdout.is_empty(), "{args:?} printed before failing");
    }
}

/// `converge --orders height,random`: one ladder per shape and order, in its own directory,
/// the order in the last column, the height ladder the same as `converge` alone gives (but
/// for the times), and the figure's second panel the time per tap against delta.
#[test]
fn converge_runs_each_order_and_plots_the_cost_against_delta() {
    let d = tempfile::tempdir().unwrap();
    let run = |out: &std::path::Path, orders: &[&str]| {
        let mut args = vec![
            "converge",
            "--shapes",
            "disk",
            "--grains",
            "60",
            "--width",
            "5",
            "--taps",
            "4",
            "--deltas",
            "0.2,0.1",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(orders);
        archtap_ok(&args)
    };
    let both = d.path().join("both");
    let text = run(&both, &["--orders", "height,random"]);
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("disk,"))
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 4, "{text}");
    assert_eq!(rows.iter().filter(|r| r[12] == "height").count(), 2);
    assert_eq!(rows.iter().filter(|r| r[12] == "random").count(), 2);
    assert!(
        rows.iter().all(|r| r[9].parse::<f64>().unwrap() > 0.0),
        "ms per tap"
    );
    assert!(
        both.join("disk-height")
            .join("d0.200")
            .join("summary.json")
            .exists()
    );
    assert!(
        both.join("disk-random")
            .join("d0.100")
            .join("summary.json")
            .exists()
    );
    // The height ladder is the one `converge --pmdm-order height` gives alone (phi, arches,
    // z; not the times).
    let alone = d.path().join("alone");
    let text = run(&alone, &["--pmdm-order", "height"]);
    let alone_rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("disk,"))
        .map(|l| l.split(',').collect())
        .collect();
    for (a, b) in alone_rows
        .iter()
        .zip(rows.iter().filter(|r| r[12] == "height"))
    {
        assert_eq!(a[..9], b[..9]);
    }
    // The random picks give another bed (another history).
    let random: Vec<_> = rows.iter().filter(|r| r[12] == "random").collect();
    assert_ne!(
        random[0][3], rows[0][3],
        "random and height orders gave the same phi"
    );
    let svg = std::fs::read_to_string(both.join("converge.svg")).unwrap();
    assert!(
        svg.contains("random order") && svg.contains("δ (diameters)"),
        "second panel"
    );
    let r = archtap(&[
        "converge",
        "--orders",
        "sideways",
        "--out",
        both.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2));
}

#[test]
fn converge_reports_each_step_against_the_limit() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("conv");
    let text = archtap_ok(&[
        "converge",
        "--grains",
        "70",
        "--width",
        "5",
        "--taps",
        "6",
        "--deltas",
        "0.2,0.1,0.05",
        "--out",
        out.to_str().unwrap(),
    ]);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "shape,delta,taps,phi,phi_err,arches,arches_err,z,z_err,ms_per_tap,phi_minus_limit,limit_err,pmdm_order"
    );
    assert_eq!(lines.iter().filter(|l| l.starts_with("disk,")).count(), 3);
    assert_eq!(
        lines.iter().filter(|l| l.starts_with("pentagon,")).count(),
        3
    );
    let csv = std::fs::read_to_string(out.join("converge.csv")).unwrap();
    assert_eq!(csv.lines().count(), 7);
    let svg = std::fs::read_to_string(out.join("converge.svg")).unwrap();
    assert!(svg.contains("ms per tap") && svg.contains("pentagon"));
    let r = archtap(&[
        "converge",
        "--deltas",
        "0.1,0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(r.status.code(), Some(2));
    let r = archtap(&["converge", "--seeds", "0", "--out", out.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--seeds"));
    // Several seeds: one run per seed and step, the mean of the seeds' values.
    let two = d.path().join("two");
    let text = archtap_ok(&[
        "converge",
        "--shapes",
        "disk",
        "--grains",
        "70",
        "--width",
        "5",
        "--taps",
        "6",
        "--deltas",
        "0.2",
        "--seeds",
        "2",
        "--seed",
        "4",
        "--out",
        two.to_str().unwrap(),
    ]);
    let phi = |dir: &str| -> f64 {
        let s = std::fs::read_to_string(two.join("disk").join(dir).join("summary.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        v["segments"][0]["columns"]["phi"]["mean"].as_f64().unwrap()
    };
    let mean = 0.5 * (phi("d0.200-seed4") + phi("d0.200-seed5"));
    let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    assert!(
        (row[3].parse::<f64>().unwrap() - mean).abs() < 1e-12,
        "{row:?}"
    );
}
