//! Image files: PNG (8/16-bit gray, gray+alpha, RGB, RGBA, palette expanded), JPEG (read) and
//! OpenEXR (float read/write), to and from the float [`Image`].
//!
//! The colour space is never guessed silently: readers take the space the caller wants the data
//! interpreted in, and report what the file itself declares (PNG `sRGB`/`gAMA` chunks) in
//! [`ImageFileInfo`] so callers can warn on a disagreement. Integer values map to [0,1] by
//! `v / (2^bits - 1)`; writing rounds to nearest and clamps.

use crate::error::{Error, Result};
use crate::image::{ColorSpace, Image, Image8};
use std::path::Path;

/// The texels of an image file: as stored for 8-bit PNG and JPEG, as floats otherwise.
#[derive(Debug, Clone, PartialEq)]
pub enum Pixels {
    /// An 8-bit PNG or JPEG, codes as stored.
    Eight(Image8),
    /// A 16-bit PNG or an EXR.
    Float(Image),
}

impl Pixels {
    /// `(width, height, channels)`.
    pub fn dims(&self) -> (u32, u32, u32) {
        match self {
            Pixels::Eight(i) => (i.width, i.height, i.channels),
            Pixels::Float(i) => (i.width, i.height, i.channels),
        }
    }

    /// Relabels the colour channels as `space` (the data is unchanged).
    pub fn set_color_space(&mut self, space: ColorSpace) {
        match self {
            Pixels::Eight(i) => i.color_space = space,
            Pixels::Float(i) => i.color_space = space,
        }
    }

    /// The float image (`k / 255` for 8-bit codes, the same values [`read_image`] gives).
    pub fn into_float(self) -> Image {
        match self {
            Pixels::Eight(i) => i.to_float(),
            Pixels::Float(i) => i,
        }
    }
}

/// Largest image kiln reads or writes, in texels (a 16k × 16k texture).
pub const MAX_TEXELS: u64 = 1 << 28;

/// What an image file declares about itself.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageFileInfo {
    /// "png", "jpeg" or "exr".
    pub format: &'static str,
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Channels after palette/tRNS expansion.
    pub channels: u32,
    /// Bits per channel as stored (8 or 16 for PNG, 8 for JPEG, 16 or 32 for EXR).
    pub bit_depth: u32,
    /// The colour space the file declares, when it declares one (PNG sRGB chunk or gAMA ≈ 1/2.2
    /// → sRGB, gAMA = 1 → linear; EXR is always linear; JPEG is sRGB by convention).
    pub declared_space: Option<ColorSpace>,
}

/// Bit depth of integer image output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BitDepth {
    /// 8 bits per channel.
    Eight,
    /// 16 bits per channel.
    Sixteen,
}

fn extension(path: &Path) -> String {
    path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase()
}

/// Reads an image file (PNG, JPEG or EXR by extension, falling back to the magic bytes),
/// interpreting its colour channels as `space`.
pub fn read_image(path: &Path, space: ColorSpace) -> Result<(Image, ImageFileInfo)> {
    let bytes = super::read_file(path)?;
    read_image_bytes(path, &bytes, space)
}

/// [`read_image`] from bytes already in memory; `path` is only used in messages and for the
/// extension.
pub fn read_image_bytes(path: &Path, bytes: &[u8], space: ColorSpace) -> Result<(Image, ImageFileInfo)> {
    read_pixels_bytes(path, bytes, space).map(|(p, info)| (p.into_float(), info))
}

/// [`read_image`] keeping 8-bit files as their codes ([`Pixels::Eight`]), for the paths that
/// have an 8-bit pipeline (the mip chain's [`crate::mip::generate_mips8`]).
pub fn read_pixels(path: &Path, space: ColorSpace) -> Result<(Pixels, ImageFileInfo)> {
    let bytes = super::read_file(path)?;
    read_pixels_bytes(path, &bytes, space)
}

