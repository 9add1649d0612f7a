//! BC7: RGBA in 16-byte blocks with eight modes (1–3 subsets from 64 partitions, 4–8-bit
//! endpoints with p-bits, 2–4-bit indices, channel rotation and index selection in modes 4/5).
//!
//! Reference: Khronos Data Format Specification 1.3, section 22 ("BC7"); Microsoft,
//! "BC7 format" (Direct3D 11). The partition and anchor tables below are the specification's.

/// Per-mode layout, as in the specification's mode table.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ModeInfo {
    pub subsets: usize,
    pub partition_bits: u32,
    pub rotation_bits: u32,
    pub isel_bits: u32,
    pub color_bits: u32,
    pub alpha_bits: u32,
    pub endpoint_pbits: bool,
    pub shared_pbits: bool,
    pub index_bits: u32,
    pub index2_bits: u32,
}

#[allow(clippy::too_many_arguments)] // mirrors the specification's mode table columns
const fn m(
    s: usize,
    pb: u32,
    rb: u32,
    ib: u32,
    cb: u32,
    ab: u32,
    ep: bool,
    sp: bool,
    i1: u32,
    i2: u32,
) -> ModeInfo {
    ModeInfo {
        subsets: s,
        partition_bits: pb,
        rotation_bits: rb,
        isel_bits: ib,
        color_bits: cb,
        alpha_bits: ab,
        endpoint_pbits: ep,
        shared_pbits: sp,
        index_bits: i1,
        index2_bits: i2,
    }
}

pub(crate) const MODES: [ModeInfo; 8] = [
    m(3, 4, 0, 0, 4, 0, true, false, 3, 0),
    m(2, 6, 0, 0, 6, 0, false, true, 3, 0),
    m(3, 6, 0, 0, 5, 0, false, false, 2, 0),
    m(2, 6, 0, 0, 7, 0, true, false, 2, 0),
    m(1, 0, 2, 1, 5, 6, false, false, 2, 3),
    m(1, 0, 2, 0, 7, 8, false, false, 2, 2),
    m(1, 0, 0, 0, 7, 7, true, false, 4, 0),
    m(2, 6, 0, 0, 5, 5, true, false, 2, 0),
];

/// Two-subset partitions: bit `t` is the subset of texel `t`.
pub(crate) const PARTITIONS2: [u16; 64] = [
    0xcccc, 0x8888, 0xeeee, 0xecc8, 0xc880, 0xfeec, 0xfec8, 0xec80, 0xc800, 0xffec, 0xfe80, 0xe800, 0xffe8,
    0xff00, 0xfff0, 0xf000, 0xf710, 0x008e, 0x7100, 0x08ce, 0x008c, 0x7310, 0x3100, 0x8cce, 0x088c, 0x3110,
    0x6666, 0x366c, 0x17e8, 0x0ff0, 0x718e, 0x399c, 0xaaaa, 0xf0f0, 0x5a5a, 0x33cc, 0x3c3c, 0x55aa, 0x9696,
    0xa55a, 0x73ce, 0x13c8, 0x324c, 0x3bdc, 0x6996, 0xc33c, 0x9966, 0x0660, 0x0272, 0x04e4, 0x4e40, 0x2720,
    0xc936, 0x936c, 0x39c6, 0x639c, 0x9336, 0x9cc6, 0x817e, 0xe718, 0xccf0, 0x0fcc, 0x7744, 0xee22,
];

/// Three-subset partitions: bits `2t..2t+2` are the subset of texel `t`.
pub(crate) const PARTITIONS3: [u32; 64] = [
    0xaa685050, 0x6a5a5040, 0x5a5a4200, 0x5450a0a8, 0xa5a50000, 0xa0a05050, 0x5555a0a0, 0x5a5a5050,
    0xaa550000, 0xaa555500, 0xaaaa5500, 0x90909090, 0x94949494, 0xa4a4a4a4, 0xa9a59450, 0x2a0a4250,
    0xa5945040, 0x0a425054, 0xa5a5a500, 0x55a0a0a0, 0xa8a85454, 0x6a6a4040, 0xa4a45000, 0x1a1a0500,
    0x0050a4a4, 0xaaa59090, 0x14696914, 0x69691400, 0xa08585a0, 0xaa821414, 0x50a4a450, 0x6a5a0200,
    0xa9a58000, 0x5090a0a8, 0xa8a09050, 0x24242424, 0x00aa5500, 0x24924924, 0x24499224, 0x50a50a50,
    0x500aa550, 0xaaaa4444, 0x66660000, 0xa5a0a5a0, 0x50a050a0, 0x69286928, 0x44aaaa44, 0x66666600,
    0xaa444444, 0x54a854a8, 0x95809580, 0x96969600, 0xa85454a8, 0x80959580, 0xaa141414, 0x96960000,
    0xaaaa1414, 0xa05050a0, 0xa0a5a5a0, 0x96000000, 0x40804080, 0xa9a8a9a8, 0xaaaaaa44, 0x2a4a5254,
];

/// Anchor texel of subset 1 in two-subset partitions.
pub(crate) const ANCHOR2: [u8; 64] = [
    15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 2, 8, 2, 2, 8, 8, 15, 2, 8, 2, 2, 8,
    8, 2, 2, 15, 15, 6, 8, 2, 8, 15, 15, 2, 8, 2, 2, 2, 15, 15, 6, 6, 2, 6, 8, 15, 15, 2, 2, 15, 15, 15, 15,
    15, 2, 2, 15,
];

/// Anchor texel of subset 1 in three-subset partitions.
pub(crate) const ANCHOR3_1: [u8; 64] = [
    3, 3, 15, 15, 8, 3, 15, 15, 8, 8, 6, 6, 6, 5, 3, 3, 3, 3, 8, 15, 3, 3, 6, 10, 5, 8, 8, 6, 8, 5, 15, 15,
    8, 15, 3, 5, 6, 10, 8, 15, 15, 3, 15, 5, 15, 15, 15, 15, 3, 15, 5, 5, 5, 8, 5, 10, 5, 10, 8, 13, 15, 12,
    3, 3,
];

/// Anchor texel of subset 2 in three-subset partitions.
pub(crate) const ANCHOR3_2: [u8; 64] = [
    15, 8, 8, 3, 15, 15, 3, 8, 15, 15, 15, 15, 15, 15, 15, 8, 15, 8, 15, 3, 15, 8, 15, 8, 3, 15, 6, 10, 15,
    15, 10, 8, 15, 3, 15, 10, 10, 8, 9, 10, 6, 15, 8, 15, 3, 6, 6, 8, 15, 3, 15, 15, 15, 15, 15, 15, 15, 15,
    15, 15, 3, 15, 15, 8,
];

