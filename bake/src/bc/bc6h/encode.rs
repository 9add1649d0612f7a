//! The BC6H encoder: a mode and partition search over the exact integer decode.
//!
//! Texels are half-float bits read as integers (sign and magnitude for `SF16`); the error of a
//! candidate is the squared difference of its decoded integers from the input's, summed over
//! texels and channels. Per region the first endpoints are the extremes of the texels along
//! their principal axis, in the unquantized 16-bit domain the decoder interpolates in (the
//! input scaled by 64/31 or 32/31, aimed at the middle of the range that finishes to each
//! value, so a constant block is exact in the 16-bit mode). A candidate (mode, partition,
//! endpoints) is finished by quantizing the endpoints to the mode's bits, swapping a region's
//! endpoints when its anchor texel would need the top index bit, bringing deltas into their
//! range, and choosing every texel's index by the exact palette. Least-squares refits of the
//! endpoints to the chosen indices follow.
//!
//! Effort: `fast` tries the best-ranked partition and per region count the most precise mode
//! whose deltas fit (one region: and the untransformed 10-bit mode), one refit; `normal` the four best partitions and every mode down to the
//! first that fits, two refits; `best` eight partitions and every mode, three refits, then ±1
//! steps on each stored endpoint of the winner. Partitions are ranked by the summed line-fit
//! residual of their regions.

use super::{finish, interpolate, is_anchor, pack, region_of, sign_extend, unquantize, Encoded, Mode, MODES};
use crate::bc::bc7::ANCHOR2;
use crate::bc::Quality;
use rayon::prelude::*;

/// Input values replaced before encoding, per kind (counted per channel value).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Sanitized {
    /// NaN, encoded as 0.
    pub nan: u64,
    /// ±infinity, encoded as ±65504 (unsigned: +65504 and 0).
    pub infinite: u64,
    /// Finite values beyond ±65504, the largest half, encoded as ±65504.
    pub out_of_range: u64,
    /// Negative values given to the unsigned format, encoded as 0.
    pub negative: u64,
}

impl Sanitized {
    /// Total number of replaced values.
    pub fn total(&self) -> u64 {
        self.nan + self.infinite + self.out_of_range + self.negative
    }
}

impl std::ops::Add for Sanitized {
    type Output = Sanitized;

    fn add(self, o: Sanitized) -> Sanitized {
        Sanitized {
            nan: self.nan + o.nan,
            infinite: self.infinite + o.infinite,
            out_of_range: self.out_of_range + o.out_of_range,
            negative: self.negative + o.negative,
        }
    }
}

/// Largest finite half, 65504.
const HALF_MAX: u16 = 0x7BFF;

/// One value as the half bits the encoder takes: NaN → 0, ±∞ and beyond → ±65504, negatives →
/// 0 for the unsigned format; otherwise rounded to the nearest half.
pub(crate) fn sanitize(v: f32, signed: bool, counts: &mut Sanitized) -> u16 {
    if v.is_nan() {
        counts.nan += 1;
        return 0;
    }
    if !signed && v < 0.0 {
        counts.negative += 1;
        return 0;
    }
    if v.is_infinite() {
        counts.infinite += 1;
    } else if v.abs() > 65504.0 {
        counts.out_of_range += 1;
    }
    let h = half::f16::from_f32(v.clamp(-65504.0, 65504.0)).to_bits();
    if h == 0x8000 {
        0
    } else {
        h
    }
}

/// Replaces, in place, the colour values of `img` that BC6H cannot hold by what the encoder
/// would use (NaN → 0, ±∞ and beyond ±65504 → ±65504, negatives → 0 unless `signed`) and
/// counts them; a non-finite alpha becomes 0 (BC6H stores no alpha). Run before a mip chain so
/// that NaN and infinity do not spread through the filters.
pub fn sanitize_image(img: &mut crate::image::Image, signed: bool) -> Sanitized {
    let c = (img.channels as usize).max(1);
    let colour = if img.has_alpha() { c - 1 } else { c };
    let mut counts = Sanitized::default();
    for p in img.data.chunks_exact_mut(c) {
        for (k, v) in p.iter_mut().enumerate() {
            if k >= colour {
                if !v.is_finite() {
                    *v = 0.0;
                }
                continue;
            }
            let before = counts.total();
            let h = sanitize(*v, signed, &mut counts);
            if counts.total() != before {
                *v = half::f16::from_bits(h).to_f32();
            }
        }
    }
    counts
}

