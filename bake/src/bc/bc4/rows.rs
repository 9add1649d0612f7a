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
//! [`encode_row`] encodes a whole block row on CPUs with AVX2: two blocks per 256-bit register
//! (each 128-bit lane holds one block's 16 values as bytes), four registers (8 blocks, 32 texel
//! columns) per step, the channel gathered by byte shuffles directly from the four image rows;
//! the minimum and maximum by lane-wise reductions, the positions by a binary search over the
//! thresholds (broadcast per lane by byte shuffles), the refit's sums by `psadbw`/`pmaddubsw`
//! and its 2×2 solve for all 8 blocks in one register; the inset's test for blocks with no
//! inner position is one `pmovmskb` per register and a (rarely taken) branch per step. Only pairs reaching past the right edge
//! go through a small buffer that replicates the last column as `gather` does; rows past the
//! bottom repeat the last row. Other CPUs run [`encode_row_portable`] (the same bytes).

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
#[allow(clippy::too_many_arguments)]
pub fn encode_row(
    rgba: &[u8],
    w: usize,
    h: usize,
    by: usize,
    channel: usize,
    fit: Fit,
    out: &mut [u8],
    stride: usize,
    offset: usize,
) {
    let bw = w.div_ceil(4);
    assert!(rgba.len() == w * h * 4 && channel < 4 && by * 4 < h && out.len() >= bw * stride);
    assert!(offset + 8 <= stride);
    #[cfg(target_arch = "x86_64")]
    if crate::mip::resample::wide_kernel_available() {
        // SAFETY: the CPU has AVX2 (checked above); the slices were checked by the asserts.
        unsafe {
            match fit {
                Fit::MinMax => {
                    avx2::encode_row::<{ avx2::MINMAX }>(rgba, w, h, by, channel, out, stride, offset)
                }
                Fit::Refit => {
                    avx2::encode_row::<{ avx2::REFIT }>(rgba, w, h, by, channel, out, stride, offset)
                }
                Fit::Inset => {
                    avx2::encode_row::<{ avx2::INSET }>(rgba, w, h, by, channel, out, stride, offset)
                }
            }
        }
        return;
    }
    encode_row_portable(rgba, w, h, by, channel, fit, out, stride, offset);
}

