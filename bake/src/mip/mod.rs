//! Mip chains: every level from the full image down to 1×1, filtered in linear light.
//!
//! **Sizes.** Level `k+1` of an axis of `n` texels has `max(1, floor(n/2))` texels; the chain ends
//! at 1×1, so it has `floor(log2(max(w, h))) + 1` levels. Odd sizes are resampled by a polyphase
//! filter over the exact footprint `[i·n/m, (i+1)·n/m)`, which keeps the image centred (no
//! half-texel drift), see [`filter`].
//!
//! **Pipeline.** Level 0 is decoded once into a float working image: sRGB colour to linear light,
//! colour multiplied by alpha when alpha is transparency (so transparent texels do not darken or
//! tint their neighbours), normal maps from `[0,1]` to unit vectors. Each level is filtered from
//! the previous working level with a separable filter ([`resample`]); with a coverage mask, the
//! mask is carried down the chain (a coarse texel is inside when any texel of its box footprint
//! was) and at every level the texels outside it within the filter's reach are re-dilated from
//! the nearest chart texel ([`crate::dilate`]), so background never enters a chart's filter taps. Each output level is
//! then derived from its working level: colour divided by alpha and re-encoded (where alpha
//! filtered to zero, the colour of the nearest texel of the level above is kept), normal vectors
//! renormalised (their length before renormalisation optionally stored in alpha for Toksvig-style
//! roughness, Toksvig 2005 "Mipmapping normal maps"), and alpha scaled to keep level 0's
//! alpha-test coverage ([`coverage`], Castaño 2010). The working chain itself stays a pure
//! filter chain, so the per-level adjustments never compound.
//!
//! Level 0 of the output is the input unchanged (apart from the optional length in alpha).
//!
//! **8-bit entry.** [`generate_mips8`] takes the 8-bit texels of a PNG/JPEG as they are and
//! gives 8-bit levels: the same bytes as this float chain quantised to 8 bits, without the float
//! copy of level 0 or of the output levels (level 1 decodes the codes by table while it filters).
//!
//! **Cost.** About `(4/3)·N·T` multiply-adds per channel for an `N`-texel image (`T` taps per
//! output texel: 2 for the box, 12 for Kaiser/Lanczos3, 8 for Mitchell), rows in parallel with
//! rayon; outputs are byte-identical on any thread count.

mod chain8;
pub mod coverage;
pub mod filter;
pub mod resample;
pub mod srgb;

pub use chain8::{generate_mips8, MipChain8};
pub use filter::{AxisTaps, MipFilter, TapRuns, WrapMode};

use crate::error::{Error, Result};
use crate::image::{ColorSpace, Image};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What the last channel of a 2- or 4-channel image means to the filter (CLI `--alpha`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum AlphaMode {
    /// Alpha is opacity: colour is weighted by alpha while filtering.
    #[default]
    Transparency,
    /// Alpha is an independent data channel (height, mask, …): filtered like the others.
    Data,
}

impl AlphaMode {
    /// The name used on the command line and in TOML.
    pub fn name(self) -> &'static str {
        match self {
            AlphaMode::Transparency => "transparency",
            AlphaMode::Data => "data",
        }
    }
}

impl std::fmt::Display for AlphaMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for AlphaMode {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "transparency" => Ok(AlphaMode::Transparency),
            "data" => Ok(AlphaMode::Data),
            _ => Err(format!("unknown alpha mode '{s}' (use transparency or data)")),
        }
    }
}

/// Everything that shapes a mip chain. Field names are the CLI flags (`--wrap-u` ↔ `wrap_u`) and
/// the TOML keys of a `[mips]` table; unset fields take the defaults shown.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MipOptions {
    /// The reconstruction filter (default kaiser).
    pub filter: MipFilter,
    /// Edge behaviour of both axes (default mirror).
    pub wrap: WrapMode,
    /// Edge behaviour of the horizontal axis, overriding `wrap`.
    pub wrap_u: Option<WrapMode>,
    /// Edge behaviour of the vertical axis, overriding `wrap`.
    pub wrap_v: Option<WrapMode>,
    /// Alpha-test threshold whose coverage every level keeps (Castaño); off when `None`.
    pub alpha_coverage: Option<f32>,
    /// The image is a tangent-space normal map (`[0,1]` encoded xyz, or xy with z rebuilt):
    /// filter the vectors and renormalise.
    pub normal_map: bool,
    /// With `normal_map`: store each texel's vector length before renormalisation in alpha (a
    /// 3-channel map gains an alpha channel), for Toksvig-style roughness.
    pub normal_length: bool,
    /// What alpha means (default transparency; ignored for normal maps, whose alpha is data).
    pub alpha: AlphaMode,
    /// At most this many levels, level 0 included (default: the full chain down to 1×1).
    pub levels: Option<u32>,
}

