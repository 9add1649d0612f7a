//! The `fast` and `normal` BC4 channel encoder (BC4, each channel of BC5, and BC3's alpha),
//! and the block-row driver that feeds it straight from an RGBA8 level.
//!
//! The algorithm is integer arithmetic throughout (the refit's one `f32` reciprocal and two
//! products per block are correctly rounded by IEEE 754), so the AVX2 kernel below and the
//! portable code produce the same bytes on every CPU:
//!
//! 1. `lo`, `hi` = the minimum and maximum of the 16 values; `a0 = hi > a1 = lo` (the 8-entry
//!    mode), or `a0 = a1` for a constant block (index 0 everywhere: exact).
//! 2. The position `p` (0 at `lo` … 7 at `hi`) of each value `x` clamped to `[lo, hi]` is the
//!    nearest palette entry of the exact (D3D10 float) decode: `p` counts the thresholds
//!    `c_j = ceil((2j − 1)·r / 14)`, `j = 1..7`, `r = hi − lo`, that `x − lo` reaches
//!    (`x − lo ≥ c_j` ⇔ `x` is at least as near entry `j` as entry `j − 1`).
//! 3. [`Fit::Refit`] only: the least-squares endpoints for those positions, rounded to
//!    integers and clamped to 0..=255, replace `lo`, `hi` when they still satisfy `lo < hi`;
//!    the positions are kept (for them the new endpoints are optimal, so the error only
//!    shrinks, up to the rounding of the endpoints).
//!
//! [`Fit::Inset`] instead moves both ends inwards before step 2: `lo + d`, `hi − d` with
//! `d = (hi − lo) >> 5` (`d < r/2`, so the range stays non-empty), the values clamped to that
//! range; a block whose positions are then all 0 or 7 (every value nearest an end, e.g. a
//! two-value block) keeps `lo`, `hi`, so two-value blocks stay exact.
//!
//! Step 1–2 alone is what ISPC's and libsquish's BC4 encoders do (the same PSNR); the refit
//! adds 0.5–0.85 dB on the fixture images, the inset 0.2–0.63 dB for about 40 % of the time
//! the refit adds to step 1–2 (BENCHMARKS.md; BC4/BC5 `normal` is the inset, BC3's alpha keeps the refit;
//! taking the positions again after the refit would add ~0.15 dB more for about a third more
//! time). Two-value blocks stay exact (their min/max are the values and the refit reproduces
//! them), as do constant blocks.
//!
//! [`encode_row`] encodes a whole block row on x86-64-v3 CPUs (`rows/avx2.rs`): two blocks per 256-bit register
//! (each 128-bit lane holds one block's 16 values as bytes), four registers (8 blocks, 32 texel
//! columns) per step, the channel gathered by byte shuffles directly from the four image rows;
//! the minimum and maximum by lane-wise reductions, the positions by a binary search over the
//! thresholds (broadcast per lane by byte shuffles), the refit's sums by `psadbw`/`pmaddubsw`
//! and its 2×2 solve for all 8 blocks in one register; the inset's test for blocks with no
//! inner position is one `pmovmskb` per register and a (rarely taken) branch per step. Only pairs reaching past the right edge
//! go through a small buffer that replicates the last column as `gather` does; rows past the
//! bottom repeat the last row. Other CPUs run [`encode_row_portable`] (the same bytes).

use crate::bc::{BlockSlots, LevelRow};

/// Endpoint choice of the row encoder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fit {
    /// Minimum and maximum of the values (ISPC's and libsquish's choice).
    MinMax,
    /// Minimum and maximum, then one least-squares refit for the positions they give.
    Refit,
    /// Minimum and maximum moved inwards by `(max − min) >> 5` each, the values clamped to
    /// that range; kept at the minimum and maximum when every value then lies at one of the
    /// two ends (so two-value blocks stay exact).
    Inset,
}

/// The index of position `p` (0 = `lo` … 7 = `hi`) in the 8-entry mode with `a0 = hi`,
/// `a1 = lo`: position 7 → 0, 0 → 1, 1..=6 → 8 − p.
const INDEX_OF_POSITION: [u8; 16] = [1, 7, 6, 5, 4, 3, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0];

/// `c_j = ceil((2j − 1)·r / 14)` for `j = 1..=7`, as `((2j − 1)·r + 13)·4682 >> 16` (exact
/// for every `r` ≤ 255: see the tests).
#[inline]
fn thresholds(r: u8) -> [u8; 7] {
    std::array::from_fn(|j| ((((2 * j as u32 + 1) * r as u32 + 13) * 4682) >> 16) as u8)
}