/// Interpolation weights (out of 64) for 2-, 3- and 4-bit indices.
pub(crate) const WEIGHTS2: [u32; 4] = [0, 21, 43, 64];
pub(crate) const WEIGHTS3: [u32; 8] = [0, 9, 18, 27, 37, 46, 55, 64];
pub(crate) const WEIGHTS4: [u32; 16] = [0, 4, 9, 13, 17, 21, 26, 30, 34, 38, 43, 47, 51, 55, 60, 64];

pub(crate) fn weights(bits: u32) -> &'static [u32] {
    match bits {
        2 => &WEIGHTS2,
        3 => &WEIGHTS3,
        _ => &WEIGHTS4,
    }
}

/// Per integer position `v` in 0..=64: the first index whose weight is at least `v`.
const fn first_at_least(w: &[u32]) -> [u8; 65] {
    let mut t = [0u8; 65];
    let mut v = 0;
    while v <= 64 {
        let mut k = 0;
        while w[k] < v as u32 {
            k += 1;
        }
        t[v] = k as u8;
        v += 1;
    }
    t
}

/// [`first_at_least`] of the 2-, 3- and 4-bit weights.
static FIRST_AT_LEAST: [[u8; 65]; 3] =
    [first_at_least(&WEIGHTS2), first_at_least(&WEIGHTS3), first_at_least(&WEIGHTS4)];

/// Subset of texel `t` in partition `p` of a mode with `subsets` subsets.
#[inline]
pub(crate) fn subset_of(subsets: usize, p: usize, t: usize) -> usize {
    match subsets {
        2 => (PARTITIONS2[p] >> t) as usize & 1,
        3 => (PARTITIONS3[p] >> (2 * t)) as usize & 3,
        _ => 0,
    }
}

/// Whether texel `t` is an anchor (its index is stored with one bit less).
#[inline]
pub(crate) fn is_anchor(subsets: usize, p: usize, t: usize) -> bool {
    t == 0
        || match subsets {
            2 => t == ANCHOR2[p] as usize,
            3 => t == ANCHOR3_1[p] as usize || t == ANCHOR3_2[p] as usize,
            _ => false,
        }
}

/// Expands an `n`-bit endpoint component (p-bit included) to 8 bits.
#[inline]
pub(crate) fn expand(v: u32, n: u32) -> u32 {
    let x = v << (8 - n);
    x | (x >> n)
}

/// Interpolates two expanded endpoints with weight `w` of 64.
#[inline]
pub(crate) fn lerp(e0: u32, e1: u32, w: u32) -> u32 {
    ((64 - w) * e0 + w * e1 + 32) >> 6
}

/// Little-endian bit reader over a 128-bit block.
struct Bits(u128, u32);

impl Bits {
    fn take(&mut self, n: u32) -> u32 {
        if n == 0 {
            return 0;
        }
        let v = (self.0 >> self.1) as u32 & ((1u32 << n) - 1);
        self.1 += n;
        v
    }
}

/// Decodes one BC7 block to 16 RGBA8 texels (row-major). A block with no mode bit set (the
/// reserved mode 8) decodes to transparent black, as the specification requires.
pub fn decode_block(b: &[u8]) -> [[u8; 4]; 16] {
    let v = u128::from_le_bytes(b[..16].try_into().unwrap_or([0; 16]));
    if v & 0xFF == 0 {
        return [[0; 4]; 16];
    }
    let mode = (v as u32 & 0xFF).trailing_zeros() as usize;
    let mi = MODES[mode];
    let mut r = Bits(v, mode as u32 + 1);
    let partition = r.take(mi.partition_bits) as usize;
    let rotation = r.take(mi.rotation_bits);
    let isel = r.take(mi.isel_bits);
    let ne = 2 * mi.subsets;
    let mut ep = [[0u32; 4]; 6];
    for c in 0..3 {
        for e in ep.iter_mut().take(ne) {
            e[c] = r.take(mi.color_bits);
        }
    }
    for e in ep.iter_mut().take(ne) {
        e[3] = if mi.alpha_bits > 0 { r.take(mi.alpha_bits) } else { 255 };
    }
    let (mut cb, mut ab) = (mi.color_bits, mi.alpha_bits);
    if mi.endpoint_pbits || mi.shared_pbits {
        cb += 1;
        if ab > 0 {
            ab += 1;
        }
        let mut pbits = [0u32; 6];
        if mi.endpoint_pbits {
            for p in pbits.iter_mut().take(ne) {
                *p = r.take(1);
            }
        } else {
            for s in 0..mi.subsets {
                let p = r.take(1);
                pbits[2 * s] = p;
                pbits[2 * s + 1] = p;
            }
        }
        for (e, p) in ep.iter_mut().zip(pbits).take(ne) {
            for x in &mut e[..3] {
                *x = (*x << 1) | p;
            }
            if mi.alpha_bits > 0 {
                e[3] = (e[3] << 1) | p;
            }
        }
    }
    for e in ep.iter_mut().take(ne) {
        for x in &mut e[..3] {
            *x = expand(*x, cb);
        }
        if ab > 0 {
            e[3] = expand(e[3], ab);
        }
    }
    let mut idx1 = [0u32; 16];
    for (t, i) in idx1.iter_mut().enumerate() {
        let anchor = is_anchor(mi.subsets, partition, t);
        *i = r.take(mi.index_bits - anchor as u32);
    }
    let mut idx2 = [0u32; 16];
    if mi.index2_bits > 0 {
        for (t, i) in idx2.iter_mut().enumerate() {
            *i = r.take(mi.index2_bits - (t == 0) as u32);
        }
    }
    std::array::from_fn(|t| {
        let s = subset_of(mi.subsets, partition, t);
        let (e0, e1) = (ep[2 * s], ep[2 * s + 1]);
        let (wc, wa) = if mi.index2_bits == 0 {
            let w = weights(mi.index_bits)[idx1[t] as usize];
            (w, w)
        } else if isel == 0 {
            (weights(mi.index_bits)[idx1[t] as usize], weights(mi.index2_bits)[idx2[t] as usize])
        } else {
            (weights(mi.index2_bits)[idx2[t] as usize], weights(mi.index_bits)[idx1[t] as usize])
        };
        let mut px = [0u8; 4];
        for c in 0..3 {
            px[c] = lerp(e0[c], e1[c], wc) as u8;
        }
        px[3] = lerp(e0[3], e1[3], wa) as u8;
        match rotation {
            1 => px.swap(0, 3),
            2 => px.swap(1, 3),
            3 => px.swap(2, 3),
            _ => {}
        }
        px
    })
}

