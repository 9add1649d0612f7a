//! BC1 (DXT1): two 5:6:5 endpoints and 2-bit indices per 4×4 block, 8 bytes.
//!
//! When `c0 > c1` the palette is `c0, c1, (2c0 + c1)/3, (c0 + 2c1)/3`; otherwise it is
//! `c0, c1, (c0 + c1)/2` and transparent black (the punch-through mode).

use super::palette::bc1_palette_u8;

pub mod rows;

/// Decodes one BC1 block to 16 RGBA8 texels (row-major). Index 3 of a 3-colour block is
/// transparent black (D3D); texture2ddecoder returns it opaque, the RGB are the same.
pub fn decode_block(b: &[u8]) -> [[u8; 4]; 16] {
    let c0 = u16::from_le_bytes([b[0], b[1]]);
    let c1 = u16::from_le_bytes([b[2], b[3]]);
    let pal = bc1_palette_u8(c0, c1, c0 > c1);
    let bits = u32::from_le_bytes([b[4], b[5], b[6], b[7]]);
    std::array::from_fn(|i| pal[(bits >> (2 * i)) as usize & 3])
}

use super::palette::{bc1_palette_f32, pack565, rgb565_to_f32};
use super::{BlockSlots, LevelRow, Quality};
use std::sync::OnceLock;

/// How a colour block may be coded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColorMode {
    /// Only the 4-colour mode (BC3 colour blocks, which have no 3-colour mode).
    pub four_only: bool,
    /// BC1 punch-through: texels with alpha below this value are coded as index 3 of a
    /// 3-colour block (transparent black); `None` codes every texel as opaque.
    pub alpha_cutoff: Option<u8>,
}

/// Encodes a BC1 block from 16 RGBA8 texels (row-major).
pub fn encode_block(px: &[[u8; 4]; 16], quality: Quality, alpha_cutoff: Option<u8>) -> [u8; 8] {
    encode_color(px, ColorMode { four_only: false, alpha_cutoff }, quality)
}

/// Encodes block row `by` of an RGBA8 level (`width × height`) into `out` (8 bytes per
/// block). `fast` and `normal` code the opaque, non-constant blocks eight at a time
/// ([`rows`]), the others per block as [`encode_block`] does; `best` is per block.
pub fn encode_row(
    rgba: &[u8],
    width: usize,
    height: usize,
    by: usize,
    quality: Quality,
    alpha_cutoff: Option<u8>,
    out: &mut [u8],
) {
    let mode = ColorMode { four_only: false, alpha_cutoff };
    if quality == Quality::Best {
        for (bx, dst) in out.chunks_exact_mut(8).enumerate() {
            dst.copy_from_slice(&encode_block(
                &super::gather(rgba, width, height, bx, by),
                quality,
                alpha_cutoff,
            ));
        }
        return;
    }
    let row = LevelRow::new(rgba, width, height, by);
    rows::encode_row(row, mode, quality, BlockSlots::new(out, 8, 0, row.blocks()));
}

/// Per 8-bit value, the best 5- or 6-bit endpoint pair for one channel of a constant block:
/// `[index-2 weight pair (a, b) of the 4-colour mode, midpoint pair of the 3-colour mode]`,
/// each with its squared error in the exact float decode.
struct SingleTables {
    five: Vec<[(u8, u8, f32); 2]>,
    six: Vec<[(u8, u8, f32); 2]>,
}

fn single_tables() -> &'static SingleTables {
    static T: OnceLock<SingleTables> = OnceLock::new();
    T.get_or_init(|| {
        let make = |bits: u32| -> Vec<[(u8, u8, f32); 2]> {
            let n = 1u32 << bits;
            let scale = 255.0 / (n - 1) as f32;
            (0..256)
                .map(|c| {
                    let c = c as f32;
                    let mut best = [(0u8, 0u8, f32::INFINITY); 2];
                    for a in 0..n {
                        for b in 0..n {
                            let (ea, eb) = (a as f32 * scale, b as f32 * scale);
                            let e4 = ((2.0 * ea + eb) / 3.0 - c).powi(2);
                            if e4 < best[0].2 {
                                best[0] = (a as u8, b as u8, e4);
                            }
                            let e3 = ((ea + eb) / 2.0 - c).powi(2);
                            if e3 < best[1].2 {
                                best[1] = (a as u8, b as u8, e3);
                            }
                        }
                    }
                    best
                })
                .collect()
        };
        SingleTables { five: make(5), six: make(6) }
    })
}

