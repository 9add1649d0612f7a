//! `kiln mips <image> -o <out.ktx2|out.dds|out-dir/>`: builds the full mip chain of an image
//! (see `kiln_bake::mip`) and writes it as an uncompressed DDS/KTX2 texture or as one PNG per
//! level (`level_00.png`, `level_01.png`, …) in a folder. The work is [`kiln::tools::mips`].
//!
//! 8-bit PNG and JPEG inputs run the 8-bit chain ([`kiln_bake::mip::generate_mips8`]: the bytes
//! the float chain would give, without its float copies); 16-bit PNG and EXR the float chain.

use super::common::CommonArgs;
use super::mip_args::MipArgs;
use crate::error::CliError;
use kiln_bake::image::ColorSpace;
use std::path::PathBuf;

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

/// Runs `kiln mips`.
pub fn run(args: Args) -> Result<(), CliError> {
    let request = kiln::tools::mips::Request {
        image: args.image.clone(),
        output: args.output.clone(),
        srgb: args.srgb,
        linear: args.linear,
        options: args.mip.options(),
        coverage_mask: args.mip.coverage_mask.clone(),
    };
    let s = kiln::tools::mips::run(&request)?;
    args.common.finish(&s.report, || {
        println!(
            "{}: {} levels {}x{} → {}x{}, {} filter, wrap {}/{}, {} ({})",
            args.output.display(),
            s.levels,
            s.width,
            s.height,
            s.last.0,
            s.last.1,
            request.options.filter,
            s.wrap.0,
            s.wrap.1,
            if s.space == ColorSpace::Srgb { "sRGB" } else { "linear" },
            s.written,
        )
    })
}
