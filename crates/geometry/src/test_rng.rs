//! A small deterministic generator for the unit tests (xorshift64: fast, reproducible, and
//! plenty for sampling test inputs).

/// The generator's state.
pub(crate) struct Rng(u64);

impl Rng {
    /// A generator from `seed` (any value; zero is nudged off the fixed point).
    pub(crate) fn new(seed: u64) -> Rng {
        Rng(seed | 1)
    }

    /// The next 64 random bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// Uniform in [0, 1), on a 2⁻²⁴ lattice.
    pub(crate) fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
}
