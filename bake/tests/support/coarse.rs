//! The coarse-low reference data of `fixtures/coarse/` (made by `refgen/blender/coarse_lows.py`;
//! committed, so nothing skips): where it is, its `index.json`, its images.

use kiln_bake::io::image::read_image;
use kiln_bake::{ColorSpace, Image};
use std::path::PathBuf;

/// `fixtures/coarse/`.
pub fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fixtures/coarse")
}

/// The facts of every case (`index.json`).
pub fn index() -> serde_json::Value {
    let text = std::fs::read_to_string(dir().join("index.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// The image `name` of the folder, as linear values.
pub fn read(name: &str) -> Image {
    read_image(&dir().join(name), ColorSpace::Linear).unwrap().0
}

/// The low mesh of `case`.
pub fn low_mesh_path(case: &str) -> PathBuf {
    dir().join(format!("{case}_low.glb"))
}
