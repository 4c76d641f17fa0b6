//! The command line: outputs, reproducibility and bad input (exit status 2, no partial file).

use std::path::Path;

mod common;
use common::{archtap, archtap_ok};

fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

#[test]
fn deposit_writes_a_snapshot_and_a_drawing() {
    let d = tmp();
    let out = d.path().join("run");
    let o = archtap_ok(&[
        "deposit",
        "--shape",
        "hexagon",
        "--grains",
        "300",
        "--width",
        "15",
        "--out",
        out.to_str().unwrap(),
    ]);
    let line = o.as_str();
    assert!(
        line.contains("300 grains of hexagon") && line.contains("phi"),
        "{line}"
    );
    let snap: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("snapshot.json")).unwrap()).unwrap();
    assert_eq!(snap["schema"], "archtap.snapshot.v1");
    assert_eq!(snap["shape"], "hexagon");
    assert_eq!(snap["sides"], 6);
    assert_eq!(snap["die"]["floor"], 0.0);
    let grains = snap["grains"].as_array().unwrap();
    assert_eq!(grains.len(), 300);
    let g = &grains[299];
    for key in [
        "id",
        "x",
        "y",
        "angle",
        "radius",
        "fixed",
        "vertices",
        "supports",
        "wall_supports",
    ] {
        assert!(g.get(key).is_some(), "grain lacks {key}");
    }
    assert_eq!(g["vertices"].as_array().unwrap().len(), 6);
    assert!(
        !g["supports"].as_array().unwrap().is_empty()
            || !g["wall_supports"].as_array().unwrap().is_empty()
    );
    let phi = snap["observables"]["phi"].as_f64().unwrap();
    assert!(phi > 0.5 && phi < 0.95, "{phi}");
    for k in ["x0", "y0", "x1", "y1"] {
        assert!(snap["observables"]["window"][k].is_number());
    }
    let svg = std::fs::read_to_string(out.join("snapshot.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(svg.matches("<polygon").count(), 300);
    // Disks are drawn as circles and have no vertices.
    let out2 = d.path().join("disks");
    archtap_ok(&[
        "deposit",
        "--shape",
        "disk",
        "--grains",
        "200",
        "--width",
        "10",
        "--out",
        out2.to_str().unwrap(),
    ]);
    let snap: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out2.join("snapshot.json")).unwrap())
            .unwrap();
    assert!(snap["sides"].is_null());
    assert!(snap["grains"][0]["vertices"].as_array().unwrap().is_empty());
    assert_eq!(
        std::fs::read_to_string(out2.join("snapshot.svg"))
            .unwrap()
            .matches("<circle")
            .count(),
        200
    );
}

#[test]
fn the_same_seed_gives_byte_identical_files() {
    let d = tmp();
    let run = |name: &str, seed: &str| {
        let out = d.path().join(name);
        archtap_ok(&[
            "deposit",
            "--grains",
            "250",
            "--width",
            "12",
            "--seed",
            seed,
            "--out",
            out.to_str().unwrap(),
        ]);
        std::fs::read(out.join("snapshot.json")).unwrap()
    };
    assert_eq!(run("a", "7"), run("b", "7"));
    assert_ne!(run("d", "7"), run("c", "8"));
}

#[test]
fn shapes_by_name_by_order_and_by_path() {
    let d = tmp();
    let file = d.path().join("tri.toml");
    std::fs::write(
        &file,
        "name = \"my-triangle\"\nkind = \"polygon\"\nsides = 3\n",
    )
    .unwrap();
    for (shape, name) in [
        ("polygon:9", "nonagon"),
        ("polygon:13", "polygon:13"),
        (file.to_str().unwrap(), "my-triangle"),
    ] {
        let out = d.path().join(name.replace(':', "_"));
        archtap_ok(&[
            "deposit",
            "--shape",
            shape,
            "--grains",
            "150",
            "--width",
            "8",
            "--out",
            out.to_str().unwrap(),
        ]);
        let snap: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("snapshot.json")).unwrap())
                .unwrap();
        assert_eq!(snap["shape"], name);
    }
}

/// A deposit of 60 pentagons at width 5 into `out`; returns its snapshot's path.
fn small_deposit(out: &Path) -> std::path::PathBuf {
    archtap_ok(&[
        "deposit",
        "--grains",
        "60",
        "--width",
        "5",
        "--out",
        out.to_str().unwrap(),
    ]);
    out.join("snapshot.json")
}

