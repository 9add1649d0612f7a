//! Separable 2D downsampling of an interleaved float image by two [`TapRuns`] tables.
//!
//! Each output row is computed on its own: first the vertical taps are summed into a padded row
//! buffer of source width (a weighted sum of whole rows, vectorised across all channels at
//! once), the row's padding is filled by the horizontal wrap mode, then the horizontal taps
//! reduce that buffer to the output width. Doing the vertical pass first puts the larger half of
//! the work (it runs at source width) on the row-contiguous kernel.
//!
//! On a 2:1 axis (every level of a power-of-two chain) all output texels share one weight set,
//! so the horizontal pass is a fixed stencil: the padded row is split into its even and odd
//! texels, and output float `i` is `Σ_m w[2m]·even[i + C·m] + w[2m+1]·odd[i + C·m]` (`C`
//! channels), contiguous loads with no index tables. Other axes (odd sizes) read each output
//! texel's contiguous run of `taps` texels with its own weights.
//!
//! **Determinism.** Every output value is the same sequence of float operations (`0 + w₀·a₀ +
//! w₁·a₁ + …` in tap order, no fused multiply-add) whatever the thread count and whichever
//! kernel build runs: the kernels are compiled twice, for the x86-64 baseline and for
//! x86-64-v3 (`simd::compile_twice!`, chosen at run time), and since IEEE
//! multiplication and addition are exactly rounded the two builds give identical bits.
//!
//! Cost: `W_src·H_dst·T_v + W_dst·H_dst·T_h` multiply-adds per channel, where `T` is the tap count
//! per output texel (2 for the box on even sizes, 12 for Lanczos3/Kaiser, 8 for Mitchell at 2×).

use super::filter::TapRuns;
use rayon::prelude::*;

/// Floats per vector block of the kernels (4 AVX registers, 8 SSE registers).
const BLOCK: usize = 32;

