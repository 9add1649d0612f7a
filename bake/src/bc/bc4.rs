//! BC4 (ATI1): one channel with two 8-bit endpoints and 3-bit indices per 4×4 block, 8 bytes.
//! When `a0 > a1` there are 6 interpolants; otherwise 4 interpolants plus 0 and 255.

use super::palette::bc4_palette_u8;

pub mod rows;

/// Decodes the 16 values of a BC4-style block (also BC3 alpha and each half of BC5).
pub fn decode_channel(b: &[u8]) -> [u8; 16] {
    let pal = bc4_palette_u8(b[0], b[1]);
    let bits = u64::from_le_bytes([b[2], b[3], b[4], b[5], b[6], b[7], 0, 0]);
    std::array::from_fn(|i| pal[(bits >> (3 * i)) as usize & 7])
}

/// Decodes one BC4 block to 16 RGBA8 texels: the value in R, G = B = 0, A = 255.
pub fn decode_block(b: &[u8]) -> [[u8; 4]; 16] {
    let v = decode_channel(b);
    std::array::from_fn(|i| [v[i], 0, 0, 255])
}

use super::Quality;
use crate::texture::TextureFormat;
use rows::{encode_values, Fit};

/// The [`rows`] encoder of a quality level for BC4 and BC5: `fast` min/max,
/// `normal` the inset min/max ([`Fit::Inset`]; `best` has the searches below).
fn fit_of(quality: Quality) -> Option<Fit> {
    match quality {
        Quality::Fast => Some(Fit::MinMax),
        Quality::Normal => Some(Fit::Inset),
        Quality::Best => None,
    }
}

/// BC3's alpha at `fast` and `normal`: min/max, and min/max with one least-squares refit
/// ([`Fit::Refit`], which keeps more of the near-lossless alpha of mostly flat blocks than
/// the inset); `best` as [`encode_channel`].
pub(crate) fn alpha_fit(quality: Quality) -> Option<Fit> {
    match quality {
        Quality::Fast => Some(Fit::MinMax),
        Quality::Normal => Some(Fit::Refit),
        Quality::Best => None,
    }
}

/// Encodes BC3's alpha block: as [`encode_channel`], but `normal` is min/max with one
/// least-squares refit ([`Fit::Refit`]) instead of the inset.
pub fn encode_alpha(v: &[u8; 16], quality: Quality) -> [u8; 8] {
    match alpha_fit(quality) {
        Some(fit) => encode_values(v, fit),
        None => encode_channel(v, quality),
    }
}

/// The row encoder of `bc::encode` for BC4 and BC5 (whose channels are BC4 blocks) at `fast`
/// and `normal`: the same bytes as [`encode_channel`] block by block.
pub(crate) fn row_fit(format: TextureFormat, quality: Quality) -> Option<Fit> {
    match format {
        TextureFormat::Bc4 | TextureFormat::Bc5 => fit_of(quality),
        _ => None,
    }
}

/// Squared error of the values against the 8-entry mode (`a0 > a1`) spanning `lo..=hi`,
/// with the indices (`0..8` as positions from `lo`) written to `pos`.
#[inline]
fn eval8(v: &[u8; 16], lo: i32, hi: i32, pos: &mut [u8; 16]) -> f32 {
    let (lo_f, step) = (lo as f32, (hi - lo) as f32 / 7.0);
    let inv = 1.0 / step;
    let mut err = 0.0;
    for (p, &x) in pos.iter_mut().zip(v) {
        // Clamping before the truncating conversion rounds like floor(u + 0.5) clamped, without
        // a call to `floor` (SSE2 has no rounding instruction; the conversion vectorizes).
        let k = ((x as f32 - lo_f) * inv + 0.5).clamp(0.0, 7.0) as u8;
        let d = lo_f + k as f32 * step - x as f32;
        err += d * d;
        *p = k;
    }
    err
}

/// The squared error of [`eval8`] alone, on the values as floats: no index stores, so the
/// per-value work vectorizes; summed in the same order (the same bits as `eval8`'s error).
#[inline]
fn err8(v: &[f32; 16], lo: i32, hi: i32) -> f32 {
    let (lo_f, step) = (lo as f32, (hi - lo) as f32 / 7.0);
    let inv = 1.0 / step;
    let mut e = [0f32; 16];
    for (e, &x) in e.iter_mut().zip(v) {
        let k = ((x - lo_f) * inv + 0.5).clamp(0.0, 7.0) as i32 as f32;
        let d = lo_f + k * step - x;
        *e = d * d;
    }
    let mut err = 0.0;
    for d in e {
        err += d;
    }
    err
}

