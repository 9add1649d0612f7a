//! GPU textures as stored in DDS and KTX2 files: a pixel format, the size of level 0 and the raw
//! bytes of every mip level, largest first.
//!
//! Block-compressed levels (BC1/3/4/5/6H/7) hold `ceil(w/4) * ceil(h/4)` blocks in row-major block
//! order; a partial block at the right or bottom edge is stored whole (the 4×4 block rule), so a
//! 1×1 BC1 level still takes 8 bytes. Uncompressed levels hold `w * h` texels, rows tightly
//! packed, channels in R, G, B, A order (`Rgba16F`: little-endian half floats, `Rgba32F`:
//! little-endian `f32`).
//!
//! Level `i` is `max(1, w >> i) × max(1, h >> i)` as in Direct3D, Vulkan and KTX2.
//! [`Texture::from_images`] turns float [`Image`] levels (e.g. a chain from `mip`) into an
//! uncompressed texture; [`Texture::read`] / [`Texture::write`] pick the container by magic
//! bytes / extension.

use crate::error::{Error, Result};
use crate::image::{linear_to_srgb, srgb_to_linear, ColorSpace, Image, Image8};
use std::path::Path;

/// Pixel formats kiln reads and writes in DDS and KTX2 files. Serialised (and parsed) by
/// [`TextureFormat::name`]: `bc1`, …, `rgba32f`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "cli", value(rename_all = "lower"))]
pub enum TextureFormat {
    /// BC1 (DXT1): RGB 5:6:5 endpoints, 2-bit indices; 1-bit (punch-through) alpha. 8 bytes/block.
    Bc1,
    /// BC3 (DXT5): BC1 colour plus a BC4-style alpha block. 16 bytes/block.
    Bc3,
    /// BC4 (ATI1): one channel, 8-bit endpoints, 3-bit indices. 8 bytes/block.
    Bc4,
    /// BC5 (ATI2): two BC4 channels (R, G). 16 bytes/block.
    Bc5,
    /// BC6H unsigned (`UF16`): HDR RGB half floats ≥ 0, fourteen modes. 16 bytes/block.
    Bc6h,
    /// BC6H signed (`SF16`): HDR RGB half floats of either sign. 16 bytes/block.
    #[serde(rename = "bc6h_sf16")]
    #[cfg_attr(feature = "cli", value(name = "bc6h_sf16"))]
    Bc6hSf16,
    /// BC7: RGBA, eight modes with partitions. 16 bytes/block.
    Bc7,
    /// One 8-bit channel per texel.
    R8,
    /// Two 8-bit channels per texel.
    Rg8,
    /// Four 8-bit channels per texel.
    Rgba8,
    /// Four 16-bit float (half) channels per texel (linear).
    Rgba16F,
    /// Four 32-bit float channels per texel (linear).
    Rgba32F,
}

impl TextureFormat {
    /// Every format, for iteration in tests and help texts.
    pub const ALL: [TextureFormat; 12] = [
        TextureFormat::Bc1,
        TextureFormat::Bc3,
        TextureFormat::Bc4,
        TextureFormat::Bc5,
        TextureFormat::Bc6h,
        TextureFormat::Bc6hSf16,
        TextureFormat::Bc7,
        TextureFormat::R8,
        TextureFormat::Rg8,
        TextureFormat::Rgba8,
        TextureFormat::Rgba16F,
        TextureFormat::Rgba32F,
    ];

    /// Whether the format stores 4×4 blocks.
    pub fn is_block_compressed(self) -> bool {
        matches!(
            self,
            TextureFormat::Bc1
                | TextureFormat::Bc3
                | TextureFormat::Bc4
                | TextureFormat::Bc5
                | TextureFormat::Bc6h
                | TextureFormat::Bc6hSf16
                | TextureFormat::Bc7
        )
    }

    /// Whether the format is BC6H (unsigned or signed), whose blocks hold half floats.
    pub fn is_bc6h(self) -> bool {
        matches!(self, TextureFormat::Bc6h | TextureFormat::Bc6hSf16)
    }

