//! Campaigns: TOML files listing runs, expanded into self-contained run specifications.
//!
//! ```toml
//! name = "quick"
//! [defaults]                 # any run key may be set here and overridden per run
//! grains = 300
//! width = 15
//! dispersion = 0.05
//! base_roughness = 0.5
//! delta = 0.02
//! taps = 120
//! last = 60
//! seeds = [1]
//! checkpoint_every = 40
//!
//! [[run]]
//! name = "pentagon-constant"
//! protocol = "constant"      # constant | anneal | quench | seqlimit
//! shape = "pentagon"
//! amplitudes = [1.1, 1.5, 3.0]   # constant: one run per amplitude and seed
//! ```
//! Every run key may also set the tap model: `pmdm_order` (`"height"` | `"random"`),
//! `x_noise` (`"wall"` | `"all"`), `x_noise_width`, `wall_gap`, and `window_margin` (the
//! inner window's distance from the walls).
//! Quench runs take `a1`, `t1`, `a2`, `t2`; anneal runs `from_amplitude`, `to_amplitude`,
//! `step` and `taps` (per amplitude); seqlimit runs `taps` repetitions. Run directories are
//! `<runs>/<name>/A<a>-s<seed>` (constant) or `<runs>/<name>/s<seed>`.

use crate::engine::tap::{PmdmOrder, TapModel, XNoise};
use crate::engine::{DepositParams, TapParams};
use crate::error::{Error, Result};
use crate::run::{RunSpec, Segment, amplitude_dir};
use crate::support::ContactRule;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Deserialize, Default, Clone, Debug)]
#[serde(deny_unknown_fields)]
struct Keys {
    grains: Option<usize>,
    width: Option<f64>,
    dispersion: Option<f64>,
    base_roughness: Option<f64>,
    contact_tol: Option<f64>,
    contact_rule: Option<ContactRule>,
    delta: Option<f64>,
    max_sweeps: Option<u64>,
    step_noise: Option<f64>,
    pmdm_order: Option<PmdmOrder>,
    x_noise: Option<XNoise>,
    x_noise_width: Option<f64>,
    wall_gap: Option<f64>,
    window_margin: Option<f64>,
    taps: Option<u64>,
    last: Option<usize>,
    seeds: Option<Vec<u64>>,
    checkpoint_every: Option<u64>,
}

#[derive(Deserialize, Clone, Debug)]
#[serde(deny_unknown_fields)]
struct RunEntry {
    name: String,
    protocol: String,
    shape: String,
    amplitudes: Option<Vec<f64>>,
    a1: Option<f64>,
    t1: Option<u64>,
    a2: Option<f64>,
    t2: Option<u64>,
    from_amplitude: Option<f64>,
    to_amplitude: Option<f64>,
    step: Option<f64>,
    #[serde(flatten)]
    keys: Keys,
}

#[derive(Deserialize, Debug)]
#[serde(deny_unknown_fields)]
struct CampaignFile {
    name: String,
    #[serde(default)]
    defaults: Keys,
    #[serde(default)]
    run: Vec<toml::Spanned<RunEntry>>,
}

/// One run of a campaign.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    /// Its directory, relative to the campaign's runs directory.
    pub dir: PathBuf,
    /// Its specification.
    pub spec: RunSpec,
    /// The amplitude of a constant run (for naming).
    pub amplitude: Option<f64>,
}

/// A parsed, validated campaign.
#[derive(Clone, Debug)]
pub struct Campaign {
    /// Its name.
    pub name: String,
    /// Every run.
    pub runs: Vec<PlannedRun>,
}

/// The built-in presets of `archtap figures`.
pub const PRESETS: &[(&str, &str)] = &[
    ("quick", include_str!("../campaigns/quick.toml")),
    ("medium", include_str!("../campaigns/medium.toml")),
    ("paper", include_str!("../campaigns/paper.toml")),
    (
        "paper-as-written",
        include_str!("../campaigns/paper-as-written.toml"),
    ),
    ("paper-mk", include_str!("../campaigns/paper-mk.toml")),
    ("sides", include_str!("../campaigns/sides.toml")),
    ("sides-quick", include_str!("../campaigns/sides-quick.toml")),
];

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

impl Campaign {
    /// A built-in preset by name.
    pub fn preset(name: &str) -> Result<Campaign> {
        let (_, text) = PRESETS.iter().find(|(n, _)| *n == name).ok_or_else(|| {
            Error::param(
                "preset",
                name,
                PRESETS.iter().map(|p| p.0).collect::<Vec<_>>().join(" | "),
            )
        })?;
        Campaign::parse(text, Path::new(&format!("preset {name}")))
    }

