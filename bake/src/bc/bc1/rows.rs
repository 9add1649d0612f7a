//! The BC1/BC3 colour row encoder: colour blocks eight at a time, for the `fast` and `normal`
//! qualities.
//!
//! The blocks of a row are encoded in groups of [`LANES`], structure of arrays: lane `l` of
//! every vector holds block `bx0 + l`, so each step below is one vector operation for eight
//! blocks. Per block (ISPC's BC1 kernel and van Waveren's "Real-Time DXT Compression" follow
//! the same outline):
//!
//! 1. mean and covariance of the 16 texels, principal axis by power iteration, and the
//!    texels' projections on it;
//! 2. start endpoints: `fast`: the extreme projections, rounded to 5:6:5; `normal`: the
//!    least-squares endpoints for each texel's rounded position (0–3) between the extreme
//!    projections, rounded (where that lowers the closed-form error for those positions);
//! 3. indices by projecting each texel on the segment between the two *expanded* endpoints
//!    (the four colours of the 4-colour palette lie on that segment, evenly spaced, so the
//!    nearest of them is the rounded position), and the candidate's squared error from the
//!    same sums, in closed form;
//! 4. one refit: least-squares endpoints for those indices, rounded to 5:6:5. `fast` indexes
//!    them again and keeps them where the error is lower; `normal` keeps them where their
//!    closed-form error *with the same indices* is lower and then indexes them (which can
//!    only lower it further), see [`kernel_normal`].
//!
//! Only opaque 4-colour blocks are coded here. Constant blocks (exact single-colour tables)
//! and BC1 blocks with texels under the alpha cutoff (3-colour mode) go to the scalar
//! [`super::encode_color`], chosen per block.
//!
//! The kernel is generic over its lane type: [`F8`] (eight `f32`, element-wise loops: the
//! portable build), `W8` in `rows/avx2.rs` (`__m256` intrinsics: the x86-64-v3 build), `W16`
//! in `rows/avx512.rs` (`__m512`: sixteen blocks, two groups, per call where the CPU has
//! AVX-512F; compiled when rustc has those intrinsics, see `bake/build.rs`) and plain `f32`
//! (one block: the scalar reference of the tests). Every step is an IEEE-exact element-wise
//! operation (add, mul, div, compare, select; Rust never fuses `a * b + c`), and the sums that
//! the SIMD builds do fuse
//! are exact integers (so fused and unfused agree), so every build and lane type gives the
//! same bits. The build is chosen at run time ([`crate::simd::level`]).
//!
//! Cost (`time_kernel` on a photo, loaded 2-core EPYC): `normal` ~23 ns/block AVX-512, ~31
//! AVX2; `fast` ~20 / ~26.

use super::{encode_color, ColorMode};
use crate::bc::{BlockSlots, LevelRow, Quality};
use crate::simd::{self, Avx512, X86_64V3};

/// Blocks per kernel call.
pub const LANES: usize = 8;

/// The arithmetic the kernel needs from a lane type.
trait Lane:
    Copy
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
{
    type Mask: Copy;
    fn splat(v: f32) -> Self;
    /// `self < o` per lane.
    fn lt(self, o: Self) -> Self::Mask;
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// `m ? a : b` per lane.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// The smaller value; `o` if either is NaN (as SIMD `min` instructions do).
    fn min(self, o: Self) -> Self;
    /// The larger value; `o` if either is NaN.
    fn max(self, o: Self) -> Self;
    fn abs(self) -> Self;
    /// [`floor_clamped`] per lane.
    fn floor_clamped(self) -> Self;
    /// `self * b + c`, only where the exact result is a float (the kernel's integer sums), so
    /// that a fused multiply-add gives the same bits as a multiply and an add.
    fn mul_add_exact(self, b: Self, c: Self) -> Self;
    /// Whether every lane is ±0 (false if any is NaN).
    fn all_zero(self) -> bool;
}

/// `floor(v)` of a value that a NaN-safe clamp has put in `0.0..=256.0` (all callers: a
/// `max(0)`, which maps NaN to 0, then a `min`). Not `as i32`: Rust's `as` saturates, which
/// LLVM does not vectorize (one call per lane); [`simd::trunc_clamped`] is one instruction.
#[inline(always)]
fn floor_clamped(v: f32) -> f32 {
    debug_assert!((0.0..=256.0).contains(&v));
    simd::trunc_clamped::<256>(v)
}

impl Lane for f32 {
    type Mask = bool;
    #[inline(always)]
    fn splat(v: f32) -> Self {
        v
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a & b
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        if self < o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        if self > o {
            self
        } else {
            o
        }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn floor_clamped(self) -> Self {
        floor_clamped(self)
    }
    #[inline(always)]
    fn mul_add_exact(self, b: Self, c: Self) -> Self {
        self * b + c
    }
    #[inline(always)]
    fn all_zero(self) -> bool {
        self == 0.0
    }
}

/// Eight `f32` lanes, one block each.
///
/// Not shared with BC7's `R8` (the other portable eight-lane type): each is the exact operation
/// set of its kernel's [`Lane`]-style interface (here: `i32` masks as `_mm256_cmp_ps` gives,
/// `min`/`max` with `minps` operand order, to match `W8` and `W16`), and it is this shape of
/// per-lane loops that LLVM vectorizes in the portable build; a common type would change both
/// kernels' code for no change in what they compute.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(align(32))]
pub struct F8(pub [f32; LANES]);

macro_rules! f8_binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl std::ops::$tr for F8 {
            type Output = F8;
            #[inline(always)]
            fn $f(self, o: F8) -> F8 {
                self.zip(o, |a, b| a $op b)
            }
        }
    };
}
f8_binop!(Add, add, +);
f8_binop!(Sub, sub, -);
f8_binop!(Mul, mul, *);
f8_binop!(Div, div, /);

impl F8 {
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> F8 {
        let mut r = [0f32; LANES];
        for l in 0..LANES {
            r[l] = f(self.0[l]);
        }
        F8(r)
    }

    #[inline(always)]
    fn zip(self, o: F8, f: impl Fn(f32, f32) -> f32) -> F8 {
        let mut r = [0f32; LANES];
        for l in 0..LANES {
            r[l] = f(self.0[l], o.0[l]);
        }
        F8(r)
    }
}