/// Half bits the decoder can produce: NaN → 0, ±∞ → ±65504, negatives → 0 when unsigned.
fn clean_half(h: u16, signed: bool) -> u16 {
    let mag = h & 0x7FFF;
    if mag > 0x7C00 {
        return 0;
    }
    let mag = mag.min(HALF_MAX);
    if h & 0x8000 != 0 {
        if signed && mag != 0 {
            0x8000 | mag
        } else {
            0
        }
    } else {
        mag
    }
}

/// Half bits as an ordered integer: the bits (unsigned) or ± the magnitude (signed).
#[inline]
fn half_int(h: u16, signed: bool) -> i32 {
    if signed && h & 0x8000 != 0 {
        -((h & 0x7FFF) as i32)
    } else {
        (h & 0x7FFF) as i32
    }
}

/// A block to encode: the texels as integers and in the unquantized domain.
struct Block {
    signed: bool,
    t: [[i32; 3]; 16],
    u: [[f32; 3]; 16],
}

impl Block {
    fn new(texels: &[[u16; 3]; 16], signed: bool) -> Block {
        let t = texels.map(|p| p.map(|h| half_int(clean_half(h, signed), signed)));
        let u = t.map(|p| {
            p.map(|v| {
                if !signed {
                    (v as f32 + 0.5) * (64.0 / 31.0)
                } else if v == 0 {
                    0.0
                } else {
                    v.signum() as f32 * (v.abs() as f32 + 0.5) * (32.0 / 31.0)
                }
            })
        });
        Block { signed, t, u }
    }

    /// Range of the unquantized domain.
    fn u_range(&self) -> (f32, f32) {
        if self.signed {
            (-32767.0, 32767.0)
        } else {
            (0.0, 65535.0)
        }
    }
}

#[inline]
fn mask(bits: u32) -> i32 {
    ((1u32 << bits) - 1) as i32
}

/// The stored value of `bits` bits whose unquantized value is nearest `u`.
fn quantize(u: f32, bits: u32, signed: bool) -> i32 {
    let (lo, hi, c0) = if !signed {
        if bits >= 15 {
            return (u.round() as i32).clamp(0, 0xFFFF);
        }
        (0, mask(bits), (u * (1u32 << bits) as f32 / 65536.0).floor() as i32)
    } else {
        if bits >= 16 {
            // -32768 would finish to -infinity.
            return (u.round() as i32).clamp(-0x7FFF, 0x7FFF);
        }
        let lim = mask(bits - 1);
        (-lim, lim, (u * (1u32 << (bits - 1)) as f32 / 32768.0).trunc() as i32)
    };
    let mut best = (f32::INFINITY, lo);
    for c in (c0 - 1).max(lo)..=(c0 + 1).min(hi) {
        let d = (unquantize(c, bits, signed) as f32 - u).abs();
        if d < best.0 {
            best = (d, c);
        }
    }
    best.1
}

/// `v` if the decoder reaches it from `base` with a `delta_bits` delta (modulo `bits`), else
/// the reachable value nearest it on the way from `base`. Second: whether it had to move.
fn fit_delta(base: i32, v: i32, bits: u32, delta_bits: u32) -> (i32, bool) {
    let d = sign_extend((v - base) & mask(bits), bits);
    let lim = 1 << (delta_bits - 1);
    if (-lim..lim).contains(&d) {
        (v, false)
    } else {
        (base + (v - base).clamp(-lim, lim - 1), true)
    }
}

/// The decoded integers of a region's palette (`n` entries).
fn palette(m: &Mode, e0: [i32; 3], e1: [i32; 3], signed: bool) -> [[i32; 3]; 16] {
    let eb = m.endpoint_bits;
    let u0 = e0.map(|c| unquantize(c, eb, signed));
    let u1 = e1.map(|c| unquantize(c, eb, signed));
    let mut pal = [[0i32; 3]; 16];
    for (k, &w) in m.weights().iter().enumerate() {
        pal[k] = std::array::from_fn(|c| half_int(finish(interpolate(u0[c], u1[c], w), signed), signed));
    }
    pal
}

