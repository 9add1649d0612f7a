//! `kiln compress <image> -o <out.dds|out.ktx2> --format bc1|bc3|bc4|bc5|bc7`: block-compress
//! an image (optionally its whole mip chain) into a DDS or KTX2 file.
//!
//! Colour space: BC1/BC3/BC7 default to sRGB (the albedo case) unless the PNG declares linear
//! gamma or `--linear` is given; BC4/BC5 are data formats and always linear. The encoders
//! minimise error in the stored encoding (sRGB-encoded values for `_SRGB` formats).
//! The summary and `--report` give `encode_seconds` (encoders only, no file IO or mips) and the
//! PSNR of level 0 against the source per channel (kiln's decoder, 8-bit).

use crate::cmd::common::CommonArgs;
use crate::cmd::mip_args::MipArgs;
use crate::error::CliError;
use kiln_bake::bc::{self, EncodeOptions, Quality};
use kiln_bake::image::{ColorSpace, Image};
use kiln_bake::io::image::Pixels;
use kiln_bake::texture::{Texture, TextureFormat};
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `kiln compress`.
#[derive(clap::Args)]
#[command(override_usage = "kiln compress [OPTIONS] <INPUT> -o <OUT> --format <FORMAT>")]
pub struct Args {
    /// The source image (.png, .jpg, .exr).
    pub input: PathBuf,
    /// The output texture (.dds or .ktx2).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// Block format.
    #[arg(long, value_parser = block_formats(), ignore_case = true)]
    pub format: TextureFormat,
    /// Encoder effort.
    #[arg(long, value_enum, default_value_t, ignore_case = true)]
    pub quality: Quality,
    /// Treat the colour channels as sRGB (`*_SRGB` formats).
    #[arg(long, conflicts_with = "linear")]
    pub srgb: bool,
    /// Treat the colour channels as linear data (`*_UNORM` formats).
    #[arg(long)]
    pub linear: bool,
    /// BC1: texels with alpha below this (0–1) become transparent (punch-through alpha).
    #[arg(long)]
    pub alpha_cutoff: Option<f32>,
    /// Generate the mip chain (with the `kiln mips` filter options) and compress every level.
    #[arg(long)]
    pub mips: bool,
    /// Mip-chain options (as for `kiln mips`; they need --mips, except --normal-map, which
    /// also makes BC5 report the angular error of the reconstructed normal).
    #[command(flatten)]
    pub mip: MipArgs,
    /// --quiet, --json, --report.
    #[command(flatten)]
    pub common: CommonArgs,
}

/// `--format`'s values: the block-compressed [`TextureFormat`]s, by their names.
fn block_formats() -> impl clap::builder::TypedValueParser<Value = TextureFormat> {
    use clap::builder::TypedValueParser as _;
    use clap::ValueEnum as _;
    let names = TextureFormat::ALL.into_iter().filter(|f| f.is_block_compressed());
    clap::builder::PossibleValuesParser::new(names.filter_map(|f| f.to_possible_value()))
        .try_map(|name| TextureFormat::from_name(&name).ok_or(format!("unknown format '{name}'")))
}

/// The `--report` JSON.
#[derive(Serialize)]
struct Report {
    input: String,
    output: String,
    format: String,
    srgb: bool,
    quality: String,
    width: u32,
    height: u32,
    levels: usize,
    bytes: usize,
    encode_seconds: f64,
    megapixels_per_second: f64,
    /// Headline PSNR of level 0 (BC1/BC3/BC7: R,G,B pooled; BC4: R; BC5: R,G), dB.
    psnr: Option<f64>,
    /// Per-channel PSNR of level 0, dB (`null` = lossless).
    psnr_channels: std::collections::BTreeMap<String, Option<f64>>,
    /// BC5 with --normal-map: angle between source and decoded normal (z rebuilt), degrees.
    normal_error_mean_deg: Option<f64>,
    normal_error_max_deg: Option<f64>,
}

