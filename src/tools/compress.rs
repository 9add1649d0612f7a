//! `kiln compress`: block-compress an image (optionally its whole mip chain) into a DDS or KTX2
//! file, and measure level 0 against the source.
//!
//! Colour space: BC1/BC3/BC7 default to sRGB (the albedo case) unless the PNG declares linear
//! gamma or `linear` is asked; BC4/BC5 are data formats and always linear. The encoders minimise
//! error in the stored encoding (sRGB-encoded values for `_SRGB` formats). 8-bit inputs run the
//! 8-bit mip chain (the float chain's bytes, without its float copies).
//!
//! BC6H (`bc6h`, signed: `bc6h_sf16`) takes linear float values through the float mip chain: an
//! EXR as stored, an 8-bit image as linear light (with a note). Values BC6H cannot hold are
//! replaced before the mips (NaN → 0, ±∞ → ±65504, unsigned: negatives → 0) and counted in
//! `replaced`; level 0 is measured by RMSLE, tone-mapped PSNR at −4/0/+4 EV and the largest
//! relative error ([`kiln_bake::metrics::hdr`]).

use super::extension;
use crate::error::Error;
use kiln_bake::bc::{self, EncodeOptions, Quality};
use kiln_bake::image::{ColorSpace, Image};
use kiln_bake::io::image::Pixels;
use kiln_bake::metrics;
use kiln_bake::mip::{Coverage, MipOptions};
use kiln_bake::texture::{Texture, TextureFormat};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// What to compress.
#[derive(Debug, Clone)]
pub struct Request {
    /// The source image (.png, .jpg, .exr).
    pub input: PathBuf,
    /// The output texture (.dds or .ktx2).
    pub output: PathBuf,
    /// A block format.
    pub format: TextureFormat,
    /// Encoder effort.
    pub quality: Quality,
    /// Treat the colour channels as sRGB.
    pub srgb: bool,
    /// Treat the colour channels as linear data.
    pub linear: bool,
    /// BC1: texels with alpha below this (0–1) become transparent.
    pub alpha_cutoff: Option<f32>,
    /// Generate the mip chain with `mip` and compress every level.
    pub mips: bool,
    /// Mip-chain options (`normal_map` also makes BC5 report the angular error).
    pub mip: MipOptions,
    /// Chart coverage mask for the mip chain (see [`super::mips::load_mask`]).
    pub coverage_mask: Option<PathBuf>,
    /// BC6H: the signed format (`bc6h_sf16`).
    pub signed: bool,
}

/// The `--report` JSON and the figures of the summary line.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The source.
    pub input: String,
    /// The texture written.
    pub output: String,
    /// Block format.
    pub format: String,
    /// Whether the format is an sRGB one.
    pub srgb: bool,
    /// Encoder effort.
    pub quality: String,
    /// Level 0 width.
    pub width: u32,
    /// Level 0 height.
    pub height: u32,
    /// Levels stored.
    pub levels: usize,
    /// Bytes of block data.
    pub bytes: usize,
    /// Encoders only (no file IO, no mips).
    pub encode_seconds: f64,
    /// Texels of every level over `encode_seconds`, millions.
    pub megapixels_per_second: f64,
    /// Headline PSNR of level 0 (BC1/BC3/BC7: R,G,B pooled; BC4: R; BC5: R,G), dB.
    pub psnr: Option<f64>,
    /// Per-channel PSNR of level 0, dB (`null` = lossless).
    pub psnr_channels: BTreeMap<String, Option<f64>>,
    /// BC5 with `normal_map`: angle between source and decoded normal (z rebuilt), degrees.
    pub normal_error_mean_deg: Option<f64>,
    /// BC5 with `normal_map`: the largest such angle, degrees.
    pub normal_error_max_deg: Option<f64>,
    /// BC6H: RMSLE, tone-mapped PSNR and max relative error of level 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hdr: Option<HdrFigures>,
    /// BC6H: input values replaced before encoding, per kind.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub replaced: Option<kiln_bake::bc::bc6h::Sanitized>,
    /// Remarks about the input (e.g. an 8-bit image read as linear light).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// What the encode lost that the user did not ask to lose (BC1 without `--alpha-cutoff`
    /// dropping alpha); the CLI prints them on stderr.
    pub warnings: Vec<String>,
}