#[inline]
fn dist(a: &[i32; 3], b: &[i32; 3]) -> u64 {
    let d = |c: usize| {
        let x = (a[c] - b[c]) as i64;
        (x * x) as u64
    };
    d(0) + d(1) + d(2)
}

/// The nearest of the first `n` palette entries: (index, squared error).
#[inline]
fn nearest(pal: &[[i32; 3]; 16], n: usize, t: &[i32; 3]) -> (u8, u64) {
    let mut best = (0u8, u64::MAX);
    for (k, p) in pal[..n].iter().enumerate() {
        let e = dist(p, t);
        if e < best.1 {
            best = (k as u8, e);
        }
    }
    best
}

/// A finished candidate and its error.
#[derive(Clone, Copy)]
struct Candidate {
    enc: Encoded,
    err: u64,
}

/// Region of texel `t` for `m`.
#[inline]
fn region(m: &Mode, p: usize, t: usize) -> usize {
    if m.regions == 2 {
        region_of(p, t)
    } else {
        0
    }
}

/// Anchor texel of region `s` of partition `p`.
#[inline]
fn anchor(s: usize, p: usize) -> usize {
    if s == 0 {
        0
    } else {
        ANCHOR2[p] as usize
    }
}

/// Finishes endpoints `q` (in the mode's bits) into a valid block: anchor swaps, deltas
/// brought into range, the best index per texel. Second: whether a delta had to move.
fn finalize(mi: usize, p: usize, mut q: [[i32; 3]; 4], blk: &Block) -> (Candidate, bool) {
    let m = &MODES[mi];
    let n = 1usize << m.index_bits();
    for s in 0..m.regions {
        let pal = palette(m, q[2 * s], q[2 * s + 1], blk.signed);
        if nearest(&pal, n, &blk.t[anchor(s, p)]).0 as usize >= n / 2 {
            q.swap(2 * s, 2 * s + 1);
        }
    }
    let mut moved = false;
    if m.transformed {
        for k in 1..2 * m.regions {
            for c in 0..3 {
                let (v, mv) = fit_delta(q[0][c], q[k][c], m.endpoint_bits, m.delta_bits[c]);
                q[k][c] = v;
                moved |= mv;
            }
        }
    }
    let mut pals = [[[0i32; 3]; 16]; 2];
    for s in 0..m.regions {
        pals[s] = palette(m, q[2 * s], q[2 * s + 1], blk.signed);
    }
    let mut indices = [0u8; 16];
    let mut err = 0u64;
    for t in 0..16 {
        let allowed = if is_anchor(m.regions, p, t) { n / 2 } else { n };
        let (k, e) = nearest(&pals[region(m, p, t)], allowed, &blk.t[t]);
        indices[t] = k;
        err += e;
    }
    (Candidate { enc: Encoded { mode: mi, partition: p, endpoints: q, indices }, err }, moved)
}

/// Float endpoints in the unquantized domain: `[region][end][channel]`.
type Ends = [[[f32; 3]; 2]; 2];

