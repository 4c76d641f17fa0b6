//! Regressions of issue 20 (taps that reach real steady states): the tap model's sources of
//! randomness. Under the height-order PMDM with the wall shake only, a tapped disk bed is a
//! fixed point of the tap; random picks and all-grain horizontal noise must each end that,
//! keep every invariant of a resting bed, and be reproducible from the seed.

mod common;

use archtap::bed::Bed;
use archtap::engine::tap::{PmdmOrder, TapModel, XNoise, shake};
use archtap::engine::{DepositParams, TapParams, deposit, tap};
use archtap::grain::{Disk, Grain, Polygon, PolygonKind};
use archtap::observables::measure;
use archtap::shape::ShapeSpec;
use archtap::stats::{distinct_values, is_frozen};
use common::{archtap, archtap_ok, assert_resting_bed};

fn disk_bed(grains: usize, width: f64) -> Bed<Disk> {
    let p = DepositParams {
        grains,
        width,
        ..Default::default()
    };
    deposit::<Disk>(&ShapeSpec::disk(), (), &p).unwrap()
}

fn model(order: PmdmOrder, noise: XNoise) -> TapModel {
    TapModel {
        pmdm_order: order,
        x_noise: noise,
        ..Default::default()
    }
}

#[test]
fn the_default_is_random_picks_with_the_wall_shake_at_delta_0_04() {
    let m = TapModel::default();
    assert_eq!((m.pmdm_order, m.x_noise), (PmdmOrder::Random, XNoise::Wall));
    assert_eq!(archtap::engine::tap::DEFAULT_DELTA, 0.04);
    assert_eq!(archtap::engine::TapParams::default().delta, 0.04);
    assert_eq!(archtap::engine::TapParams::default().model, m);
    let former = TapModel::height_all();
    assert_eq!(
        (former.pmdm_order, former.x_noise, former.x_noise_width),
        (PmdmOrder::Height, XNoise::All, 0.5)
    );
    assert_eq!(former.label(), "height+all(0.5)");
    let w = TapModel::as_written();
    assert_eq!((w.pmdm_order, w.x_noise), (PmdmOrder::Height, XNoise::Wall));
    // A run.json written before the tap model existed was run as written.
    let old = r#"{"protocol":"constant","shape":"disk","deposit":{"grains":100},"delta":0.01,
        "max_sweeps":0,"schedule":[{"amplitude":1.5,"taps":2}],"from":null,"last":1,
        "snapshot_at":[],"checkpoint_every":0}"#;
    let spec: archtap::run::RunSpec = serde_json::from_str(old).unwrap();
    assert_eq!(spec.model, TapModel::as_written());
}

/// phi after each of `taps` taps at A = 1.5, the bed checked at rest after every fifth.
fn phi_series<G: Grain>(bed: &mut Bed<G>, m: TapModel, from: u64, taps: u64) -> Vec<f64> {
    let p = TapParams {
        amplitude: 1.5,
        delta: 0.02,
        model: m,
        ..Default::default()
    };
    (from..from + taps)
        .map(|k| {
            tap(bed, &p, 3, k).unwrap();
            if k % 5 == 0 {
                assert_resting_bed(bed);
            }
            measure(bed, 1.0, 2.0).phi_bulk.unwrap()
        })
        .collect()
}

#[test]
fn a_300_grain_disk_bed_is_no_fixed_point_under_each_new_protocol() {
    // The bed is first tapped under today's protocol until it freezes, so that the test
    // shows each new source of randomness unfreezing a bed that is a fixed point.
    let mut frozen = disk_bed(300, 15.0);
    let today = phi_series(&mut frozen, TapModel::as_written(), 1, 80);
    let tail = &today[65..];
    assert!(
        is_frozen(distinct_values(tail), tail.len()),
        "today's protocol was expected to freeze this bed: {} distinct of {}",
        distinct_values(tail),
        tail.len()
    );
    for (order, noise) in [
        (PmdmOrder::Random, XNoise::Wall),
        (PmdmOrder::Height, XNoise::All),
        (PmdmOrder::Random, XNoise::All),
    ] {
        let mut bed = frozen.clone();
        let phi = phi_series(&mut bed, model(order, noise), 81, 50);
        let d = distinct_values(&phi);
        assert!(
            d >= 40,
            "{order:?} + {noise:?}: only {d} distinct configurations in 50 taps"
        );
        assert!(!is_frozen(d, phi.len()));
        let mean = phi.iter().sum::<f64>() / phi.len() as f64;
        let sd = (phi.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / phi.len() as f64).sqrt();
        assert!(sd > 1e-4, "{order:?} + {noise:?}: phi's spread {sd:e}");
    }
}

