//! `kiln mips <image> -o <out.ktx2|out.dds|out-dir/>`: builds the full mip chain of an image
//! (see `kiln_bake::mip`) and writes it as an uncompressed DDS/KTX2 texture or as one PNG per
//! level (`level_00.png`, `level_01.png`, …) in a folder.
//!
//! 8-bit PNG and JPEG inputs run the 8-bit chain ([`kiln_bake::mip::generate_mips8`]: the bytes
//! the float chain would give, without its float copies); 16-bit PNG and EXR the float chain.

use super::common::CommonArgs;
use super::mip_args::MipArgs;
use crate::error::CliError;
use kiln_bake::image::ColorSpace;
use kiln_bake::io::image::{encode_png, encode_png8, read_pixels, BitDepth, Pixels};
use kiln_bake::mip::{generate_mips8, generate_mips_owned, MipChain, MipChain8, MipLevelStats, MipOptions};
use kiln_bake::texture::{Texture, TextureFormat};
use std::path::{Path, PathBuf};

/// Arguments of `kiln mips`.
#[derive(clap::Args)]
#[command(override_usage = "kiln mips [OPTIONS] <IMAGE> -o <OUT>")]
pub struct Args {
    /// The image (PNG, JPEG or EXR).
    pub image: PathBuf,
    /// Output: a .ktx2 or .dds file, or a folder (trailing slash, existing folder, or no
    /// extension) that receives level_00.png, level_01.png, …
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// Treat colour as sRGB-encoded (filtered in linear light, written as sRGB).
    #[arg(long, conflicts_with = "linear")]
    pub srgb: bool,
    /// Treat colour as linear data. Without --srgb/--linear: the file's own declaration, else
    /// sRGB for 8-bit images and linear for 16-bit and EXR; normal maps are always linear.
    #[arg(long)]
    pub linear: bool,
    /// Mip-chain options.
    #[command(flatten)]
    pub mip: MipArgs,
    /// --quiet, --json, --report (the summary lists every level).
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Where the chain goes.
enum Output {
    Folder(PathBuf),
    Texture(PathBuf),
}

fn output_kind(path: &Path) -> Result<Output, CliError> {
    let text = path.to_string_lossy();
    let ext = path.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase());
    if text.ends_with('/') || text.ends_with(std::path::MAIN_SEPARATOR) || path.is_dir() || ext.is_none() {
        return Ok(Output::Folder(path.to_path_buf()));
    }
    match ext.as_deref() {
        Some("ktx2") | Some("dds") => Ok(Output::Texture(path.to_path_buf())),
        Some(other) => Err(CliError::file(
            path,
            format!("unsupported output extension '.{other}' (use .ktx2, .dds or a folder)"),
        )),
        None => unreachable!("handled above"),
    }
}

/// The colour space to read the image in: flags first, then what the file says.
pub fn choose_space(
    srgb: bool,
    linear: bool,
    normal_map: bool,
    info: &kiln_bake::io::image::ImageFileInfo,
) -> ColorSpace {
    if srgb {
        ColorSpace::Srgb
    } else if linear || normal_map {
        ColorSpace::Linear
    } else if let Some(s) = info.declared_space {
        s
    } else if info.bit_depth > 8 {
        ColorSpace::Linear
    } else {
        ColorSpace::Srgb
    }
}

/// The uncompressed texture format for a chain of `channels`-channel levels in `space` written
/// to a DDS/KTX2 file.
fn texture_format(channels: u32, space: ColorSpace, float_source: bool, dds: bool) -> TextureFormat {
    if float_source {
        return TextureFormat::Rgba32F;
    }
    match channels {
        // DXGI has no sRGB R8: an sRGB gray image goes to RGBA8 in DDS.
        1 if !(dds && space == ColorSpace::Srgb) => TextureFormat::R8,
        _ => TextureFormat::Rgba8,
    }
}

/// A chain from the 8-bit or the float pipeline.
enum Chain {
    Eight(MipChain8),
    Float(MipChain),
}

impl Chain {
    fn stats(&self) -> &[MipLevelStats] {
        match self {
            Chain::Eight(c) => &c.stats,
            Chain::Float(c) => &c.stats,
        }
    }

    /// (channels, colour space) of level 0, (width, height) of the last level.
    fn shape(&self) -> ((u32, ColorSpace), (u32, u32)) {
        match self {
            Chain::Eight(c) => {
                let (f, l) = (&c.levels[0], c.levels.last().unwrap_or(&c.levels[0]));
                ((f.channels, f.color_space), (l.width, l.height))
            }
            Chain::Float(c) => {
                let (f, l) = (&c.levels[0], c.levels.last().unwrap_or(&c.levels[0]));
                ((f.channels, f.color_space), (l.width, l.height))
            }
        }
    }
}

