//! `kiln decode <in.dds|in.ktx2> -o <out.png|out.exr> [--level N]`: decode one level of a
//! texture to an image with kiln's bit-exact decoders.
//!
//! Channels written: BC4/R8 gray; BC5/RG8 RGB with B = 0 (as texture2ddecoder and D3D return
//! them); everything else RGBA. sRGB textures give PNGs tagged sRGB. RGBA32F levels are best
//! written as `.exr` (a PNG clamps to [0, 1]).

use crate::cmd::common::CommonArgs;
use crate::error::CliError;
use kiln_bake::image::Image;
use kiln_bake::io::image::{write_image, BitDepth};
use kiln_bake::texture::Texture;
use std::path::PathBuf;

/// Arguments of `kiln decode`.
#[derive(clap::Args)]
#[command(override_usage = "kiln decode [OPTIONS] <INPUT> -o <OUT>")]
pub struct Args {
    /// The texture (.dds or .ktx2).
    pub input: PathBuf,
    /// The output image (.png or .exr).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// Mip level to decode (0 = largest).
    #[arg(long, default_value_t = 0)]
    pub level: usize,
    /// --quiet, --json, --report.
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `kiln decode`.
pub fn run(args: Args) -> Result<(), CliError> {
    let tex = Texture::read(&args.input)?;
    if args.level >= tex.levels.len() {
        return Err(CliError::file(
            &args.input,
            format!("--level {}: the texture has {} level(s)", args.level, tex.levels.len()),
        ));
    }
    let img = tex.level_image(args.level).map_err(|e| CliError::file(&args.input, e))?;
    let img = if img.channels == 2 {
        // R, G are two data channels, not gray + alpha: write RGB with B = 0.
        let data = img.data.chunks_exact(2).flat_map(|p| [p[0], p[1], 0.0]).collect();
        Image { channels: 3, data, ..img }
    } else {
        img
    };
    write_image(&args.output, &img, BitDepth::Eight)?;
    let summary = serde_json::json!({
        "input": args.input.display().to_string(),
        "output": args.output.display().to_string(),
        "format": tex.format,
        "srgb": tex.srgb,
        "level": args.level,
        "levels": tex.levels.len(),
        "width": img.width,
        "height": img.height,
        "channels": img.channels,
    });
    args.common.finish(&summary, || {
        println!(
            "{}: level {} of {} ({} {}x{}) decoded",
            args.output.display(),
            args.level,
            args.input.display(),
            tex.format,
            img.width,
            img.height
        )
    })
}
