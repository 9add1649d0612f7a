//! Tangent-space shading of eight 1-spp samples at once on AVX2 lanes: every lane performs the
//! IEEE operations of [`Tracer::shade`] followed by the texel encoding of `bake_tile_impl`, in
//! the same order (glam's formulas written out lane-wise: products `a * b`, sums left to right,
//! `1.0 / sqrt` then a multiply to normalise; no FMA), so a lane's result has the same bits.

use super::{Traced, Tracer};
use crate::raster::TexelSample;
use crate::simd::X86_64V3;
use std::arch::x86_64::*;

type F = __m256;

/// Three coordinates of eight lanes.
#[derive(Clone, Copy)]
struct V {
    x: F,
    y: F,
    z: F,
}

// Every helper's safety condition: the CPU has AVX2. They are only called from `shade8`, which
// holds the token that proves it.
#[inline(always)]
unsafe fn add(a: F, b: F) -> F {
    // SAFETY: the CPU has AVX2 (see above).
    unsafe { _mm256_add_ps(a, b) }
}
#[inline(always)]
unsafe fn sub(a: F, b: F) -> F {
    // SAFETY: the CPU has AVX2 (see above).
    unsafe { _mm256_sub_ps(a, b) }
}
#[inline(always)]
unsafe fn mul(a: F, b: F) -> F {
    // SAFETY: the CPU has AVX2 (see above).
    unsafe { _mm256_mul_ps(a, b) }
}
#[inline(always)]
unsafe fn splat(v: f32) -> F {
    // SAFETY: the CPU has AVX2 (see above).
    unsafe { _mm256_set1_ps(v) }
}
/// `v * s` (glam `Vec3 * f32`).
#[inline(always)]
unsafe fn scale(v: V, s: F) -> V {
    // SAFETY: the CPU has AVX2 (see above).
    unsafe { V { x: mul(v.x, s), y: mul(v.y, s), z: mul(v.z, s) } }
}
#[inline(always)]
unsafe fn vadd(a: V, b: V) -> V {
    // SAFETY: the CPU has AVX2 (see above).
    unsafe { V { x: add(a.x, b.x), y: add(a.y, b.y), z: add(a.z, b.z) } }
}
/// glam `dot`: `(x·x' + y·y') + z·z'`.
#[inline(always)]
unsafe fn dot(a: V, b: V) -> F {
    // SAFETY: the CPU has AVX2 (see above).
    unsafe { add(add(mul(a.x, b.x), mul(a.y, b.y)), mul(a.z, b.z)) }
}
/// glam `cross`.
#[inline(always)]
unsafe fn cross(a: V, b: V) -> V {
    // SAFETY: the CPU has AVX2 (see above).
    unsafe {
        V {
            x: sub(mul(a.y, b.z), mul(b.y, a.z)),
            y: sub(mul(a.z, b.x), mul(b.z, a.x)),
            z: sub(mul(a.x, b.y), mul(b.x, a.y)),
        }
    }
}
/// glam `length`.
#[inline(always)]
unsafe fn length(a: V) -> F {
    // SAFETY: the CPU has AVX2 (see above).
    unsafe { _mm256_sqrt_ps(dot(a, a)) }
}
/// Lanes where `v` is finite (not NaN, not ±∞).
#[inline(always)]
unsafe fn finite(v: F) -> F {
    // SAFETY: the CPU has AVX2 (see above).
    unsafe { _mm256_cmp_ps::<_CMP_LT_OQ>(_mm256_andnot_ps(splat(-0.0), v), splat(f32::INFINITY)) }
}
/// glam `try_normalize`: the normalised vector, and the lanes where it is `Some`.
#[inline(always)]
unsafe fn try_normalize(v: V) -> (V, F) {
    // SAFETY: the CPU has AVX2 (see above).
    unsafe {
        let rcp = _mm256_div_ps(splat(1.0), length(v));
        let ok = _mm256_and_ps(finite(rcp), _mm256_cmp_ps::<_CMP_GT_OQ>(rcp, _mm256_setzero_ps()));
        (scale(v, rcp), ok)
    }
}
#[inline(always)]
unsafe fn splat3(x: f32, y: f32, z: f32) -> V {
    // SAFETY: the CPU has AVX2 (see above).
    unsafe { V { x: splat(x), y: splat(y), z: splat(z) } }
}
#[inline(always)]
unsafe fn ld(a: &[f32; 8]) -> F {
    // SAFETY: the CPU has AVX2 (see above).
    unsafe { _mm256_loadu_ps(a.as_ptr()) }
}
#[inline(always)]
unsafe fn vec(a: &[[f32; 8]; 3]) -> V {
    // SAFETY: the CPU has AVX2 (see above).
    unsafe { V { x: ld(&a[0]), y: ld(&a[1]), z: ld(&a[2]) } }
}
/// Lane `j` of each coordinate.
#[inline(always)]
unsafe fn lanes(v: V) -> [[f32; 8]; 3] {
    let mut out = [[0.0f32; 8]; 3];
    // SAFETY: the CPU has AVX2 (see above).
    unsafe {
        _mm256_storeu_ps(out[0].as_mut_ptr(), v.x);
        _mm256_storeu_ps(out[1].as_mut_ptr(), v.y);
        _mm256_storeu_ps(out[2].as_mut_ptr(), v.z);
    }
    out
}

