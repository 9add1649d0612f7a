//! The lane operations in AVX2 intrinsics (8-lane nodes in `__m256`, 4-lane packets in
//! `__m128`), the x86-64-v3 twin of `super::Portable` (the same IEEE operations in the same
//! order: the same bits; `ray/tests.rs` compares them), and the traversals compiled for
//! x86-64-v3 around them. [`Avx2`] is only constructed with an [`X86_64V3`] token, and only used
//! inside functions compiled with those features (or inlined into them).

use super::{Best, Lanes, Node, Packet, RayPre, WideBvh, BUNDLE, PACKET, WIDTH};
use crate::simd::{with_x86_64_v3, X86_64V3};
use std::arch::x86_64::*;

/// `super::occluded` on the AVX2 lanes, compiled for x86-64-v3.
#[inline]
pub(in crate::ray) fn occluded(v3: X86_64V3, bvh: &WideBvh, ray: RayPre, tmax: f32, skip: u32) -> bool {
    with_x86_64_v3! {
        unsafe fn run(v3: X86_64V3, bvh: &WideBvh, ray: RayPre, tmax: f32, skip: u32) -> bool {
            let k = Avx2::new(v3, ray);
            super::with_stack(bvh.stack_capacity, |s| super::occluded(bvh, &k, tmax, skip, s))
        }
    }
    // SAFETY: the token proves the CPU has x86-64-v3.
    unsafe { run(v3, bvh, ray, tmax, skip) }
}

/// `super::occluded_bundle` on the AVX2 lanes, compiled for x86-64-v3.
#[inline]
pub(in crate::ray) fn occluded_bundle(
    v3: X86_64V3,
    bvh: &WideBvh,
    origins: &[[f32; BUNDLE]; 3],
    dirs: &[[f32; BUNDLE]; 3],
    skips: &[u32; BUNDLE],
    count: usize,
    tmax: f32,
) -> u32 {
    with_x86_64_v3! {
        #[allow(clippy::too_many_arguments)]
        unsafe fn run(
            v3: X86_64V3,
            bvh: &WideBvh,
            origins: &[[f32; BUNDLE]; 3],
            dirs: &[[f32; BUNDLE]; 3],
            skips: &[u32; BUNDLE],
            count: usize,
            tmax: f32,
        ) -> u32 {
            // The closures are written here so that they are compiled with this function's
            // features.
            super::with_stack(bvh.stack_capacity, |s| {
                super::occluded_bundle(bvh, origins, dirs, skips, count, tmax, |r| Avx2::new(v3, r), s)
            })
        }
    }
    // SAFETY: the token proves the CPU has x86-64-v3.
    unsafe { run(v3, bvh, origins, dirs, skips, count, tmax) }
}

/// `super::closest` on the AVX2 lanes (through `super::closest_inline`), compiled for
/// x86-64-v3.
#[inline]
pub(in crate::ray) fn closest(
    v3: X86_64V3,
    bvh: &WideBvh,
    ray: RayPre,
    tmax: f32,
    accept: &mut impl FnMut(u32) -> bool,
) -> Best {
    with_x86_64_v3! {
        unsafe fn run(
            v3: X86_64V3,
            bvh: &WideBvh,
            ray: RayPre,
            tmax: f32,
            accept: &mut impl FnMut(u32) -> bool,
        ) -> Best {
            super::closest_inline(bvh, ray, tmax, accept, Some(v3))
        }
    }
    // SAFETY: the token proves the CPU has x86-64-v3.
    unsafe { run(v3, bvh, ray, tmax, accept) }
}

/// The ray's values broadcast across lanes.
pub(in crate::ray) struct Avx2 {
    ray: RayPre,
    o8: [__m256; 3],
    inv8: [__m256; 3],
    o4: [__m128; 3],
    d4: [__m128; 3],
}

