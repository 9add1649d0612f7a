//! `kiln atlas <mesh> -o <out.glb|out.obj>`: unwrap a mesh into a texture atlas (kiln-atlas) and
//! write it with the new UVs as TEXCOORD_0, or as TEXCOORD_1 (`--uv-set 1`, lightmaps) keeping the
//! original TEXCOORD_0. Vertices are split along chart seams; faces keep their order (and names).

use crate::cmd::common::CommonArgs;
use crate::error::CliError;
use kiln_atlas::{generate, AtlasInput, AtlasOptions, ChartKind};
use kiln_bake::image::{ColorSpace, Image};
use kiln_bake::io::image::{write_image, BitDepth};
use kiln_bake::io::mesh::{read_mesh, write_mesh, MeshExtras};
use kiln_bake::mesh::Mesh;
use serde_json::json;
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
    /// Align charts to 4×4 texel blocks so no BC block holds two charts.
    #[arg(long)]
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

fn kind_name(k: ChartKind) -> &'static str {
    match k {
        ChartKind::Planar => "planar",
        ChartKind::Ortho => "ortho",
        ChartKind::Conformal => "conformal",
        ChartKind::Input => "input",
        ChartKind::Degenerate => "degenerate",
    }
}

/// Runs `kiln atlas`.
pub fn run(args: Args) -> Result<(), CliError> {
    let out_ext = args.output.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if out_ext != "glb" && out_ext != "obj" {
        return Err(CliError::file(&args.output, "output must be .glb or .obj"));
    }
    if args.uv_set == 1 && out_ext == "obj" {
        return Err(CliError::file(&args.output, "--uv-set 1 writes TEXCOORD_1, which needs a .glb output"));
    }
    let mesh = read_mesh(&args.mesh)?;
    let positions: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.to_array()).collect();
    let normals: Option<Vec<[f32; 3]>> =
        mesh.normals.as_ref().map(|n| n.iter().map(|v| v.to_array()).collect());
    let uvs: Option<Vec<[f32; 2]>> = mesh.uvs.as_ref().map(|n| n.iter().map(|v| v.to_array()).collect());
    let input = AtlasInput {
        positions: &positions,
        indices: &mesh.indices,
        normals: normals.as_deref(),
        uvs: uvs.as_deref(),
    };
    let options = AtlasOptions {
        resolution: args.resolution,
        padding: args.padding,
        texels_per_unit: args.texels_per_unit,
        block_align: args.block_align,
        repack: args.repack,
        ..AtlasOptions::default()
    };
    let atlas = generate(&input, &options).map_err(|e| CliError::file(&args.mesh, e))?;

    // The output mesh: input vertices copied per atlas vertex.
    let pick = |v: &Vec<glam::Vec3>| atlas.vertices.iter().map(|a| v[a.xref as usize]).collect::<Vec<_>>();
    let new_uv: Vec<glam::Vec2> = atlas.vertices.iter().map(|a| glam::Vec2::from_array(a.uv)).collect();
    let mut extras = MeshExtras::default();
    let out = if args.uv_set == 0 {
        // Tangents belong to the old TEXCOORD_0 and are dropped with it.
        Mesh {
            positions: pick(&mesh.positions),
            normals: mesh.normals.as_ref().map(pick),
            uvs: Some(new_uv),
            tangents: None,
            indices: atlas.indices.clone(),
            ranges: mesh.ranges.clone(),
        }
    } else {
        extras.uv1 = Some(new_uv);
        Mesh {
            positions: pick(&mesh.positions),
            normals: mesh.normals.as_ref().map(pick),
            uvs: mesh.uvs.as_ref().map(|u| atlas.vertices.iter().map(|a| u[a.xref as usize]).collect()),
            tangents: mesh
                .tangents
                .as_ref()
                .map(|t| atlas.vertices.iter().map(|a| t[a.xref as usize]).collect()),
            indices: atlas.indices.clone(),
            ranges: mesh.ranges.clone(),
        }
    };
    write_mesh(&args.output, &out, &extras)?;
    if let Some(path) = &args.preview {
        let pixels = kiln_atlas::preview::render(&atlas, args.resolution);
        let mut image = Image::new(args.resolution, args.resolution, 3, ColorSpace::Srgb, 0.0);
        for (d, &p) in image.data.iter_mut().zip(&pixels) {
            *d = p as f32 / 255.0;
        }
        write_image(path, &image, BitDepth::Eight)?;
    }
    let s = &atlas.stats;
    let kinds: serde_json::Map<String, serde_json::Value> =
        [ChartKind::Planar, ChartKind::Ortho, ChartKind::Conformal, ChartKind::Input, ChartKind::Degenerate]
            .iter()
            .zip(s.chart_kinds)
            .map(|(k, n)| (kind_name(*k).to_string(), json!(n)))
            .collect();
    let report = json!({
        "command": "atlas",
        "input": {"file": args.mesh.display().to_string(), "vertices": mesh.positions.len(), "triangles": mesh.indices.len()},
        "output": {"file": args.output.display().to_string(), "vertices": atlas.vertices.len(), "uv_set": args.uv_set},
        "resolution": atlas.resolution,
        "padding_texels": args.padding,
        "block_align": args.block_align,
        "repack": args.repack,
        "texels_per_unit": atlas.texels_per_unit,
        "charts": s.charts,
        "chart_kinds": kinds,
        "utilization": s.utilization,
        "stretch_l2": s.stretch.l2,
        "stretch_linf": s.stretch.linf,
        "overlapping_triangle_pairs": s.overlapping_pairs,
        "flipped_triangles": s.flipped_triangles,
        "mirrored_charts": s.mirrored_charts,
        "repairs": {
            "degenerate_faces": s.repairs.degenerate_faces,
            "non_manifold_edges": s.repairs.non_manifold_edges,
            "inconsistent_winding_edges": s.repairs.inconsistent_edges,
            "chart_splits": s.repairs.chart_splits,
            "non_disk_splits": s.repairs.non_disk_splits,
            "rounding_splits": s.repairs.rounding_splits,
            "ortho_fallbacks": s.repairs.ortho_fallbacks,
            "lscm_rejected_flipped": s.repairs.rejected_flipped,
            "lscm_rejected_overlapping": s.repairs.rejected_overlapping,
        },
        "timings_s": {
            "topology": s.timings.topology_s,
            "segment": s.timings.segment_s,
            "parameterize": s.timings.parameterize_s,
            "pack": s.timings.pack_s,
            "total": s.timings.total_s,
        },
    });
    args.common.finish(&report, || {
        println!(
        "kiln atlas: {}: {} charts, utilization {:.3} at {}², L2 stretch {:.4}, {} overlaps, {:.2} s -> {}",
        args.mesh.display(),
        s.charts,
        s.utilization,
        atlas.resolution,
        s.stretch.l2,
        s.overlapping_pairs,
        s.timings.total_s,
        args.output.display()
    )
    })
}
