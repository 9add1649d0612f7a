//! Block compression: BC1, BC3, BC4, BC5, BC6H and BC7 encoders and decoders.
//!
//! Each format has its own module (`bc1`, `bc3`, `bc4`, `bc5`, `bc6h`, `bc7`); the endpoint and palette
//! arithmetic shared by BC1/BC3/BC4/BC5 lives in [`palette`]. Blocks are 4×4 texels; a level
//! of `w × h` holds `ceil(w/4) × ceil(h/4)` blocks in row-major order, and partial blocks at
//! the right and bottom edges are padded by edge replication before encoding (the padding is
//! never shown by a decoder, which crops to `w × h`).
//!
//! BC6H holds half floats: [`bc6h`] encodes float levels and decodes to half bits, and
//! [`compress_bc6h`] makes a texture of float levels. The other decoders output RGBA8.
//! BC1/BC3/BC4/BC5 interpolants are computed as 8-bit decoders do it
//! (texture2ddecoder, AssetStudio, Pillow: bit-replicated endpoints, interpolants rounded
//! down), so `kiln decode` matches those bit for bit; BC7 decoding is integer-exact by the
//! specification. Encoders minimise the squared error of the *exact* float decode of the
//! D3D10 specification (see [`palette`]), which is decoder-neutral.

// Channel- and texel-indexed arithmetic reads closer to the specifications with explicit indices.
#![allow(clippy::needless_range_loop)]

pub mod bc1;
pub mod bc3;
pub mod bc4;
pub mod bc5;
pub mod bc6h;
pub mod bc7;
pub mod palette;

use crate::error::{Error, Result};
use crate::image::{ColorSpace, Image, Image8};
use crate::texture::{Texture, TextureFormat};
use rayon::prelude::*;

/// Decodes one level of block-compressed data to RGBA8 (`w * h * 4` bytes, rows top first).
/// BC4 puts its value in R (G = B = 0, A = 255) and BC5 in R, G (B = 0, A = 255), as
/// texture2ddecoder and D3D do.
pub fn decode(format: TextureFormat, data: &[u8], width: u32, height: u32) -> Result<Vec<u8>> {
    let decode_block: fn(&[u8]) -> [[u8; 4]; 16] = match format {
        TextureFormat::Bc1 => bc1::decode_block,
        TextureFormat::Bc3 => bc3::decode_block,
        TextureFormat::Bc4 => bc4::decode_block,
        TextureFormat::Bc5 => bc5::decode_block,
        TextureFormat::Bc7 => bc7::decode_block,
        TextureFormat::Bc6h | TextureFormat::Bc6hSf16 => {
            return Err(Error::Invalid(format!(
                "{format} decodes to half floats, not RGBA8 (bc6h::decode_level, Texture::level_image)"
            )))
        }
        other => return Err(Error::Invalid(format!("{other} is not a block-compressed format"))),
    };
    let need = format.level_bytes(width, height);
    if data.len() != need {
        return Err(Error::Invalid(format!(
            "{format} level {width}x{height} needs {need} bytes, got {}",
            data.len()
        )));
    }
    let bw = width.div_ceil(4) as usize;
    let unit = format.unit_bytes();
    let (w, h) = (width as usize, height as usize);
    let mut out = vec![0u8; w * h * 4];
    out.par_chunks_mut(w * 4 * 4).enumerate().for_each(|(by, rows)| {
        let rows_here = rows.len() / (w * 4);
        for bx in 0..bw {
            let off = (by * bw + bx) * unit;
            let texels = decode_block(&data[off..off + unit]);
            for y in 0..rows_here {
                for x in 0..4.min(w - bx * 4) {
                    let o = (y * w + bx * 4 + x) * 4;
                    rows[o..o + 4].copy_from_slice(&texels[y * 4 + x]);
                }
            }
        }
    });
    let _ = h;
    Ok(out)
}

/// Encoder effort. Every level is deterministic; higher levels search more candidates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum Quality {
    /// Principal-axis endpoints with one refit: for previews and iteration.
    Fast,
    /// A few refits and a short endpoint search: the default.
    #[default]
    Normal,
    /// Exhaustive or cluster searches: for shipping builds.
    Best,
}

impl Quality {
    /// Parses `fast`, `normal` or `best`.
    pub fn from_name(name: &str) -> Option<Quality> {
        match name.to_ascii_lowercase().as_str() {
            "fast" => Some(Quality::Fast),
            "normal" => Some(Quality::Normal),
            "best" => Some(Quality::Best),
            _ => None,
        }
    }

