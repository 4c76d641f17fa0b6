//! Command-line arguments (clap types live only here) and their conversion into the
//! library's validated parameters.

use archtap::engine::DepositParams;
use archtap::error::Error;
use archtap::names;
use archtap::support::ContactRule;
use clap::parser::ValueSource;
use clap::{ArgMatches, Args, Parser, Subcommand};
use std::path::PathBuf;

/// Deposit and tap 2D granular beds of disks and regular polygons; measure packing fraction,
/// contacts and arches. Lengths are in mean grain diameters.
#[derive(Parser, Debug)]
#[command(name = "archtap", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Build the initial packing: the irregular base, then sequential deposition.
    Deposit {
        #[command(flatten)]
        bed: BedArgs,
        /// Output directory: snapshot.json and snapshot.svg are written there (one holding
        /// a snapshot is refused unless --force, one holding a run always).
        #[arg(long)]
        out: PathBuf,
        /// Replace the snapshot `--out` holds.
        #[arg(long)]
        force: bool,
    },
    /// Tap a bed T times at one amplitude (the constant protocol): expansion by A, wall
    /// shake, pseudo-dynamics (PMDM) deposition.
    #[command(alias = "constant")]
    Tap {
        #[command(flatten)]
        bed: BedArgs,
        /// Tap amplitude A > 1: every mobile grain's height is multiplied by A.
        #[arg(long, default_value_t = 1.5, allow_negative_numbers = true)]
        amplitude: f64,
        /// Number of taps (>= 1).
        #[arg(long, default_value_t = 100)]
        taps: u64,
        #[command(flatten)]
        run: RunArgs,
    },
    /// Constant tapping at each amplitude of a list, one run per amplitude in OUT/A<a>/,
    /// run in parallel (--jobs); results do not depend on the number of jobs.
    Sweep {
        #[command(flatten)]
        bed: BedArgs,
        /// Amplitudes, comma separated (each > 1).
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "1.1,1.2,1.3,1.5,1.7,2,2.5,3"
        )]
        amplitudes: Vec<f64>,
        /// Taps per amplitude.
        #[arg(long, default_value_t = 100)]
        taps: u64,
        /// Runs at once (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
        #[command(flatten)]
        run: RunArgs,
    },
    /// Annealing: from a sequential deposit, A from FROM up to TO in steps of STEP with T
    /// taps each, then back down.
    Anneal {
        #[command(flatten)]
        bed: BedArgs,
        /// First (and last) amplitude.
        #[arg(long = "from-amplitude", default_value_t = 1.1)]
        from_amplitude: f64,
        /// Highest amplitude.
        #[arg(long = "to-amplitude", default_value_t = 1.7)]
        to_amplitude: f64,
        /// Amplitude step.
        #[arg(long, default_value_t = 0.1)]
        step: f64,
        /// Taps at each amplitude.
        #[arg(long, default_value_t = 100)]
        taps: u64,
        #[command(flatten)]
        run: RunArgs,
    },
    /// A quench: T1 taps at A1, then T2 taps at A2.
    Quench {
        #[command(flatten)]
        bed: BedArgs,
        /// First amplitude.
        #[arg(long, default_value_t = 1.5)]
        a1: f64,
        /// Taps at the first amplitude.
        #[arg(long, default_value_t = 100)]
        t1: u64,
        /// Second amplitude.
        #[arg(long, default_value_t = 1.1)]
        a2: f64,
        /// Taps at the second amplitude.
        #[arg(long, default_value_t = 100)]
        t2: u64,
        #[command(flatten)]
        run: RunArgs,
    },
    /// The sequential limit: all mobile grains raised far above the pile in order of height
    /// and deposited one at a time, lowest first; repeated T times.
    Seqlimit {
        #[command(flatten)]
        bed: BedArgs,
        /// Repetitions.
        #[arg(long, default_value_t = 10)]
        taps: u64,
        #[command(flatten)]
        run: RunArgs,
    },
    /// Print one self-contained command per run of a campaign (for GNU parallel or a Slurm
    /// job array); every parameter is validated first.
    Plan {
        /// The campaign file (TOML), or a preset by name (quick, paper, paper-mk, ...).
        campaign: PathBuf,
        /// Directory the runs write into.
        #[arg(long, default_value = "runs")]
        runs: PathBuf,
        /// The archtap binary the commands call [default: the path of this one, so that the
        /// lines run without installing; give `archtap` where it is on PATH]
        #[arg(long)]
        binary: Option<String>,
        /// Print a Slurm job-array script (one task per run, resuming a run found already
        /// started, run directories made absolute) instead of one command per line.
        #[arg(long)]
        slurm: bool,
        /// Wall time of each Slurm task (`#SBATCH --time`: minutes, HH:MM:SS, D-HH:MM:SS).
        #[arg(long, default_value = archtap::campaign::SLURM_TIME, requires = "slurm")]
        time: String,
        /// Memory of each Slurm task (`#SBATCH --mem`: a number with K, M, G or T).
        #[arg(long, default_value = archtap::campaign::SLURM_MEM, requires = "slurm")]
        mem: String,
    },
    /// Run (or reuse) a campaign and render the paper's figures, each with its data as CSV,
    /// plus README.md with the table of findings. With --from, only assemble finished runs.
    Figures {
        /// Built-in campaign: quick (a minute), medium (500 grains), paper (the paper's
        /// numbers), paper-as-written (the same under the paper's wall shake alone), paper-mk
        /// (the paper's protocols under random picks, the paper's own dynamics), sides,
        /// sides-quick (how the number of sides changes arching)
        #[arg(long, default_value = "quick", conflicts_with = "campaign")]
        preset: String,
        /// A campaign file instead of a preset.
        #[arg(long)]
        campaign: Option<PathBuf>,
        /// Where the runs live (default: runs/<campaign name>).
        #[arg(long)]
        runs: Option<PathBuf>,
        /// Only assemble the finished runs found below this directory.
        #[arg(long, conflicts_with_all = ["campaign", "runs"])]
        from: Option<PathBuf>,
        /// Output directory of the figures [default: runs/<campaign name>/figures, or
        /// <--from>/figures: the committed figures/ is only written when named]
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs at once (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// Steady state at a ladder of PMDM steps (0.1 down to 0.001; the small ones run shorter):
    /// phi, arches and z with errors, ms per tap, the delta -> 0 limit and each step's error
    /// against it; writes converge.csv and converge.svg.
    Converge(ConvergeArgs),
    /// The lag law of random picks: a tapped bed raised far apart falls freely for
    /// ceil(H / delta) sweeps; the spread of the free grains' falls against
    /// sqrt(H delta (1 - 1/N)), for each step and fall height H. Writes lag.csv and lag.svg.
    Lag(LagArgs),
    /// Recompute every observable of a snapshot from its geometry and recorded supports.
    Analyze {
        /// The snapshot (snapshot.json or final.json).
        snapshot: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Draw a snapshot to SVG, optionally with its arches (segments joining mutually stable
    /// grains, arch grains tinted) and cropped.
    Render {
        /// The snapshot.
        snapshot: PathBuf,
        /// Output SVG file.
        #[arg(short = 'o', long = "out")]
        out: PathBuf,
        /// Draw the arches.
        #[arg(long)]
        arches: bool,
        /// Only this part of the die: x0,y0,x1,y1 (diameters).
        #[arg(long, value_parser = parse_crop, allow_hyphen_values = true)]
        crop: Option<(f64, f64, f64, f64)>,
    },
    /// Write a snapshot in another format: extended XYZ for OVITO and ASE.
    Export {
        /// The snapshot.
        snapshot: PathBuf,
        /// Output format.
        #[arg(long, default_value = "xyz")]
        format: String,
        /// Output file.
        #[arg(short = 'o', long = "out")]
        out: PathBuf,
    },
    /// Steady-state statistics of every column of a tap series.
    Stats {
        /// The series (series.csv of a tap run).
        series: PathBuf,
        /// Final taps averaged [default: as the run averaged them, half the taps of the
        /// series' shortest segment, at most 1000]
        #[arg(long)]
        last: Option<usize>,
        /// The segment of constant amplitude to take (from 1), for a series that holds
        /// several (a quench, an anneal); such a series is refused without it.
        #[arg(long)]
        segment: Option<usize>,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

fn parse_crop(s: &str) -> Result<(f64, f64, f64, f64), String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .map_err(|_| format!("'{p}' is not a number"))
        })
        .collect::<Result<_, _>>()?;
    match v[..] {
        [a, b, c, d] => Ok((a, b, c, d)),
        _ => Err("expected four numbers x0,y0,x1,y1".into()),
    }
}

/// The deposition engines, as the command line names them.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum EngineArg {
    /// The plain sweep.
    Reference,
    /// Free-falling grains move as a group that is not visited; same results.
    Fast,
}

/// Options shared by every run: PMDM, outputs, checkpoints.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrderArg {
    Height,
    Random,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum XNoiseArg {
    Wall,
    All,
}

/// The tap model's flags: where a tap's randomness comes from.
#[derive(Args, Debug, Clone)]
pub struct TapModelArgs {
    /// PMDM visiting order: `random` (N picks with replacement per sweep, keyed by seed, tap,
    /// sweep and pick: Manna and Khakhar's) or `height` (every grain once per sweep, lowest
    /// first: free grains fall in lockstep)
    #[arg(long = "pmdm-order", value_enum, default_value = "random")]
    pub pmdm_order: OrderArg,
    /// Horizontal noise after the expansion: `wall` (the paper's wall shake only, as
    /// written) or `all` (the wall shake, then every grain one try at U[-w, w ],
    /// kept if it overlaps nothing; with `--pmdm-order height`, the former default)
    #[arg(long = "x-noise", value_enum, default_value = "wall")]
    pub x_noise: XNoiseArg,
    /// Width factor w of `--x-noise all`, in (0, 10] [default: 0.5]
    #[arg(long = "x-noise-width", allow_negative_numbers = true)]
    pub x_noise_width: Option<f64>,
    /// Distance to a wall (diameters, in (0, 1]) at which a grain counts as touching it for
    /// the wall shake [default: the contact tolerance]
    #[arg(long = "wall-gap", allow_negative_numbers = true)]
    pub wall_gap: Option<f64>,
}

impl OrderArg {
    /// The engine's order.
    pub fn order(self) -> archtap::engine::tap::PmdmOrder {
        match self {
            OrderArg::Height => archtap::engine::tap::PmdmOrder::Height,
            OrderArg::Random => archtap::engine::tap::PmdmOrder::Random,
        }
    }
}

impl TapModelArgs {
    /// The validated tap model; a width given without `--x-noise all` is refused.
    pub fn model(&self) -> Result<archtap::engine::tap::TapModel, archtap::error::Error> {
        use archtap::engine::tap::{TapModel, X_NOISE_WIDTH, XNoise};
        let x_noise = match self.x_noise {
            XNoiseArg::Wall => XNoise::Wall,
            XNoiseArg::All => XNoise::All,
        };
        if x_noise == XNoise::Wall
            && let Some(w) = self.x_noise_width
        {
            return Err(archtap::error::Error::param(
                "--x-noise-width",
                w,
                "given only with --x-noise all (the wall shake's width is --wall-gap)",
            ));
        }
        let m = TapModel {
            pmdm_order: self.pmdm_order.order(),
            x_noise,
            x_noise_width: self.x_noise_width.unwrap_or(X_NOISE_WIDTH),
            wall_gap: self.wall_gap,
        };
        m.validate()?;
        Ok(m)
    }
}

#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// PMDM step (diameters): longest fall and roll arc of one elementary move, in [1e-6, 10].
    #[arg(long, default_value_t = archtap::engine::tap::DEFAULT_DELTA, allow_negative_numbers = true)]
    pub delta: f64,
    /// Sweep cap of one deposition (0: automatic); reaching it is an error.
    #[arg(long, default_value_t = archtap::engine::TapParams::default().max_sweeps)]
    pub max_sweeps: u64,
    /// PMDM step noise f in [0, 1): each move is at most delta (1 - f u), u uniform;
    /// 0 is the model's plain PMDM.
    #[arg(long, default_value_t = archtap::engine::TapParams::default().step_noise, allow_negative_numbers = true)]
    pub step_noise: f64,
    /// Deposition engine: reference (the plain sweep) or fast (grains falling freely
    /// together move as one group that is not visited, and only grains near a change are
    /// tested; identical results).
    #[arg(long, value_enum, default_value = "fast")]
    pub engine: EngineArg,
    #[command(flatten)]
    pub model: TapModelArgs,
    /// Distance (diameters) the inner window of `phi_inner` keeps from each wall
    #[arg(long = "window-margin", default_value_t = archtap::observables::WALL_MARGIN, allow_negative_numbers = true)]
    pub window_margin: f64,
    /// Final taps (of each amplitude) averaged in summary.json [default: half the taps of
    /// each amplitude, at most 1000].
    #[arg(long)]
    pub last: Option<usize>,
    /// Write snapshots after these taps (comma separated, counted from 1).
    #[arg(long, value_delimiter = ',')]
    pub snapshot_at: Vec<u64>,
    /// Checkpoint every K taps (0: never), so that --resume can continue a killed run.
    #[arg(long, default_value_t = 0)]
    pub checkpoint_every: u64,
    /// Start from this snapshot (snapshot.json or final.json) instead of a fresh deposit.
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Seed of the taps' random streams [default: the bed's deposit seed, --seed or the
    /// snapshot's]: replicas of one bed tapped under other streams.
    #[arg(long)]
    pub tap_seed: Option<u64>,
    /// Output directory (series.csv, summary.json, final.json, final.svg, run.json).
    #[arg(long, required_unless_present = "resume")]
    pub out: Option<PathBuf>,
    /// Continue the run in this directory from its last checkpoint (it runs as its run.json
    /// says: other run options are refused).
    #[arg(long, conflicts_with = "out")]
    pub resume: Option<PathBuf>,
    /// Replace a run already in `--out` (without it, a directory holding a run is refused
    /// with exit status 2 and left untouched; `--resume` continues it)
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
}