impl Lane for F8 {
    /// All ones or zero per lane (an `i32` mask, as SIMD compares give).
    type Mask = [i32; LANES];
    #[inline(always)]
    fn splat(v: f32) -> Self {
        F8([v; LANES])
    }
    #[inline(always)]
    fn lt(self, o: Self) -> Self::Mask {
        let mut m = [0i32; LANES];
        for l in 0..LANES {
            m[l] = -((self.0[l] < o.0[l]) as i32);
        }
        m
    }
    #[inline(always)]
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        let mut m = [0i32; LANES];
        for l in 0..LANES {
            m[l] = a[l] & b[l];
        }
        m
    }
    #[inline(always)]
    fn select(m: Self::Mask, a: Self, b: Self) -> Self {
        let mut r = [0f32; LANES];
        for l in 0..LANES {
            let bits = (a.0[l].to_bits() & m[l] as u32) | (b.0[l].to_bits() & !m[l] as u32);
            r[l] = f32::from_bits(bits);
        }
        F8(r)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        self.zip(o, Lane::min)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.zip(o, Lane::max)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f32::abs)
    }
    #[inline(always)]
    fn floor_clamped(self) -> Self {
        self.map(floor_clamped)
    }
    #[inline(always)]
    fn mul_add_exact(self, b: Self, c: Self) -> Self {
        self * b + c
    }
    #[inline(always)]
    fn all_zero(self) -> bool {
        self.0.iter().all(|&v| v == 0.0)
    }
}

/// `[e(0), e(1), …, e(15)]` for an expression `e` of `t`, written out in place (a closure
/// would not inherit the calling function's target features, so its intrinsics would not
/// inline).
macro_rules! sixteen {
    (|$t:ident| $e:expr) => {
        [
            {
                let $t = 0;
                $e
            },
            {
                let $t = 1;
                $e
            },
            {
                let $t = 2;
                $e
            },
            {
                let $t = 3;
                $e
            },
            {
                let $t = 4;
                $e
            },
            {
                let $t = 5;
                $e
            },
            {
                let $t = 6;
                $e
            },
            {
                let $t = 7;
                $e
            },
            {
                let $t = 8;
                $e
            },
            {
                let $t = 9;
                $e
            },
            {
                let $t = 10;
                $e
            },
            {
                let $t = 11;
                $e
            },
            {
                let $t = 12;
                $e
            },
            {
                let $t = 13;
                $e
            },
            {
                let $t = 14;
                $e
            },
            {
                let $t = 15;
                $e
            },
        ]
    };
}
#[cfg(target_arch = "x86_64")]
use sixteen;

#[cfg(target_arch = "x86_64")]
mod avx2;
// Compiled only by compilers with AVX-512 (the build script's `kiln_avx512`), so the newer
// intrinsics do not raise the MSRV.
#[cfg(all(target_arch = "x86_64", kiln_avx512))]
mod avx512;

/// `[f(0), f(1), f(2)]`, inlined (`array::map` and `from_fn` are not always, and outside
/// the AVX2 function their code is not AVX2).
#[inline(always)]
fn v3<L>(f: impl Fn(usize) -> L) -> [L; 3] {
    [f(0), f(1), f(2)]
}

/// Power-iteration steps for the principal axis (ISPC's kernel takes 4 too).
const POWER_ITERATIONS: usize = 4;

/// 5:6:5 field scales: 8-bit value → field, and field → expanded [0, 255] value.
const TO_FIELD: [f32; 3] = [31.0 / 255.0, 63.0 / 255.0, 31.0 / 255.0];
const TO_VALUE: [f32; 3] = [255.0 / 31.0, 255.0 / 63.0, 255.0 / 31.0];
/// Field weights of the 5:6:5 word.
const WORD: [f32; 3] = [2048.0, 32.0, 1.0];

/// A candidate: endpoints (c0 with the larger word), indices and error, per lane.
#[derive(Clone, Copy)]
struct Cand<L: Lane> {
    /// 5:6:5 words of c0 and c1 (as floats, exact), `c0 >= c1`.
    w0: L,
    w1: L,
    /// Position of each texel on c0 → c1, `0..=3`.
    pos: [L; 16],
    /// Squared error (up to float rounding; the same bits in every build).
    err: L,
    /// Least-squares inputs of these indices: Σ pos, Σ pos², Σ pos · (x − mean).
    sk: L,
    skk: L,
    g: [L; 3],
}

/// Rounds (clamped) endpoint values to 5:6:5 fields.
#[inline(always)]
fn quantize<L: Lane>(c: [L; 3]) -> [L; 3] {
    let (lo, hi, half) = (L::splat(0.0), L::splat(255.0), L::splat(0.5));
    let r = (c[0].max(lo).min(hi) * L::splat(TO_FIELD[0]) + half).floor_clamped();
    let g = (c[1].max(lo).min(hi) * L::splat(TO_FIELD[1]) + half).floor_clamped();
    let b = (c[2].max(lo).min(hi) * L::splat(TO_FIELD[2]) + half).floor_clamped();
    [r, g, b]
}

/// The 5:6:5 word of fields `q` (an exact integer).
#[inline(always)]
fn word<L: Lane>(q: [L; 3]) -> L {
    q[0] * L::splat(WORD[0]) + q[1] * L::splat(WORD[1]) + q[2] * L::splat(WORD[2])
}

/// Indexes the texels `x` against the 4-colour palette of fields `qa`, `qb` (ordered so the
/// larger word is c0): the candidate with its error and least-squares sums; `var` is the
/// texels' Σ |x − mean|², `mean` their mean.
#[inline(always)]
fn evaluate<L: Lane>(x: &[[L; 3]; 16], var: L, mean: [L; 3], qa: [L; 3], qb: [L; 3]) -> Cand<L> {
    let (wa, wb) = (word(qa), word(qb));
    let swap = wa.lt(wb);
    let q0 = v3(|k| L::select(swap, qb[k], qa[k]));
    let q1 = v3(|k| L::select(swap, qa[k], qb[k]));
    let seg = segment(q0, q1);
    let zero = L::splat(0.0);
    let (mut sk, mut skk) = (zero, zero);
    let mut gx = [zero; 3];
    let mut pos = [zero; 16];
    for t in 0..16 {
        let x = x[t];
        let k = position(x, &seg);
        pos[t] = k;
        // Exact integers (positions 0–3, texels 0–255), fused or not.
        sk = sk + k;
        skk = k.mul_add_exact(k, skk);
        gx[0] = k.mul_add_exact(x[0], gx[0]);
        gx[1] = k.mul_add_exact(x[1], gx[1]);
        gx[2] = k.mul_add_exact(x[2], gx[2]);
    }
    // Σ k (x − mean), exact: mean · Σk is a multiple of 1/16 below 2^14.
    let g = v3(|k| gx[k] - mean[k] * sk);
    let err = error(var, mean, seg.e0, seg.d, seg.dd, sk, skk, g);
    Cand { w0: L::select(swap, wb, wa), w1: L::select(swap, wa, wb), pos, err, sk, skk, g }
}

