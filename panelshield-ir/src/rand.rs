//! Seeded, reproducible streams for generation and simulation (mutation
//! suites, simulated planners and devices, randomized searches): the same
//! seed gives the same numbers on every platform. Not for anything that
//! needs unpredictability.

/// SplitMix64 (Steele, Lea and Flood, 2014): a tiny, well-mixed 64-bit
/// generator.
///
/// ```
/// use panelshield_ir::rand::SplitMix64;
///
/// // Vigna's reference value for seed 0.
/// assert_eq!(SplitMix64::new(0).next_u64(), 0xe220_a839_7b1d_cdaf);
/// let mut g = SplitMix64::new(7);
/// let x = g.next_f64();
/// assert!((0.0..1.0).contains(&x));
/// assert!(g.below(10) < 10);
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> SplitMix64 {
        SplitMix64 { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// A uniform number in `[0, 1)` (53 random bits).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// `true` with probability `p` (clamped to `[0, 1]`); always draws.
    pub fn chance(&mut self, p: f64) -> bool {
        self.next_f64() < p.clamp(0.0, 1.0)
    }

    /// A uniform index below `n` from [`SplitMix64::next_f64`] (`0` when
    /// `n == 0`; always draws when `n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            return 0;
        }
        (self.next_f64() * n as f64) as usize % n
    }

    /// An index below `n` as the next 64 bits modulo `n` (`n == 0` counts
    /// as 1): the twins' and samplers' historical form, kept so their
    /// seeded streams stay what they were.
    pub fn below_mod(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}

/// FNV-1a, 64 bits, of `bytes`: a stable fingerprint (spec hashes, stream
/// seeds). [`crate::Fnv`] is the same function as a `Hasher`.
///
/// ```
/// assert_eq!(panelshield_ir::rand::fnv1a(b""), 0xcbf2_9ce4_8422_2325);
/// assert_eq!(panelshield_ir::rand::fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
/// ```
pub fn fnv1a(bytes: &[u8]) -> u64 {
    use std::hash::Hasher;
    let mut h = crate::Fnv::default();
    h.write(bytes);
    h.finish()
}
