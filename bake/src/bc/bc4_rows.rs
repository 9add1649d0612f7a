//! The `fast` and `normal` BC4 channel encoder (BC4, each channel of BC5, and BC3's alpha),
//! and the block-row driver that feeds it straight from an RGBA8 level.
//!
//! The algorithm is integer arithmetic throughout (one float division per endpoint of the
//! refit, correctly rounded by IEEE 754), so the AVX2 kernel below and the portable code
//! produce the same bytes on every CPU:
//!
//! 1. `lo`, `hi` = the minimum and maximum of the 16 values; `a0 = hi > a1 = lo` (the 8-entry
//!    mode), or `a0 = a1` for a constant block (index 0 everywhere: exact).
//! 2. The position `p` (0 at `lo` … 7 at `hi`) of each value `x` clamped to `[lo, hi]` is the
//!    nearest palette entry of the exact (D3D10 float) decode: `p` counts the thresholds
//!    `c_j = ceil((2j − 1)·r / 14)`, `j = 1..7`, `r = hi − lo`, that `x − lo` reaches
//!    (`x − lo ≥ c_j` ⇔ `x` is at least as near entry `j` as entry `j − 1`).
//! 3. [`Fit::Refit`] only: the least-squares endpoints for those positions, rounded to
//!    integers and clamped to 0..=255, replace `lo`, `hi` when they still satisfy `lo < hi`;
//!    the positions are then taken again against the new endpoints.
//!
//! Step 1–2 alone is what ISPC's and libsquish's BC4 encoders do (the same PSNR); the refit
//! adds 0.7–1.0 dB on the fixture images (BENCHMARKS.md). Two-value blocks stay exact (their
//! min/max are the values and the refit reproduces them), as do constant blocks.
//!
//! [`encode_row`] encodes a whole block row, two blocks per 256-bit register on CPUs with AVX2
//! (each 128-bit lane holds one block's 16 values), gathering each pair's channel directly
//! from the four image rows; only the pair at the right edge goes through a small buffer that
//! replicates the last column as `gather` does, and rows past the bottom repeat the last row.

/// Endpoint choice of the row encoder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fit {
    /// Minimum and maximum of the values (ISPC's and libsquish's choice).
    MinMax,
    /// Minimum and maximum, then one least-squares refit for the positions they give.
    Refit,
}

/// The index of position `p` (0 = `lo` … 7 = `hi`) in the 8-entry mode with `a0 = hi`,
/// `a1 = lo`, at entry `p + 1` (entry 0 unused): position 7 → 0, 0 → 1, 1..=6 → 8 − p.
const INDEX_OF_POSITION: [u8; 16] = [0, 1, 7, 6, 5, 4, 3, 2, 0, 0, 0, 0, 0, 0, 0, 0];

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
/// are `f32` as in the SIMD kernel.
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
    let solve = |n: i32| ((n as f32) / (det as f32)).clamp(0.0, 255.0).round_ties_even() as i32;
    let lo = solve(7 * (x * b - y * c));
    let hi = solve(7 * (y * a - x * c));
    (lo < hi).then_some((lo as u8, hi as u8))
}

/// The block `a0 = hi`, `a1 = lo` with the indices of positions `p`.
#[inline]
fn block(lo: u8, hi: u8, p: &[u8; 16]) -> [u8; 8] {
    let mut bits = 0u64;
    for (t, &p) in p.iter().enumerate() {
        bits |= (INDEX_OF_POSITION[p as usize + 1] as u64) << (3 * t);
    }
    let b = bits.to_le_bytes();
    [hi, lo, b[0], b[1], b[2], b[3], b[4], b[5]]
}

