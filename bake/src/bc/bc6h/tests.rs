use super::encode::testing::{as_int, encode_with_error, target};
use super::*;
use crate::bc::Quality;

/// splitmix64: the test's random blocks, the same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn block(&mut self) -> [u8; 16] {
        let mut b = [0u8; 16];
        b[..8].copy_from_slice(&self.next().to_le_bytes());
        b[8..].copy_from_slice(&self.next().to_le_bytes());
        b
    }
}

fn bcdec(block: &[u8; 16], signed: bool) -> [[u16; 3]; 16] {
    let mut out = [0u16; 48];
    bcdec_rs::bc6h_half(block, &mut out, 12, signed);
    std::array::from_fn(|t| [out[3 * t], out[3 * t + 1], out[3 * t + 2]])
}

/// 10^6 random blocks (500,000 per format; random mode bits, so all 14 modes and the four
/// reserved codes occur) decode to the same half bits as bcdec_rs. The test profile builds
/// with opt-level 2 (workspace Cargo.toml), so the full count runs in the normal suite.
#[test]
fn decoder_matches_bcdec_rs_on_a_million_random_blocks() {
    let mut rng = Rng(0x6BC6);
    let mut modes = [0u32; 15];
    for k in 0..1_000_000u32 {
        let signed = k % 2 == 1;
        let block = rng.block();
        let bits = u128::from_le_bytes(block);
        modes[mode_of(bits).unwrap_or(14)] += 1;
        assert_eq!(decode_block(&block, signed), bcdec(&block, signed), "block {block:02x?} signed {signed}");
    }
    assert!(modes.iter().all(|&n| n > 10_000), "every mode and the reserved codes are drawn: {modes:?}");
}

/// Compressonator issue 143: texel 0 of this mode-11 (10.10) block has red 0x0CA5 (the
/// issue's hand decode by the specification; Compressonator's CPU decoder gave 0x0CA4).
#[test]
fn compressonator_143_block_decodes_to_0x0ca5() {
    let block = [0x23, 0x0F, 0, 0, 0, 0, 0, 0, 0x04, 0, 0, 0, 0, 0, 0, 0];
    assert_eq!(decode_block(&block, false)[0], [0x0CA5, 0, 0]);
}

#[test]
fn reserved_modes_decode_to_zero() {
    for code in [0b10011u8, 0b10111, 0b11011, 0b11111] {
        let mut block = [0xFFu8; 16];
        block[0] = 0xE0 | code;
        assert_eq!(decode_block(&block, false), [[0; 3]; 16]);
        assert_eq!(decode_block(&block, true), [[0; 3]; 16]);
    }
}

/// Squared error of `block`'s decode against the encoder's integers for `texels`.
fn decoded_error(block: &[u8; 16], texels: &[[u16; 3]; 16], signed: bool) -> u64 {
    let want = target(texels, signed);
    let got = decode_block(block, signed);
    (0..16)
        .flat_map(|t| (0..3).map(move |c| (t, c)))
        .map(|(t, c)| {
            let d = (as_int(got[t][c], signed) - want[t][c]) as i64;
            (d * d) as u64
        })
        .sum()
}

/// Every non-negative finite half as a constant block decodes to itself (UF16), and so does
/// every finite half but -0 in SF16 (-0 decodes to +0, the format has no -0 output).
#[test]
fn constant_blocks_of_every_half_are_exact() {
    for h in 0..=HALF_MAX_BITS {
        let texels = [[h; 3]; 16];
        let block = encode_block(&texels, false, Quality::Fast);
        assert_eq!(decode_block(&block, false), texels, "UF16 {h:#06x}");
        for s in [h, h | 0x8000] {
            if s == 0x8000 {
                continue;
            }
            let texels = [[s; 3]; 16];
            let block = encode_block(&texels, true, Quality::Fast);
            assert_eq!(decode_block(&block, true), texels, "SF16 {s:#06x}");
        }
    }
    // Distinct channels too, at every quality.
    for q in [Quality::Fast, Quality::Normal, Quality::Best] {
        let texels = [[0x3C00, 0x1234, 0x7BFF]; 16];
        assert_eq!(decode_block(&encode_block(&texels, false, q), false), texels);
        let texels = [[0xBC00, 0x1234, 0xFBFF]; 16];
        assert_eq!(decode_block(&encode_block(&texels, true, q), true), texels);
    }
}