impl MipOptions {
    /// The (horizontal, vertical) wrap modes after applying the per-axis overrides.
    pub fn resolved_wrap(&self) -> (WrapMode, WrapMode) {
        (self.wrap_u.unwrap_or(self.wrap), self.wrap_v.unwrap_or(self.wrap))
    }

    /// The horizontal and vertical filter taps from a `w × h` level to the `nw × nh` one.
    pub(crate) fn taps(&self, (w, h): (u32, u32), (nw, nh): (u32, u32)) -> (TapRuns, TapRuns) {
        let (wrap_u, wrap_v) = self.resolved_wrap();
        (TapRuns::new(w, nw, self.filter, wrap_u), TapRuns::new(h, nh, self.filter, wrap_v))
    }

    /// Checks the options against an image with `channels` channels in `space`.
    pub fn validate(&self, channels: u32, space: ColorSpace) -> Result<()> {
        if let Some(t) = self.alpha_coverage {
            if !(t > 0.0 && t <= 1.0) {
                return Err(Error::Invalid(format!("alpha_coverage must be in (0, 1], got {t}")));
            }
            if !(channels == 2 || channels == 4) {
                return Err(Error::Invalid(format!(
                    "alpha_coverage needs an alpha channel, but the image has {channels} channel(s)"
                )));
            }
            if self.normal_length {
                return Err(Error::Invalid(
                    "alpha_coverage and normal_length both want the alpha channel; choose one".into(),
                ));
            }
        }
        if let Some(0) = self.levels {
            return Err(Error::Invalid("levels must be at least 1".into()));
        }
        if self.normal_map {
            if channels < 2 {
                return Err(Error::Invalid(format!(
                    "a normal map needs 2 (xy), 3 (xyz) or 4 (xyz + alpha) channels, the image has {channels}"
                )));
            }
            if space == ColorSpace::Srgb {
                return Err(Error::Invalid("normal maps are linear data; read the image as linear".into()));
            }
            if self.normal_length && channels == 2 {
                return Err(Error::Invalid(
                    "normal_length stores the length in alpha; a 2-channel (xy) normal map has no room for it"
                        .into(),
                ));
            }
        } else if self.normal_length {
            return Err(Error::Invalid("normal_length applies to normal maps only (set normal_map)".into()));
        }
        Ok(())
    }
}

/// Bytes a chain of a `width × height` image holds at its peak beside its input: the working
/// levels and their scratch, 16 B per texel and channel at 4 channels.
pub fn peak_bytes(width: u32, height: u32) -> u64 {
    width as u64 * height as u64 * 4 * 16
}

/// Number of levels of a full chain for a `width × height` image (down to 1×1).
pub fn level_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// Size of level `level` of a `width × height` image: each axis `max(1, floor(n / 2^level))`.
pub fn level_size(width: u32, height: u32, level: u32) -> (u32, u32) {
    let f = |n: u32| if level >= 32 { 1 } else { (n >> level).max(1) };
    (f(width), f(height))
}

/// Per-level facts for reports and tests.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MipLevelStats {
    /// Level index (0 = full size).
    pub level: u32,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Fraction of texels with alpha ≥ the `alpha_coverage` threshold, after scaling.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha_coverage: Option<f32>,
    /// The factor alpha was multiplied by to keep coverage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub alpha_scale: Option<f32>,
    /// Mean length of the filtered normal vectors before renormalisation (1 = no spread).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_normal_length: Option<f32>,
    /// Fraction of texels inside the coverage mask at this level.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mask_coverage: Option<f32>,
}

