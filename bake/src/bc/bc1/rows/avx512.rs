//! Sixteen `f32` lanes in one AVX-512 register: two groups of [`LANES`] blocks per kernel call
//! where the CPU has AVX-512F (half the instructions of the AVX2 build for the same work, and
//! the serial parts of the kernel shared by twice the blocks). The same IEEE operations as
//! [`F8`], so the same bits.

#![allow(clippy::incompatible_msrv)] // compiled only where the compiler has AVX-512 (build.rs)

use super::{Lane, LANES};
use crate::simd::{with_avx512, Avx512};
use std::arch::x86_64::*;

/// Sixteen lanes in a `__m512`. Only created inside [`kernel_group16`]'s AVX-512 function,
/// which runs only for the holder of an [`Avx512`] token; that is what makes the `unsafe`
/// intrinsic calls below sound.
#[derive(Clone, Copy)]
struct W16(__m512);

macro_rules! w16_binop {
    ($tr:ident, $f:ident, $op:ident) => {
        impl std::ops::$tr for W16 {
            type Output = W16;
            #[inline(always)]
            fn $f(self, o: W16) -> W16 {
                // SAFETY: see `W16`.
                unsafe { W16($op(self.0, o.0)) }
            }
        }
    };
}
w16_binop!(Add, add, _mm512_add_ps);
w16_binop!(Sub, sub, _mm512_sub_ps);
w16_binop!(Mul, mul, _mm512_mul_ps);
w16_binop!(Div, div, _mm512_div_ps);

impl Lane for W16 {
    /// One bit per lane.
    type Mask = __mmask16;
    #[inline(always)]
    fn splat(v: f32) -> Self {
        // SAFETY: see `W16`.
        unsafe { W16(_mm512_set1_ps(v)) }
    }
    #[inline(always)]
    fn lt(self, o: Self) -> __mmask16 {
        // SAFETY: see `W16`. Ordered, quiet: false on NaN, as `<`.
        unsafe { _mm512_cmp_ps_mask::<_CMP_LT_OQ>(self.0, o.0) }
    }
    #[inline(always)]
    fn and(a: __mmask16, b: __mmask16) -> __mmask16 {
        a & b
    }
    #[inline(always)]
    fn select(m: __mmask16, a: Self, b: Self) -> Self {
        // SAFETY: see `W16`. Lanes of `a` where `m` is set.
        unsafe { W16(_mm512_mask_blend_ps(m, b.0, a.0)) }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        // SAFETY: see `W16`. `vminps` gives the second operand unless `self < o`.
        unsafe { W16(_mm512_min_ps(self.0, o.0)) }
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        // SAFETY: see `W16`. `vmaxps` gives the second operand unless `self > o`.
        unsafe { W16(_mm512_max_ps(self.0, o.0)) }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        // SAFETY: see `W16`.
        unsafe { W16(_mm512_abs_ps(self.0)) }
    }
    #[inline(always)]
    fn floor_clamped(self) -> Self {
        // SAFETY: see `W16`. `floor`: the same as `floor_clamped`'s truncation on 0..=256.
        unsafe { W16(_mm512_roundscale_ps::<{ _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC }>(self.0)) }
    }
    #[inline(always)]
    fn mul_add_exact(self, b: Self, c: Self) -> Self {
        // SAFETY: see `W16`. Exact results: fused = unfused.
        unsafe { W16(_mm512_fmadd_ps(self.0, b.0, c.0)) }
    }
    #[inline(always)]
    fn all_zero(self) -> bool {
        // SAFETY: see `W16`. Unordered `!=`: true on NaN, as `!=`.
        unsafe { _mm512_cmp_ps_mask::<_CMP_NEQ_UQ>(self.0, _mm512_setzero_ps()) == 0 }
    }
}

/// The kernel's texels of two groups: lanes 0..8 from `a`, 8..16 from `b`.
#[inline(always)]
fn texels(a: &[[u32; LANES]; 16], b: &[[u32; LANES]; 16]) -> [[W16; 3]; 16] {
    // SAFETY: see `W16`; `a[t]` and `b[t]` are 32 bytes each.
    unsafe {
        let m = _mm512_set1_epi32(255);
        super::sixteen!(|t| {
            let lo = _mm512_castsi256_si512(_mm256_loadu_si256(a[t].as_ptr().cast()));
            let v = _mm512_inserti64x4::<1>(lo, _mm256_loadu_si256(b[t].as_ptr().cast()));
            [
                W16(_mm512_cvtepi32_ps(_mm512_and_si512(v, m))),
                W16(_mm512_cvtepi32_ps(_mm512_and_si512(_mm512_srli_epi32::<8>(v), m))),
                W16(_mm512_cvtepi32_ps(_mm512_and_si512(_mm512_srli_epi32::<16>(v), m))),
            ]
        })
    }
}

/// The blocks of the kernel's result, as the AVX2 build's `blocks` (a table permute maps
/// positions to indices).
#[inline(always)]
fn blocks((w0, w1, pos): (W16, W16, [W16; 16])) -> [[u8; 8]; 2 * LANES] {
    // SAFETY: see `W16`; each store is 64 bytes into a `[u32; 16]`.
    unsafe {
        let lut = _mm512_setr_epi32(0, 2, 3, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0);
        let mut bits = _mm512_setzero_si512();
        for p in pos.iter().rev() {
            let idx = _mm512_permutexvar_epi32(_mm512_cvttps_epi32(p.0), lut);
            bits = _mm512_or_si512(_mm512_slli_epi32::<2>(bits), idx);
        }
        let words =
            _mm512_or_si512(_mm512_cvttps_epi32(w0.0), _mm512_slli_epi32::<16>(_mm512_cvttps_epi32(w1.0)));
        let (mut w, mut b) = ([0u32; 2 * LANES], [0u32; 2 * LANES]);
        _mm512_storeu_si512(w.as_mut_ptr().cast(), words);
        _mm512_storeu_si512(b.as_mut_ptr().cast(), bits);
        let mut out = [[0u8; 8]; 2 * LANES];
        for (l, o) in out.iter_mut().enumerate() {
            *o = (w[l] as u64 | (b[l] as u64) << 32).to_le_bytes();
        }
        out
    }
}

/// Encodes the blocks of two lane groups (`a`'s lanes first), `refines` as for
/// `super::kernel`.
pub(super) fn kernel_group16(
    _: Avx512,
    a: &[[u32; LANES]; 16],
    b: &[[u32; LANES]; 16],
    refines: usize,
) -> [[u8; 8]; 2 * LANES] {
    with_avx512! {
        unsafe fn run(a: &[[u32; LANES]; 16], b: &[[u32; LANES]; 16], refines: usize) -> [[u8; 8]; 2 * LANES] {
            blocks(super::kernel(&texels(a, b), refines))
        }
    }
    // SAFETY: the token proves the CPU has AVX-512F (and AVX2, FMA).
    unsafe { run(a, b, refines) }
}
