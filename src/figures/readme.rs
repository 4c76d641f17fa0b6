//! `README.md` of a figures directory: every figure with its data, the command that made
//! it, the beds, the tap model, the freeze verdicts and the table of findings.

use super::data::curves;
use super::dispersion_label;
use super::findings::findings;
use super::paper::plural;
use super::sides::{has_sides, sides_account};
use super::{Finished, Written};
use crate::error::Result;
use crate::snapshot::write_atomic;
use std::fmt::Write as _;
use std::path::Path;

/// Writes `README.md` in `out`: every figure, the command that made it, and the findings.
pub fn write_readme(
    out: &Path,
    written: &[Written],
    runs: &[Finished],
    command: &str,
) -> Result<()> {
    let mut s = String::from("# Figures\n\n");
    let _ = writeln!(
        s,
        "Made by `{command}` from {} finished runs. Every figure is an SVG with its data as CSV beside it.\n",
        runs.len()
    );
    if let Some(r) = runs.first() {
        let d = &r.spec.deposit;
        let _ = writeln!(
            s,
            "Beds: {} grains, width {}, dispersion {} (unless stated), delta {}, last {} taps of each run averaged; errors are standard errors from the integrated autocorrelation time (with several seeds, at least the seed-to-seed standard error).\n",
            d.grains, d.width, d.dispersion, r.spec.delta, r.spec.last
        );
        let mut other: Vec<String> = runs
            .iter()
            .filter(|o| o.spec.delta != r.spec.delta)
            .map(|o| format!("{} {}", o.spec.shape, o.spec.delta))
            .collect();
        other.sort();
        other.dedup();
        if !other.is_empty() {
            let _ = writeln!(s, "Other steps: {}.\n", other.join(", "));
        }
        let mut models: Vec<String> = runs.iter().map(|r| r.spec.model.label()).collect();
        models.sort();
        models.dedup();
        let _ = writeln!(
            s,
            "Tap model (PMDM order + horizontal noise, see the README's model section): {}.\n",
            models
                .iter()
                .map(|m| format!("`{m}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let _ = writeln!(s, "{}\n", contact_rules(runs));
    }
    s.push_str("| figure | data | what it shows |\n| --- | --- | --- |\n");
    for w in written {
        let _ = writeln!(
            s,
            "| [{}]({}) | [{}]({}) | {} |",
            w.svg, w.svg, w.csv, w.csv, w.what
        );
    }
    s.push_str("\n## The paper's findings and what our data shows\n\nVerdicts are computed from the data by `archtap figures`, each by the rule stated beside it.\n\n| finding | our data | rule | verdict |\n| --- | --- | --- | --- |\n");
    for (f, d, rule, v) in findings(runs) {
        let _ = writeln!(s, "| {f} | {d} | {rule} | {v} |");
    }
    let frozen: Vec<String> = curves(runs)
        .iter()
        .flat_map(|((shape, _, disp), pts)| {
            pts.iter().filter(|p| p.frozen_runs > 0).map(move |p| {
                format!(
                    "{} (dispersion {}) at A = {}: {} of {} runs frozen, {} distinct configuration{} in the window",
                    plural(shape),
                    dispersion_label(*disp),
                    p.a,
                    p.frozen_runs,
                    p.dirs.len(),
                    p.configurations,
                    if p.configurations == 1 { "" } else { "s" }
                )
            })
        })
        .collect();
    if !frozen.is_empty() {
        let _ = write!(
            s,
            "\n## Frozen configurations\n\nIn these runs φ did not fluctuate over the averaged taps (at most one distinct value, to {same:e}, per {per} taps): the bed returned to the same configuration tap after tap, a fixed point of the tap (or a short cycle). They have no steady-state ensemble, and their error bars are not a statistical uncertainty: with several seeds the error shown is the spread between beds, with one seed it is no error at all. Under the height-order PMDM an expanded bed falls back in lockstep: every free grain falls delta per sweep, so no two grains meet in flight and each lands back on its supporters; only the wall shake can change the structure, and shaken grains often roll back into their own pocket. Random step lengths (`--step-noise`) do not prevent it. Random picks (`--pmdm-order random`) and horizontal noise on every grain (`--x-noise all`) do: see the protocol study in `figures/protocols/`.\n\n{}\n",
            frozen
                .iter()
                .map(|f| format!("- {f}"))
                .collect::<Vec<_>>()
                .join("\n"),
            same = crate::stats::SAME_VALUE,
            per = crate::stats::FROZEN_TAPS_PER_VALUE,
        );
    }
    if has_sides(runs) {
        s.push('\n');
        s.push_str(&sides_account(runs));
    }
    // Point to figure sets kept in subdirectories (for example figures/sides/).
    let mut subs: Vec<String> = std::fs::read_dir(out)
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .filter(|e| e.path().join("README.md").exists())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    subs.sort();
    if !subs.is_empty() {
        s.push_str("\n## More figure sets\n\n");
        for d in subs {
            let _ = writeln!(s, "- [{d}/]({d}/README.md)");
        }
    }
    write_atomic(&out.join("README.md"), s.as_bytes())
}

/// The sentence naming the contact rule of each shape's runs (`--contact-rule`; runs that
/// name none were made under `cone`).
fn contact_rules(runs: &[Finished]) -> String {
    let mut pairs: Vec<(String, &'static str)> = runs
        .iter()
        .map(|r| (r.spec.shape.clone(), r.spec.deposit.contact_rule.name()))
        .collect();
    pairs.sort();
    pairs.dedup();
    let list = pairs
        .iter()
        .map(|(shape, rule)| format!("{shape} `{rule}`"))
        .collect::<Vec<_>>()
        .join(", ");
    format!(
        "Contact rule (`--contact-rule`, see the README's model section; the two rules give the same moves for polygons): {list}."
    )
}