/// Positions 0..=7 of the values against `lo..=hi` (see the module doc).
#[inline]
fn positions(v: &[u8; 16], lo: u8, hi: u8) -> [u8; 16] {
    let c = thresholds(hi - lo);
    v.map(|x| {
        let u = x.clamp(lo, hi) - lo;
        c.iter().filter(|&&c| u >= c).count() as u8
    })
}

/// The least-squares endpoints for positions `p` (weight `p / 7` of `hi`), rounded to nearest
/// (ties to even) and clamped to 0..=255; `None` when the positions are all equal or the
/// rounded endpoints are not `lo < hi`. The products are exact in `i32`; the two divisions
/// are one `f32` reciprocal and two products, as in the SIMD kernel.
fn refit(v: &[u8; 16], p: &[u8; 16]) -> Option<(u8, u8)> {
    let (mut s1, mut s2, mut sx, mut sxw) = (0i32, 0i32, 0i32, 0i32);
    for (&x, &w) in v.iter().zip(p) {
        let (x, w) = (x as i32, w as i32);
        s1 += w;
        s2 += w * w;
        sx += x;
        sxw += x * w;
    }
    // Σ(7 − w)², Σw², Σw(7 − w), Σ(7 − w)x, Σwx.
    let a = 16 * 49 - 14 * s1 + s2;
    let b = s2;
    let c = 7 * s1 - s2;
    let x = 7 * sx - sxw;
    let y = sxw;
    let det = a * b - c * c;
    if det == 0 {
        return None;
    }
    let inv = 1.0 / det as f32;
    let solve = |n: i32| (n as f32 * inv).clamp(0.0, 255.0).round_ties_even() as i32;
    let lo = solve(7 * (x * b - y * c));
    let hi = solve(7 * (y * a - x * c));
    (lo < hi).then_some((lo as u8, hi as u8))
}

/// The inset of [`Fit::Inset`]: the endpoints `lo + d`, `hi − d` for `d = (hi − lo) >> 5`.
#[inline]
fn inset(lo: u8, hi: u8) -> (u8, u8) {
    let d = (hi - lo) >> 5;
    (lo + d, hi - d)
}

/// The block `a0 = hi`, `a1 = lo` with the indices of positions `p`.
#[inline]
fn block(lo: u8, hi: u8, p: &[u8; 16]) -> [u8; 8] {
    let mut bits = 0u64;
    for (t, &p) in p.iter().enumerate() {
        bits |= (INDEX_OF_POSITION[p as usize] as u64) << (3 * t);
    }
    let b = bits.to_le_bytes();
    [hi, lo, b[0], b[1], b[2], b[3], b[4], b[5]]
}

/// Encodes 16 values (a block's texels, row-major) by the algorithm of the module doc: the
/// portable code, bit-identical to the AVX2 kernel.
pub fn encode_values(v: &[u8; 16], fit: Fit) -> [u8; 8] {
    let (mut lo, mut hi) = v.iter().fold((255u8, 0u8), |(a, b), &x| (a.min(x), b.max(x)));
    match fit {
        Fit::MinMax => block(lo, hi, &positions(v, lo, hi)),
        Fit::Refit => {
            let p = positions(v, lo, hi);
            if let Some((l, h)) = refit(v, &p) {
                (lo, hi) = (l, h);
            }
            block(lo, hi, &p)
        }
        Fit::Inset => {
            let (l, h) = inset(lo, hi);
            let p = positions(v, l, h);
            if p.iter().any(|&p| p != 0 && p != 7) {
                (lo, hi) = (l, h);
            }
            block(lo, hi, &p)
        }
    }
}

/// Encodes block row `by` of channel `channel` (0 = R, 1 = G, 2 = B, 3 = A) of an RGBA8 level
/// (`w × h`, rows top first): block `bx`'s 8 bytes go to `out[bx * stride + offset..][..8]`
/// (BC4: stride 8, offset 0; BC5: stride 16, offset 0 for R and 8 for G). Texels past the
/// right and bottom edges replicate the last column and row.
pub fn encode_row(row: LevelRow, channel: usize, fit: Fit, slots: BlockSlots) {
    assert!(channel < 4);
    #[cfg(target_arch = "x86_64")]
    if let Some(v3) = crate::simd::x86_64_v3() {
        avx2::encode_row(v3, row, channel, fit, slots);
        return;
    }
    encode_row_portable(row, channel, fit, slots);
}