impl RunArgs {
    /// The run specification for `schedule`.
    pub fn spec(
        &self,
        protocol: &str,
        bed: &BedArgs,
        schedule: Vec<archtap::run::Segment>,
    ) -> Result<archtap::run::RunSpec, archtap::error::Error> {
        let last = archtap::run::default_last(&schedule);
        let last = archtap::run::clamp_last(self.last.unwrap_or(last), &schedule);
        // A run from a snapshot records the snapshot's bed (its shape and deposit
        // parameters), and the snapshot by its absolute path, so that it resumes from any
        // working directory.
        let (shape, deposit, from) = match &self.from {
            Some(path) => {
                let snap = archtap::snapshot::Snapshot::read(path)?;
                let abs = std::path::absolute(path).map_err(|e| archtap::error::Error::Io {
                    what: "cannot resolve the path of snapshot",
                    path: path.clone(),
                    source: e,
                })?;
                (snap.shape.clone(), snap.params.clone(), Some(abs))
            }
            None => (bed.shape.clone(), bed.params(), None),
        };
        Ok(archtap::run::RunSpec {
            protocol: protocol.into(),
            shape,
            deposit,
            delta: self.delta,
            max_sweeps: self.max_sweeps,
            step_noise: self.step_noise,
            engine: match self.engine {
                EngineArg::Reference => archtap::engine::tap::Engine::Reference,
                EngineArg::Fast => archtap::engine::tap::Engine::Fast,
            },
            schedule,
            from,
            last,
            tap_seed: self.tap_seed,
            snapshot_at: self.snapshot_at.clone(),
            checkpoint_every: self.checkpoint_every,
            model: self.model.model()?,
            window_margin: self.window_margin,
        })
    }

