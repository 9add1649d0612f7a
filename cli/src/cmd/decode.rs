//! `kiln decode <in.dds|in.ktx2> -o <out.png|out.exr> [--level N]`: decode one level of a
//! texture to an image with kiln's bit-exact decoders ([`kiln::tools::decode`]).
//!
//! Channels written: BC4/R8 gray; BC5/RG8 RGB with B = 0 (as texture2ddecoder and D3D return
//! them); everything else RGBA. sRGB textures give PNGs tagged sRGB. RGBA32F levels are best
//! written as `.exr` (a PNG clamps to [0, 1]).

use crate::cmd::common::CommonArgs;
use crate::error::CliError;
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
    let s = kiln::tools::decode::run(&args.input, &args.output, args.level)?;
    args.common.finish(&s, || {
        println!(
            "{}: level {} of {} ({} {}x{}) decoded",
            args.output.display(),
            args.level,
            args.input.display(),
            s.format,
            s.width,
            s.height
        )
    })
}
