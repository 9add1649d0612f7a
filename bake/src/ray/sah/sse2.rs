//! The binned SAH builder's bin lookups (`super::Binner`) in SSE2 intrinsics: the twin of
//! `super::bins_portable`, equal to it on every input (NaN and out-of-range lanes included; the
//! tests compare them). SSE2 is part of the x86-64 baseline, so no run-time check is needed.

use super::BINS;
use glam::Vec3A;
use std::arch::x86_64::*;

/// `⌊v⌋` per axis clamped to `0..BINS`, a NaN lane giving 0.
#[inline(always)]
pub(super) fn bins(v: Vec3A) -> [usize; 3] {
    let v: __m128 = v.into();
    // SAFETY: SSE2 is part of the x86-64 baseline.
    unsafe {
        // `max` before `min`: maxps returns its second operand (0) for a NaN lane.
        let v = _mm_min_ps(_mm_max_ps(v, _mm_setzero_ps()), _mm_set1_ps((BINS - 1) as f32));
        let k = _mm_cvttps_epi32(v);
        [
            _mm_cvtsi128_si32(k) as usize,
            _mm_cvtsi128_si32(_mm_shuffle_epi32::<0b01>(k)) as usize,
            _mm_cvtsi128_si32(_mm_shuffle_epi32::<0b10>(k)) as usize,
        ]
    }
}

/// Whether `bins(v)[a] < k`, without the round trip of the indices through memory.
#[inline(always)]
pub(super) fn below(v: Vec3A, a: usize, k: usize) -> bool {
    let v: __m128 = v.into();
    // SAFETY: SSE2 is part of the x86-64 baseline.
    unsafe {
        let v = _mm_min_ps(_mm_max_ps(v, _mm_setzero_ps()), _mm_set1_ps((BINS - 1) as f32));
        let lt = _mm_cmplt_epi32(_mm_cvttps_epi32(v), _mm_set1_epi32(k as i32));
        (_mm_movemask_ps(_mm_castsi128_ps(lt)) >> a) & 1 != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sse2_bins_equal_the_portable_bins_on_every_kind_of_lane() {
        let special = [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            -1.0,
            -0.0,
            0.0,
            0.999_999,
            1.0,
            7.5,
            (BINS - 1) as f32,
            BINS as f32,
            1e30,
        ];
        let mut rng = crate::test_rng::XorShift32(0x9e37_79b9);
        let mut next = || (rng.next() >> 8) as f32 / (1 << 24) as f32 * 20.0 - 2.0;
        let mut values: Vec<f32> = special.to_vec();
        values.extend((0..200).map(|_| next()));
        for (i, &x) in values.iter().enumerate() {
            let v = Vec3A::new(x, values[(i * 7 + 3) % values.len()], values[(i * 13 + 5) % values.len()]);
            let want = super::super::bins_portable(v);
            assert_eq!(bins(v), want, "{v:?}");
            for (a, &bin) in want.iter().enumerate() {
                for k in 0..=BINS {
                    assert_eq!(below(v, a, k), bin < k, "{v:?} axis {a} k {k}");
                }
            }
        }
    }
}