fn assert_bad(args: &[&str], needle: &str, out: &Path) {
    let o = archtap(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(needle), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(!err.contains("panicked"));
    assert!(
        !out.join("snapshot.json").exists(),
        "no partial output for {args:?}"
    );
}

#[test]
fn bad_input_is_named_with_its_range_and_exits_2() {
    let d = tmp();
    let out = d.path().join("o");
    let o = out.to_str().unwrap();
    assert_bad(&["deposit", "--grains", "20", "--out", o], "--grains", &out);
    assert_bad(
        &["deposit", "--dispersion", "1", "--out", o],
        "[0, 1)",
        &out,
    );
    assert_bad(
        &["deposit", "--dispersion", "-0.1", "--out", o],
        "--dispersion",
        &out,
    );
    assert_bad(
        &["deposit", "--shape", "polygon:2", "--out", o],
        "[3, 4096]",
        &out,
    );
    // Beyond what the kernels can afford: refused at once, not left to run for hours.
    let clock = std::time::Instant::now();
    for n in ["4097", "10000", "100000"] {
        assert_bad(
            &["deposit", "--shape", &format!("polygon:{n}"), "--out", o],
            &format!("--shape = polygon:{n}: must be polygon:N with N an integer in [3, 4096]"),
            &out,
        );
    }
    assert!(
        clock.elapsed().as_secs_f64() < 10.0,
        "refusals took {:?}",
        clock.elapsed()
    );
    let many = d.path().join("many.toml");
    std::fs::write(&many, "name = \"many\"\nkind = \"polygon\"\nsides = 5000\n").unwrap();
    assert_bad(
        &["deposit", "--shape", many.to_str().unwrap(), "--out", o],
        "[3, 4096]",
        &out,
    );
    assert_bad(&["deposit", "--width", "1.5", "--out", o], "--width", &out);
    assert_bad(&["deposit", "--width", "inf", "--out", o], "--width", &out);
    assert_bad(
        &["deposit", "--base-roughness", "NaN", "--out", o],
        "--base-roughness",
        &out,
    );
    assert_bad(
        &["deposit", "--shape", "trapezoid", "--out", o],
        "pentagon",
        &out,
    );
    let file = d.path().join("blocker");
    std::fs::write(&file, "").unwrap();
    let inside = file.join("x");
    assert_bad(
        &[
            "deposit",
            "--grains",
            "100",
            "--width",
            "5",
            "--out",
            inside.to_str().unwrap(),
        ],
        "--out",
        &inside,
    );
}

#[test]
fn tap_writes_a_series_and_a_final_snapshot_reproducibly() {
    let d = tmp();
    let run = |name: &str, extra: &[&str]| {
        let out = d.path().join(name);
        let mut args = vec![
            "tap", "--shape", "square", "--grains", "120", "--width", "8", "--taps", "4",
            "--delta", "0.05",
        ];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out.to_str().unwrap()]);
        let o = archtap(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(
            o.stderr.is_empty(),
            "no progress bar when not on a terminal"
        );
        (
            std::fs::read_to_string(out.join("series.csv")).unwrap(),
            std::fs::read(out.join("final.json")).unwrap(),
            out,
        )
    };
    let (s1, f1, out) = run("a", &[]);
    let (s2, f2, _) = run("b", &[]);
    assert_eq!(s1, s2);
    assert_eq!(f1, f2);
    let lines: Vec<&str> = s1.lines().collect();
    assert_eq!(lines.len(), 5);
    assert_eq!(
        lines[0],
        "tap,amplitude,phi,phi_bulk,z,mean_supports,lifts,shake_accepted,shake_tried,sweeps,moves,arches,arch_fraction,mean_arch_size,max_arch_size,phi_inner,noise_accepted,mean_arch_span,mean_arch_height,grains_per_span"
    );
    for (k, l) in lines[1..].iter().enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f[0], (k + 1).to_string());
        assert_eq!(f[1], "1.5");
        let sweeps: u64 = f[9].parse().unwrap();
        let moves: u64 = f[10].parse().unwrap();
        assert!(sweeps > 1 && moves > sweeps);
    }
    let snap: serde_json::Value = serde_json::from_slice(&f1).unwrap();
    assert_eq!(snap["schema"], "archtap.snapshot.v1");
    assert_eq!(snap["taps"], 4);
    assert!(out.join("final.svg").exists());
    // Continuing from the final snapshot numbers the taps on.
    let more = d.path().join("more");
    archtap_ok(&[
        "tap",
        "--from",
        out.join("final.json").to_str().unwrap(),
        "--taps",
        "2",
        "--delta",
        "0.05",
        "--out",
        more.to_str().unwrap(),
    ]);
    let s = std::fs::read_to_string(more.join("series.csv")).unwrap();
    assert!(s.lines().nth(1).unwrap().starts_with("5,"), "{s}");
    let (_, f3, _) = run("c", &["--seed", "2"]);
    assert_ne!(f1, f3);
}

#[test]
fn bad_tap_input_exits_2() {
    let d = tmp();
    let out = d.path().join("o");
    let o = out.to_str().unwrap();
    let check = |args: &[&str], needle: &str| {
        let r = archtap(args);
        assert_eq!(r.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.join("final.json").exists() && !out.join("series.csv").exists());
    };
    check(&["tap", "--amplitude", "1", "--out", o], "--amplitude");
    check(&["tap", "--amplitude", "0.5", "--out", o], "(1, 100]");
    check(&["tap", "--amplitude", "nan", "--out", o], "--amplitude");
    check(&["tap", "--delta", "0", "--out", o], "--delta");
    check(&["tap", "--delta", "-0.01", "--out", o], "--delta");
    check(&["tap", "--taps", "0", "--out", o], "--taps");
    // A quench's segments are named by the flags that set them.
    for (flag, other) in [("--t1", "--t2"), ("--t2", "--t1")] {
        check(
            &[
                "quench", "--a1", "1.5", "--a2", "1.1", flag, "0", other, "5", "--out", o,
            ],
            &format!("invalid {flag} = 0"),
        );
    }
    check(
        &[
            "tap",
            "--from",
            d.path().join("missing.json").to_str().unwrap(),
            "--out",
            o,
        ],
        "cannot read snapshot",
    );
    let bad = d.path().join("bad.json");
    std::fs::write(&bad, "{\"schema\": \"something.else\"}").unwrap();
    check(
        &["tap", "--from", bad.to_str().unwrap(), "--out", o],
        "snapshot",
    );
    let wrong = d.path().join("wrong.json");
    std::fs::write(&wrong, "{\"schema\":\"archtap.snapshot.v1\",\"shape\":\"disk\",\"sides\":2,\"die\":{\"width\":10,\"floor\":0},\"grains\":[]}").unwrap();
    check(
        &["tap", "--from", wrong.to_str().unwrap(), "--out", o],
        "sides",
    );
}

