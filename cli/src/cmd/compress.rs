//! `kiln compress <image> -o <out.dds|out.ktx2> --format bc1|bc3|bc4|bc5|bc7`: block-compress
//! an image (optionally its whole mip chain) into a DDS or KTX2 file.
//!
//! Colour space: BC1/BC3/BC7 default to sRGB (the albedo case) unless the PNG declares linear
//! gamma or `--linear` is given; BC4/BC5 are data formats and always linear. The encoders
//! minimise error in the stored encoding (sRGB-encoded values for `_SRGB` formats).
//! The summary and `--report` give `encode_seconds` (encoders only, no file IO or mips) and the
//! PSNR of level 0 against the source per channel (kiln's decoder, 8-bit). The work is
//! [`kiln::tools::compress`].

use crate::cmd::common::CommonArgs;
use crate::cmd::mip_args::MipArgs;
use crate::error::CliError;
use kiln_bake::bc::Quality;
use kiln_bake::texture::TextureFormat;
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
    /// BC6H: the signed format (BC6H_SF16), for values below zero.
    #[arg(long)]
    pub signed: bool,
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

/// Runs `kiln compress`.
pub fn run(args: Args) -> Result<(), CliError> {
    let (format, quality) = (args.format, args.quality);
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
    let request = kiln::tools::compress::Request {
        input: args.input.clone(),
        output: args.output.clone(),
        format,
        quality,
        srgb: args.srgb,
        linear: args.linear,
        alpha_cutoff: args.alpha_cutoff,
        mips: args.mips,
        mip: args.mip.options(),
        coverage_mask: args.mip.coverage_mask.clone(),
        signed: args.signed,
    };
    let report = kiln::tools::compress::run(&request)?;
    if !args.common.quiet {
        for note in &report.notes {
            eprintln!("kiln: note: {note}");
        }
        for w in &report.warnings {
            eprintln!("kiln: warning: {w}");
        }
    }
    args.common.finish(&report, || {
        if let (Some(hdr), Some(replaced)) = (&report.hdr, &report.replaced) {
            let db = |k: &str| hdr.tone_mapped_psnr_db[k].map_or("lossless".to_string(), |p| format!("{p:.2} dB"));
            println!(
                "{}: {} {} {}x{}, {} level(s), {} bytes, RMSLE {:.5}, PSNR {} / {} / {} at -4/0/+4 EV, max rel. error {:.4}, {} value(s) replaced, encoded in {:.3} s ({:.2} Mpix/s)",
                args.output.display(),
                report.format,
                quality.name(),
                report.width,
                report.height,
                report.levels,
                report.bytes,
                hdr.rmsle,
                db("-4ev"),
                db("+0ev"),
                db("+4ev"),
                hdr.max_relative_error,
                replaced.total(),
                report.encode_seconds,
                report.megapixels_per_second
            );
            return;
        }
        let db = report.psnr.map_or("lossless".to_string(), |p| format!("{p:.2} dB"));
        println!(
            "{}: {} {}{} {}x{}, {} level(s), {} bytes, PSNR {db}, encoded in {:.3} s ({:.2} Mpix/s)",
            args.output.display(),
            format,
            quality.name(),
            if report.srgb { " sRGB" } else { "" },
            report.width,
            report.height,
            report.levels,
            report.bytes,
            report.encode_seconds,
            report.megapixels_per_second
        )
    })
}