    /// Whether texels are floating point (BC6H, `Rgba16F`, `Rgba32F`): linear, unbounded.
    pub fn is_float(self) -> bool {
        self.is_bc6h() || matches!(self, TextureFormat::Rgba16F | TextureFormat::Rgba32F)
    }

    /// Bytes per 4×4 block (block-compressed formats) or per texel (uncompressed).
    pub fn unit_bytes(self) -> usize {
        match self {
            TextureFormat::Bc1 | TextureFormat::Bc4 => 8,
            TextureFormat::Bc3
            | TextureFormat::Bc5
            | TextureFormat::Bc6h
            | TextureFormat::Bc6hSf16
            | TextureFormat::Bc7 => 16,
            TextureFormat::R8 => 1,
            TextureFormat::Rg8 => 2,
            TextureFormat::Rgba8 => 4,
            TextureFormat::Rgba16F => 8,
            TextureFormat::Rgba32F => 16,
        }
    }

    /// Channels the format carries (BC1/BC3/BC7 count as RGBA, BC6H as RGB).
    pub fn channels(self) -> u32 {
        match self {
            TextureFormat::Bc4 | TextureFormat::R8 => 1,
            TextureFormat::Bc5 | TextureFormat::Rg8 => 2,
            TextureFormat::Bc6h | TextureFormat::Bc6hSf16 => 3,
            _ => 4,
        }
    }

    /// Whether an sRGB variant of the format exists in Vulkan (KTX2). DDS (DXGI) lacks sRGB
    /// `R8`/`Rg8`; [`crate::io::dds`] refuses those.
    pub fn has_srgb(self) -> bool {
        !matches!(self, TextureFormat::Bc4 | TextureFormat::Bc5) && !self.is_float()
    }

    /// Bytes of one `width × height` level.
    pub fn level_bytes(self, width: u32, height: u32) -> usize {
        if self.is_block_compressed() {
            width.div_ceil(4) as usize * height.div_ceil(4) as usize * self.unit_bytes()
        } else {
            width as usize * height as usize * self.unit_bytes()
        }
    }

    /// Lower-case name as used on the command line (`bc1`, …, `bc6h`, `bc6h_sf16`, …, `rgba32f`).
    pub fn name(self) -> &'static str {
        match self {
            TextureFormat::Bc1 => "bc1",
            TextureFormat::Bc3 => "bc3",
            TextureFormat::Bc4 => "bc4",
            TextureFormat::Bc5 => "bc5",
            TextureFormat::Bc6h => "bc6h",
            TextureFormat::Bc6hSf16 => "bc6h_sf16",
            TextureFormat::Bc7 => "bc7",
            TextureFormat::R8 => "r8",
            TextureFormat::Rg8 => "rg8",
            TextureFormat::Rgba8 => "rgba8",
            TextureFormat::Rgba16F => "rgba16f",
            TextureFormat::Rgba32F => "rgba32f",
        }
    }

    /// Parses [`TextureFormat::name`].
    pub fn from_name(name: &str) -> Option<TextureFormat> {
        TextureFormat::ALL.into_iter().find(|f| f.name().eq_ignore_ascii_case(name))
    }
}

impl std::fmt::Display for TextureFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Size of mip level `level` of a `width × height` texture: `max(1, w >> level)` etc.
pub fn level_dims(width: u32, height: u32, level: usize) -> (u32, u32) {
    let s = level.min(31) as u32;
    ((width >> s).max(1), (height >> s).max(1))
}

/// Checks that image `i` of a level list is level `i` of the chain `first` starts (its size and
/// colour space); returns that level's size.
fn chain_level(
    i: usize,
    (w0, h0, cs0): (u32, u32, ColorSpace),
    (w, h, cs): (u32, u32, ColorSpace),
) -> Result<(u32, u32)> {
    let (lw, lh) = level_dims(w0, h0, i);
    if (w, h) != (lw, lh) {
        return Err(Error::Invalid(format!("image level {i} is {w}x{h}, a {w0}x{h0} chain needs {lw}x{lh}")));
    }
    if cs != cs0 {
        return Err(Error::Invalid(format!("image level {i} has another colour space than level 0")));
    }
    Ok((lw, lh))
}