    /// `fast`, `normal` or `best`.
    pub fn name(self) -> &'static str {
        match self {
            Quality::Fast => "fast",
            Quality::Normal => "normal",
            Quality::Best => "best",
        }
    }
}

/// Encoder settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EncodeOptions {
    /// Search effort.
    pub quality: Quality,
    /// BC1 only: texels with alpha (0–255) below this become transparent (3-colour blocks,
    /// index 3). `None`: BC1 is opaque and alpha is ignored.
    pub alpha_cutoff: Option<u8>,
}

impl Default for EncodeOptions {
    fn default() -> Self {
        EncodeOptions { quality: Quality::Normal, alpha_cutoff: None }
    }
}

/// Block row `by` of an RGBA8 level of `w × h` texels (rows top first), as the row encoders
/// read it: texels past the right and bottom edges replicate the last column and row.
#[derive(Debug, Clone, Copy)]
pub struct LevelRow<'a> {
    /// The level's texels, 4 bytes each.
    pub rgba: &'a [u8],
    /// Width in texels.
    pub w: usize,
    /// Height in texels.
    pub h: usize,
    /// The block row (texel rows `4·by ..= 4·by + 3`).
    pub by: usize,
}

impl<'a> LevelRow<'a> {
    /// Block row `by` of `rgba`; panics unless `rgba` holds `w × h` texels and the row is inside.
    pub fn new(rgba: &'a [u8], w: usize, h: usize, by: usize) -> Self {
        assert!(rgba.len() == w * h * 4 && by * 4 < h, "block row {by} of a {w}x{h} RGBA8 level");
        LevelRow { rgba, w, h, by }
    }

    /// Blocks in the row.
    pub fn blocks(&self) -> usize {
        self.w.div_ceil(4)
    }
}

/// Where a row encoder writes: block `bx`'s 8 bytes at `out[bx * stride + offset..][..8]`
/// (BC1 and BC4: stride 8, offset 0; BC3 and BC5 interleave two halves at stride 16).
#[derive(Debug)]
pub struct BlockSlots<'a> {
    /// The row's output bytes.
    pub out: &'a mut [u8],
    /// Bytes from one block to the next.
    pub stride: usize,
    /// Where in its `stride` bytes a block's 8 bytes start.
    pub offset: usize,
}

impl<'a> BlockSlots<'a> {
    /// Slots for `blocks` blocks; panics unless `out` holds them and 8 bytes fit at `offset`.
    pub fn new(out: &'a mut [u8], stride: usize, offset: usize, blocks: usize) -> Self {
        assert!(offset + 8 <= stride && out.len() >= blocks * stride, "{blocks} blocks of {stride} bytes");
        BlockSlots { out, stride, offset }
    }
}

/// Adds d·dᵀ to the upper triangle `cov` (xx xy xz yy yz zz) of a 3×3 covariance sum.
#[inline(always)]
pub(crate) fn add_outer_product(cov: &mut [f32; 6], d: [f32; 3]) {
    cov[0] += d[0] * d[0];
    cov[1] += d[0] * d[1];
    cov[2] += d[0] * d[2];
    cov[3] += d[1] * d[1];
    cov[4] += d[1] * d[2];
    cov[5] += d[2] * d[2];
}

/// The 16 texels of block (bx, by) of an RGBA8 level, edges replicated past the border.
#[inline]
fn gather(rgba: &[u8], width: usize, height: usize, bx: usize, by: usize) -> [[u8; 4]; 16] {
    std::array::from_fn(|t| {
        let x = (bx * 4 + t % 4).min(width - 1);
        let y = (by * 4 + t / 4).min(height - 1);
        let o = (y * width + x) * 4;
        [rgba[o], rgba[o + 1], rgba[o + 2], rgba[o + 3]]
    })
}

