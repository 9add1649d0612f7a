//! BC7 partition ranking, eight partitions per step: the estimated error of each of the 64
//! partitions of the 2- or 3-subset modes, for palettes of 4 and of 8 entries.
//!
//! Per partition and subset: the moments of its texels (count, sums, the ten channel
//! products), the covariance, the principal axis by four power-iteration steps (scaled by the
//! largest component) and the Rayleigh quotient; the cost is each subset's residual off its
//! axis (trace − eigenvalue) plus the squared error of snapping its texels' positions along
//! the axis to 4 (8) values spread evenly between the extreme positions. See the encoder's
//! notes in `bc7.rs` for why the second term is there (collinear edge blocks).
//!
//! Structure of arrays: lane `l` of every [`R8`] is partition `8g + l` of group `g`; a texel's
//! subset membership is a per-lane bit mask from the specification's partition tables, so each
//! step is one vector operation for eight partitions. Subset 0's moments are the block's minus
//! those of the other subsets: every moment is an integer below 2^24, so all of these sums
//! and differences are exact in `f32`, and the results are those of summing each subset's
//! texels in order. Every other step is an IEEE element-wise operation (Rust never fuses
//! `a * b + c`), so the portable build and the x86-64-v3 build (chosen at run time,
//! `simd::compile_twice!`) give the same bits.
//!
//! Cost per block: 8 kernel calls per mode family (2 or 3 subsets) instead of 64 scalar
//! partition evaluations.

use super::{PARTITIONS2, PARTITIONS3};

/// Partitions per kernel step.
const LANES: usize = 8;

/// Eight `f32` lanes, one partition each. (Kept apart from BC1's `F8`: see there.)
#[derive(Clone, Copy)]
#[repr(align(32))]
struct R8([f32; LANES]);

/// Per-lane bit mask: all ones (member) or zero.
type Mask = [u32; LANES];

macro_rules! r8_binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl std::ops::$tr for R8 {
            type Output = R8;
            #[inline(always)]
            fn $f(self, o: R8) -> R8 {
                let mut r = [0f32; LANES];
                for l in 0..LANES {
                    r[l] = self.0[l] $op o.0[l];
                }
                R8(r)
            }
        }
    };
}
r8_binop!(Add, add, +);
r8_binop!(Sub, sub, -);
r8_binop!(Mul, mul, *);
r8_binop!(Div, div, /);

impl R8 {
    #[inline(always)]
    fn splat(v: f32) -> R8 {
        R8([v; LANES])
    }
    /// The value where `m` is set, +0 elsewhere.
    #[inline(always)]
    fn and(self, m: &Mask) -> R8 {
        let mut r = [0f32; LANES];
        for l in 0..LANES {
            r[l] = f32::from_bits(self.0[l].to_bits() & m[l]);
        }
        R8(r)
    }
    /// `m ? a : b` per lane.
    #[inline(always)]
    fn select(m: &Mask, a: R8, b: R8) -> R8 {
        let mut r = [0f32; LANES];
        for l in 0..LANES {
            r[l] = f32::from_bits((a.0[l].to_bits() & m[l]) | (b.0[l].to_bits() & !m[l]));
        }
        R8(r)
    }
    #[inline(always)]
    fn gt(self, o: R8) -> Mask {
        let mut m = [0u32; LANES];
        for l in 0..LANES {
            m[l] = if self.0[l] > o.0[l] { !0 } else { 0 };
        }
        m
    }
    #[inline(always)]
    fn lt(self, o: R8) -> Mask {
        o.gt(self)
    }
    #[inline(always)]
    fn eq(self, o: R8) -> Mask {
        let mut m = [0u32; LANES];
        for l in 0..LANES {
            m[l] = if self.0[l] == o.0[l] { !0 } else { 0 };
        }
        m
    }
    /// `self < o ? self : o` per lane.
    #[inline(always)]
    fn min(self, o: R8) -> R8 {
        R8::select(&self.lt(o), self, o)
    }
    /// `self > o ? self : o` per lane.
    #[inline(always)]
    fn max(self, o: R8) -> R8 {
        R8::select(&self.gt(o), self, o)
    }
    #[inline(always)]
    fn abs(self) -> R8 {
        let mut r = [0f32; LANES];
        for l in 0..LANES {
            r[l] = f32::from_bits(self.0[l].to_bits() & 0x7fff_ffff);
        }
        R8(r)
    }
    #[inline(always)]
    fn sqrt(self) -> R8 {
        let mut r = [0f32; LANES];
        for l in 0..LANES {
            r[l] = self.0[l].sqrt();
        }
        R8(r)
    }
    /// Truncation toward zero of values first clamped to `0..=16` (NaN → 0): what `as i32`
    /// gives for the snapping positions (0 ..= 7.5 + rounding), in one instruction.
    #[inline(always)]
    fn trunc_small(self) -> R8 {
        let mut r = [0f32; LANES];
        for l in 0..LANES {
            let v = self.0[l];
            let v = if v > 0.0 { v } else { 0.0 };
            let v = if v < 16.0 { v } else { 16.0 };
            r[l] = crate::simd::trunc_clamped::<16>(v);
        }
        R8(r)
    }
}