/// The segment c0 → c1 of fields `q0`, `q1` and how texels are indexed on it.
#[derive(Clone, Copy)]
struct Segment<L: Lane> {
    /// Expanded c0, and c1 − c0, |c1 − c0|².
    e0: [L; 3],
    d: [L; 3],
    dd: L,
    /// Position of `x`: `x · ds + off`, rounded down.
    ds: [L; 3],
    off: L,
}

#[inline(always)]
fn segment<L: Lane>(q0: [L; 3], q1: [L; 3]) -> Segment<L> {
    let e0 = v3(|k| q0[k] * L::splat(TO_VALUE[k]));
    let d = v3(|k| q1[k] * L::splat(TO_VALUE[k]) - e0[k]);
    let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let zero = L::splat(0.0);
    // Positions in palette steps, 3 (x − e0)·d / |d|², rounded: x·(d s) + (1/2 − e0·d s)
    // with s = 3 / |d|² (0 when c0 == c1, which puts every texel at 0).
    let step = L::select(zero.lt(dd), L::splat(3.0) / dd, zero);
    let ds = v3(|k| d[k] * step);
    let off = L::splat(0.5) - (e0[0] * ds[0] + e0[1] * ds[1] + e0[2] * ds[2]);
    Segment { e0, d, dd, ds, off }
}

/// The nearest palette position (0–3) of texel `x` on `seg`.
#[inline(always)]
fn position<L: Lane>(x: [L; 3], seg: &Segment<L>) -> L {
    let (zero, three, ds) = (L::splat(0.0), L::splat(3.0), seg.ds);
    (x[0] * ds[0] + x[1] * ds[1] + x[2] * ds[2] + seg.off).max(zero).min(three).floor_clamped()
}

/// [`error`] for the endpoints of fields `qa` (position 0) and `qb` (position 3).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn error_for<L: Lane>(var: L, mean: [L; 3], qa: [L; 3], qb: [L; 3], sk: L, skk: L, g: [L; 3]) -> L {
    let e0 = v3(|k| qa[k] * L::splat(TO_VALUE[k]));
    let d = v3(|k| qb[k] * L::splat(TO_VALUE[k]) - e0[k]);
    let dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    error(var, mean, e0, d, dd, sk, skk, g)
}

/// Σ |x − (e0 + d k/3)|² over the texels for positions `k` with the sums Σk = `sk`,
/// Σk² = `skk`, Σ k (x − mean) = `g`, and the texels' Σ |x − mean|² = `var`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn error<L: Lane>(var: L, mean: [L; 3], e0: [L; 3], d: [L; 3], dd: L, sk: L, skk: L, g: [L; 3]) -> L {
    // = Σ |xc − e0c|² − 2/3 Σ k (xc − e0c)·d + |d|²/9 Σ k², with xc and e0c relative to the
    // mean: Σ |xc − e0c|² = var + 16 |e0c|² (Σ xc = 0) and Σ k (xc − e0c)·d = g·d − e0c·d Σ k.
    let e0c = v3(|k| e0[k] - mean[k]);
    let e00 = e0c[0] * e0c[0] + e0c[1] * e0c[1] + e0c[2] * e0c[2];
    let e0d = e0c[0] * d[0] + e0c[1] * d[1] + e0c[2] * d[2];
    let skp = g[0] * d[0] + g[1] * d[1] + g[2] * d[2] - e0d * sk;
    var + L::splat(16.0) * e00 - L::splat(2.0 / 3.0) * skp + dd * L::splat(1.0 / 9.0) * skk
}

/// Least-squares endpoints (relative to the mean) for positions `k` with Σk = `sk`,
/// Σk² = `skk` and Σ k (x − mean) = `g`: the endpoint of weight (3 − k)/3, the one of
/// weight k/3, and whether the system is regular (not every texel at one position).
#[inline(always)]
fn least_squares<L: Lane>(sk: L, skk: L, g: [L; 3]) -> ([L; 3], [L; 3], L::Mask) {
    // Weights of c0 and c1 are (3 − k)/3 and k/3; with α = 3 − k, β = k (integers):
    let aa = L::splat(144.0) - L::splat(6.0) * sk + skk;
    let bb = skk;
    let ab = L::splat(3.0) * sk - skk;
    let det = aa * bb - ab * ab;
    let ok = L::splat(0.5).lt(det);
    let scale = L::select(ok, L::splat(3.0) / det, L::splat(0.0));
    // Σ α xc = −g and Σ β xc = g (Σ xc = 0).
    let (sa, sb) = ((bb + ab) * scale, (aa + ab) * scale);
    let zero = L::splat(0.0);
    let fa = v3(|k| zero - g[k] * sa);
    let fb = v3(|k| g[k] * sb);
    (fa, fb, ok)
}

/// Encodes the blocks in the lanes of `x` (texel `t`, channel `k`, 0–255): the words c0 ≥ c1
/// (exact integers) and each texel's position on c0 → c1 (0–3), see [`outputs`]. `refines`
/// is 1 (`fast`: [`kernel_fast`]) or 2 (`normal`: [`kernel_normal`]; more count as 2).
#[inline(always)]
fn kernel<L: Lane>(x: &[[L; 3]; 16], refines: usize) -> (L, L, [L; 16]) {
    if refines == 1 {
        kernel_fast(x)
    } else {
        kernel_normal(x)
    }
}

/// The principal axis of the blocks in the lanes of `x` and the texels on it: what both
/// qualities start from.
#[derive(Clone, Copy)]
struct Axis<L: Lane> {
    /// The texels' mean and Σ |x − mean|².
    mean: [L; 3],
    var: L,
    /// The 5:6:5 fields of the extreme projections on the axis (the larger one first).
    qa: [L; 3],
    qb: [L; 3],
    /// The axis (unnormalised, see [`principal_axis`]) and the extremes of the texels'
    /// projections `x · axis` on it ([`project`]).
    axis: [L; 3],
    lo: L,
    hi: L,
}

