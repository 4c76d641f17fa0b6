//! A miniature campaign end to end: runs, figures, findings; campaign validation.

mod common;
use common::{archtap, archtap_ok};

const MINI: &str = r#"
name = "mini"
[defaults]
grains = 90
width = 6
delta = 0.05
taps = 6
last = 4
seeds = [1]
checkpoint_every = 3

[[run]]
name = "pentagon-constant"
protocol = "constant"
shape = "pentagon"
amplitudes = [1.2, 1.7, 3.0]

[[run]]
name = "disk-constant"
protocol = "constant"
shape = "disk"
amplitudes = [1.2, 1.7, 3.0]

[[run]]
name = "disk-wide"
protocol = "constant"
shape = "disk"
dispersion = 0.5
amplitudes = [1.2, 3.0]

[[run]]
name = "pentagon-seqlimit"
protocol = "seqlimit"
shape = "pentagon"
taps = 2

[[run]]
name = "pentagon-quench"
protocol = "quench"
shape = "pentagon"
a1 = 1.5
t1 = 4
a2 = 1.1
t2 = 3

[[run]]
name = "pentagon-anneal"
protocol = "anneal"
shape = "pentagon"
from_amplitude = 1.1
to_amplitude = 1.7
step = 0.3
taps = 3
"#;