/// Where the vertical pass reads its source rows.
#[derive(Clone, Copy)]
pub enum Source<'a> {
    /// A whole interleaved image in memory (`src_w × src_h × channels`).
    Image(&'a [f32]),
    /// Rows made on demand: `fill(r, row)` writes source row `r` (`src_w × channels` floats).
    /// Each thread keeps the rows its output rows share, so a row is made about once per thread.
    Rows(&'a (dyn Fn(usize, &mut [f32]) + Sync)),
}

/// Downsamples `src` (`src_w × src_h × channels`, interleaved) with `horizontal` (src_w →
/// dst_w) and `vertical` (src_h → dst_h) runs into a new `dst_w × dst_h` buffer.
pub fn downsample(
    src: &[f32],
    src_w: usize,
    channels: usize,
    horizontal: &TapRuns,
    vertical: &TapRuns,
) -> Vec<f32> {
    assert_eq!(src.len(), src_w * vertical.src * channels, "image size does not match the runs");
    downsample_with(Source::Image(src), src_w, channels, horizontal, vertical, true)
}

/// [`downsample`] from any [`Source`].
pub fn downsample_from(
    src: Source,
    src_w: usize,
    channels: usize,
    horizontal: &TapRuns,
    vertical: &TapRuns,
) -> Vec<f32> {
    downsample_with(src, src_w, channels, horizontal, vertical, true)
}

/// [`downsample_from`], on the widest kernel build the CPU has when `wide`, else on the
/// baseline build.
pub(crate) fn downsample_with(
    src: Source,
    src_w: usize,
    channels: usize,
    horizontal: &TapRuns,
    vertical: &TapRuns,
    wide: bool,
) -> Vec<f32> {
    assert_eq!(horizontal.src, src_w, "horizontal runs are for another width");
    let dst_w = horizontal.dst;
    let dst_h = vertical.dst;
    let row_len = src_w * channels;
    let out_row_len = dst_w * channels;
    let total = out_row_len * dst_h;
    assert!(out_row_len > 0, "an output row has no floats");
    // Written once, by the row kernels: no zero-fill pass over the new level.
    let mut out: Vec<f32> = Vec::with_capacity(total);
    let plan = RowPlan::new(horizontal, channels);
    // Bands of consecutive output rows, one task each: a band reuses its source rows from one
    // output row to the next (an on-demand row is made once per band, plus the taps shared with
    // the band above). Small levels are one band, to save the scheduling. The split does not
    // change any value, only which task computes it.
    let min_rows = (65_536 / (row_len.max(1) * 4)).max(1);
    let band_rows = dst_h.div_ceil(4 * rayon::current_num_threads()).max(min_rows);
    out.spare_capacity_mut()[..total].par_chunks_mut(band_rows * out_row_len).enumerate().for_each(
        |(band, out_rows)| {
            let mut bufs = Buffers::new(&plan);
            let mut cache = RowCache::new(vertical.taps + 2, row_len);
            for (i, out_row) in out_rows.chunks_exact_mut(out_row_len).enumerate() {
                let y = band * band_rows + i;
                let first = vertical.first[y] as usize;
                let needed: Vec<usize> = (0..vertical.taps).map(|k| vertical.source(first + k)).collect();
                let rows: Vec<&[f32]> = match src {
                    Source::Image(img) => {
                        needed.iter().map(|&r| &img[r * row_len..(r + 1) * row_len]).collect()
                    }
                    Source::Rows(fill) => cache.rows(&needed, fill),
                };
                let job = RowJob { plan: &plan, rows: &rows, weights: vertical.weights(y) };
                if wide {
                    row(job, &mut bufs);
                } else {
                    row_portable(job, &mut bufs);
                }
                for (o, &v) in out_row.iter_mut().zip(&bufs.out[..out_row_len]) {
                    o.write(v);
                }
            }
        },
    );
    // SAFETY: the bands are consecutive whole rows covering `0..total` (`par_chunks_mut` of a
    // multiple of `out_row_len`, then `chunks_exact_mut(out_row_len)`), and every row's
    // `out_row_len` floats were written just above.
    unsafe { out.set_len(total) };
    out
}

/// A new `rows × row_len` buffer whose row `y` is made by `fill(y, row)` on the pool's threads
/// (bands of rows per task; `fill` writes into a scratch row, which is then copied out), with no
/// zero-fill pass over the new buffer. The result does not depend on the thread count.
pub(crate) fn par_rows<T: Copy + Default + Send + Sync>(
    rows: usize,
    row_len: usize,
    fill: impl Fn(usize, &mut [T]) + Sync,
) -> Vec<T> {
    let total = rows * row_len;
    let mut out = Vec::with_capacity(total);
    if total == 0 {
        return out;
    }
    let band = rows.div_ceil(4 * rayon::current_num_threads()).max((16_384 / row_len).max(1));
    out.spare_capacity_mut()[..total].par_chunks_mut(band * row_len).enumerate().for_each(|(b, chunk)| {
        let mut scratch = vec![T::default(); row_len];
        for (i, dst) in chunk.chunks_exact_mut(row_len).enumerate() {
            fill(b * band + i, &mut scratch);
            for (d, &v) in dst.iter_mut().zip(&scratch) {
                d.write(v);
            }
        }
    });
    // SAFETY: the chunks are whole rows covering `0..total` (`par_chunks_mut` of a multiple of
    // `row_len`, then `chunks_exact_mut(row_len)`), and every value of every row was written.
    unsafe { out.set_len(total) };
    out
}

/// A few source rows made by a [`Source::Rows`], tagged by row index.
struct RowCache {
    row_len: usize,
    tags: Vec<Option<usize>>,
    /// When each slot was last needed (for eviction).
    used: Vec<u64>,
    clock: u64,
    /// Allocated on first use (small levels and image sources never need them).
    rows: Vec<Vec<f32>>,
}

impl RowCache {
    fn new(slots: usize, row_len: usize) -> Self {
        RowCache {
            row_len,
            tags: vec![None; slots],
            used: vec![0; slots],
            clock: 0,
            rows: vec![Vec::new(); slots],
        }
    }

    /// The rows `needed` (in order, repeats allowed), making the missing ones with `fill`.
    fn rows<'a>(&'a mut self, needed: &[usize], fill: &(dyn Fn(usize, &mut [f32]) + Sync)) -> Vec<&'a [f32]> {
        self.clock += 1;
        for &r in needed {
            if let Some(slot) = self.tags.iter().position(|&t| t == Some(r)) {
                self.used[slot] = self.clock;
                continue;
            }
            // Evict the least recently needed slot not needed now (there are more slots than taps).
            let slot = (0..self.tags.len())
                .filter(|&s| self.used[s] != self.clock)
                .min_by_key(|&s| self.used[s])
                .expect("more cache slots than taps");
            self.tags[slot] = Some(r);
            self.used[slot] = self.clock;
            if self.rows[slot].len() != self.row_len {
                self.rows[slot] = vec![0.0; self.row_len];
            }
            fill(r, &mut self.rows[slot]);
        }
        let (rows, tags) = (&self.rows, &self.tags);
        needed
            .iter()
            .map(|&r| rows[tags.iter().position(|&t| t == Some(r)).expect("row just made")].as_slice())
            .collect()
    }
}

