//! Per-task seeds derived from (master seed, stream, index), so parallel runs are reproducible.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// One round of the SplitMix64 output function: a bijective, well-mixing map of 64-bit words.
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A stable 64-bit hash of a stream name (FNV-1a), so seeds do not depend on `std`'s hasher.
fn name_hash(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01B3)
    })
}

/// The seed of task `index` of the named stream under `master`.
///
/// The result depends only on its three arguments — never on which thread runs the task or in
/// which order tasks finish — which is what makes the harness's output byte-identical for a
/// given master seed whatever the thread count.
///
/// ```
/// use kinedec_experiments::seeds::derive_seed;
/// assert_eq!(derive_seed(7, "E1/test", 0), derive_seed(7, "E1/test", 0));
/// assert_ne!(derive_seed(7, "E1/test", 0), derive_seed(7, "E1/test", 1));
/// assert_ne!(derive_seed(7, "E1/test", 0), derive_seed(8, "E1/test", 0));
/// ```
pub fn derive_seed(master: u64, stream: &str, index: u64) -> u64 {
    splitmix64(splitmix64(master ^ name_hash(stream)).wrapping_add(splitmix64(index)))
}

/// The project's portable generator seeded for task `index` of the named stream.
pub fn task_rng(master: u64, stream: &str, index: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(derive_seed(master, stream, index))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_and_indices_give_distinct_seeds() {
        let mut seen = std::collections::BTreeSet::new();
        for stream in ["E1/test", "E3/seed", "E5/validation"] {
            for i in 0..100 {
                assert!(
                    seen.insert(derive_seed(1, stream, i)),
                    "{stream} {i} collides"
                );
            }
        }
    }

    #[test]
    fn seeds_are_pinned() {
        // Pinned so that a change of the derivation (which would change every published
        // number) is a deliberate act.
        assert_eq!(derive_seed(2026, "E1/test", 0), 12_341_384_661_911_582_054);
    }
}
