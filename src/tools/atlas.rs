//! `kiln atlas`: unwrap a mesh into a texture atlas (kiln-atlas, through [`crate::uv_atlas`]) and
//! write it with the new UVs as TEXCOORD_0, or as TEXCOORD_1 (lightmaps) keeping the original
//! TEXCOORD_0; optionally a picture of the layout.

use super::extension;
use crate::error::Error;
use crate::uv_atlas::{self, UvSet};
use kiln_atlas::{AtlasOptions, AtlasStats, ChartKind};
use kiln_bake::io::image::{encode_png8, write_image, BitDepth};
use kiln_bake::io::mesh::{read_mesh, write_mesh, MeshExtras};
use serde_json::{json, Value};
use std::path::PathBuf;

/// What to unwrap.
#[derive(Debug, Clone)]
pub struct Request {
    /// The mesh.
    pub mesh: PathBuf,
    /// The output mesh (.glb, or .obj for [`UvSet::Replace`]).
    pub output: PathBuf,
    /// The atlas's options.
    pub options: AtlasOptions,
    /// Where the atlas UVs go.
    pub uv_set: UvSet,
    /// A picture of the layout (PNG, `resolution` square), when wanted.
    pub preview: Option<PathBuf>,
}

/// The figures of an unwrap.
#[derive(Debug, Clone)]
pub struct Summary {
    /// The atlas's statistics.
    pub stats: AtlasStats,
    /// The atlas side in texels.
    pub resolution: u32,
    /// The `--report` JSON.
    pub report: Value,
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

/// Checks the request, unwraps and writes the outputs.
pub fn run(req: &Request) -> Result<Summary, Error> {
    let out_ext = extension(&req.output);
    if out_ext != "glb" && out_ext != "obj" {
        return Err(Error::file(&req.output, "output must be .glb or .obj"));
    }
    if req.uv_set == UvSet::Second && out_ext == "obj" {
        return Err(Error::file(&req.output, "--uv-set 1 writes TEXCOORD_1, which needs a .glb output"));
    }
    let mesh = read_mesh(&req.mesh)?;
    let atlas = uv_atlas::generate(&mesh, &req.options).map_err(|e| Error::file(&req.mesh, e))?;
    let (out, uv1) = uv_atlas::apply(&mesh, &atlas, req.uv_set);
    write_mesh(&req.output, &out, &MeshExtras { uv1, ..MeshExtras::default() })?;
    if let Some(path) = &req.preview {
        let image = uv_atlas::preview(&atlas, req.options.resolution);
        if extension(path) == "png" {
            kiln_bake::io::write_atomic(path, &encode_png8(&image)?)?;
        } else {
            write_image(path, &image.to_float(), BitDepth::Eight)?;
        }
    }
    let s = &atlas.stats;
    let kinds: serde_json::Map<String, Value> =
        [ChartKind::Planar, ChartKind::Ortho, ChartKind::Conformal, ChartKind::Input, ChartKind::Degenerate]
            .iter()
            .zip(s.chart_kinds)
            .map(|(k, n)| (kind_name(*k).to_string(), json!(n)))
            .collect();
    let o = &req.options;
    let report = json!({
        "command": "atlas",
        "input": {"file": req.mesh.display().to_string(), "vertices": mesh.positions.len(), "triangles": mesh.indices.len()},
        "output": {"file": req.output.display().to_string(), "vertices": atlas.vertices.len(), "uv_set": if req.uv_set == UvSet::Second { 1 } else { 0 }},
        "resolution": atlas.resolution,
        "padding_texels": o.padding,
        "block_align": o.block_align,
        "repack": o.repack,
        "texels_per_unit": atlas.texels_per_unit,
        "charts": s.charts,
        "chart_kinds": kinds,
        "utilization": s.utilization,
        "stretch_l2": s.stretch.l2,
        "stretch_linf": s.stretch.linf,
        "seam_ratio": s.seam_ratio,
        "vertex_ratio": s.output_vertices as f64 / s.input_vertices.max(1) as f64,
        "merged_charts": s.merged_charts,
        "strip_cuts": s.strip_cuts,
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
    Ok(Summary { stats: atlas.stats.clone(), resolution: atlas.resolution, report })
}
