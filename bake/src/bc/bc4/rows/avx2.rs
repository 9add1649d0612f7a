//! The BC4 row encoder's x86-64-v3 build (`super::encode_row`; the module doc there describes
//! it): two blocks per `__m256i`, one per 128-bit lane, 16 values as bytes. The same bytes as
//! the portable `super::encode_values`, compared by the tests beside it.

use super::{Fit, INDEX_OF_POSITION};
use crate::bc::{BlockSlots, LevelRow};
use crate::simd::{with_x86_64_v3, X86_64V3};
use std::arch::x86_64::*;

/// The kernel's modes (`super::Fit` as a const parameter, so that each mode's row loop is
/// compiled on its own).
const MINMAX: u8 = 0;
const REFIT: u8 = 1;
const INSET: u8 = 2;

/// `super::encode_row` on the x86-64-v3 kernel (same arguments and checks).
pub(super) fn encode_row(_: X86_64V3, row: LevelRow, channel: usize, fit: Fit, slots: BlockSlots) {
    // `LevelRow::new` and `BlockSlots::new` checked the sizes; with these they bound every read
    // and write of the kernel.
    assert!(row.rgba.len() == row.w * row.h * 4 && row.by * 4 < row.h && channel < 4);
    assert!(slots.offset + 8 <= slots.stride && slots.out.len() >= row.blocks() * slots.stride);
    // SAFETY: the token proves the CPU has x86-64-v3; the asserts bound every read and write.
    unsafe {
        match fit {
            Fit::MinMax => encode_row_v3::<MINMAX>(row, channel, slots),
            Fit::Refit => encode_row_v3::<REFIT>(row, channel, slots),
            Fit::Inset => encode_row_v3::<INSET>(row, channel, slots),
        }
    }
}

with_x86_64_v3! {

/// Per lane of two registers `a`, `b`: the minimum and the maximum of its 16 bytes, each
/// broadcast to all 16 bytes (`(lo_a, hi_a, lo_b, hi_b)`).
#[inline]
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
unsafe fn positions(v: __m256i, lo: __m256i, hi: __m256i) -> __m256i {
    let u = _mm256_xor_si256(_mm256_sub_epi8(v, lo), _mm256_set1_epi8(-128));
    positions_of(u, _mm256_sub_epi8(hi, lo), _mm256_setzero_si256())
}

/// [`Fit::Inset`](super::Fit::Inset) of one register, `lo`, `hi` broadcast per lane: the
/// positions of the values clamped to `lo + d ..= hi − d` (`d = (hi − lo) >> 5`), `d`
/// (broadcast), and the bit mask of the positions strictly inside (bits 0..16: lane 0,
/// 16..32: lane 1; a block without one keeps `lo`, `hi`).
#[inline]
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
unsafe fn encode_group<const MODE: u8>(v: &[__m256i; 4]) -> [__m256i; 2] {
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
unsafe fn encode_row_v3<const MODE: u8>(row: LevelRow, channel: usize, slots: BlockSlots) {
    let LevelRow { rgba, w, h, by } = row;
    let BlockSlots { out, stride, offset } = slots;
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

}

/// The kernel on arbitrary value blocks (eight at a time), for the tests.
#[cfg(test)]
pub(super) fn encode_blocks(_: X86_64V3, blocks: &[[u8; 16]], fit: Fit) -> Vec<[u8; 8]> {
    let mut out = Vec::new();
    for group in blocks.chunks(8) {
        let at = |k: usize| group.get(k).unwrap_or(&group[0]);
        let mut bytes = [0u8; 64];
        // SAFETY: the token proves x86-64-v3; 16-byte loads of 16-byte arrays, 32-byte stores to 64 bytes.
        unsafe {
            let mut v = [_mm256_setzero_si256(); 4];
            for (i, v) in v.iter_mut().enumerate() {
                *v = _mm256_setr_m128i(
                    _mm_loadu_si128(at(2 * i).as_ptr().cast()),
                    _mm_loadu_si128(at(2 * i + 1).as_ptr().cast()),
                );
            }
            let r = match fit {
                Fit::MinMax => encode_group::<MINMAX>(&v),
                Fit::Refit => encode_group::<REFIT>(&v),
                Fit::Inset => encode_group::<INSET>(&v),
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