// ---------------------------------------------------------------------------------------
// Encoder
//
// Per block: candidate (mode, partition, rotation, index selection) combinations are
// ranked cheaply (partitions by an error estimate per subset: the residual off its
// principal axis plus the snapping of its texels to a palette of the mode's size spread
// evenly between the extreme projections on that axis),
// the most promising get a quick fit (principal-axis endpoints, quantization with the
// best p-bits, index assignment against the exact integer palette, least-squares refits),
// and the few best are refined by greedy ±1 steps on every stored endpoint field and p-bit.
// Error: squared difference of the decoded RGBA8 texels, all four channels weighted 1, in
// the space the texels are given in (sRGB-encoded values for sRGB textures).
// Based on: the BC7 search structure of Intel's ISPC Texture Compressor and Richard
// Geldreich's bc7e (partition pre-ranking, least-squares endpoint refinement, p-bit search).

use super::Quality;

mod rank;

/// p-bit layout of a mode.
#[derive(Clone, Copy, PartialEq, Eq)]
enum PBits {
    None,
    PerEndpoint,
    Shared,
}

/// What one subset fit is constrained by.
#[derive(Clone, Copy)]
struct Spec {
    /// Channels fitted (3: RGB, 4: RGBA, 1: the scalar channel of modes 4/5).
    nc: usize,
    /// Stored bits per channel (p-bit excluded).
    bits: [u32; 4],
    pbits: PBits,
    ibits: u32,
    /// Weight of channel 3's squared error (large for opaque blocks, so that the p-bits of
    /// modes 6/7 keep alpha at 255 instead of trading it for colour precision).
    aw: f32,
}

/// A fitted subset: stored endpoint fields, p-bits, indices of its texels, error.
#[derive(Clone, Copy)]
struct Fit {
    q: [[u32; 4]; 2],
    p: [u32; 2],
    idx: [u8; 16],
    err: f32,
}

#[inline]
fn full_bits(spec: &Spec, c: usize) -> u32 {
    spec.bits[c] + (spec.pbits != PBits::None) as u32
}

/// Decoded 8-bit endpoint channel value.
#[inline]
fn decoded(spec: &Spec, q: u32, p: u32, c: usize) -> u32 {
    let n = full_bits(spec, c);
    let v = if spec.pbits == PBits::None { q } else { (q << 1) | p };
    if n >= 8 {
        v
    } else {
        expand(v, n)
    }
}

/// Best stored value for a float target with p-bit `p`, and its squared error.
#[inline]
fn quantize_channel(spec: &Spec, x: f32, p: u32, c: usize) -> (u32, f32) {
    let b = spec.bits[c];
    let max = (1u32 << b) - 1;
    let n = full_bits(spec, c);
    let scale = ((1u32 << n) - 1) as f32 / 255.0;
    let guess = if spec.pbits == PBits::None { x * scale } else { (x * scale - p as f32) / 2.0 };
    // Rounded by truncating the clamped value + 0.5 (the same after the clamp as `round`, which
    // is a library call on SSE2).
    let g = (guess + 0.5).clamp(0.0, max as f32) as i32;
    let mut best = (g as u32, f32::INFINITY);
    for q in (g - 1).max(0)..=(g + 1).min(max as i32) {
        let d = decoded(spec, q as u32, p, c) as f32 - x;
        if d * d < best.1 {
            best = (q as u32, d * d);
        }
    }
    best
}

/// Quantizes float endpoints, choosing p-bits by endpoint error.
fn quantize_endpoints<const NC: usize>(spec: &Spec, e: &[[f32; 4]; 2]) -> ([[u32; 4]; 2], [u32; 2]) {
    let mut q = [[0u32; 4]; 2];
    let mut p = [0u32; 2];
    let quant = |j: usize, pb: u32| {
        let mut out = [0u32; 4];
        let mut err = 0.0;
        for c in 0..NC {
            let (v, e2) = quantize_channel(spec, e[j][c], pb, c);
            out[c] = v;
            err += if c == 3 { e2 * spec.aw } else { e2 };
        }
        (out, err)
    };
    match spec.pbits {
        PBits::None => {
            q[0] = quant(0, 0).0;
            q[1] = quant(1, 0).0;
        }
        PBits::PerEndpoint => {
            for j in 0..2 {
                let (a, ea) = quant(j, 0);
                let (b, eb) = quant(j, 1);
                if ea <= eb {
                    q[j] = a;
                } else {
                    q[j] = b;
                    p[j] = 1;
                }
            }
        }
        PBits::Shared => {
            let (a0, e0) = quant(0, 0);
            let (a1, e1) = quant(1, 0);
            let (b0, f0) = quant(0, 1);
            let (b1, f1) = quant(1, 1);
            if e0 + e1 <= f0 + f1 {
                q = [a0, a1];
            } else {
                q = [b0, b1];
                p = [1, 1];
            }
        }
    }
    (q, p)
}

/// Assigns indices to the texels `x` against the decoded palette of (q, p); returns the error.
fn assign<const NC: usize>(
    spec: &Spec,
    x: &[[f32; 4]],
    q: &[[u32; 4]; 2],
    p: &[u32; 2],
    idx: &mut [u8; 16],
) -> f32 {
    let w = weights(spec.ibits);
    let mut e0 = [0i32; 4];
    let mut e1 = [0i32; 4];
    for c in 0..NC {
        e0[c] = decoded(spec, q[0][c], p[0], c) as i32;
        e1[c] = decoded(spec, q[1][c], p[1], c) as i32;
    }
    let mut pal = [[0f32; 4]; 16];
    for (k, &wk) in w.iter().enumerate() {
        for c in 0..NC {
            pal[k][c] = lerp(e0[c] as u32, e1[c] as u32, wk) as f32;
        }
    }
    let mut dir = [0f32; 4];
    let mut len2 = 0.0;
    for c in 0..NC {
        dir[c] = (e1[c] - e0[c]) as f32;
        len2 += dir[c] * dir[c];
    }
    let last = w.len() - 1;
    let first = &FIRST_AT_LEAST[spec.ibits as usize - 2];
    let mut err = 0.0;
    let dist = |k: usize, px: &[f32; 4]| {
        let mut d = 0.0;
        for c in 0..NC {
            let t = pal[k][c] - px[c];
            d += if c == 3 { t * t * spec.aw } else { t * t };
        }
        d
    };
    for (i, px) in x.iter().enumerate() {
        if len2 == 0.0 {
            idx[i] = 0;
            err += dist(0, px);
            continue;
        }
        let mut t = 0.0;
        for c in 0..NC {
            t += (px[c] - e0[c] as f32) * dir[c];
        }
        let t64 = (t / len2 * 64.0).clamp(0.0, 64.0);
        // First weight not below t64 (the weights are integers: not below its ceiling);
        // compare it with its lower neighbour (and one more).
        let floor = t64 as usize;
        let ceil = (floor + ((floor as f32) < t64) as usize).min(64);
        let mut k = first[ceil] as usize;
        let mut best = dist(k, px);
        if k > 0 {
            let d = dist(k - 1, px);
            if d < best {
                best = d;
                k -= 1;
                if k > 0 {
                    let d2 = dist(k - 1, px);
                    if d2 < best {
                        best = d2;
                        k -= 1;
                    }
                }
            } else if k < last {
                let d2 = dist(k + 1, px);
                if d2 < best {
                    best = d2;
                    k += 1;
                }
            }
        }
        idx[i] = k as u8;
        err += best;
    }
    err
}