impl Avx2 {
    /// The lanes of `ray`.
    #[inline(always)]
    pub fn new(_: X86_64V3, ray: RayPre) -> Avx2 {
        // SAFETY: the token proves the CPU has AVX2.
        unsafe {
            // Written out, not with `map`: the closures would be functions of their own,
            // compiled without AVX, and the broadcasts would become calls.
            let [ox, oy, oz] = ray.o;
            let [ix, iy, iz] = ray.inv;
            let [dx, dy, dz] = ray.d;
            Avx2 {
                ray,
                o8: [_mm256_set1_ps(ox), _mm256_set1_ps(oy), _mm256_set1_ps(oz)],
                inv8: [_mm256_set1_ps(ix), _mm256_set1_ps(iy), _mm256_set1_ps(iz)],
                o4: [_mm_set1_ps(ox), _mm_set1_ps(oy), _mm_set1_ps(oz)],
                d4: [_mm_set1_ps(dx), _mm_set1_ps(dy), _mm_set1_ps(dz)],
            }
        }
    }
}

impl Lanes for Avx2 {
    #[inline(always)]
    fn node(&self, node: &Node, tmax: f32, tn: &mut [f32; WIDTH]) -> u32 {
        // SAFETY: an `Avx2` exists only on CPUs with AVX2 (`Avx2::new` takes the token);
        // `Node` is 32-byte aligned.
        unsafe {
            let p = node.planes.as_ptr() as *const f32;
            let r = &self.ray;
            let mut t0 = _mm256_setzero_ps();
            let mut t1 = _mm256_set1_ps(tmax);
            for a in (0..3).rev() {
                let n = _mm256_load_ps(p.add(r.near[a] * WIDTH));
                let f = _mm256_load_ps(p.add((r.near[a] ^ 1) * WIDTH));
                let n = _mm256_mul_ps(_mm256_sub_ps(n, self.o8[a]), self.inv8[a]);
                let f = _mm256_mul_ps(_mm256_sub_ps(f, self.o8[a]), self.inv8[a]);
                t0 = _mm256_max_ps(n, t0);
                t1 = _mm256_min_ps(f, t1);
            }
            _mm256_storeu_ps(tn.as_mut_ptr(), t0);
            _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(t0, t1)) as u32
        }
    }

    #[inline(always)]
    fn packet_any(&self, p: &Packet, tmax: f32, skip: u32) -> u32 {
        // SAFETY: as in `node`; `Packet` is 16-byte aligned.
        unsafe {
            let (m, t) = self.packet(p);
            if m == 0 {
                return 0;
            }
            let lt = _mm_cmp_ps::<_CMP_LT_OQ>(t, _mm_set1_ps(tmax));
            let ids = _mm_load_si128(p.id.as_ptr() as *const __m128i);
            let same = _mm_castsi128_ps(_mm_cmpeq_epi32(ids, _mm_set1_epi32(skip as i32)));
            m & _mm_movemask_ps(_mm_andnot_ps(same, lt)) as u32
        }
    }

    #[inline(always)]
    fn packet_closest_uv(
        &self,
        p: &Packet,
        tmax: f32,
        t: &mut [f32; PACKET],
        uva: &mut [[f32; PACKET]; 3],
    ) -> u32 {
        // SAFETY: as in `packet_any`.
        unsafe {
            let (m, tv, u, v, abs) = self.packet_parts(p);
            if m == 0 {
                return 0;
            }
            _mm_storeu_ps(t.as_mut_ptr(), tv);
            _mm_storeu_ps(uva[0].as_mut_ptr(), u);
            _mm_storeu_ps(uva[1].as_mut_ptr(), v);
            _mm_storeu_ps(uva[2].as_mut_ptr(), abs);
            m & _mm_movemask_ps(_mm_cmp_ps::<_CMP_LE_OQ>(tv, _mm_set1_ps(tmax))) as u32
        }
    }

    #[inline(always)]
    fn packet_closest(&self, p: &Packet, tmax: f32, t: &mut [f32; PACKET]) -> u32 {
        // SAFETY: as in `packet_any`.
        unsafe {
            let (m, tv) = self.packet(p);
            if m == 0 {
                return 0;
            }
            _mm_storeu_ps(t.as_mut_ptr(), tv);
            m & _mm_movemask_ps(_mm_cmp_ps::<_CMP_LE_OQ>(tv, _mm_set1_ps(tmax))) as u32
        }
    }
}