/// The encoded texel colour of `samples[j]` (1 spp, tangent space, a high mesh with
/// normals) for every lane `j < samples.len() ≤ 8` whose bit is set in the returned mask:
/// lanes that hit and took no fallback (no vanishing interpolated normal, no degenerate
/// frame, no zero texel sum). The caller computes the other lanes the scalar way.
///
/// Inlined into the caller (compiled for x86-64-v3). `tracer.high` must have normals and
/// `tracer.low` normals and tangents (the caller's `lanes8` check), all meshes valid (indices
/// in range: indexing is checked).
#[inline(always)]
pub(super) fn shade8(
    _: X86_64V3,
    tracer: &Tracer,
    samples: &[TexelSample],
    traced: &[Traced],
) -> (u32, [[f32; 3]; 8]) {
    let (high, low) = (tracer.high, tracer.low);
    let high_normals = high.normals.as_deref().unwrap_or(&[]);
    let low_normals = low.normals.as_deref().unwrap_or(&[]);
    let low_tangents = low.tangents.as_deref().unwrap_or(&[]);
    let count = samples.len().min(traced.len()).min(8);
    // Gather the lanes' inputs (missed or unused lanes read triangle 0 and are masked out).
    let mut hit = 0u32;
    let mut hb = [[0.0f32; 8]; 3];
    let mut lb = [[0.0f32; 8]; 3];
    let mut hn = [[[0.0f32; 8]; 3]; 3];
    let mut ln = [[[0.0f32; 8]; 3]; 3];
    let mut lt = [[[0.0f32; 8]; 4]; 3];
    // Usually every lane lies on one low triangle (a tile of a large face): its corners are
    // then read once and broadcast.
    let mut low_tri = u32::MAX;
    let mut one_low = true;
    for j in 0..count {
        if traced[j].triangle != u32::MAX {
            let t = samples[j].triangle;
            if low_tri == u32::MAX {
                low_tri = t;
            } else if t != low_tri {
                one_low = false;
            }
        }
    }
    if low_tri == u32::MAX {
        return (0, [[0.0; 3]; 8]);
    }
    for j in 0..count {
        let (s, r) = (&samples[j], &traced[j]);
        if r.triangle == u32::MAX {
            continue;
        }
        hit |= 1 << j;
        let hi = high.indices[r.triangle as usize];
        for c in 0..3 {
            hb[c][j] = r.barycentrics[c];
            lb[c][j] = s.barycentrics[c];
            let h = high_normals[hi[c] as usize];
            (hn[c][0][j], hn[c][1][j], hn[c][2][j]) = (h.x, h.y, h.z);
        }
        if !one_low {
            let li = low.indices[s.triangle as usize];
            for c in 0..3 {
                let (n, t) = (low_normals[li[c] as usize], low_tangents[li[c] as usize]);
                (ln[c][0][j], ln[c][1][j], ln[c][2][j]) = (n.x, n.y, n.z);
                (lt[c][0][j], lt[c][1][j], lt[c][2][j], lt[c][3][j]) = (t.x, t.y, t.z, t.w);
            }
        }
    }
    // SAFETY: the token proves the CPU has AVX2; every helper needs only that.
    unsafe {
        // The low corners' normals (xyz) and tangents (xyzw), per corner.
        let (lnv, ltv, ltw): ([V; 3], [V; 3], [F; 3]) = if one_low {
            let li = low.indices[low_tri as usize];
            let n = |c: usize| low_normals[li[c] as usize];
            let t = |c: usize| low_tangents[li[c] as usize];
            let (n0, n1, n2, t0, t1, t2) = (n(0), n(1), n(2), t(0), t(1), t(2));
            (
                [splat3(n0.x, n0.y, n0.z), splat3(n1.x, n1.y, n1.z), splat3(n2.x, n2.y, n2.z)],
                [splat3(t0.x, t0.y, t0.z), splat3(t1.x, t1.y, t1.z), splat3(t2.x, t2.y, t2.z)],
                [splat(t0.w), splat(t1.w), splat(t2.w)],
            )
        } else {
            (
                [vec(&ln[0]), vec(&ln[1]), vec(&ln[2])],
                [
                    V { x: ld(&lt[0][0]), y: ld(&lt[0][1]), z: ld(&lt[0][2]) },
                    V { x: ld(&lt[1][0]), y: ld(&lt[1][1]), z: ld(&lt[1][2]) },
                    V { x: ld(&lt[2][0]), y: ld(&lt[2][1]), z: ld(&lt[2][2]) },
                ],
                [ld(&lt[0][3]), ld(&lt[1][3]), ld(&lt[2][3])],
            )
        };
        let (hb, lb) = ([ld(&hb[0]), ld(&hb[1]), ld(&hb[2])], [ld(&lb[0]), ld(&lb[1]), ld(&lb[2])]);
        // High normal: `normals::interpolate` (`(n0·b0 + n1·b1) + n2·b2`, normalised).
        let h = vadd(vadd(scale(vec(&hn[0]), hb[0]), scale(vec(&hn[1]), hb[1])), scale(vec(&hn[2]), hb[2]));
        let (world, ok_high) = try_normalize(h);
        // Frame: `TangentFrame::at` / `TangentFrame::new`.
        let n = vadd(vadd(scale(lnv[0], lb[0]), scale(lnv[1], lb[1])), scale(lnv[2], lb[2]));
        let t = vadd(vadd(scale(ltv[0], lb[0]), scale(ltv[1], lb[1])), scale(ltv[2], lb[2]));
        let tw = add(add(mul(ltw[0], lb[0]), mul(ltw[1], lb[1])), mul(ltw[2], lb[2]));
        let negative = _mm256_cmp_ps::<_CMP_LT_OQ>(tw, _mm256_setzero_ps());
        let sign = _mm256_blendv_ps(splat(1.0), splat(-1.0), negative);
        let b = scale(cross(n, t), sign);
        // `TangentFrame::encode`.
        let c0 = cross(b, n);
        let c1 = cross(n, t);
        let c2 = cross(t, b);
        let det = dot(t, c0);
        let sc = mul(mul(length(t), length(b)), length(n));
        let abs_det = _mm256_andnot_ps(splat(-0.0), det);
        let ok_frame = _mm256_and_ps(
            _mm256_and_ps(finite(det), finite(sc)),
            _mm256_and_ps(
                _mm256_cmp_ps::<_CMP_NEQ_UQ>(sc, _mm256_setzero_ps()),
                _mm256_cmp_ps::<_CMP_GT_OQ>(abs_det, mul(splat(1e-6), sc)),
            ),
        );
        let inv_det = _mm256_div_ps(splat(1.0), det);
        let (r0, r1, r2) = (scale(c0, inv_det), scale(c1, inv_det), scale(c2, inv_det));
        let (ts, ok_ts) = try_normalize(V { x: dot(r0, world), y: dot(r1, world), z: dot(r2, world) });
        // The texel: `Vec3::ZERO + value`, normalised, +Y flipped for DirectX, `0.5·v + 0.5`.
        let zero = _mm256_setzero_ps();
        let (mut tex, ok_tex) =
            try_normalize(V { x: add(zero, ts.x), y: add(zero, ts.y), z: add(zero, ts.z) });
        if tracer.opts.y_down {
            tex.y = _mm256_xor_ps(tex.y, splat(-0.0));
        }
        let half = splat(0.5);
        let rgb = V {
            x: add(mul(tex.x, half), half),
            y: add(mul(tex.y, half), half),
            z: add(mul(tex.z, half), half),
        };
        let ok = _mm256_and_ps(_mm256_and_ps(ok_high, ok_frame), _mm256_and_ps(ok_ts, ok_tex));
        let mask = hit & _mm256_movemask_ps(ok) as u32;
        let c = lanes(rgb);
        let mut out = [[0.0f32; 3]; 8];
        for j in 0..8 {
            out[j] = [c[0][j], c[1][j], c[2][j]];
        }
        (mask, out)
    }
}