/// Whether channel product `q` (`aa, ab, ac, ad, bb, bc, bd, cc, cd, dd`) is of channels
/// below `NC`.
#[inline(always)]
const fn uses<const NC: usize>(q: usize) -> bool {
    NC == 4 || !matches!(q, 3 | 6 | 8 | 9)
}

#[inline(always)]
fn or(a: &Mask, b: &Mask) -> Mask {
    std::array::from_fn(|l| a[l] | b[l])
}

/// Membership masks: `[group][texel][subset]`, lane `l` = partition `8 * group + l`.
type Members = [[[Mask; 3]; 16]; 8];

const fn members(subsets: usize) -> Members {
    let mut m = [[[[0u32; LANES]; 3]; 16]; 8];
    let mut p = 0;
    while p < 64 {
        let mut t = 0;
        while t < 16 {
            let s = if subsets == 2 {
                (PARTITIONS2[p] >> t) as usize & 1
            } else {
                (PARTITIONS3[p] >> (2 * t)) as usize & 3
            };
            m[p / LANES][t][s][p % LANES] = !0;
            t += 1;
        }
        p += 1;
    }
    m
}

static MEMBERS2: Members = members(2);
static MEMBERS3: Members = members(3);

/// A block's texels with their ten channel products (`aa, ab, ac, ad, bb, …, dd`) and their
/// sums over all sixteen.
pub(super) struct Moments {
    x: [[f32; 4]; 16],
    prod: [[f32; 10]; 16],
    s1: [f32; 4],
    s2: [f32; 10],
}

impl Moments {
    pub(super) fn new(x: &[[f32; 4]; 16]) -> Moments {
        let prod: [[f32; 10]; 16] = x.map(|p| {
            let mut q = [0f32; 10];
            let mut k = 0;
            for a in 0..4 {
                for b in a..4 {
                    q[k] = p[a] * p[b];
                    k += 1;
                }
            }
            q
        });
        let mut s1 = [0f32; 4];
        let mut s2 = [0f32; 10];
        for t in 0..16 {
            for a in 0..4 {
                s1[a] += x[t][a];
            }
            for k in 0..10 {
                s2[k] += prod[t][k];
            }
        }
        Moments { x: *x, prod, s1, s2 }
    }
}

crate::simd::compile_twice! {
    /// The ranking costs `[4 entries, 8 entries]` of all 64 partitions of the `subsets`-subset
    /// (2 or 3) modes (3 subsets: the 8-entry cost of partitions 16-63, which no mode has, is
    /// +∞); `opaque`: every texel has alpha 255 (the alpha row of every covariance is zero, so
    /// the power iteration runs on the 3×3 colour part: the same bits, fewer steps).
    pub(super) fn partition_costs(m: &Moments, subsets: usize, opaque: bool) -> [[f32; 2]; 64] = costs_body;
}

/// [`partition_costs`] without run-time dispatch (the reference the tests compare with).
#[cfg(test)]
fn costs_portable(m: &Moments, subsets: usize, opaque: bool) -> [[f32; 2]; 64] {
    costs_body(m, subsets, opaque)
}

#[inline(always)]
fn costs_body(m: &Moments, subsets: usize, opaque: bool) -> [[f32; 2]; 64] {
    let mut out = [[0f32; 2]; 64];
    for g in 0..8 {
        // Mode 0, the one 3-subset mode with 8-entry palettes, has only partitions 0-15.
        let eight = subsets == 2 || g < 2;
        let c = match (subsets, opaque) {
            (2, true) => group::<2, 3>(m, &MEMBERS2[g], eight),
            (2, false) => group::<2, 4>(m, &MEMBERS2[g], eight),
            (_, true) => group::<3, 3>(m, &MEMBERS3[g], eight),
            (_, false) => group::<3, 4>(m, &MEMBERS3[g], eight),
        };
        for l in 0..LANES {
            out[g * LANES + l] = [c[0].0[l], c[1].0[l]];
        }
    }
    out
}

