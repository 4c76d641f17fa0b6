//! Command-line arguments (clap types live only here) and their conversion into the
//! library's validated parameters.

use archtap::engine::DepositParams;
use clap::{Args, Parser, Subcommand};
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
        /// Output directory: snapshot.json and snapshot.svg are written there.
        #[arg(long)]
        out: PathBuf,
    },
    /// Tap a bed: expansion by A, wall shake, pseudo-dynamics (PMDM) deposition, T times.
    Tap {
        #[command(flatten)]
        bed: BedArgs,
        #[command(flatten)]
        tap: TapArgs,
        /// Start from this snapshot (snapshot.json or final.json) instead of a fresh deposit.
        #[arg(long)]
        from: Option<PathBuf>,
        /// Final taps averaged in summary.json.
        #[arg(long, default_value_t = 1000)]
        last: usize,
        /// Output directory: series.csv, summary.json, final.json and final.svg.
        #[arg(long)]
        out: PathBuf,
    },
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
        /// Final taps averaged.
        #[arg(long, default_value_t = 1000)]
        last: usize,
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

/// Options of tapping.
#[derive(Args, Debug, Clone)]
pub struct TapArgs {
    /// Tap amplitude A > 1: every mobile grain's height is multiplied by A.
    #[arg(long, default_value_t = 1.5, allow_negative_numbers = true)]
    pub amplitude: f64,
    /// Number of taps (>= 1).
    #[arg(long, default_value_t = 100)]
    pub taps: u64,
    /// PMDM step (diameters): longest fall and roll arc of one elementary move, > 0.
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    pub delta: f64,
    /// Sweep cap of one deposition (0: automatic); reaching it is an error.
    #[arg(long, default_value_t = 0)]
    pub max_sweeps: u64,
}

impl TapArgs {
    /// The library's tap parameters.
    pub fn params(&self) -> archtap::engine::TapParams {
        archtap::engine::TapParams {
            amplitude: self.amplitude,
            delta: self.delta,
            max_sweeps: self.max_sweeps,
        }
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
    #[arg(long, default_value_t = 1000)]
    pub grains: usize,
    /// Target die width (diameters); the base row decides the exact width.
    #[arg(long, default_value_t = 40.0, allow_negative_numbers = true)]
    pub width: f64,
    /// Size dispersion x: diameters uniform on [1 - x, 1 + x], 0 <= x < 1.
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
    pub dispersion: f64,
    /// Base grains are raised by U[0, R] (diameters), 0 <= R <= 1.
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub base_roughness: f64,
    /// Seed of every random stream.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Contact tolerance (diameters): bodies touch when their gap is at most this.
    #[arg(long, default_value_t = 1e-9, allow_negative_numbers = true)]
    pub contact_tol: f64,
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
        }
    }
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