#[test]
fn random_picks_keep_every_invariant_for_polygons() {
    for n in [3u32, 4, 5, 6] {
        let p = DepositParams {
            grains: 150,
            width: 8.0,
            dispersion: 0.3,
            ..Default::default()
        };
        let kind = PolygonKind::new(n).unwrap();
        let mut bed = deposit::<Polygon>(&ShapeSpec::polygon(n).unwrap(), kind, &p).unwrap();
        let q = TapParams {
            amplitude: 2.0,
            delta: 0.03,
            model: model(PmdmOrder::Random, XNoise::All),
            ..Default::default()
        };
        for k in 1..=6 {
            let s = tap(&mut bed, &q, 5, k).unwrap();
            assert!(s.noise_accepted > 0, "n = {n}: no noise move accepted");
            assert_resting_bed(&mut bed);
        }
    }
}

#[test]
fn every_protocol_is_reproducible_from_its_seed() {
    let base = disk_bed(120, 8.0);
    for (order, noise) in [
        (PmdmOrder::Random, XNoise::Wall),
        (PmdmOrder::Height, XNoise::All),
        (PmdmOrder::Random, XNoise::All),
    ] {
        let (mut a, mut b) = (base.clone(), base.clone());
        let pa = phi_series(&mut a, model(order, noise), 1, 6);
        let pb = phi_series(&mut b, model(order, noise), 1, 6);
        assert_eq!(pa, pb);
        let poses = |bed: &Bed<Disk>| bed.grains().iter().map(|g| g.pose()).collect::<Vec<_>>();
        assert_eq!(poses(&a), poses(&b));
        // Another seed gives another history.
        let mut c = base.clone();
        let p = TapParams {
            amplitude: 1.5,
            delta: 0.02,
            model: model(order, noise),
            ..Default::default()
        };
        tap(&mut c, &p, 4, 1).unwrap();
        let mut d = base.clone();
        tap(&mut d, &p, 3, 1).unwrap();
        assert_ne!(poses(&c), poses(&d), "{order:?} + {noise:?}");
    }
}

#[test]
fn a_wider_wall_gap_shakes_more_grains() {
    let mut bed = disk_bed(300, 15.0);
    archtap::engine::tap::expand(&mut bed, 1.5);
    let (_, tight) = shake(&mut bed.clone(), 1.5, None, 1, 1);
    let (_, same) = shake(&mut bed.clone(), 1.5, Some(1e-9), 1, 1);
    let (_, wide) = shake(&mut bed.clone(), 1.5, Some(0.3), 1, 1);
    assert_eq!(tight, same, "the default gap is the contact tolerance");
    assert!(wide > tight, "wall gap 0.3 tried {wide}, contact {tight}");
}

#[test]
fn bad_values_of_every_new_flag_exit_2() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("o");
    let o = out.to_str().unwrap();
    for (args, needle) in [
        (vec!["--pmdm-order", "sideways"], "--pmdm-order"),
        (vec!["--x-noise", "some"], "--x-noise"),
        (
            vec!["--x-noise", "all", "--x-noise-width", "0"],
            "--x-noise-width",
        ),
        (
            vec!["--x-noise", "all", "--x-noise-width", "nan"],
            "--x-noise-width",
        ),
        (vec!["--x-noise", "all", "--x-noise-width", "11"], "(0, 10]"),
        (
            vec!["--x-noise", "wall", "--x-noise-width", "0.3"],
            "only with --x-noise all",
        ),
        (vec!["--wall-gap", "-1"], "--wall-gap"),
        (vec!["--wall-gap", "2"], "(0, 1]"),
        (vec!["--window-margin", "-1"], "--window-margin"),
        (vec!["--window-margin", "inf"], "--window-margin"),
        // A step so small that a tap could not end (or its sweep cap overflowed).
        (
            vec!["--delta", "1e-300"],
            "--delta = 1e-300: must be a number in [1e-6, 10]",
        ),
        (vec!["--delta", "5e-7"], "--delta"),
        (vec!["--delta", "10.5"], "[1e-6, 10]"),
        // A tolerance below the rounding of the coordinates: grains would never settle.
        (
            vec!["--contact-tol", "1e-15"],
            "--contact-tol = 1e-15: must be a number in [1e-12, 1e-3]",
        ),
        (vec!["--contact-tol", "0.01"], "--contact-tol"),
    ] {
        let mut all = vec!["tap", "--grains", "60", "--width", "5", "--taps", "2"];
        all.extend(&args);
        all.extend(["--out", o]);
        let r = archtap(&all);
        assert_eq!(r.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.join("series.csv").exists(), "{args:?} left output");
    }
}