/// Costs of one group of eight partitions with `S` subsets, the 8-entry one only if `eight`
/// (+∞ otherwise); moments, covariance and power iteration on `NC` channels (3: the texels
/// are opaque, whose alpha terms are all zero: leaving them out gives the same bits).
#[inline(always)]
fn group<const S: usize, const NC: usize>(m: &Moments, mem: &[[Mask; 3]; 16], eight: bool) -> [R8; 2] {
    let zero = R8::splat(0.0);
    // Moments of subsets 1.. by masks, subset 0 by difference (exact: integers < 2^24).
    let mut n = [zero; 3];
    let mut s1 = [[zero; 4]; 3];
    let mut s2 = [[zero; 10]; 3];
    for t in 0..16 {
        for s in 1..S {
            let k = &mem[t][s];
            n[s] = n[s] + R8::splat(1.0).and(k);
            for a in 0..NC {
                s1[s][a] = s1[s][a] + R8::splat(m.x[t][a]).and(k);
            }
            for q in 0..10 {
                if uses::<NC>(q) {
                    s2[s][q] = s2[s][q] + R8::splat(m.prod[t][q]).and(k);
                }
            }
        }
    }
    n[0] = R8::splat(16.0);
    for a in 0..4 {
        s1[0][a] = R8::splat(m.s1[a]);
    }
    for q in 0..10 {
        s2[0][q] = R8::splat(m.s2[q]);
    }
    for s in 1..S {
        n[0] = n[0] - n[s];
        for a in 0..NC {
            s1[0][a] = s1[0][a] - s1[s][a];
        }
        for q in 0..10 {
            if uses::<NC>(q) {
                s2[0][q] = s2[0][q] - s2[s][q];
            }
        }
    }
    let mut mean = [[zero; 4]; 3];
    let mut axis = [[zero; 4]; 3];
    let mut total = zero;
    for s in 0..S {
        let mut cov = [[zero; 4]; 4];
        let mut trace = zero;
        let mut q = 0;
        for a in 0..NC {
            mean[s][a] = s1[s][a] / n[s];
            for b in a..4 {
                // Without alpha (NC = 3) the alpha row stays zero, as it is for opaque texels.
                if b < NC {
                    cov[a][b] = s2[s][q] - s1[s][a] * s1[s][b] / n[s];
                    cov[b][a] = cov[a][b];
                }
                q += 1;
            }
            trace = trace + cov[a][a];
        }
        let (v, lambda) = rank_axis::<NC>(&cov);
        axis[s] = v;
        // Every subset of every partition has a texel (its anchor): no empty subsets.
        total = total + (trace - lambda).max(zero);
    }
    // Positions along each texel's subset axis, and each subset's extremes.
    let mut proj = [zero; 16];
    let mut lo = [R8::splat(f32::INFINITY); 3];
    let mut hi = [R8::splat(f32::NEG_INFINITY); 3];
    for t in 0..16 {
        let k = &mem[t];
        let mut d = zero;
        for a in 0..NC {
            let mut ma = mean[0][a];
            let mut xa = axis[0][a];
            for s in 1..S {
                ma = R8::select(&k[s], mean[s][a], ma);
                xa = R8::select(&k[s], axis[s][a], xa);
            }
            d = d + (R8::splat(m.x[t][a]) - ma) * xa;
        }
        proj[t] = d;
        for s in 0..S {
            lo[s] = R8::select(&k[s], lo[s].min(d), lo[s]);
            hi[s] = R8::select(&k[s], hi[s].max(d), hi[s]);
        }
    }
    let mut totals = [total, if eight { total } else { R8::splat(f32::INFINITY) }];
    for (e, levels) in [3.0f32, 7.0].into_iter().enumerate().take(1 + eight as usize) {
        let lv = R8::splat(levels);
        let mut step = [zero; 3];
        let mut inv = [zero; 3];
        for s in 0..S {
            let range = hi[s] - lo[s];
            let pos = range.gt(zero);
            step[s] = R8::select(&pos, range / lv, zero);
            inv[s] = R8::select(&pos, lv / range, zero);
        }
        for t in 0..16 {
            let k = &mem[t];
            let (mut l0, mut st, mut iv) = (lo[0], step[0], inv[0]);
            for s in 1..S {
                l0 = R8::select(&k[s], lo[s], l0);
                st = R8::select(&k[s], step[s], st);
                iv = R8::select(&k[s], inv[s], iv);
            }
            let u = (proj[t] - l0) * iv;
            let f = (u - (u + R8::splat(0.5)).trunc_small()) * st;
            totals[e] = totals[e] + f * f;
        }
    }
    totals
}

