//! Deterministic pseudo-random numbers for the unit tests: Marsaglia's xorshift generators
//! ("Xorshift RNGs", 2003; the 32-bit triple 13, 17, 5 and the 64-bit triple 13, 7, 17) and the
//! 32-bit linear congruential generator of Numerical Recipes (1664525, 1013904223). Each
//! `next` returns the new state; tests take the bits they need from it.

macro_rules! xorshift {
    ($name:ident, $bits:ty, $a:literal, $b:literal, $c:literal, $doc:literal) => {
        #[doc = $doc]
        pub struct $name(pub $bits);

        impl $name {
            /// The next state.
            pub fn next(&mut self) -> $bits {
                let mut s = self.0;
                s ^= s << $a;
                s ^= s >> $b;
                s ^= s << $c;
                self.0 = s;
                s
            }
        }
    };
}

xorshift!(XorShift32, u32, 13, 17, 5, "Xorshift on 32 bits; the state must not be 0.");
xorshift!(XorShift64, u64, 13, 7, 17, "Xorshift on 64 bits; the state must not be 0.");

/// The 32-bit LCG (any state); its high bits are the random ones.
pub struct Lcg32(pub u32);

impl Lcg32 {
    /// The next state.
    pub fn next(&mut self) -> u32 {
        self.0 = self.0.wrapping_mul(1664525).wrapping_add(1013904223);
        self.0
    }
}