/// The HDR figures of level 0 (see [`kiln_bake::metrics::hdr`]).
#[derive(Debug, Clone, Serialize)]
pub struct HdrFigures {
    /// RMSLE on log2(1 + x), per channel.
    pub rmsle: f64,
    /// Tone-mapped PSNR at −4, 0 and +4 EV, dB (`null` = equal).
    pub tone_mapped_psnr_db: BTreeMap<String, Option<f64>>,
    /// Largest |decoded − source| / max(|source|, 2^-10).
    pub max_relative_error: f64,
}

/// PSNR of 8-bit codes; `None` when lossless.
fn psnr8(mse: f64) -> Option<f64> {
    Some(metrics::psnr_of_mse(mse, 255.0)).filter(|p| p.is_finite())
}

/// Checks the request, compresses and writes the texture.
pub fn run(req: &Request) -> Result<Report, Error> {
    let format = match (req.format, req.signed) {
        (TextureFormat::Bc6h, true) => TextureFormat::Bc6hSf16,
        (f, true) if !f.is_bc6h() => {
            return Err(Error::Input(format!("--signed applies to bc6h only, not {f}")))
        }
        (f, _) => f,
    };
    if !format.is_block_compressed() {
        return Err(Error::Input(format!("--format {format}: use bc1, bc3, bc4, bc5, bc6h or bc7")));
    }
    let ext = extension(&req.output);
    if ext != "dds" && ext != "ktx2" {
        return Err(Error::file(&req.output, "output must end in .dds or .ktx2"));
    }
    if format.is_bc6h() {
        return run_bc6h(req, format);
    }
    let normal_map = req.mip.normal_map;
    let data_format = matches!(format, TextureFormat::Bc4 | TextureFormat::Bc5);
    if req.srgb && (data_format || normal_map) {
        return Err(Error::Input(format!(
            "--srgb: {format}{} stores linear data",
            if normal_map { " with --normal-map" } else { "" }
        )));
    }
    let alpha_cutoff = match req.alpha_cutoff {
        None => None,
        Some(_) if format != TextureFormat::Bc1 => {
            return Err(Error::Input("--alpha-cutoff applies to bc1 only".into()));
        }
        Some(t) if (0.0..=1.0).contains(&t) => Some((t * 255.0).round() as u8),
        Some(t) => return Err(Error::Input(format!("--alpha-cutoff {t}: must be in [0, 1]"))),
    };

    // One decode: the reader only labels the data with a colour space, chosen from what the
    // file declares.
    let (mut pixels, info) = kiln_bake::io::image::read_pixels(&req.input, ColorSpace::Linear)?;
    let space = if data_format || normal_map || req.linear {
        ColorSpace::Linear
    } else if req.srgb {
        ColorSpace::Srgb
    } else {
        info.declared_space.filter(|_| info.format == "png").unwrap_or(if info.format == "exr" {
            ColorSpace::Linear
        } else {
            ColorSpace::Srgb
        })
    };
    let space = if info.format == "exr" { ColorSpace::Linear } else { space };
    pixels.set_color_space(space);
    let (width, height, _) = pixels.dims();
    let inside = match (&req.coverage_mask, req.mips) {
        (Some(path), true) => Some(super::mips::load_mask(path, width, height)?),
        _ => None,
    };
    let mask = inside.as_deref().map(|inside| Coverage { width, height, inside });
    // Every level as RGBA8 (what the encoders take), with its size.
    let (rgba, dims): (Vec<Vec<u8>>, Vec<(u32, u32)>) = match pixels {
        Pixels::Eight(image) => {
            let levels = if req.mips {
                kiln_bake::mip::generate_mips8(image, &req.mip, mask)
                    .map_err(|e| Error::file(&req.input, e))?
                    .levels
            } else {
                vec![image]
            };
            levels.iter().map(|l| (bc::rgba8_from_image8(l), (l.width, l.height))).unzip()
        }
        Pixels::Float(image) => {
            if let Some(k) = image.data.iter().position(|v| !v.is_finite()) {
                let t = k / image.channels as usize;
                return Err(Error::file(
                    &req.input,
                    format!(
                        "non-finite value (NaN or infinity) at texel ({}, {})",
                        t % image.width as usize,
                        t / image.width as usize
                    ),
                ));
            }
            let levels = float_levels(req, image, mask)?;
            let rgba = levels
                .iter()
                .map(bc::rgba8_from_image)
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| Error::file(&req.input, e))?;
            (rgba, levels.iter().map(|l| (l.width, l.height)).collect())
        }
    };

    let opts = EncodeOptions { quality: req.quality, alpha_cutoff };
    let start = std::time::Instant::now();
    let mut blocks = Vec::with_capacity(rgba.len());
    for (&(w, h), px) in dims.iter().zip(&rgba) {
        blocks.push(bc::encode(format, px, w, h, opts)?);
    }
    let encode_seconds = start.elapsed().as_secs_f64();
    let (w, h) = dims[0];
    let srgb = space == ColorSpace::Srgb && format.has_srgb();
    let tex = Texture { format, srgb, width: w, height: h, levels: blocks };
    tex.write(&req.output)?;

    let decoded = bc::decode(format, &tex.levels[0], w, h)?;
    Ok(measure(req, &tex, &rgba[0], &decoded, encode_seconds))
}

