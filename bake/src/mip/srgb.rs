//! Fast sRGB transfer functions for the mip chain's float working images.
//!
//! - [`decode`]: sRGB-encoded value → linear light. Values that are exactly an 8-bit code
//!   (`k / 255`, how 8-bit images are read) come from a 256-entry table filled by
//!   [`srgb_to_linear`] itself, so they are bit-identical to it; any other value goes through it.
//! - [`encode`]: linear light in `[0, 1]` → sRGB-encoded value, the piecewise sRGB curve (IEC
//!   61966-2-1: `12.92·v` up to 0.0031308, `1.055·v^(1/2.4) − 0.055` above). The power segment is
//!   a piecewise quadratic indexed by the top bits of the float (its exponent and 7 mantissa
//!   bits: 128 pieces per octave, 13 KB of coefficients), evaluated in a fixed order of plain
//!   multiplies and adds, so the result is the same on every machine. Its error against the
//!   exact curve is below 1.2e-7 (measured in the tests: under half a step of a 16-bit code
//!   (7.6e-6) by far), against ~25 ns for a `powf`.
//!
//! Cost: a table load (decode) or three loads and five float operations (encode) per value.

use crate::image::srgb_to_linear;
use std::sync::OnceLock;

/// The linear value of every 8-bit code, as [`srgb_to_linear`] computes it.
fn decode_table() -> &'static ([f32; 256], [f32; 256]) {
    static T: OnceLock<([f32; 256], [f32; 256])> = OnceLock::new();
    T.get_or_init(|| {
        let codes = std::array::from_fn(|k| k as f32 / 255.0);
        let linear = std::array::from_fn(|k| srgb_to_linear(k as f32 / 255.0));
        (codes, linear)
    })
}

/// The value of every 8-bit code (`k / 255`, as the image readers compute it) and its linear
/// light ([`srgb_to_linear`] of it): what [`Decoder::decode`] returns for those values.
pub(crate) fn code_tables() -> &'static ([f32; 256], [f32; 256]) {
    decode_table()
}

/// A decoder holding its table (fetch once per image, then call [`Decoder::decode`]).
#[derive(Clone, Copy)]
pub struct Decoder {
    table: &'static ([f32; 256], [f32; 256]),
}

impl Decoder {
    /// The decoder (its table is built on first use).
    pub fn new() -> Self {
        Decoder { table: decode_table() }
    }

    /// sRGB-encoded `v` to linear light; negative values decode as 0.
    #[inline]
    pub fn decode(&self, v: f32) -> f32 {
        // A guess of the code; wrong guesses (not an 8-bit value) fail the exact check below.
        let k = ((v * 255.0 + 0.5) as i32).clamp(0, 255) as usize;
        if self.table.0[k].to_bits() == v.to_bits() {
            self.table.1[k]
        } else {
            srgb_to_linear(v.max(0.0))
        }
    }
}

impl Decoder {
    /// Three values at once when all are 8-bit codes (one test for the three), else `None`.
    #[inline(always)]
    pub fn decode3_codes(&self, v: [f32; 3]) -> Option<[f32; 3]> {
        let k = v.map(|v| ((v * 255.0 + 0.5) as i32).clamp(0, 255) as usize);
        let (codes, linear) = self.table;
        let exact = (codes[k[0]].to_bits() == v[0].to_bits())
            & (codes[k[1]].to_bits() == v[1].to_bits())
            & (codes[k[2]].to_bits() == v[2].to_bits());
        exact.then(|| k.map(|k| linear[k]))
    }
}

impl Default for Decoder {
    fn default() -> Self {
        Self::new()
    }
}

/// sRGB-encoded `v` to linear light (see [`Decoder`]).
pub fn decode(v: f32) -> f32 {
    Decoder::new().decode(v)
}

/// Mantissa bits dropped to index a piece: 23 − 7, so 128 pieces per octave.
const SHIFT: u32 = 16;
/// The first piece: the one holding the linear/power break point 0.0031308.
const BREAK: f32 = 0.0031308;

struct EncodeTable {
    /// `BREAK.to_bits() >> SHIFT`, the index of the first piece.
    base: u32,
    /// Per piece: value at the piece start, then linear and quadratic coefficients in `x − start`.
    coef: Vec<[f32; 3]>,
}

fn power_segment(x: f64) -> f64 {
    1.055 * x.powf(1.0 / 2.4) - 0.055
}