impl MipLevelStats {
    /// Level `level` of `width × height` with its alpha coverage and scale (both `None` when
    /// coverage is not kept); no normal length or mask.
    fn new(
        level: u32,
        width: u32,
        height: u32,
        (alpha_coverage, alpha_scale): (Option<f32>, Option<f32>),
    ) -> Self {
        MipLevelStats {
            level,
            width,
            height,
            alpha_coverage,
            alpha_scale,
            mean_normal_length: None,
            mask_coverage: None,
        }
    }
}

/// A mip chain: `levels[0]` is the full-size image.
#[derive(Debug, Clone)]
pub struct MipChain {
    /// The levels, each in the input's colour space, largest first.
    pub levels: Vec<Image>,
    /// One entry per level.
    pub stats: Vec<MipLevelStats>,
}

/// Below this filtered alpha a texel counts as fully transparent and keeps the colour of the
/// level above instead of an ill-conditioned `colour / alpha`.
const TRANSPARENT: f32 = 1.0 / 65536.0;

/// How the working chain encodes the image.
#[derive(Clone, Copy)]
enum Layout {
    /// Colour (+ alpha): `colour` colour channels, alpha last when `alpha`.
    Color { srgb: bool, alpha: bool, weighted: bool },
    /// Normal vectors xyz (+ alpha data); `input_channels` 2, 3 or 4.
    Normal { input_channels: u32 },
}

/// A chart coverage mask lent to a mip chain: `inside[y * width + x]` is true for texels inside
/// a chart (an atlas bake's covered texels). The chain carries it down the levels.
#[derive(Debug, Clone, Copy)]
pub struct Coverage<'a> {
    /// Width in texels (the image's).
    pub width: u32,
    /// Height in texels (the image's).
    pub height: u32,
    /// One flag per texel, row-major.
    pub inside: &'a [bool],
}

impl Coverage<'_> {
    /// The flags of a mask image (from a file): inside where channel 0 is at least 0.5.
    pub fn threshold(image: &Image) -> Vec<bool> {
        let c = (image.channels as usize).max(1);
        image.data.chunks_exact(c).map(|t| t[0] >= 0.5).collect()
    }
}

/// Builds the mip chain of `image`. `coverage_mask` (same size as the image) turns on
/// per-level re-dilation of the texels outside the charts.
pub fn generate_mips(
    image: &Image,
    options: &MipOptions,
    coverage_mask: Option<Coverage>,
) -> Result<MipChain> {
    generate(Level0::Borrowed(image), options, coverage_mask)
}

/// [`generate_mips`] for a caller that no longer needs `image`: it becomes level 0 of the
/// chain as it is, which saves copying the largest level (same results).
pub fn generate_mips_owned(
    image: Image,
    options: &MipOptions,
    coverage_mask: Option<Coverage>,
) -> Result<MipChain> {
    generate(Level0::Owned(image), options, coverage_mask)
}

/// The input of a chain, lent or given.
enum Level0<'a> {
    Borrowed(&'a Image),
    Owned(Image),
}

impl Level0<'_> {
    fn get(&self) -> &Image {
        match self {
            Level0::Borrowed(i) => i,
            Level0::Owned(i) => i,
        }
    }

    /// The input as level 0 of the output (a copy only when it was lent).
    fn into_image(self) -> Image {
        match self {
            Level0::Borrowed(i) => parallel_copy(i),
            Level0::Owned(i) => i,
        }
    }
}