#[test]
fn analyze_render_export_and_stats_of_a_tap_run() {
    let d = tmp();
    let out = d.path().join("run");
    archtap_ok(&[
        "tap",
        "--shape",
        "disk",
        "--grains",
        "200",
        "--width",
        "10",
        "--taps",
        "12",
        "--delta",
        "0.05",
        "--last",
        "8",
        "--out",
        out.to_str().unwrap(),
    ]);
    let fin = out.join("final.json");
    // analyze recomputes exactly what tap wrote.
    let o = archtap_ok(&["analyze", fin.to_str().unwrap(), "--json"]);
    let recomputed: serde_json::Value = serde_json::from_str(&o).unwrap();
    let snap: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&fin).unwrap()).unwrap();
    assert_eq!(recomputed, snap["observables"]);
    let text =
        String::from_utf8_lossy(&archtap(&["analyze", fin.to_str().unwrap()]).stdout).to_string();
    assert!(text.contains("phi") && text.contains("arches"), "{text}");
    // The arches listed in the snapshot are those of its supports.
    let n_arches = snap["arches"].as_array().unwrap().len();
    assert_eq!(
        snap["observables"]["arches"].as_u64().unwrap() as usize,
        n_arches
    );
    // render with arches and a crop.
    let svg = d.path().join("a.svg");
    archtap_ok(&[
        "render",
        fin.to_str().unwrap(),
        "-o",
        svg.to_str().unwrap(),
        "--arches",
        "--crop",
        "0,0,10,8",
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("viewBox=\"0 -8 10 8\""));
    let pairs: usize = snap["arches"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_array().unwrap().len() - 1)
        .sum();
    assert!(text.matches("<line").count() >= pairs);
    let o = archtap(&[
        "render",
        fin.to_str().unwrap(),
        "-o",
        svg.to_str().unwrap(),
        "--crop",
        "5,0,1,8",
    ]);
    assert_eq!(o.status.code(), Some(2));
    // Every drawing of a bed carries a one-diameter scale bar (the run's own too).
    assert!(text.contains("class=\"scale-bar\""));
    let final_svg = std::fs::read_to_string(fin.with_file_name("final.svg")).unwrap();
    assert!(final_svg.contains("class=\"scale-bar\"") && final_svg.contains("1 diameter"));
    // A crop that meets no grain is refused, naming the bed's extent; the earlier
    // drawing is left as it was.
    let o = archtap(&[
        "render",
        fin.to_str().unwrap(),
        "-o",
        svg.to_str().unwrap(),
        "--crop",
        "100,100,110,110",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--crop") && err.contains("meeting the bed"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&svg).unwrap(), text);
    // export to extended XYZ.
    let xyz = d.path().join("bed.xyz");
    archtap_ok(&[
        "export",
        fin.to_str().unwrap(),
        "--format",
        "xyz",
        "-o",
        xyz.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&xyz).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "200");
    assert!(lines[1].contains(
        "Properties=species:S:1:pos:R:3:shape:S:1:angle:R:1:orientation:R:4:radius:R:1:sides:I:1:fixed:I:1:arch:I:1"
    ));
    assert_eq!(lines.len(), 202);
    // Species are element symbols (X, ASE's dummy), as extended XYZ readers require.
    assert!(lines[2..].iter().all(|l| l.starts_with("X ")));
    assert_eq!(lines[2].split_whitespace().count(), 14);
    ase_reads(&xyz, &fin);
    let in_arch = lines[2..].iter().filter(|l| !l.ends_with(" -1")).count();
    let listed: usize = snap["arches"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_array().unwrap().len())
        .sum();
    assert_eq!(in_arch, listed);
    assert_eq!(
        archtap(&[
            "export",
            fin.to_str().unwrap(),
            "--format",
            "pdb",
            "-o",
            xyz.to_str().unwrap()
        ])
        .status
        .code(),
        Some(2)
    );
    // stats over the series, and the summary tap wrote.
    let o = archtap_ok(&[
        "stats",
        out.join("series.csv").to_str().unwrap(),
        "--last",
        "8",
    ]);
    let table = o.as_str();
    for col in ["phi", "z", "arches", "moves"] {
        assert!(
            table.lines().any(|l| l.starts_with(col)),
            "{col} in {table}"
        );
    }
    let o = archtap(&[
        "stats",
        out.join("series.csv").to_str().unwrap(),
        "--last",
        "8",
        "--json",
    ]);
    let js: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["schema"], "archtap.summary.v1");
    assert_eq!(js["phi"], summary["columns"]["phi"]);
    assert_eq!(summary["columns"]["phi"]["n"], 8);
    assert!(summary["n_s"].is_object());
    let bad = d.path().join("bad.csv");
    std::fs::write(&bad, "tap,phi\n1,0.5\n2,abc\n").unwrap();
    let o = archtap(&["stats", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("line 3"));
}

#[test]
fn a_snapshot_with_overlaps_or_grains_outside_the_die_is_refused_naming_the_grain() {
    let d = tempfile::tempdir().unwrap();
    let dep = d.path().join("dep");
    archtap_ok(&[
        "deposit",
        "--grains",
        "120",
        "--width",
        "8",
        "--out",
        dep.to_str().unwrap(),
    ]);
    let good: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dep.join("snapshot.json")).unwrap()).unwrap();
    // The untouched snapshot reads.
    archtap_ok(&["analyze", dep.join("snapshot.json").to_str().unwrap()]);
    let top = good["grains"].as_array().unwrap().len() - 1;
    type Edit = Box<dyn Fn(&mut serde_json::Value)>;
    let cases: Vec<(&str, Edit, String)> = vec![
        (
            "overlap",
            Box::new(move |s| {
                let (x, y) = (
                    s["grains"][top - 1]["x"].clone(),
                    s["grains"][top - 1]["y"].clone(),
                );
                s["grains"][top]["x"] = x;
                s["grains"][top]["y"] = y;
            }),
            format!("grains {} and {} overlap", top - 1, top),
        ),
        (
            "left",
            Box::new(move |s| s["grains"][top]["x"] = (-3.0).into()),
            format!("grain {top} lies outside the die"),
        ),
        (
            "huge",
            Box::new(move |s| s["grains"][top]["x"] = 1e308.into()),
            format!("grain {top} lies outside the die"),
        ),
        (
            "high",
            Box::new(move |s| s["grains"][top]["y"] = 1e300.into()),
            format!("grain {top} lies outside the die"),
        ),
        (
            "wall",
            Box::new(move |s| s["grains"][top]["x"] = 0.1.into()),
            format!("grain {top} crosses the left wall"),
        ),
        (
            "support",
            Box::new(move |s| s["grains"][top]["supports"] = serde_json::json!([9999])),
            format!("grain {top} is supported by unknown grain 9999"),
        ),
    ];
    for (name, edit, needle) in cases {
        let mut s = good.clone();
        edit(&mut s);
        let path = d.path().join(format!("{name}.json"));
        std::fs::write(&path, serde_json::to_string(&s).unwrap()).unwrap();
        let out = d.path().join(format!("tap-{name}"));
        for args in [
            vec!["analyze", path.to_str().unwrap()],
            vec![
                "tap",
                "--from",
                path.to_str().unwrap(),
                "--taps",
                "1",
                "--out",
                out.to_str().unwrap(),
            ],
        ] {
            let o = archtap(&args);
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{name} {args:?}: {err}");
            assert!(err.contains(&needle), "{name}: {err}");
            assert!(!err.contains("panicked"), "{name}: {err}");
        }
        assert!(!out.exists(), "{name}: no run directory may be made");
    }
}

