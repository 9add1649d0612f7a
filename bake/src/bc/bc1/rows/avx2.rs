//! The BC1/BC3 colour kernel's x86-64-v3 build: eight `f32` lanes in one AVX register: one instruction per operation
//! (LLVM's auto-vectorizer turned [`F8`]'s per-lane loops into transposes in places: the
//! texel conversion, the candidate selection). The same IEEE operations as [`F8`], so the
//! same bits: `min`/`max` return the second operand on NaN as `minps`/`maxps` do, `select`
//! reads all-ones or zero masks.

use super::{Lane, LANES};
use crate::simd::{with_x86_64_v3, X86_64V3};
use std::arch::x86_64::*;

/// Eight lanes in a `__m256`. Only created inside [`kernel_group`]'s v3 function, which runs
/// only for the holder of an [`X86_64V3`] token; that is what makes the `unsafe` intrinsic
/// calls below sound.
#[derive(Clone, Copy)]
struct W8(__m256);

macro_rules! w8_binop {
    ($tr:ident, $f:ident, $op:ident) => {
        impl std::ops::$tr for W8 {
            type Output = W8;
            #[inline(always)]
            fn $f(self, o: W8) -> W8 {
                // SAFETY: see `W8`.
                unsafe { W8($op(self.0, o.0)) }
            }
        }
    };
}
w8_binop!(Add, add, _mm256_add_ps);
w8_binop!(Sub, sub, _mm256_sub_ps);
w8_binop!(Mul, mul, _mm256_mul_ps);
w8_binop!(Div, div, _mm256_div_ps);

impl Lane for W8 {
    /// All ones or zero per lane.
    type Mask = __m256;
    #[inline(always)]
    fn splat(v: f32) -> Self {
        // SAFETY: see `W8`.
        unsafe { W8(_mm256_set1_ps(v)) }
    }
    #[inline(always)]
    fn lt(self, o: Self) -> __m256 {
        // SAFETY: see `W8`. Ordered, quiet: false on NaN, as `<`.
        unsafe { _mm256_cmp_ps::<_CMP_LT_OQ>(self.0, o.0) }
    }
    #[inline(always)]
    fn and(a: __m256, b: __m256) -> __m256 {
        // SAFETY: see `W8`.
        unsafe { _mm256_and_ps(a, b) }
    }
    #[inline(always)]
    fn select(m: __m256, a: Self, b: Self) -> Self {
        // SAFETY: see `W8`.
        unsafe { W8(_mm256_blendv_ps(b.0, a.0, m)) }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        // SAFETY: see `W8`. `minps` gives the second operand unless `self < o`.
        unsafe { W8(_mm256_min_ps(self.0, o.0)) }
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        // SAFETY: see `W8`. `maxps` gives the second operand unless `self > o`.
        unsafe { W8(_mm256_max_ps(self.0, o.0)) }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        // SAFETY: see `W8`.
        unsafe { W8(_mm256_and_ps(self.0, _mm256_castsi256_ps(_mm256_set1_epi32(i32::MAX)))) }
    }
    #[inline(always)]
    fn floor_clamped(self) -> Self {
        // SAFETY: see `W8`. `floor`: the same as `floor_clamped`'s truncation on 0..=256.
        unsafe { W8(_mm256_round_ps::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(self.0)) }
    }
    #[inline(always)]
    fn mul_add_exact(self, b: Self, c: Self) -> Self {
        // SAFETY: see `W8` (the AVX2 build needs FMA too). Exact results: fused = unfused.
        unsafe { W8(_mm256_fmadd_ps(self.0, b.0, c.0)) }
    }
    #[inline(always)]
    fn all_zero(self) -> bool {
        // SAFETY: see `W8`. Unordered `!=`: true on NaN, as `!=`.
        unsafe { _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_NEQ_UQ>(self.0, _mm256_setzero_ps())) == 0 }
    }
}

/// The kernel's texels from `px` (RGB bytes of each lane's texel, little-endian RGBA):
/// `x[t][k]` = channel `k` of texel `t`, one block per lane.
#[inline(always)]
fn texels(px: &[[u32; LANES]; 16]) -> [[W8; 3]; 16] {
    // SAFETY: see `W8`; `px[t]` is 32 bytes.
    unsafe {
        let m = _mm256_set1_epi32(255);
        // Built in place (a loop over an uninitialised array was copied after).
        super::sixteen!(|t| {
            let v = _mm256_loadu_si256(px[t].as_ptr().cast());
            [
                W8(_mm256_cvtepi32_ps(_mm256_and_si256(v, m))),
                W8(_mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32::<8>(v), m))),
                W8(_mm256_cvtepi32_ps(_mm256_and_si256(_mm256_srli_epi32::<16>(v), m))),
            ]
        })
    }
}

