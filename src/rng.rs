//! Seeded random streams.
//!
//! Every random draw comes from a ChaCha8 generator keyed by (seed, stream, index), so that a
//! result never depends on the order in which threads run or on how a run was split:
//! the base uses stream [`Stream::Base`], the sequential fill [`Stream::Fill`], and tap k of a
//! run uses [`Stream::Tap`] with index k.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The generator used everywhere (its algorithm is fixed, unlike `StdRng`'s).
pub type Rng = ChaCha8Rng;

/// The independent streams of one run. The numbers are part of the reproducibility contract.
#[derive(Clone, Copy, Debug)]
#[repr(u64)]
pub enum Stream {
    /// Sizes, orientations and offsets of the base grains.
    Base = 1,
    /// Sizes, positions and orientations of the sequentially deposited grains.
    Fill = 2,
    /// The wall shake of each tap (index: the tap number).
    Tap = 3,
}

/// The generator for `(seed, stream, index)`.
pub fn stream(seed: u64, s: Stream, index: u64) -> Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(((s as u64) << 48) ^ index);
    r
}
