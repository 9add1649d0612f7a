//! Helpers shared by kiln-bake's integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// `<workspace>/../shared/<rel>` (the shared, read-only fixtures and references), or `None`
/// after printing why the calling test skips, when it is absent (`rel = ""`: the folder itself).
pub fn shared_path(rel: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared").join(rel);
    if p.exists() {
        Some(p)
    } else {
        eprintln!("skipping: {} is absent", p.display());
        None
    }
}