#[test]
fn the_cli_runs_each_protocol_and_reports_frozen_or_fluctuating() {
    let d = tempfile::tempdir().unwrap();
    let run = |name: &str, extra: &[&str]| {
        let out = d.path().join(name);
        let mut args = vec![
            "tap", "--shape", "disk", "--grains", "200", "--width", "10", "--taps", "60", "--last",
            "30", "--delta", "0.02",
        ];
        args.extend(extra);
        args.extend(["--out", out.to_str().unwrap()]);
        archtap_ok(&args);
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        let stats = archtap_ok(&[
            "stats",
            out.join("series.csv").to_str().unwrap(),
            "--last",
            "30",
        ]);
        (s, stats)
    };
    let (today, today_stats) = run("today", &["--pmdm-order", "height", "--x-noise", "wall"]);
    assert_eq!(today["columns"]["phi"]["frozen"], true, "{today}");
    assert_eq!(today["columns"]["phi"]["steady"], false);
    assert!(today_stats.contains("FROZEN"), "{today_stats}");
    let (random, random_stats) = run("random", &["--pmdm-order", "random", "--x-noise", "wall"]);
    assert_eq!(random["columns"]["phi"]["frozen"], false, "{random}");
    assert_eq!(random["model"]["pmdm_order"], "random");
    assert!(!random_stats.contains("FROZEN"), "{random_stats}");
    // The default model is random picks with the wall shake: the same run as the last.
    let (default, _) = run("default", &[]);
    assert_eq!(default["columns"]["phi"], random["columns"]["phi"]);
    let (noisy, _) = run(
        "noisy",
        &[
            "--pmdm-order",
            "height",
            "--x-noise",
            "all",
            "--x-noise-width",
            "0.25",
        ],
    );
    assert_eq!(noisy["columns"]["phi"]["frozen"], false, "{noisy}");
    assert_eq!(noisy["model"]["x_noise_width"], 0.25);
    assert!(noisy["columns"]["noise_accepted"]["mean"].as_f64().unwrap() > 10.0);
    // The inner window is narrower than the full width and holds its own phi.
    let inner = noisy["columns"]["phi_inner"]["mean"].as_f64().unwrap();
    assert!((0.6..0.95).contains(&inner), "{inner}");
}

#[test]
fn a_run_directory_holding_a_run_is_refused_unless_forced() {
    // Issue 24: `tap --out DIR` into a finished run used to replace it silently.
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("run");
    let o = out.to_str().unwrap();
    let args = |taps: &'static str| {
        vec![
            "tap", "--shape", "disk", "--grains", "60", "--width", "5", "--taps", taps, "--out", o,
        ]
    };
    archtap_ok(&args("4"));
    let before = std::fs::read(out.join("series.csv")).unwrap();
    let r = archtap(&args("2"));
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("--out") && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read(out.join("series.csv")).unwrap(), before);
    let mut forced = args("2");
    forced.push("--force");
    archtap_ok(&forced);
    assert_eq!(
        std::fs::read_to_string(out.join("series.csv"))
            .unwrap()
            .lines()
            .count(),
        3
    );
    // A sweep directory holding runs is refused the same way.
    let sweep = d.path().join("sweep");
    let s = sweep.to_str().unwrap();
    let sw = [
        "sweep",
        "--shape",
        "disk",
        "--grains",
        "60",
        "--width",
        "5",
        "--taps",
        "2",
        "--amplitudes",
        "1.5",
        "--out",
        s,
    ];
    archtap_ok(&sw);
    assert_eq!(archtap(&sw).status.code(), Some(2));
}

#[test]
fn the_inner_window_with_no_margin_is_the_full_window() {
    let mut disks = disk_bed(300, 15.0);
    let p = DepositParams {
        grains: 300,
        width: 15.0,
        ..Default::default()
    };
    let mut pents = deposit::<Polygon>(
        &ShapeSpec::polygon(5).unwrap(),
        PolygonKind::new(5).unwrap(),
        &p,
    )
    .unwrap();
    for (full, narrow) in [
        (measure(&mut disks, 3.0, 0.0), measure(&mut disks, 3.0, 3.0)),
        (measure(&mut pents, 3.0, 0.0), measure(&mut pents, 3.0, 3.0)),
    ] {
        let (phi, inner) = (full.phi.unwrap(), full.phi_inner.unwrap());
        assert!((phi - inner).abs() < 1e-12, "{phi} vs {inner}");
        // Narrowed by 3 diameters at each wall it measures another window.
        assert_ne!(narrow.phi_inner.unwrap(), inner);
        assert!((0.5..0.95).contains(&narrow.phi_inner.unwrap()));
    }
}

#[test]
fn plan_piped_into_a_reader_that_stops_early_does_not_panic() {
    use std::io::Read;
    use std::process::{Command, Stdio};
    // 3000 runs, some 700 KB of commands: far more than a pipe holds (amplitudes 1e-3
    // apart: each run's directory is named to three decimals).
    let d = tempfile::tempdir().unwrap();
    let camp = d.path().join("many.toml");
    let amps: Vec<String> = (0..3000)
        .map(|k| format!("{:.3}", 1.1 + k as f64 * 1e-3))
        .collect();
    let text = format!(
        "name = \"many\"\n[[run]]\nname = \"d\"\nprotocol = \"constant\"\nshape = \"disk\"\namplitudes = [{}]\n",
        amps.join(", ")
    );
    std::fs::write(&camp, text).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_archtap"))
        .args(["plan", camp.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read one byte, then close the pipe, as `| head -c 1` does.
    let mut one = [0u8; 1];
    child.stdout.take().unwrap().read_exact(&mut one).unwrap();
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.status.success(), "{:?}: {err}", out.status);
}