    /// Where the run lives.
    /// Refuses an `--out` that holds a run (its `run.json`, or a sweep's `A*/run.json`)
    /// unless `--force`.
    pub fn check_out(&self) -> Result<(), archtap::error::Error> {
        // A run (or a sweep's run) being written by another process is never touched,
        // --force or not.
        for dir in self.resume.iter().chain(&self.out) {
            let subs = std::fs::read_dir(dir)
                .into_iter()
                .flatten()
                .filter_map(|e| e.ok().map(|e| e.path()));
            for d in std::iter::once(dir.clone()).chain(subs) {
                if let Some(holder) = archtap::lock::holder(&d) {
                    return Err(archtap::error::Error::Locked { dir: d, holder });
                }
            }
        }
        let Some(out) = &self.out else { return Ok(()) };
        if self.force || self.resume.is_some() {
            return Ok(());
        }
        let holds = out.join(names::RUN).exists()
            || std::fs::read_dir(out).is_ok_and(|rd| {
                rd.filter_map(|e| e.ok())
                    .any(|e| e.path().join(names::RUN).exists())
            });
        if holds {
            return Err(archtap::error::Error::param(
                "--out",
                out.display(),
                "a directory holding no run (this one holds one: --resume continues it, --force replaces it)",
            ));
        }
        Ok(())
    }