#[inline(always)]
fn principal_axis<L: Lane>(x: &[[L; 3]; 16]) -> Axis<L> {
    let zero = L::splat(0.0);
    // Σ x and Σ x_i x_j: integers below 16 · 255² < 2^20, exact in any order, fused or not.
    let mut sum = [zero; 3];
    let mut sxx = [zero; 6]; // xx xy xz yy yz zz
    for t in 0..16 {
        let [r, g, b] = x[t];
        sum = [sum[0] + r, sum[1] + g, sum[2] + b];
        sxx[0] = r.mul_add_exact(r, sxx[0]);
        sxx[1] = r.mul_add_exact(g, sxx[1]);
        sxx[2] = r.mul_add_exact(b, sxx[2]);
        sxx[3] = g.mul_add_exact(g, sxx[3]);
        sxx[4] = g.mul_add_exact(b, sxx[4]);
        sxx[5] = b.mul_add_exact(b, sxx[5]);
    }
    // Exact: 1/16 is a power of two.
    let mean = v3(|k| sum[k] * L::splat(1.0 / 16.0));
    // The covariance Σ x_i x_j − s_i s_j / 16, exact as well: s_i s_j < 2^24, and the
    // difference is a multiple of 1/16 below 2^20.
    let cov = [
        sxx[0] - sum[0] * mean[0],
        sxx[1] - sum[0] * mean[1],
        sxx[2] - sum[0] * mean[2],
        sxx[3] - sum[1] * mean[1],
        sxx[4] - sum[1] * mean[2],
        sxx[5] - sum[2] * mean[2],
    ];
    let rows = [[cov[0], cov[1], cov[2]], [cov[1], cov[3], cov[4]], [cov[2], cov[4], cov[5]]];
    let norm = |r: [L; 3]| r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    // Start from the row of largest norm (never orthogonal to the principal axis).
    let (mut v, mut nv) = (rows[0], norm(rows[0]));
    for r in &rows[1..] {
        let n = norm(*r);
        let m = nv.lt(n);
        v = v3(|k| L::select(m, r[k], v[k]));
        nv = L::select(m, n, nv);
    }
    // Unnormalised steps (a short dependency chain): the start's norm is at most ~2e6 and the
    // largest eigenvalue at most ~8e5 for 8-bit texels, so four steps stay below 1e30; then
    // scaled by the largest component so that the squared norm cannot overflow.
    for _ in 0..POWER_ITERATIONS {
        v = v3(|i| rows[i][0] * v[0] + rows[i][1] * v[1] + rows[i][2] * v[2]);
    }
    let m = v[0].abs().max(v[1].abs()).max(v[2].abs());
    let ok = L::splat(1e-30).lt(m);
    let inv = L::select(ok, L::splat(1.0) / m, zero);
    // The axis, unnormalised (largest component ±1, so 1 <= |axis|² <= 3; the gray diagonal
    // when the block has no spread): the endpoints are mean + axis · p / |axis|² for the extreme
    // projections p, so no square root, and the division is off the projections' path.
    let axis = v3(|k| L::select(ok, v[k] * inv, L::splat(1.0)));
    let inv_len2 = L::splat(1.0) / norm(axis);
    let (mut lo, mut hi) = (L::splat(f32::INFINITY), L::splat(f32::NEG_INFINITY));
    for t in 0..16 {
        let p = project(x[t], axis);
        lo = lo.min(p);
        hi = hi.max(p);
    }
    // Extreme projections relative to the mean's, over |axis|².
    let pm = mean[0] * axis[0] + mean[1] * axis[1] + mean[2] * axis[2];
    let (lo_c, hi_c) = ((lo - pm) * inv_len2, (hi - pm) * inv_len2);
    let var = cov[0] + cov[3] + cov[5];
    let qa = quantize(v3(|k| mean[k] + axis[k] * hi_c));
    let qb = quantize(v3(|k| mean[k] + axis[k] * lo_c));
    Axis { mean, var, qa, qb, axis, lo, hi }
}

/// `x · axis`.
#[inline(always)]
fn project<L: Lane>(x: [L; 3], axis: [L; 3]) -> L {
    x[0] * axis[0] + x[1] * axis[1] + x[2] * axis[2]
}

/// `fast`: the extreme projections on the principal axis, rounded to 5:6:5 and indexed, then
/// one refit (least-squares endpoints for those indices, indexed again, kept where better).
#[inline(always)]
fn kernel_fast<L: Lane>(x: &[[L; 3]; 16]) -> (L, L, [L; 16]) {
    let Axis { mean, var, qa, qb, .. } = principal_axis(x);
    let best = evaluate(x, var, mean, qa, qb);
    let (fa, fb, ok) = least_squares(best.sk, best.skk, best.g);
    let qa = quantize(v3(|k| mean[k] + fa[k]));
    let qb = quantize(v3(|k| mean[k] + fb[k]));
    // Where a lane's refit lands on its current endpoints (or is singular), evaluating it
    // cannot win (the same error, not below itself); when that holds in every lane: done.
    let (wa, wb) = (word(qa), word(qb));
    let moved = (wa.max(wb) - best.w0).abs() + (wa.min(wb) - best.w1).abs();
    if L::select(ok, moved, L::splat(0.0)).all_zero() {
        return (best.w0, best.w1, best.pos);
    }
    let c = evaluate(x, var, mean, qa, qb);
    let take = L::and(ok, c.err.lt(best.err));
    let mut pos = best.pos;
    for t in 0..16 {
        pos[t] = L::select(take, c.pos[t], pos[t]);
    }
    (L::select(take, c.w0, best.w0), L::select(take, c.w1, best.w1), pos)
}