fn generate(input: Level0, options: &MipOptions, coverage_mask: Option<Coverage>) -> Result<MipChain> {
    let image = input.get();
    options.validate(image.channels, image.color_space)?;
    let (w0, h0, c_in) = (image.width, image.height, image.channels);
    if w0 == 0 || h0 == 0 || image.data.len() != w0 as usize * h0 as usize * c_in as usize {
        return Err(Error::Invalid(format!("image data does not match its size {w0}x{h0}x{c_in}")));
    }
    let mask0: Option<&[bool]> = match coverage_mask {
        None => None,
        Some(m) => {
            if m.width != w0 || m.height != h0 || m.inside.len() != w0 as usize * h0 as usize {
                return Err(Error::Invalid(format!(
                    "coverage mask is {}x{}, the image is {w0}x{h0}",
                    m.width, m.height
                )));
            }
            Some(m.inside)
        }
    };
    let layout = if options.normal_map {
        Layout::Normal { input_channels: c_in }
    } else {
        let alpha = image.has_alpha();
        Layout::Color {
            srgb: image.color_space == ColorSpace::Srgb,
            alpha,
            weighted: alpha && options.alpha == AlphaMode::Transparency,
        }
    };
    let count = level_count(w0, h0).min(options.levels.unwrap_or(u32::MAX));
    let threshold = options.alpha_coverage;

    // Without a coverage mask, level 1 reads level 0's working rows as it needs them instead of
    // a whole decoded copy of level 0 (the largest buffer of the chain).
    let stream = matches!(layout, Layout::Color { .. }) && mask0.is_none();
    let (mut work, wc) = if stream { (Vec::new(), c_in as usize) } else { to_working(image, layout) };
    let mut mask: Option<std::borrow::Cow<[bool]>> = mask0.map(std::borrow::Cow::Borrowed);
    let mut levels = Vec::with_capacity(count as usize);
    let mut stats = Vec::with_capacity(count as usize);

    // Level 0: the input itself (plus the length channel when asked).
    let target_coverage = threshold.map(|t| coverage::coverage(alpha_values(image), t));
    let (level0, len0) = match layout {
        Layout::Normal { .. } if options.normal_length => {
            (with_length_alpha(image), Some(mean_length(&work, wc)))
        }
        Layout::Normal { .. } => {
            let mean = mean_length(&work, wc);
            (input.into_image(), Some(mean))
        }
        // From here on a colour chain reads its input as `levels[0]`, which is the input unchanged.
        _ => (input.into_image(), None),
    };
    stats.push(MipLevelStats {
        mean_normal_length: len0,
        mask_coverage: mask.as_ref().map(|m| fraction(m)),
        ..MipLevelStats::new(0, w0, h0, (target_coverage, threshold.map(|_| 1.0)))
    });
    levels.push(level0);

    if let Some(m) = &mask {
        work = redilate(work, w0, h0, wc, m, dilation_radius(options.filter, w0, h0));
    }
    let (mut w, mut h) = (w0, h0);
    for level in 1..count {
        let (nw, nh) = level_size(w0, h0, level);
        let (horizontal, vertical) = options.taps((w, h), (nw, nh));
        let input = &levels[0].data;
        let decode_level0 = |r: usize, row: &mut [f32]| {
            let n = w0 as usize * wc;
            working_row(&input[r * n..(r + 1) * n], row, wc, layout);
        };
        let source = if level == 1 && stream {
            resample::Source::Rows(&decode_level0)
        } else {
            resample::Source::Image(&work)
        };
        let mut next = resample::downsample_from(source, w as usize, wc, &horizontal, &vertical);
        if let Some(m) = &mask {
            let next_mask = downsample_mask(m, w, h, nw, nh);
            // The next level's taps reach this far (in its texels) from an inside texel.
            next = redilate(next, nw, nh, wc, &next_mask, dilation_radius(options.filter, nw, nh));
            mask = Some(std::borrow::Cow::Owned(next_mask));
        }
        let (mut out, mean_len) = match layout {
            Layout::Normal { .. } => {
                let (img, mean) = normal_output(&next, nw, nh, wc, layout, options.normal_length);
                (img, Some(mean))
            }
            Layout::Color { srgb, alpha, weighted } => {
                let above = match level {
                    1 if stream => Above::Input(&levels[0].data),
                    1 => Above::Working(&work),
                    _ => Above::Output(&levels[level as usize - 1].data),
                };
                let img = color_output(&next, nw, nh, wc, srgb, alpha, weighted.then_some((above, w, h)));
                (img, None)
            }
        };
        let (cov, scale) = match threshold {
            Some(t) => {
                let c = out.channels as usize;
                let mut alphas: Vec<f32> = out.data.iter().skip(c - 1).step_by(c).copied().collect();
                let s =
                    coverage::preserve_coverage(&mut alphas, nw as usize, t, target_coverage.unwrap_or(0.0));
                out.data.iter_mut().skip(c - 1).step_by(c).zip(&alphas).for_each(|(o, &a)| *o = a);
                (Some(coverage::coverage(alpha_values(&out), t)), Some(s))
            }
            None => (None, None),
        };
        stats.push(MipLevelStats {
            mean_normal_length: mean_len,
            mask_coverage: mask.as_ref().map(|m| fraction(m)),
            ..MipLevelStats::new(level, nw, nh, (cov, scale))
        });
        levels.push(out);
        work = next;
        (w, h) = (nw, nh);
    }
    Ok(MipChain { levels, stats })
}

