//! `kiln ao`: bake ambient occlusion of a mesh into a texture (PNG or EXR) or, per vertex, into
//! the COLOR_0 of a glb. The baker is `kiln_bake::ao`; this module checks the request, estimates
//! memory, writes the output and gathers the report.

use super::{check_resolution, extension, Meter};
use crate::error::Error;
use crate::memory;
use kiln_bake::ao::{bake_ao_map, bake_ao_map_from_high, bake_ao_vertices, AoSettings};
use kiln_bake::io::gltf::MeshExtras;
use kiln_bake::io::image::{write_image, BitDepth};
use kiln_bake::io::mesh::{read_mesh, write_mesh};
use kiln_bake::normal::NormalBakeOptions;
use kiln_bake::weld::{survey, Topology};
use kiln_bake::Mesh;
use std::path::PathBuf;
use std::time::Instant;

/// What to bake.
#[derive(Debug, Clone)]
pub struct Request {
    /// The mesh (with UVs unless `per_vertex`).
    pub mesh: PathBuf,
    /// `.png` or `.exr`; `.glb` with `per_vertex`.
    pub output: PathBuf,
    /// Map width and height in texels.
    pub resolution: u32,
    /// PNG bits per channel (8 or 16; EXR is 32-bit float).
    pub bits: u8,
    /// Rays per texel (or vertex), the maximum with adaptive sampling.
    pub samples: u32,
    /// Adaptive sampling's threshold (0 = off).
    pub noise_threshold: f32,
    /// Shadow-terminator offset's cutoff (0 = off).
    pub terminator_offset: f32,
    /// AO distance in world units (None: the baker's default from the bounds).
    pub max_distance: Option<f32>,
    /// Meshes that cast occlusion but are not baked.
    pub occluders: Vec<PathBuf>,
    /// Trace AO from this high-poly mesh, at the points the normal baker's rays (default
    /// window) find, instead of from the mesh itself.
    pub high: Option<PathBuf>,
    /// Dilation in texels.
    pub dilate: u32,
    /// Bake per vertex into COLOR_0 instead of a texture.
    pub per_vertex: bool,
    /// Refuse bakes whose estimated peak memory exceeds this many bytes.
    pub max_memory: u64,
}

/// The `--report` JSON and the figures of the summary line.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    /// The mesh.
    pub input: String,
    /// The output.
    pub output: String,
    /// `texture` or `per_vertex`.
    pub mode: &'static str,
    /// Map size (texture mode).
    pub resolution: Option<u32>,
    /// Rays per texel or vertex (the maximum with adaptive sampling).
    pub samples: u32,
    /// Adaptive sampling's threshold (0 = off).
    pub noise_threshold: f32,
    /// Shadow-terminator offset's cutoff (0 = off).
    pub terminator_offset: f32,
    /// AO distance used, world units.
    pub max_distance: f32,
    /// The occluder files.
    pub occluders: Vec<String>,
    /// The high-poly mesh AO was traced from, when given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub high: Option<String>,
    /// Texels whose ray found no high surface (filled by dilation; 0 without a high mesh).
    pub missed_texels: u64,
    /// Triangles of the mesh and the occluders.
    pub triangles: u64,
    /// Texels baked (0 per vertex).
    pub texels: u64,
    /// Rays traced.
    pub rays: u64,
    /// Rays per baked texel (or vertex), on average: `samples` without adaptive sampling.
    pub mean_rays_per_texel: f64,
    /// BVH build + rasterization + rays + dilation: what Blender's bake operator time covers.
    pub bake_seconds: f64,
    /// BVH build.
    pub bvh_seconds: f64,
    /// Ray tracing.
    pub trace_seconds: f64,
    /// Dilation.
    pub dilate_seconds: f64,
    /// Rays per second of tracing, millions.
    pub mrays_per_second: f64,
    /// Mean AO over the baked texels (or the vertices).
    pub mean_ao: f64,
    /// Triangles the rasterizer left out of the map (zero area in 3D or in UV, UVs out of range).
    pub skipped_triangles: usize,
    /// Geometry problems of the baked mesh: zero-area triangles neither receive nor cast
    /// occlusion; open, non-manifold and inconsistently wound edges bake as they are (rays are
    /// two-sided).
    pub geometry: Topology,
    /// The same counts summed over the occluders (absent without occluders).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub occluder_geometry: Option<Topology>,
    /// Wall time of the whole command.
    pub total_seconds: f64,
}