/// [`read_pixels`] from bytes already in memory.
pub fn read_pixels_bytes(path: &Path, bytes: &[u8], space: ColorSpace) -> Result<(Pixels, ImageFileInfo)> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        read_png(path, bytes, space)
    } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        read_jpeg(path, bytes, space)
    } else if bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        read_exr(path, bytes).map(|(i, info)| (Pixels::Float(i), info))
    } else {
        let ext = extension(path);
        Err(Error::format(
            path,
            format!(
                "not a PNG, JPEG or EXR image{}",
                if ext.is_empty() {
                    String::new()
                } else {
                    format!(" (extension .{ext}, but the content does not match)")
                }
            ),
        ))
    }
}

/// Reads only the header of an image file.
pub fn read_image_info(path: &Path) -> Result<ImageFileInfo> {
    // Decoding is cheap next to what kiln does with images; one code path keeps the answers
    // consistent with `read_image`.
    read_pixels(path, ColorSpace::Linear).map(|(_, info)| info)
}

/// Refuses a header's size before anything is allocated for it: zero, or more than
/// [`MAX_TEXELS`] (the limit DDS and KTX2 headers are held to), so a few-byte file claiming
/// 10^5 x 10^5 texels costs nothing.
fn check_size(path: &Path, width: u64, height: u64) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(Error::format(path, format!("image has zero size ({width}x{height})")));
    }
    if width.saturating_mul(height) > MAX_TEXELS {
        return Err(Error::format(
            path,
            format!("image is {width}x{height}, more than the {MAX_TEXELS} texels kiln accepts"),
        ));
    }
    Ok(())
}

fn read_png(path: &Path, bytes: &[u8], space: ColorSpace) -> Result<(Pixels, ImageFileInfo)> {
    let bad = |e: png::DecodingError| Error::format(path, format!("invalid PNG: {e}"));
    let mut decoder = png::Decoder::new_with_limits(
        std::io::Cursor::new(bytes),
        png::Limits { bytes: (MAX_TEXELS * 8) as usize },
    );
    decoder.set_transformations(png::Transformations::EXPAND);
    let header = decoder.read_header_info().map_err(bad)?;
    check_size(path, header.width.into(), header.height.into())?;
    let mut reader = decoder.read_info().map_err(bad)?;
    let info = reader.info();
    let declared_space = if info.srgb.is_some() {
        Some(ColorSpace::Srgb)
    } else if let Some(g) = info.gama_chunk.or(info.source_gamma) {
        let g = g.into_value();
        if (g - 1.0).abs() < 0.01 {
            Some(ColorSpace::Linear)
        } else if (g - 1.0 / 2.2).abs() < 0.01 {
            Some(ColorSpace::Srgb)
        } else {
            None
        }
    } else {
        None
    };
    let (width, height) = (info.width, info.height);
    let (color, depth) = reader.output_color_type();
    let channels = color.samples() as u32;
    let size = reader.output_buffer_size().ok_or_else(|| Error::format(path, "PNG image is too large"))?;
    let mut buf = vec![0u8; size];
    let frame = reader.next_frame(&mut buf).map_err(bad)?;
    buf.truncate(frame.buffer_size());
    let samples = width as usize * height as usize * channels as usize;
    let pixels = match depth {
        png::BitDepth::Sixteen => {
            let data: Vec<f32> =
                buf.chunks_exact(2).map(|c| u16::from_be_bytes([c[0], c[1]]) as f32 / 65535.0).collect();
            Pixels::Float(Image { width, height, channels, color_space: space, data })
        }
        png::BitDepth::Eight => {
            Pixels::Eight(Image8 { width, height, channels, color_space: space, data: buf })
        }
        d => return Err(Error::format(path, format!("unsupported PNG bit depth {d:?} after expansion"))),
    };
    let bit_depth = if depth == png::BitDepth::Sixteen { 16 } else { 8 };
    // Rows may be padded for sub-byte depths; EXPAND makes them whole bytes, so the frame is
    // exactly width * height * channels samples.
    let len = match &pixels {
        Pixels::Eight(i) => i.data.len(),
        Pixels::Float(i) => i.data.len(),
    };
    if len != samples {
        return Err(Error::format(path, "PNG frame size does not match its header"));
    }
    let info = ImageFileInfo { format: "png", width, height, channels, bit_depth, declared_space };
    Ok((pixels, info))
}

