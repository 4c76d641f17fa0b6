//! Regression pin: a small seeded run must reproduce these exact bytes (FNV-1a hashes of its
//! series and final snapshot), whatever the number of jobs. A change of physics or of output
//! format changes them on purpose: update the constants in the same commit and say why.
//! The tap-model change (issue 20) added the `phi_inner` and `noise_accepted` columns and the
//! `phi_inner` observable; the original constants still pin everything else, byte for byte.
//! It also made `--x-noise all` the default: the pin runs the paper's protocol as written.
//! The contact rule (issue 23) added `contact_rule` to the snapshot's parameters, left out of
//! the final snapshot's pin, and changed disks only: the old disk pin holds under
//! `--contact-rule cone`, the default `travel` has its own. Issue 38 let a disk pass a body
//! it overlaps by up to three quarters of the tolerance at the deepest (a slot of its own
//! width to within the gaps moves leave): the `travel` disk pin changed, nothing else. Then
//! a roll step went on through pivot hand-overs (a new contact with the body rolled on no
//! longer ends it): the pentagon pins changed (sequential deposits are byte-identical, taps
//! not), the disk pins did not (a disk rolls about its supporter's centre and never meets
//! it again).

use std::process::Command;

fn fnv(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

/// The series' first `n` columns (each row's first `n` fields).
fn first_columns(series: &str, n: usize) -> String {
    series
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            format!("{}\n", f[..n].join(","))
        })
        .collect()
}

/// The series without the columns added after the pin was taken (`phi_inner`,
/// `noise_accepted`, then the arch geometry's three): the physics of the default protocol is
/// pinned by the original constants, the new columns by their own.
fn original_columns(series: &str) -> String {
    first_columns(series, 15)
}

/// The series without the arch geometry's columns (the last three), as the pins of the
/// default model were taken.
fn before_geometry(series: &str) -> String {
    first_columns(series, 17)
}

/// A snapshot laid out as the pin's snapshots were (`serde_json`'s pretty printer): the
/// writer now puts one grain per line, and only the white space differs.
fn pretty(text: &str) -> String {
    let snap: archtap::snapshot::Snapshot = serde_json::from_str(text).unwrap();
    serde_json::to_string_pretty(&snap).unwrap()
}

/// The final snapshot without the lines added after the pin (the `phi_inner` observable, the
/// `shape_kind` field, and the `contact_rule` parameter, after `contact_tol`, whose line then
/// ends with a comma).
fn original_final(text: &str) -> String {
    let text = &before_geometry_fields(text);
    let kept: String = text
        .split_inclusive('\n')
        .filter(|l| {
            let l = l.trim_start();
            !l.starts_with("\"phi_inner\"")
                && !l.starts_with("\"contact_rule\"")
                && !l.starts_with("\"shape_kind\"")
        })
        .collect();
    kept.replace("\"contact_tol\": 1e-9,\n", "\"contact_tol\": 1e-9\n")
}

/// The snapshot without the arch geometry's observables (its last fields, from
/// `mean_arch_span` to the end of the object; the line before them then ends with a comma).
fn before_geometry_fields(text: &str) -> String {
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let Some(start) = lines
        .iter()
        .position(|l| l.trim_start().starts_with("\"mean_arch_span\""))
    else {
        return text.to_string();
    };
    let indent = lines[start].len() - lines[start].trim_start().len();
    let end = (start..lines.len())
        .find(|&k| {
            let l = lines[k];
            !l.trim().is_empty() && l.len() - l.trim_start().len() < indent
        })
        .unwrap_or(lines.len());
    let mut out: String = lines[..start - 1].concat();
    out.push_str(&lines[start - 1].replacen(",\n", "\n", 1));
    out.push_str(&lines[end..].concat());
    out
}

