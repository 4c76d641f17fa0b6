//! Helpers shared by the integration tests.
#![allow(dead_code)]

use archtap::bed::Bed;
use archtap::geom::Pose;
use archtap::grain::{Disk, Grain, Polygon, PolygonKind};
use archtap::shape::ShapeSpec;

pub const TOL: f64 = 1e-9;

/// Every file below `dir` by relative path, except the lock file (which names the last
/// process that wrote the run, not a result).
pub fn files(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.file_name().is_some_and(|n| n != archtap::lock::LOCK_FILE) {
                out.insert(
                    p.strip_prefix(dir).unwrap().display().to_string(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

/// Runs the archtap binary with `args`.
pub fn archtap(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_archtap"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs the archtap binary, asserts success, returns its standard output.
pub fn archtap_ok(args: &[&str]) -> String {
    let o = archtap(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn poly(n: u32, r: f64, x: f64, y: f64, angle: f64) -> Polygon {
    Polygon::make(&PolygonKind::new(n).unwrap(), r, Pose::new(x, y, angle))
}

pub fn disk(r: f64, x: f64, y: f64) -> Disk {
    Disk::make(&(), r, Pose::new(x, y, 0.0))
}

/// A bed `w` wide holding `grains` (the first `fixed` of them fixed).
pub fn bed_of<G: Grain>(
    spec: ShapeSpec,
    kind: G::Kind,
    w: f64,
    grains: Vec<G>,
    fixed: usize,
) -> Bed<G> {
    let rmax = grains.iter().map(|g| g.radius()).fold(0.0, f64::max);
    let mut bed = Bed::new(spec, kind, w, rmax, TOL);
    for (k, g) in grains.into_iter().enumerate() {
        bed.push(g, k < fixed);
    }
    bed
}

/// Asserts the invariants every resting bed must satisfy: no overlap beyond the tolerance,
/// every grain inside the die, every mobile grain at rest with supports that touch it and
/// straddle its centre's x, at least one of which blocks its fall. Grains wedged by a side contact (every roll blocked, supports on
/// one side) are allowed but must stay under 4% of the mobile grains (20% for triangles and
/// outlines from shape files). Returns the smallest
/// gap and the number of wedged grains.
pub fn assert_resting_bed<G: Grain>(bed: &mut Bed<G>) -> (f64, usize) {
    // Sharp triangles wedge against faces far more often than rounder grains: of 184 tapped
    // at A = 1.5, after 20 to 100 taps, 0 to 5 (delta 0.05) and 10 to 14 (delta 0.5) under
    // the wall shake alone, 10 to 17 (delta 0.05) and 13 to 22 (delta 0.5) under the
    // all-grain horizontal noise, which moves them out of the pockets they had found.
    // Pentagons and squares (188 and 189 mobile, width 10, three seeds, 3 to 100 taps at
    // delta 0.002 to 0.1): a mean of 0.7 to 1.4 wedged a tap and at most 5 at delta 0.01 and
    // above, 3 to 7 in the first three taps at delta 0.002, alike before and after rolls
    // went on through pivot hand-overs (issue 38).
    // The catalogue's outlines wedge as triangles do, sharp corners the most: sampled every
    // 5 taps over 100 taps of 150 grains (width 8, A cycling 1.5, 3, 1.2), at most 10 of 138
    // rectangles, 16 of 136 rhombi (60 degree corners), 20 of 133 isosceles triangles (37
    // degrees), 4 of 140 irregular pentagons; 11 of 172, 15 of 169, 24 of 164 and 4 of 173
    // over 30 taps of 186.
    let limit = if bed.spec.sides() == Some(3) || bed.spec.kind.outline().is_some() {
        20
    } else {
        4
    };
    assert_resting_bed_within(bed, limit)
}

/// [`assert_resting_bed`] with at most `wedged_percent` of the mobile grains wedged.
#[allow(dead_code)]
pub fn assert_resting_bed_within<G: Grain>(
    bed: &mut Bed<G>,
    wedged_percent: usize,
) -> (f64, usize) {
    assert!(bed.grid_is_consistent(), "the neighbour grid lost a grain");
    let mut wedged = 0;
    let mut mobile = 0;
    let tol = bed.tol();
    let w = bed.width();
    let mut min_gap = f64::INFINITY;
    for i in 0..bed.len() {
        let g = bed.grain(i).clone();
        let gap = bed.min_gap(i);
        min_gap = min_gap.min(gap);
        assert!(gap >= -tol, "grain {i} overlaps by {gap:e}");
        let (x0, x1) = g.x_extent();
        assert!(
            x0 >= -tol && x1 <= w + tol,
            "grain {i} outside the die: {x0} {x1} (W {w})"
        );
        if bed.is_fixed(i) {
            continue;
        }
        mobile += 1;
        assert!(
            bed.is_at_rest(i),
            "grain {i} at {:?} is not at rest",
            g.pose()
        );
        let sup = bed.supports(i).to_vec();
        assert!(!sup.is_empty(), "grain {i} has no supports");
        // Supports touch the grain and straddle its centre's x.
        let cs = bed.contacts(i);
        let cx = g.pose().x;
        let (mut left, mut right, mut mid) = (false, false, false);
        let mut held = false;
        for o in &sup {
            let c = cs.iter().find(|(oo, _)| oo == o);
            let (_, ct) = c.unwrap_or_else(|| panic!("grain {i}: support {o:?} does not touch it"));
            held |= ct.constrains();
            for p in ct.support_points() {
                if (p.x - cx).abs() <= tol {
                    mid = true;
                } else if p.x < cx {
                    left = true;
                } else {
                    right = true;
                }
            }
        }
        assert!(
            held,
            "grain {i}: none of its supports {sup:?} blocks its fall"
        );
        if !(mid || (left && right)) {
            wedged += 1;
        }
    }
    assert!(
        wedged * 100 <= wedged_percent * mobile,
        "{wedged} of {mobile} grains are wedged ({:?})",
        bed.spec
    );
    (min_gap, wedged)
}