/// Squared error against the 6-entry mode (`a0 <= a1`: `lo..=hi` in 5 steps, plus 0 and 255),
/// with the palette index of each value written to `idx`.
#[inline]
fn eval6(v: &[u8; 16], lo: i32, hi: i32, idx: &mut [u8; 16]) -> f32 {
    let (lo_f, step) = (lo as f32, (hi - lo) as f32 / 5.0);
    let inv = if hi > lo { 1.0 / step } else { 0.0 };
    let mut err = 0.0;
    for (i, &x) in idx.iter_mut().zip(v) {
        let xf = x as f32;
        let k = ((xf - lo_f) * inv + 0.5).clamp(0.0, 5.0) as u8 as f32;
        let d = lo_f + k * step - xf;
        let (mut best, mut e) = (k as u8, d * d);
        if xf * xf < e {
            (best, e) = (6, xf * xf);
        }
        let d255 = 255.0 - xf;
        if d255 * d255 < e {
            (best, e) = (7, d255 * d255);
        }
        err += e;
        // Position k from lo: 0 → index 0 (a0 = lo), 5 → index 1 (a1 = hi), else k + 1.
        *i = match best {
            0 => 0,
            5 => 1,
            6 => 6,
            7 => 7,
            k => k + 1,
        };
    }
    err
}

/// Least-squares endpoints for fixed positions `pos` (`0..=steps` from `lo` to `hi`), rounded
/// and clamped; `None` when all values share one position.
fn refit(v: &[u8; 16], pos: &[u8; 16], steps: f32, mask: impl Fn(u8) -> bool) -> Option<(i32, i32)> {
    let (mut aa, mut bb, mut ab, mut ax, mut bx) = (0.0f32, 0.0, 0.0, 0.0, 0.0);
    for (&p, &x) in pos.iter().zip(v) {
        if !mask(p) {
            continue;
        }
        let t = p as f32 / steps; // weight of hi
        let s = 1.0 - t;
        aa += s * s;
        bb += t * t;
        ab += s * t;
        ax += s * x as f32;
        bx += t * x as f32;
    }
    let det = aa * bb - ab * ab;
    if det.abs() < 1e-6 {
        return None;
    }
    let lo = ((ax * bb - bx * ab) / det).round().clamp(0.0, 255.0) as i32;
    let hi = ((bx * aa - ax * ab) / det).round().clamp(0.0, 255.0) as i32;
    Some((lo, hi))
}

/// Packs endpoints and 3-bit indices.
fn pack(a0: u8, a1: u8, idx: &[u8; 16]) -> [u8; 8] {
    let mut bits = 0u64;
    for (t, &i) in idx.iter().enumerate() {
        bits |= (i as u64) << (3 * t);
    }
    let b = bits.to_le_bytes();
    [a0, a1, b[0], b[1], b[2], b[3], b[4], b[5]]
}

/// Indices of the 8-entry mode from positions (`a0 = hi`, `a1 = lo`).
fn indices8(pos: &[u8; 16]) -> [u8; 16] {
    pos.map(|k| match k {
        7 => 0,
        0 => 1,
        k => 8 - k,
    })
}

