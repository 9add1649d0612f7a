//! `kiln normal`: bake a tangent-space (or object-space) normal map of a high-poly mesh onto a
//! low-poly mesh's UVs, with optional height map and miss mask. The baker is
//! `kiln_bake::normal`; this module checks the request, estimates memory, encodes every output
//! before writing any (a failure leaves none) and gathers the report.

use super::{check_resolution, extension};
use crate::error::Error;
use kiln_bake::image::Image;
use kiln_bake::io::image::{encode_exr, encode_png, BitDepth};
use kiln_bake::io::mesh::read_mesh;
use kiln_bake::normal::{bake_normal_map, NormalBakeOptions, NormalBakeStats};
use kiln_bake::weld::{survey, Topology};
use std::path::{Path, PathBuf};

/// What to bake.
#[derive(Debug, Clone)]
pub struct Request {
    /// Low-poly mesh with UVs.
    pub low: PathBuf,
    /// High-poly mesh.
    pub high: PathBuf,
    /// Cage mesh (the low mesh pushed outward, same triangles).
    pub cage: Option<PathBuf>,
    /// The normal map (.png or .exr).
    pub output: PathBuf,
    /// The height map (.exr), when wanted.
    pub height: Option<PathBuf>,
    /// The miss mask (.png), when wanted.
    pub miss_mask: Option<PathBuf>,
    /// PNG bits per channel (8 or 16).
    pub bits: u32,
    /// The baker's options (`height_map` set exactly when `height` is).
    pub options: NormalBakeOptions,
    /// Refuse bakes whose estimated peak memory exceeds this many bytes.
    pub max_memory: u64,
}

/// The `--report` JSON.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    /// `normal`.
    pub command: &'static str,
    /// The low mesh.
    pub low: String,
    /// The high mesh.
    pub high: String,
    /// The cage.
    pub cage: Option<String>,
    /// The normal map.
    pub output: String,
    /// The height map.
    pub height_map: Option<String>,
    /// The miss mask.
    pub miss_mask: Option<String>,
    /// PNG bits per channel.
    pub bits: u32,
    /// Geometry problems of the low mesh: zero-area triangles get no texels
    /// (`skipped_low_triangles`); the tangent generator's repairs are in `tangents_generated`.
    pub low_geometry: Topology,
    /// Geometry problems of the high mesh: zero-area triangles are never hit; rays are
    /// two-sided unless `--ignore-backfaces`, so flipped faces still give their normal.
    pub high_geometry: Topology,
    /// The baker's counts, settings and timings.
    #[serde(flatten)]
    pub stats: NormalBakeStats,
}

/// Parses `r,g,b` (0-255 each) or `#rrggbb` into [0, 1] components.
pub fn parse_color(s: &str) -> Result<[f32; 3], Error> {
    let bad = || Error::Input(format!("--miss-color: '{s}' is not r,g,b (0-255) or #rrggbb"));
    let bytes: Vec<u8> = if let Some(hex) = s.strip_prefix('#') {
        if hex.len() != 6 || !hex.is_ascii() {
            return Err(bad());
        }
        (0..3)
            .map(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16))
            .collect::<Result<_, _>>()
            .map_err(|_| bad())?
    } else {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(bad());
        }
        parts.iter().map(|p| p.parse::<u8>()).collect::<Result<_, _>>().map_err(|_| bad())?
    };
    Ok([bytes[0] as f32 / 255.0, bytes[1] as f32 / 255.0, bytes[2] as f32 / 255.0])
}

fn encode_for(path: &Path, image: &Image, depth: BitDepth, allowed: &[&str]) -> Result<Vec<u8>, Error> {
    let ext = extension(path);
    if !allowed.contains(&ext.as_str()) {
        return Err(Error::file(
            path,
            format!("unsupported extension '.{ext}' here (use {})", allowed.join(" or ")),
        ));
    }
    Ok(if ext == "exr" { encode_exr(image)? } else { encode_png(image, depth)? })
}

/// Checks the request, bakes and writes the outputs.
pub fn run(req: &Request) -> Result<Report, Error> {
    let o = &req.options;
    for (flag, v) in [("--max-front", o.max_front), ("--max-back", o.max_back)] {
        if let Some(v) = v {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::Input(format!("{flag}: must be a finite distance >= 0 (got {v})")));
            }
        }
    }
    check_resolution(o.width)?;
    let low = read_mesh(&req.low)?;
    if low.uvs.is_none() {
        return Err(Error::file(&req.low, "the low mesh has no UVs (run `kiln atlas` first)"));
    }
    let high = read_mesh(&req.high)?;
    let cage = match &req.cage {
        Some(p) => {
            let c = read_mesh(p)?;
            if c.indices.len() != low.indices.len() {
                return Err(Error::file(
                    p,
                    format!(
                        "the cage has {} triangles but the low mesh has {}: a cage must be the low mesh pushed outward",
                        c.indices.len(),
                        low.indices.len()
                    ),
                ));
            }
            Some(c)
        }
        None => None,
    };
    let bits = if extension(&req.output) == "exr" { 32 } else { req.bits };
    let need = crate::memory::normal_map(&low, &high, cage.is_some(), o, bits);
    let what = format!("a {r}x{r} normal bake", r = o.width);
    crate::memory::check(&req.low, &what, need, req.max_memory)?;
    if req.cage.is_none() && o.max_front == Some(0.0) && o.max_back == Some(0.0) {
        return Err(Error::Input("--max-front/--max-back: the ray window is empty".into()));
    }
    let baked = bake_normal_map(&low, &high, cage.as_ref(), o).map_err(|e| Error::file(&req.low, e))?;
    let depth = if req.bits == 16 { BitDepth::Sixteen } else { BitDepth::Eight };

    // Encode everything first, then write: a failure leaves no output at all.
    let mut files: Vec<(&Path, Vec<u8>)> =
        vec![(&req.output, encode_for(&req.output, &baked.normal, depth, &["png", "exr"])?)];
    if let (Some(p), Some(h)) = (&req.height, &baked.height) {
        files.push((p, encode_for(p, h, depth, &["exr"])?));
    }
    if let Some(p) = &req.miss_mask {
        files.push((p, encode_for(p, &baked.miss_mask, BitDepth::Eight, &["png"])?));
    }
    for (path, bytes) in &files {
        kiln_bake::io::write_atomic(path, bytes)?;
    }
    let show = |p: &Option<PathBuf>| p.as_ref().map(|p| p.display().to_string());
    Ok(Report {
        command: "normal",
        low: req.low.display().to_string(),
        high: req.high.display().to_string(),
        cage: show(&req.cage),
        output: req.output.display().to_string(),
        height_map: show(&req.height),
        miss_mask: show(&req.miss_mask),
        bits: req.bits,
        low_geometry: survey(&low),
        high_geometry: survey(&high),
        stats: baked.stats,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_parse_both_ways_and_reject_junk() {
        assert_eq!(parse_color("255,0,0").unwrap(), [1.0, 0.0, 0.0]);
        assert_eq!(parse_color("#00ff00").unwrap(), [0.0, 1.0, 0.0]);
        assert!(parse_color("256,0,0").is_err());
        assert!(parse_color("#12345").is_err());
        assert!(parse_color("red").is_err());
    }
}