fn fraction(mask: &[bool]) -> f32 {
    mask.iter().filter(|&&b| b).count() as f32 / mask.len().max(1) as f32
}

/// The alpha channel of a 2- or 4-channel image (empty otherwise).
fn alpha_values(image: &Image) -> impl Iterator<Item = f32> + '_ {
    let c = image.channels as usize;
    let has = image.has_alpha();
    image.data.iter().skip(c - 1).step_by(c).copied().filter(move |_| has)
}

/// The input unchanged, copied by all threads (it is the largest level of the output).
fn parallel_copy(image: &Image) -> Image {
    let mut data = Vec::with_capacity(image.data.len());
    image.data.par_iter().copied().collect_into_vec(&mut data);
    Image {
        width: image.width,
        height: image.height,
        channels: image.channels,
        color_space: image.color_space,
        data,
    }
}

crate::simd::compile_twice! {
    /// One row of a colour level 0 in working form: linear light, colour times alpha when
    /// weighted.
    fn working_row(input: &[f32], out: &mut [f32], c: usize, layout: Layout) = working_row_body;
}

#[inline(always)]
fn working_row_body(input: &[f32], out: &mut [f32], c: usize, layout: Layout) {
    let Layout::Color { srgb, alpha, weighted } = layout else { unreachable!("working_row on a normal map") };
    let decoder = srgb::Decoder::new();
    if srgb && alpha && weighted && c == 4 {
        // The common case (8-bit sRGB RGBA): one exactness test per texel.
        for (o, t) in out.chunks_exact_mut(4).zip(input.chunks_exact(4)) {
            let a = t[3];
            let lin = decoder
                .decode3_codes([t[0], t[1], t[2]])
                .unwrap_or_else(|| [t[0], t[1], t[2]].map(|v| decoder.decode(v)));
            o.copy_from_slice(&[lin[0] * a, lin[1] * a, lin[2] * a, a]);
        }
        return;
    }
    let colour = if alpha { c - 1 } else { c };
    for (o, t) in out.chunks_exact_mut(c).zip(input.chunks_exact(c)) {
        let a = if alpha { t[c - 1] } else { 1.0 };
        for (o, &v) in o[..colour].iter_mut().zip(&t[..colour]) {
            let v = if srgb { decoder.decode(v) } else { v };
            *o = if weighted { v * a } else { v };
        }
        if alpha {
            o[c - 1] = a;
        }
    }
}

/// Level 0 in working form; returns the data and its channel count.
fn to_working(image: &Image, layout: Layout) -> (Vec<f32>, usize) {
    let c = image.channels as usize;
    let texels = image.data.par_chunks(c);
    match layout {
        Layout::Color { .. } => {
            let row = image.width as usize * c;
            let mut out = vec![0f32; image.data.len()];
            out.par_chunks_mut(row)
                .zip(image.data.par_chunks(row))
                .for_each(|(o, i)| working_row(i, o, c, layout));
            (out, c)
        }
        Layout::Normal { input_channels } => {
            let wc = if input_channels == 4 { 4 } else { 3 };
            let mut out = vec![0f32; image.data.len() / c * wc];
            out.par_chunks_mut(wc).zip(texels).for_each(|(o, t)| {
                let x = 2.0 * t[0] - 1.0;
                let y = 2.0 * t[1] - 1.0;
                let z =
                    if input_channels == 2 { crate::metrics::reconstruct_z(x, y) } else { 2.0 * t[2] - 1.0 };
                let len = (x * x + y * y + z * z).sqrt();
                // Unit vectors in, so coarser lengths measure only the spread of directions.
                let inv = if len > 1e-12 { 1.0 / len } else { 0.0 };
                o[0] = x * inv;
                o[1] = y * inv;
                o[2] = z * inv;
                if wc == 4 {
                    o[3] = t[3];
                }
            });
            (out, wc)
        }
    }
}