    /// Reads a campaign file.
    pub fn read(path: &Path) -> Result<Campaign> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Io {
            what: "cannot read campaign",
            path: path.to_path_buf(),
            source: e,
        })?;
        Campaign::parse(&text, path)
    }

    /// Parses and validates a campaign; errors name the file and the line.
    pub fn parse(text: &str, path: &Path) -> Result<Campaign> {
        let bad = |line: usize, msg: String| Error::Campaign {
            path: path.display().to_string(),
            line,
            msg,
        };
        let file: CampaignFile = toml::from_str(text).map_err(|e| {
            let line = e.span().map_or(1, |s| line_of(text, s.start));
            bad(line, e.message().to_string())
        })?;
        let mut runs = Vec::new();
        let mut names = std::collections::HashSet::new();
        for entry in &file.run {
            let line = line_of(text, entry.span().start);
            let r = entry.get_ref();
            let fail = |msg: String| bad(line, format!("run '{}': {msg}", r.name));
            if !names.insert(r.name.clone()) {
                return Err(fail("a run of this name is listed already".into()));
            }
            if r.name.is_empty() || r.name.contains(['/', '\\']) || r.name.starts_with('.') {
                return Err(fail("'name' must be a plain directory name".into()));
            }
            runs.extend(r.plan(&r.keys.or(&file.defaults)).map_err(fail)?);
        }
        if runs.is_empty() {
            return Err(bad(1, "no [[run]] listed".into()));
        }
        Ok(Campaign {
            name: file.name,
            runs,
        })
    }
}

impl Keys {
    /// These keys, each missing one taken from `defaults`.
    fn or(&self, defaults: &Keys) -> Keys {
        let d = defaults.clone();
        Keys {
            grains: self.grains.or(d.grains),
            width: self.width.or(d.width),
            dispersion: self.dispersion.or(d.dispersion),
            base_roughness: self.base_roughness.or(d.base_roughness),
            contact_tol: self.contact_tol.or(d.contact_tol),
            contact_rule: self.contact_rule.or(d.contact_rule),
            delta: self.delta.or(d.delta),
            max_sweeps: self.max_sweeps.or(d.max_sweeps),
            step_noise: self.step_noise.or(d.step_noise),
            pmdm_order: self.pmdm_order.or(d.pmdm_order),
            x_noise: self.x_noise.or(d.x_noise),
            x_noise_width: self.x_noise_width.or(d.x_noise_width),
            wall_gap: self.wall_gap.or(d.wall_gap),
            window_margin: self.window_margin.or(d.window_margin),
            taps: self.taps.or(d.taps),
            last: self.last.or(d.last),
            seeds: self.seeds.clone().or(d.seeds),
            checkpoint_every: self.checkpoint_every.or(d.checkpoint_every),
        }
    }

    /// The specification these keys give a run of `protocol` on `shape`, before its
    /// schedule and seed (every key not set at its documented default).
    fn base_spec(&self, protocol: &str, shape: &str) -> RunSpec {
        let dep = DepositParams::default();
        let tap = TapParams::default();
        RunSpec {
            protocol: protocol.into(),
            shape: shape.into(),
            deposit: DepositParams {
                grains: self.grains.unwrap_or(dep.grains),
                width: self.width.unwrap_or(dep.width),
                dispersion: self.dispersion.unwrap_or(dep.dispersion),
                base_roughness: self.base_roughness.unwrap_or(dep.base_roughness),
                contact_tol: self.contact_tol.unwrap_or(dep.contact_tol),
                contact_rule: self.contact_rule.unwrap_or(dep.contact_rule),
                seed: dep.seed,
            },
            delta: self.delta.unwrap_or(tap.delta),
            max_sweeps: self.max_sweeps.unwrap_or(tap.max_sweeps),
            step_noise: self.step_noise.unwrap_or(0.0),
            engine: Default::default(),
            model: TapModel {
                pmdm_order: self.pmdm_order.unwrap_or_default(),
                x_noise: self.x_noise.unwrap_or_default(),
                x_noise_width: self
                    .x_noise_width
                    .unwrap_or(crate::engine::tap::X_NOISE_WIDTH),
                wall_gap: self.wall_gap,
            },
            window_margin: self
                .window_margin
                .unwrap_or(crate::observables::WALL_MARGIN),
            schedule: Vec::new(),
            from: None,
            last: 0,
            snapshot_at: Vec::new(),
            checkpoint_every: self.checkpoint_every.unwrap_or(0),
            tap_seed: None,
        }
    }
}

