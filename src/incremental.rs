//! Incremental bakes: a content hash of everything that decides an asset's outputs, stored in a
//! stamp beside them, so an unchanged asset is skipped.
//!
//! The hash covers kiln's version, the resolved config (as canonical JSON; the output folder is
//! left out, since it only says where outputs go) and the bytes of every input file in a fixed
//! order, each length-prefixed so no two different input sets hash alike. Paths in the config are
//! relative to the asset file, so moving a whole asset tree does not force a rebake.
//!
//! The stamp (`.kiln-stamp.json` in the asset's output folder) also records the BLAKE3 of every
//! output file: an asset is skipped only when its input hash matches *and* every output is still
//! there unchanged. The stamp is written last, after every output has been renamed into place, so
//! an interrupted bake leaves the old stamp (or none) and the next run rebakes.
//!
//! BLAKE3 (the `blake3` crate, maintained by the algorithm's authors) rather than SHA-2: it hashes
//! at several GB/s per core with SIMD, which matters when high-poly sources and 4k textures are
//! hashed on every build, and it is collision-resistant, so the hash can key a shared remote cache.

use crate::config::Asset;
use crate::error::Error;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// File name of the stamp inside an asset's output folder.
pub const STAMP_FILE: &str = ".kiln-stamp.json";

/// What a stamp records.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Stamp {
    /// kiln's version that wrote it.
    pub kiln_version: String,
    /// Hex BLAKE3 of the inputs, config and version.
    pub input_hash: String,
    /// Every output file (name inside the folder) and its hex BLAKE3.
    pub outputs: Vec<(String, String)>,
}

/// The input hash of an asset (hex).
pub fn input_hash(asset: &Asset) -> Result<String, Error> {
    let mut h = blake3::Hasher::new();
    h.update(b"kiln-bake-input\0");
    h.update(env!("CARGO_PKG_VERSION").as_bytes());
    h.update(b"\0");
    let mut config = serde_json::to_value(&asset.config)
        .map_err(|e| Error::file(&asset.file, format!("cannot serialise config: {e}")))?;
    if let Some(output) = config.get_mut("output").and_then(|o| o.as_object_mut()) {
        output.remove("dir");
    }
    let text = config.to_string();
    h.update(&(text.len() as u64).to_le_bytes());
    h.update(text.as_bytes());
    for file in asset.input_files() {
        let bytes = kiln_bake::io::read_file(&file)?;
        h.update(&(bytes.len() as u64).to_le_bytes());
        h.update(&bytes);
    }
    Ok(h.finalize().to_hex().to_string())
}

/// Hex BLAKE3 of bytes.
pub fn hash_bytes(bytes: &[u8]) -> String {
    blake3::hash(bytes).to_hex().to_string()
}

/// Reads the stamp of an output folder, if there is a readable one (a regular file; anything
/// else in its place counts as no stamp, read no further than its size).
pub fn read_stamp(out_dir: &Path) -> Option<Stamp> {
    let text = kiln_bake::io::read_file(&out_dir.join(STAMP_FILE)).ok()?;
    serde_json::from_slice(&text).ok()
}

/// Whether `out_dir` holds outputs baked from exactly `input_hash`, all present and unchanged.
pub fn is_up_to_date(out_dir: &Path, input_hash: &str) -> bool {
    let Some(stamp) = read_stamp(out_dir) else { return false };
    stamp.input_hash == input_hash
        && stamp.kiln_version == env!("CARGO_PKG_VERSION")
        && stamp.outputs.iter().all(|(name, hash)| {
            kiln_bake::io::read_file(&out_dir.join(name)).is_ok_and(|b| hash_bytes(&b) == *hash)
        })
}

/// Writes the stamp (atomically) for outputs already in place.
pub fn write_stamp(out_dir: &Path, input_hash: &str, outputs: &[(PathBuf, String)]) -> Result<(), Error> {
    crate::report::write_json(&out_dir.join(STAMP_FILE), &stamp(input_hash, outputs))
}

/// The stamp of outputs (paths, of which the file name is kept, and hex BLAKE3) baked from
/// `input_hash`.
pub fn stamp(input_hash: &str, outputs: &[(PathBuf, String)]) -> Stamp {
    Stamp {
        kiln_version: env!("CARGO_PKG_VERSION").to_string(),
        input_hash: input_hash.to_string(),
        outputs: outputs
            .iter()
            .map(|(p, h)| {
                (p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(), h.clone())
            })
            .collect(),
    }
}