fn psnr(mse: f64) -> Option<f64> {
    (mse > 0.0).then(|| 10.0 * (255.0f64 * 255.0 / mse).log10())
}

/// Runs `kiln compress`.
pub fn run(args: Args) -> Result<(), CliError> {
    let (format, quality) = (args.format, args.quality);
    let ext = args.output.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if ext != "dds" && ext != "ktx2" {
        return Err(CliError::file(&args.output, "output must end in .dds or .ktx2"));
    }
    let data_format = matches!(format, TextureFormat::Bc4 | TextureFormat::Bc5);
    if args.srgb && (data_format || args.mip.normal_map) {
        return Err(CliError::Usage(format!(
            "--srgb: {format}{} stores linear data",
            if args.mip.normal_map { " with --normal-map" } else { "" }
        )));
    }
    let alpha_cutoff = match args.alpha_cutoff {
        None => None,
        Some(_) if format != TextureFormat::Bc1 => {
            return Err(CliError::Usage("--alpha-cutoff applies to bc1 only".into()));
        }
        Some(t) if (0.0..=1.0).contains(&t) => Some((t * 255.0).round() as u8),
        Some(t) => return Err(CliError::Usage(format!("--alpha-cutoff {t}: must be in [0, 1]"))),
    };
    let m = &args.mip;
    let mip_flags = m.filter.is_some()
        || m.alpha_coverage.is_some()
        || m.wrap.is_some()
        || m.wrap_u.is_some()
        || m.wrap_v.is_some()
        || m.coverage_mask.is_some()
        || m.alpha.is_some()
        || m.levels.is_some()
        || m.normal_length;
    if mip_flags && !args.mips {
        return Err(CliError::Usage("mip filter options need --mips".into()));
    }

    // One decode: the reader only labels the data with a colour space, chosen from what the
    // file declares.
    let (mut pixels, info) = kiln_bake::io::image::read_pixels(&args.input, ColorSpace::Linear)?;
    let space = if data_format || args.mip.normal_map || args.linear {
        ColorSpace::Linear
    } else if args.srgb {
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
    let mask = if args.mips { args.mip.load_mask(width, height)? } else { None };
    let options = args.mip.options();
    // Every level as RGBA8 (what the encoders take), with its size. 8-bit inputs run the 8-bit
    // chain (the float chain's bytes, without its float copies).
    let (rgba, dims): (Vec<Vec<u8>>, Vec<(u32, u32)>) = match pixels {
        Pixels::Eight(image) => {
            let levels = if args.mips {
                kiln_bake::mip::generate_mips8(image, &options, mask.as_ref())
                    .map_err(|e| CliError::file(&args.input, e))?
                    .levels
            } else {
                vec![image]
            };
            levels.iter().map(|l| (bc::rgba8_from_image8(l), (l.width, l.height))).unzip()
        }
        Pixels::Float(image) => {
            if let Some(k) = image.data.iter().position(|v| !v.is_finite()) {
                let t = k / image.channels as usize;
                return Err(CliError::file(
                    &args.input,
                    format!(
                        "non-finite value (NaN or infinity) at texel ({}, {})",
                        t % image.width as usize,
                        t / image.width as usize
                    ),
                ));
            }
            let levels: Vec<Image> = if args.mips {
                kiln_bake::mip::generate_mips_owned(image, &options, mask.as_ref())
                    .map_err(|e| CliError::file(&args.input, e))?
                    .levels
            } else {
                vec![image]
            };
            let rgba = levels
                .iter()
                .map(bc::rgba8_from_image)
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| CliError::file(&args.input, e))?;
            (rgba, levels.iter().map(|l| (l.width, l.height)).collect())
        }
    };

    let opts = EncodeOptions { quality, alpha_cutoff };
    let start = std::time::Instant::now();
    let mut blocks = Vec::with_capacity(rgba.len());
    for (&(w, h), px) in dims.iter().zip(&rgba) {
        blocks.push(bc::encode(format, px, w, h, opts)?);
    }
    let encode_seconds = start.elapsed().as_secs_f64();
    let (w, h) = dims[0];
    let srgb = space == ColorSpace::Srgb && format.has_srgb();
    let tex = Texture { format, srgb, width: w, height: h, levels: blocks };
    tex.write(&args.output)?;

    let decoded = bc::decode(format, &tex.levels[0], w, h)?;
    let report = measure(&args, &tex, &rgba[0], &decoded, quality, encode_seconds);
    args.common.finish(&report, || {
        let db = report.psnr.map_or("lossless".to_string(), |p| format!("{p:.2} dB"));
        println!(
            "{}: {} {}{} {}x{}, {} level(s), {} bytes, PSNR {db}, encoded in {:.3} s ({:.2} Mpix/s)",
            args.output.display(),
            format,
            quality.name(),
            if srgb { " sRGB" } else { "" },
            w,
            h,
            tex.levels.len(),
            report.bytes,
            encode_seconds,
            report.megapixels_per_second
        )
    })
}