impl RunEntry {
    /// The runs of this entry under keys `k` (its own, with the campaign's defaults): one per
    /// schedule variant and seed. Errors are messages about this entry.
    fn plan(&self, k: &Keys) -> std::result::Result<Vec<PlannedRun>, String> {
        let seeds = k.seeds.clone().unwrap_or(vec![1]);
        if seeds.is_empty() {
            return Err("'seeds' is empty".into());
        }
        // As on the command line: a width means the all-grain noise, which must be named
        // (the default noise is the wall shake alone, which has no width).
        if k.x_noise_width.is_some() && k.x_noise != Some(XNoise::All) {
            return Err("'x_noise_width' is given without x_noise = \"all\" (the default noise is the wall shake alone, which has no width)".into());
        }
        let base = k.base_spec(&self.protocol, &self.shape);
        let mut runs = Vec::new();
        for (amp, schedule, snaps) in self.variants(k.taps.unwrap_or(100))? {
            for &seed in &seeds {
                let mut spec = base.clone();
                spec.deposit.seed = seed;
                spec.schedule = schedule.clone();
                spec.last = crate::run::clamp_last(
                    k.last
                        .unwrap_or_else(|| crate::run::default_last(&spec.schedule)),
                    &spec.schedule,
                );
                spec.snapshot_at = snaps.clone();
                spec.validate().map_err(|e| in_campaign_words(&e))?;
                let leaf = match amp {
                    Some(a) => format!("{}-s{seed}", amplitude_dir(a)),
                    None => format!("s{seed}"),
                };
                runs.push(PlannedRun {
                    dir: PathBuf::from(&self.name).join(leaf),
                    spec,
                    amplitude: amp,
                });
            }
        }
        Ok(runs)
    }

    /// The schedules of this entry's protocol (`taps` per amplitude), each with the
    /// amplitude that names a constant run and the taps to snapshot.
    #[allow(clippy::type_complexity)]
    fn variants(
        &self,
        taps: u64,
    ) -> std::result::Result<Vec<(Option<f64>, Vec<Segment>, Vec<u64>)>, String> {
        let need = |v: Option<f64>, key: &str| {
            v.ok_or_else(|| format!("'{key}' is required for protocol {}", self.protocol))
        };
        let needt = |v: Option<u64>, key: &str| {
            v.ok_or_else(|| format!("'{key}' is required for protocol {}", self.protocol))
        };
        Ok(match self.protocol.as_str() {
            "constant" => {
                let amps = self
                    .amplitudes
                    .clone()
                    .ok_or("'amplitudes' is required for protocol constant")?;
                if amps.is_empty() {
                    return Err("'amplitudes' is empty".into());
                }
                for (k, &a) in amps.iter().enumerate() {
                    if amps[..k]
                        .iter()
                        .any(|&b| amplitude_dir(b) == amplitude_dir(a))
                    {
                        return Err(format!(
                            "'amplitudes' lists {a} twice (amplitudes must differ in their first three decimals)"
                        ));
                    }
                }
                amps.iter()
                    .map(|&a| (Some(a), Segment::constant(a, taps), Vec::new()))
                    .collect()
            }
            "quench" => {
                let (a1, t1, a2, t2) = (
                    need(self.a1, "a1")?,
                    needt(self.t1, "t1")?,
                    need(self.a2, "a2")?,
                    needt(self.t2, "t2")?,
                );
                vec![(None, Segment::quench(a1, t1, a2, t2), vec![t1, t1 + t2])]
            }
            "anneal" => {
                let (f, t, s) = (
                    need(self.from_amplitude, "from_amplitude")?,
                    need(self.to_amplitude, "to_amplitude")?,
                    need(self.step, "step")?,
                );
                if !(s.is_finite() && s > 0.0 && t >= f) {
                    return Err("'step' must be > 0 and 'to_amplitude' >= 'from_amplitude'".into());
                }
                vec![(None, Segment::anneal(f, t, s, taps), Vec::new())]
            }
            "seqlimit" => vec![(None, Segment::seqlimit(taps), Vec::new())],
            other => {
                return Err(format!(
                    "protocol '{other}': must be constant, anneal, quench or seqlimit"
                ));
            }
        })
    }
}

