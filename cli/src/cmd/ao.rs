//! `kiln ao <mesh-with-uvs> -o <ao.png|ao.exr>`: bake ambient occlusion into a texture (or, with
//! `--per-vertex`, into the COLOR_0 of a glb). The work is [`kiln::tools::ao`].

use crate::cmd::common::{CommonArgs, MemoryArgs};
use crate::error::CliError;
use crate::progress::BarMeter;
use std::path::PathBuf;

/// Arguments of `kiln ao`.
#[derive(clap::Args)]
#[command(override_usage = "kiln ao [OPTIONS] <MESH> -o <OUT>")]
pub struct Args {
    /// The mesh to bake (glTF/glb or OBJ), with UVs unless `--per-vertex`.
    pub mesh: PathBuf,
    /// Output: `.png` or `.exr` (linear AO, 1 = unoccluded); `.glb` with `--per-vertex`.
    #[arg(short, long, value_name = "OUT")]
    pub output: PathBuf,
    /// Texture width and height in texels.
    #[arg(long, default_value_t = 1024)]
    pub resolution: u32,
    /// PNG bits per channel (EXR is always 32-bit float); 8 as `kiln normal` and `output.bits`.
    #[arg(long, default_value_t = 8, value_parser = parse_bits)]
    pub bits: u8,
    /// Rays per texel (or vertex); the maximum with adaptive sampling.
    #[arg(long, default_value_t = 256)]
    pub samples: u32,
    /// Adaptive sampling: a texel stops once its estimated RMS error (AO units) is at most this;
    /// `0` traces `--samples` rays everywhere.
    #[arg(long, default_value_t = kiln_bake::ao::DEFAULT_NOISE_THRESHOLD)]
    pub noise_threshold: f32,
    /// Shadow-terminator offset (Cycles' Geometry Offset): on smooth-shaded triangles, rays
    /// leaving at grazing angles (cosine to the normal below about this) start from the smooth
    /// surface the vertex normals describe instead of the flat facet; `0` turns it off.
    #[arg(long, default_value_t = kiln_bake::ao::DEFAULT_TERMINATOR_OFFSET)]
    pub terminator_offset: f32,
    /// AO distance in world units: farther hits do not occlude (default: a quarter of the mesh's
    /// bounding-box diagonal).
    #[arg(long)]
    pub max_distance: Option<f32>,
    /// More meshes that cast occlusion but are not baked.
    #[arg(long, num_args = 1..)]
    pub occluders: Vec<PathBuf>,
    /// Trace AO from this high-poly mesh: per texel at the point the normal baker's ray (default
    /// window, 2.5% of the diagonal each way) finds, about the high mesh's normal, against the
    /// high mesh and the occluders.
    #[arg(long, value_name = "MESH")]
    pub high: Option<PathBuf>,
    /// Texels of dilation around the charts.
    #[arg(long, default_value_t = kiln::config::DEFAULT_DILATE)]
    pub dilate: u32,
    /// Bake AO per vertex into the COLOR_0 of a glb instead of a texture.
    #[arg(long)]
    pub per_vertex: bool,
    /// --max-memory.
    #[command(flatten)]
    pub memory: MemoryArgs,
    /// --quiet, --json, --report.
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `kiln ao`.
pub fn run(args: Args) -> Result<(), CliError> {
    let request = kiln::tools::ao::Request {
        mesh: args.mesh.clone(),
        output: args.output.clone(),
        resolution: args.resolution,
        bits: args.bits,
        samples: args.samples,
        noise_threshold: args.noise_threshold,
        terminator_offset: args.terminator_offset,
        max_distance: args.max_distance,
        occluders: args.occluders.clone(),
        high: args.high.clone(),
        dilate: args.dilate,
        per_vertex: args.per_vertex,
        max_memory: args.memory.limit()?,
    };
    let report = kiln::tools::ao::run(&request, &BarMeter::new("ao", args.common.no_progress()))?;
    args.common.finish(&report, || {
        println!(
            "{}: AO {} -> {}: {} rays in {:.2} s ({:.1} Mrays/s), mean AO {:.3}",
            args.mesh.display(),
            report.mode,
            args.output.display(),
            report.rays,
            report.bake_seconds,
            report.mrays_per_second,
            report.mean_ao
        )
    })
}

/// `--bits`: 8 or 16.
fn parse_bits(s: &str) -> Result<u8, String> {
    match s {
        "8" => Ok(8),
        "16" => Ok(16),
        _ => Err(format!("'{s}' is not 8 or 16")),
    }
}