/// Principal-axis extremes of the texels of region `s` (`None`: all of them), and the
/// line-fit residual (sum of squared distances from the axis, in the unquantized domain).
fn axis_fit(blk: &Block, sel: impl Fn(usize) -> bool) -> ([[f32; 3]; 2], f32) {
    let mut n = 0f32;
    let mut mean = [0f32; 3];
    for t in (0..16).filter(|&t| sel(t)) {
        n += 1.0;
        for c in 0..3 {
            mean[c] += blk.u[t][c];
        }
    }
    if n == 0.0 {
        return ([[0.0; 3]; 2], 0.0);
    }
    mean = mean.map(|v| v / n);
    let mut cov = [0f32; 6];
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for t in (0..16).filter(|&t| sel(t)) {
        let d = [blk.u[t][0] - mean[0], blk.u[t][1] - mean[1], blk.u[t][2] - mean[2]];
        crate::bc::add_outer_product(&mut cov, d);
        for c in 0..3 {
            lo[c] = lo[c].min(blk.u[t][c]);
            hi[c] = hi[c].max(blk.u[t][c]);
        }
    }
    let total = cov[0] + cov[3] + cov[5];
    // Power iteration from the box diagonal (signed by the covariance so it is not orthogonal
    // to the axis when two channels fall while the third rises).
    let mut v = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    if cov[1] < 0.0 {
        v[1] = -v[1];
    }
    if cov[2] < 0.0 {
        v[2] = -v[2];
    }
    let mut len2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if len2 == 0.0 {
        return ([mean, mean], 0.0);
    }
    for _ in 0..6 {
        let w = [
            cov[0] * v[0] + cov[1] * v[1] + cov[2] * v[2],
            cov[1] * v[0] + cov[3] * v[1] + cov[4] * v[2],
            cov[2] * v[0] + cov[4] * v[1] + cov[5] * v[2],
        ];
        let l2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
        if l2 == 0.0 || !l2.is_finite() {
            break;
        }
        let s = l2.sqrt().recip();
        v = w.map(|x| x * s);
        len2 = 1.0;
    }
    let s = len2.sqrt().recip();
    v = v.map(|x| x * s);
    let (mut tmin, mut tmax, mut along) = (f32::MAX, f32::MIN, 0f32);
    for t in (0..16).filter(|&t| sel(t)) {
        let p = (0..3).map(|c| (blk.u[t][c] - mean[c]) * v[c]).sum::<f32>();
        tmin = tmin.min(p);
        tmax = tmax.max(p);
        along += p * p;
    }
    let end = |k: f32| std::array::from_fn(|c| mean[c] + v[c] * k);
    ([end(tmin), end(tmax)], (total - along).max(0.0))
}

/// Least-squares endpoints of each region for fixed indices; `None` where a region's indices
/// are all equal (the fit is then not determined).
fn refit(cand: &Candidate, blk: &Block) -> Ends {
    let m = &MODES[cand.enc.mode];
    let p = cand.enc.partition;
    let w = m.weights();
    let mut out: Ends = [[[0.0; 3]; 2]; 2];
    for s in 0..m.regions {
        let (mut a11, mut a12, mut a22) = (0f32, 0f32, 0f32);
        let (mut b1, mut b2) = ([0f32; 3], [0f32; 3]);
        let mut mean = [0f32; 3];
        let mut n = 0f32;
        for t in (0..16).filter(|&t| region(m, p, t) == s) {
            let a = w[cand.enc.indices[t] as usize] as f32 / 64.0;
            let (x0, x1) = (1.0 - a, a);
            a11 += x0 * x0;
            a12 += x0 * x1;
            a22 += x1 * x1;
            for c in 0..3 {
                b1[c] += x0 * blk.u[t][c];
                b2[c] += x1 * blk.u[t][c];
                mean[c] += blk.u[t][c];
            }
            n += 1.0;
        }
        let det = a11 * a22 - a12 * a12;
        if det.abs() < 1e-6 * (a11 + a22).max(1e-6) {
            let mean = mean.map(|v| v / n.max(1.0));
            out[s] = [mean, mean];
            continue;
        }
        for c in 0..3 {
            out[s][0][c] = (a22 * b1[c] - a12 * b2[c]) / det;
            out[s][1][c] = (a11 * b2[c] - a12 * b1[c]) / det;
        }
    }
    out
}

/// Quantizes float endpoints to mode `m`'s bits.
fn quantize_ends(m: &Mode, ends: &Ends, blk: &Block) -> [[i32; 3]; 4] {
    let (lo, hi) = blk.u_range();
    let mut q = [[0i32; 3]; 4];
    for s in 0..m.regions {
        for e in 0..2 {
            q[2 * s + e] = ends[s][e].map(|u| quantize(u.clamp(lo, hi), m.endpoint_bits, blk.signed));
        }
    }
    q
}