fn encode_table() -> &'static EncodeTable {
    static T: OnceLock<EncodeTable> = OnceLock::new();
    T.get_or_init(|| {
        let base = BREAK.to_bits() >> SHIFT;
        let last = 1f32.to_bits() >> SHIFT;
        let coef = (base..=last)
            .map(|piece| {
                let x0 = f32::from_bits(piece << SHIFT) as f64;
                let x1 = f32::from_bits((piece + 1) << SHIFT) as f64;
                let h = x1 - x0;
                // The quadratic through the piece's start, middle and end.
                let (f0, fm, f1) = (power_segment(x0), power_segment(x0 + 0.5 * h), power_segment(x1));
                let c2 = 2.0 * (f1 - 2.0 * fm + f0) / (h * h);
                let c1 = (f1 - f0) / h - c2 * h;
                [f0 as f32, c1 as f32, c2 as f32]
            })
            .collect();
        EncodeTable { base, coef }
    })
}

/// An encoder holding its table (fetch once per image, then call [`Encoder::encode`]).
#[derive(Clone, Copy)]
pub struct Encoder {
    table: &'static EncodeTable,
}

impl Encoder {
    /// The encoder (its table is built on first use).
    pub fn new() -> Self {
        Encoder { table: encode_table() }
    }

    /// Linear `v` to sRGB-encoded, `v` clamped to `[0, 1]` first (NaN gives 0).
    #[inline]
    pub fn encode(&self, v: f32) -> f32 {
        // max/min rather than clamp: NaN must become 0 (clamp keeps it, and NaN has no piece).
        #[allow(clippy::manual_clamp)]
        let v = v.max(0.0).min(1.0);
        if v <= BREAK {
            return v * 12.92;
        }
        let piece = v.to_bits() >> SHIFT;
        let [c0, c1, c2] = self.table.coef[(piece - self.table.base) as usize];
        // Exact: `v` and the piece start share their exponent and top mantissa bits.
        let d = v - f32::from_bits(piece << SHIFT);
        c0 + d * (c1 + d * c2)
    }
}

impl Default for Encoder {
    fn default() -> Self {
        Self::new()
    }
}

/// Linear `v` to sRGB-encoded (see [`Encoder`]).
pub fn encode(v: f32) -> f32 {
    Encoder::new().encode(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::linear_to_srgb;

    fn exact(v: f64) -> f64 {
        if v <= BREAK as f64 {
            v * 12.92
        } else {
            power_segment(v)
        }
    }

    #[test]
    fn encode_is_within_1_2e_7_of_the_exact_curve() {
        let enc = Encoder::new();
        let mut worst = 0f64;
        // Every 64th float in [0, 1] (about 16 million values), plus the ends.
        let top = 1f32.to_bits();
        for bits in (0..=top).step_by(64).chain([top, BREAK.to_bits(), BREAK.to_bits() + 1]) {
            let v = f32::from_bits(bits);
            let e = (enc.encode(v) as f64 - exact(v as f64)).abs();
            worst = worst.max(e);
        }
        assert!(worst < 1.2e-7, "worst error {worst}");
        assert_eq!(enc.encode(1.0), 1.0);
        assert_eq!(enc.encode(0.0), 0.0);
        assert_eq!(enc.encode(-3.0), 0.0);
        assert_eq!(enc.encode(7.0), 1.0);
        assert_eq!(enc.encode(f32::NAN), 0.0);
    }

    #[test]
    fn encode_agrees_with_the_powf_reference() {
        for i in 0..=10_000 {
            let v = i as f32 / 10_000.0;
            let (a, b) = (encode(v), linear_to_srgb(v));
            assert!((a - b).abs() < 3e-7, "{v}: {a} vs {b}");
            // And through 16-bit quantisation they agree except at exact ties.
            assert!(((a * 65535.0).round() - (b * 65535.0).round()).abs() <= 1.0);
        }
    }

    #[test]
    fn decode_is_bit_identical_to_srgb_to_linear() {
        let dec = Decoder::new();
        for k in 0..=255u32 {
            let v = k as f32 / 255.0;
            assert_eq!(dec.decode(v).to_bits(), srgb_to_linear(v).to_bits(), "code {k}");
        }
        for v in [0.5f32, 0.123_456, 1e-6, 0.999_9, 65535.0 / 65535.0, 1234.0 / 65535.0] {
            assert_eq!(dec.decode(v).to_bits(), srgb_to_linear(v).to_bits(), "{v}");
        }
        assert_eq!(dec.decode(-0.5), 0.0);
    }
}