/// Number of levels of a full mip chain down to 1×1.
pub fn full_chain_len(width: u32, height: u32) -> usize {
    (32 - width.max(height).max(1).leading_zeros()) as usize
}

/// Largest texture kiln reads or writes, in texels of level 0 (as for images).
pub const MAX_TEXELS: u64 = crate::io::image::MAX_TEXELS;

/// A 2D texture with its mip levels, as stored in a DDS or KTX2 file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Texture {
    /// Pixel format of every level.
    pub format: TextureFormat,
    /// Whether colour channels are sRGB-encoded (`*_SRGB` formats); alpha is always linear.
    pub srgb: bool,
    /// Width of level 0 in texels.
    pub width: u32,
    /// Height of level 0 in texels.
    pub height: u32,
    /// The bytes of each level, level 0 (largest) first.
    pub levels: Vec<Vec<u8>>,
}

impl Texture {
    /// A texture of `n` levels filled with a byte pattern that differs per level and per byte
    /// (`k * stride + level`), for the container round-trip tests.
    #[cfg(test)]
    pub(crate) fn patterned(
        format: TextureFormat,
        srgb: bool,
        w: u32,
        h: u32,
        n: usize,
        stride: usize,
    ) -> Self {
        let levels = (0..n)
            .map(|i| {
                let (lw, lh) = level_dims(w, h, i);
                (0..format.level_bytes(lw, lh)).map(|k| (k * stride + i) as u8).collect()
            })
            .collect();
        Texture { format, srgb, width: w, height: h, levels }
    }

    /// Size of level `i`.
    pub fn level_dims(&self, i: usize) -> (u32, u32) {
        level_dims(self.width, self.height, i)
    }

    /// Checks sizes, level count and per-level byte counts; the message says what is wrong.
    pub fn validate(&self) -> std::result::Result<(), String> {
        if self.width == 0 || self.height == 0 {
            return Err(format!("empty texture ({}x{})", self.width, self.height));
        }
        if self.width as u64 * self.height as u64 > MAX_TEXELS {
            return Err(format!(
                "texture {}x{} exceeds the {} texel limit",
                self.width, self.height, MAX_TEXELS
            ));
        }
        if self.srgb && !self.format.has_srgb() {
            return Err(format!("format {} has no sRGB variant", self.format));
        }
        let full = full_chain_len(self.width, self.height);
        if self.levels.is_empty() || self.levels.len() > full {
            return Err(format!(
                "{} mip levels for {}x{} (must be 1 to {full})",
                self.levels.len(),
                self.width,
                self.height
            ));
        }
        for (i, data) in self.levels.iter().enumerate() {
            let (w, h) = self.level_dims(i);
            let need = self.format.level_bytes(w, h);
            if data.len() != need {
                return Err(format!(
                    "level {i} ({w}x{h} {}) has {} bytes, needs {need}",
                    self.format,
                    data.len()
                ));
            }
        }
        Ok(())
    }

    /// An uncompressed texture (`R8`, `Rg8`, `Rgba8`, `Rgba16F` or `Rgba32F`) from float image levels,
    /// level 0 first, each half the size of the previous (rounded down, at least 1).
    ///
    /// Channels map as follows: gray → R (and G, B for `Rgba8`/`Rgba32F`), gray+alpha → gray, A;
    /// missing alpha is 1; `R8`/`Rg8` take the first one/two channels of the image. 8-bit
    /// formats round `v * 255` to nearest after clamping to [0,1] and are sRGB exactly when the
    /// images are; `Rgba16F`/`Rgba32F` store linear values (sRGB images are decoded to linear
    /// light), `Rgba16F` rounded to the nearest half and clamped to ±65504. NaN or infinite
    /// values are an error.
    pub fn from_images(images: &[Image], format: TextureFormat) -> Result<Texture> {
        if format.is_block_compressed() {
            return Err(Error::Invalid(format!(
                "Texture::from_images makes uncompressed textures; {format} needs the bc encoder"
            )));
        }
        let first = images.first().ok_or_else(|| Error::Invalid("no image levels given".into()))?;
        let srgb = first.color_space == ColorSpace::Srgb && !format.is_float();
        let mut levels = Vec::with_capacity(images.len());
        for (i, img) in images.iter().enumerate() {
            let (w, _) = chain_level(
                i,
                (first.width, first.height, first.color_space),
                (img.width, img.height, img.color_space),
            )?;
            if let Some(k) = img.data.iter().position(|v| !v.is_finite()) {
                let c = img.channels.max(1) as usize;
                let t = k / c;
                return Err(Error::Invalid(format!(
                    "image level {i} has a non-finite value at texel ({}, {})",
                    t % w as usize,
                    t / w as usize
                )));
            }
            levels.push(pack_level(img, format));
        }
        let tex = Texture { format, srgb, width: first.width, height: first.height, levels };
        tex.validate().map_err(Error::Invalid)?;
        Ok(tex)
    }