/// Packs endpoints and 2-bit indices.
fn pack(c0: u16, c1: u16, idx: &[u8; 16]) -> [u8; 8] {
    let mut bits = 0u32;
    for (t, &i) in idx.iter().enumerate() {
        bits |= (i as u32) << (2 * t);
    }
    let [a, b] = c0.to_le_bytes();
    let [c, d] = c1.to_le_bytes();
    let [e, f, g, h] = bits.to_le_bytes();
    [a, b, c, d, e, f, g, h]
}

/// The colour of a constant block: best of the 4-colour index-2 pair (if `allow4`), the
/// 3-colour midpoint pair (if `allow3`) and the nearest 5:6:5 colour itself (valid in both
/// modes, as index 0 with `c0 == c1`). Returns (c0, c1, index), ordered for the chosen mode.
fn single_color(c: [u8; 3], allow4: bool, allow3: bool) -> (u16, u16, u8) {
    let t = single_tables();
    let ent = [t.five[c[0] as usize], t.six[c[1] as usize], t.five[c[2] as usize]];
    let e4: f32 = if allow4 { ent.iter().map(|e| e[0].2).sum() } else { f32::INFINITY };
    let e3: f32 = if allow3 { ent.iter().map(|e| e[1].2).sum() } else { f32::INFINITY };
    let near = [
        (c[0] as f32 * 31.0 / 255.0).round() as u16,
        (c[1] as f32 * 63.0 / 255.0).round() as u16,
        (c[2] as f32 * 31.0 / 255.0).round() as u16,
    ];
    let nf = rgb565_to_f32(pack565(near));
    let e0: f32 = (0..3).map(|k| (nf[k] - c[k] as f32).powi(2)).sum();
    if e0 <= e4 && e0 <= e3 {
        let w = pack565(near);
        return (w, w, 0);
    }
    let pick = if e3 < e4 { 1 } else { 0 };
    let a = pack565([ent[0][pick].0 as u16, ent[1][pick].0 as u16, ent[2][pick].0 as u16]);
    let b = pack565([ent[0][pick].1 as u16, ent[1][pick].1 as u16, ent[2][pick].1 as u16]);
    if pick == 0 {
        match a.cmp(&b) {
            std::cmp::Ordering::Greater => (a, b, 2),
            std::cmp::Ordering::Less => (b, a, 3),
            std::cmp::Ordering::Equal => (a, a, 0),
        }
    } else {
        (a.min(b), a.max(b), 2)
    }
}

/// Best indices and squared error of the texels `x` (opaque ones where `mask`) against the
/// exact palette of (c0, c1) in the given mode. Masked-out texels get index 3.
#[inline]
fn assign(x: &[[f32; 3]; 16], mask: u16, c0: u16, c1: u16, four: bool, idx: &mut [u8; 16]) -> f32 {
    let pal = bc1_palette_f32(c0, c1, four);
    let n = if four { 4 } else { 3 };
    let mut err = 0.0;
    for t in 0..16 {
        if mask & (1 << t) == 0 {
            idx[t] = 3;
            continue;
        }
        let (mut best, mut be) = (0u8, f32::INFINITY);
        for (k, p) in pal.iter().enumerate().take(n) {
            let d = [p[0] - x[t][0], p[1] - x[t][1], p[2] - x[t][2]];
            let e = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if e < be {
                be = e;
                best = k as u8;
            }
        }
        idx[t] = best;
        err += be;
    }
    err
}

/// Rounds a float colour in [0, 255] to 5:6:5 fields.
#[inline]
fn quantize(c: [f32; 3]) -> [i32; 3] {
    // Non-negative after the clamp: rounded by truncating x + 0.5 (`round` is a library call
    // on SSE2, three per endpoint).
    [
        (c[0].clamp(0.0, 255.0) * 31.0 / 255.0 + 0.5) as i32,
        (c[1].clamp(0.0, 255.0) * 63.0 / 255.0 + 0.5) as i32,
        (c[2].clamp(0.0, 255.0) * 31.0 / 255.0 + 0.5) as i32,
    ]
}