    pub fn dir(&self) -> PathBuf {
        self.resume
            .clone()
            .or_else(|| self.out.clone())
            .expect("clap requires one")
    }
}

/// Options shared by every command that builds a bed.
#[derive(Args, Debug, Clone)]
pub struct BedArgs {
    /// Grain shape: a catalogue name (disk, triangle, square, pentagon, hexagon, ...),
    /// polygon:N, or a path to a shape file.
    #[arg(long, default_value = "pentagon")]
    pub shape: String,
    /// Grains in all, base included.
    #[arg(long, default_value_t = DepositParams::default().grains)]
    pub grains: usize,
    /// Target die width (diameters); the base row decides the exact width.
    #[arg(long, default_value_t = DepositParams::default().width, allow_negative_numbers = true)]
    pub width: f64,
    /// Size dispersion x: diameters uniform on [1 - x, 1 + x], 0 <= x < 1.
    #[arg(long, default_value_t = DepositParams::default().dispersion, allow_negative_numbers = true)]
    pub dispersion: f64,
    /// Base grains are raised by U[0, R] (diameters), 0 <= R <= 1.
    #[arg(long, default_value_t = DepositParams::default().base_roughness, allow_negative_numbers = true)]
    pub base_roughness: f64,
    /// Seed of every random stream.
    #[arg(long, default_value_t = DepositParams::default().seed)]
    pub seed: u64,
    /// Contact tolerance (diameters): bodies touch when their gap is at most this, in [1e-12, 1e-3].
    #[arg(long, default_value_t = DepositParams::default().contact_tol, allow_negative_numbers = true)]
    pub contact_tol: f64,
    /// Which touching bodies block a move: `travel`, those the move would overlap within one
    /// contact tolerance of travel; `cone`, every contact whose cone holds the move's
    /// direction (the model as first written; disks can stop up to 3e-5 short of a contact).
    #[arg(long, value_enum, default_value = "travel")]
    pub contact_rule: RuleArg,
}

