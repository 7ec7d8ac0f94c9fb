//! Run seeds: one base seed and a run's identity mixed into a seed of its
//! own with SplitMix64, so that neighbouring runs (k, k + 1) and
//! neighbouring base seeds get unrelated random streams.
//!
//! The callers (the demonstration job, the evaluation cases) combine
//! [`splitmix64`] in their own way, with their own salt, so that their
//! runs never share a seed; the combinations are pinned by their report
//! files, so changing one changes every recorded start.

/// One SplitMix64 output for the state `z` (Steele, Lea & Flood 2014, the
/// finaliser of `java.util.SplittableRandom`): a bijection of `u64` whose
/// every output bit depends on every input bit.
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_reference_splitmix64_stream() {
        // The first outputs of the reference generator seeded with 0
        // (state advanced by the golden gamma before each output).
        assert_eq!(splitmix64(0), 0xE220_A839_7B1D_CDAF);
        assert_eq!(splitmix64(0x9E37_79B9_7F4A_7C15), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn neighbouring_inputs_give_unrelated_outputs() {
        let (a, b) = (splitmix64(1), splitmix64(2));
        assert!((a ^ b).count_ones() > 16, "{a:x} {b:x}");
    }
}