/// Encodes 16 values (a block's texels, row-major) by the algorithm of the module doc: the
/// portable code, bit-identical to the AVX2 kernel.
pub fn encode_values(v: &[u8; 16], fit: Fit) -> [u8; 8] {
    let (mut lo, mut hi) = v.iter().fold((255u8, 0u8), |(a, b), &x| (a.min(x), b.max(x)));
    let mut p = positions(v, lo, hi);
    if fit == Fit::Refit {
        if let Some((l, h)) = refit(v, &p) {
            (lo, hi) = (l, h);
            p = positions(v, lo, hi);
        }
    }
    block(lo, hi, &p)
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
    if avx2_available() {
        // SAFETY: the CPU has AVX2 (checked above); the slices were checked by the asserts.
        unsafe { avx2::encode_row(rgba, w, h, by, channel, fit == Fit::Refit, out, stride, offset) };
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

/// Whether [`encode_row`] runs the AVX2 kernel: AVX2 present and `KILN_PORTABLE_KERNEL` unset
/// (the switch of the other SIMD kernels, for A/B runs).
#[cfg(target_arch = "x86_64")]
pub fn avx2_available() -> bool {
    use std::sync::OnceLock;
    static AVAILABLE: OnceLock<bool> = OnceLock::new();
    *AVAILABLE.get_or_init(|| {
        std::env::var_os("KILN_PORTABLE_KERNEL").is_none() && is_x86_feature_detected!("avx2")
    })
}

/// On other architectures there is only the portable code.
#[cfg(not(target_arch = "x86_64"))]
pub fn avx2_available() -> bool {
    false
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! Two blocks per `__m256i`, one per 128-bit lane, 16 values as bytes.
    use super::INDEX_OF_POSITION;
    use std::arch::x86_64::*;

    /// Per lane: the minimum and the maximum of its 16 bytes, each broadcast to all 16 bytes.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn min_max(v: __m256i) -> (__m256i, __m256i) {
        let ones = _mm256_set1_epi8(-1);
        // The maximum is 255 − the minimum of the complements: both reductions in one register
        // (low 8 bytes: values, high 8: complements).
        let nv = _mm256_xor_si256(v, ones);
        let mut m = _mm256_min_epu8(_mm256_unpacklo_epi64(v, nv), _mm256_unpackhi_epi64(v, nv));
        m = _mm256_min_epu8(m, _mm256_shuffle_epi32::<0b10_11_00_01>(m));
        m = _mm256_min_epu8(m, _mm256_srli_epi32::<16>(m));
        m = _mm256_min_epu8(m, _mm256_srli_epi16::<8>(m));
        let lo = _mm256_shuffle_epi8(m, _mm256_setzero_si256());
        let hi = _mm256_xor_si256(_mm256_shuffle_epi8(m, _mm256_set1_epi8(8)), ones);
        (lo, hi)
    }

    /// Per byte: position + 1 (1..=8) of the value against its lane's `lo..=hi` (broadcast).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn positions(v: __m256i, lo: __m256i, hi: __m256i) -> __m256i {
        let bias = _mm256_set1_epi8(-128);
        let x = _mm256_min_epu8(_mm256_max_epu8(v, lo), hi);
        let u = _mm256_xor_si256(_mm256_sub_epi8(x, lo), bias);
        // c_j = ((2j − 1)·r + 13)·4682 >> 16 in words 0..7 (word 7 unused), then as bytes.
        let r = _mm256_unpacklo_epi8(_mm256_sub_epi8(hi, lo), _mm256_setzero_si256());
        let odd = _mm256_setr_epi16(1, 3, 5, 7, 9, 11, 13, 15, 1, 3, 5, 7, 9, 11, 13, 15);
        let c = _mm256_add_epi16(_mm256_mullo_epi16(r, odd), _mm256_set1_epi16(13));
        let c = _mm256_mulhi_epu16(c, _mm256_set1_epi16(4682));
        let c = _mm256_xor_si256(_mm256_packus_epi16(c, c), bias);
        // 8 − #{j : c_j > x − lo} (signed compares of the biased bytes = unsigned compares).
        let mut acc = _mm256_set1_epi8(8);
        macro_rules! step {
            ($j:literal) => {
                let t = _mm256_shuffle_epi8(c, _mm256_set1_epi8($j));
                acc = _mm256_add_epi8(acc, _mm256_cmpgt_epi8(t, u));
            };
        }
        step!(0);
        step!(1);
        step!(2);
        step!(3);
        step!(4);
        step!(5);
        step!(6);
        acc
    }

    /// Per lane: the least-squares endpoints for positions `acc − 1`, or `lo`, `hi` unchanged
    /// where the refit fails (see `super::refit`, which this computes in the same arithmetic).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn refit(v: __m256i, acc: __m256i, lo: __m256i, hi: __m256i) -> (__m256i, __m256i) {
        let zero = _mm256_setzero_si256();
        let w = _mm256_sub_epi8(acc, _mm256_set1_epi8(1));
        let squares = _mm256_setr_epi8(
            0, 1, 4, 9, 16, 25, 36, 49, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 4, 9, 16, 25, 36, 49, 0, 0, 0, 0, 0, 0,
            0, 0,
        );
        let s1 = _mm256_sad_epu8(w, zero);
        let s2 = _mm256_sad_epu8(_mm256_shuffle_epi8(squares, w), zero);
        let sx = _mm256_sad_epu8(v, zero);
        let sxw = _mm256_madd_epi16(_mm256_maddubs_epi16(v, w), _mm256_set1_epi16(1));
        // Lane sums: dword 0 = Σw, 1 = Σw²; Σx in dword 0; Σwx everywhere.
        let t = _mm256_or_si256(s1, _mm256_slli_epi64::<32>(s2));
        let t = _mm256_add_epi32(t, _mm256_shuffle_epi32::<0b01_00_11_10>(t));
        let sx = _mm256_add_epi32(sx, _mm256_shuffle_epi32::<0b01_00_11_10>(sx));
        let sxw = _mm256_add_epi32(sxw, _mm256_shuffle_epi32::<0b01_00_11_10>(sxw));
        let sxw = _mm256_add_epi32(sxw, _mm256_shuffle_epi32::<0b10_11_00_01>(sxw));
        let s1 = _mm256_shuffle_epi32::<0>(t);
        let s2 = _mm256_shuffle_epi32::<0b01_01_01_01>(t);
        let sx = _mm256_shuffle_epi32::<0>(sx);
        let a = _mm256_add_epi32(
            _mm256_sub_epi32(_mm256_set1_epi32(784), _mm256_mullo_epi32(s1, _mm256_set1_epi32(14))),
            s2,
        );
        let b = s2;
        let c = _mm256_sub_epi32(_mm256_mullo_epi32(s1, _mm256_set1_epi32(7)), s2);
        let x = _mm256_sub_epi32(_mm256_mullo_epi32(sx, _mm256_set1_epi32(7)), sxw);
        let y = sxw;
        // dword 0: 7(XB − YC) (lo), dword 1: 7(YA − XC) (hi).
        let xy = _mm256_blend_epi32::<0b1010_1010>(x, y);
        let ba = _mm256_blend_epi32::<0b1010_1010>(b, a);
        let yx = _mm256_blend_epi32::<0b1010_1010>(y, x);
        let num = _mm256_sub_epi32(_mm256_mullo_epi32(xy, ba), _mm256_mullo_epi32(yx, c));
        let num = _mm256_mullo_epi32(num, _mm256_set1_epi32(7));
        let det = _mm256_sub_epi32(_mm256_mullo_epi32(a, b), _mm256_mullo_epi32(c, c));
        let q = _mm256_div_ps(_mm256_cvtepi32_ps(num), _mm256_cvtepi32_ps(det));
        let q = _mm256_min_ps(_mm256_max_ps(q, _mm256_setzero_ps()), _mm256_set1_ps(255.0));
        let q = _mm256_cvtps_epi32(q);
        let (l, h) = (_mm256_shuffle_epi32::<0>(q), _mm256_shuffle_epi32::<0b01_01_01_01>(q));
        let ok = _mm256_andnot_si256(_mm256_cmpeq_epi32(det, zero), _mm256_cmpgt_epi32(h, l));
        let l = _mm256_shuffle_epi8(q, zero);
        let h = _mm256_shuffle_epi8(q, _mm256_set1_epi8(4));
        (_mm256_blendv_epi8(lo, l, ok), _mm256_blendv_epi8(hi, h, ok))
    }

    /// The two blocks (low and high 8 bytes) of the values of each lane of `v`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn encode_pair(v: __m256i, refit_endpoints: bool) -> __m128i {
        let (mut lo, mut hi) = min_max(v);
        let mut acc = positions(v, lo, hi);
        if refit_endpoints {
            (lo, hi) = refit(v, acc, lo, hi);
            acc = positions(v, lo, hi);
        }
        let lut = _mm256_broadcastsi128_si256(_mm_loadu_si128(INDEX_OF_POSITION.as_ptr().cast()));
        let idx = _mm256_shuffle_epi8(lut, acc);
        // 3-bit indices → 6 bits per word → 12 per dword → 24 per qword → 48 per lane.
        let m = _mm256_maddubs_epi16(idx, _mm256_set1_epi16(0x0801));
        let m = _mm256_madd_epi16(m, _mm256_set1_epi32(0x0040_0001));
        let q =
            _mm256_and_si256(_mm256_or_si256(m, _mm256_srli_epi64::<20>(m)), _mm256_set1_epi64x(0xFF_FFFF));
        let bits = _mm256_or_si256(q, _mm256_slli_epi64::<24>(_mm256_bsrli_epi128::<8>(q)));
        let ends = _mm256_and_si256(_mm256_unpacklo_epi8(hi, lo), _mm256_set1_epi64x(0xFFFF));
        let blk = _mm256_or_si256(_mm256_slli_epi64::<16>(bits), ends);
        _mm256_castsi256_si128(_mm256_permute4x64_epi64::<0b00_00_10_00>(blk))
    }

    /// Shuffle masks taking channel `channel` of texel row `ty`'s 4 RGBA texels to bytes
    /// `4·ty..4·ty + 4` of a lane (the rest zero).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn row_masks(channel: usize) -> [__m256i; 4] {
        std::array::from_fn(|ty| {
            let m: [u8; 16] =
                std::array::from_fn(|i| if i / 4 == ty { (4 * (i % 4) + channel) as u8 } else { 0x80 });
            _mm256_broadcastsi128_si256(_mm_loadu_si128(m.as_ptr().cast()))
        })
    }

    /// One register of two blocks' values: channel bytes of 8 texels from each of 4 rows
    /// (`src[ty]` starts at the pair's first texel and holds at least 32 bytes).
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn gather(src: [&[u8]; 4], masks: &[__m256i; 4]) -> __m256i {
        let mut v = _mm256_setzero_si256();
        for ty in 0..4 {
            assert!(src[ty].len() >= 32);
            let r = _mm256_loadu_si256(src[ty].as_ptr().cast());
            v = _mm256_or_si256(v, _mm256_shuffle_epi8(r, masks[ty]));
        }
        v
    }

    /// Writes the pair's first block to block `bx`, the second to `bx + 1` if `both`.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn store(out: &mut [u8], stride: usize, offset: usize, bx: usize, pair: __m128i, both: bool) {
        let a = _mm_cvtsi128_si64(pair) as u64;
        out[bx * stride + offset..][..8].copy_from_slice(&a.to_le_bytes());
        if both {
            let b = _mm_extract_epi64::<1>(pair) as u64;
            out[(bx + 1) * stride + offset..][..8].copy_from_slice(&b.to_le_bytes());
        }
    }

    /// See `super::encode_row`.
    #[allow(clippy::too_many_arguments)]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn encode_row(
        rgba: &[u8],
        w: usize,
        h: usize,
        by: usize,
        channel: usize,
        refit_endpoints: bool,
        out: &mut [u8],
        stride: usize,
        offset: usize,
    ) {
        let bw = w.div_ceil(4);
        let masks = row_masks(channel);
        let rows: [&[u8]; 4] = std::array::from_fn(|ty| {
            let y = (by * 4 + ty).min(h - 1);
            &rgba[y * w * 4..(y + 1) * w * 4]
        });
        // Pairs of blocks whose 8 texel columns are all inside the image.
        let full = w / 8;
        for k in 0..full {
            let x = k * 32;
            let v = gather(rows.map(|r| &r[x..x + 32]), &masks);
            store(out, stride, offset, 2 * k, encode_pair(v, refit_endpoints), true);
        }
        // The rest (1 or 2 blocks, the last column replicated) through a buffer.
        let bx = 2 * full;
        if bx < bw {
            let mut buf = [[0u8; 32]; 4];
            for (ty, row) in buf.iter_mut().enumerate() {
                for t in 0..8 {
                    let x = (bx * 4 + t).min(w - 1);
                    row[t * 4..t * 4 + 4].copy_from_slice(&rows[ty][x * 4..x * 4 + 4]);
                }
            }
            let v = gather(std::array::from_fn(|ty| &buf[ty][..]), &masks);
            store(out, stride, offset, bx, encode_pair(v, refit_endpoints), bx + 1 < bw);
        }
    }

    /// The kernel on arbitrary value blocks (two at a time), for the tests.
    #[cfg(test)]
    pub(super) fn encode_blocks(blocks: &[[u8; 16]], refit_endpoints: bool) -> Vec<[u8; 8]> {
        assert!(super::avx2_available());
        let mut out = Vec::new();
        for pair in blocks.chunks(2) {
            let b = pair.get(1).unwrap_or(&pair[0]);
            // SAFETY: AVX2 checked above.
            let r = unsafe {
                let v = _mm256_setr_m128i(
                    _mm_loadu_si128(pair[0].as_ptr().cast()),
                    _mm_loadu_si128(b.as_ptr().cast()),
                );
                encode_pair(v, refit_endpoints)
            };
            let mut bytes = [0u8; 16];
            // SAFETY: 16 bytes to a 16-byte buffer.
            unsafe { _mm_storeu_si128(bytes.as_mut_ptr().cast(), r) };
            out.push(bytes[..8].try_into().unwrap());
            if pair.len() == 2 {
                out.push(bytes[8..].try_into().unwrap());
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
            for fit in [Fit::MinMax, Fit::Refit] {
                let b = encode_values(&v, fit);
                assert_eq!(super::super::bc4::decode_channel(&b), v, "{v:?} {fit:?}");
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

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_kernel_equals_the_portable_code() {
        if !avx2_available() {
            eprintln!("no AVX2: kernel not tested");
            return;
        }
        let blocks = test_blocks();
        for (fit, refit) in [(Fit::MinMax, false), (Fit::Refit, true)] {
            let simd = avx2::encode_blocks(&blocks, refit);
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
            for fit in [Fit::MinMax, Fit::Refit] {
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