#[test]
fn a_miniature_campaign_renders_every_figure_with_its_data() {
    let d = tempfile::tempdir().unwrap();
    let camp = d.path().join("mini.toml");
    std::fs::write(&camp, MINI).unwrap();
    let runs = d.path().join("runs");
    let out = d.path().join("fig");
    let plan = archtap_ok(&[
        "plan",
        camp.to_str().unwrap(),
        "--runs",
        runs.to_str().unwrap(),
    ]);
    let plan = plan.clone();
    assert_eq!(plan.lines().count(), 3 + 3 + 2 + 1 + 1 + 1);
    // The lines call this binary by its path: they run without installing archtap.
    let bin = env!("CARGO_BIN_EXE_archtap");
    assert!(
        plan.lines()
            .all(|l| l.starts_with(&format!("{bin} ")) && l.contains("--out "))
    );
    let named = archtap_ok(&[
        "plan",
        camp.to_str().unwrap(),
        "--runs",
        runs.to_str().unwrap(),
        "--binary",
        "archtap",
    ]);
    assert!(named.lines().all(|l| l.starts_with("archtap tap ")
        || l.starts_with("archtap seqlimit ")
        || l.starts_with("archtap quench ")
        || l.starts_with("archtap anneal ")));
    archtap_ok(&[
        "figures",
        "--campaign",
        camp.to_str().unwrap(),
        "--runs",
        runs.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    let expect = [
        ("fig1_phi_vs_taps", vec!["A = 1.2", "A = 3", "tap"]),
        ("fig2_snapshots", vec!["(a) A = 1.2", "(b) A = 1.7"]),
        (
            "fig3_phi_vs_A",
            vec!["pentagons", "disks", "sequential limit", "φ"],
        ),
        (
            "fig4_arch_size_distribution",
            vec!["n(s)", "A = 1.2", "A = 3"],
        ),
        ("fig5_quench", vec!["A = 1.5", "A = 1.1"]),
        ("fig6_dispersion", vec!["dispersion 0.05", "dispersion 0.5"]),
        (
            "fig7_anneal",
            vec!["anneal, up", "anneal, down", "constant A"],
        ),
        (
            "fig8_z_and_arches_vs_A",
            vec!["⟨z⟩", "arches per configuration"],
        ),
    ];
    for (stem, labels) in expect {
        let text = std::fs::read_to_string(out.join(format!("{stem}.svg")))
            .unwrap_or_else(|_| panic!("{stem}.svg missing"));
        let doc = roxmltree::Document::parse(&text)
            .unwrap_or_else(|e| panic!("{stem}.svg is not valid XML: {e}"));
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        for l in labels {
            assert!(text.contains(l), "{stem}.svg lacks the label '{l}'");
        }
        let drawn = doc
            .descendants()
            .filter(|n| {
                ["polyline", "path", "circle", "polygon", "line"].contains(&n.tag_name().name())
            })
            .count();
        assert!(drawn > 5, "{stem}.svg draws almost nothing");
        let csv = std::fs::read_to_string(out.join(format!("{stem}.csv"))).unwrap();
        assert!(csv.lines().count() > 1, "{stem}.csv has no data");
    }
    let fig3 = std::fs::read_to_string(out.join("fig3_phi_vs_A.csv")).unwrap();
    assert_eq!(
        fig3.lines().next().unwrap(),
        "shape,amplitude,phi,phi_err,frozen_runs,seeds,phi_seed_err"
    );
    // Every row as wide as its header (the sequential limit's too), each point from one
    // seed here: no seed-to-seed error.
    for stem in ["fig3_phi_vs_A", "fig6_dispersion", "fig8_z_and_arches_vs_A"] {
        let csv = std::fs::read_to_string(out.join(format!("{stem}.csv"))).unwrap();
        let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let seeds = head.iter().position(|h| *h == "seeds").unwrap();
        for l in csv.lines().skip(1) {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), head.len(), "{stem}: {l}");
            assert_eq!(f[seeds], "1", "{stem}: {l}");
            assert_eq!(*f.last().unwrap(), "", "{stem}: {l}");
        }
    }
    assert!(
        fig3.lines().any(|l| l.starts_with("pentagon,1.7,"))
            && fig3.lines().any(|l| l.starts_with("disk,3,"))
    );
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    for k in 1..=10 {
        assert!(readme.contains(&format!("| {k}. ")), "finding {k} missing");
    }
    assert!(
        readme.contains("disk `travel`, pentagon `travel`."),
        "the contact rules are not named"
    );
    // Reusing finished runs: a second call runs nothing and writes the same figures.
    let before = std::fs::read(out.join("fig3_phi_vs_A.svg")).unwrap();
    let run_file = runs
        .join("pentagon-constant")
        .join("A1.700-s1")
        .join("final.json");
    let stamp = std::fs::metadata(&run_file).unwrap().modified().unwrap();
    archtap_ok(&[
        "figures",
        "--campaign",
        camp.to_str().unwrap(),
        "--runs",
        runs.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        std::fs::metadata(&run_file).unwrap().modified().unwrap(),
        stamp,
        "a finished run was run again"
    );
    assert_eq!(
        std::fs::read(out.join("fig3_phi_vs_A.svg")).unwrap(),
        before
    );
    // --from assembles what it finds.
    let out2 = d.path().join("fig2");
    archtap_ok(&[
        "figures",
        "--from",
        runs.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
    ]);
    assert_eq!(
        std::fs::read(out2.join("fig3_phi_vs_A.csv")).unwrap(),
        fig3.as_bytes()
    );
    // Issue 24: without --out nothing is written where the committed figures live (the
    // working directory's figures/): --from writes into <runs>/figures, a campaign into
    // <runs>/figures too.
    let cwd = d.path().join("cwd");
    std::fs::create_dir_all(&cwd).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_archtap"))
        .current_dir(&cwd)
        .args(["figures", "--from", runs.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!cwd.join("figures").exists(), "figures/ was written");
    assert_eq!(
        std::fs::read(runs.join("figures").join("fig3_phi_vs_A.csv")).unwrap(),
        fig3.as_bytes()
    );
}

#[test]
fn a_bad_campaign_names_the_line() {
    let d = tempfile::tempdir().unwrap();
    let check = |text: &str, needle: &str| {
        let f = d.path().join("c.toml");
        std::fs::write(&f, text).unwrap();
        let o = archtap(&["plan", f.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{text}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{err}");
    };
    check(
        "name = \"x\"\n[defaults]\nx_noise_width = 0.25\n[[run]]\nname = \"a\"\nprotocol = \"constant\"\nshape = \"disk\"\namplitudes = [1.5]\n",
        "'x_noise_width' is given without x_noise = \"all\"",
    );
    check(
        "name = \"x\"\n[[run]]\nname = \"a\"\nprotocol = \"constant\"\nshape = \"disk\"\namplitudes = [1.2, 0.9]\n",
        "line 2",
    );
    check(
        "name = \"x\"\n[defaults]\ngrains = 100\nwidht = 3\n",
        "line 4",
    );
    check(
        "name = \"x\"\n[[run]]\nname = \"a\"\nprotocol = \"shake\"\nshape = \"disk\"\n",
        "protocol 'shake'",
    );
    check(
        "name = \"x\"\n[[run]]\nname = \"a\"\nprotocol = \"quench\"\nshape = \"disk\"\na1 = 1.5\n",
        "'t1' is required",
    );
    check(
        "name = \"x\"\n\n\n[[run]]\nname = \"a\"\nprotocol = \"constant\"\nshape = \"trapezoid\"\namplitudes = [1.5]\n",
        "line 4",
    );
    check(
        "name = \"x\"\n[defaults]\ndispersion = 1.5\n[[run]]\nname = \"a\"\nprotocol = \"seqlimit\"\nshape = \"disk\"\n",
        "invalid 'dispersion' = 1.5",
    );
    // The file's keys, not the command line's flags.
    check(
        "name = \"x\"\n[[run]]\nname = \"a\"\nprotocol = \"constant\"\nshape = \"disk\"\nwindow_margin = -1\namplitudes = [1.5]\n",
        "invalid 'window_margin' = -1",
    );
}

#[test]
fn a_miniature_sides_campaign_plots_observables_against_n() {
    let mut text = String::from(
        "name = \"mini-sides\"\n[defaults]\ngrains = 60\nwidth = 5\ndelta = 0.05\ntaps = 4\nlast = 3\n",
    );
    for (name, shape) in [
        ("n03", "polygon:3"),
        ("n04", "square"),
        ("n06", "hexagon"),
        ("disk", "disk"),
        ("kite", "irregular-pentagon"),
    ] {
        text.push_str(&format!("\n[[run]]\nname = \"{name}\"\nprotocol = \"constant\"\nshape = \"{shape}\"\namplitudes = [1.5, 3.0]\n"));
    }
    let d = tempfile::tempdir().unwrap();
    let camp = d.path().join("s.toml");
    std::fs::write(&camp, text).unwrap();
    let out = d.path().join("fig");
    archtap_ok(&[
        "figures",
        "--campaign",
        camp.to_str().unwrap(),
        "--runs",
        d.path().join("runs").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let svg = std::fs::read_to_string(out.join("sides_observables_vs_n.svg")).unwrap();
    roxmltree::Document::parse(&svg).unwrap();
    for l in [
        "1/n (n sides; disks at 0)",
        "⟨z⟩",
        "mean arch size",
        "largest arch size",
        "A = 1.5",
        "A = 3",
    ] {
        assert!(svg.contains(l), "missing '{l}'");
    }
    let csv = std::fs::read_to_string(out.join("sides_observables_vs_n.csv")).unwrap();
    assert!(csv.starts_with("sides,shape,amplitude,phi,phi_err,arches,arches_err,"));
    assert_eq!(csv.lines().count(), 1 + 8);
    assert!(
        csv.lines().any(|l| l.starts_with(",disk,3,")),
        "disks have an empty sides cell"
    );
    assert!(csv.lines().any(|l| l.starts_with("4,square,1.5,")));
    assert!(
        !csv.contains("irregular-pentagon"),
        "an outline's vertices are no order of a regular polygon"
    );
    assert!(
        csv.lines().next().unwrap().ends_with(
            ",arch_span,arch_span_err,arch_height,arch_height_err,grains_per_span,grains_per_span_err"
        ),
        "the arch geometry follows the former columns"
    );
    assert_eq!(
        svg.matches("class=\"legend\"").count(),
        1,
        "the eight panels share one legend"
    );
    for l in ["mean arch span (diameters)", "mean arch height (diameters)"] {
        assert!(svg.contains(l), "missing '{l}'");
    }
    // n(s) of the orders run among 3, 4, 5, 8, 24 and disks, at the A closest to 1.2.
    let ns = std::fs::read_to_string(out.join("sides_arch_size_distribution.csv")).unwrap();
    assert!(ns.starts_with("sides,shape,amplitude,s,n_s,n_s_err\n"));
    assert!(
        ns.lines()
            .skip(1)
            .all(|l| l.split(',').nth(2) == Some("1.5"))
    );
    let shapes: std::collections::BTreeSet<&str> = ns
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert!(
        !shapes.contains("hexagon"),
        "6 is not among the n(s) orders"
    );
    // Snapshots of 3, 5, 12 and disks: here the triangles and the disks.
    let snaps = std::fs::read_to_string(out.join("sides_snapshots.svg")).unwrap();
    roxmltree::Document::parse(&snaps).unwrap();
    assert!(snaps.contains("(a) triangles, A = 1.5"));
    assert!(snaps.contains("(b) disks, A = 1.5"));
    assert!(!snaps.contains("(c)"));
    let readme_text = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(
        readme_text.contains("for n = 3 and disks, arches as segments"),
        "the caption names the orders drawn"
    );
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(readme.contains("How the number of sides changes"));
    let account = readme
        .split("### Each observable from triangles to disks")
        .nth(1)
        .expect("the account of each observable");
    for obs in [
        "| φ | 1.5 |",
        "| mean arch span (diameters) | 3 |",
        "| grains per diameter of span | 1.5 |",
    ] {
        assert!(account.contains(obs), "missing row '{obs}'");
    }
    assert!(
        std::fs::read_to_string(out.join("sides_phi_vs_A.svg"))
            .unwrap()
            .contains("n = 6")
    );
}

#[test]
fn runs_of_different_sizes_are_not_pooled_as_seeds() {
    let d = tempfile::tempdir().unwrap();
    let tap = |grains: &str, seed: &str, name: &str| {
        let out = d.path().join(name);
        // Checkpoints do not change results: seeds that differ in them still pool.
        let every = if seed == "2" { "1" } else { "0" };
        archtap_ok(&[
            "tap",
            "--checkpoint-every",
            every,
            "--shape",
            "disk",
            "--grains",
            grains,
            "--width",
            "6",
            "--taps",
            "3",
            "--last",
            "2",
            "--delta",
            "0.05",
            "--seed",
            seed,
            "--out",
            out.to_str().unwrap(),
        ]);
    };
    tap("90", "1", "small-s1");
    tap("90", "2", "small-s2");
    let fig = d.path().join("fig");
    let args = [
        "figures",
        "--from",
        d.path().to_str().unwrap(),
        "--out",
        fig.to_str().unwrap(),
    ];
    // Two seeds of one experiment pool.
    archtap_ok(&args);
    tap("120", "3", "large-s3");
    let o = archtap(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("deposit.grains: 90 vs 120") || err.contains("deposit.grains: 120 vs 90"),
        "{err}"
    );
    assert!(err.contains("large-s3"), "{err}");
}

#[test]
fn plan_lines_and_the_slurm_script_run_as_printed() {
    let d = tempfile::tempdir().unwrap();
    let camp = d.path().join("mini.toml");
    std::fs::write(&camp, MINI).unwrap();
    // A root with a space and a quote: the commands must quote it.
    let runs = d.path().join("my 'runs'");
    let plan = archtap_ok(&[
        "plan",
        camp.to_str().unwrap(),
        "--runs",
        runs.to_str().unwrap(),
    ]);
    let seq = plan.lines().find(|l| l.contains(" seqlimit ")).unwrap();
    let o = std::process::Command::new("sh")
        .args(["-c", seq])
        .current_dir("/")
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{seq}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(runs.join("pentagon-seqlimit/s1/summary.json").exists());
    let script = archtap_ok(&[
        "plan",
        camp.to_str().unwrap(),
        "--runs",
        runs.to_str().unwrap(),
        "--slurm",
    ]);
    assert!(script.starts_with("#!/bin/bash\n"));
    assert!(script.contains("#SBATCH --array=0-10\n"), "{script}");
    // Issue 40, item 12: a time and a memory limit, defaults or given; run directories by
    // absolute path, since a compute node may start the task elsewhere.
    assert!(script.contains("#SBATCH --time=24:00:00\n") && script.contains("#SBATCH --mem=2G\n"));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_archtap"))
        .args([
            "plan",
            camp.to_str().unwrap(),
            "--runs",
            "rel",
            "--slurm",
            "--time",
            "2-00:30:00",
            "--mem",
            "800M",
        ])
        .current_dir(d.path())
        .output()
        .unwrap();
    let rel = String::from_utf8_lossy(&o.stdout);
    assert!(rel.contains("#SBATCH --time=2-00:30:00\n") && rel.contains("#SBATCH --mem=800M\n"));
    let abs = d.path().join("rel");
    assert!(
        rel.contains(&format!("mkdir -p {}", abs.display())),
        "{rel}"
    );
    for (flag, bad) in [
        ("--time", "0"),
        ("--time", "1:xx"),
        ("--mem", "2X"),
        ("--mem", "0G"),
    ] {
        let o = archtap(&["plan", camp.to_str().unwrap(), "--slurm", flag, bad]);
        assert_eq!(o.status.code(), Some(2), "{flag} {bad}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(flag),
            "{flag} {bad}"
        );
    }
    let path = d.path().join("job.sh");
    std::fs::write(&path, &script).unwrap();
    let task = plan.lines().position(|l| l.contains(" seqlimit ")).unwrap();
    let run_task = |k: usize| {
        std::process::Command::new("bash")
            .arg(&path)
            .env("SLURM_ARRAY_TASK_ID", k.to_string())
            .current_dir(d.path())
            .output()
            .unwrap()
    };
    // The seqlimit run exists: its task resumes it (a finished run: nothing changes).
    let before = std::fs::read(runs.join("pentagon-seqlimit/s1/series.csv")).unwrap();
    let o = run_task(task);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(runs.join("pentagon-seqlimit/s1/series.csv")).unwrap(),
        before
    );
    // The quench has not run: its task starts it.
    let quench = plan.lines().position(|l| l.contains(" quench ")).unwrap();
    let o = run_task(quench);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(runs.join("pentagon-quench/s1/summary.json").exists());
}

/// Every text of an SVG document with its printed size in points, nesting included.
fn text_sizes(svg: &str) -> Vec<(String, f64)> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    let root = doc.root_element();
    let width_in: f64 = root
        .attribute("width")
        .and_then(|w| w.strip_suffix("in"))
        .expect("the root's width is in inches")
        .parse()
        .unwrap();
    let vb = |n: roxmltree::Node| -> (f64, f64) {
        let v: Vec<f64> = n
            .attribute("viewBox")
            .unwrap()
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        (v[2], v[3])
    };
    let mut out = Vec::new();
    let mut stack = vec![(root, width_in * 72.0 / vb(root).0)];
    while let Some((n, scale)) = stack.pop() {
        for c in n.children().filter(|c| c.is_element()) {
            match c.tag_name().name() {
                "svg" if c.attribute("viewBox").is_some() => {
                    let (w, h) = vb(c);
                    let pw: f64 = c.attribute("width").unwrap().parse().unwrap();
                    let ph: f64 = c.attribute("height").unwrap().parse().unwrap();
                    stack.push((c, scale * (pw / w).min(ph / h)));
                }
                "text" => {
                    let fs: f64 = c.attribute("font-size").unwrap().parse().unwrap();
                    let t = c.text().unwrap_or("").trim().to_string();
                    out.push((t, fs * scale));
                }
                _ => stack.push((c, scale)),
            }
        }
    }
    out
}

/// For every legend of a document: the legend's top and the bottom of the plot it belongs
/// to, in the units of their common parent.
fn legend_gaps(svg: &str) -> Vec<(f64, f64)> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    let mut out = Vec::new();
    for g in doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("legend"))
    {
        let parent = g.parent().unwrap();
        let plot = parent
            .children()
            .find(|c| c.tag_name().name() == "svg")
            .expect("a legend sits beside its plot");
        let y: f64 = plot.attribute("y").unwrap().parse().unwrap();
        let h: f64 = plot.attribute("height").unwrap().parse().unwrap();
        let top = g
            .descendants()
            .filter_map(|e| {
                let v = e
                    .attribute("y")
                    .or(e.attribute("cy"))
                    .or(e.attribute("y1"))?;
                let v: f64 = v.parse().ok()?;
                let half = match e.tag_name().name() {
                    "text" => 9.0,
                    "circle" => 5.0,
                    _ => 0.0,
                };
                Some(v - half)
            })
            .fold(f64::INFINITY, f64::min);
        out.push((top, y + h));
    }
    out
}

#[test]
fn every_figure_prints_its_text_at_8_pt_and_its_legends_off_the_data() {
    let d = tempfile::tempdir().unwrap();
    let camp = d.path().join("mini.toml");
    std::fs::write(&camp, MINI).unwrap();
    let runs = d.path().join("runs");
    let out = d.path().join("fig");
    archtap_ok(&[
        "figures",
        "--campaign",
        camp.to_str().unwrap(),
        "--runs",
        runs.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let mut legends = 0;
    let mut seen = 0;
    for e in std::fs::read_dir(&out).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "svg") {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        seen += 1;
        for (t, pt) in text_sizes(&text) {
            assert!(pt >= 7.99, "{name}: '{t}' prints at {pt:.2} pt");
        }
        for (top, bottom) in legend_gaps(&text) {
            legends += 1;
            assert!(
                top >= bottom,
                "{name}: a legend starts at {top}, inside the plot ending at {bottom}"
            );
        }
        // plotters' own legend box (drawn over the data) is gone.
        assert!(!text.contains("opacity=\"0.85\""), "{name}");
    }
    assert!(
        seen >= 8 && legends >= 6,
        "{seen} figures, {legends} legends"
    );
    let fig2 = std::fs::read_to_string(out.join("fig2_snapshots.svg")).unwrap();
    assert!(fig2.contains("class=\"scale-bar\""));
    let fig5 = std::fs::read_to_string(out.join("fig5_quench.svg")).unwrap();
    assert!(fig5.contains("class=\"scale-bar\"") && fig5.contains("quench at tap 4"));
    let fig4 = std::fs::read_to_string(out.join("fig4_arch_size_distribution.csv")).unwrap();
    assert!(fig4.starts_with("shape,amplitude,s,n_s,n_s_err\n"));
    assert!(
        fig4.lines().skip(1).any(|l| l
            .rsplit(',')
            .next()
            .is_some_and(|e| e.parse::<f64>().is_ok_and(|e| e > 0.0))),
        "n(s) has error bars: {fig4}"
    );
}