#[inline]
fn word(c: [i32; 3]) -> u16 {
    pack565([c[0] as u16, c[1] as u16, c[2] as u16])
}

/// A candidate block: quantized endpoints and mode, with its exact error.
#[derive(Clone, Copy)]
struct Cand {
    a: [i32; 3],
    b: [i32; 3],
    four: bool,
    err: f32,
}

/// Exact error of endpoints (a, b) in a mode, ordering the words as the mode requires.
fn eval(x: &[[f32; 3]; 16], mask: u16, a: [i32; 3], b: [i32; 3], four: bool) -> f32 {
    let (c0, c1) = ordered(a, b, four);
    let mut idx = [0u8; 16];
    if four && c0 == c1 {
        // c0 == c1 switches to the 3-colour mode; only index 0 is then safe, and it is c0.
        return single_endpoint_error(x, mask, a);
    }
    assign(x, mask, c0, c1, four, &mut idx)
}

fn single_endpoint_error(x: &[[f32; 3]; 16], mask: u16, a: [i32; 3]) -> f32 {
    let p = rgb565_to_f32(word(a));
    (0..16)
        .filter(|t| mask & (1 << t) != 0)
        .map(|t| (0..3).map(|k| (p[k] - x[t][k]).powi(2)).sum::<f32>())
        .sum()
}

/// Least squares endpoints for the texels given per-texel weights of endpoint a.
fn lsq(x: &[[f32; 3]; 16], mask: u16, wa: &[f32; 16]) -> Option<([f32; 3], [f32; 3])> {
    let (mut aa, mut bb, mut ab) = (0.0f32, 0.0f32, 0.0f32);
    let (mut ax, mut bx) = ([0.0f32; 3], [0.0f32; 3]);
    for t in 0..16 {
        if mask & (1 << t) == 0 {
            continue;
        }
        let (s, u) = (wa[t], 1.0 - wa[t]);
        aa += s * s;
        bb += u * u;
        ab += s * u;
        for k in 0..3 {
            ax[k] += s * x[t][k];
            bx[k] += u * x[t][k];
        }
    }
    let det = aa * bb - ab * ab;
    if det.abs() < 1e-5 {
        return None;
    }
    let inv = 1.0 / det;
    let a = [0, 1, 2].map(|k| (ax[k] * bb - bx[k] * ab) * inv);
    let b = [0, 1, 2].map(|k| (bx[k] * aa - ax[k] * ab) * inv);
    Some((a, b))
}

/// Weight of endpoint a (c0) for each palette index, per mode.
const W4: [f32; 4] = [1.0, 0.0, 2.0 / 3.0, 1.0 / 3.0];
const W3: [f32; 4] = [1.0, 0.0, 0.5, 0.0];

/// The 5:6:5 words of a candidate in the order its mode needs (4-colour: c0 > c1 unless
/// equal; 3-colour: c0 <= c1). The palette, as a set, does not depend on the order.
fn ordered(a: [i32; 3], b: [i32; 3], four: bool) -> (u16, u16) {
    let (wa, wb) = (word(a), word(b));
    if four == (wa > wb) {
        (wa, wb)
    } else {
        (wb, wa)
    }
}

/// Re-fits endpoints by least squares to the indices the current candidate assigns.
fn refine(x: &[[f32; 3]; 16], mask: u16, c: Cand) -> Cand {
    let (c0, c1) = ordered(c.a, c.b, c.four);
    let mut idx = [0u8; 16];
    assign(x, mask, c0, c1, c.four, &mut idx);
    let table = if c.four { &W4 } else { &W3 };
    let w: [f32; 16] = idx.map(|i| table[i as usize]);
    match lsq(x, mask, &w) {
        Some((fa, fb)) => {
            let (qa, qb) = (quantize(fa), quantize(fb));
            let err = eval(x, mask, qa, qb, c.four);
            if err < c.err {
                Cand { a: qa, b: qb, four: c.four, err }
            } else {
                c
            }
        }
        None => c,
    }
}