/// `--contact-rule` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RuleArg {
    /// Blocked only when continuing the move by one tolerance would overlap (default).
    Travel,
    /// Blocked whenever the contact's cone holds the move's direction.
    Cone,
}

impl RuleArg {
    fn rule(self) -> ContactRule {
        match self {
            RuleArg::Travel => ContactRule::Travel,
            RuleArg::Cone => ContactRule::Cone,
        }
    }
}

impl BedArgs {
    /// The library's deposit parameters (validated by the library).
    pub fn params(&self) -> DepositParams {
        DepositParams {
            grains: self.grains,
            width: self.width,
            dispersion: self.dispersion,
            base_roughness: self.base_roughness,
            seed: self.seed,
            contact_tol: self.contact_tol,
            contact_rule: self.contact_rule.rule(),
        }
    }
}

/// The deposit options (argument id, flag) that a snapshot given with `--from` decides.
const BED_FLAGS: &[(&str, &str)] = &[
    ("shape", "--shape"),
    ("grains", "--grains"),
    ("width", "--width"),
    ("dispersion", "--dispersion"),
    ("base_roughness", "--base-roughness"),
    ("seed", "--seed"),
    ("contact_tol", "--contact-tol"),
    ("contact_rule", "--contact-rule"),
];

/// The options (argument id, flag) of a run that its `run.json` decides on `--resume`.
const RUN_FLAGS: &[(&str, &str)] = &[
    ("tap_seed", "--tap-seed"),
    ("delta", "--delta"),
    ("max_sweeps", "--max-sweeps"),
    ("step_noise", "--step-noise"),
    ("engine", "--engine"),
    ("pmdm_order", "--pmdm-order"),
    ("x_noise", "--x-noise"),
    ("x_noise_width", "--x-noise-width"),
    ("wall_gap", "--wall-gap"),
    ("window_margin", "--window-margin"),
    ("last", "--last"),
    ("snapshot_at", "--snapshot-at"),
    ("checkpoint_every", "--checkpoint-every"),
    ("from", "--from"),
    ("force", "--force"),
    ("amplitude", "--amplitude"),
    ("amplitudes", "--amplitudes"),
    ("taps", "--taps"),
    ("from_amplitude", "--from-amplitude"),
    ("to_amplitude", "--to-amplitude"),
    ("step", "--step"),
    ("a1", "--a1"),
    ("t1", "--t1"),
    ("a2", "--a2"),
    ("t2", "--t2"),
];

