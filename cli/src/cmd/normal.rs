//! `kiln normal --low <low> --high <high> -o <normal.png>`: bake a tangent-space (or
//! object-space) normal map of a high-poly mesh onto a low-poly mesh's UVs, with optional height
//! map, miss mask and JSON report. The work is [`kiln::tools::normal`].

use crate::cmd::common::{CommonArgs, MemoryArgs};
use crate::error::CliError;
use clap::builder::TypedValueParser as _;
use kiln_bake::normal::{HitSelection, NormalBakeOptions, RayNormals};
use std::path::PathBuf;

/// Arguments of `kiln normal`.
#[derive(clap::Args)]
#[command(override_usage = "kiln normal [OPTIONS] --low <LOW> --high <HIGH> -o <OUT>")]
pub struct Args {
    /// Low-poly mesh with UVs (.glb, .gltf, .obj); normals and MikkTSpace tangents are computed
    /// when absent.
    #[arg(long)]
    pub low: PathBuf,
    /// High-poly mesh (any topology, no UVs needed).
    #[arg(long)]
    pub high: PathBuf,
    /// Output normal map (.png, or .exr for float).
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// Map width and height in texels.
    #[arg(long, default_value_t = 1024)]
    pub resolution: u32,
    /// Bits per channel of PNG output.
    #[arg(long, default_value_t = 8, value_parser = clap::builder::PossibleValuesParser::new(["8", "16"]).map(|s| s.parse::<u32>().unwrap_or(8)))]
    pub bits: u32,
    /// Ray window in front of the low surface, world units (default: 2.5% of the low mesh's
    /// bounding-box diagonal).
    #[arg(long)]
    pub max_front: Option<f32>,
    /// Ray window behind the low surface, world units (default: as --max-front).
    #[arg(long)]
    pub max_back: Option<f32>,
    /// Cage mesh (the low mesh pushed outward, same triangles): rays start on it toward the low
    /// surface.
    #[arg(long)]
    pub cage: Option<PathBuf>,
    /// Store green as +Y down (DirectX / Unreal) instead of +Y up (OpenGL / glTF).
    #[arg(long)]
    pub y_down: bool,
    /// Samples per texel (N×N grid, averaged).
    #[arg(long, default_value_t = 1, value_parser = clap::builder::PossibleValuesParser::new(["1", "4", "9", "16"]).map(|s| s.parse::<u32>().unwrap_or(1)))]
    pub samples_per_texel: u32,
    /// Bake object-space (world) normals instead of tangent-space ones.
    #[arg(long)]
    pub object_space: bool,
    /// Also write a height map (.exr: signed distance from the low surface to the hit along
    /// the normal, world units).
    #[arg(long)]
    pub height: Option<PathBuf>,
    /// Also write the miss mask (.png, 8-bit gray: fraction of each texel's samples that missed).
    #[arg(long)]
    pub miss_mask: Option<PathBuf>,
    /// Dilation margin in texels (as `kiln ao` and the configs' `dilate`).
    #[arg(long, default_value_t = kiln::config::DEFAULT_DILATE)]
    pub dilate: u32,
    /// Each low object only sees high objects with the same base name (`bolt_low` ↔ `bolt_high`).
    #[arg(long)]
    pub match_by_name: bool,
    /// Rays pass through high-poly faces seen from behind.
    #[arg(long)]
    pub ignore_backfaces: bool,
    /// Which hit a ray keeps.
    #[arg(long, value_enum, default_value_t)]
    pub hit: HitSelection,
    /// Which low normal the rays follow (ignored with --cage).
    #[arg(long, value_enum, default_value_t)]
    pub ray_normals: RayNormals,
    /// Colour of texels where every sample missed, as `r,g,b` (0-255) or `#rrggbb`; default:
    /// keep the low normal.
    #[arg(long)]
    pub miss_color: Option<String>,
    /// --max-memory.
    #[command(flatten)]
    pub memory: MemoryArgs,
    /// --quiet, --json, --report.
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `kiln normal`.
pub fn run(args: Args) -> Result<(), CliError> {
    let miss_color = args.miss_color.as_deref().map(kiln::tools::normal::parse_color).transpose()?;
    let options = NormalBakeOptions {
        width: args.resolution,
        height: args.resolution,
        max_front: args.max_front,
        max_back: args.max_back.or(args.max_front),
        y_down: args.y_down,
        samples_per_texel: args.samples_per_texel,
        object_space: args.object_space,
        height_map: args.height.is_some(),
        match_by_name: args.match_by_name,
        ignore_backfaces: args.ignore_backfaces,
        hit_selection: args.hit,
        ray_normals: args.ray_normals,
        miss_color,
        dilate: args.dilate,
    };
    let request = kiln::tools::normal::Request {
        low: args.low.clone(),
        high: args.high.clone(),
        cage: args.cage.clone(),
        output: args.output.clone(),
        height: args.height.clone(),
        miss_mask: args.miss_mask.clone(),
        bits: args.bits,
        options,
        max_memory: args.memory.limit()?,
    };
    let report = kiln::tools::normal::run(&request)?;
    args.common.finish(&report, || {
        let s = &report.stats;
        println!(
            "kiln normal: {} {}x{} {} space, {} texels, {} missed ({:.3}%), {} spp, window +{:.4}/-{:.4} ({}), {:.3} s",
            args.output.display(),
            s.width,
            s.height,
            s.space,
            s.texels_baked,
            s.texels_missed,
            s.miss_percent,
            s.samples_per_texel,
            s.max_front,
            s.max_back,
            s.window_source,
            s.bake_seconds
        )
    })
}