fn read_jpeg(path: &Path, bytes: &[u8], space: ColorSpace) -> Result<(Pixels, ImageFileInfo)> {
    use image::ImageDecoder;
    let decoder = image::codecs::jpeg::JpegDecoder::new(std::io::Cursor::new(bytes))
        .map_err(|e| Error::format(path, format!("invalid JPEG: {e}")))?;
    let (width, height) = decoder.dimensions();
    check_size(path, width.into(), height.into())?;
    let dynamic = image::DynamicImage::from_decoder(decoder)
        .map_err(|e| Error::format(path, format!("invalid JPEG: {e}")))?;
    let (channels, data): (u32, Vec<u8>) = match dynamic {
        image::DynamicImage::ImageLuma8(img) => (1, img.into_raw()),
        other => (3, other.to_rgb8().into_raw()),
    };
    let image = Pixels::Eight(Image8 { width, height, channels, color_space: space, data });
    let info = ImageFileInfo {
        format: "jpeg",
        width,
        height,
        channels,
        bit_depth: 8,
        declared_space: Some(ColorSpace::Srgb),
    };
    Ok((image, info))
}

fn read_exr(path: &Path, bytes: &[u8]) -> Result<(Image, ImageFileInfo)> {
    use exr::prelude::{read, AnyChannel, FlatSamples, ReadChannels, ReadLayers};
    let bad = |e: exr::error::Error| Error::format(path, format!("invalid or unsupported EXR: {e}"));
    let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false).map_err(bad)?;
    if meta.headers.is_empty() {
        return Err(Error::format(path, "EXR has no layers"));
    }
    // Every part, not only the first: the reader below takes the first valid one.
    for header in meta.headers.iter() {
        check_size(path, header.layer_size.0 as u64, header.layer_size.1 as u64)?;
    }
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .map_err(bad)?;
    let layer = image.layer_data;
    let (width, height) = (layer.size.0 as u32, layer.size.1 as u32);
    let find = |name: &str| layer.channel_data.list.iter().find(|c| c.name.eq_case_insensitive(name));
    let order: Vec<&AnyChannel<FlatSamples>> =
        if let (Some(r), Some(g), Some(b)) = (find("R"), find("G"), find("B")) {
            let mut v = vec![r, g, b];
            v.extend(find("A"));
            v
        } else if let Some(y) = find("Y") {
            let mut v = vec![y];
            v.extend(find("A"));
            v
        } else if let Some(first) = layer.channel_data.list.first() {
            vec![first]
        } else {
            return Err(Error::format(path, "EXR layer has no channels"));
        };
    let channels = order.len() as u32;
    let n = width as usize * height as usize;
    let mut bit_depth = 16;
    let mut data = vec![0f32; n * channels as usize];
    for (c, ch) in order.iter().enumerate() {
        let samples: Vec<f32> = match &ch.sample_data {
            FlatSamples::F16(v) => v.iter().map(|h| h.to_f32()).collect(),
            FlatSamples::F32(v) => {
                bit_depth = 32;
                v.clone()
            }
            FlatSamples::U32(v) => {
                bit_depth = 32;
                v.iter().map(|&u| u as f32).collect()
            }
        };
        if samples.len() != n {
            return Err(Error::format(
                path,
                "EXR channel is subsampled; kiln reads full-resolution channels only",
            ));
        }
        for (i, s) in samples.into_iter().enumerate() {
            data[i * channels as usize + c] = s;
        }
    }
    let image = Image { width, height, channels, color_space: ColorSpace::Linear, data };
    let info = ImageFileInfo {
        format: "exr",
        width,
        height,
        channels,
        bit_depth,
        declared_space: Some(ColorSpace::Linear),
    };
    Ok((image, info))
}

/// Encodes an image as PNG bytes (1–4 channels, 8 or 16 bits). Values are clamped to [0,1] and
/// rounded; an sRGB image gets an `sRGB` chunk, a linear one `gAMA = 1.0`.
pub fn encode_png(image: &Image, depth: BitDepth) -> Result<Vec<u8>> {
    let bytes: Vec<u8> = match depth {
        BitDepth::Eight => image.data.iter().map(|&v| quantize(v, 255.0) as u8).collect(),
        BitDepth::Sixteen => {
            image.data.iter().flat_map(|&v| (quantize(v, 65535.0) as u16).to_be_bytes()).collect()
        }
    };
    png_bytes(image.width, image.height, image.channels, image.color_space, depth, &bytes)
}

