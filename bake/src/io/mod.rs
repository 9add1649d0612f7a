//! File formats: meshes (OBJ, glTF/glb), images (PNG, JPEG, EXR), textures (DDS, KTX2), checked
//! input reading, and atomic output writing.

pub mod dds;
pub mod gltf;
pub mod image;
pub mod input;
pub mod ktx2;
pub mod material;
pub mod mesh;
pub mod obj;

use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically: into a temporary file in the same folder, then renamed
/// over the target, so a failed or interrupted run never leaves a partial file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Like [`write_atomic`], with the content produced by `fill` writing into a buffered writer.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let name = path.file_name().ok_or_else(|| Error::format(path, "output path has no file name"))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = dir.join(tmp_name);
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// Reads a whole file, with the error naming it; a device, FIFO, socket or directory is refused
/// without reading ([`input::read_input`]).
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    input::read_input(path)
}

/// Writes the container bytes `encode` makes of `tex` to `path` atomically (DDS and KTX2 share
/// this); an encoding error is reported against `path`.
fn write_container(
    path: &Path,
    tex: &crate::texture::Texture,
    encode: fn(&crate::texture::Texture) -> Result<Vec<u8>>,
) -> Result<()> {
    let bytes = encode(tex).map_err(|e| Error::format(path, e.to_string()))?;
    write_atomic(path, &bytes)
}

/// Refuses a container's `width`×`height` over [`MAX_TEXELS`](crate::texture::MAX_TEXELS), or
/// `levels` beyond the full mip chain; `levels_field` names the header's level count.
fn check_size(width: u32, height: u32, levels: usize, levels_field: &str) -> std::result::Result<(), String> {
    use crate::texture::{full_chain_len, MAX_TEXELS};
    if width as u64 * height as u64 > MAX_TEXELS {
        return Err(format!("{width}x{height} exceeds the {MAX_TEXELS} texel limit"));
    }
    let full = full_chain_len(width, height);
    if levels > full {
        return Err(format!(
            "{levels_field} {levels} exceeds the full chain of {full} levels for {width}x{height}"
        ));
    }
    Ok(())
}

/// `tex` once it passes [`Texture::validate`](crate::texture::Texture::validate); what it
/// violates is reported against `path` (the end of every container parser).
fn validated(path: &Path, tex: crate::texture::Texture) -> Result<crate::texture::Texture> {
    tex.validate().map_err(|m| Error::format(path, m))?;
    Ok(tex)
}

/// Calls `check` with every texture format, linear and sRGB (container round-trip tests).
#[cfg(test)]
fn for_each_format_and_srgb(mut check: impl FnMut(crate::texture::TextureFormat, bool)) {
    for format in crate::texture::TextureFormat::ALL {
        for srgb in [false, true] {
            check(format, srgb);
        }
    }
}

/// The little-endian `u32` at byte `off` of `b` (container headers).
fn u32_at(b: &[u8], off: usize) -> u32 {
    u32::from_le_bytes([b[off], b[off + 1], b[off + 2], b[off + 3]])
}