/// The best of the 64 floor/ceil roundings of two float endpoints to 5:6:5.
fn best_rounding(x: &[[f32; 3]; 16], mask: u16, fa: [f32; 3], fb: [f32; 3], four: bool) -> Cand {
    const SCALE: [f32; 3] = [31.0 / 255.0, 63.0 / 255.0, 31.0 / 255.0];
    const MAX: [i32; 3] = [31, 63, 31];
    let lo = |f: [f32; 3]| [0, 1, 2].map(|k| ((f[k] * SCALE[k]).floor() as i32).clamp(0, MAX[k]));
    let (la, lb) = (lo(fa), lo(fb));
    let mut best = Cand { a: quantize(fa), b: quantize(fb), four, err: 0.0 };
    best.err = eval(x, mask, best.a, best.b, four);
    for m in 0..64u32 {
        let a = [0, 1, 2].map(|k| (la[k] + (m >> k & 1) as i32).min(MAX[k]));
        let b = [0, 1, 2].map(|k| (lb[k] + (m >> (k + 3) & 1) as i32).min(MAX[k]));
        let err = eval(x, mask, a, b, four);
        if err < best.err {
            best = Cand { a, b, four, err };
        }
    }
    best
}

/// Greedy ±1 steps on each of the six endpoint fields while the exact error drops.
fn hill_climb(x: &[[f32; 3]; 16], mask: u16, mut c: Cand, max_rounds: usize) -> Cand {
    const MAX: [i32; 3] = [31, 63, 31];
    for _ in 0..max_rounds {
        let mut improved = false;
        for end in 0..2 {
            for k in 0..3 {
                for d in [-1, 1] {
                    let mut n = c;
                    let e = if end == 0 { &mut n.a } else { &mut n.b };
                    e[k] += d;
                    if e[k] < 0 || e[k] > MAX[k] {
                        continue;
                    }
                    n.err = eval(x, mask, n.a, n.b, n.four);
                    if n.err < c.err {
                        c = n;
                        improved = true;
                    }
                }
            }
        }
        if !improved {
            break;
        }
    }
    c
}

/// Principal axis of the masked texels (power iteration on the covariance) and their mean.
fn principal_axis(x: &[[f32; 3]; 16], mask: u16) -> ([f32; 3], [f32; 3]) {
    let n = mask.count_ones().max(1) as f32;
    let mut mean = [0.0f32; 3];
    for t in (0..16).filter(|t| mask & (1 << t) != 0) {
        for k in 0..3 {
            mean[k] += x[t][k];
        }
    }
    mean = mean.map(|m| m / n);
    let mut cov = [0.0f32; 6]; // xx xy xz yy yz zz
    for t in (0..16).filter(|t| mask & (1 << t) != 0) {
        let d = [x[t][0] - mean[0], x[t][1] - mean[1], x[t][2] - mean[2]];
        super::add_outer_product(&mut cov, d);
    }
    // Start from the row of largest norm so a degenerate start can't happen.
    let rows = [[cov[0], cov[1], cov[2]], [cov[1], cov[3], cov[4]], [cov[2], cov[4], cov[5]]];
    let mut v = *rows
        .iter()
        .max_by(|a, b| {
            let na = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
            let nb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2];
            na.total_cmp(&nb)
        })
        .unwrap_or(&[1.0, 1.0, 1.0]);
    for _ in 0..8 {
        let w = [
            rows[0][0] * v[0] + rows[0][1] * v[1] + rows[0][2] * v[2],
            rows[1][0] * v[0] + rows[1][1] * v[1] + rows[1][2] * v[2],
            rows[2][0] * v[0] + rows[2][1] * v[1] + rows[2][2] * v[2],
        ];
        let m = w[0].abs().max(w[1].abs()).max(w[2].abs());
        if m < 1e-12 {
            break;
        }
        v = w.map(|c| c / m);
    }
    let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if len < 1e-12 {
        return ([0.57735, 0.57735, 0.57735], mean);
    }
    (v.map(|c| c / len), mean)
}