/// [`encode_row`] without SIMD (any CPU; the reference of the kernel's tests).
pub fn encode_row_portable(row: LevelRow, channel: usize, fit: Fit, slots: BlockSlots) {
    let LevelRow { rgba, w, h, by } = row;
    let BlockSlots { out, stride, offset } = slots;
    for bx in 0..w.div_ceil(4) {
        let v: [u8; 16] = std::array::from_fn(|t| {
            let x = (bx * 4 + t % 4).min(w - 1);
            let y = (by * 4 + t / 4).min(h - 1);
            rgba[(y * w + x) * 4 + channel]
        });
        out[bx * stride + offset..][..8].copy_from_slice(&encode_values(&v, fit));
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2;

#[cfg(test)]
mod tests {
    use super::*;

    /// Random blocks and the edge cases: constant, two-value, 0/255 extremes, gradients,
    /// small ranges, a single outlier.
    fn test_blocks() -> Vec<[u8; 16]> {
        let mut seed = crate::test_rng::Lcg32(7);
        let mut v: Vec<[u8; 16]> = Vec::new();
        for c in [0u8, 1, 128, 254, 255] {
            v.push([c; 16]);
        }
        for (a, b) in [(0u8, 255u8), (255, 0), (10, 11), (0, 1), (254, 255), (17, 200), (100, 107)] {
            v.push(std::array::from_fn(|t| if t % 3 == 0 { a } else { b }));
            v.push(std::array::from_fn(|t| if t == 5 { a } else { b }));
        }
        for t in 0..16u8 {
            v.push(std::array::from_fn(|i| if i == t as usize { 255 } else { 0 }));
        }
        v.push(std::array::from_fn(|i| (i * 17) as u8));
        v.push(std::array::from_fn(|i| 255 - (i * 17) as u8));
        v.push(std::array::from_fn(|i| (i * 3 + 40) as u8));
        v.push(std::array::from_fn(|i| (i % 4 * 85) as u8));
        for range in [1u32, 2, 3, 6, 7, 8, 13, 14, 15, 29, 64, 100, 200, 255] {
            for _ in 0..64 {
                let base = (seed.next() >> 8) % (256 - range);
                v.push(std::array::from_fn(|_| (base + (seed.next() >> 8) % (range + 1)) as u8));
            }
        }
        for _ in 0..4000 {
            v.push(std::array::from_fn(|_| (seed.next() >> 8) as u8));
        }
        v
    }

    /// The squared error of the exact (float) decode of `block` against the values.
    fn exact_error(v: &[u8; 16], block: &[u8; 8]) -> f64 {
        let pal = crate::bc::palette::bc4_palette_f32(block[0], block[1]);
        let bits = u64::from_le_bytes([block[2], block[3], block[4], block[5], block[6], block[7], 0, 0]);
        (0..16).map(|t| (pal[(bits >> (3 * t)) as usize & 7] as f64 - v[t] as f64).powi(2)).sum()
    }

    #[test]
    fn thresholds_are_the_exact_ceilings() {
        for r in 0..=255u32 {
            let c = thresholds(r as u8);
            for j in 1..=7u32 {
                assert_eq!(c[j as usize - 1] as u32, ((2 * j - 1) * r).div_ceil(14), "r {r} j {j}");
            }
        }
    }

    #[test]
    fn positions_are_the_nearest_entries_of_the_exact_decode() {
        for v in test_blocks() {
            let (lo, hi) = v.iter().fold((255u8, 0u8), |(a, b), &x| (a.min(x), b.max(x)));
            let p = positions(&v, lo, hi);
            for (&x, &p) in v.iter().zip(&p) {
                let at = |k: u8| lo as f64 + k as f64 * (hi - lo) as f64 / 7.0;
                let d = (at(p) - x as f64).abs();
                for k in 0..8 {
                    assert!(d <= (at(k) - x as f64).abs() + 1e-9, "{v:?}: {x} at {p}, {k} nearer");
                }
            }
        }
    }

    #[test]
    fn constant_and_two_value_blocks_are_exact() {
        for v in test_blocks().into_iter().take(5 + 14) {
            for fit in [Fit::MinMax, Fit::Refit, Fit::Inset] {
                let b = encode_values(&v, fit);
                assert_eq!(super::super::decode_channel(&b), v, "{v:?} {fit:?}");
                assert_eq!(exact_error(&v, &b), 0.0);
            }
        }
    }

    /// The total exact error of [`Fit::MinMax`] and of `fit` over `blocks`, and on how many
    /// blocks `fit` is worse.
    fn compare_with_min_max(blocks: &[[u8; 16]], fit: Fit) -> (f64, f64, usize) {
        let (mut e_minmax, mut e_fit, mut worse) = (0.0, 0.0, 0);
        for v in blocks {
            let a = exact_error(v, &encode_values(v, Fit::MinMax));
            let b = exact_error(v, &encode_values(v, fit));
            e_minmax += a;
            e_fit += b;
            worse += (b > a) as usize;
        }
        (e_minmax, e_fit, worse)
    }

    #[test]
    fn refit_is_rarely_worse_and_better_on_the_whole() {
        let blocks = test_blocks();
        let (e_minmax, e_refit, worse) = compare_with_min_max(&blocks, Fit::Refit);
        assert!(e_refit < 0.9 * e_minmax, "{e_refit} vs {e_minmax}");
        assert!(worse * 10 < blocks.len(), "refit worse on {worse} of {}", blocks.len());
    }

    #[test]
    fn inset_is_better_than_min_max_on_the_whole_and_rarely_worse() {
        // Random blocks are the inset's worst case (values spread over the whole range); on the
        // fixture images it gains 0.2–0.63 dB (BENCHMARKS.md). Blocks of a ramp plus one
        // outlier show what it is for.
        let mut blocks = test_blocks();
        for t in 0..16 {
            for top in [120u8, 200, 255] {
                blocks.push(std::array::from_fn(|i| if i == t { top } else { 40 + (i % 4) as u8 * 8 }));
            }
        }
        let (e_minmax, e_inset, worse) = compare_with_min_max(&blocks, Fit::Inset);
        assert!(e_inset < e_minmax, "{e_inset} vs {e_minmax}");
        assert!(worse * 2 < blocks.len(), "inset worse on {worse} of {}", blocks.len());
        // The outlier blocks: the inset moves the lonely top value's end in and gains.
        let outliers = &blocks[blocks.len() - 48..];
        let gain = |v: &[u8; 16]| {
            exact_error(v, &encode_values(v, Fit::MinMax)) - exact_error(v, &encode_values(v, Fit::Inset))
        };
        assert!(outliers.iter().map(gain).sum::<f64>() > 0.0);
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_kernel_equals_the_portable_code() {
        let Some(v3) = crate::simd::x86_64_v3() else {
            eprintln!("no x86-64-v3 (or KILN_PORTABLE_KERNEL is set): kernel not tested");
            return;
        };
        let blocks = test_blocks();
        for fit in [Fit::MinMax, Fit::Refit, Fit::Inset] {
            let simd = avx2::encode_blocks(v3, &blocks, fit);
            for (v, s) in blocks.iter().zip(&simd) {
                assert_eq!(*s, encode_values(v, fit), "{v:?} {fit:?}");
            }
        }
    }

    #[test]
    fn rows_equal_the_blocks_with_edges_replicated() {
        let mut seed = crate::test_rng::Lcg32(99);
        for &(w, h) in &[(1usize, 1usize), (3, 5), (4, 4), (7, 3), (8, 8), (9, 6), (12, 4), (37, 29), (70, 9)]
        {
            let rgba: Vec<u8> = (0..w * h * 4).map(|_| (seed.next() >> 8) as u8).collect();
            let bw = w.div_ceil(4);
            for fit in [Fit::MinMax, Fit::Refit, Fit::Inset] {
                for channel in 0..4 {
                    for by in 0..h.div_ceil(4) {
                        let mut a = vec![0u8; bw * 16];
                        let mut b = vec![0u8; bw * 16];
                        let row = LevelRow::new(&rgba, w, h, by);
                        encode_row(row, channel, fit, BlockSlots::new(&mut a, 16, 8, bw));
                        encode_row_portable(row, channel, fit, BlockSlots::new(&mut b, 16, 8, bw));
                        assert_eq!(a, b, "{w}x{h} row {by} channel {channel} {fit:?}");
                        for bx in 0..bw {
                            assert_eq!(a[bx * 16..bx * 16 + 8], [0; 8], "bytes outside the channel's");
                            let px = crate::bc::gather(&rgba, w, h, bx, by);
                            let v = px.map(|p| p[channel]);
                            assert_eq!(a[bx * 16 + 8..bx * 16 + 16], encode_values(&v, fit));
                        }
                    }
                }
            }
        }
    }
}