impl Avx2 {
    /// The lanes the ray crosses (any `t > 0`) and their `t` (meaningful in those lanes).
    /// Safety: as every method of an `Avx2` (it exists only on CPUs with AVX2).
    #[inline(always)]
    unsafe fn packet(&self, p: &Packet) -> (u32, __m128) {
        // SAFETY: see above.
        let (m, t, _, _, _) = unsafe { self.packet_parts(p) };
        (m, t)
    }

    /// [`Avx2::packet`] and the lanes' `U`, `V` and `|den|` (meaningful where crossed).
    #[inline(always)]
    unsafe fn packet_parts(&self, p: &Packet) -> (u32, __m128, __m128, __m128, __m128) {
        // SAFETY: an `Avx2` exists only on CPUs with AVX2; `Packet` is 16-byte aligned.
        unsafe {
            let ld = |a: &[f32; PACKET]| _mm_load_ps(a.as_ptr());
            let [ox, oy, oz] = self.o4;
            let [dx, dy, dz] = self.d4;
            let cx = _mm_sub_ps(ld(&p.v0[0]), ox);
            let cy = _mm_sub_ps(ld(&p.v0[1]), oy);
            let cz = _mm_sub_ps(ld(&p.v0[2]), oz);
            let rx = _mm_sub_ps(_mm_mul_ps(cy, dz), _mm_mul_ps(cz, dy));
            let ry = _mm_sub_ps(_mm_mul_ps(cz, dx), _mm_mul_ps(cx, dz));
            let rz = _mm_sub_ps(_mm_mul_ps(cx, dy), _mm_mul_ps(cy, dx));
            let (nx, ny, nz) = (ld(&p.ng[0]), ld(&p.ng[1]), ld(&p.ng[2]));
            let dot = |ax: __m128, ay: __m128, az: __m128, bx: __m128, by: __m128, bz: __m128| {
                _mm_add_ps(_mm_add_ps(_mm_mul_ps(ax, bx), _mm_mul_ps(ay, by)), _mm_mul_ps(az, bz))
            };
            let den = dot(nx, ny, nz, dx, dy, dz);
            let sign = _mm_set1_ps(-0.0);
            let s = _mm_and_ps(den, sign);
            let abs = _mm_andnot_ps(sign, den);
            let u = _mm_xor_ps(dot(ld(&p.e2[0]), ld(&p.e2[1]), ld(&p.e2[2]), rx, ry, rz), s);
            let v = _mm_xor_ps(dot(ld(&p.f1[0]), ld(&p.f1[1]), ld(&p.f1[2]), rx, ry, rz), s);
            let tt = _mm_xor_ps(dot(nx, ny, nz, cx, cy, cz), s);
            let zero = _mm_setzero_ps();
            let ok = _mm_and_ps(
                _mm_and_ps(_mm_cmp_ps::<_CMP_NEQ_UQ>(den, zero), _mm_cmp_ps::<_CMP_GE_OQ>(u, zero)),
                _mm_and_ps(
                    _mm_cmp_ps::<_CMP_GE_OQ>(v, zero),
                    _mm_and_ps(
                        _mm_cmp_ps::<_CMP_LE_OQ>(_mm_add_ps(u, v), abs),
                        _mm_cmp_ps::<_CMP_GT_OQ>(tt, zero),
                    ),
                ),
            );
            let m = _mm_movemask_ps(ok) as u32;
            if m == 0 {
                return (0, zero, zero, zero, zero);
            }
            (m, _mm_div_ps(tt, abs), u, v, abs)
        }
    }
}