/// Checks the request, bakes and writes the output.
pub fn run(req: &Request, meter: &dyn Meter) -> Result<Report, Error> {
    let start = Instant::now();
    let settings = AoSettings {
        samples: req.samples,
        max_distance: req.max_distance,
        dilate: req.dilate,
        noise_threshold: req.noise_threshold,
        terminator_offset: req.terminator_offset,
    };
    if let Some((flag, what)) = settings.problem() {
        return Err(Error::Input(format!("{flag}: {what}")));
    }
    let ext = extension(&req.output);
    match (req.per_vertex, ext.as_str()) {
        (false, "png" | "exr") | (true, "glb") => {}
        (false, _) => return Err(Error::file(&req.output, "AO maps are written as .png or .exr")),
        (true, _) => return Err(Error::file(&req.output, "--per-vertex writes a .glb (AO in COLOR_0)")),
    }
    let mesh = read_mesh(&req.mesh)?;
    if mesh.indices.is_empty() {
        return Err(Error::file(&req.mesh, "mesh has no triangles"));
    }
    if !req.per_vertex && mesh.uvs.is_none() {
        return Err(Error::file(&req.mesh, "mesh has no UVs: run `kiln atlas` first, or use --per-vertex"));
    }
    if req.per_vertex && req.high.is_some() {
        return Err(Error::Input(
            "--high: AO from the high mesh is baked into a texture, not --per-vertex".into(),
        ));
    }
    let high = req.high.as_ref().map(|p| read_mesh(p)).transpose()?;
    let occluders: Vec<Mesh> = req.occluders.iter().map(|p| read_mesh(p)).collect::<Result<_, _>>()?;
    let occluder_refs: Vec<&Mesh> = occluders.iter().collect();
    let mut report = Report {
        input: req.mesh.display().to_string(),
        output: req.output.display().to_string(),
        mode: "texture",
        resolution: None,
        samples: req.samples,
        noise_threshold: req.noise_threshold,
        terminator_offset: req.terminator_offset,
        max_distance: 0.0,
        occluders: req.occluders.iter().map(|p| p.display().to_string()).collect(),
        high: req.high.as_ref().map(|p| p.display().to_string()),
        missed_texels: 0,
        triangles: (mesh.indices.len() + occluders.iter().map(|m| m.indices.len()).sum::<usize>()) as u64,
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
        geometry: survey(&mesh),
        occluder_geometry: (!occluders.is_empty()).then(|| Topology::total(occluders.iter().map(survey))),
        total_seconds: 0.0,
    };
    let (timings, baked_count) = if req.per_vertex {
        let need = memory::ao_vertices(&mesh, &occluders);
        memory::check(&req.mesh, "a per-vertex AO bake", need, req.max_memory)?;
        meter.begin(mesh.positions.len() as u64);
        let ao = bake_ao_vertices(&mesh, &occluder_refs, &settings, &|n| meter.add(n));
        meter.end();
        let ao = ao?;
        let colors = ao.values.iter().map(|&v| glam::Vec4::new(v, v, v, 1.0)).collect();
        write_mesh(&req.output, &mesh, &MeshExtras { colors: Some(colors), ..Default::default() })?;
        report.mode = "per_vertex";
        report.max_distance = ao.max_distance;
        report.rays = ao.rays;
        report.mean_ao = ao.values.iter().map(|&v| v as f64).sum::<f64>() / ao.values.len().max(1) as f64;
        (ao.timings, ao.values.len() as u64)
    } else {
        check_resolution(req.resolution)?;
        let res = req.resolution;
        let bits = if ext == "exr" { 32 } else { req.bits as u32 };
        let need = match &high {
            Some(h) => memory::ao_map_from_high(&mesh, h, &occluders, res, res, bits),
            None => memory::ao_map(&mesh, &occluders, res, res, bits),
        };
        memory::check(&req.mesh, &format!("a {res}x{res} AO bake"), need, req.max_memory)?;
        meter.begin(res as u64 * res as u64);
        let ao = match &high {
            Some(h) => {
                let projection = NormalBakeOptions { width: res, height: res, ..Default::default() };
                bake_ao_map_from_high(&mesh, h, None, &occluder_refs, &projection, &settings, &|n| {
                    meter.add(n)
                })
            }
            None => bake_ao_map(&mesh, &occluder_refs, res, res, &settings, &|n| meter.add(n)),
        };
        meter.end();
        let ao = ao.map_err(|e| Error::file(&req.mesh, e))?;
        let depth = if req.bits == 8 { BitDepth::Eight } else { BitDepth::Sixteen };
        write_image(&req.output, &ao.image, depth)?;
        let (sum, n) = ao
            .baked
            .iter()
            .zip(&ao.image.data)
            .filter(|(b, _)| **b)
            .fold((0.0f64, 0u64), |(s, n), (_, &v)| (s + v as f64, n + 1));
        report.resolution = Some(res);
        report.max_distance = ao.max_distance;
        report.texels = ao.texels;
        report.missed_texels = ao.missed;
        report.rays = ao.rays;
        report.dilate_seconds = ao.timings.dilate_seconds;
        report.mean_ao = sum / n.max(1) as f64;
        report.skipped_triangles = ao.skipped_triangles;
        (ao.timings, ao.texels)
    };
    report.mean_rays_per_texel = report.rays as f64 / baked_count.max(1) as f64;
    report.bake_seconds = timings.bake_seconds();
    report.bvh_seconds = timings.bvh_seconds;
    report.trace_seconds = timings.trace_seconds;
    report.mrays_per_second = report.rays as f64 / timings.trace_seconds.max(1e-9) / 1e6;
    report.total_seconds = start.elapsed().as_secs_f64();
    Ok(report)
}