/// Least-squares float endpoints for given indices (None when degenerate).
fn least_squares<const NC: usize>(spec: &Spec, x: &[[f32; 4]], idx: &[u8; 16]) -> Option<[[f32; 4]; 2]> {
    let w = weights(spec.ibits);
    let (mut aa, mut bb, mut ab) = (0.0f32, 0.0f32, 0.0f32);
    let mut ax = [0f32; 4];
    let mut bx = [0f32; 4];
    for (i, px) in x.iter().enumerate() {
        let t = w[idx[i] as usize] as f32 / 64.0;
        let s = 1.0 - t;
        aa += s * s;
        bb += t * t;
        ab += s * t;
        for c in 0..NC {
            ax[c] += s * px[c];
            bx[c] += t * px[c];
        }
    }
    let det = aa * bb - ab * ab;
    if det.abs() < 1e-6 {
        return None;
    }
    let inv = 1.0 / det;
    let mut e = [[0f32; 4]; 2];
    for c in 0..NC {
        e[0][c] = ((ax[c] * bb - bx[c] * ab) * inv).clamp(0.0, 255.0);
        e[1][c] = ((bx[c] * aa - ax[c] * ab) * inv).clamp(0.0, 255.0);
    }
    Some(e)
}

/// Mean and principal axis of texels over `nc` channels.
fn axis_of<const NC: usize>(x: &[[f32; 4]]) -> ([f32; 4], [f32; 4]) {
    let n = x.len().max(1) as f32;
    let mut mean = [0f32; 4];
    for px in x {
        for c in 0..NC {
            mean[c] += px[c];
        }
    }
    for m in &mut mean {
        *m /= n;
    }
    let mut cov = [[0f32; 4]; 4];
    for px in x {
        let mut d = [0f32; 4];
        for c in 0..NC {
            d[c] = px[c] - mean[c];
        }
        for a in 0..NC {
            for b in a..NC {
                cov[a][b] += d[a] * d[b];
            }
        }
    }
    for a in 0..NC {
        for b in 0..a {
            cov[a][b] = cov[b][a];
        }
    }
    (mean, power_axis(&cov, NC).0)
}

/// Dominant eigenvector and eigenvalue of a symmetric matrix (power iteration).
#[inline(always)]
fn power_axis(cov: &[[f32; 4]; 4], nc: usize) -> ([f32; 4], f32) {
    let mut v = [0f32; 4];
    // Start from the column with the largest diagonal entry.
    let mut big = 0;
    for c in 0..nc {
        if cov[c][c] > cov[big][big] {
            big = c;
        }
    }
    for c in 0..nc {
        v[c] = cov[c][big];
    }
    if v.iter().all(|&a| a == 0.0) {
        v[0] = 1.0;
    }
    let mut lambda = 0.0;
    for _ in 0..6 {
        let mut w = [0f32; 4];
        for a in 0..nc {
            for b in 0..nc {
                w[a] += cov[a][b] * v[b];
            }
        }
        let norm = w.iter().map(|c| c * c).sum::<f32>().sqrt();
        if norm < 1e-9 {
            break;
        }
        lambda = norm;
        v = w.map(|c| c / norm);
    }
    let norm = v.iter().map(|c| c * c).sum::<f32>().sqrt().max(1e-9);
    (v.map(|c| c / norm), lambda)
}

/// [`fit_subset_nc`] for the spec's channel count.
fn fit_subset(spec: &Spec, x: &[[f32; 4]], iters: usize) -> Fit {
    match spec.nc {
        1 => fit_subset_nc::<1>(spec, x, iters),
        3 => fit_subset_nc::<3>(spec, x, iters),
        _ => fit_subset_nc::<4>(spec, x, iters),
    }
}

/// Fits one subset: principal-axis start, then `iters` rounds of quantize → assign → refit.
fn fit_subset_nc<const NC: usize>(spec: &Spec, x: &[[f32; 4]], iters: usize) -> Fit {
    let (mean, axis) = axis_of::<NC>(x);
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for px in x {
        let mut t = 0.0;
        for c in 0..NC {
            t += (px[c] - mean[c]) * axis[c];
        }
        lo = lo.min(t);
        hi = hi.max(t);
    }
    let mut e = [[0f32; 4]; 2];
    for c in 0..NC {
        e[0][c] = (mean[c] + axis[c] * lo).clamp(0.0, 255.0);
        e[1][c] = (mean[c] + axis[c] * hi).clamp(0.0, 255.0);
    }
    let mut best = Fit { q: [[0; 4]; 2], p: [0; 2], idx: [0; 16], err: f32::INFINITY };
    for _ in 0..iters.max(1) {
        let (q, p) = quantize_endpoints::<NC>(spec, &e);
        let mut idx = [0u8; 16];
        let err = assign::<NC>(spec, x, &q, &p, &mut idx);
        if err < best.err {
            best = Fit { q, p, idx, err };
        } else {
            break;
        }
        match least_squares::<NC>(spec, x, &idx) {
            Some(n) => e = n,
            None => break,
        }
    }
    best
}

/// [`polish_nc`] for the spec's channel count.
fn polish(spec: &Spec, x: &[[f32; 4]], f: Fit, rounds: usize) -> Fit {
    match spec.nc {
        1 => polish_nc::<1>(spec, x, f, rounds),
        3 => polish_nc::<3>(spec, x, f, rounds),
        _ => polish_nc::<4>(spec, x, f, rounds),
    }
}