/// Encodes one level given as RGBA8 (`width * height * 4` bytes, rows top first) into
/// `format`'s blocks. BC4 reads R, BC5 R and G, BC1 RGB (and A with a cutoff), BC3/BC7 RGBA;
/// BC6H takes the codes as linear values `code / 255` (float levels: [`bc6h::encode_level`]).
/// Block rows are encoded in parallel (rayon); the output does not depend on the thread count.
pub fn encode(
    format: TextureFormat,
    rgba: &[u8],
    width: u32,
    height: u32,
    opts: EncodeOptions,
) -> Result<Vec<u8>> {
    let (w, h) = (width as usize, height as usize);
    if w == 0 || h == 0 || rgba.len() != w * h * 4 {
        return Err(Error::Invalid(format!(
            "encode: {width}x{height} RGBA8 needs {} bytes, got {}",
            w * h * 4,
            rgba.len()
        )));
    }
    if !format.is_block_compressed() {
        return Err(Error::Invalid(format!("{format} is not a block-compressed format")));
    }
    if format.is_bc6h() {
        let values: Vec<f32> = rgba.iter().map(|&b| b as f32 / 255.0).collect();
        let signed = format == TextureFormat::Bc6hSf16;
        return Ok(bc6h::encode_level(&values, 4, width, height, signed, opts.quality).0);
    }
    let unit = format.unit_bytes();
    let (bw, bh) = (w.div_ceil(4), h.div_ceil(4));
    let mut out = vec![0u8; bw * bh * unit];
    let q = opts.quality;
    out.par_chunks_mut(bw * unit).enumerate().for_each(|(by, row)| {
        if let Some(fit) = bc4::row_fit(format, q) {
            // BC4/BC5 fast and normal: a block row per call, read straight from the level.
            for c in 0..unit / 8 {
                let slots = BlockSlots::new(&mut *row, unit, 8 * c, bw);
                bc4::rows::encode_row(LevelRow::new(rgba, w, h, by), c, fit, slots);
            }
            return;
        }
        match format {
            TextureFormat::Bc1 => return bc1::encode_row(rgba, w, h, by, q, opts.alpha_cutoff, row),
            TextureFormat::Bc3 => return bc3::encode_row(rgba, w, h, by, q, row),
            _ => {}
        }
        for bx in 0..bw {
            let px = gather(rgba, w, h, bx, by);
            let dst = &mut row[bx * unit..(bx + 1) * unit];
            match format {
                TextureFormat::Bc1 => dst.copy_from_slice(&bc1::encode_block(&px, q, opts.alpha_cutoff)),
                TextureFormat::Bc3 => dst.copy_from_slice(&bc3::encode_block(&px, q)),
                TextureFormat::Bc4 => dst.copy_from_slice(&bc4::encode_block(&px, q)),
                TextureFormat::Bc5 => dst.copy_from_slice(&bc5::encode_block(&px, q)),
                _ => dst.copy_from_slice(&bc7::encode_block(&px, q)),
            }
        }
    });
    let _ = bh;
    Ok(out)
}

/// An image as RGBA8: values clamped to [0, 1] and rounded; gray → R = G = B, missing alpha
/// is 255. NaN or infinite values are an error naming the texel.
pub fn rgba8_from_image(img: &Image) -> Result<Vec<u8>> {
    let c = img.channels as usize;
    if !(1..=4).contains(&c) || img.data.len() != img.width as usize * img.height as usize * c {
        return Err(Error::Invalid(format!("image has {c} channels or a wrong data length")));
    }
    if let Some(k) = img.data.iter().position(|v| !v.is_finite()) {
        let t = k / c;
        return Err(Error::Invalid(format!(
            "non-finite value (NaN or infinity) at texel ({}, {}) channel {}",
            t % img.width as usize,
            t / img.width as usize,
            k % c
        )));
    }
    let q = |v: f32| crate::io::image::quantize(v, 255.0) as u8;
    let mut out = Vec::with_capacity(img.data.len() / c * 4);
    for p in img.data.chunks_exact(c) {
        let px = match c {
            1 => [q(p[0]), q(p[0]), q(p[0]), 255],
            2 => [q(p[0]), q(p[0]), q(p[0]), q(p[1])],
            3 => [q(p[0]), q(p[1]), q(p[2]), 255],
            _ => [q(p[0]), q(p[1]), q(p[2]), q(p[3])],
        };
        out.extend_from_slice(&px);
    }
    Ok(out)
}

/// [`rgba8_from_image`] of an 8-bit image (the same bytes as from its float image): gray → R, G,
/// B; gray+alpha → gray, A; missing alpha 255.
pub fn rgba8_from_image8(img: &Image8) -> Vec<u8> {
    let c = (img.channels as usize).max(1);
    let mut out = Vec::with_capacity(img.data.len() / c * 4);
    for p in img.data.chunks_exact(c) {
        out.extend_from_slice(&match c {
            1 => [p[0], p[0], p[0], 255],
            2 => [p[0], p[0], p[0], p[1]],
            3 => [p[0], p[1], p[2], 255],
            _ => [p[0], p[1], p[2], p[3]],
        });
    }
    out
}

