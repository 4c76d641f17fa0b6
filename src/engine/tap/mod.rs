//! Stages c and d: a tap (expansion, wall shake) and the pseudo-dynamics deposition (PMDM).
//!
//! After Manna & Khakhar (Phys. Rev. E 58, R5241, 1998) as used for disks by Pugnaloni,
//! Valluzzi & Valluzzi (Phys. Rev. E 73, 051302, 2006) and for pentagons by Vidales,
//! Pugnaloni & Ippolito (arXiv:0710.1612).
//!
//! Files, one per stage: `params.rs` the parameters and what a tap did; `agitate.rs` stage c
//! (expansion, wall shake, noise); `sweep.rs` stage d, the plain PMDM driver. [`tap`] runs
//! them in order.

mod agitate;
mod params;
mod sweep;

pub use agitate::{expand, shake, x_noise_all};
pub use params::*;
pub use sweep::{Picks, StepNoise, pmdm, pmdm_ordered, pmdm_with};

use crate::bed::Bed;
pub use crate::engine::event::Workspace;
use crate::error::Result;
use crate::grain::Grain;

/// One whole tap: expansion with lifts, wall shake, the all-grain noise if asked for, PMDM
/// deposition in the model's order. `tap` numbers the tap (from 1) and keys its random
/// stream. Allocates the fast engine's buffers for this tap alone: a caller tapping many
/// times keeps a [`Workspace`] and calls [`tap_in`], with the same results.
pub fn tap<G: Grain>(bed: &mut Bed<G>, p: &TapParams, seed: u64, tap: u64) -> Result<TapStats> {
    tap_in(bed, p, seed, tap, &mut Workspace::new())
}

/// [`tap`] with the caller's buffers `ws` (results do not depend on what they held).
pub fn tap_in<G: Grain>(
    bed: &mut Bed<G>,
    p: &TapParams,
    seed: u64,
    tap: u64,
    ws: &mut Workspace,
) -> Result<TapStats> {
    let m = &p.model;
    let lifts = expand(bed, p.amplitude);
    let (shake_accepted, shake_tried) = shake(bed, p.amplitude, m.wall_gap, seed, tap);
    let noise_accepted = match m.x_noise {
        XNoise::Wall => 0,
        XNoise::All => x_noise_all(bed, p.amplitude, m.x_noise_width, seed, tap),
    };
    let noise = StepNoise {
        fraction: p.step_noise,
        seed,
        tap,
    };
    let picks = match m.pmdm_order {
        PmdmOrder::Height => None,
        PmdmOrder::Random => Some(Picks { seed, tap }),
    };
    let (sweeps, moves) =
        pmdm_ordered(bed, p.delta, p.max_sweeps, Some(noise), p.engine, picks, ws)?;
    Ok(TapStats {
        lifts,
        shake_accepted,
        shake_tried,
        noise_accepted,
        sweeps,
        moves,
    })
}