/// The blocks of the kernel's result: the bytes of `super::pack(super::outputs(..))`,
/// with the index bits put together in integers (a byte table maps positions to indices).
#[inline(always)]
fn blocks((w0, w1, pos): (W8, W8, [W8; 16])) -> [[u8; 8]; LANES] {
    // SAFETY: see `W8`; each store is 32 bytes into a `[u32; 8]`.
    unsafe {
        let lut = _mm256_setr_epi8(
            0, 2, 3, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 3, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
        );
        let mut bits = _mm256_setzero_si256();
        for p in pos.iter().rev() {
            // Exact integers 0..=3 in every lane's low byte (zero above it, and entry 0 is 0).
            let idx = _mm256_shuffle_epi8(lut, _mm256_cvttps_epi32(p.0));
            bits = _mm256_or_si256(_mm256_slli_epi32::<2>(bits), idx);
        }
        // The words are exact integers below 2^16, so truncation gives them exactly.
        let words =
            _mm256_or_si256(_mm256_cvttps_epi32(w0.0), _mm256_slli_epi32::<16>(_mm256_cvttps_epi32(w1.0)));
        let (mut w, mut b) = ([0u32; LANES], [0u32; LANES]);
        _mm256_storeu_si256(w.as_mut_ptr().cast(), words);
        _mm256_storeu_si256(b.as_mut_ptr().cast(), bits);
        let mut out = [[0u8; 8]; LANES];
        for (l, o) in out.iter_mut().enumerate() {
            *o = (w[l] as u64 | (b[l] as u64) << 32).to_le_bytes();
        }
        out
    }
}

/// `super::gather_full` in AVX2: each image row of the eight blocks (32 texels) is
/// transposed in registers, and the classification is two vector reductions.
pub(super) fn gather_full(
    _: X86_64V3,
    src: &[u8],
    pitch: usize,
    cut: Option<u32>,
    px: &mut [[u32; LANES]; 16],
) -> (u8, u8) {
    assert!(src.len() >= 3 * pitch + LANES * 16, "four rows of {LANES} blocks");
    // SAFETY: the token proves the CPU has x86-64-v3; the assert bounds every read.
    unsafe { gather_full_v3(src, pitch, cut, px) }
}

with_x86_64_v3! {
/// [`gather_full`]'s body. Safety: x86-64-v3, and `src` holds `3 * pitch + 128` bytes.
unsafe fn gather_full_v3(
    src: &[u8],
    pitch: usize,
    cut: Option<u32>,
    px: &mut [[u32; LANES]; 16],
) -> (u8, u8) {
    // Lanes 0..8 of the unpacked rows hold blocks 0, 2, 4, 6, 1, 3, 5, 7.
    let order = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
    for y in 0..4 {
        let p = src.as_ptr().add(y * pitch).cast::<__m256i>();
        let (a, b) = (_mm256_loadu_si256(p), _mm256_loadu_si256(p.add(1)));
        let (c, d) = (_mm256_loadu_si256(p.add(2)), _mm256_loadu_si256(p.add(3)));
        let (ab0, ab1) = (_mm256_unpacklo_epi32(a, b), _mm256_unpackhi_epi32(a, b));
        let (cd0, cd1) = (_mm256_unpacklo_epi32(c, d), _mm256_unpackhi_epi32(c, d));
        let cols = [
            _mm256_unpacklo_epi64(ab0, cd0),
            _mm256_unpackhi_epi64(ab0, cd0),
            _mm256_unpacklo_epi64(ab1, cd1),
            _mm256_unpackhi_epi64(ab1, cd1),
        ];
        for (x, col) in cols.into_iter().enumerate() {
            let v = _mm256_permutevar8x32_epi32(col, order);
            _mm256_storeu_si256(px[y * 4 + x].as_mut_ptr().cast(), v);
        }
    }
    let first = _mm256_loadu_si256(px[0].as_ptr().cast());
    let rgb = _mm256_set1_epi32(0xFF_FFFF);
    let (mut diff, mut least) = (_mm256_setzero_si256(), first);
    for t in 1..16 {
        let v = _mm256_loadu_si256(px[t].as_ptr().cast());
        diff = _mm256_or_si256(diff, _mm256_and_si256(_mm256_xor_si256(v, first), rgb));
        // The smallest texel word has the smallest alpha (its top byte).
        least = _mm256_min_epu32(least, v);
    }
    let lanes = |m: __m256i| _mm256_movemask_ps(_mm256_castsi256_ps(m)) as u8;
    let uniform = lanes(_mm256_cmpeq_epi32(diff, _mm256_setzero_si256()));
    let cut_out = match cut {
        // Alpha and the cutoff are at most 255: a signed compare is exact.
        Some(c) => lanes(_mm256_cmpgt_epi32(_mm256_set1_epi32(c as i32), _mm256_srli_epi32::<24>(least))),
        None => 0,
    };
    (uniform, cut_out)
}
}

/// `super::kernel_group` on AVX2 lanes: the blocks of one group, `refines` as for
/// `super::kernel`.
pub(super) fn kernel_group(_: X86_64V3, px: &[[u32; LANES]; 16], refines: usize) -> [[u8; 8]; LANES] {
    with_x86_64_v3! {
        unsafe fn run(px: &[[u32; LANES]; 16], refines: usize) -> [[u8; 8]; LANES] {
            blocks(super::kernel(&texels(px), refines))
        }
    }
    // SAFETY: the token proves the CPU has x86-64-v3.
    unsafe { run(px, refines) }
}