    /// [`Texture::from_images`] of 8-bit levels: the same texture as from their float images
    /// (`Image8::to_float`), the codes copied instead of re-quantised.
    pub fn from_images8(images: &[Image8], format: TextureFormat) -> Result<Texture> {
        if format.is_block_compressed() || format.is_float() {
            let floats: Vec<Image> = images.iter().map(Image8::to_float).collect();
            return Texture::from_images(&floats, format);
        }
        let first = images.first().ok_or_else(|| Error::Invalid("no image levels given".into()))?;
        let srgb = first.color_space == ColorSpace::Srgb;
        let mut levels = Vec::with_capacity(images.len());
        for (i, img) in images.iter().enumerate() {
            let (w, h) = chain_level(
                i,
                (first.width, first.height, first.color_space),
                (img.width, img.height, img.color_space),
            )?;
            let c = img.channels as usize;
            if !(1..=4).contains(&c) || img.data.len() != w as usize * h as usize * c {
                return Err(Error::Invalid(format!(
                    "image level {i} has {c} channels or a wrong data length"
                )));
            }
            let packed: Vec<u8> = match format {
                TextureFormat::R8 => img.data.iter().step_by(c).copied().collect(),
                TextureFormat::Rg8 => {
                    img.data.chunks_exact(c).flat_map(|p| [p[0], p[1.min(c - 1)]]).collect()
                }
                _ => crate::bc::rgba8_from_image8(img),
            };
            levels.push(packed);
        }
        let tex = Texture { format, srgb, width: first.width, height: first.height, levels };
        tex.validate().map_err(Error::Invalid)?;
        Ok(tex)
    }

    /// Level `i` as a float image: uncompressed formats directly, block-compressed ones through
    /// the [`crate::bc`] decoders. BC4/R8 give 1 channel, BC5/Rg8 2 (R, G; not gray+alpha, so
    /// callers writing PNG should expand them), BC6H 3, the rest 4. sRGB textures give sRGB
    /// images; float formats give their values (BC6H as decoded, exactly).
    pub fn level_image(&self, i: usize) -> Result<Image> {
        let data = self.levels.get(i).ok_or_else(|| {
            Error::Invalid(format!("level {i} does not exist ({} levels)", self.levels.len()))
        })?;
        let (w, h) = self.level_dims(i);
        let space = if self.srgb { ColorSpace::Srgb } else { ColorSpace::Linear };
        let channels = self.format.channels();
        let values: Vec<f32> = match self.format {
            TextureFormat::Rgba32F => {
                data.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect()
            }
            TextureFormat::Rgba16F => {
                data.chunks_exact(2).map(|b| half::f16::from_le_bytes([b[0], b[1]]).to_f32()).collect()
            }
            TextureFormat::Bc6h | TextureFormat::Bc6hSf16 => {
                let need = self.format.level_bytes(w, h);
                if data.len() != need {
                    return Err(Error::Invalid(format!(
                        "{} level {w}x{h} needs {need} bytes, got {}",
                        self.format,
                        data.len()
                    )));
                }
                let signed = self.format == TextureFormat::Bc6hSf16;
                crate::bc::bc6h::decode_level(data, w, h, signed)
                    .into_iter()
                    .map(|h| half::f16::from_bits(h).to_f32())
                    .collect()
            }
            TextureFormat::R8 | TextureFormat::Rg8 | TextureFormat::Rgba8 => {
                data.iter().map(|&b| b as f32 / 255.0).collect()
            }
            _ => {
                let bytes = crate::bc::decode(self.format, data, w, h)?;
                let keep = channels as usize;
                bytes.chunks_exact(4).flat_map(|p| p[..keep].to_vec()).map(|b| b as f32 / 255.0).collect()
            }
        };
        Ok(Image { width: w, height: h, channels, color_space: space, data: values })
    }