/// [`encode_row`] without SIMD (any CPU; the reference of the kernel's tests).
#[allow(clippy::too_many_arguments)]
pub fn encode_row_portable(
    rgba: &[u8],
    w: usize,
    h: usize,
    by: usize,
    channel: usize,
    fit: Fit,
    out: &mut [u8],
    stride: usize,
    offset: usize,
) {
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
mod avx2 {
    //! Two blocks per `__m256i`, one per 128-bit lane, 16 values as bytes.
    use super::INDEX_OF_POSITION;
    use std::arch::x86_64::*;

    /// The kernel's modes (`super::Fit` as a const parameter, so that each mode's row loop is
    /// compiled on its own).
    pub(super) const MINMAX: u8 = 0;
    pub(super) const REFIT: u8 = 1;
    pub(super) const INSET: u8 = 2;

    /// Per lane of two registers `a`, `b`: the minimum and the maximum of its 16 bytes, each
    /// broadcast to all 16 bytes (`(lo_a, hi_a, lo_b, hi_b)`).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn min_max2(a: __m256i, b: __m256i) -> (__m256i, __m256i, __m256i, __m256i) {
        let ones = _mm256_set1_epi8(-1);
        // The maximum is 255 − the minimum of the complements: per lane, 8 partial minima of
        // the values (qword 0) and of the complements (qword 1), then both registers' 4-byte
        // partials in one register (dwords: a values, a complements, b values, b complements).
        let (na, nb) = (_mm256_xor_si256(a, ones), _mm256_xor_si256(b, ones));
        let ma = _mm256_min_epu8(_mm256_unpacklo_epi64(a, na), _mm256_unpackhi_epi64(a, na));
        let mb = _mm256_min_epu8(_mm256_unpacklo_epi64(b, nb), _mm256_unpackhi_epi64(b, nb));
        let (fa, fb) = (_mm256_castsi256_ps(ma), _mm256_castsi256_ps(mb));
        let mut m = _mm256_min_epu8(
            _mm256_castps_si256(_mm256_shuffle_ps::<0b10_00_10_00>(fa, fb)),
            _mm256_castps_si256(_mm256_shuffle_ps::<0b11_01_11_01>(fa, fb)),
        );
        m = _mm256_min_epu8(m, _mm256_srli_epi32::<16>(m));
        m = _mm256_min_epu8(m, _mm256_srli_epi16::<8>(m));
        (
            _mm256_shuffle_epi8(m, _mm256_setzero_si256()),
            _mm256_xor_si256(_mm256_shuffle_epi8(m, _mm256_set1_epi8(4)), ones),
            _mm256_shuffle_epi8(m, _mm256_set1_epi8(8)),
            _mm256_xor_si256(_mm256_shuffle_epi8(m, _mm256_set1_epi8(12)), ones),
        )
    }

    /// Per byte: the position 0..=7 of the value against its lane's `lo..=hi` (broadcast;
    /// the values lie in that range).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn positions(v: __m256i, lo: __m256i, hi: __m256i) -> __m256i {
        let u = _mm256_xor_si256(_mm256_sub_epi8(v, lo), _mm256_set1_epi8(-128));
        positions_of(u, _mm256_sub_epi8(hi, lo), _mm256_setzero_si256())
    }

    /// [`Fit::Inset`](super::Fit::Inset) of one register, `lo`, `hi` broadcast per lane: the
    /// positions of the values clamped to `lo + d ..= hi − d` (`d = (hi − lo) >> 5`), `d`
    /// (broadcast), and the bit mask of the positions strictly inside (bits 0..16: lane 0,
    /// 16..32: lane 1; a block without one keeps `lo`, `hi`).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn inset(v: __m256i, lo: __m256i, hi: __m256i) -> (__m256i, __m256i, u32) {
        let r = _mm256_sub_epi8(hi, lo);
        // r >> 5 per byte: the word shift brings in bits of the neighbouring byte, masked off.
        let d = _mm256_and_si256(_mm256_srli_epi16::<5>(r), _mm256_set1_epi8(7));
        let r_in = _mm256_sub_epi8(r, _mm256_add_epi8(d, d));
        // x clamped to lo + d ..= hi − d reaches lo + d + c_j (the thresholds of the inset
        // range) exactly when x does (c_1 ≥ 1 and c_7 ≤ r − 2d), so no clamp is needed.
        let u = _mm256_xor_si256(_mm256_sub_epi8(v, lo), _mm256_set1_epi8(-128));
        let p = positions_of(u, r_in, d);
        let inner = _mm256_setr_epi8(
            0, -128, -128, -128, -128, -128, -128, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, -128, -128, -128, -128,
            -128, -128, 0, 0, 0, 0, 0, 0, 0, 0, 0,
        );
        (p, d, _mm256_movemask_epi8(_mm256_shuffle_epi8(inner, p)) as u32)
    }

    /// Per byte: the position 0..=7 of `u` (the value's offset from `lo`, biased by 128 for
    /// signed compares) for the range `r` starting at `lo + off` (`r`, `off` per lane,
    /// broadcast; `off + r ≤ 255`): the number of thresholds `off + c_j` that `u − 128` reaches.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn positions_of(u: __m256i, r: __m256i, off: __m256i) -> __m256i {
        let bias = _mm256_set1_epi8(-128);
        // c_j = ((2j − 1)·r + 13)·4682 >> 16 in words 0..7 (word 7 unused), then as bytes.
        let r = _mm256_unpacklo_epi8(r, _mm256_setzero_si256());
        let odd = _mm256_setr_epi16(1, 3, 5, 7, 9, 11, 13, 15, 1, 3, 5, 7, 9, 11, 13, 15);
        let c = _mm256_add_epi16(_mm256_mullo_epi16(r, odd), _mm256_set1_epi16(13));
        let c = _mm256_mulhi_epu16(c, _mm256_set1_epi16(4682));
        let c = _mm256_xor_si256(_mm256_add_epi8(_mm256_packus_epi16(c, c), off), bias);
        // #{j : c_j ≤ x − lo} by binary search over the increasing thresholds (byte j − 1 of
        // `c` is c_j): c_4, then c_{p+2}, then c_{p+1} (signed compares of the biased bytes =
        // unsigned compares).
        macro_rules! below {
            ($t:expr) => {
                _mm256_cmpgt_epi8($t, u)
            };
        }
        let p = _mm256_andnot_si256(below!(_mm256_shuffle_epi8(c, _mm256_set1_epi8(3))), _mm256_set1_epi8(4));
        let t = _mm256_shuffle_epi8(c, _mm256_add_epi8(p, _mm256_set1_epi8(1)));
        let p = _mm256_add_epi8(p, _mm256_andnot_si256(below!(t), _mm256_set1_epi8(2)));
        let t = _mm256_shuffle_epi8(c, p);
        _mm256_add_epi8(p, _mm256_andnot_si256(below!(t), _mm256_set1_epi8(1)))
    }

    /// Per lane: the sums Σw, Σw², Σx, Σwx (dwords 0..3) of the positions `w` and values `x`.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn sums(v: __m256i, w: __m256i) -> __m256i {
        let zero = _mm256_setzero_si256();
        let squares = _mm256_setr_epi8(
            0, 1, 4, 9, 16, 25, 36, 49, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 4, 9, 16, 25, 36, 49, 0, 0, 0, 0, 0, 0,
            0, 0,
        );
        // Partial sums of 8 bytes (< 2^15) per qword: packed to dwords [Σw, Σw, Σw², Σw²].
        let s1 = _mm256_sad_epu8(w, zero);
        let s2 = _mm256_sad_epu8(_mm256_shuffle_epi8(squares, w), zero);
        let a = _mm256_packs_epi32(s1, s2);
        let sx = _mm256_shuffle_epi32::<0b10_00_10_00>(_mm256_sad_epu8(v, zero));
        let sxw = _mm256_madd_epi16(_mm256_maddubs_epi16(v, w), _mm256_set1_epi16(1));
        let b = _mm256_blend_epi32::<0b1100_1100>(sx, _mm256_hadd_epi32(sxw, sxw));
        _mm256_hadd_epi32(a, b)
    }

    /// The least-squares endpoints of eight blocks at once (see `super::refit`, which computes
    /// the same in the same arithmetic): `p[i]` holds the sums of pair `i` (see [`sums`]);
    /// returns, per pair, the new `lo`, `hi` broadcast per lane, or the old where the refit fails.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn refit(p: &[__m256i; 4], lo: &mut [__m256i; 4], hi: &mut [__m256i; 4]) {
        // Transpose: dword i of a lane = the block of pair i in that lane.
        let t0 = _mm256_unpacklo_epi32(p[0], p[1]);
        let t1 = _mm256_unpacklo_epi32(p[2], p[3]);
        let t2 = _mm256_unpackhi_epi32(p[0], p[1]);
        let t3 = _mm256_unpackhi_epi32(p[2], p[3]);
        let s1 = _mm256_unpacklo_epi64(t0, t1);
        let s2 = _mm256_unpackhi_epi64(t0, t1);
        let sx = _mm256_unpacklo_epi64(t2, t3);
        let sxw = _mm256_unpackhi_epi64(t2, t3);
        let k7 = _mm256_set1_epi32(7);
        let a = _mm256_add_epi32(
            _mm256_sub_epi32(_mm256_set1_epi32(784), _mm256_mullo_epi32(s1, _mm256_set1_epi32(14))),
            s2,
        );
        let b = s2;
        let c = _mm256_sub_epi32(_mm256_mullo_epi32(s1, k7), s2);
        let x = _mm256_sub_epi32(_mm256_mullo_epi32(sx, k7), sxw);
        let y = sxw;
        let det = _mm256_sub_epi32(_mm256_mullo_epi32(a, b), _mm256_mullo_epi32(c, c));
        let nl = _mm256_mullo_epi32(_mm256_sub_epi32(_mm256_mullo_epi32(x, b), _mm256_mullo_epi32(y, c)), k7);
        let nh = _mm256_mullo_epi32(_mm256_sub_epi32(_mm256_mullo_epi32(y, a), _mm256_mullo_epi32(x, c)), k7);
        let inv = _mm256_div_ps(_mm256_set1_ps(1.0), _mm256_cvtepi32_ps(det));
        macro_rules! solve {
            ($n:expr) => {{
                let q = _mm256_mul_ps(_mm256_cvtepi32_ps($n), inv);
                _mm256_cvtps_epi32(_mm256_min_ps(
                    _mm256_max_ps(q, _mm256_setzero_ps()),
                    _mm256_set1_ps(255.0),
                ))
            }};
        }
        let (l, h) = (solve!(nl), solve!(nh));
        let ok =
            _mm256_andnot_si256(_mm256_cmpeq_epi32(det, _mm256_setzero_si256()), _mm256_cmpgt_epi32(h, l));
        // The old endpoints in the same layout (dword i from pair i; each byte of it holds the
        // value), the new ones where the refit succeeded, broadcast back per pair.
        macro_rules! gathered {
            ($e:expr) => {{
                let t = _mm256_blend_epi32::<0b0010_0010>($e[0], $e[1]);
                let t = _mm256_blend_epi32::<0b0100_0100>(t, $e[2]);
                _mm256_blend_epi32::<0b1000_1000>(t, $e[3])
            }};
        }
        let l = _mm256_blendv_epi8(gathered!(lo), l, ok);
        let h = _mm256_blendv_epi8(gathered!(hi), h, ok);
        for i in 0..4 {
            let at = _mm256_set1_epi8(4 * i as i8);
            lo[i] = _mm256_shuffle_epi8(l, at);
            hi[i] = _mm256_shuffle_epi8(h, at);
        }
    }

    /// The blocks of two pairs `a`, `b` (`lo`, `hi` broadcast per lane, positions per byte) as
    /// one register: blocks a.0, a.1, b.0, b.1 (8 bytes each, in that order).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn pack(a: (__m256i, __m256i, __m256i), b: (__m256i, __m256i, __m256i)) -> __m256i {
        let lut = _mm256_broadcastsi128_si256(_mm_loadu_si128(INDEX_OF_POSITION.as_ptr().cast()));
        // 3-bit indices → 6 bits per word → 12 per dword (each pair) → 24 per dword (both pairs
        // in one register) → 48 per qword.
        macro_rules! twelve {
            ($p:expr) => {{
                let m = _mm256_maddubs_epi16(_mm256_shuffle_epi8(lut, $p), _mm256_set1_epi16(0x0801));
                _mm256_madd_epi16(m, _mm256_set1_epi32(0x0040_0001))
            }};
        }
        let m = _mm256_packus_epi32(twelve!(a.2), twelve!(b.2));
        let q = _mm256_madd_epi16(m, _mm256_set1_epi32(0x1000_0001));
        let bits = _mm256_or_si256(
            _mm256_and_si256(q, _mm256_set1_epi64x(0xFF_FFFF)),
            _mm256_slli_epi64::<24>(_mm256_srli_epi64::<32>(q)),
        );
        let ends =
            _mm256_blend_epi32::<0b1100_1100>(_mm256_unpacklo_epi8(a.1, a.0), _mm256_unpacklo_epi8(b.1, b.0));
        let ends = _mm256_and_si256(ends, _mm256_set1_epi64x(0xFFFF));
        let blk = _mm256_or_si256(_mm256_slli_epi64::<16>(bits), ends);
        _mm256_permute4x64_epi64::<0b11_01_10_00>(blk)
    }

    /// Eight blocks: the two blocks of each register `v[i]` (one per lane) → blocks `2i`,
    /// `2i + 1` of the result (8 bytes each, four per register). The four pairs go through each
    /// step together (independent work for the out-of-order core, and one refit solve for all
    /// eight).
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn encode_group<const MODE: u8>(v: &[__m256i; 4]) -> [__m256i; 2] {
        let zero = _mm256_setzero_si256();
        let (mut lo, mut hi, mut acc) = ([zero; 4], [zero; 4], [zero; 4]);
        for i in [0, 2] {
            (lo[i], hi[i], lo[i + 1], hi[i + 1]) = min_max2(v[i], v[i + 1]);
        }
        if MODE == INSET {
            let mut inner = [0u32; 4];
            for i in 0..4 {
                let d;
                (acc[i], d, inner[i]) = inset(v[i], lo[i], hi[i]);
                lo[i] = _mm256_add_epi8(lo[i], d);
                hi[i] = _mm256_sub_epi8(hi[i], d);
            }
            // Blocks with every value at an end (rare: two-value blocks) keep the minimum and
            // maximum (taken again). Whether any of the eight 16-bit lane masks is zero, by the
            // "has a zero half-word" test on two 64-bit words: (x − 0x0001…) & !x & 0x8000…
            let pairs = [0, 2].map(|i| inner[i] as u64 | (inner[i + 1] as u64) << 32);
            let zero_half =
                |x: u64| (x.wrapping_sub(0x0001_0001_0001_0001) & !x & 0x8000_8000_8000_8000) != 0;
            if zero_half(pairs[0]) | zero_half(pairs[1]) {
                let mut two = 0u32;
                for (i, &m) in inner.iter().enumerate() {
                    two |= ((m as u16 == 0) as u32 | (((m >> 16) == 0) as u32) << 1) << (2 * i);
                }
                for i in [0, 2] {
                    let (l0, h0, l1, h1) = min_max2(v[i], v[i + 1]);
                    for (k, l, h) in [(i, l0, h0), (i + 1, l1, h1)] {
                        let lane = |j: u32| -((two >> (2 * k as u32 + j) & 1) as i64);
                        let keep = _mm256_setr_epi64x(lane(0), lane(0), lane(1), lane(1));
                        lo[k] = _mm256_blendv_epi8(lo[k], l, keep);
                        hi[k] = _mm256_blendv_epi8(hi[k], h, keep);
                    }
                }
            }
        } else {
            for i in 0..4 {
                acc[i] = positions(v[i], lo[i], hi[i]);
            }
        }
        if MODE == REFIT {
            let mut p = [zero; 4];
            for i in 0..4 {
                p[i] = sums(v[i], acc[i]);
            }
            refit(&p, &mut lo, &mut hi);
        }
        [
            pack((lo[0], hi[0], acc[0]), (lo[1], hi[1], acc[1])),
            pack((lo[2], hi[2], acc[2]), (lo[3], hi[3], acc[3])),
        ]
    }

    /// Shuffle masks taking channel `channel` of texel row `ty`'s 4 RGBA texels to bytes
    /// `4·ty..4·ty + 4` of a lane (the rest zero).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn row_masks(channel: usize) -> [__m256i; 4] {
        let mut masks = [_mm256_setzero_si256(); 4];
        for (ty, mask) in masks.iter_mut().enumerate() {
            let mut m = [0x80u8; 16];
            for i in 0..4 {
                m[4 * ty + i] = (4 * i + channel) as u8;
            }
            *mask = _mm256_broadcastsi128_si256(_mm_loadu_si128(m.as_ptr().cast()));
        }
        masks
    }

    /// One register of two blocks' values: the channel bytes of 8 RGBA texels from each of 4
    /// rows, starting at `src[ty]`.
    ///
    /// # Safety
    /// AVX2, and 32 readable bytes at each `src[ty]`.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn gather(src: [*const u8; 4], masks: &[__m256i; 4]) -> __m256i {
        let mut v = _mm256_setzero_si256();
        for ty in 0..4 {
            let r = _mm256_loadu_si256(src[ty].cast());
            v = _mm256_or_si256(v, _mm256_shuffle_epi8(r, masks[ty]));
        }
        v
    }

    /// Writes the first `n` (1..=4) of the register's four blocks to blocks `bx..bx + n`.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn store(out: &mut [u8], stride: usize, offset: usize, bx: usize, blocks: __m256i, n: usize) {
        if n == 4 && stride == 8 {
            let dst = &mut out[bx * 8..bx * 8 + 32];
            _mm256_storeu_si256(dst.as_mut_ptr().cast(), blocks);
            return;
        }
        if n == 4 {
            // BC5: 8 bytes per block at `stride` apart, straight from the two halves.
            let dst = &mut out[bx * stride + offset..(bx + 3) * stride + offset + 8];
            let (a, b) = (_mm256_castsi256_si128(blocks), _mm256_extracti128_si256::<1>(blocks));
            let base = dst.as_mut_ptr();
            // SAFETY: `dst` spans blocks bx..bx + 4 (8 bytes each at `stride`).
            let at = |k: usize| base.add(k * stride);
            _mm_storel_epi64(at(0).cast(), a);
            _mm_storel_epi64(at(1).cast(), _mm_unpackhi_epi64(a, a));
            _mm_storel_epi64(at(2).cast(), b);
            _mm_storel_epi64(at(3).cast(), _mm_unpackhi_epi64(b, b));
            return;
        }
        let mut b = [0u8; 32];
        _mm256_storeu_si256(b.as_mut_ptr().cast(), blocks);
        for k in 0..n {
            out[(bx + k) * stride + offset..][..8].copy_from_slice(&b[k * 8..k * 8 + 8]);
        }
    }

    /// The values of the group of blocks `8g ..` that reaches past the right edge: pairs that
    /// reach past it are read from a buffer with the last column replicated, and pairs past the
    /// last block repeat the group's first.
    #[inline(never)]
    #[cold]
    #[target_feature(enable = "avx2")]
    unsafe fn edge_group(rows: &[*const u8; 4], w: usize, g: usize, masks: &[__m256i; 4]) -> [__m256i; 4] {
        let bw = w.div_ceil(4);
        let mut buf = [[0u8; 32]; 4];
        let mut v = [_mm256_setzero_si256(); 4];
        for i in 0..4 {
            let bx = g * 8 + 2 * i;
            if bx >= bw {
                v[i] = v[0];
            } else if bx * 4 + 8 <= w {
                // SAFETY: texels bx·4 .. bx·4 + 8 of each row are inside the image.
                v[i] = gather(rows.map(|r| r.add(bx * 16)), masks);
            } else {
                for (ty, b) in buf.iter_mut().enumerate() {
                    for t in 0..8 {
                        let x = (bx * 4 + t).min(w - 1);
                        std::ptr::copy_nonoverlapping(rows[ty].add(x * 4), b[t * 4..].as_mut_ptr(), 4);
                    }
                }
                v[i] = gather([0, 1, 2, 3].map(|ty| buf[ty].as_ptr()), masks);
            }
        }
        v
    }

    /// See `super::encode_row`: groups of 8 blocks (32 texel columns); the last group, when it
    /// reaches past the right edge, is read by [`edge_group`] and stores only the blocks inside.
    /// (One `encode_group` call site, so that it is inlined into the loop.)
    #[allow(clippy::too_many_arguments)]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn encode_row<const MODE: u8>(
        rgba: &[u8],
        w: usize,
        h: usize,
        by: usize,
        channel: usize,
        out: &mut [u8],
        stride: usize,
        offset: usize,
    ) {
        let bw = w.div_ceil(4);
        let masks = row_masks(channel);
        let mut rows = [rgba.as_ptr(); 4];
        for (ty, row) in rows.iter_mut().enumerate() {
            let y = (by * 4 + ty).min(h - 1);
            *row = rgba[y * w * 4..(y + 1) * w * 4].as_ptr();
        }
        // Whole groups (32 texel columns inside the image) first.
        let whole = w / 32;
        for g in 0..bw.div_ceil(8) {
            let v = if g < whole {
                // SAFETY: texels 32g .. 32g + 32 of each row are inside the image.
                let at = |i: usize| rows.map(|r| r.add(g * 128 + i * 32));
                [gather(at(0), &masks), gather(at(1), &masks), gather(at(2), &masks), gather(at(3), &masks)]
            } else {
                edge_group(&rows, w, g, &masks)
            };
            let r = encode_group::<MODE>(&v);
            for (j, &r) in r.iter().enumerate() {
                let bx = g * 8 + 4 * j;
                if bx < bw {
                    store(out, stride, offset, bx, r, (bw - bx).min(4));
                }
            }
        }
    }

    /// The kernel on arbitrary value blocks (eight at a time), for the tests.
    #[cfg(test)]
    pub(super) fn encode_blocks(blocks: &[[u8; 16]], fit: super::Fit) -> Vec<[u8; 8]> {
        assert!(crate::mip::resample::wide_kernel_available());
        let mut out = Vec::new();
        for group in blocks.chunks(8) {
            let at = |k: usize| group.get(k).unwrap_or(&group[0]);
            let mut bytes = [0u8; 64];
            // SAFETY: AVX2 checked above; 16-byte loads of 16-byte arrays, 32-byte stores to 64 bytes.
            unsafe {
                let mut v = [_mm256_setzero_si256(); 4];
                for (i, v) in v.iter_mut().enumerate() {
                    *v = _mm256_setr_m128i(
                        _mm_loadu_si128(at(2 * i).as_ptr().cast()),
                        _mm_loadu_si128(at(2 * i + 1).as_ptr().cast()),
                    );
                }
                let r = match fit {
                    super::Fit::MinMax => encode_group::<MINMAX>(&v),
                    super::Fit::Refit => encode_group::<REFIT>(&v),
                    super::Fit::Inset => encode_group::<INSET>(&v),
                };
                _mm256_storeu_si256(bytes.as_mut_ptr().cast(), r[0]);
                _mm256_storeu_si256(bytes[32..].as_mut_ptr().cast(), r[1]);
            }
            for k in 0..group.len() {
                out.push(bytes[k * 8..k * 8 + 8].try_into().unwrap());
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rng(seed: &mut u32) -> u32 {
        *seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
        *seed >> 8
    }

    /// Random blocks and the edge cases: constant, two-value, 0/255 extremes, gradients,
    /// small ranges, a single outlier.
    fn test_blocks() -> Vec<[u8; 16]> {
        let mut seed = 7u32;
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
                let base = rng(&mut seed) % (256 - range);
                v.push(std::array::from_fn(|_| (base + rng(&mut seed) % (range + 1)) as u8));
            }
        }
        for _ in 0..4000 {
            v.push(std::array::from_fn(|_| rng(&mut seed) as u8));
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

    #[test]
    fn refit_is_rarely_worse_and_better_on_the_whole() {
        let (mut e_minmax, mut e_refit, mut worse) = (0.0, 0.0, 0);
        let blocks = test_blocks();
        for v in &blocks {
            let a = exact_error(v, &encode_values(v, Fit::MinMax));
            let b = exact_error(v, &encode_values(v, Fit::Refit));
            e_minmax += a;
            e_refit += b;
            worse += (b > a) as usize;
        }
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
        let (mut e_minmax, mut e_inset, mut worse) = (0.0, 0.0, 0);
        for v in &blocks {
            let a = exact_error(v, &encode_values(v, Fit::MinMax));
            let b = exact_error(v, &encode_values(v, Fit::Inset));
            e_minmax += a;
            e_inset += b;
            worse += (b > a) as usize;
        }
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
        if !crate::mip::resample::wide_kernel_available() {
            eprintln!("no AVX2: kernel not tested");
            return;
        }
        let blocks = test_blocks();
        for fit in [Fit::MinMax, Fit::Refit, Fit::Inset] {
            let simd = avx2::encode_blocks(&blocks, fit);
            for (v, s) in blocks.iter().zip(&simd) {
                assert_eq!(*s, encode_values(v, fit), "{v:?} {fit:?}");
            }
        }
    }

    #[test]
    fn rows_equal_the_blocks_with_edges_replicated() {
        let mut seed = 99u32;
        for &(w, h) in &[(1usize, 1usize), (3, 5), (4, 4), (7, 3), (8, 8), (9, 6), (12, 4), (37, 29), (70, 9)]
        {
            let rgba: Vec<u8> = (0..w * h * 4).map(|_| rng(&mut seed) as u8).collect();
            let bw = w.div_ceil(4);
            for fit in [Fit::MinMax, Fit::Refit, Fit::Inset] {
                for channel in 0..4 {
                    for by in 0..h.div_ceil(4) {
                        let mut a = vec![0u8; bw * 16];
                        let mut b = vec![0u8; bw * 16];
                        encode_row(&rgba, w, h, by, channel, fit, &mut a, 16, 8);
                        encode_row_portable(&rgba, w, h, by, channel, fit, &mut b, 16, 8);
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