/// What every row of one level shares: the horizontal runs and the buffer layout they imply.
struct RowPlan<'a> {
    h: &'a TapRuns,
    c: usize,
    /// The horizontal pass is one stride-2 stencil (even/odd split).
    halving: bool,
    /// Floats of the horizontal output, rounded up to whole blocks.
    out_floats: usize,
}

impl<'a> RowPlan<'a> {
    fn new(h: &'a TapRuns, c: usize) -> Self {
        let halving = h.is_uniform_halving();
        let out_floats = (h.dst * c).div_ceil(BLOCK) * BLOCK;
        RowPlan { h, c, halving, out_floats }
    }

    /// Texels each of the even/odd halves holds (enough for the last block's reads).
    fn half_texels(&self) -> usize {
        self.out_floats.div_ceil(self.c) + self.h.taps.div_ceil(2)
    }
}

/// Per-thread scratch rows.
struct Buffers {
    /// The vertically filtered row, `pad` texels of padding first.
    padded: Vec<f32>,
    /// Even and odd texels of `padded` from `first[0]` on (halving axes only).
    even: Vec<f32>,
    odd: Vec<f32>,
    /// Horizontal output, whole blocks.
    out: Vec<f32>,
}

impl Buffers {
    fn new(plan: &RowPlan) -> Self {
        let c = plan.c;
        let halves = if plan.halving { plan.half_texels() * c } else { 0 };
        Buffers {
            padded: vec![0f32; plan.h.padded_len() * c],
            even: vec![0f32; halves],
            odd: vec![0f32; halves],
            out: vec![0f32; plan.out_floats],
        }
    }
}

/// One output row's inputs (the row is made in `Buffers::out`).
struct RowJob<'a> {
    plan: &'a RowPlan<'a>,
    /// The source rows of the vertical taps, in tap order.
    rows: &'a [&'a [f32]],
    weights: &'a [f32],
}

crate::simd::compile_twice! {
    /// One output row, on the widest build the CPU has.
    fn row(job: RowJob, bufs: &mut Buffers) = row_body;
}

/// One output row on the baseline build.
fn row_portable(job: RowJob, bufs: &mut Buffers) {
    row_body(job, bufs)
}

#[inline(always)]
fn row_body(job: RowJob, bufs: &mut Buffers) {
    let RowJob { plan, rows, weights } = job;
    let (h, c) = (plan.h, plan.c);
    let row_len = h.src * c;
    vertical_sum(rows, weights, &mut bufs.padded[h.pad * c..h.pad * c + row_len]);
    // The padding repeats the texels the wrap mode folds it onto.
    let padded = &mut bufs.padded;
    for p in (0..h.pad).chain(h.pad + h.src..h.padded_len()) {
        let s = (h.pad + h.source(p)) * c;
        padded.copy_within(s..s + c, p * c);
    }
    let n = h.dst * c;
    if plan.halving {
        let first = h.first[0] as usize;
        split_even_odd(&bufs.padded[first * c..], c, &mut bufs.even, &mut bufs.odd);
        stencil_halving(&bufs.even, &bufs.odd, h.weights(0), c, &mut bufs.out);
    } else {
        let out = &mut bufs.out[..n];
        match c {
            1 => runs::<1>(&bufs.padded, h, out),
            2 => runs::<2>(&bufs.padded, h, out),
            3 => runs::<3>(&bufs.padded, h, out),
            4 => runs::<4>(&bufs.padded, h, out),
            _ => runs_dyn(&bufs.padded, h, c, out),
        }
    }
}