/// Compresses image levels (level 0 first, each half the previous, as from `mip`) into a
/// texture. The texture is sRGB exactly when the images are and the format has an sRGB
/// variant; BC4/BC5 store the values as given. Errors are minimised in the images' own
/// encoding (sRGB-encoded values for sRGB images), which is what the PSNR of the stored
/// texture measures.
pub fn compress(images: &[Image], format: TextureFormat, opts: EncodeOptions) -> Result<Texture> {
    if format.is_bc6h() {
        return compress_bc6h(images, format, opts.quality).map(|(tex, _)| tex);
    }
    let dims: Vec<_> = images.iter().map(|i| (i.width, i.height)).collect();
    let first = images.first().ok_or_else(|| Error::Invalid("no image levels to compress".into()))?;
    compress_levels(
        &dims,
        first.color_space,
        format,
        |i| rgba8_from_image(&images[i]).map_err(|e| Error::Invalid(format!("level {i}: {e}"))),
        opts,
    )
}

/// Compresses float image levels (level 0 first, each half the previous) into a BC6H texture,
/// unsigned or signed as `format` says. Values are linear light (sRGB images are decoded to
/// linear first); what the format cannot hold is replaced ([`bc6h::encode_level`]) and counted
/// over all levels in the second result.
pub fn compress_bc6h(
    images: &[Image],
    format: TextureFormat,
    quality: Quality,
) -> Result<(Texture, bc6h::Sanitized)> {
    if !format.is_bc6h() {
        return Err(Error::Invalid(format!("compress_bc6h: {format} is not BC6H")));
    }
    let first = images.first().ok_or_else(|| Error::Invalid("no image levels to compress".into()))?;
    let signed = format == TextureFormat::Bc6hSf16;
    let (w0, h0) = (first.width, first.height);
    let mut levels = Vec::with_capacity(images.len());
    let mut counts = bc6h::Sanitized::default();
    for (i, img) in images.iter().enumerate() {
        let (w, h) = crate::texture::level_dims(w0, h0, i);
        let c = img.channels as usize;
        if (img.width, img.height) != (w, h) {
            return Err(Error::Invalid(format!(
                "level {i} is {}x{}, expected {w}x{h}",
                img.width, img.height
            )));
        }
        if !(1..=4).contains(&c) || img.data.len() != w as usize * h as usize * c {
            return Err(Error::Invalid(format!("level {i} has {c} channels or a wrong data length")));
        }
        // Linear light; gray + alpha gives its gray (BC6H has no alpha).
        let colour = if img.has_alpha() { c - 1 } else { c };
        let to_linear =
            |v: f32| if img.color_space == ColorSpace::Srgb { crate::image::srgb_to_linear(v) } else { v };
        let (data, c) = if c == 2 {
            (img.data.chunks_exact(2).map(|p| to_linear(p[0])).collect::<Vec<f32>>(), 1)
        } else {
            let data = img
                .data
                .chunks_exact(c)
                .flat_map(|p| (0..c).map(move |k| if k < colour { to_linear(p[k]) } else { p[k] }))
                .collect();
            (data, c)
        };
        let (blocks, n) = bc6h::encode_level(&data, c, w, h, signed, quality);
        counts = counts + n;
        levels.push(blocks);
    }
    let tex = Texture { format, srgb: false, width: w0, height: h0, levels };
    tex.validate().map_err(Error::Invalid)?;
    Ok((tex, counts))
}

/// [`compress`] of 8-bit levels (as from `mip::generate_mips8`): the same texture as from their
/// float images, without the float copies.
pub fn compress8(images: &[Image8], format: TextureFormat, opts: EncodeOptions) -> Result<Texture> {
    let dims: Vec<_> = images.iter().map(|i| (i.width, i.height)).collect();
    let first = images.first().ok_or_else(|| Error::Invalid("no image levels to compress".into()))?;
    compress_levels(&dims, first.color_space, format, |i| Ok(rgba8_from_image8(&images[i])), opts)
}

/// Encodes levels of sizes `dims` (level 0 first, each checked to be half the previous), level
/// `i` given as RGBA8 by `rgba(i)`.
fn compress_levels(
    dims: &[(u32, u32)],
    space: ColorSpace,
    format: TextureFormat,
    rgba: impl Fn(usize) -> Result<Vec<u8>>,
    opts: EncodeOptions,
) -> Result<Texture> {
    let (w0, h0) = dims[0];
    let mut levels = Vec::with_capacity(dims.len());
    for (i, &(iw, ih)) in dims.iter().enumerate() {
        let (w, h) = crate::texture::level_dims(w0, h0, i);
        if (iw, ih) != (w, h) {
            return Err(Error::Invalid(format!("level {i} is {iw}x{ih}, expected {w}x{h}")));
        }
        levels.push(encode(format, &rgba(i)?, w, h, opts)?);
    }
    let srgb = space == ColorSpace::Srgb && format.has_srgb();
    let tex = Texture { format, srgb, width: w0, height: h0, levels };
    tex.validate().map_err(Error::Invalid)?;
    Ok(tex)
}
