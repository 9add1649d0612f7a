//! `kiln info <file> [--json]`: describe a mesh or image file.

use crate::cmd::common::CommonArgs;
use crate::error::CliError;
use kiln_bake::io::image::read_image_info;
use kiln_bake::io::mesh::load_mesh_bytes;
use kiln_bake::mesh::Mesh;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// Arguments of `kiln info`.
#[derive(clap::Args)]
pub struct Args {
    /// The file to describe (.obj, .gltf, .glb, .png, .jpg, .exr).
    pub file: PathBuf,
    /// --quiet, --json, --report (the description).
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `kiln info`.
pub fn run(args: Args) -> Result<(), CliError> {
    let bytes = kiln_bake::io::read_file(&args.file)?;
    let is_image = bytes.starts_with(b"\x89PNG\r\n\x1a\n")
        || bytes.starts_with(&[0xFF, 0xD8, 0xFF])
        || bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]);
    let is_texture = bytes.starts_with(b"DDS ") || bytes.starts_with(kiln_bake::io::ktx2::IDENTIFIER);
    let value = if is_texture {
        texture_info(&args.file, &bytes)?
    } else if is_image {
        image_info(&args.file)?
    } else {
        mesh_info(&args.file, &bytes)?
    };
    args.common.finish(&value, || print_text(&value))
}

fn image_info(path: &Path) -> Result<Value, CliError> {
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

fn mesh_info(path: &Path, bytes: &[u8]) -> Result<Value, CliError> {
    let loaded = load_mesh_bytes(path, bytes)?;
    Ok(describe_mesh(path, &loaded.mesh, &loaded.warnings))
}

/// The `kiln info` JSON of a mesh.
fn describe_mesh(path: &Path, mesh: &Mesh, warnings: &[String]) -> Value {
    let b = mesh.bounds();
    let edges = kiln_bake::weld::edge_stats(mesh);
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
        "degenerate_triangles": mesh.degenerate_triangles().len(),
        "edges": edges.edges,
        "non_manifold_edges": edges.non_manifold,
        "boundary_edges": edges.boundary,
        "uv_bounds": uv_bounds,
        "objects": objects,
        "warnings": warnings,
    })
}

/// The `kiln info` JSON of a DDS or KTX2 texture: container, format, sRGB, levels.
fn texture_info(path: &Path, bytes: &[u8]) -> Result<Value, CliError> {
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

fn print_text(v: &Value) {
    let file = v["file"].as_str().unwrap_or("");
    if v["kind"] == "texture" {
        println!(
            "{file}: {} texture, {}{} {}x{}, {} mip level(s), {} bytes of data",
            v["container"].as_str().unwrap_or(""),
            v["format"].as_str().unwrap_or(""),
            if v["srgb"] == true { " sRGB" } else { "" },
            v["width"],
            v["height"],
            v["mip_levels"],
            v["data_bytes"]
        );
        return;
    }
    if v["kind"] == "image" {
        println!(
            "{file}: {} image {}x{}, {} channel(s), {} bits",
            v["format"].as_str().unwrap_or(""),
            v["width"],
            v["height"],
            v["channels"],
            v["bit_depth"]
        );
        return;
    }
    println!(
        "{file}: mesh, {} vertices, {} triangles, {} object(s)",
        v["vertices"],
        v["triangles"],
        v["objects"].as_array().map_or(0, Vec::len)
    );
    println!(
        "  bounding box  {} .. {} (diagonal {})",
        v["bounding_box"]["min"], v["bounding_box"]["max"], v["bounding_box"]["diagonal"]
    );
    let attrs: Vec<&str> =
        ["normals", "uvs", "tangents"].into_iter().filter(|a| v["attributes"][a] == true).collect();
    println!("  attributes    positions{}", attrs.iter().map(|a| format!(", {a}")).collect::<String>());
    println!(
        "  topology      {} edges, {} boundary, {} non-manifold, {} degenerate triangles",
        v["edges"], v["boundary_edges"], v["non_manifold_edges"], v["degenerate_triangles"]
    );
    if !v["uv_bounds"].is_null() {
        println!("  uv bounds     {} .. {}", v["uv_bounds"]["min"], v["uv_bounds"]["max"]);
    }
    for w in v["warnings"].as_array().into_iter().flatten() {
        println!("  warning: {}", w.as_str().unwrap_or(""));
    }
}
