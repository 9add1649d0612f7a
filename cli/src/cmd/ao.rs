//! `kiln ao <mesh-with-uvs> -o <ao.png|ao.exr>`: bake ambient occlusion into a texture (or, with
//! `--per-vertex`, into the COLOR_0 of a glb).

use crate::cmd::common::{CommonArgs, MemoryArgs};
use crate::error::CliError;
use crate::geometry::{self, GeometryReport};
use crate::memory;
use crate::progress;
use kiln_bake::ao::{bake_ao_map, bake_ao_vertices, AoSettings};
use kiln_bake::io::gltf::MeshExtras;
use kiln_bake::io::image::{write_image, BitDepth};
use kiln_bake::io::mesh::{read_mesh, write_mesh};
use kiln_bake::Mesh;
use std::path::PathBuf;
use std::time::Instant;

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
    /// PNG bits per channel (EXR is always 32-bit float).
    #[arg(long, default_value_t = 16, value_parser = parse_bits)]
    pub bits: u8,
    /// Rays per texel (or vertex); the maximum with adaptive sampling.
    #[arg(long, default_value_t = 256)]
    pub samples: u32,
    /// Adaptive sampling: a texel stops once its estimated RMS error (AO units) is at most this;
    /// `0` traces `--samples` rays everywhere.
    #[arg(long, default_value_t = kiln_bake::ao::DEFAULT_NOISE_THRESHOLD)]
    pub noise_threshold: f32,
    /// AO distance in world units: farther hits do not occlude (default: a quarter of the mesh's
    /// bounding-box diagonal).
    #[arg(long)]
    pub max_distance: Option<f32>,
    /// More meshes that cast occlusion but are not baked.
    #[arg(long, num_args = 1..)]
    pub occluders: Vec<PathBuf>,
    /// Texels of dilation around the charts.
    #[arg(long, default_value_t = 8)]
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

/// The `--report` JSON.
#[derive(serde::Serialize)]
struct Report {
    input: String,
    output: String,
    mode: &'static str,
    resolution: Option<u32>,
    samples: u32,
    /// Adaptive sampling's threshold (0 = off).
    noise_threshold: f32,
    max_distance: f32,
    occluders: Vec<String>,
    triangles: u64,
    texels: u64,
    rays: u64,
    /// Rays per baked texel (or vertex), on average: `samples` without adaptive sampling.
    mean_rays_per_texel: f64,
    /// BVH build + rasterization + rays + dilation: what Blender's bake operator time covers.
    bake_seconds: f64,
    bvh_seconds: f64,
    trace_seconds: f64,
    dilate_seconds: f64,
    mrays_per_second: f64,
    mean_ao: f64,
    /// Triangles the rasterizer left out of the map (zero area in 3D or in UV, UVs out of range).
    skipped_triangles: usize,
    /// Geometry problems of the baked mesh: zero-area triangles neither receive nor cast
    /// occlusion; open, non-manifold and inconsistently wound edges bake as they are (rays are
    /// two-sided).
    geometry: GeometryReport,
    /// The same counts summed over the occluders (absent without occluders).
    #[serde(skip_serializing_if = "Option::is_none")]
    occluder_geometry: Option<GeometryReport>,
    total_seconds: f64,
}