/// Principal axis and eigenvalue per lane: four power-iteration steps scaled by the largest
/// component (a lane whose step falls below 1e-12 keeps its vector from then on), then the
/// Rayleigh quotient; a lane with an all-zero start column gets axis (1, 0, 0, 0) and 0.
/// `NC` channels (3 or 4): a constant bound, so the loops unroll.
#[inline(always)]
fn rank_axis<const NC: usize>(cov: &[[R8; 4]; 4]) -> ([R8; 4], R8) {
    let zero = R8::splat(0.0);
    // Start from the column with the largest diagonal entry (the first on ties).
    let mut big = cov[0][0];
    let mut v = [zero; 4];
    for c in 0..NC {
        v[c] = cov[c][0];
    }
    for b in 1..NC {
        let gt = cov[b][b].gt(big);
        big = R8::select(&gt, cov[b][b], big);
        for c in 0..NC {
            v[c] = R8::select(&gt, cov[c][b], v[c]);
        }
    }
    let mut degenerate = [!0u32; LANES];
    for c in 0..NC {
        let z = v[c].eq(zero);
        degenerate = std::array::from_fn(|l| degenerate[l] & z[l]);
    }
    let mut done = degenerate;
    for _ in 0..4 {
        let mut w = [zero; 4];
        for a in 0..NC {
            for b in 0..NC {
                w[a] = w[a] + cov[a][b] * v[b];
            }
        }
        let mut mx = zero;
        for c in w.iter().take(NC) {
            mx = c.abs().max(mx);
        }
        done = or(&done, &mx.lt(R8::splat(1e-12)));
        let inv = R8::splat(1.0) / mx;
        for c in 0..NC {
            v[c] = R8::select(&done, v[c], w[c] * inv);
        }
    }
    let (mut vv, mut vcv) = (zero, zero);
    for a in 0..NC {
        let mut w = zero;
        for b in 0..NC {
            w = w + cov[a][b] * v[b];
        }
        vcv = vcv + v[a] * w;
        vv = vv + v[a] * v[a];
    }
    let norm = vv.sqrt().max(R8::splat(1e-12));
    let lambda = vcv / vv.max(R8::splat(1e-24));
    let mut axis = [zero; 4];
    for c in 0..NC {
        axis[c] = R8::select(&degenerate, zero, v[c] / norm);
    }
    axis[0] = R8::select(&degenerate, R8::splat(1.0), axis[0]);
    (axis, R8::select(&degenerate, zero, lambda))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Blocks of every kind the ranking meets: noise, gradients, collinear edges, constant
    /// subsets, varying and constant alpha.
    fn blocks() -> Vec<[[f32; 4]; 16]> {
        let mut rng = crate::test_rng::Lcg32(11);
        let mut rnd = || (rng.next() >> 24) as f32;
        let mut out = Vec::new();
        for k in 0..64 {
            let b: [[f32; 4]; 16] = std::array::from_fn(|t| match k % 4 {
                0 => [rnd(), rnd(), rnd(), 255.0],
                1 => {
                    let g = (t * 17) as f32;
                    [g, g, g, if k % 8 == 1 { 255.0 } else { rnd() }]
                }
                2 => {
                    let v = if t % 4 < 2 { 10.0 } else { 240.0 };
                    [v, 255.0 - v, v / 2.0, 128.0]
                }
                _ => [(t * 3) as f32 + rnd() / 16.0, 200.0, rnd(), (t * 16) as f32],
            });
            out.push(b);
        }
        out
    }

    #[test]
    fn avx2_and_portable_builds_rank_partitions_bit_identically() {
        if crate::simd::x86_64_v3().is_some() {
            for b in blocks() {
                let m = Moments::new(&b);
                let opaque = b.iter().all(|p| p[3] == 255.0);
                for subsets in [2, 3] {
                    let p = costs_portable(&m, subsets, opaque);
                    let w = partition_costs(&m, subsets, opaque);
                    for i in 0..64 {
                        assert_eq!(p[i].map(f32::to_bits), w[i].map(f32::to_bits), "partition {i}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_partition_that_separates_the_colours_costs_nothing() {
        // Columns 0-1 one colour, columns 2-3 two more (rows 0-1 and 2-3). Partition 0 (0xcccc:
        // columns 2-3 apart) leaves a constant subset and a two-colour one: no residual, and
        // the two colours are the extremes, so no snapping error. Partition 1 (0x8888: column 3
        // apart) leaves all three colours, not collinear, in subset 0.
        let b: [[f32; 4]; 16] = std::array::from_fn(|t| match (t % 4 < 2, t < 8) {
            (true, _) => [10.0, 20.0, 30.0, 255.0],
            (false, true) => [200.0, 90.0, 5.0, 255.0],
            (false, false) => [40.0, 250.0, 120.0, 255.0],
        });
        let c = partition_costs(&Moments::new(&b), 2, true);
        assert_eq!(c[0], [0.0, 0.0]);
        assert!(c[1][0] > 1000.0 && c[1][1] > 1000.0, "{:?}", c[1]);
    }
}