fn measure(req: &Request, tex: &Texture, src: &[u8], dec: &[u8], secs: f64) -> Report {
    // With --alpha-cutoff, colour is scored on the texels that stay visible.
    let cutoff = req.alpha_cutoff.map(|t| (t * 255.0).round() as u8);
    let mse = cutoff
        .and_then(|c| metrics::mse_rgba8_visible(src, dec, c))
        .unwrap_or_else(|| metrics::mse_rgba8(src, dec));
    let names = match tex.format {
        TextureFormat::Bc4 => "r",
        TextureFormat::Bc5 => "rg",
        TextureFormat::Bc1 => "rgb",
        _ => "rgba",
    };
    // The headline pools R, G, B for the colour formats (alpha is reported on its own).
    let head = &metrics::stored_channels(tex.format, false);
    let headline = head.iter().map(|&c| mse[c]).sum::<f64>() / head.len() as f64;
    let psnr_channels =
        names.chars().enumerate().map(|(c, name)| (name.to_string(), psnr8(mse[c]))).collect();
    let (mean_deg, max_deg) = if tex.format == TextureFormat::Bc5 && req.mip.normal_map {
        let (mean, max) = metrics::rg8_normal_error(src, dec);
        (Some(mean), Some(max))
    } else {
        (None, None)
    };
    Report {
        psnr: psnr8(headline),
        psnr_channels,
        normal_error_mean_deg: mean_deg,
        normal_error_max_deg: max_deg,
        warnings: bc1_dropped_alpha(req, tex.format, src).into_iter().collect(),
        ..container_report(req, tex, secs)
    }
}

/// The report of the written container `tex`, encoded in `secs`, with no quality figures yet.
fn container_report(req: &Request, tex: &Texture, secs: f64) -> Report {
    let texels: f64 = (0..tex.levels.len())
        .map(|i| {
            let (w, h) = tex.level_dims(i);
            w as f64 * h as f64
        })
        .sum();
    Report {
        input: req.input.display().to_string(),
        output: req.output.display().to_string(),
        format: tex.format.name().to_string(),
        srgb: tex.srgb,
        quality: req.quality.name().to_string(),
        width: tex.width,
        height: tex.height,
        levels: tex.levels.len(),
        bytes: tex.levels.iter().map(Vec::len).sum(),
        encode_seconds: secs,
        megapixels_per_second: if secs > 0.0 { texels / secs / 1e6 } else { 0.0 },
        psnr: None,
        psnr_channels: BTreeMap::new(),
        normal_error_mean_deg: None,
        normal_error_max_deg: None,
        hdr: None,
        replaced: None,
        notes: Vec::new(),
        warnings: Vec::new(),
    }
}

