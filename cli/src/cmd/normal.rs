//! `kiln normal --low <low> --high <high> -o <normal.png>`: bake a tangent-space (or
//! object-space) normal map of a high-poly mesh onto a low-poly mesh's UVs, with optional height
//! map, miss mask and JSON report. The algorithm is `kiln_bake::normal`.

use crate::cmd::common::{CommonArgs, MemoryArgs};
use crate::error::CliError;
use clap::builder::TypedValueParser as _;
use kiln_bake::image::Image;
use kiln_bake::io::image::{encode_exr, encode_png, BitDepth};
use kiln_bake::io::mesh::read_mesh;
use kiln_bake::normal::{bake_normal_map, HitSelection, NormalBakeOptions, NormalBakeStats, RayNormals};
use std::path::{Path, PathBuf};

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
    /// Dilation margin in texels.
    #[arg(long, default_value_t = 16)]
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

/// Parses `r,g,b` (0-255 each) or `#rrggbb` into [0, 1] components.
fn parse_color(s: &str) -> Result<[f32; 3], String> {
    let bad = || format!("--miss-color: '{s}' is not r,g,b (0-255) or #rrggbb");
    let bytes: Vec<u8> = if let Some(hex) = s.strip_prefix('#') {
        if hex.len() != 6 || !hex.is_ascii() {
            return Err(bad());
        }
        (0..3)
            .map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16))
            .collect::<Result<_, _>>()
            .map_err(|_| bad())?
    } else {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(bad());
        }
        parts.iter().map(|p| p.parse::<u8>()).collect::<Result<_, _>>().map_err(|_| bad())?
    };
    Ok([bytes[0] as f32 / 255.0, bytes[1] as f32 / 255.0, bytes[2] as f32 / 255.0])
}

fn encode_for(path: &Path, image: &Image, depth: BitDepth, allowed: &[&str]) -> Result<Vec<u8>, CliError> {
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if !allowed.contains(&ext.as_str()) {
        return Err(CliError::file(
            path,
            format!("unsupported extension '.{ext}' here (use {})", allowed.join(" or ")),
        ));
    }
    Ok(if ext == "exr" { encode_exr(image)? } else { encode_png(image, depth)? })
}

/// The report written by `--report`.
#[derive(serde::Serialize)]
struct Report<'a> {
    command: &'static str,
    low: String,
    high: String,
    cage: Option<String>,
    output: String,
    height_map: Option<String>,
    miss_mask: Option<String>,
    bits: u32,
    /// Geometry problems of the low mesh: zero-area triangles get no texels
    /// (`skipped_low_triangles`); the tangent generator's repairs are in `tangents_generated`.
    low_geometry: crate::geometry::GeometryReport,
    /// Geometry problems of the high mesh: zero-area triangles are never hit; rays are
    /// two-sided unless `--ignore-backfaces`, so flipped faces still give their normal.
    high_geometry: crate::geometry::GeometryReport,
    #[serde(flatten)]
    stats: &'a NormalBakeStats,
}

/// Runs `kiln normal`.
pub fn run(args: Args) -> Result<(), CliError> {
    let miss_color = args.miss_color.as_deref().map(parse_color).transpose().map_err(CliError::Usage)?;
    for (flag, v) in [("--max-front", args.max_front), ("--max-back", args.max_back)] {
        if let Some(v) = v {
            if !(v.is_finite() && v >= 0.0) {
                return Err(CliError::Usage(format!("{flag}: must be a finite distance >= 0 (got {v})")));
            }
        }
    }
    if args.resolution == 0 || args.resolution > kiln_bake::raster::MAX_RESOLUTION {
        return Err(CliError::Usage(format!(
            "--resolution: {} is out of range (1..={})",
            args.resolution,
            kiln_bake::raster::MAX_RESOLUTION
        )));
    }
    let max_memory = args.memory.limit()?;
    let low = read_mesh(&args.low)?;
    if low.uvs.is_none() {
        return Err(CliError::file(&args.low, "the low mesh has no UVs (run `kiln atlas` first)"));
    }
    let high = read_mesh(&args.high)?;
    let cage = match &args.cage {
        Some(p) => {
            let c = read_mesh(p)?;
            if c.indices.len() != low.indices.len() {
                return Err(CliError::file(
                    p,
                    format!(
                        "the cage has {} triangles but the low mesh has {}: a cage must be the low mesh pushed outward",
                        c.indices.len(),
                        low.indices.len()
                    ),
                ));
            }
            Some(c)
        }
        None => None,
    };
    let bits =
        if args.output.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr")) { 32 } else { args.bits };
    let need = crate::memory::normal_map(
        &low,
        &high,
        cage.is_some(),
        args.resolution,
        args.resolution,
        args.samples_per_texel,
        args.height.is_some(),
        bits,
    );
    crate::memory::check(
        &args.low,
        &format!("a {r}x{r} normal bake", r = args.resolution),
        need,
        max_memory,
    )?;
    let max_back = args.max_back.or(args.max_front);
    if args.cage.is_none() && args.max_front == Some(0.0) && max_back == Some(0.0) {
        return Err(CliError::Usage("--max-front/--max-back: the ray window is empty".into()));
    }
    let opts = NormalBakeOptions {
        width: args.resolution,
        height: args.resolution,
        max_front: args.max_front,
        max_back,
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
    let baked =
        bake_normal_map(&low, &high, cage.as_ref(), &opts).map_err(|e| CliError::file(&args.low, e))?;
    let depth = if args.bits == 16 { BitDepth::Sixteen } else { BitDepth::Eight };

    // Encode everything first, then write: a failure leaves no output at all.
    let mut files: Vec<(&Path, Vec<u8>)> =
        vec![(&args.output, encode_for(&args.output, &baked.normal, depth, &["png", "exr"])?)];
    if let (Some(p), Some(h)) = (&args.height, &baked.height) {
        files.push((p, encode_for(p, h, depth, &["exr"])?));
    }
    if let Some(p) = &args.miss_mask {
        files.push((p, encode_for(p, &baked.miss_mask, BitDepth::Eight, &["png"])?));
    }
    for (path, bytes) in &files {
        kiln_bake::io::write_atomic(path, bytes)?;
    }
    let s = &baked.stats;
    let show = |p: &Option<PathBuf>| p.as_ref().map(|p| p.display().to_string());
    let report = Report {
        command: "normal",
        low: args.low.display().to_string(),
        high: args.high.display().to_string(),
        cage: show(&args.cage),
        output: args.output.display().to_string(),
        height_map: show(&args.height),
        miss_mask: show(&args.miss_mask),
        bits: args.bits,
        low_geometry: crate::geometry::survey(&low),
        high_geometry: crate::geometry::survey(&high),
        stats: s,
    };
    args.common.finish(&report, || {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_parse_both_ways_and_reject_junk() {
        assert_eq!(parse_color("255,0,0").unwrap(), [1.0, 0.0, 0.0]);
        assert_eq!(parse_color("#00ff00").unwrap(), [0.0, 1.0, 0.0]);
        assert!(parse_color("256,0,0").is_err());
        assert!(parse_color("#12345").is_err());
        assert!(parse_color("red").is_err());
    }
}