/// Greedy ±1 steps on every stored endpoint field and p-bit flips while the error drops.
fn polish_nc<const NC: usize>(spec: &Spec, x: &[[f32; 4]], mut f: Fit, rounds: usize) -> Fit {
    let mut idx = [0u8; 16];
    for _ in 0..rounds {
        let mut improved = false;
        for j in 0..2 {
            for c in 0..NC {
                let max = (1u32 << spec.bits[c]) - 1;
                for d in [-1i32, 1] {
                    let v = f.q[j][c] as i32 + d;
                    if v < 0 || v > max as i32 {
                        continue;
                    }
                    let mut q = f.q;
                    q[j][c] = v as u32;
                    let err = assign::<NC>(spec, x, &q, &f.p, &mut idx);
                    if err < f.err {
                        f = Fit { q, p: f.p, idx, err };
                        improved = true;
                    }
                }
            }
        }
        if spec.pbits != PBits::None {
            let flips: &[[u32; 2]] =
                if spec.pbits == PBits::Shared { &[[1, 1]] } else { &[[1, 0], [0, 1], [1, 1]] };
            for fl in flips {
                let p = [f.p[0] ^ fl[0], f.p[1] ^ fl[1]];
                let err = assign::<NC>(spec, x, &f.q, &p, &mut idx);
                if err < f.err {
                    f = Fit { q: f.q, p, idx, err };
                    improved = true;
                }
            }
        }
        // Refit to the current indices once more.
        if let Some(e) = least_squares::<NC>(spec, x, &f.idx) {
            let (q, p) = quantize_endpoints::<NC>(spec, &e);
            let err = assign::<NC>(spec, x, &q, &p, &mut idx);
            if err < f.err {
                f = Fit { q, p, idx, err };
                improved = true;
            }
        }
        if !improved {
            break;
        }
    }
    f
}

/// A complete candidate encoding of a block.
#[derive(Clone)]
struct Candidate {
    mode: usize,
    partition: usize,
    rotation: u32,
    isel: u32,
    /// Colour (or RGBA) fits per subset (the first `subsets`); for modes 4/5 `fits[1]` is
    /// the scalar channel.
    fits: [Fit; 3],
    err: f32,
}

/// The unused fits of a [`Candidate`].
const NO_FIT: Fit = Fit { q: [[0; 4]; 2], p: [0; 2], idx: [0; 16], err: 0.0 };

/// Up to 16 texels (a subset's, in texel order).
struct Texels {
    x: [[f32; 4]; 16],
    n: usize,
}

impl std::ops::Deref for Texels {
    type Target = [[f32; 4]];
    fn deref(&self) -> &[[f32; 4]] {
        &self.x[..self.n]
    }
}

fn spec_of(mode: usize, opaque: bool) -> Spec {
    let mi = MODES[mode];
    let pbits = if mi.endpoint_pbits {
        PBits::PerEndpoint
    } else if mi.shared_pbits {
        PBits::Shared
    } else {
        PBits::None
    };
    let nc = if mi.alpha_bits > 0 { 4 } else { 3 };
    let ab = if mi.alpha_bits > 0 { mi.alpha_bits } else { 8 };
    let aw = if opaque { 1024.0 } else { 1.0 };
    Spec { nc, bits: [mi.color_bits, mi.color_bits, mi.color_bits, ab], pbits, ibits: mi.index_bits, aw }
}

/// Texels of subset `s` of a partition.
fn subset_texels(px: &[[f32; 4]; 16], subsets: usize, partition: usize, s: usize) -> Texels {
    let mut out = Texels { x: [[0.0; 4]; 16], n: 0 };
    for (t, p) in px.iter().enumerate() {
        if subset_of(subsets, partition, t) == s {
            out.x[out.n] = *p;
            out.n += 1;
        }
    }
    out
}

/// Fits a partitioned mode (0, 1, 2, 3, 6, 7) for one partition.
fn fit_partitioned(
    px: &[[f32; 4]; 16],
    mode: usize,
    partition: usize,
    iters: usize,
    alpha_penalty: f32,
) -> Candidate {
    let mi = MODES[mode];
    let spec = spec_of(mode, alpha_penalty == 0.0);
    let mut fits = [NO_FIT; 3];
    let mut err = if spec.nc == 3 { alpha_penalty } else { 0.0 };
    for (s, fit) in fits.iter_mut().enumerate().take(mi.subsets) {
        let x = subset_texels(px, mi.subsets, partition, s);
        *fit = fit_subset(&spec, &x, iters);
        err += fit.err;
    }
    Candidate { mode, partition, rotation: 0, isel: 0, fits, err }
}

/// Fits mode 4 or 5 with a rotation and (mode 4) index selection.
fn fit_separate_alpha(px: &[[f32; 4]; 16], mode: usize, rotation: u32, isel: u32, iters: usize) -> Candidate {
    let mi = MODES[mode];
    let rot = |p: &[f32; 4]| -> [f32; 4] {
        let mut p = *p;
        if rotation > 0 {
            p.swap(rotation as usize - 1, 3);
        }
        p
    };
    let x: [[f32; 4]; 16] = std::array::from_fn(|t| rot(&px[t]));
    let (ci, ai) = if isel == 0 { (mi.index_bits, mi.index2_bits) } else { (mi.index2_bits, mi.index_bits) };
    let cspec = Spec { nc: 3, bits: [mi.color_bits; 4], pbits: PBits::None, ibits: ci, aw: 1.0 };
    let aspec = Spec { nc: 1, bits: [mi.alpha_bits; 4], pbits: PBits::None, ibits: ai, aw: 1.0 };
    let cf = fit_subset(&cspec, &x, iters);
    let ax: [[f32; 4]; 16] = x.map(|p| [p[3], 0.0, 0.0, 0.0]);
    let af = fit_subset(&aspec, &ax, iters);
    let err = cf.err + af.err;
    Candidate { mode, partition: 0, rotation, isel, fits: [cf, af, NO_FIT], err }
}

/// The `k` partitions with the lowest cost for a palette of `entries` (4 or 8) entries
/// (ties: lower number first).
fn best_partitions(costs: &[[f32; 2]], entries: usize, k: usize) -> Picks {
    let e = (entries == 8) as usize;
    let k = k.min(MAX_PICKS);
    let mut top = [(0f32, 0u8); MAX_PICKS];
    let mut n = 0;
    for (p, c) in costs.iter().enumerate() {
        let c = c[e];
        // After every entry of equal cost (lower partition numbers first).
        let at = top[..n].iter().position(|&(t, _)| t.total_cmp(&c).is_gt()).unwrap_or(n);
        if at < k {
            n = (n + 1).min(k);
            top.copy_within(at..n - 1, at + 1);
            top[at] = (c, p as u8);
        }
    }
    Picks { p: top.map(|(_, p)| p), n }
}

/// Most partitions [`best_partitions`] picks.
const MAX_PICKS: usize = 12;