/// Mode `mi` on partition `p` from endpoints `ends`, with `refits` least-squares refits.
/// Second: whether the first candidate had to move a delta (the mode does not fit).
fn evaluate(mi: usize, p: usize, ends: Ends, refits: usize, blk: &Block) -> (Candidate, bool) {
    let m = &MODES[mi];
    let (mut best, moved) = finalize(mi, p, quantize_ends(m, &ends, blk), blk);
    let mut last = best;
    for _ in 0..refits {
        if best.err == 0 {
            break;
        }
        let ends = refit(&last, blk);
        let (cand, _) = finalize(mi, p, quantize_ends(m, &ends, blk), blk);
        if cand.enc == last.enc {
            break;
        }
        if cand.err < best.err {
            best = cand;
        }
        last = cand;
    }
    (best, moved)
}

/// One-region modes, most precise first.
const ONE_REGION: [usize; 4] = [13, 12, 11, 10];
/// Two-region modes, most precise first (mode 10, untransformed, always fits).
const TWO_REGION: [usize; 10] = [2, 3, 4, 0, 5, 6, 7, 8, 1, 9];

/// Search effort of a quality level.
struct Effort {
    /// Best-ranked partitions tried.
    partitions: usize,
    /// Least-squares refits per candidate.
    refits: usize,
    /// Every mode, rather than stopping at the most precise one whose deltas fit.
    all_modes: bool,
    /// ±1 steps on the winner's endpoints.
    polish: bool,
}

fn effort(q: Quality) -> Effort {
    match q {
        Quality::Fast => Effort { partitions: 1, refits: 1, all_modes: false, polish: false },
        Quality::Normal => Effort { partitions: 4, refits: 2, all_modes: false, polish: false },
        Quality::Best => Effort { partitions: 8, refits: 3, all_modes: true, polish: true },
    }
}

/// Tries `modes` (most precise first) on partition `p`, keeping the best in `best`. Without
/// `all_modes` the list stops at the first mode whose deltas fit, except that `last` (an
/// untransformed mode, which always fits and whose grid differs) is tried too when given.
fn try_modes(
    modes: &[usize],
    last: Option<usize>,
    p: usize,
    ends: Ends,
    eff: &Effort,
    blk: &Block,
    best: &mut Option<Candidate>,
) {
    let keep = |cand: Candidate, best: &mut Option<Candidate>| {
        if best.is_none_or(|b| cand.err < b.err) {
            *best = Some(cand);
        }
        best.is_some_and(|b| b.err == 0)
    };
    for &mi in modes {
        let (cand, moved) = evaluate(mi, p, ends, eff.refits, blk);
        if keep(cand, best) {
            return;
        }
        if !eff.all_modes && !moved {
            if let Some(l) = last.filter(|&l| l != mi) {
                keep(evaluate(l, p, ends, eff.refits, blk).0, best);
            }
            return;
        }
    }
}

/// ±1 steps on every stored endpoint component of `cand`, kept while they lower the error.
fn polish(mut cand: Candidate, blk: &Block) -> Candidate {
    let m = &MODES[cand.enc.mode];
    for _ in 0..2 {
        let mut improved = false;
        for k in 0..2 * m.regions {
            for c in 0..3 {
                for step in [-1, 1] {
                    let mut q = cand.enc.endpoints;
                    q[k][c] += step;
                    let lim = if blk.signed {
                        let l = if m.endpoint_bits >= 16 { 0x7FFF } else { mask(m.endpoint_bits - 1) };
                        -l..=l
                    } else {
                        0..=mask(m.endpoint_bits)
                    };
                    if !lim.contains(&q[k][c]) {
                        continue;
                    }
                    let (next, _) = finalize(cand.enc.mode, cand.enc.partition, q, blk);
                    if next.err < cand.err {
                        cand = next;
                        improved = true;
                    }
                }
            }
        }
        if !improved || cand.err == 0 {
            break;
        }
    }
    cand
}

/// Encodes 16 texels (row-major RGB half-float bits) as one BC6H block, unsigned (`UF16`) or
/// signed (`SF16`). Inputs the format cannot hold are replaced first (NaN → 0, ±∞ → ±65504,
/// negatives → 0 when unsigned), so every block decodes to finite values.
pub fn encode_block(texels: &[[u16; 3]; 16], signed: bool, quality: Quality) -> [u8; 16] {
    pack(&search(&Block::new(texels, signed), quality).enc)
}

