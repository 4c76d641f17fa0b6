//! Tier 4: the lag law of random picks (issue 36, item 1). Grains falling freely under
//! random picks drift apart by sqrt(H delta (1 - 1/N)) over a mean fall H; under the height
//! order they fall in lockstep.

mod common;

use archtap::engine::tap::{PmdmOrder, TapModel, XNoise};
use archtap::engine::{DepositParams, TapParams, deposit, tap};
use archtap::grain::{Disk, Polygon, PolygonKind};
use archtap::lag::lag_law;
use archtap::shape::ShapeSpec;
use common::{archtap, archtap_ok};

fn random_picks() -> TapModel {
    TapModel {
        pmdm_order: PmdmOrder::Random,
        x_noise: XNoise::Wall,
        ..Default::default()
    }
}

#[test]
fn free_falls_spread_as_the_binomial_law_under_random_picks_and_not_at_all_in_height_order() {
    let p = DepositParams {
        grains: 300,
        width: 15.0,
        ..Default::default()
    };
    let t = TapParams {
        amplitude: 1.5,
        delta: 0.02,
        model: random_picks(),
        ..Default::default()
    };
    let mut pent = deposit::<Polygon>(
        &ShapeSpec::polygon(5).unwrap(),
        PolygonKind::new(5).unwrap(),
        &p,
    )
    .unwrap();
    let mut disks = deposit::<Disk>(&ShapeSpec::disk(), (), &p).unwrap();
    for k in 1..=3 {
        tap(&mut pent, &t, 1, k).unwrap();
        tap(&mut disks, &t, 1, k).unwrap();
    }
    let rows = [
        lag_law(&pent, 20.0, &[0.01, 0.04], &[0.5, 2.0], 7).unwrap(),
        lag_law(&disks, 20.0, &[0.02], &[1.0, 3.0], 7).unwrap(),
    ]
    .concat();
    assert_eq!(rows.len(), 2 * 2 * 2 + 2 * 2);
    for r in &rows {
        // Most grains are far from everything once raised; those near the base land.
        assert!(r.free * 10 >= r.mobile * 8, "{r:?}");
        // The mean fall is the height asked for, to a step.
        let h = r.sweeps as f64 * r.delta;
        match r.order {
            "random" => {
                assert!((r.fall - h).abs() < 0.1 * h, "{r:?}");
                let ratio = r.spread / r.law;
                assert!((0.8..1.25).contains(&ratio), "{r:?}");
            }
            _ => {
                assert!((r.fall - h).abs() < 1e-9 * h.max(1.0), "{r:?}");
                assert!(r.spread < 1e-9, "lockstep: {r:?}");
            }
        }
    }
    // The spread grows as sqrt(H delta): quadrupling the fall doubles it.
    let at = |d: f64, h: f64| {
        rows.iter()
            .find(|r| r.order == "random" && r.delta == d && (r.sweeps as f64 * d - h).abs() < d)
            .unwrap()
            .spread
    };
    let growth = at(0.01, 2.0) / at(0.01, 0.5);
    assert!((1.6..2.5).contains(&growth), "{growth}");
    let by_step = at(0.04, 2.0) / at(0.01, 2.0);
    assert!((1.6..2.5).contains(&by_step), "{by_step}");
}

#[test]
fn the_lag_command_writes_its_table_and_figure_and_refuses_bad_input() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("lag");
    let table = archtap_ok(&[
        "lag",
        "--shape",
        "disk",
        "--grains",
        "150",
        "--width",
        "10",
        "--taps",
        "2",
        "--deltas",
        "0.02",
        "--heights",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(table.starts_with(archtap::lag::CSV_HEADER), "{table}");
    let csv = std::fs::read_to_string(out.join("lag.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let svg = std::fs::read_to_string(out.join("lag.svg")).unwrap();
    assert!(svg.contains("random picks, δ = 0.02") && svg.contains("height order"));
    for (flag, value, needle) in [
        ("--expand", "1.5", "--expand"),
        ("--heights", "0", "--heights"),
        ("--deltas", "20", "--deltas"),
    ] {
        let bad = d.path().join(format!("bad{flag}"));
        let o = archtap(&[
            "lag",
            "--shape",
            "disk",
            "--grains",
            "150",
            "--width",
            "10",
            "--taps",
            "1",
            flag,
            value,
            "--out",
            bad.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{flag}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(&format!("invalid {needle} =")),
            "{flag}: {err}"
        );
        assert!(!bad.exists(), "{flag}: nothing written");
    }
    // The preparation's flags do not apply to a snapshot, measured as it is.
    let snap = d.path().join("dep");
    archtap_ok(&[
        "deposit",
        "--shape",
        "disk",
        "--grains",
        "150",
        "--width",
        "10",
        "--out",
        snap.to_str().unwrap(),
    ]);
    let o = archtap(&[
        "lag",
        "--from",
        snap.join("snapshot.json").to_str().unwrap(),
        "--taps",
        "3",
        "--out",
        d.path().join("x").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--taps"));
}