/// Partition numbers, best first.
#[derive(Clone, Copy)]
struct Picks {
    p: [u8; MAX_PICKS],
    n: usize,
}

impl Picks {
    fn iter(&self) -> impl Iterator<Item = usize> + '_ {
        self.p[..self.n].iter().map(|&p| p as usize)
    }
}

/// Refines a candidate's fits with [`polish`].
fn polish_candidate(px: &[[f32; 4]; 16], c: &Candidate, rounds: usize, alpha_penalty: f32) -> Candidate {
    let mi = MODES[c.mode];
    let mut out = c.clone();
    if c.mode == 4 || c.mode == 5 {
        let rot = |p: &[f32; 4]| -> [f32; 4] {
            let mut p = *p;
            if c.rotation > 0 {
                p.swap(c.rotation as usize - 1, 3);
            }
            p
        };
        let x: [[f32; 4]; 16] = std::array::from_fn(|t| rot(&px[t]));
        let (ci, ai) =
            if c.isel == 0 { (mi.index_bits, mi.index2_bits) } else { (mi.index2_bits, mi.index_bits) };
        let cspec = Spec { nc: 3, bits: [mi.color_bits; 4], pbits: PBits::None, ibits: ci, aw: 1.0 };
        let aspec = Spec { nc: 1, bits: [mi.alpha_bits; 4], pbits: PBits::None, ibits: ai, aw: 1.0 };
        let ax: [[f32; 4]; 16] = x.map(|p| [p[3], 0.0, 0.0, 0.0]);
        out.fits[0] = polish(&cspec, &x, c.fits[0], rounds);
        out.fits[1] = polish(&aspec, &ax, c.fits[1], rounds);
        out.err = out.fits[0].err + out.fits[1].err;
    } else {
        let spec = spec_of(c.mode, alpha_penalty == 0.0);
        out.err = if spec.nc == 3 { alpha_penalty } else { 0.0 };
        for s in 0..mi.subsets {
            let x = subset_texels(px, mi.subsets, c.partition, s);
            out.fits[s] = polish(&spec, &x, c.fits[s], rounds);
            out.err += out.fits[s].err;
        }
    }
    out
}

/// Little-endian bit writer for a 128-bit block.
struct Writer(u128, u32);

impl Writer {
    fn put(&mut self, v: u32, n: u32) {
        if n > 0 {
            self.0 |= ((v & ((1u32 << n) - 1)) as u128) << self.1;
            self.1 += n;
        }
    }
}

/// Swaps a fit's endpoints (and inverts its indices) so that index `anchor_idx` has a
/// clear top bit, as anchors require.
fn fix_anchor(f: &mut Fit, ibits: u32, anchor_pos: usize, members: &[usize]) {
    let top = 1u8 << (ibits - 1);
    if f.idx[anchor_pos] & top != 0 {
        f.q.swap(0, 1);
        f.p.swap(0, 1);
        let max = (1u8 << ibits) - 1;
        for &m in members {
            f.idx[m] = max - f.idx[m];
        }
    }
}

/// Serialises a candidate.
fn pack(c: &Candidate) -> [u8; 16] {
    let mi = MODES[c.mode];
    let mut fits = c.fits;
    let mut w = Writer(0, 0);
    w.put(1 << c.mode, c.mode as u32 + 1);
    w.put(c.partition as u32, mi.partition_bits);
    w.put(c.rotation, mi.rotation_bits);
    w.put(c.isel, mi.isel_bits);
    if c.mode == 4 || c.mode == 5 {
        let (ci, ai) =
            if c.isel == 0 { (mi.index_bits, mi.index2_bits) } else { (mi.index2_bits, mi.index_bits) };
        let all: Vec<usize> = (0..16).collect();
        fix_anchor(&mut fits[0], ci, 0, &all);
        fix_anchor(&mut fits[1], ai, 0, &all);
        for ch in 0..3 {
            for e in 0..2 {
                w.put(fits[0].q[e][ch], mi.color_bits);
            }
        }
        for e in 0..2 {
            w.put(fits[1].q[e][0], mi.alpha_bits);
        }
        // Primary index set (index_bits) first, then the secondary one.
        let (first, second) = if c.isel == 0 { (&fits[0], &fits[1]) } else { (&fits[1], &fits[0]) };
        for t in 0..16 {
            w.put(first.idx[t] as u32, mi.index_bits - (t == 0) as u32);
        }
        for t in 0..16 {
            w.put(second.idx[t] as u32, mi.index2_bits - (t == 0) as u32);
        }
        return w.0.to_le_bytes();
    }
    // Texels of each subset in order.
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); mi.subsets];
    for t in 0..16 {
        members[subset_of(mi.subsets, c.partition, t)].push(t);
    }
    // Re-index each fit by texel, then fix anchors.
    let mut by_texel: Vec<Fit> = Vec::with_capacity(mi.subsets);
    for (s, f) in fits.iter().enumerate().take(mi.subsets) {
        let mut g = *f;
        g.idx = [0; 16];
        for (k, &t) in members[s].iter().enumerate() {
            g.idx[t] = f.idx[k];
        }
        let anchor = match (mi.subsets, s) {
            (_, 0) => 0,
            (2, _) => ANCHOR2[c.partition] as usize,
            (_, 1) => ANCHOR3_1[c.partition] as usize,
            _ => ANCHOR3_2[c.partition] as usize,
        };
        fix_anchor(&mut g, mi.index_bits, anchor, &members[s]);
        by_texel.push(g);
    }
    let spec = spec_of(c.mode, false);
    for ch in 0..3 {
        for f in &by_texel {
            for e in 0..2 {
                w.put(f.q[e][ch], mi.color_bits);
            }
        }
    }
    if mi.alpha_bits > 0 {
        for f in &by_texel {
            for e in 0..2 {
                w.put(f.q[e][3], mi.alpha_bits);
            }
        }
    }
    match spec.pbits {
        PBits::PerEndpoint => {
            for f in &by_texel {
                w.put(f.p[0], 1);
                w.put(f.p[1], 1);
            }
        }
        PBits::Shared => {
            for f in &by_texel {
                w.put(f.p[0], 1);
            }
        }
        PBits::None => {}
    }
    for t in 0..16 {
        let s = subset_of(mi.subsets, c.partition, t);
        let anchor = is_anchor(mi.subsets, c.partition, t);
        w.put(by_texel[s].idx[t] as u32, mi.index_bits - anchor as u32);
    }
    w.0.to_le_bytes()
}