/// The warning when BC1 without `--alpha-cutoff` drops the alpha of texels that are not opaque.
fn bc1_dropped_alpha(req: &Request, format: TextureFormat, src: &[u8]) -> Option<String> {
    if format != TextureFormat::Bc1 || req.alpha_cutoff.is_some() {
        return None;
    }
    let translucent = src.chunks_exact(4).filter(|t| t[3] < 255).count();
    (translucent > 0).then(|| {
        format!(
            "{}: BC1 stores no alpha, and {:.1}% of its texels are not opaque; use --alpha-cutoff for \
             cut-outs, or bc3/bc7 to keep it",
            req.input.display(),
            100.0 * translucent as f64 / (src.len() / 4).max(1) as f64
        )
    })
}

/// The float levels to encode: `image` alone, or its mip chain with `--mips`.
fn float_levels(req: &Request, image: Image, mask: Option<Coverage>) -> Result<Vec<Image>, Error> {
    if !req.mips {
        return Ok(vec![image]);
    }
    let chain =
        kiln_bake::mip::generate_mips_owned(image, &req.mip, mask).map_err(|e| Error::file(&req.input, e))?;
    Ok(chain.levels)
}

/// [`run`] for BC6H: float levels, replaced values counted, HDR figures.
fn run_bc6h(req: &Request, format: TextureFormat) -> Result<Report, Error> {
    if req.srgb {
        return Err(Error::Input(format!("--srgb: {format} stores linear HDR values")));
    }
    if req.alpha_cutoff.is_some() {
        return Err(Error::Input("--alpha-cutoff applies to bc1 only".into()));
    }
    if req.mip.normal_map {
        return Err(Error::Input(format!("--normal-map: {format} is for HDR colour, not normal maps")));
    }
    let signed = format == TextureFormat::Bc6hSf16;
    let (pixels, info) = kiln_bake::io::image::read_pixels(&req.input, ColorSpace::Linear)?;
    let mut notes = Vec::new();
    let mut image = match pixels {
        Pixels::Eight(img) => {
            notes.push(format!(
                "{}: {}-bit {} read as linear light (0 to 1); BC6H is meant for HDR (EXR) input",
                req.input.display(),
                info.bit_depth,
                info.format
            ));
            img.to_float()
        }
        Pixels::Float(img) => img,
    };
    image.color_space = ColorSpace::Linear;
    let replaced = bc::bc6h::sanitize_image(&mut image, signed);
    let (width, height) = (image.width, image.height);
    let inside = match (&req.coverage_mask, req.mips) {
        (Some(path), true) => Some(super::mips::load_mask(path, width, height)?),
        _ => None,
    };
    let mask = inside.as_deref().map(|inside| Coverage { width, height, inside });
    let levels = float_levels(req, image, mask)?;
    let start = std::time::Instant::now();
    let (tex, _) = bc::compress_bc6h(&levels, format, req.quality).map_err(|e| Error::file(&req.input, e))?;
    let encode_seconds = start.elapsed().as_secs_f64();
    tex.write(&req.output)?;

    let decoded = tex.level_image(0)?;
    let src = &levels[0];
    let c = src.channels as usize;
    let rgb: Vec<f32> = src
        .data
        .chunks_exact(c)
        .flat_map(|p| if c >= 3 { [p[0], p[1], p[2]] } else { [p[0]; 3] })
        .map(|v| if signed { v } else { v.max(0.0) })
        .collect();
    let q = kiln_bake::metrics::hdr::hdr_quality(&rgb, &decoded.data);
    let tone_mapped_psnr_db = kiln_bake::metrics::hdr::EXPOSURES
        .iter()
        .zip(q.tone_mapped_psnr)
        .map(|(ev, p)| (format!("{ev:+}ev"), Some(p).filter(|p| p.is_finite())))
        .collect();
    Ok(Report {
        hdr: Some(HdrFigures {
            rmsle: q.rmsle,
            tone_mapped_psnr_db,
            max_relative_error: q.max_relative_error,
        }),
        replaced: Some(replaced),
        notes,
        ..container_report(req, &tex, encode_seconds)
    })
}