    /// Reads a DDS or KTX2 file, chosen by its magic bytes.
    pub fn read(path: &Path) -> Result<Texture> {
        let bytes = crate::io::read_file(path)?;
        Texture::from_file_bytes(path, &bytes)
    }

    /// [`Texture::read`] from bytes in memory (`path` names the file in messages).
    pub fn from_file_bytes(path: &Path, bytes: &[u8]) -> Result<Texture> {
        if bytes.starts_with(crate::io::ktx2::IDENTIFIER) {
            crate::io::ktx2::parse_ktx2(path, bytes)
        } else if bytes.starts_with(b"DDS ") {
            crate::io::dds::parse_dds(path, bytes)
        } else {
            Err(Error::format(path, "not a DDS or KTX2 file (no 'DDS ' or KTX2 identifier)"))
        }
    }

    /// Writes the texture atomically as `.dds` or `.ktx2`, by the extension of `path`.
    pub fn write(&self, path: &Path) -> Result<()> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
        match ext.as_str() {
            "dds" => crate::io::dds::write_dds(path, self),
            "ktx2" => crate::io::ktx2::write_ktx2(path, self),
            _ => Err(Error::format(
                path,
                format!("unsupported texture extension '.{ext}' (use .dds or .ktx2)"),
            )),
        }
    }
}

/// Packs one float level into bytes of an uncompressed format.
fn pack_level(img: &Image, format: TextureFormat) -> Vec<u8> {
    let c = img.channels as usize;
    let texels = img.width as usize * img.height as usize;
    let rgba = |t: usize| -> [f32; 4] {
        let p = &img.data[t * c..t * c + c];
        match c {
            1 => [p[0], p[0], p[0], 1.0],
            2 => [p[0], p[0], p[0], p[1]],
            3 => [p[0], p[1], p[2], 1.0],
            _ => [p[0], p[1], p[2], p[3]],
        }
    };
    let q = |v: f32| crate::io::image::quantize(v, 255.0) as u8;
    let mut out = Vec::with_capacity(format.level_bytes(img.width, img.height));
    for t in 0..texels {
        match format {
            TextureFormat::R8 => out.push(q(img.data[t * c])),
            TextureFormat::Rg8 => {
                out.push(q(img.data[t * c]));
                out.push(q(if c >= 2 { img.data[t * c + 1] } else { img.data[t * c] }));
            }
            TextureFormat::Rgba8 => out.extend(rgba(t).map(q)),
            TextureFormat::Rgba16F => {
                let mut v = rgba(t);
                if img.color_space == ColorSpace::Srgb {
                    for x in &mut v[..3] {
                        *x = srgb_to_linear(*x);
                    }
                }
                for x in v {
                    out.extend_from_slice(&half::f16::from_f32(x.clamp(-65504.0, 65504.0)).to_le_bytes());
                }
            }
            _ => {
                let mut v = rgba(t);
                if img.color_space == ColorSpace::Srgb {
                    for x in &mut v[..3] {
                        *x = srgb_to_linear(*x);
                    }
                }
                for x in v {
                    out.extend_from_slice(&x.to_le_bytes());
                }
            }
        }
    }
    out
}