const HALF_MAX_BITS: u16 = 0x7BFF;

/// Blocks of two distinct half values round-trip exactly where the format holds both: values
/// a few steps apart (the 16-bit mode's 4-bit delta reaches them) and values on the 10-bit
/// mode's grid (31c + 15 unsigned, ±(62c + 31) signed), which is how far apart two exact values
/// can be.
#[test]
fn two_value_blocks_round_trip() {
    let mut rng = Rng(2);
    for k in 0..3000 {
        let signed = k % 2 == 1;
        let (a, b) = if k % 4 < 2 {
            let a = (rng.next() % (HALF_MAX_BITS as u64 - 4)) as u16;
            (a, a + 1 + (rng.next() % 3) as u16)
        } else if !signed {
            // Unsigned 10-bit endpoints unquantize to 64c + 32 and finish to 31c + 15.
            let grid = |r: u64| (31 * (1 + r % 1021) + 15) as u16;
            (grid(rng.next()), grid(rng.next()))
        } else {
            // Signed ones to 62c + 31, of either sign.
            let grid = |r: u64| (62 * (1 + r % 509) + 31) as u16 | if r & 1 << 40 != 0 { 0x8000 } else { 0 };
            (grid(rng.next()), grid(rng.next()))
        };
        if a == b {
            continue;
        }
        let pattern = rng.next() as u16;
        let texels: [[u16; 3]; 16] = std::array::from_fn(|t| [if pattern >> t & 1 == 1 { b } else { a }; 3]);
        for q in [Quality::Fast, Quality::Normal, Quality::Best] {
            let block = encode_block(&texels, signed, q);
            assert_eq!(decode_block(&block, signed), texels, "{a:#06x} {b:#06x} {pattern:#06x} {q:?}");
        }
    }
}

/// The encoder's own error accounting is the decoded block's error, on random blocks of every
/// kind (so every packed block is valid: deltas in range, anchors below the top index bit),
/// and a higher quality is never worse in total.
#[test]
fn encoder_error_matches_the_decode_and_grows_with_effort() {
    let mut rng = Rng(3);
    for signed in [false, true] {
        let mut totals = [0u64; 3];
        for k in 0..400 {
            let texels: [[u16; 3]; 16] = match k % 4 {
                // Arbitrary halves (including NaN and infinity bits).
                0 => std::array::from_fn(|_| std::array::from_fn(|_| rng.next() as u16)),
                // A smooth gradient between two colours.
                1 => {
                    let a: [f32; 3] = std::array::from_fn(|_| (rng.next() % 1000) as f32 / 100.0);
                    let b: [f32; 3] = std::array::from_fn(|_| (rng.next() % 1000) as f32 / 100.0);
                    std::array::from_fn(|t| {
                        let f = t as f32 / 15.0;
                        std::array::from_fn(|c| half::f16::from_f32(a[c] + (b[c] - a[c]) * f).to_bits())
                    })
                }
                // Two regions of noise around two colours, in a random partition.
                2 => {
                    let p = (rng.next() % 32) as usize;
                    let base: [[f32; 3]; 2] =
                        std::array::from_fn(|_| std::array::from_fn(|_| (rng.next() % 5000) as f32 / 50.0));
                    std::array::from_fn(|t| {
                        let s = region_of(p, t);
                        std::array::from_fn(|c| {
                            let n = (rng.next() % 100) as f32 / 1000.0;
                            half::f16::from_f32(base[s][c] * (1.0 + n)).to_bits()
                        })
                    })
                }
                // Values across the whole range, signed when the format is.
                _ => std::array::from_fn(|_| {
                    std::array::from_fn(|_| {
                        let v = (rng.next() % 0x7BFF) as u16;
                        if signed && rng.next().is_multiple_of(2) {
                            v | 0x8000
                        } else {
                            v
                        }
                    })
                }),
            };
            for (qi, q) in [Quality::Fast, Quality::Normal, Quality::Best].into_iter().enumerate() {
                let (err, block) = encode_with_error(&texels, signed, q);
                assert_eq!(err, decoded_error(&block, &texels, signed), "block {k} {q:?} signed {signed}");
                totals[qi] += err;
            }
        }
        assert!(totals[0] >= totals[1] && totals[1] >= totals[2], "signed {signed}: {totals:?}");
    }
}

