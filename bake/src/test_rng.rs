//! Deterministic pseudo-random numbers for the unit tests: Marsaglia's xorshift generators
//! ("Xorshift RNGs", 2003; the 32-bit triple 13, 17, 5 and the 64-bit triple 13, 7, 17) and the
//! 32-bit linear congruential generator of Numerical Recipes (1664525, 1013904223). Each
//! `next` returns the new state; tests take the bits they need from it.

/// Xorshift on 32 bits; the state must not be 0.
pub struct XorShift32(pub u32);

impl XorShift32 {
    /// The next state.
    pub fn next(&mut self) -> u32 {
        let mut s = self.0;
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        self.0 = s;
        s
    }
}

/// Xorshift on 64 bits; the state must not be 0.
pub struct XorShift64(pub u64);

impl XorShift64 {
    /// The next state.
    pub fn next(&mut self) -> u64 {
        let mut s = self.0;
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        self.0 = s;
        s
    }
}

/// The 32-bit LCG (any state); its high bits are the random ones.
pub struct Lcg32(pub u32);

impl Lcg32 {
    /// The next state.
    pub fn next(&mut self) -> u32 {
        self.0 = self.0.wrapping_mul(1664525).wrapping_add(1013904223);
        self.0
    }
}
