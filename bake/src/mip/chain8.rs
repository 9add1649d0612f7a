//! The 8-bit entry of the mip chain: 8-bit texels in (an [`Image8`], the codes of an 8-bit PNG or
//! JPEG), 8-bit levels out, the same bytes as the float chain of the same texels quantised to
//! 8 bits ([`Image8::from_float`] of every level of [`super::generate_mips`] on
//! [`Image8::to_float`]), without either float image.
//!
//! **Why the bytes are identical.** The float chain sees code `k` as the float `k / 255` and its
//! first step per texel is a table lookup for exactly those values (`srgb::Decoder`: the linear
//! light of code `k`, then colour × alpha). Here level 1 reads level 0's rows straight from the
//! codes through the same two 256-entry tables and computes the same products, so every working
//! row, and so every working level (same kernels, same operation order), is bit-identical. Each
//! output level is then made by the same float operations (colour ÷ alpha, sRGB encode, clamp)
//! and rounded by the same `quantize` the 8-bit writers apply to the float chain. The only other
//! reads of earlier levels are the colour a fully transparent texel takes from the level above:
//! from level 0 it is recomputed from the codes exactly as the float chain does from `k / 255`;
//! from a coarser level the float chain copies that level's float colour, whose 8-bit code is the
//! byte already stored here. Alpha coverage works on the same float alphas (the scaled values are
//! quantised only at the end). The tests compare the two chains byte for byte.
//!
//! **Covered**: every filter and wrap mode, 1–4 channels, sRGB or linear, alpha as transparency
//! or data, `alpha_coverage`, `levels`. Normal maps and coverage masks take the float chain (the
//! input converted to floats, the levels quantised): same bytes, no speed-up.
//!
//! **Cost.** Level 0 is read as 1 byte per channel instead of 4; levels ≥ 1 are written once as
//! bytes (their float working levels are still made: each level is filtered from the previous
//! one's floats).

use super::{
    coverage, level_count, level_size, resample, srgb, AlphaMode, MipLevelStats, MipOptions, TRANSPARENT,
};
use crate::error::{Error, Result};
use crate::image::{ColorSpace, Image8};
use crate::io::image::quantize;

/// A mip chain of 8-bit levels ([`generate_mips8`]).
#[derive(Debug, Clone)]
pub struct MipChain8 {
    /// The levels, each in the input's colour space, largest first (`levels[0]` is the input).
    pub levels: Vec<Image8>,
    /// One entry per level, as [`super::MipChain::stats`].
    pub stats: Vec<MipLevelStats>,
}

/// Builds the mip chain of an 8-bit image; the image becomes level 0. The levels are the bytes
/// the float chain of the same texels gives after 8-bit quantisation (see the module doc); the
/// stats are the float chain's. `coverage_mask` as for [`super::generate_mips`].
pub fn generate_mips8(
    image: Image8,
    options: &MipOptions,
    coverage_mask: Option<super::Coverage>,
) -> Result<MipChain8> {
    options.validate(image.channels, image.color_space)?;
    let (w0, h0, c) = (image.width, image.height, image.channels as usize);
    if w0 == 0 || h0 == 0 || !(1..=4).contains(&c) || image.data.len() != w0 as usize * h0 as usize * c {
        return Err(Error::Invalid(format!("image data does not match its size {w0}x{h0}x{c}")));
    }
    if options.normal_map || coverage_mask.is_some() {
        let chain = super::generate_mips_owned(image.to_float(), options, coverage_mask)?;
        return Ok(MipChain8 {
            levels: chain.levels.iter().map(Image8::from_float).collect(),
            stats: chain.stats,
        });
    }
    let srgb = image.color_space == ColorSpace::Srgb;
    let alpha = image.has_alpha();
    let weighted = alpha && options.alpha == AlphaMode::Transparency;
    let texel = Texel { c, srgb, alpha, weighted };
    let count = level_count(w0, h0).min(options.levels.unwrap_or(u32::MAX));
    let threshold = options.alpha_coverage;
    let (codes, _) = srgb::code_tables();
    let target_coverage = threshold
        .map(|t| coverage::coverage(image.data.iter().skip(c - 1).step_by(c).map(|&a| codes[a as usize]), t));

    let mut levels = Vec::with_capacity(count as usize);
    let mut stats = Vec::with_capacity(count as usize);
    stats.push(MipLevelStats::new(0, w0, h0, (target_coverage, threshold.map(|_| 1.0))));
    levels.push(image);

    let mut work: Vec<f32> = Vec::new();
    let (mut w, mut h) = (w0, h0);
    for level in 1..count {
        let (nw, nh) = level_size(w0, h0, level);
        let (horizontal, vertical) = options.taps((w, h), (nw, nh));
        let input = &levels[0].data;
        let row_bytes = w0 as usize * c;
        let decode =
            |r: usize, row: &mut [f32]| texel.working_row(&input[r * row_bytes..(r + 1) * row_bytes], row);
        let source =
            if level == 1 { resample::Source::Rows(&decode) } else { resample::Source::Image(&work) };
        let next = resample::downsample_from(source, w as usize, c, &horizontal, &vertical);
        let above =
            if level == 1 { Above::Input(input) } else { Above::Output(&levels[level as usize - 1].data) };
        let mut out = texel.output(&next, nw, nh, above, w, h);
        let (cov, scale) = match threshold {
            Some(t) => {
                let mut alphas: Vec<f32> =
                    next.iter().skip(c - 1).step_by(c).map(|a| a.clamp(0.0, 1.0)).collect();
                let s =
                    coverage::preserve_coverage(&mut alphas, nw as usize, t, target_coverage.unwrap_or(0.0));
                out.iter_mut()
                    .skip(c - 1)
                    .step_by(c)
                    .zip(&alphas)
                    .for_each(|(o, &a)| *o = quantize(a, 255.0) as u8);
                (Some(coverage::coverage(alphas.iter().copied(), t)), Some(s))
            }
            None => (None, None),
        };
        stats.push(MipLevelStats::new(level, nw, nh, (cov, scale)));
        let color_space = levels[0].color_space;
        levels.push(Image8 { width: nw, height: nh, channels: c as u32, color_space, data: out });
        work = next;
        (w, h) = (nw, nh);
    }
    Ok(MipChain8 { levels, stats })
}