fn run(jobs: &str, dir: &std::path::Path) -> (u64, u64, u64) {
    let o = Command::new(env!("CARGO_BIN_EXE_archtap"))
        .args([
            "sweep",
            "--shape",
            "pentagon",
            "--grains",
            "90",
            "--width",
            "6",
            "--taps",
            "3",
            "--delta",
            "0.05",
            "--amplitudes",
            "1.5",
            "--x-noise",
            "wall",
            "--pmdm-order",
            "height",
            "--jobs",
            jobs,
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let d = dir.join("A1.500");
    let series = std::fs::read_to_string(d.join("series.csv")).unwrap();
    (
        fnv(original_columns(&series).as_bytes()),
        fnv(original_final(&pretty(
            &std::fs::read_to_string(d.join("final.json")).unwrap(),
        ))
        .as_bytes()),
        fnv(series.as_bytes()),
    )
}

#[test]
fn a_seeded_run_is_pinned_at_one_and_two_jobs() {
    let t = tempfile::tempdir().unwrap();
    let one = run("1", &t.path().join("one"));
    let two = run("2", &t.path().join("two"));
    assert_eq!(one, two);
    println!(
        "series {:#018x} final {:#018x} full series {:#018x}",
        one.0, one.1, one.2
    );
    assert_eq!((one.0, one.1), (GOLDEN_SERIES, GOLDEN_FINAL));
    assert_eq!(one.2, GOLDEN_FULL_SERIES);
}

const GOLDEN_SERIES: u64 = 0x90ea_a99a_6568_af8c;
const GOLDEN_FINAL: u64 = 0x7728_b817_2a4a_03a4;
const GOLDEN_FULL_SERIES: u64 = 0x13f2_f1d1_7e72_bb93;

/// A 300-pentagon bed, 12 taps at A = 1.5, and a 300-disk bed at A = 3, under the tap model
/// the flags `model` give (none: the default), hashed by their series (without the arch
/// geometry's columns); the disks also under `--contact-rule cone`.
fn model_pins(model: &[&str]) -> Vec<u64> {
    let t = tempfile::tempdir().unwrap();
    let mut got = Vec::new();
    for (shape, a, rule) in [
        ("pentagon", "1.5", "travel"),
        ("disk", "3", "travel"),
        ("disk", "3", "cone"),
    ] {
        let out = t.path().join(format!("{shape}-{rule}"));
        let mut args = vec![
            "tap",
            "--shape",
            shape,
            "--grains",
            "300",
            "--width",
            "12",
            "--taps",
            "12",
            "--amplitude",
            a,
            "--contact-rule",
            rule,
        ];
        args.extend_from_slice(model);
        let o = Command::new(env!("CARGO_BIN_EXE_archtap"))
            .args(args)
            .args(["--out", out.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
        got.push(fnv(before_geometry(&series).as_bytes()));
    }
    println!(
        "{model:?}: pentagons {:#018x} disks {:#018x} disks (cone) {:#018x}",
        got[0], got[1], got[2]
    );
    got
}

/// The former default tap model (`height+all(0.5)` at delta 0.01), pinned as it was when it
/// was the default.
#[test]
fn the_former_default_tap_model_is_pinned() {
    let got = model_pins(&[
        "--pmdm-order",
        "height",
        "--x-noise",
        "all",
        "--delta",
        "0.01",
    ]);
    assert_eq!(
        got,
        [
            GOLDEN_DEFAULT_PENTAGONS,
            GOLDEN_DEFAULT_DISKS,
            GOLDEN_DEFAULT_DISKS_CONE
        ]
    );
}

/// The default tap model (random picks, the wall shake, delta 0.04).
#[test]
fn the_default_tap_model_is_pinned() {
    assert_eq!(
        model_pins(&[]),
        [
            GOLDEN_RANDOM_PENTAGONS,
            GOLDEN_RANDOM_DISKS,
            GOLDEN_RANDOM_DISKS_CONE
        ]
    );
}

const GOLDEN_RANDOM_PENTAGONS: u64 = 0x5a0a_91b2_c626_5f64;
const GOLDEN_RANDOM_DISKS: u64 = 0x03d9_f1c1_01b6_70cb;
const GOLDEN_RANDOM_DISKS_CONE: u64 = 0x5c92_b83b_156b_b394;

const GOLDEN_DEFAULT_PENTAGONS: u64 = 0xeb41_e723_91ff_ea8a;
const GOLDEN_DEFAULT_DISKS: u64 = 0x6758_0eed_9c07_0fec;
const GOLDEN_DEFAULT_DISKS_CONE: u64 = 0x630e_e5b8_42e4_4cd1;