/// NaN, infinities and (for UF16) negatives give finite output; ±∞ and out-of-range values
/// become ±65504, NaN 0, and are counted.
#[test]
fn bad_inputs_give_finite_output_and_are_counted() {
    let vals = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -1.0, 1e9, -3.5, 0.25, 70000.0];
    for signed in [false, true] {
        let data: Vec<f32> = (0..5 * 3 * 3).map(|k| vals[k % vals.len()]).collect();
        let (blocks, counts) = encode_level(&data, 3, 5, 3, signed, Quality::Normal);
        assert_eq!(blocks.len(), 2 * 16);
        let out = decode_level(&blocks, 5, 3, signed);
        assert!(out.iter().all(|&h| h & 0x7C00 != 0x7C00), "finite output");
        if !signed {
            assert!(out.iter().all(|&h| h & 0x8000 == 0));
        }
        let n = |v: f32| data.iter().filter(|&&x| x.to_bits() == v.to_bits()).count() as u64;
        assert_eq!(counts.nan, data.iter().filter(|x| x.is_nan()).count() as u64);
        let neg = data.iter().filter(|&&x| x < 0.0).count() as u64;
        if signed {
            assert_eq!(counts.infinite, n(f32::INFINITY) + n(f32::NEG_INFINITY));
            assert_eq!(counts.negative, 0);
            assert_eq!(counts.out_of_range, n(1e9) + n(70000.0));
        } else {
            assert_eq!(counts.infinite, n(f32::INFINITY));
            assert_eq!(counts.negative, neg);
            assert_eq!(counts.out_of_range, n(1e9) + n(70000.0));
        }
    }
    // Saturated values decode to 65504 where the block holds only them.
    let (blocks, _) = encode_level(&[f32::INFINITY; 3], 3, 1, 1, false, Quality::Fast);
    assert_eq!(decode_level(&blocks, 1, 1, false), vec![HALF_MAX_BITS; 3]);
    let (blocks, _) = encode_level(&[f32::NEG_INFINITY; 3], 3, 1, 1, true, Quality::Fast);
    assert_eq!(decode_level(&blocks, 1, 1, true), vec![0x8000 | HALF_MAX_BITS; 3]);
}

/// Odd sizes follow the 4×4 rule (edge texels replicated into the padding) and the output does
/// not depend on the thread count.
#[test]
fn levels_of_odd_sizes_are_whole_blocks_and_thread_independent() {
    let (w, h) = (13u32, 6u32);
    let data: Vec<f32> = (0..w * h * 4).map(|k| ((k * 37 % 101) as f32 / 7.0).powf(1.5)).collect();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let three = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
    for q in [Quality::Fast, Quality::Normal, Quality::Best] {
        let a = one.install(|| encode_level(&data, 4, w, h, false, q));
        let b = three.install(|| encode_level(&data, 4, w, h, false, q));
        assert_eq!(a, b);
        assert_eq!(a.0.len(), 4 * 2 * 16);
        let out = decode_level(&a.0, w, h, false);
        assert_eq!(out.len(), (w * h * 3) as usize);
    }
    let (blocks, _) = encode_level(&[0.5, 0.25, 2.0], 3, 1, 1, false, Quality::Best);
    assert_eq!(blocks.len(), 16);
    let want = [0.5f32, 0.25, 2.0].map(|v| half::f16::from_f32(v).to_bits());
    assert_eq!(decode_level(&blocks, 1, 1, false), want.to_vec());
}