/// Per 8-bit value, a 7-bit endpoint pair whose weight-21 interpolant decodes to exactly it
/// (mode 5 constant blocks).
fn mode5_single_table() -> &'static [(u8, u8); 256] {
    static T: std::sync::OnceLock<[(u8, u8); 256]> = std::sync::OnceLock::new();
    T.get_or_init(|| {
        let mut t = [(0u8, 0u8); 256];
        let mut err = [u32::MAX; 256];
        for a in 0..128u32 {
            for b in 0..128u32 {
                let v = lerp(expand(a, 7), expand(b, 7), 21);
                for (c, e) in err.iter_mut().enumerate() {
                    let d = (v as i32 - c as i32).unsigned_abs();
                    if d < *e {
                        *e = d;
                        t[c] = (a as u8, b as u8);
                    }
                }
            }
        }
        t
    })
}

/// A constant block in mode 5: colour from the weight-21 table, alpha stored exactly.
fn encode_constant(c: [u8; 4]) -> [u8; 16] {
    let t = mode5_single_table();
    let fit_c = Fit {
        q: [
            [t[c[0] as usize].0 as u32, t[c[1] as usize].0 as u32, t[c[2] as usize].0 as u32, 0],
            [t[c[0] as usize].1 as u32, t[c[1] as usize].1 as u32, t[c[2] as usize].1 as u32, 0],
        ],
        p: [0; 2],
        idx: [1; 16],
        err: 0.0,
    };
    let fit_a =
        Fit { q: [[c[3] as u32, 0, 0, 0], [c[3] as u32, 0, 0, 0]], p: [0; 2], idx: [0; 16], err: 0.0 };
    pack(&Candidate { mode: 5, partition: 0, rotation: 0, isel: 0, fits: [fit_c, fit_a, NO_FIT], err: 0.0 })
}