/// `normal`: a range fit and a refit.
/// 1. Each texel's position (0–3) on the principal axis between its extreme projections,
///    rounded (the 4-colour palette of the unrounded extremes), and the least-squares
///    endpoints for those positions, rounded to 5:6:5 and indexed (the extremes themselves
///    where every texel has one position).
/// 2. The least-squares endpoints for those indices, rounded, are kept where their error
///    with the same indices (closed form, no pass over the texels) is lower, and then
///    indexed again: nearest indices can only lower that error further.
///
/// On the photos of the benchmark this is 0.02–0.06 dB above the former `normal` (`fast`
/// with a second refit) and costs about one index pass less.
#[inline(always)]
fn kernel_normal<L: Lane>(x: &[[L; 3]; 16]) -> (L, L, [L; 16]) {
    let zero = L::splat(0.0);
    let Axis { mean, var, qa, qb, axis, lo, hi } = principal_axis(x);
    // Positions from the `hi` end (0) to the `lo` end (3).
    let span = hi - lo;
    let scale = L::select(zero.lt(span), L::splat(3.0) / span, zero);
    let off = hi * scale + L::splat(0.5);
    let three = L::splat(3.0);
    let (mut sk, mut skk) = (zero, zero);
    let mut gx = [zero; 3];
    for t in 0..16 {
        // The same projection as `principal_axis`'s (recomputed: cheaper than keeping 16).
        let k = (off - project(x[t], axis) * scale).max(zero).min(three).floor_clamped();
        // Exact integers, fused or not.
        sk = sk + k;
        skk = k.mul_add_exact(k, skk);
        gx[0] = k.mul_add_exact(x[t][0], gx[0]);
        gx[1] = k.mul_add_exact(x[t][1], gx[1]);
        gx[2] = k.mul_add_exact(x[t][2], gx[2]);
    }
    let g = v3(|k| gx[k] - mean[k] * sk);
    let (fa, fb, ok) = least_squares(sk, skk, g);
    let (fa, fb) = (quantize(v3(|k| mean[k] + fa[k])), quantize(v3(|k| mean[k] + fb[k])));
    // The rounded least-squares endpoints where their error for these positions is lower than
    // the rounded extremes' (closed form).
    let ok =
        L::and(ok, error_for(var, mean, fa, fb, sk, skk, g).lt(error_for(var, mean, qa, qb, sk, skk, g)));
    let qa = v3(|k| L::select(ok, fa[k], qa[k]));
    let qb = v3(|k| L::select(ok, fb[k], qb[k]));
    let best = evaluate(x, var, mean, qa, qb);
    // Its fields in `evaluate`'s order (c0 the larger word).
    let swap = word(qa).lt(word(qb));
    let (best_q0, best_q1) = (v3(|k| L::select(swap, qb[k], qa[k])), v3(|k| L::select(swap, qa[k], qb[k])));
    // 2: the refit's error with `best`'s positions (measured from `qa`, its least-squares
    // weight 3 − k).
    let (fa, fb, ok) = least_squares(best.sk, best.skk, best.g);
    let qa = quantize(v3(|k| mean[k] + fa[k]));
    let qb = quantize(v3(|k| mean[k] + fb[k]));
    let err = error_for(var, mean, qa, qb, best.sk, best.skk, best.g);
    let take = L::and(ok, err.lt(best.err));
    if L::select(take, L::splat(1.0), zero).all_zero() {
        return (best.w0, best.w1, best.pos);
    }
    let (wa, wb) = (word(qa), word(qb));
    let swap = wa.lt(wb);
    let w0 = L::select(take, L::select(swap, wb, wa), best.w0);
    let w1 = L::select(take, L::select(swap, wa, wb), best.w1);
    let q0 = v3(|k| L::select(take, L::select(swap, qb[k], qa[k]), best_q0[k]));
    let q1 = v3(|k| L::select(take, L::select(swap, qa[k], qb[k]), best_q1[k]));
    // Where not taken this gives `best`'s positions again (the same segment and arithmetic).
    let seg = segment(q0, q1);
    let mut pos = [zero; 16];
    for t in 0..16 {
        pos[t] = position(x[t], &seg);
    }
    (w0, w1, pos)
}

/// The kernel's result as four exact integers per lane: the words c0, c1 and the low and
/// high 16 bits of the index bits (BC1 index of position p: 0 → 0, 1 → 2, 2 → 3, 3 → 1; two
/// bits per texel), see [`pack`].
#[inline(always)]
fn outputs<L: Lane>((w0, w1, pos): (L, L, [L; 16])) -> [L; 4] {
    let zero = L::splat(0.0);
    let (one, three, two_and_half) = (L::splat(1.0), L::splat(3.0), L::splat(2.5));
    let mut bits = [zero; 2];
    for h in 0..2 {
        let mut scale = one;
        for t in h * 8..h * 8 + 8 {
            let p = pos[t];
            let idx = p + one
                - L::select(two_and_half.lt(p), three, zero)
                - L::select(p.lt(L::splat(0.5)), one, zero);
            bits[h] = bits[h] + idx * scale;
            scale = scale * L::splat(4.0);
        }
    }
    [w0, w1, bits[0], bits[1]]
}

/// Packs one block from the kernel's outputs: the words c0, c1 and the low and high 16 bits
/// of the indices (exact integers as floats).
#[inline(always)]
fn pack(o: [f32; 4]) -> [u8; 8] {
    let [a, b] = (o[0] as u16).to_le_bytes();
    let [c, d] = (o[1] as u16).to_le_bytes();
    let [e, f] = (o[2] as u16).to_le_bytes();
    let [g, h] = (o[3] as u16).to_le_bytes();
    [a, b, c, d, e, f, g, h]
}

/// The kernel's `refines` argument of each quality: 1 `fast`, 2 `normal` (`best` is not coded
/// here).
fn refines(quality: Quality) -> usize {
    match quality {
        Quality::Fast => 1,
        _ => 2,
    }
}

/// The scalar reference: one opaque, non-constant block through the same kernel with `f32`
/// lanes (the same bits as its lane in a group).
pub fn encode_block_reference(px: &[[u8; 4]; 16], quality: Quality) -> [u8; 8] {
    let x: [[f32; 3]; 16] = px.map(|p| [p[0] as f32, p[1] as f32, p[2] as f32]);
    pack(outputs(kernel(&x, refines(quality))))
}

/// Encodes up to [`LANES`] opaque blocks given as RGBA texels (`px[t][l]`: texel `t` of lane
/// `l`, little-endian RGBA; only RGB is read) through the lane kernel: the x86-64-v3 build
/// with a token, else the portable one.
fn kernel_group(px: &[[u32; LANES]; 16], quality: Quality, v3: Option<X86_64V3>) -> [[u8; 8]; LANES] {
    let n = refines(quality);
    #[cfg(target_arch = "x86_64")]
    if let Some(v3) = v3 {
        return avx2::kernel_group(v3, px, n);
    }
    let _ = v3;
    portable_group(px, n)
}

/// [`kernel_group`] on [`F8`] lanes.
fn portable_group(px: &[[u32; LANES]; 16], refines: usize) -> [[u8; 8]; LANES] {
    let mut x = [[F8([0.0; LANES]); 3]; 16];
    for t in 0..16 {
        for k in 0..3 {
            for l in 0..LANES {
                x[t][k].0[l] = (px[t][l] >> (8 * k) & 255) as f32;
            }
        }
    }
    let o = outputs(kernel(&x, refines));
    let mut out = [[0u8; 8]; LANES];
    for l in 0..LANES {
        out[l] = pack([o[0].0[l], o[1].0[l], o[2].0[l], o[3].0[l]]);
    }
    out
}

/// Per lane of `px`, as bit masks: whether the block's 16 texels have one RGB colour, and
/// whether any texel's alpha is below `cut`.
fn classify(px: &[[u32; LANES]; 16], cut: Option<u32>) -> (u8, u8) {
    let (mut uniform, mut cut_out) = (0u8, 0u8);
    for l in 0..LANES {
        if (1..16).all(|t| (px[t][l] ^ px[0][l]) & 0xFF_FFFF == 0) {
            uniform |= 1 << l;
        }
        if cut.is_some_and(|c| (0..16).any(|t| px[t][l] >> 24 < c)) {
            cut_out |= 1 << l;
        }
    }
    (uniform, cut_out)
}

