//! `kiln decode`: decode one level of a DDS or KTX2 texture to PNG or EXR with kiln's
//! bit-exact decoders.
//!
//! Channels written: BC4/R8 gray; BC5/RG8 RGB with B = 0 (as texture2ddecoder and D3D return
//! them); everything else RGBA. sRGB textures give PNGs tagged sRGB. RGBA32F levels are best
//! written as `.exr` (a PNG clamps to [0, 1]).

use crate::error::Error;
use kiln_bake::image::Image;
use kiln_bake::io::image::{write_image, BitDepth};
use kiln_bake::texture::{Texture, TextureFormat};
use std::path::Path;

/// What was decoded (the `--json` / `--report` summary).
#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    /// The container read.
    pub input: String,
    /// The image written.
    pub output: String,
    /// The texture's format.
    pub format: TextureFormat,
    /// Whether the texture is stored sRGB-encoded.
    pub srgb: bool,
    /// The level decoded.
    pub level: usize,
    /// Levels in the texture.
    pub levels: usize,
    /// The level's size.
    pub width: u32,
    /// The level's size.
    pub height: u32,
    /// Channels written.
    pub channels: u32,
}

/// Decodes `level` of `input` and writes it to `output`.
pub fn run(input: &Path, output: &Path, level: usize) -> Result<Summary, Error> {
    let tex = Texture::read(input)?;
    if level >= tex.levels.len() {
        return Err(Error::file(
            input,
            format!("--level {level}: the texture has {} level(s)", tex.levels.len()),
        ));
    }
    let img = tex.level_image(level).map_err(|e| Error::file(input, e))?;
    let img = if img.channels == 2 {
        // R, G are two data channels, not gray + alpha: write RGB with B = 0.
        let data = img.data.chunks_exact(2).flat_map(|p| [p[0], p[1], 0.0]).collect();
        Image { channels: 3, data, ..img }
    } else {
        img
    };
    write_image(output, &img, BitDepth::Eight)?;
    Ok(Summary {
        input: input.display().to_string(),
        output: output.display().to_string(),
        format: tex.format,
        srgb: tex.srgb,
        level,
        levels: tex.levels.len(),
        width: img.width,
        height: img.height,
        channels: img.channels,
    })
}
