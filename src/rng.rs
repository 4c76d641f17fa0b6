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
    /// The random step lengths of the PMDM (keyed by tap, sweep and grain).
    Step = 4,
    /// The random picks of the random-order PMDM (keyed by tap, sweep and pick).
    Pick = 5,
    /// The all-grain horizontal noise of each tap (index: the tap number).
    XNoise = 6,
}

/// The generator for `(seed, stream, index)`.
pub fn stream(seed: u64, s: Stream, index: u64) -> Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(((s as u64) << 48) ^ index);
    r
}

/// A uniform number in [0, 1) keyed by `(seed, stream, a, b, c)` (SplitMix64 over the key):
/// draws that do not depend on which other draws were made, for per-grain noise in sweeps.
pub fn keyed_uniform(seed: u64, s: Stream, a: u64, b: u64, c: u64) -> f64 {
    keyed_uniform_after(keyed_prefix(seed, s, a, b), c)
}

/// The part of [`keyed_uniform`]'s key hash that `(seed, stream, a, b)` decide, shared by
/// the draws that differ only in `c` (the picks of one sweep).
pub fn keyed_prefix(seed: u64, s: Stream, a: u64, b: u64) -> u64 {
    let mut x = seed;
    for k in [s as u64, a, b] {
        x = splitmix(x ^ splitmix(k));
    }
    x
}

/// [`keyed_uniform`] from its [`keyed_prefix`]: the same number.
#[inline]
pub fn keyed_uniform_after(prefix: u64, c: u64) -> f64 {
    let x = splitmix(prefix ^ splitmix(c));
    (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The keyed draws from a shared prefix are the draws of the key hashed whole, as
    /// first defined (the picks of every committed random-order run depend on it).
    #[test]
    fn prefixed_draws_equal_the_whole_key_hash() {
        let whole = |seed: u64, s: Stream, a: u64, b: u64, c: u64| {
            let mut x = seed;
            for k in [s as u64, a, b, c] {
                x = splitmix(x ^ splitmix(k));
            }
            (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
        };
        for seed in [0, 1, 7, u64::MAX] {
            for (a, b) in [(0, 0), (1, 1), (3, 1234), (u64::MAX, 9)] {
                let key = keyed_prefix(seed, Stream::Pick, a, b);
                for c in [0, 1, 2, 999, u64::MAX] {
                    let want = whole(seed, Stream::Pick, a, b, c);
                    assert_eq!(keyed_uniform_after(key, c).to_bits(), want.to_bits());
                    assert_eq!(
                        keyed_uniform(seed, Stream::Pick, a, b, c).to_bits(),
                        want.to_bits()
                    );
                }
            }
        }
    }
}
