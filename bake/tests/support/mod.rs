//! Helpers shared by kiln-bake's integration tests, and included by the CLI's, kiln-atlas's and the
//! root package's test support (`#[path]`): where the external test inputs are, and what a test does
//! when one is missing.
//!
//! Tests that need `../shared` (fixtures and references), the Python checkers or a browser skip with
//! a message when those are absent, so a fresh clone's `cargo test` passes. CI sets
//! `KILN_REQUIRE_SHARED=1` (`.ci/run`): then a missing input fails the test, naming what is missing,
//! so CI cannot pass by skipping.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// Whether a missing external input fails the test (`KILN_REQUIRE_SHARED=1`) instead of skipping it.
pub fn inputs_required() -> bool {
    std::env::var("KILN_REQUIRE_SHARED").is_ok_and(|v| v == "1")
}

/// The calling test cannot run without `what`: panics naming it under `KILN_REQUIRE_SHARED=1`,
/// otherwise prints that the test skips and returns `None` (the caller returns early).
pub fn missing<T>(what: &str) -> Option<T> {
    assert!(!inputs_required(), "KILN_REQUIRE_SHARED=1 and the test needs {what}, which is missing");
    eprintln!("skipping: {what} is missing (with KILN_REQUIRE_SHARED=1 this fails)");
    None
}

/// The workspace root: the nearest folder above the including crate that holds `Cargo.lock`.
pub fn workspace() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest.ancestors().find(|p| p.join("Cargo.lock").is_file()).unwrap_or(manifest).to_path_buf()
}

/// The shared, read-only fixtures and references: `KILN_SHARED_DIR`, else `<workspace>/../shared`.
/// The folder may not exist; [`shared_path`] checks.
pub fn shared_dir() -> PathBuf {
    std::env::var_os("KILN_SHARED_DIR").map_or_else(|| workspace().join("../shared"), PathBuf::from)
}

/// `<shared>/<rel>` (`rel = ""`: the folder itself) if it exists, else [`missing`].
pub fn shared_path(rel: &str) -> Option<PathBuf> {
    let p = shared_dir().join(rel);
    if p.exists() {
        Some(p)
    } else {
        missing(&p.display().to_string())
    }
}

/// The Python interpreter that has the checkers' packages (`KILN_PYTHON`, else the workspace's
/// `.venv`, which `.ci/run` creates), else [`missing`].
pub fn python() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("KILN_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let p = workspace().join(".venv/bin/python");
    if p.exists() {
        Some(p)
    } else {
        missing(&format!("the checkers' Python {} (set KILN_PYTHON, or run .ci/run)", p.display()))
    }
}

/// One of the shared Python checkers, `<shared>/tools/<script>`, with the Python to run it, else
/// [`missing`].
pub fn checker(script: &str) -> Option<(PathBuf, PathBuf)> {
    let tool = shared_path(&format!("tools/{script}"))?;
    Some((python()?, tool))
}
