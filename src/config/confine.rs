//! Confined bakes (`kiln bake --confine DIR`, or `confine = true` in a `kiln.toml` with
//! `root = true`): every path an asset's config names — its inputs, textures, golden folder and
//! output folder — must resolve inside one folder, so an asset pack from outside cannot make a
//! bake read or write anywhere else on the machine.
//!
//! A path is resolved as the kernel would open it: `canonicalize` follows every symlink. A path
//! that does not exist yet (an output folder) is judged by its nearest existing ancestor, and a
//! `..` in the part that does not exist counts as outside (nothing can vouch for where it leads).

use super::Asset;
use crate::error::Error;
use std::path::{Component, Path, PathBuf};

/// The canonical form of a confining folder, refused unless it is an existing folder.
pub fn confining_folder(dir: &Path) -> Result<PathBuf, Error> {
    let canonical = std::fs::canonicalize(dir).map_err(|e| Error::file(dir, format!("--confine: {e}")))?;
    if !canonical.is_dir() {
        return Err(Error::file(dir, "--confine: not a folder"));
    }
    Ok(canonical)
}

/// Where `path` leads: its canonical form, or for a path that does not exist, the canonical form
/// of its nearest existing ancestor joined with the rest. `None` when the rest holds a `..`.
fn resolve(path: &Path) -> Option<PathBuf> {
    let mut rest = Vec::new();
    let mut here = path;
    loop {
        let existing = if here.as_os_str().is_empty() { Path::new(".") } else { here };
        if let Ok(canonical) = std::fs::canonicalize(existing) {
            if rest.contains(&Component::ParentDir) {
                return None;
            }
            return Some(rest.iter().rev().fold(canonical, |p, c| p.join(c)));
        }
        let mut components = here.components();
        rest.push(components.next_back()?);
        here = components.as_path();
    }
}

/// Refuses `path` (the value of config key `key` of `file`) unless it resolves inside `root`
/// (canonical).
fn check_inside(root: &Path, file: &Path, key: &str, path: &Path) -> Result<(), Error> {
    match resolve(path) {
        Some(resolved) if resolved.starts_with(root) => Ok(()),
        resolved => Err(Error::file(
            file,
            format!(
                "`{key}` = {} resolves outside the confining folder {}{}",
                path.display(),
                root.display(),
                match resolved {
                    Some(r) if r != path => format!(" (to {})", r.display()),
                    _ => String::new(),
                }
            ),
        )),
    }
}

/// Refuses `asset` unless every input path of its config and its output folder `out_dir` lie
/// inside `root` (canonical). `out_key` names where the output folder came from (`output.dir`
/// or `--out`).
pub fn check_asset(asset: &Asset, root: &Path, out_dir: &Path, out_key: &str) -> Result<(), Error> {
    let c = &asset.config;
    let mut paths: Vec<(String, &Path)> = vec![("inputs.low".into(), c.inputs.low.as_path())];
    paths.extend(c.inputs.high.as_deref().map(|p| ("inputs.high".into(), p)));
    paths.extend(c.inputs.cage.as_deref().map(|p| ("inputs.cage".into(), p)));
    paths.extend(
        c.inputs.occluders.iter().enumerate().map(|(i, p)| (format!("inputs.occluders[{i}]"), p.as_path())),
    );
    paths.extend(
        c.textures.iter().enumerate().map(|(i, t)| (format!("textures[{i}].file"), t.file.as_path())),
    );
    paths.extend(c.gates.golden.as_ref().map(|g| ("gates.golden.dir".into(), g.dir.as_path())));
    for (key, path) in paths {
        check_inside(root, &asset.file, &key, &asset.path(path))?;
    }
    check_inside(root, &asset.file, out_key, out_dir)
}
