//! `kiln info <file> [--json]`: describe a mesh, image or texture file ([`kiln::tools::info`]).

use crate::cmd::common::CommonArgs;
use crate::error::CliError;
use serde_json::Value;
use std::path::PathBuf;

/// Arguments of `kiln info`.
#[derive(clap::Args)]
pub struct Args {
    /// The file to describe: a mesh (.obj, .gltf, .glb), an image (.png, .jpg, .exr) or a GPU
    /// texture (.dds, .ktx2).
    pub file: PathBuf,
    /// --quiet, --json, --report (the description).
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Runs `kiln info`.
pub fn run(args: Args) -> Result<(), CliError> {
    let value = kiln::tools::info::describe(&args.file)?;
    args.common.finish(&value, || print_text(&value))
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
            "{file}: {} image {}x{}, {} channel(s), {} bits, {}",
            v["format"].as_str().unwrap_or(""),
            v["width"],
            v["height"],
            v["channels"],
            v["bit_depth"],
            match v["declared_color_space"].as_str() {
                Some(space) => format!("declares {space}"),
                None => "no colour space declared".to_string(),
            }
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
    println!(
        "  attributes    positions{}{}",
        attrs.iter().map(|a| format!(", {a}")).collect::<String>(),
        if v["normals_computed"] == true { " (normals computed: the file has none)" } else { "" }
    );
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
