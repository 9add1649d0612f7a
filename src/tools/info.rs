//! `kiln info`: describe a mesh, image or texture file as JSON: counts, bounds, attributes,
//! topology problems ([`kiln_bake::weld::survey`]), container and levels.

use crate::error::Error;
use kiln_bake::io::image::read_image_info;
use kiln_bake::io::mesh::load_mesh_bytes;
use kiln_bake::mesh::Mesh;
use serde_json::{json, Value};
use std::path::Path;

/// The description of `file` (its kind told by its first bytes).
pub fn describe(file: &Path) -> Result<Value, Error> {
    let bytes = kiln_bake::io::read_file(file)?;
    let is_image = bytes.starts_with(b"\x89PNG\r\n\x1a\n")
        || bytes.starts_with(&[0xFF, 0xD8, 0xFF])
        || bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]);
    let is_texture = bytes.starts_with(b"DDS ") || bytes.starts_with(kiln_bake::io::ktx2::IDENTIFIER);
    if is_texture {
        texture_info(file, &bytes)
    } else if is_image {
        image_info(file)
    } else {
        mesh_info(file, &bytes)
    }
}

fn image_info(path: &Path) -> Result<Value, Error> {
    let info = read_image_info(path)?;
    Ok(json!({
        "file": path.display().to_string(),
        "kind": "image",
        "format": info.format,
        "width": info.width,
        "height": info.height,
        "channels": info.channels,
        "bit_depth": info.bit_depth,
        "declared_color_space": info.declared_space.map(|s| format!("{s:?}").to_lowercase()),
    }))
}

fn mesh_info(path: &Path, bytes: &[u8]) -> Result<Value, Error> {
    let loaded = load_mesh_bytes(path, bytes)?;
    let mut v = describe_mesh(path, &loaded.mesh, &loaded.warnings);
    v["normals_computed"] = json!(loaded.normals_computed);
    Ok(v)
}

/// The `kiln info` JSON of a mesh.
fn describe_mesh(path: &Path, mesh: &Mesh, warnings: &[String]) -> Value {
    let b = mesh.bounds();
    let topology = kiln_bake::weld::survey(mesh);
    let uv_bounds = mesh.uvs.as_ref().map(|uvs| {
        let (lo, hi) = uvs
            .iter()
            .fold((glam::Vec2::INFINITY, glam::Vec2::NEG_INFINITY), |(a, c), &u| (a.min(u), c.max(u)));
        json!({"min": [lo.x, lo.y], "max": [hi.x, hi.y]})
    });
    let objects: Vec<Value> = mesh
        .ranges
        .iter()
        .map(|r| json!({"name": r.name, "first_triangle": r.start, "triangles": r.count}))
        .collect();
    json!({
        "file": path.display().to_string(),
        "kind": "mesh",
        "vertices": mesh.vertex_count(),
        "triangles": mesh.triangle_count(),
        "bounding_box": {"min": b.min.to_array(), "max": b.max.to_array(), "diagonal": b.diagonal()},
        "attributes": {
            "normals": mesh.normals.is_some(),
            "uvs": mesh.uvs.is_some(),
            "tangents": mesh.tangents.is_some(),
        },
        "degenerate_triangles": topology.degenerate_triangles,
        "edges": topology.edges,
        "non_manifold_edges": topology.non_manifold_edges,
        "boundary_edges": topology.boundary_edges,
        "uv_bounds": uv_bounds,
        "objects": objects,
        "warnings": warnings,
    })
}

/// The `kiln info` JSON of a DDS or KTX2 texture: container, format, sRGB, levels.
fn texture_info(path: &Path, bytes: &[u8]) -> Result<Value, Error> {
    let tex = kiln_bake::texture::Texture::from_file_bytes(path, bytes)?;
    let levels: Vec<Value> = (0..tex.levels.len())
        .map(|i| {
            let (w, h) = tex.level_dims(i);
            json!({"level": i, "width": w, "height": h, "bytes": tex.levels[i].len()})
        })
        .collect();
    Ok(json!({
        "file": path.display().to_string(),
        "kind": "texture",
        "container": if bytes.starts_with(b"DDS ") { "dds" } else { "ktx2" },
        "format": tex.format.name(),
        "srgb": tex.srgb,
        "width": tex.width,
        "height": tex.height,
        "mip_levels": tex.levels.len(),
        "levels": levels,
        "data_bytes": tex.levels.iter().map(Vec::len).sum::<usize>(),
    }))
}