fn mean_length(work: &[f32], wc: usize) -> f32 {
    let sum: f64 =
        work.chunks_exact(wc).map(|t| ((t[0] * t[0] + t[1] * t[1] + t[2] * t[2]) as f64).sqrt()).sum();
    (sum / (work.len() / wc).max(1) as f64) as f32
}

/// Where a fully transparent texel takes its colour from: the nearest texel of the level above,
/// read from that level's output colour (levels ≥ 1, already encoded), or from level 0's
/// premultiplied working texels or its input texels (straight colour recomputed exactly as the
/// working form defines it; 0 when that texel is transparent too).
#[derive(Clone, Copy)]
enum Above<'a> {
    Output(&'a [f32]),
    Working(&'a [f32]),
    Input(&'a [f32]),
}

/// An output colour level from its working level (premultiplied when `weighted` is given):
/// colour divided by alpha (texels whose filtered alpha is ~0 take the colour of the nearest
/// texel of the level above, `pw × ph`, see [`Above`]), sRGB-encoded when `srgb`.
fn color_output(
    work: &[f32],
    w: u32,
    h: u32,
    wc: usize,
    srgb: bool,
    alpha: bool,
    weighted: Option<(Above, u32, u32)>,
) -> Image {
    let colour = if alpha { wc - 1 } else { wc };
    let wu = w as usize;
    let encoder = srgb::Encoder::new();
    let decoder = srgb::Decoder::new();
    let encode = |v: f32| if srgb { encoder.encode(v) } else { v.max(0.0) };
    let data = resample::par_rows(h as usize, wu * wc, |y, out| {
        for (x, (o, t)) in
            out.chunks_exact_mut(wc).zip(work[y * wu * wc..(y + 1) * wu * wc].chunks_exact(wc)).enumerate()
        {
            match weighted {
                Some((above, pw, ph)) if t[colour] <= TRANSPARENT => {
                    // Nearest texel of the level above: the one containing this texel's centre.
                    // (x + 0.5)·pw / w, exactly, in integers.
                    let near = |x: usize, n: u32, pn: u32| {
                        (((2 * x as u64 + 1) * pn as u64 / (2 * n as u64)) as usize).min(pn as usize - 1)
                    };
                    let u = (near(y, h, ph) * pw as usize + near(x, w, pw)) * wc;
                    match above {
                        Above::Output(p) => o[..colour].copy_from_slice(&p[u..u + colour]),
                        Above::Working(p) => {
                            let pa = p[u + colour];
                            for (o, &v) in o[..colour].iter_mut().zip(&p[u..u + colour]) {
                                *o = encode(if pa > TRANSPARENT { v / pa } else { 0.0 });
                            }
                        }
                        Above::Input(p) => {
                            let pa = p[u + colour];
                            for (o, &v) in o[..colour].iter_mut().zip(&p[u..u + colour]) {
                                let v = if srgb { decoder.decode(v) } else { v };
                                *o = encode(if pa > TRANSPARENT { v * pa / pa } else { 0.0 });
                            }
                        }
                    }
                }
                Some(_) => {
                    let a = t[colour];
                    for (o, &v) in o[..colour].iter_mut().zip(&t[..colour]) {
                        *o = encode(v / a);
                    }
                }
                None => {
                    for (o, &v) in o[..colour].iter_mut().zip(&t[..colour]) {
                        *o = encode(v);
                    }
                }
            }
            if alpha {
                o[colour] = t[colour].clamp(0.0, 1.0);
            }
        }
    });
    Image {
        width: w,
        height: h,
        channels: wc as u32,
        color_space: if srgb { ColorSpace::Srgb } else { ColorSpace::Linear },
        data,
    }
}

/// An output normal-map level from working vectors: renormalised and re-encoded to `[0,1]`.
/// Returns the image and the mean pre-normalisation length.
fn normal_output(
    work: &[f32],
    w: u32,
    h: u32,
    wc: usize,
    layout: Layout,
    store_length: bool,
) -> (Image, f32) {
    let Layout::Normal { input_channels } = layout else { unreachable!("normal_output on a colour layout") };
    let oc = if store_length { 4 } else { input_channels as usize };
    let n = w as usize * h as usize;
    let mut data = vec![0f32; n * oc];
    let lengths: Vec<f32> = data
        .par_chunks_mut(oc)
        .zip(work.par_chunks(wc))
        .map(|(o, t)| {
            let len = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
            let (x, y, z) = if len > 1e-12 { (t[0] / len, t[1] / len, t[2] / len) } else { (0.0, 0.0, 1.0) };
            o[0] = 0.5 * x + 0.5;
            o[1] = 0.5 * y + 0.5;
            if oc >= 3 {
                o[2] = 0.5 * z + 0.5;
            }
            if store_length {
                o[3] = len.min(1.0);
            } else if oc == 4 {
                o[3] = t[3];
            }
            len
        })
        .collect();
    let mean = (lengths.iter().map(|&l| l as f64).sum::<f64>() / n.max(1) as f64) as f32;
    (Image { width: w, height: h, channels: oc as u32, color_space: ColorSpace::Linear, data }, mean)
}

/// How far outside the charts a level must be filled: the reach of the next level's filter taps
/// (support × the largest axis ratio, at most 3 for a 3 → 1 axis) plus the footprint itself.
fn dilation_radius(filter: MipFilter, w: u32, h: u32) -> u32 {
    let ratio = |n: u32| if n > 1 { n as f64 / (n / 2) as f64 } else { 1.0 };
    (filter.support() * ratio(w).max(ratio(h))).ceil() as u32 + 2
}

/// Fills the working texels outside `inside` from the nearest chart texel, up to `radius` away.
fn redilate(data: Vec<f32>, w: u32, h: u32, wc: usize, inside: &[bool], radius: u32) -> Vec<f32> {
    let mut img = Image { width: w, height: h, channels: wc as u32, color_space: ColorSpace::Linear, data };
    let mut covered = inside.to_vec();
    crate::dilate::dilate(&mut img, &mut covered, radius);
    img.data
}

/// Level 0 of a normal map with the length of each stored vector in alpha (added for 3 channels).
fn with_length_alpha(image: &Image) -> Image {
    let c = image.channels as usize;
    let mut data = Vec::with_capacity(image.data.len() / c * 4);
    for t in image.data.chunks_exact(c) {
        let (x, y, z) = (2.0 * t[0] - 1.0, 2.0 * t[1] - 1.0, 2.0 * t[2] - 1.0);
        data.extend_from_slice(&[t[0], t[1], t[2], (x * x + y * y + z * z).sqrt().min(1.0)]);
    }
    Image { width: image.width, height: image.height, channels: 4, color_space: image.color_space, data }
}

/// The mask of the next level: a texel is inside when any texel of its box footprint was.
fn downsample_mask(mask: &[bool], w: u32, h: u32, nw: u32, nh: u32) -> Vec<bool> {
    let hx = AxisTaps::new(w, nw, MipFilter::Box, WrapMode::Clamp);
    let hy = AxisTaps::new(h, nh, MipFilter::Box, WrapMode::Clamp);
    let mut out = vec![false; nw as usize * nh as usize];
    out.par_chunks_mut(nw as usize).enumerate().for_each(|(y, row)| {
        let (ys, _) = hy.taps(y);
        for (x, o) in row.iter_mut().enumerate() {
            let (xs, _) = hx.taps(x);
            *o = ys.iter().any(|&sy| xs.iter().any(|&sx| mask[sy as usize * w as usize + sx as usize]));
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn owned_and_borrowed_inputs_give_the_same_chain() {
        for (channels, space) in [(4u32, ColorSpace::Srgb), (3, ColorSpace::Linear), (2, ColorSpace::Srgb)] {
            let (w, h) = (37u32, 20u32);
            let data = (0..w * h * channels).map(|i| ((i * 37) % 256) as f32 / 255.0).collect();
            let image = Image { width: w, height: h, channels, color_space: space, data };
            let options = MipOptions { filter: MipFilter::Lanczos, ..MipOptions::default() };
            let a = generate_mips(&image, &options, None).unwrap();
            let b = generate_mips_owned(image.clone(), &options, None).unwrap();
            assert_eq!(a.levels.len(), b.levels.len());
            for (la, lb) in a.levels.iter().zip(&b.levels) {
                assert!(la.data.iter().zip(&lb.data).all(|(x, y)| x.to_bits() == y.to_bits()));
            }
            assert!(a.levels[0].data == image.data, "level 0 is the input");
        }
    }
}