/// `out = Σ_k weights[k] · rows[k]`, in tap order, one block of floats at a time so the block
/// stays in registers across all taps.
#[inline(always)]
fn vertical_sum(rows: &[&[f32]], weights: &[f32], out: &mut [f32]) {
    let len = out.len();
    let whole = len - len % BLOCK;
    for (b, o) in out[..whole].chunks_exact_mut(BLOCK).enumerate() {
        let mut acc = [0f32; BLOCK];
        let at = b * BLOCK;
        for (r, &w) in rows.iter().zip(weights) {
            let r: &[f32; BLOCK] = r[at..at + BLOCK].try_into().expect("block");
            for l in 0..BLOCK {
                acc[l] += w * r[l];
            }
        }
        o.copy_from_slice(&acc);
    }
    for (i, o) in out.iter_mut().enumerate().skip(whole) {
        let mut acc = 0f32;
        for (r, &w) in rows.iter().zip(weights) {
            acc += w * r[i];
        }
        *o = acc;
    }
}

/// Copies texels `0, 2, 4, …` of `row` to `even` and `1, 3, 5, …` to `odd` (`c` floats per
/// texel), as far as either has room or the row lasts.
#[inline(always)]
fn split_even_odd(row: &[f32], c: usize, even: &mut [f32], odd: &mut [f32]) {
    match c {
        4 => split_texels::<4>(row, even, odd),
        3 => split_texels::<3>(row, even, odd),
        2 => split_texels::<2>(row, even, odd),
        1 => split_texels::<1>(row, even, odd),
        _ => {
            for (t, texel) in row.chunks_exact(c).enumerate() {
                let half = if t % 2 == 0 { &mut *even } else { &mut *odd };
                if let Some(d) = half.get_mut(t / 2 * c..t / 2 * c + c) {
                    d.copy_from_slice(texel);
                }
            }
        }
    }
}

#[inline(always)]
fn split_texels<const C: usize>(row: &[f32], even: &mut [f32], odd: &mut [f32]) {
    for ((pair, e), o) in row.chunks_exact(2 * C).zip(even.chunks_exact_mut(C)).zip(odd.chunks_exact_mut(C)) {
        e.copy_from_slice(&pair[..C]);
        o.copy_from_slice(&pair[C..]);
    }
    // An odd texel count leaves one even texel.
    let pairs = row.len() / (2 * C);
    if row.len() % (2 * C) >= C {
        if let Some(e) = even.get_mut(pairs * C..pairs * C + C) {
            e.copy_from_slice(&row[pairs * 2 * C..pairs * 2 * C + C]);
        }
    }
}

/// The stride-2 stencil: `out[i] = Σ_m w[2m]·even[i + c·m] + w[2m+1]·odd[i + c·m]` in tap order,
/// for every float of `out` (whole blocks; the caller keeps the valid prefix).
#[inline(always)]
fn stencil_halving(even: &[f32], odd: &[f32], w: &[f32], c: usize, out: &mut [f32]) {
    for (b, o) in out.chunks_exact_mut(BLOCK).enumerate() {
        let mut acc = [0f32; BLOCK];
        let at = b * BLOCK;
        for (k, &wk) in w.iter().enumerate() {
            let half = if k % 2 == 0 { even } else { odd };
            let s = at + (k / 2) * c;
            let r: &[f32; BLOCK] = half[s..s + BLOCK].try_into().expect("block");
            for l in 0..BLOCK {
                acc[l] += wk * r[l];
            }
        }
        o.copy_from_slice(&acc);
    }
}

/// Each output texel from its own run of `taps` padded texels (`C` channels per texel).
#[inline(always)]
fn runs<const C: usize>(padded: &[f32], h: &TapRuns, out: &mut [f32]) {
    for (x, texel) in out.chunks_exact_mut(C).enumerate() {
        let f = h.first[x] as usize * C;
        let run = &padded[f..f + h.taps * C];
        let mut acc = [0f32; C];
        for (s, &w) in run.chunks_exact(C).zip(h.weights(x)) {
            for ch in 0..C {
                acc[ch] += w * s[ch];
            }
        }
        texel.copy_from_slice(&acc);
    }
}