/// [`encode_png`] of an 8-bit image (8 bits, the codes as they are): the same bytes as
/// `encode_png(&image.to_float(), BitDepth::Eight)`.
pub fn encode_png8(image: &Image8) -> Result<Vec<u8>> {
    png_bytes(image.width, image.height, image.channels, image.color_space, BitDepth::Eight, &image.data)
}

fn png_bytes(
    width: u32,
    height: u32,
    channels: u32,
    space: ColorSpace,
    depth: BitDepth,
    bytes: &[u8],
) -> Result<Vec<u8>> {
    let color = match channels {
        1 => png::ColorType::Grayscale,
        2 => png::ColorType::GrayscaleAlpha,
        3 => png::ColorType::Rgb,
        4 => png::ColorType::Rgba,
        c => return Err(Error::Invalid(format!("cannot write a {c}-channel image as PNG"))),
    };
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(color);
        enc.set_depth(if depth == BitDepth::Sixteen { png::BitDepth::Sixteen } else { png::BitDepth::Eight });
        enc.set_compression(png::Compression::Fast);
        match space {
            ColorSpace::Srgb => enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual),
            ColorSpace::Linear => enc.set_source_gamma(png::ScaledFloat::new(1.0)),
        }
        let mut w = enc.write_header().map_err(|e| Error::Invalid(format!("PNG encoding failed: {e}")))?;
        w.write_image_data(bytes).map_err(|e| Error::Invalid(format!("PNG encoding failed: {e}")))?;
        w.finish().map_err(|e| Error::Invalid(format!("PNG encoding failed: {e}")))?;
    }
    Ok(out)
}

/// Clamps `v` to [0,1] and rounds `v * max` to the nearest integer (NaN → 0).
#[inline]
pub fn quantize(v: f32, max: f32) -> u32 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    (v * max + 0.5) as u32
}

/// Encodes an image as a ZIP-compressed 32-bit float OpenEXR (channels Y, YA, RGB or RGBA).
pub fn encode_exr(image: &Image) -> Result<Vec<u8>> {
    use exr::prelude::{
        AnyChannel, AnyChannels, Blocks, Compression, Encoding, FlatSamples, Layer, LayerAttributes,
        LineOrder, WritableImage,
    };
    let names: &[&str] = match image.channels {
        1 => &["Y"],
        2 => &["Y", "A"],
        3 => &["R", "G", "B"],
        4 => &["R", "G", "B", "A"],
        c => return Err(Error::Invalid(format!("cannot write a {c}-channel image as EXR"))),
    };
    let c = image.channels as usize;
    let list: Vec<AnyChannel<FlatSamples>> = names
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let plane: Vec<f32> = image.data.iter().skip(k).step_by(c).copied().collect();
            AnyChannel::new(*name, FlatSamples::F32(plane))
        })
        .collect();
    let encoding = Encoding {
        compression: Compression::ZIP16,
        blocks: Blocks::ScanLines,
        line_order: LineOrder::Increasing,
    };
    let layer = Layer::new(
        (image.width as usize, image.height as usize),
        LayerAttributes::default(),
        encoding,
        AnyChannels::sort(list.into()),
    );
    let mut out = std::io::Cursor::new(Vec::new());
    exr::image::Image::from_layer(layer)
        .write()
        .non_parallel()
        .to_buffered(&mut out)
        .map_err(|e| Error::Invalid(format!("EXR encoding failed: {e}")))?;
    Ok(out.into_inner())
}

/// Writes an image atomically, choosing the format by extension: `.png` (with `depth`) or
/// `.exr` (32-bit float, `depth` ignored).
pub fn write_image(path: &Path, image: &Image, depth: BitDepth) -> Result<()> {
    let bytes = match extension(path).as_str() {
        "png" => encode_png(image, depth)?,
        "exr" => encode_exr(image)?,
        other => {
            return Err(Error::format(
                path,
                format!("unsupported image output extension '.{other}' (use .png or .exr)"),
            ))
        }
    };
    super::write_atomic(path, &bytes)
}