/// Reads [`LANES`] whole blocks side by side into `px` (texel `t` of lane `l` at `px[t][l]`)
/// from `src` (the first block's top-left texel first, rows `pitch` bytes apart) and
/// [`classify`]s them; in AVX2 with a token.
fn gather_full(
    src: &[u8],
    pitch: usize,
    cut: Option<u32>,
    v3: Option<X86_64V3>,
    px: &mut [[u32; LANES]; 16],
) -> (u8, u8) {
    assert!(src.len() >= 3 * pitch + LANES * 16, "four rows of {LANES} blocks");
    #[cfg(target_arch = "x86_64")]
    if let Some(v3) = v3 {
        return avx2::gather_full(v3, src, pitch, cut, px);
    }
    let _ = v3;
    for y in 0..4 {
        let row = &src[y * pitch..y * pitch + LANES * 16];
        for l in 0..LANES {
            for x in 0..4 {
                let i = (l * 4 + x) * 4;
                px[y * 4 + x][l] = u32::from_le_bytes([row[i], row[i + 1], row[i + 2], row[i + 3]]);
            }
        }
    }
    classify(px, cut)
}

/// Encodes the colour blocks of block row `by` of an RGBA8 level (`width × height`, rows
/// top first; edges replicated past the border as [`crate::bc::encode`] pads them) into `out`:
/// block `bx`'s 8 bytes at `out[bx * stride + offset..][..8]`. `mode` as for
/// [`encode_color`]; `quality` must be `Fast` or `Normal` (the lane kernel's). Blocks that
/// are constant, or have texels under a BC1 alpha cutoff, are coded by [`encode_color`].
/// The widest kernel build this CPU has runs ([`crate::simd::level`]; the same bytes).
pub fn encode_row(row: LevelRow, mode: ColorMode, quality: Quality, slots: BlockSlots) {
    encode_row_on(row, mode, quality, simd::x86_64_v3(), slots);
}

/// [`encode_row`] on the x86-64-v3 kernel (and the AVX-512 one where the CPU has it) when `v3`
/// is given, else on the portable one.
fn encode_row_on(row: LevelRow, mode: ColorMode, quality: Quality, v3: Option<X86_64V3>, slots: BlockSlots) {
    let LevelRow { rgba, w: width, h: height, by } = row;
    let BlockSlots { out, stride, offset } = slots;
    let bw = width.div_ceil(4);
    let cut = if mode.four_only { None } else { mode.alpha_cutoff.map(u32::from) };
    let full_rows = by * 4 + 4 <= height;
    let texel =
        |i: usize| u32::from_le_bytes([rgba[4 * i], rgba[4 * i + 1], rgba[4 * i + 2], rgba[4 * i + 3]]);
    // One group of `LANES` blocks from `bx0` into `px`: the block count and each lane's kind
    // (0 = the kernel's block, 1 = constant colour, 2 = cut-out: the scalar encoder).
    let load = |bx0: usize, px: &mut [[u32; LANES]; 16]| {
        let n = LANES.min(bw - bx0);
        let (uniform, cut_out) = if full_rows && (bx0 + LANES) * 4 <= width {
            let o = (by * 4 * width + bx0 * 4) * 4;
            gather_full(&rgba[o..], width * 4, cut, v3, px)
        } else {
            // Lanes past the row's end keep what they had (their output is dropped).
            for y in 0..4 {
                let row = (by * 4 + y).min(height - 1) * width;
                for l in 0..n {
                    for x in 0..4 {
                        px[y * 4 + x][l] = texel(((bx0 + l) * 4 + x).min(width - 1) + row);
                    }
                }
            }
            classify(px, cut)
        };
        let kind: [u8; LANES] =
            std::array::from_fn(|l| if cut_out >> l & 1 != 0 { 2 } else { uniform >> l & 1 });
        (n, kind)
    };
    // The last constant block's colour and code (no colour has bit 24 set: none yet).
    let mut last_flat = (1u32 << 24, [0u8; 8]);
    let mut emit = |bx0: usize, n: usize, px: &[[u32; LANES]; 16], kind: &[u8; LANES], enc: &[[u8; 8]]| {
        if n == LANES && *kind == [0; LANES] {
            // A whole group of the kernel's blocks (the common case): no per-lane match, and
            // one store when the blocks are contiguous (BC1).
            if stride == 8 && offset == 0 {
                out[bx0 * 8..][..8 * LANES].copy_from_slice(enc[..LANES].as_flattened());
            } else {
                for (l, e) in enc[..LANES].iter().enumerate() {
                    out[(bx0 + l) * stride + offset..][..8].copy_from_slice(e);
                }
            }
            return;
        }
        for l in 0..n {
            let dst = &mut out[(bx0 + l) * stride + offset..][..8];
            match kind[l] {
                0 => dst.copy_from_slice(&enc[l]),
                1 if px[0][l] & 0xFF_FFFF == last_flat.0 => dst.copy_from_slice(&last_flat.1),
                k => {
                    let block: [[u8; 4]; 16] = std::array::from_fn(|t| px[t][l].to_le_bytes());
                    let b = encode_color(&block, mode, quality);
                    if k == 1 {
                        // The colour alone decides a constant opaque block (`mode` is fixed).
                        last_flat = (px[0][l] & 0xFF_FFFF, b);
                    }
                    dst.copy_from_slice(&b);
                }
            }
        }
    };
    let needs_kernel = |n: usize, kind: &[u8; LANES]| kind[..n].contains(&0);
    let wide16 = v3.and(simd::avx512());
    // Cache-line aligned: the kernel reads each group with full-width loads, and on the stack
    // their alignment would otherwise vary with the process's stack offset.
    #[repr(align(64))]
    struct Aligned<T>(T);
    let (mut pa, mut pb) = (Aligned([[0u32; LANES]; 16]), Aligned([[0u32; LANES]; 16]));
    let (pa, pb) = (&mut pa.0, &mut pb.0);
    let mut enc = Aligned([[0u8; 8]; 2 * LANES]);
    let enc = &mut enc.0;
    let mut bx0 = 0;
    while bx0 < bw {
        let (na, ka) = load(bx0, pa);
        if let (Some(t), true) = (wide16, bx0 + LANES < bw) {
            // Two groups per AVX-512 call.
            let (nb, kb) = load(bx0 + LANES, pb);
            if needs_kernel(na, &ka) || needs_kernel(nb, &kb) {
                *enc = kernel_group16(pa, pb, quality, t);
            }
            emit(bx0, na, pa, &ka, &enc[..LANES]);
            emit(bx0 + LANES, nb, pb, &kb, &enc[LANES..]);
            bx0 += 2 * LANES;
            continue;
        }
        // Flat areas: no kernel call when no lane needs it.
        if needs_kernel(na, &ka) {
            enc[..LANES].copy_from_slice(&kernel_group(pa, quality, v3));
        }
        emit(bx0, na, pa, &ka, &enc[..LANES]);
        bx0 += LANES;
    }
}