/// The best candidate of the search `quality` asks for.
fn search(blk: &Block, quality: Quality) -> Candidate {
    let eff = effort(quality);
    let mut best: Option<Candidate> = None;
    let (one, _) = axis_fit(blk, |_| true);
    let mut ends: Ends = [[[0.0; 3]; 2]; 2];
    ends[0] = one;
    try_modes(&ONE_REGION, Some(10), 0, ends, &eff, blk, &mut best);
    if best.is_some_and(|b| b.err > 0) {
        let mut ranked: Vec<(f32, usize, Ends)> = (0..32)
            .map(|p| {
                let (e0, r0) = axis_fit(blk, |t| region_of(p, t) == 0);
                let (e1, r1) = axis_fit(blk, |t| region_of(p, t) == 1);
                (r0 + r1, p, [e0, e1])
            })
            .collect();
        ranked.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for &(_, p, ends) in ranked.iter().take(eff.partitions) {
            try_modes(&TWO_REGION, None, p, ends, &eff, blk, &mut best);
            if best.is_some_and(|b| b.err == 0) {
                break;
            }
        }
    }
    let mut best = best.expect("the one-region modes always give a candidate");
    if eff.polish && best.err > 0 {
        best = polish(best, blk);
    }
    best
}

/// Encodes a level given as float texels (`channels` of 3 or 4 per texel, alpha ignored; 1 or
/// 2: gray, copied to R, G, B) into BC6H blocks, block rows in parallel; the output does not
/// depend on the thread count. Returns the blocks and the count of replaced input values.
pub fn encode_level(
    data: &[f32],
    channels: usize,
    width: u32,
    height: u32,
    signed: bool,
    quality: Quality,
) -> (Vec<u8>, Sanitized) {
    let (w, h) = (width as usize, height as usize);
    assert!((1..=4).contains(&channels) && data.len() == w * h * channels, "level size");
    let colour = if channels >= 3 { 3 } else { 1 };
    // Half texels and counts, one row at a time (counted per colour value given).
    let rows: Vec<(Vec<[u16; 3]>, Sanitized)> = (0..h)
        .into_par_iter()
        .map(|y| {
            let mut counts = Sanitized::default();
            let row = data[y * w * channels..(y + 1) * w * channels]
                .chunks_exact(channels)
                .map(|p| {
                    let hs: Vec<u16> =
                        p[..colour].iter().map(|&v| sanitize(v, signed, &mut counts)).collect();
                    if colour == 3 {
                        [hs[0], hs[1], hs[2]]
                    } else {
                        [hs[0]; 3]
                    }
                })
                .collect();
            (row, counts)
        })
        .collect();
    let counts = rows.iter().fold(Sanitized::default(), |a, r| a + r.1);
    let (bw, bh) = (w.div_ceil(4), h.div_ceil(4));
    let mut out = vec![0u8; bw * bh * 16];
    out.par_chunks_mut(bw * 16).enumerate().for_each(|(by, dst)| {
        for bx in 0..bw {
            let texels: [[u16; 3]; 16] = std::array::from_fn(|t| {
                let x = (bx * 4 + t % 4).min(w - 1);
                let y = (by * 4 + t / 4).min(h - 1);
                rows[y].0[x]
            });
            dst[bx * 16..(bx + 1) * 16].copy_from_slice(&encode_block(&texels, signed, quality));
        }
    });
    (out, counts)
}

#[cfg(test)]
pub(super) mod testing {
    //! The search's own view of a block, for the tests beside the decoder.
    use super::*;

    /// The encoder's error for `texels` (its own accounting) and the block it packs.
    pub fn encode_with_error(texels: &[[u16; 3]; 16], signed: bool, q: Quality) -> (u64, [u8; 16]) {
        let c = search(&Block::new(texels, signed), q);
        (c.err, pack(&c.enc))
    }

    /// The integers the encoder compares (after its own cleaning of the input).
    pub fn target(texels: &[[u16; 3]; 16], signed: bool) -> [[i32; 3]; 16] {
        Block::new(texels, signed).t
    }

    pub fn as_int(h: u16, signed: bool) -> i32 {
        half_int(h, signed)
    }
}