#[test]
fn flags_that_cannot_apply_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let snap = small_deposit(&d.path().join("dep"));
    let snap = snap.to_str().unwrap();
    let run = d.path().join("run");
    let run = run.to_str().unwrap();
    archtap_ok(&["tap", "--from", snap, "--taps", "2", "--out", run]);
    let x = d.path().join("x");
    let x = x.to_str().unwrap();
    for (args, needle) in [
        (
            vec!["tap", "--from", snap, "--shape", "disk", "--out", x],
            "--shape = disk: must be absent with --from",
        ),
        (
            vec!["quench", "--from", snap, "--grains", "500", "--out", x],
            "--grains = 500: must be absent with --from",
        ),
        (
            vec!["tap", "--resume", run, "--taps", "5"],
            "--taps = 5: must be absent with --resume",
        ),
        (
            vec!["tap", "--resume", run, "--x-noise", "wall"],
            "--x-noise = wall: must be absent with --resume",
        ),
        (
            vec!["converge", "--shape", "disk", "--out", x],
            "--shape = disk: must be absent for converge",
        ),
        (
            vec!["figures", "--from", run, "--preset", "quick"],
            "--preset = quick: must be absent with --from",
        ),
        (vec!["sweep", "--resume", run], "a sweep's directory"),
    ] {
        let o = archtap(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!Path::new(x).exists(), "nothing may be written");
    // The same flags where they apply are taken.
    archtap_ok(&["tap", "--resume", run]);
}