/// Cluster fit (Brown's libsquish "cluster fit"): texels ordered along `axis`, every split of
/// that order into 4 (or 3) runs with the mode's palette weights, least squares endpoints per
/// split; returns the unquantized endpoints of the split with least (continuous) error.
fn cluster_fit(x: &[[f32; 3]; 16], mask: u16, axis: [f32; 3], four: bool) -> Option<([f32; 3], [f32; 3])> {
    let mut order: Vec<usize> = (0..16).filter(|t| mask & (1 << t) != 0).collect();
    let dot = |t: usize| x[t][0] * axis[0] + x[t][1] * axis[1] + x[t][2] * axis[2];
    order.sort_by(|&a, &b| dot(b).total_cmp(&dot(a)).then(a.cmp(&b)));
    let n = order.len();
    // Prefix sums of colour along the order.
    let mut pre = vec![[0.0f32; 3]; n + 1];
    for (i, &t) in order.iter().enumerate() {
        for k in 0..3 {
            pre[i + 1][k] = pre[i][k] + x[t][k];
        }
    }
    let total = pre[n];
    let sum = |i: usize, j: usize| [pre[j][0] - pre[i][0], pre[j][1] - pre[i][1], pre[j][2] - pre[i][2]];
    let mut best: Option<(f32, [f32; 3], [f32; 3])> = None;
    let mut consider = |aa: f32, bb: f32, ab: f32, ax: [f32; 3], bx: [f32; 3]| {
        let det = aa * bb - ab * ab;
        if det.abs() < 1e-5 {
            return;
        }
        let inv = 1.0 / det;
        let a = [0, 1, 2].map(|k| ((ax[k] * bb - bx[k] * ab) * inv).clamp(0.0, 255.0));
        let b = [0, 1, 2].map(|k| ((bx[k] * aa - ax[k] * ab) * inv).clamp(0.0, 255.0));
        // Error up to the constant sum |x|^2.
        let mut e = 0.0;
        for k in 0..3 {
            e += a[k] * a[k] * aa + b[k] * b[k] * bb + 2.0 * a[k] * b[k] * ab
                - 2.0 * (a[k] * ax[k] + b[k] * bx[k]);
        }
        if best.is_none_or(|(be, _, _)| e < be) {
            best = Some((e, a, b));
        }
    };
    if four {
        // Runs: [0,i) weight 1, [i,j) 2/3, [j,k) 1/3, [k,n) 0.
        for i in 0..=n {
            for j in i..=n {
                for k in j..=n {
                    let (n1, n2, n3) = ((j - i) as f32, (k - j) as f32, (n - k) as f32);
                    let n0 = i as f32;
                    let aa = n0 + n1 * (4.0 / 9.0) + n2 * (1.0 / 9.0);
                    let bb = n3 + n1 * (1.0 / 9.0) + n2 * (4.0 / 9.0);
                    let ab = (n1 + n2) * (2.0 / 9.0);
                    let (s0, s1, s2) = (sum(0, i), sum(i, j), sum(j, k));
                    let ax = [0, 1, 2].map(|c| s0[c] + s1[c] * (2.0 / 3.0) + s2[c] * (1.0 / 3.0));
                    let bx = [0, 1, 2].map(|c| total[c] - s0[c] - s1[c] * (2.0 / 3.0) - s2[c] * (1.0 / 3.0));
                    consider(aa, bb, ab, ax, bx);
                }
            }
        }
    } else {
        // Runs: [0,i) weight 1, [i,j) 1/2, [j,n) 0.
        for i in 0..=n {
            for j in i..=n {
                let (n0, n1, n2) = (i as f32, (j - i) as f32, (n - j) as f32);
                let aa = n0 + n1 * 0.25;
                let bb = n2 + n1 * 0.25;
                let ab = n1 * 0.25;
                let (s0, s1) = (sum(0, i), sum(i, j));
                let ax = [0, 1, 2].map(|c| s0[c] + s1[c] * 0.5);
                let bx = [0, 1, 2].map(|c| total[c] - s0[c] - s1[c] * 0.5);
                consider(aa, bb, ab, ax, bx);
            }
        }
    }
    best.map(|(_, a, b)| (a, b))
}

