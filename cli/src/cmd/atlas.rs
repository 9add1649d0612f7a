//! `kiln atlas <mesh> -o <out.glb|out.obj>`: unwrap a mesh into a texture atlas (kiln-atlas) and
//! write it with the new UVs as TEXCOORD_0, or as TEXCOORD_1 (`--uv-set 1`, lightmaps) keeping the
//! original TEXCOORD_0. Vertices are split along chart seams; faces keep their order (and names).
//! The work is [`kiln::tools::atlas`].

use crate::cmd::common::CommonArgs;
use crate::error::CliError;
use kiln::uv_atlas::UvSet;
use kiln_atlas::AtlasOptions;
use std::path::PathBuf;

/// Arguments of `kiln atlas`.
#[derive(clap::Args)]
#[command(override_usage = "kiln atlas [OPTIONS] <MESH> -o <OUT>")]
pub struct Args {
    /// The mesh to unwrap (.obj, .gltf, .glb).
    pub mesh: PathBuf,
    /// Output mesh (.glb, or .obj for `--uv-set 0`).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// Atlas side in texels (the atlas is exactly this square).
    #[arg(long, default_value_t = 1024)]
    pub resolution: u32,
    /// Minimum distance in texels between charts and from charts to the border.
    #[arg(long, default_value_t = 4)]
    pub padding: u32,
    /// Texel density in texels per mesh unit (default: the largest that fits the resolution).
    #[arg(long)]
    pub texels_per_unit: Option<f64>,
    /// Which UV set receives the atlas: 0 = TEXCOORD_0, 1 = TEXCOORD_1 (keeps TEXCOORD_0).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u8).range(0..=1))]
    pub uv_set: u8,
    /// Align charts to 4×4 texel blocks so no BC block holds two charts (default true, as
    /// `atlas.block_align`; `--block-align false` packs them tighter).
    #[arg(long, default_value_t = true, num_args = 0..=1, default_missing_value = "true", action = clap::ArgAction::Set)]
    pub block_align: bool,
    /// Keep the input's UV islands (TEXCOORD_0) and only rescale, rotate and repack them.
    #[arg(long)]
    pub repack: bool,
    /// Also write a picture of the layout (PNG, `resolution` square).
    #[arg(long)]
    pub preview: Option<PathBuf>,
    /// --quiet, --json, --report.
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `kiln atlas`.
pub fn run(args: Args) -> Result<(), CliError> {
    let request = kiln::tools::atlas::Request {
        mesh: args.mesh.clone(),
        output: args.output.clone(),
        options: AtlasOptions {
            resolution: args.resolution,
            padding: args.padding,
            texels_per_unit: args.texels_per_unit,
            block_align: args.block_align,
            repack: args.repack,
            ..AtlasOptions::default()
        },
        uv_set: if args.uv_set == 1 { UvSet::Second } else { UvSet::Replace },
        preview: args.preview.clone(),
    };
    let summary = kiln::tools::atlas::run(&request)?;
    let s = &summary.stats;
    args.common.finish(&summary.report, || {
        println!(
        "kiln atlas: {}: {} charts, utilization {:.3} at {}², L2 stretch {:.4}, seam ratio {:.3}, {} vertices ({:.2}× input), {} overlaps, {:.2} s -> {}",
        args.mesh.display(),
        s.charts,
        s.utilization,
        summary.resolution,
        s.stretch.l2,
        s.seam_ratio,
        s.output_vertices,
        s.output_vertices as f64 / s.input_vertices.max(1) as f64,
        s.overlapping_pairs,
        s.timings.total_s,
            args.output.display()
        )
    })
}