/// [`kernel_group`] for two groups at once (`a`'s lanes first) in the AVX-512 build.
fn kernel_group16(
    a: &[[u32; LANES]; 16],
    b: &[[u32; LANES]; 16],
    quality: Quality,
    avx512: Avx512,
) -> [[u8; 8]; 2 * LANES] {
    #[cfg(all(target_arch = "x86_64", kiln_avx512))]
    {
        avx512::kernel_group16(avx512, a, b, refines(quality))
    }
    #[cfg(not(all(target_arch = "x86_64", kiln_avx512)))]
    {
        let _ = (a, b, quality, avx512);
        unreachable!("no AVX-512 token without AVX-512 support")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic xorshift bytes.
    fn rng(seed: u64) -> impl FnMut() -> u8 {
        let mut rng = crate::test_rng::XorShift64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
        move || (rng.next() >> 24) as u8
    }

    /// Random, two-colour, gradient, gray, near-constant and extreme blocks.
    fn test_blocks() -> Vec<[[u8; 4]; 16]> {
        let mut r = rng(7);
        let mut v = Vec::new();
        for i in 0..400 {
            let kind = i % 8;
            let a = [r(), r(), r()];
            let b = [r(), r(), r()];
            let block: [[u8; 4]; 16] = std::array::from_fn(|t| {
                let f = t as f32 / 15.0;
                match kind {
                    0 => [r(), r(), r(), 255],
                    1 => {
                        let c = if r() & 1 == 0 { a } else { b };
                        [c[0], c[1], c[2], 255]
                    }
                    2 => {
                        let m = |k: usize| (a[k] as f32 * (1.0 - f) + b[k] as f32 * f).round() as u8;
                        [m(0), m(1), m(2), 255]
                    }
                    3 => {
                        let g = r();
                        [g, g, g, 255]
                    }
                    4 => {
                        let mut n = |c: u8| c.saturating_add(r() & 3);
                        [n(a[0]), n(a[1]), n(a[2]), 255]
                    }
                    5 => {
                        let e = if t % 3 == 0 { 0 } else { 255 };
                        [e, 255 - e, e, 255]
                    }
                    6 => [a[0], (t * 17) as u8, a[2], 255],
                    _ => {
                        let m = |k: usize| (a[k] as f32 * (1.0 - f) + b[k] as f32 * f).round() as u8;
                        [m(0).saturating_add(r() & 7), m(1), m(2).saturating_sub(r() & 7), 255]
                    }
                }
            });
            v.push(block);
        }
        v
    }

    fn lanes_of(blocks: &[[[u8; 4]; 16]]) -> [[u32; LANES]; 16] {
        std::array::from_fn(|t| std::array::from_fn(|l| u32::from_le_bytes(blocks[l][t])))
    }

    #[test]
    fn lane_kernel_equals_the_scalar_reference_in_every_build() {
        let blocks = test_blocks();
        for q in [Quality::Fast, Quality::Normal] {
            for group in blocks.chunks_exact(LANES) {
                let px = lanes_of(group);
                let mut builds = vec![kernel_group(&px, q, None)];
                if let Some(v3) = simd::x86_64_v3() {
                    builds.push(kernel_group(&px, q, Some(v3)));
                }
                for enc in builds {
                    for l in 0..LANES {
                        assert_eq!(enc[l], encode_block_reference(&group[l], q), "{q:?} {:?}", group[l]);
                    }
                }
            }
            if let Some(t) = simd::avx512() {
                for pair in blocks.chunks_exact(2 * LANES) {
                    let enc = kernel_group16(&lanes_of(&pair[..LANES]), &lanes_of(&pair[LANES..]), q, t);
                    for l in 0..2 * LANES {
                        assert_eq!(
                            enc[l],
                            encode_block_reference(&pair[l], q),
                            "AVX-512 {q:?} {:?}",
                            pair[l]
                        );
                    }
                }
            }
        }
    }

    /// Squared error of a block's exact decode against its texels.
    fn block_error(px: &[[u8; 4]; 16], b: &[u8; 8]) -> f32 {
        let c0 = u16::from_le_bytes([b[0], b[1]]);
        let c1 = u16::from_le_bytes([b[2], b[3]]);
        let pal = crate::bc::palette::bc1_palette_f32(c0, c1, c0 > c1);
        let bits = u32::from_le_bytes([b[4], b[5], b[6], b[7]]);
        (0..16)
            .map(|t| {
                let p = pal[(bits >> (2 * t)) as usize & 3];
                (0..3).map(|k| (p[k] - px[t][k] as f32).powi(2)).sum::<f32>()
            })
            .sum()
    }

    #[test]
    fn blocks_are_four_colour_with_nearest_indices_and_normal_beats_fast() {
        let (mut sum_fast, mut sum_normal) = (0.0, 0.0);
        for px in test_blocks() {
            let fast = encode_block_reference(&px, Quality::Fast);
            let normal = encode_block_reference(&px, Quality::Normal);
            for b in [fast, normal] {
                let (c0, c1) = (u16::from_le_bytes([b[0], b[1]]), u16::from_le_bytes([b[2], b[3]]));
                assert!(c0 >= c1, "4-colour order {c0} {c1}");
                if c0 == c1 {
                    assert_eq!(&b[4..], &[0; 4], "one colour: index 0");
                }
                // The indices are the nearest palette entries (up to float ties).
                let pal = crate::bc::palette::bc1_palette_f32(c0, c1, true);
                let n = if c0 == c1 { 1 } else { 4 };
                let bits = u32::from_le_bytes([b[4], b[5], b[6], b[7]]);
                for t in 0..16 {
                    let e = |i: usize| (0..3).map(|k| (pal[i][k] - px[t][k] as f32).powi(2)).sum::<f32>();
                    let got = e((bits >> (2 * t)) as usize & 3);
                    let min = (0..n).map(e).fold(f32::INFINITY, f32::min);
                    assert!(got <= min + 1e-2 * (1.0 + min), "texel {t}: {got} vs {min} in {px:?}");
                }
            }
            // `normal` is not `fast` plus work (another start), so not better on every block:
            // on these 400 it is 1.8 % lower in all, and at most 1.30× `fast`'s on one block.
            let (ef, en) = (block_error(&px, &fast), block_error(&px, &normal));
            assert!(en <= 1.5 * ef + 1.0, "normal {en} fast {ef} {px:?}");
            sum_fast += ef as f64;
            sum_normal += en as f64;
        }
        assert!(sum_normal < 0.99 * sum_fast, "normal {sum_normal} fast {sum_fast}");
    }

    #[test]
    fn two_colour_blocks_that_fit_565_are_exact() {
        // Colours on the 5:6:5 grid (bit-replicated 8-bit values are the expanded fields).
        let e5 = |v: u8| (v << 3) | (v >> 2);
        let e6 = |v: u8| (v << 2) | (v >> 4);
        let a = [e5(27), e6(50), e5(3), 255];
        let b = [e5(2), e6(9), e5(30), 255];
        let px: [[u8; 4]; 16] = std::array::from_fn(|t| if t % 5 < 2 { a } else { b });
        for q in [Quality::Fast, Quality::Normal] {
            let blk = encode_block_reference(&px, q);
            let dec = crate::bc::bc1::decode_block(&blk);
            assert_eq!(dec, px, "{q:?}");
        }
    }

    #[test]
    fn row_encoding_matches_per_block_encoding_with_fallbacks() {
        // 37 × 9: partial blocks on the right and bottom, a constant area, cut-out texels.
        let (w, h) = (37usize, 9usize);
        let mut r = rng(3);
        let mut rgba = vec![0u8; w * h * 4];
        for y in 0..h {
            for x in 0..w {
                let o = (y * w + x) * 4;
                let px = if x < 8 {
                    [40, 80, 120, 255]
                } else {
                    [r(), (x * 7) as u8, (y * 20) as u8, if x > 30 && y < 4 { r() } else { 255 }]
                };
                rgba[o..o + 4].copy_from_slice(&px);
            }
        }
        let bw = w.div_ceil(4);
        for mode in [
            ColorMode { four_only: false, alpha_cutoff: Some(128) },
            ColorMode { four_only: false, alpha_cutoff: None },
            ColorMode { four_only: true, alpha_cutoff: None },
        ] {
            for q in [Quality::Fast, Quality::Normal] {
                for v3 in [None, simd::x86_64_v3()] {
                    for by in 0..h.div_ceil(4) {
                        let mut out = vec![0u8; bw * 16];
                        let slots = BlockSlots::new(&mut out, 16, 8, bw);
                        encode_row_on(LevelRow::new(&rgba, w, h, by), mode, q, v3, slots);
                        for bx in 0..bw {
                            let px = crate::bc::gather(&rgba, w, h, bx, by);
                            let opaque = mode.alpha_cutoff.is_none()
                                || mode.four_only
                                || px.iter().all(|p| p[3] >= mode.alpha_cutoff.unwrap_or(0));
                            let uniform = px.iter().all(|p| p[..3] == px[0][..3]);
                            let want = if opaque && !uniform {
                                encode_block_reference(&px, q)
                            } else {
                                encode_color(&px, mode, q)
                            };
                            assert_eq!(
                                out[bx * 16 + 8..bx * 16 + 16],
                                want,
                                "{mode:?} {q:?} block {bx},{by}"
                            );
                            assert_eq!(out[bx * 16..bx * 16 + 8], [0; 8], "other bytes untouched");
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod timing {
    use super::*;

    /// Not a check: ns per block of the lane kernel (random blocks, or the blocks of the image
    /// named by `KILN_TIME_IMAGE`) and of `encode` on a constant image, best of 30.
    /// `cargo test --release -p kiln-bake --lib time_kernel -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn time_kernel() {
        let mut rng = crate::test_rng::XorShift64(1);
        let mut r = move || rng.next() as u32;
        let mut groups: Vec<[[u32; LANES]; 16]> =
            (0..1024).map(|_| std::array::from_fn(|_| std::array::from_fn(|_| r() & 0x3F3F3F3F))).collect();
        if let Ok(path) = std::env::var("KILN_TIME_IMAGE") {
            let (img, _) =
                crate::io::image::read_image(std::path::Path::new(&path), crate::image::ColorSpace::Srgb)
                    .unwrap();
            let rgba = crate::bc::rgba8_from_image(&img).unwrap();
            let (w, h) = (img.width as usize, img.height as usize);
            groups.clear();
            for by in 0..h / 4 {
                for bx0 in (0..w / 4 - LANES).step_by(LANES) {
                    groups.push(std::array::from_fn(|t| {
                        std::array::from_fn(|l| {
                            let o = ((by * 4 + t / 4) * w + (bx0 + l) * 4 + t % 4) * 4;
                            u32::from_le_bytes([rgba[o], rgba[o + 1], rgba[o + 2], rgba[o + 3]])
                        })
                    }));
                }
            }
            groups.truncate(4096);
            for q in [Quality::Fast, Quality::Normal] {
                let mut ns = f64::INFINITY;
                for _ in 0..10 {
                    let t = std::time::Instant::now();
                    let opts = crate::bc::EncodeOptions { quality: q, alpha_cutoff: None };
                    let _ = crate::bc::encode(
                        crate::texture::TextureFormat::Bc1,
                        &rgba,
                        w as u32,
                        h as u32,
                        opts,
                    );
                    ns = ns.min(t.elapsed().as_secs_f64() * 1e9 / ((w / 4) * (h / 4)) as f64);
                }
                eprintln!("{q:?} image encode: {ns:.1} ns/block = {:.0} Mpix/s", 16e3 / ns);
            }
        }
        let n = groups.len() as f64;
        for q in [Quality::Fast, Quality::Normal] {
            let mut ns = f64::INFINITY;
            for _ in 0..30 {
                let t = std::time::Instant::now();
                let _ = crate::bc::encode(
                    crate::texture::TextureFormat::Bc1,
                    &vec![7u8; 512 * 512 * 4],
                    512,
                    512,
                    crate::bc::EncodeOptions { quality: q, alpha_cutoff: None },
                );
                ns = ns.min(t.elapsed().as_secs_f64() * 1e9 / (128.0 * 128.0));
            }
            eprintln!("{q:?} constant image encode: {ns:.1} ns/block");
        }
        for q in [Quality::Fast, Quality::Normal] {
            for wide in [None, simd::x86_64_v3()] {
                let mut acc = 0u8;
                let mut ns = f64::INFINITY;
                for _ in 0..30 {
                    let t = std::time::Instant::now();
                    for g in &groups {
                        acc ^= kernel_group(g, q, wide)[3][5];
                    }
                    ns = ns.min(t.elapsed().as_secs_f64() * 1e9 / (n * LANES as f64));
                }
                eprintln!(
                    "{q:?} wide {}: {ns:.1} ns/block = {:.0} Mpix/s ({acc})",
                    wide.is_some(),
                    16e3 / ns
                );
            }
            if let Some(avx512) = simd::avx512() {
                let mut acc = 0u8;
                let mut ns = f64::INFINITY;
                for _ in 0..30 {
                    let t = std::time::Instant::now();
                    for g in groups.chunks_exact(2) {
                        acc ^= kernel_group16(&g[0], &g[1], q, avx512)[3][5];
                    }
                    ns = ns.min(t.elapsed().as_secs_f64() * 1e9 / (n * LANES as f64));
                }
                eprintln!("{q:?} AVX-512: {ns:.1} ns/block = {:.0} Mpix/s ({acc})", 16e3 / ns);
            }
        }
    }
}