/// `s` quoted for a POSIX shell when it holds anything but letters, digits and `_./:=,+-`.
pub fn shell_quote(s: &str) -> String {
    let safe = |c: char| c.is_ascii_alphanumeric() || "_./:=,+-@%".contains(c);
    if !s.is_empty() && s.chars().all(safe) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The self-contained command line that performs `run` into `root/run.dir`, calling the
/// archtap binary `binary` (a path, or a name on `PATH`).
pub fn command(run: &PlannedRun, root: &Path, binary: &str) -> String {
    let s = &run.spec;
    let d = &s.deposit;
    let mut c = format!("{} ", shell_quote(binary));
    let common = format!(
        "--shape {} --grains {} --width {} --dispersion {} --base-roughness {} --seed {} --contact-tol {} --contact-rule {} --delta {} --max-sweeps {} --last {} --checkpoint-every {}",
        s.shape,
        d.grains,
        d.width,
        d.dispersion,
        d.base_roughness,
        d.seed,
        d.contact_tol,
        d.contact_rule.name(),
        s.delta,
        s.max_sweeps,
        s.last,
        s.checkpoint_every
    );
    let mut common = common;
    let m = &s.model;
    // Always stated: a planned command must not depend on the CLI's defaults.
    common.push_str(match m.pmdm_order {
        PmdmOrder::Random => " --pmdm-order random",
        PmdmOrder::Height => " --pmdm-order height",
    });
    match m.x_noise {
        XNoise::All => common.push_str(&format!(
            " --x-noise all --x-noise-width {}",
            m.x_noise_width
        )),
        XNoise::Wall => common.push_str(" --x-noise wall"),
    }
    if let Some(g) = m.wall_gap {
        common.push_str(&format!(" --wall-gap {g}"));
    }
    if s.window_margin != crate::observables::WALL_MARGIN {
        common.push_str(&format!(" --window-margin {}", s.window_margin));
    }
    let seg = &s.schedule;
    match s.protocol.as_str() {
        "constant" => c.push_str(&format!(
            "tap {common} --amplitude {} --taps {}",
            seg[0].amplitude.unwrap_or(1.5),
            seg[0].taps
        )),
        "quench" => c.push_str(&format!(
            "quench {common} --a1 {} --t1 {} --a2 {} --t2 {}",
            seg[0].amplitude.unwrap_or(1.5),
            seg[0].taps,
            seg[1].amplitude.unwrap_or(1.1),
            seg[1].taps
        )),
        "anneal" => {
            let amps: Vec<f64> = seg.iter().filter_map(|g| g.amplitude).collect();
            let hi = amps.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let step = if amps.len() > 1 {
                ((amps[1] - amps[0]) * 1e9).round() / 1e9
            } else {
                0.1
            };
            c.push_str(&format!(
                "anneal {common} --from-amplitude {} --to-amplitude {hi} --step {step} --taps {}",
                amps[0], seg[0].taps
            ));
        }
        _ => c.push_str(&format!("seqlimit {common} --taps {}", seg[0].taps)),
    }
    if !s.snapshot_at.is_empty() {
        let v: Vec<String> = s.snapshot_at.iter().map(u64::to_string).collect();
        c.push_str(&format!(" --snapshot-at {}", v.join(",")));
    }
    c.push_str(&format!(
        " --out {}",
        shell_quote(&root.join(&run.dir).display().to_string())
    ));
    c
}

/// What a Slurm task asks for: `#SBATCH --time` and `--mem`, as Slurm spells them.
#[derive(Clone, Debug, PartialEq)]
pub struct SlurmLimits {
    /// Wall time of one task (`[D-]HH:MM:SS`, `MM:SS` or minutes; default [`SLURM_TIME`]).
    pub time: String,
    /// Memory of one task (a number with K, M, G or T; default [`SLURM_MEM`]).
    pub mem: String,
}

/// Default wall time of one Slurm task: a 5000-tap run of 1000 grains takes minutes to an
/// hour on one core; a day leaves room for the anneal's ten thousands of taps.
pub const SLURM_TIME: &str = "24:00:00";
/// Default memory of one Slurm task: a 1000-grain run holds a few tens of MB.
pub const SLURM_MEM: &str = "2G";

impl Default for SlurmLimits {
    fn default() -> Self {
        SlurmLimits {
            time: SLURM_TIME.into(),
            mem: SLURM_MEM.into(),
        }
    }
}

impl SlurmLimits {
    /// Checks both in Slurm's spelling (errors name `--time` and `--mem`).
    pub fn validate(&self) -> Result<()> {
        let num = |x: &str| !x.is_empty() && x.chars().all(|c| c.is_ascii_digit());
        let (days, clock) = match self.time.split_once('-') {
            Some((d, rest)) => (Some(d), rest),
            None => (None, self.time.as_str()),
        };
        let parts: Vec<&str> = clock.split(':').collect();
        let time_ok = days.is_none_or(num)
            && (1..=3).contains(&parts.len())
            && parts.iter().all(|p| num(p))
            && clock != "0"
            && parts.iter().any(|p| !p.trim_start_matches('0').is_empty());
        if !time_ok {
            return Err(Error::param(
                "time",
                self.time.as_str(),
                "a Slurm time limit: minutes, MM:SS, HH:MM:SS or D-HH:MM:SS, above zero",
            ));
        }
        let digits = self.mem.trim_end_matches(['K', 'M', 'G', 'T']);
        if !(num(digits)
            && !digits.trim_start_matches('0').is_empty()
            && self.mem.len() - digits.len() <= 1)
        {
            return Err(Error::param(
                "mem",
                self.mem.as_str(),
                "a memory size above zero as Slurm writes it: a number, with K, M, G or T",
            ));
        }
        Ok(())
    }
}

/// A Slurm batch script running campaign `c` as a job array, one task per run (one core
/// each, asking for `limits`): `sbatch script.sh`. A task whose run directory already holds
/// a run (a requeued or repeated task) resumes it instead of starting again;
/// `--checkpoint-every` of the campaign bounds what a preempted task loses. `root` should be
/// absolute (`plan --slurm` makes it so), and `binary` must be on the compute nodes.
pub fn slurm_script(c: &Campaign, root: &Path, binary: &str, limits: &SlurmLimits) -> String {
    let root_q = shell_quote(&root.display().to_string());
    let mut s = format!(
        "#!/bin/bash
# Campaign '{name}': {n} runs as a Slurm job array (archtap plan --slurm).
#SBATCH --job-name=archtap-{name}
#SBATCH --array=0-{last}
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time={time}
#SBATCH --mem={mem}
#SBATCH --output=slurm-archtap-{name}-%A_%a.out
set -euo pipefail
mkdir -p {root_q}
dirs=(
",
        name = c.name,
        n = c.runs.len(),
        last = c.runs.len().saturating_sub(1),
        time = limits.time,
        mem = limits.mem,
    );
    for r in &c.runs {
        s.push_str(&format!(
            "  {}\n",
            shell_quote(&root.join(&r.dir).display().to_string())
        ));
    }
    s.push_str(")\ncommands=(\n");
    for r in &c.runs {
        s.push_str(&format!("  {}\n", shell_quote(&command(r, root, binary))));
    }
    s.push_str(&format!(
        "){}",
        r#"
k=${SLURM_ARRAY_TASK_ID:?run this script with sbatch (a job array)}
if [ -f "${dirs[$k]}/run.json" ]; then
  exec BINARY tap --resume "${dirs[$k]}"
fi
eval "exec ${commands[$k]}"
"#
        .replace("BINARY", &shell_quote(binary))
    ));
    s
}

/// An error of a run's parameters in the words of a campaign file: the library names a
/// parameter by its key (`window_margin`, and `'width'` within the valid range), which is
/// the campaign file's key, quoted. The value given is shown as it was.
fn in_campaign_words(e: &Error) -> String {
    match e {
        Error::Param {
            param,
            value,
            valid,
        } => format!("invalid '{param}' = {value}: must be {valid}"),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_campaign_error_names_the_key_not_the_flag() {
        let e = Error::param(
            "window_margin",
            9.0,
            "a number in [0, 5], less than 'width' / 2",
        );
        let m = in_campaign_words(&e);
        assert!(
            m.contains("'window_margin'") && m.contains("'width'"),
            "{m}"
        );
        assert!(!m.contains("--"), "{m}");
        let text = "name = \"x\"\n[[run]]\nname = \"q\"\nprotocol = \"quench\"\nshape = \"disk\"\na1 = 1.5\nt1 = 10\na2 = 1.1\nt2 = 0\n";
        let err = Campaign::parse(text, Path::new("q.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("'t2'") && !err.contains("--"), "{err}");
    }
}