#[test]
fn refused_runs_leave_nothing_and_errors_say_what_to_use() {
    let d = tempfile::tempdir().unwrap();
    // Too few grains for the base: refused by the deposit, after the flags were read.
    for cmd in ["deposit", "tap"] {
        let out = d.path().join(cmd);
        let o = archtap(&["deposit", "--grains", "3", "--out", out.to_str().unwrap()]);
        let o2 = archtap(&[cmd, "--grains", "3", "--out", out.to_str().unwrap()]);
        for o in [o, o2] {
            assert_eq!(o.status.code(), Some(2));
            assert!(String::from_utf8_lossy(&o.stderr).contains("--grains = 3"));
        }
        assert!(!out.exists(), "{cmd} left {}", out.display());
    }
    let run = d.path().join("run");
    archtap_ok(&[
        "tap",
        "--grains",
        "60",
        "--width",
        "5",
        "--taps",
        "1",
        "--out",
        run.to_str().unwrap(),
    ]);
    for (file, needle) in [
        ("series.csv", "archtap stats reads series"),
        ("run.json", "not a valid archtap.snapshot.v1 snapshot"),
    ] {
        let o = archtap(&["analyze", run.join(file).to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&o.stderr).contains(needle));
    }
    let o = archtap(&["deposit", "--shape", "blob", "--out", run.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("ARCHTAP_SHAPES") && err.contains("./shapes"),
        "{err}"
    );
}

#[test]
fn the_averaged_window_defaults_to_the_second_half_of_a_short_run() {
    let d = tempfile::tempdir().unwrap();
    let run = |name: &str, extra: &[&str]| {
        let out = d.path().join(name);
        let mut args = vec![
            "tap",
            "--grains",
            "60",
            "--width",
            "5",
            "--taps",
            "10",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let line = archtap_ok(&args);
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        (
            line,
            s["last"].as_u64().unwrap(),
            s["columns"]["phi"]["n"].as_u64(),
        )
    };
    let (line, last, n) = run("default", &[]);
    assert_eq!(last, 5, "half of 10 taps");
    assert_eq!(n, Some(5));
    assert!(line.contains("over the last 5 taps"), "{line}");
    let (_, last, _) = run("given", &["--last", "8"]);
    assert_eq!(last, 8);
    assert_eq!(
        archtap::run::default_last(&archtap::run::Segment::constant(1.5, 5000)),
        1000
    );
    assert_eq!(
        archtap::run::default_last(&archtap::run::Segment::constant(1.5, 1)),
        1
    );
}

/// Reads an exported extended XYZ file with ASE and compares it with its snapshot. Skipped
/// (with a note) where Python has no ASE, unless `ARCHTAP_REQUIRE_ASE` is set, as `.ci/run`
/// sets it after installing ASE.
fn ase_reads(xyz: &Path, snapshot: &Path) {
    let has_ase = std::process::Command::new("python3")
        .args(["-c", "import ase"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_ase {
        assert!(
            std::env::var_os("ARCHTAP_REQUIRE_ASE").is_none(),
            "ARCHTAP_REQUIRE_ASE is set but python3 cannot import ase (pip install ase==3.30.0)"
        );
        eprintln!("note: python3 has no ase; the ASE reading check is skipped");
        return;
    }
    let script = r#"
import json, math, sys
import ase.io
a = ase.io.read(sys.argv[1], format="extxyz")
s = json.load(open(sys.argv[2]))
g = s["grains"]
assert len(a) == len(g), (len(a), len(g))
assert set(a.get_chemical_symbols()) == {"X"}
for k, r in enumerate(g):
    x, y, z = a.positions[k]
    assert abs(x - r["x"]) < 1e-12 and abs(y - r["y"]) < 1e-12 and z == 0.0, k
    assert abs(a.arrays["radius"][k] - r["radius"]) < 1e-12, k
    assert abs(a.arrays["angle"][k] - r["angle"]) < 1e-12, k
    q = a.arrays["orientation"][k]
    assert abs(2 * math.atan2(q[2], q[3]) - r["angle"]) < 1e-9, k
    assert a.arrays["shape"][k] == s["shape"], k
    assert a.arrays["fixed"][k] == int(r["fixed"]), k
assert a.info["shape_kind"] == s.get("shape_kind", "disk"), a.info
in_arch = sum(1 for v in a.arrays["arch"] if v >= 0)
assert in_arch == sum(len(x) for x in s["arches"]), in_arch
print("ok", len(a))
"#;
    let o = std::process::Command::new("python3")
        .args(["-c", script])
        .arg(xyz)
        .arg(snapshot)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "ASE could not read the export: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("ok 200"));
}

#[test]
fn figures_help_lists_every_preset() {
    let help = archtap_ok(&["figures", "--help"]);
    for (name, _) in archtap::campaign::PRESETS {
        assert!(
            help.contains(name),
            "figures --help does not name preset '{name}'"
        );
        // And each preset runs as named (its campaign parses), and plans as named too.
        assert!(archtap::campaign::Campaign::preset(name).is_ok(), "{name}");
        let plan = archtap_ok(&["plan", name, "--runs", "runs-nowhere"]);
        assert!(plan.lines().count() >= 3, "plan {name}: {plan}");
        // Each planned command states its tap model whatever the CLI's defaults are.
        for l in plan.lines().filter(|l| l.contains(" --out ")) {
            assert!(l.contains(" --pmdm-order "), "plan {name}: {l}");
            assert!(l.contains(" --x-noise "), "plan {name}: {l}");
        }
    }
    let paper = archtap_ok(&["plan", "paper", "--runs", "runs-nowhere"]);
    assert!(
        paper
            .lines()
            .filter(|l| l.contains(" --out "))
            .all(|l| { l.contains("--pmdm-order height --x-noise all --x-noise-width 0.5") }),
        "{paper}"
    );
}

/// `--contact-rule`: a bad value exits 2 naming the flag and its values; the rule is recorded
/// in the snapshot's parameters, changes a disk deposit, and a snapshot that names no rule
/// (written before it existed) is read as `cone`: tapped, it gives what the same bed tapped
/// under `--contact-rule cone` gives.
#[test]
fn the_contact_rule_is_a_recorded_parameter() {
    let d = tmp();
    let out = d.path().join("o");
    let o = out.to_str().unwrap();
    let r = archtap(&["deposit", "--contact-rule", "sticky", "--out", o]);
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("--contact-rule") && err.contains("travel") && err.contains("cone"),
        "{err}"
    );
    let mut snaps = Vec::new();
    for rule in ["travel", "cone"] {
        let dir = d.path().join(rule);
        archtap_ok(&[
            "deposit",
            "--shape",
            "disk",
            "--grains",
            "150",
            "--width",
            "8",
            "--dispersion",
            "0",
            "--base-roughness",
            "0",
            "--contact-rule",
            rule,
            "--out",
            dir.to_str().unwrap(),
        ]);
        let text = std::fs::read_to_string(dir.join("snapshot.json")).unwrap();
        let snap: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(snap["params"]["contact_rule"], rule);
        snaps.push(text);
    }
    assert_ne!(
        snaps[0].replace("\"travel\"", "\"cone\""),
        snaps[1],
        "a monodisperse disk deposit does not depend on the rule"
    );
    // The cone deposit with its rule removed, as written before the rule existed.
    let old = d.path().join("old.json");
    let text = snaps[1].replace(",\n    \"contact_rule\": \"cone\"", "");
    assert!(!text.contains("contact_rule"));
    std::fs::write(&old, text).unwrap();
    let mut series = Vec::new();
    for (from, extra) in [
        (old.clone(), None),
        (d.path().join("cone/snapshot.json"), Some("cone")),
    ] {
        let dir = d.path().join(format!("tap-{}", series.len()));
        let mut args = vec![
            "tap".to_string(),
            "--from".into(),
            from.display().to_string(),
            "--taps".into(),
            "3".into(),
            "--out".into(),
            dir.display().to_string(),
        ];
        if let Some(r) = extra {
            args.extend(["--contact-rule".into(), r.into()]);
        }
        let args: Vec<&str> = args.iter().map(|s| s.as_str()).collect();
        let r = archtap(&args);
        if extra.is_some() {
            // A rule beside --from is the snapshot's to decide: refused, naming it.
            assert_eq!(
                r.status.code(),
                Some(2),
                "{}",
                String::from_utf8_lossy(&r.stderr)
            );
            continue;
        }
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        series.push(std::fs::read_to_string(dir.join("series.csv")).unwrap());
    }
    let dir = d.path().join("tap-cone");
    archtap_ok(&[
        "tap",
        "--from",
        d.path().join("cone/snapshot.json").to_str().unwrap(),
        "--taps",
        "3",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(
        series[0],
        std::fs::read_to_string(dir.join("series.csv")).unwrap()
    );
    // And the rule matters to these taps: the same bed read as `travel` taps otherwise.
    let as_travel = d.path().join("as-travel.json");
    std::fs::write(
        &as_travel,
        snaps[1].replace("\"contact_rule\": \"cone\"", "\"contact_rule\": \"travel\""),
    )
    .unwrap();
    let dir = d.path().join("tap-travel");
    archtap_ok(&[
        "tap",
        "--from",
        as_travel.to_str().unwrap(),
        "--taps",
        "3",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_ne!(
        series[0],
        std::fs::read_to_string(dir.join("series.csv")).unwrap()
    );
}

/// Issue 40, items 1, 9 and 13: a deposit never replaces data silently; an amplitude listed
/// twice is refused before anything runs; a reader that closes the pipe early ends the
/// command quietly.
#[test]
fn deposits_replace_nothing_silently_sweeps_refuse_repeats_and_closed_pipes_end_quietly() {
    let d = tmp();
    let out = d.path().join("dep");
    let dep = |seed: &str, extra: &[&str]| {
        let mut a = vec![
            "deposit", "--shape", "disk", "--grains", "120", "--width", "10", "--seed", seed,
            "--out",
        ];
        a.push(out.to_str().unwrap());
        a.extend_from_slice(extra);
        archtap(&a)
    };
    assert!(dep("1", &[]).status.success());
    let first = std::fs::read(out.join("snapshot.json")).unwrap();
    let o = dep("7", &[]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--out") && err.contains("--force"), "{err}");
    assert_eq!(std::fs::read(out.join("snapshot.json")).unwrap(), first);
    assert!(dep("7", &["--force"]).status.success());
    assert_ne!(std::fs::read(out.join("snapshot.json")).unwrap(), first);
    // A run directory is never a deposit's output, --force or not.
    let run = d.path().join("run");
    archtap_ok(&[
        "tap",
        "--shape",
        "disk",
        "--grains",
        "120",
        "--width",
        "10",
        "--taps",
        "2",
        "--out",
        run.to_str().unwrap(),
    ]);
    let o = archtap(&[
        "deposit",
        "--shape",
        "disk",
        "--grains",
        "120",
        "--width",
        "10",
        "--force",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!run.join("snapshot.json").exists());

    let sw = d.path().join("sweep");
    let o = archtap(&[
        "sweep",
        "--shape",
        "disk",
        "--grains",
        "120",
        "--width",
        "10",
        "--taps",
        "2",
        "--amplitudes",
        "1.5,2,1.5",
        "--out",
        sw.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--amplitudes") && err.contains("1.5 listed twice"),
        "{err}"
    );
    assert!(!sw.exists(), "nothing runs");

    // stats of a 2000-row series as JSON into a pipe closed before anything is read.
    let series = d.path().join("series.csv");
    let mut text = std::fs::read_to_string(run.join("series.csv")).unwrap();
    let row = text.lines().nth(1).unwrap().to_string();
    for _ in 0..2000 {
        text.push_str(&row);
        text.push('\n');
    }
    std::fs::write(&series, text).unwrap();
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_archtap"))
        .args(["stats", series.to_str().unwrap(), "--json", "--last", "10"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !err.contains("panicked") && !err.contains("Broken pipe"),
        "{err}"
    );
    assert!(o.status.success(), "{:?}: {err}", o.status);
}

/// Issue 40, items 3, 4 and 7: a run from a snapshot records the snapshot's bed and its
/// absolute path (it resumes from any working directory, and says so when it has no
/// checkpoint to resume from); `--last` beyond the taps records what is averaged.
#[test]
fn runs_from_a_snapshot_record_its_bed_and_resume_from_anywhere() {
    let d = tmp();
    let work = d.path().join("work");
    let other = d.path().join("elsewhere");
    std::fs::create_dir_all(&work).unwrap();
    std::fs::create_dir_all(&other).unwrap();
    let bin = env!("CARGO_BIN_EXE_archtap");
    let run_in = |cwd: &Path, args: &[&str]| {
        std::process::Command::new(bin)
            .current_dir(cwd)
            .args(args)
            .output()
            .unwrap()
    };
    let o = run_in(
        &work,
        &[
            "deposit", "--shape", "disk", "--grains", "150", "--width", "10", "--out", "dep",
        ],
    );
    assert!(o.status.success());
    let o = run_in(
        &work,
        &[
            "tap",
            "--from",
            "dep/snapshot.json",
            "--taps",
            "6",
            "--last",
            "50",
            "--out",
            "fd",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let spec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(work.join("fd/run.json")).unwrap()).unwrap();
    assert_eq!(spec["deposit"]["grains"], 150, "the snapshot's bed");
    assert_eq!(spec["deposit"]["width"], 10.0);
    assert_eq!(spec["last"], 6, "--last beyond the taps averages them all");
    let from = spec["from"].as_str().unwrap();
    assert!(Path::new(from).is_absolute(), "{from}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(work.join("fd/summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["last"], 6);
    let done = std::fs::read(work.join("fd/final.json")).unwrap();
    // Killed before its first checkpoint: only run.json is left. Resumed from another
    // directory, it starts again from tap 1, says so, and ends with the same bed.
    for e in std::fs::read_dir(work.join("fd")).unwrap() {
        let p = e.unwrap().path();
        if p.file_name().unwrap() != "run.json" {
            if p.is_dir() {
                std::fs::remove_dir_all(&p).unwrap();
            } else {
                std::fs::remove_file(&p).unwrap();
            }
        }
    }
    let o = run_in(
        &other,
        &["tap", "--resume", work.join("fd").to_str().unwrap()],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("no checkpoint yet"), "{err}");
    assert_eq!(std::fs::read(work.join("fd/final.json")).unwrap(), done);
}

/// Issue 40, item 7: `stats` takes the same default window as `tap` (half the taps, at
/// most 1000), and a series of several amplitudes is refused naming its segments unless
/// one is chosen.
#[test]
fn stats_averages_as_tap_does_and_one_segment_at_a_time() {
    let d = tmp();
    let (q, t) = (d.path().join("q"), d.path().join("t"));
    archtap_ok(&[
        "quench",
        "--shape",
        "disk",
        "--grains",
        "150",
        "--width",
        "10",
        "--a1",
        "1.5",
        "--t1",
        "6",
        "--a2",
        "1.1",
        "--t2",
        "4",
        "--out",
        q.to_str().unwrap(),
    ]);
    let series = q.join("series.csv");
    let o = archtap(&["stats", series.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--segment")
            && err.contains("taps 1-6 at A = 1.5")
            && err.contains("taps 7-10 at A = 1.1"),
        "{err}"
    );
    let json = archtap_ok(&[
        "stats",
        series.to_str().unwrap(),
        "--segment",
        "2",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["amplitude"]["mean"], 1.1);
    assert_eq!(
        v["phi"]["n"], 2,
        "half of the shortest segment's 4 taps, as the run"
    );
    let json = archtap_ok(&[
        "stats",
        series.to_str().unwrap(),
        "--segment",
        "1",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(q.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        v["phi"]["n"], 2,
        "the run's window in the first segment too"
    );
    assert_eq!(
        v["phi"]["mean"],
        summary["segments"][0]["columns"]["phi"]["mean"]
    );
    let o = archtap(&["stats", series.to_str().unwrap(), "--segment", "3"]);
    assert_eq!(o.status.code(), Some(2));
    // One constant run: the same window as its summary.
    archtap_ok(&[
        "tap",
        "--shape",
        "disk",
        "--grains",
        "150",
        "--width",
        "10",
        "--taps",
        "30",
        "--out",
        t.to_str().unwrap(),
    ]);
    let json = archtap_ok(&["stats", t.join("series.csv").to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(t.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["phi"]["n"], 15);
    assert_eq!(v["phi"]["mean"], summary["columns"]["phi"]["mean"]);
}

/// Issue 40, item 2: one bed tapped under several streams (`--tap-seed`), each
/// reproducible and recorded in `run.json`; runs without it record nothing new.
#[test]
fn one_bed_is_tapped_under_several_tap_seeds() {
    let d = tmp();
    let dep = d.path().join("dep");
    archtap_ok(&[
        "deposit",
        "--shape",
        "disk",
        "--grains",
        "150",
        "--width",
        "10",
        "--out",
        dep.to_str().unwrap(),
    ]);
    let snap = dep.join("snapshot.json");
    let run = |name: &str, seed: Option<&str>| {
        let out = d.path().join(name);
        let mut a = vec![
            "tap",
            "--from",
            snap.to_str().unwrap(),
            "--taps",
            "4",
            "--out",
        ];
        a.push(out.to_str().unwrap());
        if let Some(s) = seed {
            a.extend_from_slice(&["--tap-seed", s]);
        }
        archtap_ok(&a);
        let spec: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
        (std::fs::read(out.join("series.csv")).unwrap(), spec)
    };
    let (plain, spec) = run("plain", None);
    assert!(spec.get("tap_seed").is_none(), "{spec}");
    let (two, spec) = run("two", Some("2"));
    assert_eq!(spec["tap_seed"], 2);
    let (two_again, _) = run("two-again", Some("2"));
    let (three, _) = run("three", Some("3"));
    assert_eq!(two, two_again);
    assert_ne!(two, three);
    assert_ne!(two, plain);
    // The deposit's own seed is the default stream.
    let (one, _) = run("one", Some("1"));
    assert_eq!(one, plain);
    let o = archtap(&[
        "tap",
        "--resume",
        d.path().join("two").to_str().unwrap(),
        "--tap-seed",
        "5",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

/// A shape from a file is used as a catalogue name is; a bad outline is refused (exit 2)
/// naming the file and the vertex.
#[test]
fn a_shape_file_with_vertices_runs_and_a_bad_one_names_its_vertex() {
    let d = tmp();
    let file = d.path().join("kite.toml");
    std::fs::write(
        &file,
        "name = \"kite\"\nkind = \"polygon\"\nvertices = [[0, 0], [1, -0.5], [3, 0], [1, 0.5]]\n",
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let run = d.path().join("run");
    archtap_ok(&[
        "tap",
        "--shape",
        f,
        "--grains",
        "120",
        "--width",
        "8",
        "--taps",
        "4",
        "--out",
        run.to_str().unwrap(),
    ]);
    let snap: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("final.json")).unwrap()).unwrap();
    assert_eq!(snap["shape"], "kite");
    assert_eq!(snap["sides"], 4);
    assert_eq!(snap["shape_kind"], "outline", "the family is recorded");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["shape_kind"], "outline");
    // A snapshot from before the family was recorded reads as the same outline; one whose
    // family contradicts its outline is refused, naming the field.
    for (kind, ok) in [(None, true), (Some("regular"), false)] {
        let mut old = snap.clone();
        match kind {
            None => old.as_object_mut().unwrap().remove("shape_kind"),
            Some(k) => old
                .as_object_mut()
                .unwrap()
                .insert("shape_kind".into(), k.into()),
        };
        let path = d.path().join("old.json");
        std::fs::write(&path, serde_json::to_string(&old).unwrap()).unwrap();
        let o = archtap(&["analyze", path.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        if ok {
            assert!(o.status.success(), "{err}");
        } else {
            assert_eq!(o.status.code(), Some(2), "{err}");
            assert!(err.contains("shape_kind"), "{err}");
        }
    }
    let unit = snap["shape_vertices"].as_array().unwrap();
    assert_eq!(unit.len(), 4);
    let far = unit
        .iter()
        .map(|v| v[0].as_f64().unwrap().hypot(v[1].as_f64().unwrap()))
        .fold(0.0, f64::max);
    assert!((far - 1.0).abs() < 1e-12, "unit circumradius, got {far}");
    // Continued from its snapshot with no shape file at hand: the snapshot carries it.
    let more = d.path().join("more");
    std::fs::remove_file(&file).unwrap();
    archtap_ok(&[
        "tap",
        "--from",
        run.join("final.json").to_str().unwrap(),
        "--taps",
        "2",
        "--out",
        more.to_str().unwrap(),
    ]);
    let text = archtap_ok(&["analyze", more.join("final.json").to_str().unwrap()]);
    assert!(text.starts_with("shape            kite"), "{text}");
    let out = d.path().join("o");
    let o = out.to_str().unwrap();
    // A shape file may not take a catalogue name for another shape.
    let fake = d.path().join("fake.toml");
    std::fs::write(
        &fake,
        "name = \"pentagon\"\nkind = \"polygon\"\nsides = 6\n",
    )
    .unwrap();
    assert_bad(
        &["deposit", "--shape", fake.to_str().unwrap(), "--out", o],
        "built-in catalogue's name",
        &out,
    );
    for (vertices, needle) in [
        ("[[0, 0], [2, 0], [1, 0.2], [2, 2], [0, 2]]", "vertex 3"),
        ("[[0, 0], [1, 0], [2, 0], [1, 1]]", "vertex 2"),
        ("[[0, 0], [1, 0]]", "2 vertices"),
    ] {
        let bad = d.path().join("bad.toml");
        std::fs::write(
            &bad,
            format!("name = \"bad\"\nkind = \"polygon\"\nvertices = {vertices}\n"),
        )
        .unwrap();
        let b = bad.to_str().unwrap();
        assert_bad(&["deposit", "--shape", b, "--out", o], needle, &out);
        assert_bad(&["deposit", "--shape", b, "--out", o], "bad.toml", &out);
    }
}

/// Snapshots another tool wrote (issue 40, item 6): each defect refused with exit 2 naming
/// the grain and the field.
#[test]
fn foreign_snapshot_defects_are_refused_naming_grain_and_field() {
    let d = tmp();
    let dep = d.path().join("dep");
    archtap_ok(&[
        "deposit",
        "--grains",
        "120",
        "--width",
        "8",
        "--out",
        dep.to_str().unwrap(),
    ]);
    let good: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dep.join("snapshot.json")).unwrap()).unwrap();
    let mobile = good["grains"]
        .as_array()
        .unwrap()
        .iter()
        .position(|g| g["fixed"] == false)
        .unwrap();
    let check = |name: &str, text: String, needles: &[&str]| {
        let f = d.path().join(format!("{name}.json"));
        std::fs::write(&f, text).unwrap();
        let o = archtap(&["analyze", f.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{name}");
        let err = String::from_utf8_lossy(&o.stderr);
        for n in needles {
            assert!(err.contains(n), "{name}: {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
    };
    let edit = |f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = good.clone();
        f(&mut v);
        serde_json::to_string_pretty(&v).unwrap()
    };
    check(
        "nosupports",
        edit(&|v| {
            for g in v["grains"].as_array_mut().unwrap() {
                g["supports"] = serde_json::json!([]);
                g["wall_supports"] = serde_json::json!([]);
            }
        }),
        &["'supports'", "'wall_supports'", "grain"],
    );
    check(
        "clockwise",
        edit(&|v| {
            let vs = v["grains"][mobile]["vertices"].as_array_mut().unwrap();
            vs.reverse();
        }),
        &[&format!("grain {mobile}"), "'vertices'"],
    );
    check(
        "moved",
        edit(&|v| {
            let x = v["grains"][mobile]["vertices"][0][0].as_f64().unwrap();
            v["grains"][mobile]["vertices"][0][0] = serde_json::json!(x + 1e-3);
        }),
        &[&format!("grain {mobile}"), "'vertices'"],
    );
    check(
        "hexagon",
        edit(&|v| v["shape"] = serde_json::json!("hexagon")),
        &["'shape'", "'sides'", "hexagon"],
    );
    check(
        "grains",
        edit(&|v| v["params"]["grains"] = serde_json::json!(10_000_000)),
        &["'params.grains'", "10000000"],
    );
    let text = edit(&|_| {});
    let key = format!("\"id\": {mobile},");
    let at = text.find(&key).unwrap();
    let x = at + text[at..].find("\"x\": ").unwrap() + 5;
    let end = x + text[x..].find(',').unwrap();
    let nan = format!("{}NaN{}", &text[..x], &text[end..]);
    check(
        "nan",
        nan,
        &[&format!("grain {mobile}"), "'x'", "not a finite number"],
    );
    // The untouched file is read.
    std::fs::write(d.path().join("same.json"), edit(&|_| {})).unwrap();
    archtap_ok(&["analyze", d.path().join("same.json").to_str().unwrap()]);
}

/// A snapshot another tool wrote without the grains' vertices is drawn with every outline:
/// the vertices are derived from the poses on reading.
#[test]
fn a_snapshot_without_vertices_renders_every_outline() {
    let d = tmp();
    let path = small_deposit(&d.path().join("dep"));
    let mut snap: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let recorded = snap["grains"][0]["vertices"].clone();
    for g in snap["grains"].as_array_mut().unwrap() {
        g.as_object_mut().unwrap().remove("vertices");
    }
    let bare = d.path().join("bare.json");
    std::fs::write(&bare, serde_json::to_string(&snap).unwrap()).unwrap();
    let svg = d.path().join("bare.svg");
    archtap_ok(&[
        "render",
        bare.to_str().unwrap(),
        "-o",
        svg.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert_eq!(text.matches("<polygon points=\"").count(), 60);
    assert!(!text.contains("points=\"\""), "an outline drawn empty");
    // The derived vertices are those the writer recorded: grain 0's outline is drawn
    // where the full snapshot puts it.
    let want: Vec<String> = recorded
        .as_array()
        .unwrap()
        .iter()
        .map(|v| {
            format!(
                "{:.5},{:.5}",
                v[0].as_f64().unwrap(),
                v[1].as_f64().unwrap()
            )
        })
        .collect();
    let first = text.split("<polygon points=\"").nth(1).unwrap();
    assert_eq!(first.split('"').next().unwrap(), want.join(" "));
}