/// Encodes one BC7 block from 16 RGBA8 texels (row-major).
///
/// Fast: mode 6, and mode 1 on its two best-ranked partitions. Normal: modes 6, 5, 1, 3
/// (and 2, 0) on their best-ranked partitions (2 for modes 1 and 3, 1 for mode 2, 2 for
/// mode 0), modes 4/7 for blocks with alpha, then the best candidate is polished. Best: every mode, every rotation and index
/// selection of modes 4/5, the 12 (two subsets) and 6 (three subsets) best-ranked
/// partitions of each partitioned mode, more refits, and the three best candidates
/// polished. Partitions are ranked per mode by `rank::partition_costs` for the mode's palette
/// size. Constant blocks are exact (mode 5).
pub fn encode_block(px: &[[u8; 4]; 16], quality: Quality) -> [u8; 16] {
    if px.iter().all(|p| *p == px[0]) {
        return encode_constant(px[0]);
    }
    let x: [[f32; 4]; 16] = px.map(|p| p.map(|v| v as f32));
    let opaque = px.iter().all(|p| p[3] == 255);
    // Alpha error of the modes without alpha (they decode A = 255).
    let alpha_penalty: f32 = x.iter().map(|p| (255.0 - p[3]).powi(2)).sum();
    let (iters, k2, k3, k0, polish_n, rounds) = match quality {
        Quality::Fast => (1, 2, 0, 0, 0, 0),
        // Normal tried 4 partitions of modes 1/3 and 2 of mode 2 until the 8-lane ranking:
        // 2 and 1 are 1.4x the speed for 0.00-0.04 dB (bench mean 47.22 -> 47.20 dB).
        Quality::Normal => (2, 2, 1, 2, 1, 4),
        Quality::Best => (3, 12, 6, 6, 3, 16),
    };
    let mut cands: Vec<Candidate> = Vec::with_capacity(24);
    cands.push(fit_partitioned(&x, 6, 0, iters, alpha_penalty));
    let moments = rank::Moments::new(&x);
    let costs2 = if k2 > 0 { rank::partition_costs(&moments, 2, opaque) } else { [[0.0; 2]; 64] };
    // Modes 1 (3-bit indices) and 3, 7 (2-bit) rank the same 64 partitions by their palette size.
    let (p8, p4) = (best_partitions(&costs2, 8, k2), best_partitions(&costs2, 4, k2));
    if opaque || quality == Quality::Best {
        for p in p8.iter() {
            cands.push(fit_partitioned(&x, 1, p, iters, alpha_penalty));
        }
        if quality != Quality::Fast {
            for p in p4.iter() {
                cands.push(fit_partitioned(&x, 3, p, iters, alpha_penalty));
            }
        }
        if k3 > 0 {
            // Mode 0 uses the first 16 of mode 2's 64 three-subset partitions: rank them once.
            let costs3 = rank::partition_costs(&moments, 3, opaque);
            for p in best_partitions(&costs3, 4, k3).iter() {
                cands.push(fit_partitioned(&x, 2, p, iters, alpha_penalty));
            }
            for p in best_partitions(&costs3[..16], 8, k0).iter() {
                cands.push(fit_partitioned(&x, 0, p, iters, alpha_penalty));
            }
        }
    }
    if !opaque {
        for p in p4.iter() {
            cands.push(fit_partitioned(&x, 7, p, iters, alpha_penalty));
        }
    }
    if quality != Quality::Fast {
        let rotations: &[u32] = if quality == Quality::Best { &[0, 1, 2, 3] } else { &[0] };
        for &r in rotations {
            cands.push(fit_separate_alpha(&x, 5, r, 0, iters));
            if !opaque || quality == Quality::Best {
                cands.push(fit_separate_alpha(&x, 4, r, 0, iters));
                cands.push(fit_separate_alpha(&x, 4, r, 1, iters));
            }
        }
    }
    // The `polish_n` (at least one) lowest errors, in order (ties: the earlier candidate).
    let mut order: [usize; 3] = [0; 3];
    let keep = polish_n.clamp(1, 3);
    let mut n = 0;
    for (i, c) in cands.iter().enumerate() {
        let at = order[..n].iter().position(|&o| cands[o].err.total_cmp(&c.err).is_gt()).unwrap_or(n);
        if at < keep {
            n = (n + 1).min(keep);
            order.copy_within(at..n - 1, at + 1);
            order[at] = i;
        }
    }
    let mut best = cands[order[0]].clone();
    for c in order[..n].iter().take(polish_n).map(|&o| &cands[o]) {
        let p = polish_candidate(&x, c, rounds, alpha_penalty);
        if p.err < best.err {
            best = p;
        }
    }
    pack(&best)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mode6_solid_block_matches_the_checkers_example() {
        // bc_psnr.py's selftest block: mode 6, endpoints (c >> 1, p-bit 1), indices 0.
        let (r, g, b, a) = (200u128, 100u128, 50u128, 254u128);
        let mut v: u128 = 1 << 6;
        for (i, c) in [r, r, g, g, b, b, a, a].iter().enumerate() {
            v |= (c >> 1) << (7 + 7 * i);
        }
        v |= 3 << 63;
        let px = decode_block(&v.to_le_bytes());
        assert_eq!(px[0], [201, 101, 51, 255]);
        assert_eq!(px[15], [201, 101, 51, 255]);
    }

    fn block_error(px: &[[u8; 4]; 16], b: &[u8; 16]) -> u32 {
        let d = decode_block(b);
        (0..16).map(|t| (0..4).map(|c| (d[t][c] as i32 - px[t][c] as i32).pow(2) as u32).sum::<u32>()).sum()
    }

    #[test]
    fn constant_blocks_are_exact() {
        for v in [0u8, 1, 2, 3, 77, 128, 200, 253, 254, 255] {
            for a in [0u8, 1, 128, 255] {
                let px = [[v, 255 - v, v / 2, a]; 16];
                assert_eq!(decode_block(&encode_block(&px, Quality::Fast)), px, "value {v} alpha {a}");
            }
        }
    }

    #[test]
    fn every_quality_decodes_close_and_best_is_best() {
        let mut rng = crate::test_rng::Lcg32(7);
        let mut rnd = || (rng.next() >> 24) as u8;
        let mut totals = [0u64; 3];
        for k in 0..60 {
            // Smooth gradients with noise and, for half of the blocks, varying alpha.
            let base = [rnd(), rnd(), rnd()];
            let px: [[u8; 4]; 16] = std::array::from_fn(|t| {
                let g = (t as i32 * 5) - 40;
                let n = (rnd() % 9) as i32 - 4;
                let ch = |c: usize| (base[c] as i32 + g * (c as i32 - 1) + n).clamp(0, 255) as u8;
                [ch(0), ch(1), ch(2), if k % 2 == 0 { 255 } else { (t * 16) as u8 }]
            });
            for (qi, q) in [Quality::Fast, Quality::Normal, Quality::Best].into_iter().enumerate() {
                let e = block_error(&px, &encode_block(&px, q));
                assert!(e < 16 * 4 * 100, "block {k} quality {q:?}: error {e}");
                totals[qi] += e as u64;
            }
        }
        assert!(totals[2] <= totals[1] && totals[1] <= totals[0], "{totals:?}");
    }

    /// Anti-aliased edges of a shape on a flat background, as in the cut-out images (horse,
    /// logo): a straight edge through the block, coverage by 8×8 supersampling, mixing two
    /// colours (gray 0/255 or two saturated colours); opaque, or with alpha following coverage.
    fn edge_blocks() -> Vec<[[u8; 4]; 16]> {
        let pairs = [
            ([0u8, 0, 0], [255u8, 255, 255]),
            ([20, 40, 200], [250, 240, 10]),
            ([255, 255, 255], [90, 90, 90]),
        ];
        let mut out = Vec::new();
        for k in 0..48 {
            let angle = k as f32 * 0.41;
            let (nx, ny) = (angle.cos(), angle.sin());
            let offset = ((k * 7) % 11) as f32 / 11.0 * 2.4 - 1.2;
            let (a, b) = pairs[k % 3];
            let alpha = k % 4 == 3;
            out.push(std::array::from_fn(|t| {
                let (x0, y0) = ((t % 4) as f32 - 1.5, (t / 4) as f32 - 1.5);
                let mut inside = 0;
                for sy in 0..8 {
                    for sx in 0..8 {
                        let (x, y) = (x0 + (sx as f32 + 0.5) / 8.0 - 0.5, y0 + (sy as f32 + 0.5) / 8.0 - 0.5);
                        inside += (x * nx + y * ny < offset) as u32;
                    }
                }
                let c = inside as f32 / 64.0;
                let mix = |i: usize| (a[i] as f32 * c + b[i] as f32 * (1.0 - c)).round() as u8;
                [mix(0), mix(1), mix(2), if alpha { (255.0 * c).round() as u8 } else { 255 }]
            }));
        }
        out
    }

    /// Regression: partitions used to be ranked by their line-fit residual alone, which is zero
    /// for every partition of collinear texels (anti-aliased gray edges), so modes 0–3 got
    /// arbitrary partitions and kiln fell back on mode 6: horse was 2.4 dB below ISPC slow.
    /// Each quality must now come close to the best of every mode-1 and mode-3 partition
    /// (and mode 6) fitted one by one.
    #[test]
    fn edge_blocks_find_the_partitions_an_exhaustive_search_finds() {
        let blocks = edge_blocks();
        let mut exhaustive = 0u64;
        let mut totals = [0u64; 3];
        for px in &blocks {
            let x: [[f32; 4]; 16] = px.map(|p| p.map(|v| v as f32));
            let opaque = px.iter().all(|p| p[3] == 255);
            let penalty: f32 = x.iter().map(|p| (255.0 - p[3]).powi(2)).sum();
            let mut best = block_error(px, &pack(&fit_partitioned(&x, 6, 0, 2, penalty)));
            for mode in [1, 3, 7] {
                if (mode == 7) == opaque {
                    continue;
                }
                for p in 0..64 {
                    best = best.min(block_error(px, &pack(&fit_partitioned(&x, mode, p, 2, penalty))));
                }
            }
            exhaustive += best as u64;
            for (qi, q) in [Quality::Fast, Quality::Normal, Quality::Best].into_iter().enumerate() {
                totals[qi] += block_error(px, &encode_block(px, q)) as u64;
            }
        }
        // Measured: fast 1.23, normal 0.86, best 0.85 of the exhaustive figure (ranked by the
        // line residual alone: 1.90, 1.45, 1.13).
        assert!(totals[0] * 10 <= exhaustive * 14, "fast {} vs exhaustive {exhaustive}", totals[0]);
        assert!(totals[1] * 100 <= exhaustive * 95, "normal {} vs exhaustive {exhaustive}", totals[1]);
        assert!(totals[2] * 100 <= exhaustive * 95, "best {} vs exhaustive {exhaustive}", totals[2]);
        assert!(totals[2] <= totals[1], "best {} vs normal {}", totals[2], totals[1]);
    }

    #[test]
    fn partition_tables_are_consistent_with_anchors() {
        for p in 0..64 {
            assert_eq!(subset_of(2, p, 0), 0);
            assert_eq!(subset_of(2, p, ANCHOR2[p] as usize), 1);
            assert_eq!(subset_of(3, p, 0), 0);
            assert_eq!(subset_of(3, p, ANCHOR3_1[p] as usize), 1, "partition {p}");
            assert_eq!(subset_of(3, p, ANCHOR3_2[p] as usize), 2, "partition {p}");
        }
    }
}