/// Runs `kiln ao`.
pub fn run(args: Args) -> Result<(), CliError> {
    let start = Instant::now();
    if args.samples == 0 {
        return Err(CliError::Usage("--samples: must be at least 1".into()));
    }
    if let Some(d) = args.max_distance {
        if d.is_nan() || d <= 0.0 {
            return Err(CliError::Usage(format!("--max-distance: must be positive (got {d})")));
        }
    }
    let t = args.noise_threshold;
    if !(t.is_finite() && (0.0..1.0).contains(&t)) {
        return Err(CliError::Usage(format!("--noise-threshold: must be in [0, 1) (got {t})")));
    }
    let max_memory = args.memory.limit()?;
    let ext = args.output.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match (args.per_vertex, ext.as_str()) {
        (false, "png" | "exr") | (true, "glb") => {}
        (false, _) => return Err(CliError::file(&args.output, "AO maps are written as .png or .exr")),
        (true, _) => return Err(CliError::file(&args.output, "--per-vertex writes a .glb (AO in COLOR_0)")),
    }
    let mesh = read_mesh(&args.mesh)?;
    if mesh.indices.is_empty() {
        return Err(CliError::file(&args.mesh, "mesh has no triangles"));
    }
    if !args.per_vertex && mesh.uvs.is_none() {
        return Err(CliError::file(
            &args.mesh,
            "mesh has no UVs: run `kiln atlas` first, or use --per-vertex",
        ));
    }
    let occluders: Vec<Mesh> = args.occluders.iter().map(|p| read_mesh(p)).collect::<Result<_, _>>()?;
    let occluder_refs: Vec<&Mesh> = occluders.iter().collect();
    let triangles = (mesh.indices.len() + occluders.iter().map(|m| m.indices.len()).sum::<usize>()) as u64;
    let settings = AoSettings {
        samples: args.samples,
        max_distance: args.max_distance,
        dilate: args.dilate,
        noise_threshold: args.noise_threshold,
    };

    let report = if args.per_vertex {
        let need = memory::ao_vertices(&mesh, &occluders);
        memory::check(&args.mesh, "a per-vertex AO bake", need, max_memory)?;
        let bar = progress::bar(mesh.positions.len() as u64, "ao", args.common.no_progress());
        let ao = bake_ao_vertices(&mesh, &occluder_refs, &settings, &|n| bar.inc(n))?;
        bar.finish_and_clear();
        let colors = ao.values.iter().map(|&v| glam::Vec4::new(v, v, v, 1.0)).collect();
        write_mesh(&args.output, &mesh, &MeshExtras { colors: Some(colors), ..Default::default() })?;
        let mean = ao.values.iter().map(|&v| v as f64).sum::<f64>() / ao.values.len().max(1) as f64;
        Report {
            mode: "per_vertex",
            resolution: None,
            max_distance: ao.max_distance,
            texels: 0,
            rays: ao.rays,
            mean_rays_per_texel: ao.rays as f64 / ao.values.len().max(1) as f64,
            bake_seconds: ao.timings.bake_seconds(),
            bvh_seconds: ao.timings.bvh_seconds,
            trace_seconds: ao.timings.trace_seconds,
            dilate_seconds: 0.0,
            mrays_per_second: ao.rays as f64 / ao.timings.trace_seconds.max(1e-9) / 1e6,
            mean_ao: mean,
            skipped_triangles: 0,
            ..report_base(&args, triangles)
        }
    } else {
        if args.resolution == 0 || args.resolution > kiln_bake::raster::MAX_RESOLUTION {
            return Err(CliError::Usage(format!(
                "--resolution: {} is out of range (1..={})",
                args.resolution,
                kiln_bake::raster::MAX_RESOLUTION
            )));
        }
        let bits = if ext == "exr" { 32 } else { args.bits as u32 };
        let need = memory::ao_map(&mesh, &occluders, args.resolution, args.resolution, bits);
        memory::check(&args.mesh, &format!("a {r}x{r} AO bake", r = args.resolution), need, max_memory)?;
        let res = args.resolution;
        let bar = progress::bar(res as u64 * res as u64, "ao", args.common.no_progress());
        let ao = bake_ao_map(&mesh, &occluder_refs, res, res, &settings, &|n| bar.inc(n))
            .map_err(|e| CliError::file(&args.mesh, e))?;
        bar.finish_and_clear();
        let depth = if args.bits == 8 { BitDepth::Eight } else { BitDepth::Sixteen };
        write_image(&args.output, &ao.image, depth)?;
        let (sum, n) = ao
            .baked
            .iter()
            .zip(&ao.image.data)
            .filter(|(b, _)| **b)
            .fold((0.0f64, 0u64), |(s, n), (_, &v)| (s + v as f64, n + 1));
        Report {
            mode: "texture",
            resolution: Some(res),
            max_distance: ao.max_distance,
            texels: ao.texels,
            rays: ao.rays,
            mean_rays_per_texel: ao.rays as f64 / ao.texels.max(1) as f64,
            bake_seconds: ao.timings.bake_seconds(),
            bvh_seconds: ao.timings.bvh_seconds,
            trace_seconds: ao.timings.trace_seconds,
            dilate_seconds: ao.timings.dilate_seconds,
            mrays_per_second: ao.rays as f64 / ao.timings.trace_seconds.max(1e-9) / 1e6,
            mean_ao: sum / n.max(1) as f64,
            skipped_triangles: ao.skipped_triangles,
            ..report_base(&args, triangles)
        }
    };
    let report = Report {
        total_seconds: start.elapsed().as_secs_f64(),
        geometry: geometry::survey(&mesh),
        occluder_geometry: (!occluders.is_empty())
            .then(|| geometry::total(occluders.iter().map(geometry::survey))),
        ..report
    };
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

fn report_base(args: &Args, triangles: u64) -> Report {
    Report {
        input: args.mesh.display().to_string(),
        output: args.output.display().to_string(),
        mode: "",
        resolution: None,
        samples: args.samples,
        noise_threshold: args.noise_threshold,
        max_distance: 0.0,
        occluders: args.occluders.iter().map(|p| p.display().to_string()).collect(),
        triangles,
        texels: 0,
        rays: 0,
        mean_rays_per_texel: 0.0,
        bake_seconds: 0.0,
        bvh_seconds: 0.0,
        trace_seconds: 0.0,
        dilate_seconds: 0.0,
        mrays_per_second: 0.0,
        mean_ao: 0.0,
        skipped_triangles: 0,
        geometry: GeometryReport::default(),
        occluder_geometry: None,
        total_seconds: 0.0,
    }
}

/// `--bits`: 8 or 16.
fn parse_bits(s: &str) -> Result<u8, String> {
    match s {
        "8" => Ok(8),
        "16" => Ok(16),
        _ => Err(format!("'{s}' is not 8 or 16")),
    }
}