/// The campaign options of `figures`, which `figures --from` does not use.
const CAMPAIGN_FLAGS: &[(&str, &str)] = &[
    ("preset", "--preset"),
    ("campaign", "--campaign"),
    ("runs", "--runs"),
    ("jobs", "--jobs"),
];

/// Refuses flags given on the command line that the command would ignore: deposit options
/// with `--from` (the snapshot decides them), run options with `--resume` (the run's
/// `run.json` decides them), `--shape` for `converge` (which takes `--shapes`), campaign
/// options with `figures --from`. Exit status 2, like every bad input.
pub fn check_applicable(m: &ArgMatches) -> Result<(), Error> {
    let Some((cmd, sub)) = m.subcommand() else {
        return Ok(());
    };
    let known: Vec<String> = sub.ids().map(|i| i.as_str().to_string()).collect();
    let given = |id: &str| {
        known.iter().any(|k| k == id) && sub.value_source(id) == Some(ValueSource::CommandLine)
    };
    let first_given = |flags: &[(&str, &'static str)]| {
        flags.iter().find(|(id, _)| given(id)).map(|&(id, flag)| {
            let value = sub
                .get_raw(id)
                .map(|v| {
                    v.map(|x| x.to_string_lossy().into_owned())
                        .collect::<Vec<_>>()
                        .join(",")
                })
                .unwrap_or_default();
            (flag, value)
        })
    };
    let refuse = |(flag, value): (&'static str, String), valid: &str| {
        Err(Error::Param {
            param: flag,
            value,
            valid: valid.into(),
        })
    };
    if cmd == "figures" {
        if given("from")
            && let Some(f) = first_given(CAMPAIGN_FLAGS)
        {
            return refuse(
                f,
                "absent with --from (figures --from draws the finished runs found there and runs nothing)",
            );
        }
        return Ok(());
    }
    if given("resume")
        && let Some(f) = first_given(BED_FLAGS).or_else(|| first_given(RUN_FLAGS))
    {
        return refuse(
            f,
            "absent with --resume (the run continues as its run.json says; start a new run to change it)",
        );
    }
    if given("from")
        && let Some(f) = first_given(BED_FLAGS)
    {
        return refuse(
            f,
            "absent with --from (the snapshot decides the grains: shape, number, die, dispersion, base, seed, tolerance)",
        );
    }
    if cmd == "lag"
        && given("from")
        && let Some(f) = first_given(&[
            ("taps", "--taps"),
            ("amplitude", "--amplitude"),
            ("delta", "--delta"),
        ])
    {
        return refuse(
            f,
            "absent with --from (they prepare a fresh deposit; the snapshot is measured as it is)",
        );
    }
    if cmd == "converge"
        && let Some(f) = first_given(&BED_FLAGS[..1])
    {
        return refuse(
            f,
            "absent for converge, which takes --shapes (a comma-separated list)",
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn cli_is_well_formed() {
        Cli::command().debug_assert();
    }
}

/// The options of `archtap converge`.
#[derive(Debug, Args)]
pub struct ConvergeArgs {
    #[command(flatten)]
    pub bed: BedArgs,
    /// Shapes, comma separated.
    #[arg(
        long = "shapes",
        value_delimiter = ',',
        default_value = "disk,pentagon"
    )]
    pub shapes: Vec<String>,
    /// Tap amplitude.
    #[arg(long, default_value_t = 1.5)]
    pub amplitude: f64,
    /// Taps at delta >= 0.01 (a smaller step runs taps sqrt(delta / 0.01), at least 4).
    #[arg(long, default_value_t = 100)]
    pub taps: u64,
    /// Steps to run, comma separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.1,0.05,0.02,0.01,0.005,0.002,0.001"
    )]
    pub deltas: Vec<f64>,
    /// Independent runs per step, seeds --seed, --seed + 1, ...; with 2 or more the
    /// errors are the seed-to-seed standard errors (a single run's error ignores the
    /// variation between beds).
    #[arg(long, default_value_t = 1)]
    pub seeds: u64,
    /// Output directory.
    #[arg(long, default_value = "runs/converge")]
    pub out: PathBuf,
    /// PMDM orders to run each ladder under, comma separated (`height`, `random`); each
    /// then gets its own curve and the time per tap against delta of both [default: the
    /// one of --pmdm-order]
    #[arg(long, value_delimiter = ',', value_enum)]
    pub orders: Vec<OrderArg>,
    #[command(flatten)]
    pub model: TapModelArgs,
}

/// The options of `archtap lag`.
#[derive(Debug, Args)]
pub struct LagArgs {
    #[command(flatten)]
    pub bed: BedArgs,
    /// Start from this snapshot (a tapped bed) instead of a fresh deposit tapped --taps
    /// times.
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Taps of the fresh deposit before the measurement (random picks, wall shake).
    #[arg(long, default_value_t = 10)]
    pub taps: u64,
    /// Their amplitude.
    #[arg(long, default_value_t = 1.5)]
    pub amplitude: f64,
    /// Their PMDM step (diameters).
    #[arg(long, default_value_t = 0.02)]
    pub delta: f64,
    /// The bed is raised by y <- expand y, far enough that its grains fall freely.
    #[arg(long, default_value_t = 20.0)]
    pub expand: f64,
    /// Steps measured, comma separated (diameters).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.005,0.01,0.02,0.04,0.08"
    )]
    pub deltas: Vec<f64>,
    /// Mean fall heights H measured, comma separated (diameters, in (0, 100]).
    #[arg(long, value_delimiter = ',', default_value = "0.5,1,2,4")]
    pub heights: Vec<f64>,
    /// Output directory.
    #[arg(long, default_value = "runs/lag")]
    pub out: PathBuf,
}