/// Encodes a colour block (BC1, or the colour half of BC3 with `four_only`).
///
/// Opaque blocks at `fast` and `normal`: the algorithm of [`rows`] (principal axis,
/// then one or two error-checked least-squares refits). Blocks with transparent texels
/// (3-colour mode) at `fast`: endpoints at the extremes of the principal axis, one
/// least-squares refit; at `normal`: three refits and a short ±1 endpoint search. Best: cluster fit in the 4-colour and (BC1)
/// 3-colour modes on the principal axis and again on the axis of the first result, each
/// followed by refits and a ±1 search on all six 5:6:5 fields until no step helps. Errors are
/// squared RGB differences in the exact float decode, in the space the texels are given in.
/// Constant blocks use per-channel optimal endpoint tables.
pub fn encode_color(px: &[[u8; 4]; 16], mode: ColorMode, quality: Quality) -> [u8; 8] {
    let mask: u16 = match mode.alpha_cutoff {
        Some(cut) if !mode.four_only => (0..16).filter(|&t| px[t][3] >= cut).fold(0u16, |m, t| m | (1 << t)),
        _ => 0xFFFF,
    };
    let allow3 = !mode.four_only;
    if mask == 0 {
        return pack(0, 0, &[3; 16]);
    }
    let x: [[f32; 3]; 16] = px.map(|p| [p[0] as f32, p[1] as f32, p[2] as f32]);
    let first = mask.trailing_zeros() as usize;
    let uniform = (0..16).filter(|t| mask & (1 << t) != 0).all(|t| px[t][..3] == px[first][..3]);
    let need3 = mask != 0xFFFF; // transparent texels force the 3-colour mode
    if uniform {
        let c = [px[first][0], px[first][1], px[first][2]];
        let (c0, c1, i) = single_color(c, !need3, allow3);
        let idx: [u8; 16] = std::array::from_fn(|t| if mask & (1 << t) != 0 { i } else { 3 });
        return pack(c0, c1, &idx);
    }
    if !need3 && quality != Quality::Best {
        // Opaque 4-colour blocks: the lane kernel's algorithm (its scalar build; `encode`
        // runs it eight blocks per call, with the same bytes).
        return rows::encode_block_reference(px, quality);
    }

    let (axis, mean) = principal_axis(&x, mask);
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for t in (0..16).filter(|t| mask & (1 << t) != 0) {
        let d = (x[t][0] - mean[0]) * axis[0] + (x[t][1] - mean[1]) * axis[1] + (x[t][2] - mean[2]) * axis[2];
        lo = lo.min(d);
        hi = hi.max(d);
    }
    let at = |s: f32| [mean[0] + axis[0] * s, mean[1] + axis[1] * s, mean[2] + axis[2] * s];
    let start = |four: bool| {
        let (a, b) = (quantize(at(hi)), quantize(at(lo)));
        Cand { a, b, four, err: eval(&x, mask, a, b, four) }
    };
    let modes: &[bool] = if need3 {
        &[false]
    } else if allow3 && quality == Quality::Best {
        &[true, false]
    } else {
        &[true]
    };
    let mut best: Option<Cand> = None;
    for &four in modes {
        let mut c = start(four);
        match quality {
            Quality::Fast => c = refine(&x, mask, c),
            Quality::Normal => {
                for _ in 0..3 {
                    c = refine(&x, mask, c);
                }
                c = hill_climb(&x, mask, c, 2);
            }
            Quality::Best => {
                let mut axis_now = axis;
                for _ in 0..2 {
                    if let Some((fa, fb)) = cluster_fit(&x, mask, axis_now, four) {
                        let cand = best_rounding(&x, mask, fa, fb, four);
                        if cand.err < c.err {
                            c = cand;
                        }
                        let d = [fa[0] - fb[0], fa[1] - fb[1], fa[2] - fb[2]];
                        let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                        if l < 1e-3 {
                            break;
                        }
                        axis_now = d.map(|v| v / l);
                    }
                }
                for _ in 0..2 {
                    c = refine(&x, mask, c);
                }
                c = hill_climb(&x, mask, c, 16);
                c = refine(&x, mask, c);
            }
        }
        if best.is_none_or(|b| c.err < b.err) {
            best = Some(c);
        }
    }
    let c = best.unwrap_or_else(|| start(true));
    let (c0, c1) = ordered(c.a, c.b, c.four);
    let mut idx = [0u8; 16];
    if c.four && c0 == c1 {
        return pack(c0, c1, &[0; 16]); // one colour: index 0 reads c0 in either mode
    }
    assign(&x, mask, c0, c1, c.four, &mut idx);
    pack(c0, c1, &idx)
}