fn measure(args: &Args, tex: &Texture, src: &[u8], dec: &[u8], quality: Quality, secs: f64) -> Report {
    let n = (tex.width as usize * tex.height as usize) as f64;
    let mut mse = [0f64; 4];
    for (s, d) in src.chunks_exact(4).zip(dec.chunks_exact(4)) {
        for c in 0..4 {
            let e = s[c] as f64 - d[c] as f64;
            mse[c] += e * e;
        }
    }
    for m in &mut mse {
        *m /= n;
    }
    let (head, names): (&[usize], &str) = match tex.format {
        TextureFormat::Bc4 => (&[0], "r"),
        TextureFormat::Bc5 => (&[0, 1], "rg"),
        TextureFormat::Bc1 => (&[0, 1, 2], "rgb"),
        _ => (&[0, 1, 2], "rgba"),
    };
    let headline = head.iter().map(|&c| mse[c]).sum::<f64>() / head.len() as f64;
    let psnr_channels = names.chars().enumerate().map(|(c, name)| (name.to_string(), psnr(mse[c]))).collect();
    let (mut mean_deg, mut max_deg) = (None, None);
    if tex.format == TextureFormat::Bc5 && args.mip.normal_map {
        let normal = |p: &[u8]| {
            let x = 2.0 * p[0] as f64 / 255.0 - 1.0;
            let y = 2.0 * p[1] as f64 / 255.0 - 1.0;
            let z = (1.0 - x * x - y * y).max(0.0).sqrt();
            let l = (x * x + y * y + z * z).sqrt().max(1e-12);
            [x / l, y / l, z / l]
        };
        let (mut sum, mut max) = (0f64, 0f64);
        for (s, d) in src.chunks_exact(4).zip(dec.chunks_exact(4)) {
            let (a, b) = (normal(s), normal(d));
            let dot = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).clamp(-1.0, 1.0);
            let deg = dot.acos().to_degrees();
            sum += deg;
            max = max.max(deg);
        }
        mean_deg = Some(sum / n);
        max_deg = Some(max);
    }
    let texels: f64 = (0..tex.levels.len())
        .map(|i| {
            let (w, h) = tex.level_dims(i);
            w as f64 * h as f64
        })
        .sum();
    Report {
        input: args.input.display().to_string(),
        output: args.output.display().to_string(),
        format: tex.format.name().to_string(),
        srgb: tex.srgb,
        quality: quality.name().to_string(),
        width: tex.width,
        height: tex.height,
        levels: tex.levels.len(),
        bytes: tex.levels.iter().map(Vec::len).sum(),
        encode_seconds: secs,
        megapixels_per_second: if secs > 0.0 { texels / secs / 1e6 } else { 0.0 },
        psnr: psnr(headline),
        psnr_channels,
        normal_error_mean_deg: mean_deg,
        normal_error_max_deg: max_deg,
    }
}