/// Encodes 16 values (row-major texels of a block) as a BC4 block (a BC5 channel).
///
/// `fast` and `normal` are the row encoder's algorithms ([`rows`], the same bytes).
/// `best` searches both modes: the 8-entry mode by four least-squares rounds from the value
/// range, a ±2 window, every pair within an inset/outset window whose size grows with the
/// range, and a hill-climb; the 6-entry mode with explicit 0 and 255 over a window around the
/// range of the values not at the extremes, and a hill-climb. A constant block is exact.
pub fn encode_channel(v: &[u8; 16], quality: Quality) -> [u8; 8] {
    if let Some(fit) = fit_of(quality) {
        return encode_values(v, fit);
    }
    let (min, max) = v.iter().fold((255u8, 0u8), |(a, b), &x| (a.min(x), b.max(x)));
    if min == max {
        return pack(min, min, &[0; 16]);
    }
    let (min, max) = (min as i32, max as i32);
    let vf = v.map(|x| x as f32);
    let mut best_err = f32::INFINITY;
    let mut best: (i32, i32) = (min, max);
    let try8 = |lo: i32, hi: i32, best_err: &mut f32, best: &mut (i32, i32)| {
        if lo < hi && lo >= 0 && hi <= 255 {
            let e = err8(&vf, lo, hi);
            if e < *best_err {
                *best_err = e;
                *best = (lo, hi);
            }
        }
    };
    try8(min, max, &mut best_err, &mut best);
    for _ in 0..4 {
        let mut p = [0u8; 16];
        eval8(v, best.0, best.1, &mut p);
        match refit(v, &p, 7.0, |_| true) {
            Some((lo, hi)) if (lo, hi) != best => try8(lo, hi, &mut best_err, &mut best),
            _ => break,
        }
    }
    let c = best;
    for dl in -2..=2 {
        for dh in -2..=2 {
            try8(c.0 + dl, c.1 + dh, &mut best_err, &mut best);
        }
    }
    // Endpoints may sit inside the range (clamping outliers) or outside it by up to
    // about one palette step (so interpolants land on the values; small ranges want
    // integer steps). Windows wider than 40 are sampled every other value (the climb
    // below refines).
    let inset = ((max - min) / 6).clamp(2, 24);
    let outset = ((max - min) / 7 + 3).clamp(3, 40);
    let stride = if inset + outset > 40 { 2 } else { 1 };
    for lo in ((min - outset)..=(min + inset)).step_by(stride) {
        for hi in ((max - inset)..=(max + outset)).step_by(stride) {
            try8(lo, hi, &mut best_err, &mut best);
        }
    }
    // Hill-climb from the window's best: least-squares refits and ±1 steps until
    // neither improves (the optimum can lie outside the window).
    loop {
        let before = best_err;
        let c = best;
        for dl in -1..=1 {
            for dh in -1..=1 {
                try8(c.0 + dl, c.1 + dh, &mut best_err, &mut best);
            }
        }
        let mut p = [0u8; 16];
        eval8(v, best.0, best.1, &mut p);
        if let Some((lo, hi)) = refit(v, &p, 7.0, |_| true) {
            try8(lo, hi, &mut best_err, &mut best);
        }
        if best_err >= before {
            break;
        }
    }
    let mut p = [0u8; 16];
    eval8(v, best.0, best.1, &mut p);
    let mut out = pack(best.1 as u8, best.0 as u8, &indices8(&p));

    // 6-entry mode (explicit 0 and 255), always tried.
    let (imin, imax) = v
        .iter()
        .map(|&x| x as i32)
        .filter(|&x| x > 12 && x < 243)
        .fold((i32::MAX, i32::MIN), |(a, b), x| (a.min(x), b.max(x)));
    let (imin, imax) = if imin > imax { (min, max) } else { (imin, imax) };
    let mut idx = [0u8; 16];
    let mut best6 = (f32::INFINITY, imin, imax);
    let r = ((imax - imin) / 8).clamp(2, 12);
    let outset = ((imax - imin) / 5 + 3).clamp(3, 40);
    let stride = if r + outset > 40 { 2 } else { 1 };
    for lo in ((imin - outset).max(0)..=(imin + r).min(255)).step_by(stride) {
        for hi in ((imax - r).max(lo)..=(imax + outset).min(255)).step_by(stride) {
            let e = eval6(v, lo, hi, &mut idx);
            if e < best6.0 {
                best6 = (e, lo, hi);
            }
        }
    }
    loop {
        let before = best6.0;
        let c = (best6.1, best6.2);
        for dl in -1..=1 {
            for dh in -1..=1 {
                let (lo, hi) = (c.0 + dl, c.1 + dh);
                if lo <= hi && lo >= 0 && hi <= 255 {
                    let e = eval6(v, lo, hi, &mut idx);
                    if e < best6.0 {
                        best6 = (e, lo, hi);
                    }
                }
            }
        }
        if best6.0 >= before {
            break;
        }
    }
    if best6.0 < best_err {
        eval6(v, best6.1, best6.2, &mut idx);
        out = pack(best6.1 as u8, best6.2 as u8, &idx);
    }
    out
}

/// Encodes one BC4 block from 16 RGBA8 texels (the R channel).
pub fn encode_block(px: &[[u8; 4]; 16], quality: Quality) -> [u8; 8] {
    encode_channel(&px.map(|p| p[0]), quality)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exact_error(v: &[u8; 16], block: &[u8; 8]) -> f32 {
        let pal = crate::bc::palette::bc4_palette_f32(block[0], block[1]);
        let bits = u64::from_le_bytes([block[2], block[3], block[4], block[5], block[6], block[7], 0, 0]);
        (0..16).map(|t| (pal[(bits >> (3 * t)) as usize & 7] - v[t] as f32).powi(2)).sum()
    }

    #[test]
    fn constant_and_two_value_blocks_are_exact() {
        for c in [0u8, 1, 77, 254, 255] {
            let v = [c; 16];
            let b = encode_channel(&v, Quality::Fast);
            assert_eq!(decode_channel(&b), v);
        }
        let mut v = [10u8; 16];
        v[3] = 200;
        for q in [Quality::Fast, Quality::Normal, Quality::Best] {
            assert_eq!(exact_error(&v, &encode_channel(&v, q)), 0.0);
        }
    }

    #[test]
    fn best_is_no_worse_than_normal_and_fast() {
        // Per block, `best` is at least as good as both; `normal`'s refit can lose to `fast`'s
        // min/max on a block, but not on the whole.
        let mut rng = crate::test_rng::Lcg32(12345);
        let (mut total_f, mut total_n) = (0.0, 0.0);
        for _ in 0..200 {
            let v: [u8; 16] = std::array::from_fn(|_| (rng.next() >> 24) as u8);
            let f = exact_error(&v, &encode_channel(&v, Quality::Fast));
            let n = exact_error(&v, &encode_channel(&v, Quality::Normal));
            let b = exact_error(&v, &encode_channel(&v, Quality::Best));
            assert!(b <= n + 1e-3 && b <= f + 1e-3, "{f} {n} {b}");
            total_f += f;
            total_n += n;
        }
        assert!(total_n < total_f, "{total_n} {total_f}");
    }
}