/// Runs `kiln mips`.
pub fn run(args: Args) -> Result<(), CliError> {
    let start = std::time::Instant::now();
    let output = output_kind(&args.output)?;
    let options: MipOptions = args.mip.options();
    let (mut pixels, info) = read_pixels(&args.image, ColorSpace::Linear)?;
    let space = choose_space(args.srgb, args.linear, options.normal_map, &info);
    if options.normal_map && args.srgb {
        return Err(CliError::file(
            &args.image,
            "--normal-map and --srgb contradict: normal maps are linear data",
        ));
    }
    // The reader only labels the data; relabel it with the chosen space.
    let space = if info.format == "exr" { ColorSpace::Linear } else { space };
    pixels.set_color_space(space);
    let (width, height, channels) = pixels.dims();
    let mask = args.mip.load_mask(width, height)?;
    let bad = |e| match e {
        kiln_bake::Error::Invalid(m) => CliError::file(&args.image, m),
        other => CliError::Bake(other),
    };
    let chain = match pixels {
        Pixels::Eight(image) => Chain::Eight(generate_mips8(image, &options, mask.as_ref()).map_err(bad)?),
        Pixels::Float(image) => {
            Chain::Float(generate_mips_owned(image, &options, mask.as_ref()).map_err(bad)?)
        }
    };
    let levels = chain.stats().len();
    let ((level0_channels, level0_space), last) = chain.shape();
    let written = match &output {
        Output::Folder(dir) => {
            write_folder(dir, &chain, if info.bit_depth > 8 { BitDepth::Sixteen } else { BitDepth::Eight })?
        }
        Output::Texture(path) => {
            let dds = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("dds"));
            let format = texture_format(level0_channels, level0_space, info.format == "exr", dds);
            let format = if options.normal_map && channels == 2 { TextureFormat::Rg8 } else { format };
            let tex = match &chain {
                Chain::Eight(c) => Texture::from_images8(&c.levels, format),
                Chain::Float(c) => Texture::from_images(&c.levels, format),
            }
            .map_err(|e| match e {
                kiln_bake::Error::Invalid(m) => CliError::file(path, m),
                other => CliError::Bake(other),
            })?;
            tex.write(path)?;
            format!("{} {}", format.name(), if tex.srgb { "sRGB" } else { "linear" })
        }
    };
    let (wrap_u, wrap_v) = options.resolved_wrap();
    let summary = serde_json::json!({
        "input": args.image.display().to_string(),
        "output": args.output.display().to_string(),
        "width": width,
        "height": height,
        "channels": channels,
        "color_space": if space == ColorSpace::Srgb { "srgb" } else { "linear" },
        "options": options,
        "wrap_u": wrap_u,
        "wrap_v": wrap_v,
        "coverage_mask": args.mip.coverage_mask.as_ref().map(|p| p.display().to_string()),
        "written": written,
        "levels": chain.stats(),
        "seconds": start.elapsed().as_secs_f64(),
    });
    args.common.finish(&summary, || {
        println!(
            "{}: {} levels {}x{} → {}x{}, {} filter, wrap {}/{}, {} ({written})",
            args.output.display(),
            levels,
            width,
            height,
            last.0,
            last.1,
            options.filter,
            wrap_u,
            wrap_v,
            if space == ColorSpace::Srgb { "sRGB" } else { "linear" },
        )
    })
}

/// Encodes every level first, then writes them, so a failed encode leaves no files behind.
fn write_folder(dir: &Path, chain: &Chain, depth: BitDepth) -> Result<String, CliError> {
    let (encoded, depth): (Vec<Vec<u8>>, BitDepth) = match chain {
        Chain::Eight(c) => (c.levels.iter().map(encode_png8).collect::<Result<_, _>>()?, BitDepth::Eight),
        Chain::Float(c) => (c.levels.iter().map(|l| encode_png(l, depth)).collect::<Result<_, _>>()?, depth),
    };
    std::fs::create_dir_all(dir).map_err(|e| CliError::file(dir, format!("cannot create folder: {e}")))?;
    for (k, bytes) in encoded.iter().enumerate() {
        kiln_bake::io::write_atomic(&dir.join(format!("level_{k:02}.png")), bytes)?;
    }
    Ok(format!("{} PNG files, {}-bit", encoded.len(), if depth == BitDepth::Sixteen { 16 } else { 8 }))
}