crate::simd::compile_twice! {
    /// [`Texel::working_row`], on the widest build the CPU has.
    fn working_row8(texel: Texel, input: &[u8], out: &mut [f32]) = Texel::working_row_body;
}

/// Where a fully transparent texel takes its colour from (see `super::Above`): level 0's codes
/// (straight colour recomputed as the float chain does) or the 8-bit level above.
#[derive(Clone, Copy)]
enum Above<'a> {
    Input(&'a [u8]),
    Output(&'a [u8]),
}

/// What a texel of the chain holds.
#[derive(Clone, Copy)]
struct Texel {
    c: usize,
    srgb: bool,
    alpha: bool,
    weighted: bool,
}

impl Texel {
    /// One row of level 0 in working form from its codes: the float chain's `working_row` of
    /// `k / 255` (linear light, colour × alpha when weighted).
    fn working_row(self, input: &[u8], out: &mut [f32]) {
        working_row8(self, input, out)
    }

    #[inline(always)]
    fn working_row_body(self, input: &[u8], out: &mut [f32]) {
        let (codes, linear) = srgb::code_tables();
        let Texel { c, srgb, alpha, weighted } = self;
        if srgb && weighted && c == 4 {
            for (o, t) in out.chunks_exact_mut(4).zip(input.chunks_exact(4)) {
                let a = codes[t[3] as usize];
                o.copy_from_slice(&[
                    linear[t[0] as usize] * a,
                    linear[t[1] as usize] * a,
                    linear[t[2] as usize] * a,
                    a,
                ]);
            }
            return;
        }
        let colour = if alpha { c - 1 } else { c };
        let decode = if srgb { linear } else { codes };
        for (o, t) in out.chunks_exact_mut(c).zip(input.chunks_exact(c)) {
            let a = if alpha { codes[t[c - 1] as usize] } else { 1.0 };
            for (o, &k) in o[..colour].iter_mut().zip(&t[..colour]) {
                let v = decode[k as usize];
                *o = if weighted { v * a } else { v };
            }
            if alpha {
                o[c - 1] = a;
            }
        }
    }

    /// An 8-bit output level from its working level: the float chain's `color_output`, each
    /// value quantised as the 8-bit writers do. `pw × ph` is the size of the level above.
    fn output(self, work: &[f32], w: u32, h: u32, above: Above, pw: u32, ph: u32) -> Vec<u8> {
        let Texel { c, srgb, alpha, weighted } = self;
        let colour = if alpha { c - 1 } else { c };
        let wu = w as usize;
        let encoder = srgb::Encoder::new();
        let (codes, linear) = srgb::code_tables();
        let q = |v: f32| quantize(v, 255.0) as u8;
        let encode = |v: f32| q(if srgb { encoder.encode(v) } else { v.max(0.0) });
        let near = |x: usize, n: u32, pn: u32| {
            (((2 * x as u64 + 1) * pn as u64 / (2 * n as u64)) as usize).min(pn as usize - 1)
        };
        resample::par_rows(h as usize, wu * c, |y, out| {
            for (x, (o, t)) in
                out.chunks_exact_mut(c).zip(work[y * wu * c..(y + 1) * wu * c].chunks_exact(c)).enumerate()
            {
                if !weighted {
                    for (o, &v) in o[..colour].iter_mut().zip(&t[..colour]) {
                        *o = encode(v);
                    }
                } else if t[colour] <= TRANSPARENT {
                    // Nearest texel of the level above: the one containing this texel's centre.
                    let u = (near(y, h, ph) * pw as usize + near(x, w, pw)) * c;
                    match above {
                        Above::Output(p) => o[..colour].copy_from_slice(&p[u..u + colour]),
                        Above::Input(p) => {
                            let pa = codes[p[u + colour] as usize];
                            for (o, &k) in o[..colour].iter_mut().zip(&p[u..u + colour]) {
                                let v = if srgb { linear[k as usize] } else { codes[k as usize] };
                                *o = encode(if pa > TRANSPARENT { v * pa / pa } else { 0.0 });
                            }
                        }
                    }
                } else {
                    let a = t[colour];
                    for (o, &v) in o[..colour].iter_mut().zip(&t[..colour]) {
                        *o = encode(v / a);
                    }
                }
                if alpha {
                    o[colour] = q(t[colour].clamp(0.0, 1.0));
                }
            }
        })
    }
}