/// Converts a linear-light image to sRGB encoding (colour channels only) — for callers that
/// hold linear data but want an sRGB texture.
pub fn to_srgb(img: &Image) -> Image {
    let mut out = img.clone();
    if img.color_space == ColorSpace::Srgb {
        return out;
    }
    let c = img.channels as usize;
    let colour = if img.has_alpha() { c - 1 } else { c };
    for px in out.data.chunks_exact_mut(c) {
        for v in &mut px[..colour] {
            *v = linear_to_srgb(*v);
        }
    }
    out.color_space = ColorSpace::Srgb;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_dims_follow_the_halving_rule() {
        assert_eq!(level_dims(4097, 1, 0), (4097, 1));
        assert_eq!(level_dims(4097, 1, 12), (1, 1));
        assert_eq!(full_chain_len(4097, 1), 13);
        assert_eq!(full_chain_len(1, 1), 1);
        assert_eq!(full_chain_len(3, 5), 3);
        assert_eq!(TextureFormat::Bc1.level_bytes(1, 1), 8);
        assert_eq!(TextureFormat::Bc7.level_bytes(5, 3), 32);
        assert_eq!(TextureFormat::Rgba8.level_bytes(5, 3), 60);
    }

    #[test]
    fn from_images_packs_and_round_trips() {
        let mut a = Image::new(3, 2, 2, ColorSpace::Srgb, 0.5);
        a.data[1] = 1.0;
        let b = Image::new(1, 1, 2, ColorSpace::Srgb, 0.25);
        let t = Texture::from_images(&[a.clone(), b], TextureFormat::Rgba8).unwrap();
        assert!(t.srgb);
        assert_eq!(&t.levels[0][..4], &[128, 128, 128, 255]);
        assert_eq!(t.levels[1], vec![64, 64, 64, 64]);
        let back = t.level_image(0).unwrap();
        assert_eq!(back.channels, 4);
        assert!((back.data[0] - 128.0 / 255.0).abs() < 1e-6);
        let bad = Image::new(2, 2, 1, ColorSpace::Linear, 0.0);
        assert!(Texture::from_images(&[a, bad], TextureFormat::R8).is_err());
        let mut nan = Image::new(2, 2, 1, ColorSpace::Linear, 0.0);
        nan.data[3] = f32::NAN;
        let e = Texture::from_images(&[nan], TextureFormat::R8).unwrap_err().to_string();
        assert!(e.contains("(1, 1)"), "{e}");
    }

    #[test]
    fn half_float_and_bc6h_levels_keep_hdr_values() {
        let mut img = Image::new(5, 3, 3, ColorSpace::Linear, 0.0);
        // A smooth HDR ramp, 1 to about 5 in R, dimmer in G and B.
        for (k, v) in img.data.iter_mut().enumerate() {
            let (t, c) = (k / 3, k % 3);
            *v = (0.4 * (t % 5 + t / 5) as f32).exp2() * [1.0, 0.5, 0.25][c];
        }
        let half = Texture::from_images(&[img.clone()], TextureFormat::Rgba16F).unwrap();
        assert!(!half.srgb);
        assert_eq!(half.levels[0].len(), 5 * 3 * 8);
        let back = half.level_image(0).unwrap();
        assert_eq!(back.channels, 4);
        for t in 0..15 {
            for c in 0..3 {
                let (a, b) = (img.data[t * 3 + c], back.data[t * 4 + c]);
                assert!((a - b).abs() <= a.abs() / 1024.0, "{a} {b}");
            }
            assert_eq!(back.data[t * 4 + 3], 1.0);
        }
        for format in [TextureFormat::Bc6h, TextureFormat::Bc6hSf16] {
            let opts = crate::bc::EncodeOptions { quality: crate::bc::Quality::Best, alpha_cutoff: None };
            let tex = crate::bc::compress(&[img.clone()], format, opts).unwrap();
            assert_eq!(tex.levels[0].len(), 2 * 16);
            let dec = tex.level_image(0).unwrap();
            assert_eq!((dec.width, dec.height, dec.channels), (5, 3, 3));
            let q = crate::metrics::hdr::hdr_quality(&img.data, &dec.data);
            assert!(q.rmsle < 0.03 && q.tone_mapped_psnr[1] > 40.0, "{format}: {q:?}");
        }
    }
}