fn runs_dyn(padded: &[f32], h: &TapRuns, c: usize, out: &mut [f32]) {
    for (x, texel) in out.chunks_exact_mut(c).enumerate() {
        let f = h.first[x] as usize * c;
        texel.fill(0.0);
        for (s, &w) in padded[f..f + h.taps * c].chunks_exact(c).zip(h.weights(x)) {
            for (a, &v) in texel.iter_mut().zip(s) {
                *a += w * v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mip::filter::{AxisTaps, MipFilter, WrapMode};

    /// The plain definition: each output value as `Σ` over the merged (folded) taps of both axes.
    fn reference(src: &[f32], w: usize, h: usize, c: usize, hx: &AxisTaps, hy: &AxisTaps) -> Vec<f32> {
        let mut out = Vec::new();
        for y in 0..hy.len() {
            let (ys, wy) = hy.taps(y);
            for x in 0..hx.len() {
                let (xs, wx) = hx.taps(x);
                for ch in 0..c {
                    let mut acc = 0f64;
                    for (&sy, &a) in ys.iter().zip(wy) {
                        for (&sx, &b) in xs.iter().zip(wx) {
                            acc += a as f64 * b as f64 * src[(sy as usize * w + sx as usize) * c + ch] as f64;
                        }
                    }
                    out.push(acc as f32);
                }
            }
        }
        let _ = h;
        out
    }

    fn pattern(w: usize, h: usize, c: usize) -> Vec<f32> {
        (0..w * h * c).map(|i| ((i * 7919) % 1013) as f32 / 1013.0).collect()
    }

    #[test]
    fn matches_the_folded_tap_definition_on_every_shape() {
        for filter in MipFilter::ALL {
            for wrap in [WrapMode::Repeat, WrapMode::Clamp, WrapMode::Mirror] {
                for (w, h) in [(64usize, 32usize), (33, 17), (3, 3), (1, 9), (9, 1), (2, 2), (70, 5)] {
                    for c in [1usize, 3, 4, 5] {
                        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
                        let src = pattern(w, h, c);
                        let hr = TapRuns::new(w as u32, nw as u32, filter, wrap);
                        let vr = TapRuns::new(h as u32, nh as u32, filter, wrap);
                        let got = downsample(&src, w, c, &hr, &vr);
                        let hx = AxisTaps::new(w as u32, nw as u32, filter, wrap);
                        let hy = AxisTaps::new(h as u32, nh as u32, filter, wrap);
                        let want = reference(&src, w, h, c, &hx, &hy);
                        for (i, (a, b)) in got.iter().zip(&want).enumerate() {
                            assert!(
                                (a - b).abs() < 2e-5,
                                "{filter} {wrap} {w}x{h}x{c} float {i}: {a} != {b}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn rows_made_on_demand_give_the_same_bits_as_the_whole_image() {
        for filter in MipFilter::ALL {
            for wrap in [WrapMode::Repeat, WrapMode::Mirror] {
                for (w, h, c) in [(40usize, 70usize, 4usize), (9, 31, 3), (5, 3, 2)] {
                    let src = pattern(w, h, c);
                    let hr = TapRuns::new(w as u32, (w / 2) as u32, filter, wrap);
                    let vr = TapRuns::new(h as u32, (h / 2) as u32, filter, wrap);
                    let fill =
                        |r: usize, row: &mut [f32]| row.copy_from_slice(&src[r * w * c..(r + 1) * w * c]);
                    let a = downsample(&src, w, c, &hr, &vr);
                    for threads in [1, 2, 3] {
                        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                        let b = pool.install(|| downsample_from(Source::Rows(&fill), w, c, &hr, &vr));
                        assert!(
                            a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
                            "{filter} {wrap} {w}x{h}x{c} on {threads} threads"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn wide_and_portable_kernels_agree_bit_for_bit() {
        if crate::simd::x86_64_v3().is_none() {
            println!("skipped: no x86-64-v3 on this CPU (or KILN_PORTABLE_KERNEL is set)");
            return;
        }
        for filter in MipFilter::ALL {
            for (w, h, c) in [(128usize, 64usize, 4usize), (77, 41, 4), (64, 64, 3), (31, 8, 1)] {
                let src = pattern(w, h, c);
                let hr = TapRuns::new(w as u32, (w / 2) as u32, filter, WrapMode::Mirror);
                let vr = TapRuns::new(h as u32, (h / 2) as u32, filter, WrapMode::Repeat);
                let a = downsample_with(Source::Image(&src), w, c, &hr, &vr, true);
                let b = downsample_with(Source::Image(&src), w, c, &hr, &vr, false);
                assert!(
                    a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
                    "{filter} {w}x{h}x{c}: AVX2 and portable kernels differ"
                );
            }
        }
    }
}
