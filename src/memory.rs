//! Memory limits of the baking subcommands (`kiln ao`, `kiln normal`, `kiln bake`): the
//! `--max-memory` value and its default sized to the machine, an estimate of a bake's peak
//! resident memory, and the check that refuses a bake whose estimate is over the limit before
//! any work is done (exit 2, one line, nothing written) instead of an out-of-memory kill half-way.
//!
//! **Default limit**: three quarters of `MemAvailable` in `/proc/meminfo` (memory that can be
//! had now without swapping), lowered to the cgroup v2 `memory.max` when that is smaller; when
//! `/proc/meminfo` cannot be read, [`FALLBACK_LIMIT`] (4 GiB).
//!
//! **Estimates** are upper bounds of the peak resident set in bytes: a fixed process base
//! ([`PROCESS_BASE`]: the binary, the allocator's arenas, rayon's thread stacks), the meshes as
//! loaded (counted exactly from their vectors, plus a copy of the low mesh for generated tangents),
//! and the bake's own buffers at their peak: the ray BVH per triangle, every per-texel buffer
//! sized for the whole map (whatever the UV coverage), the rasterizer's per-thread tile samples,
//! and the encoded output files, which are all held in memory before the first one is written.
//! Each baker states its own buffers (`kiln_bake::ao::peak_bytes`, `normal::peak_bytes`,
//! `raster::peak_bytes`, `mip::peak_bytes`, `Mesh::heap_bytes`); this module adds what the
//! pipeline itself holds (the meshes, the encoded outputs). `cli/tests/memory_limits.rs` measures the peak RSS of real bakes (`wait4` `ru_maxrss`) and
//! checks measured ≤ estimate ≤ 4 × measured.

use crate::error::Error;
use kiln_bake::Mesh;
use std::path::Path;

/// The limit used when the machine's memory cannot be read.
pub const FALLBACK_LIMIT: u64 = 4 << 30;

/// Resident memory of a `kiln` process before any bake buffer: binary and libraries, allocator
/// arenas, thread stacks (measured: 5.8 MiB for `kiln info` on a quad, 7 MiB for a 16² AO bake).
pub const PROCESS_BASE: u64 = 8 << 20;

/// `--max-memory` as given, or the machine default; parse errors are usage errors.
pub fn limit(arg: Option<&str>) -> Result<u64, Error> {
    match arg {
        Some(s) => parse_size(s)
            .ok_or_else(|| Error::Input(format!("--max-memory: cannot read '{s}' (e.g. 512M, 4G)"))),
        None => Ok(default_limit()),
    }
}

/// The default `--max-memory` (see the module doc).
pub fn default_limit() -> u64 {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok();
    let field = |name: &str| -> Option<u64> {
        let line = meminfo.as_deref()?.lines().find(|l| l.starts_with(name))?;
        let kib: u64 = line[name.len()..].trim().trim_end_matches("kB").trim().parse().ok()?;
        Some(kib << 10)
    };
    let Some(available) = field("MemAvailable:").or_else(|| field("MemTotal:")) else {
        return FALLBACK_LIMIT;
    };
    let mut limit = available / 4 * 3;
    if let Some(cgroup) =
        std::fs::read_to_string("/sys/fs/cgroup/memory.max").ok().and_then(|s| s.trim().parse::<u64>().ok())
    {
        limit = limit.min(cgroup / 4 * 3);
    }
    limit
}

/// Bytes from `4096`, `512K`, `64M`, `4G`, `1T` (powers of 1024; fractions allowed: `1.5G`).
pub fn parse_size(s: &str) -> Option<u64> {
    let s = s.trim();
    let (num, mult) = match s.char_indices().last()? {
        (i, 'k' | 'K') => (&s[..i], 1u64 << 10),
        (i, 'm' | 'M') => (&s[..i], 1 << 20),
        (i, 'g' | 'G') => (&s[..i], 1 << 30),
        (i, 't' | 'T') => (&s[..i], 1 << 40),
        _ => (s, 1),
    };
    let v: f64 = num.trim().parse().ok()?;
    (v.is_finite() && v >= 0.0).then_some((v * mult as f64) as u64)
}

/// Refuses a bake of `file` whose estimate `need` is over `limit`: one line with both figures.
pub fn check(file: &Path, what: &str, need: u64, limit: u64) -> Result<(), Error> {
    if need <= limit {
        return Ok(());
    }
    Err(Error::file(
        file,
        format!(
            "{what} needs about {} of memory, over the limit of {} (--max-memory; the default is 3/4 of the available memory)",
            human(need),
            human(limit)
        ),
    ))
}

/// `1536 MiB`-style sizes for messages.
pub fn human(bytes: u64) -> String {
    if bytes < 1 << 20 {
        format!("{bytes} B")
    } else if bytes >= 10 << 30 {
        format!("{:.1} GiB", bytes as f64 / (1u64 << 30) as f64)
    } else {
        format!("{} MiB", bytes.div_ceil(1 << 20))
    }
}

/// Bytes of one encoded output of `texels × bytes_per_texel` raw bytes: the raw buffer the
/// encoder fills and the compressed file (at worst a little over the raw size).
fn encoded(texels: u64, bytes_per_texel: u64) -> u64 {
    2 * texels * bytes_per_texel + 4096
}

fn meshes(mesh: &Mesh, others: &[Mesh]) -> u64 {
    mesh.heap_bytes() + others.iter().map(Mesh::heap_bytes).sum::<u64>()
}

/// Peak memory of `kiln ao` baking a `width × height` map of `mesh` with `occluders`, written
/// with `bits` per channel (32 for EXR).
pub fn ao_map(mesh: &Mesh, occluders: &[Mesh], width: u32, height: u32, bits: u32) -> u64 {
    let texels = width as u64 * height as u64;
    PROCESS_BASE
        + meshes(mesh, occluders)
        + kiln_bake::ao::peak_bytes(mesh, occluders, width, height)
        + encoded(texels, (bits as u64 / 8).max(1))
}

/// Peak memory of `kiln ao --high`: the meshes, the baker's buffers and the encoded output.
pub fn ao_map_from_high(
    low: &Mesh,
    high: &Mesh,
    occluders: &[Mesh],
    width: u32,
    height: u32,
    bits: u32,
) -> u64 {
    let texels = width as u64 * height as u64;
    PROCESS_BASE
        + meshes(low, occluders)
        + high.heap_bytes()
        + kiln_bake::ao::peak_bytes_from_high(low, high, occluders, width, height)
        + encoded(texels, (bits as u64 / 8).max(1))
}

/// Peak memory of `kiln ao --per-vertex`: the meshes, the baker's buffers and the written glb
/// (the mesh and its colours, ×2 for the encoder's buffers).
pub fn ao_vertices(mesh: &Mesh, occluders: &[Mesh]) -> u64 {
    PROCESS_BASE
        + meshes(mesh, occluders)
        + kiln_bake::ao::peak_bytes_per_vertex(mesh, occluders)
        + 2 * (mesh.heap_bytes() + mesh.positions.len() as u64 * 16)
}

/// Peak memory of `kiln normal`: `low` (with a cage of the same size when `cage`), `high`, the
/// bake with `options`, a miss mask, the normal map written with `bits` per channel (32 for
/// EXR); all outputs are encoded before the first is written.
pub fn normal_map(
    low: &Mesh,
    high: &Mesh,
    cage: bool,
    options: &kiln_bake::normal::NormalBakeOptions,
    bits: u32,
) -> u64 {
    let texels = options.width as u64 * options.height as u64;
    let meshes = low.heap_bytes() * if cage { 2 } else { 1 } + high.heap_bytes();
    let outputs = encoded(texels, 3 * (bits as u64 / 8).max(1))
        + encoded(texels, 1)
        + if options.height_map { encoded(texels, 4) } else { 0 };
    PROCESS_BASE + meshes + kiln_bake::normal::peak_bytes(low, high, options) + outputs
}

/// What `kiln bake` needs to estimate one asset: the meshes as read, and the size of each
/// source texture (width, height).
pub struct AssetInputs<'a> {
    /// The low mesh.
    pub low: &'a Mesh,
    /// The high mesh, when the config names one.
    pub high: Option<&'a Mesh>,
    /// AO occluders.
    pub occluders: &'a [Mesh],
    /// Width and height of every `[[textures]]` source.
    pub textures: Vec<(u32, u32)>,
}

/// Peak memory of `kiln bake` on one asset. The stages run one after the other, so the estimate
/// is the process base, the meshes (the low mesh twice: as read and with its atlas), the largest
/// stage's own buffers, and every output file, all of which are held until the asset is written.
/// A map or texture being encoded holds its f32 image, the mip chain (4/3 of it), a decoded copy
/// for the PSNR gate and the mip chain's scratch (16 B per texel and channel at 4 channels, as
/// the sources are expanded); it keeps the compressed file (≤ 4/3 B per texel) and an 8-bit PNG
/// preview (≤ 4 B per texel) with ×2 slack. The atlas stage is taken as 1 KiB per low triangle
/// plus 8 B per atlas texel for its packing rasters.
pub fn asset(config: &crate::config::resolved::AssetConfig, inputs: &AssetInputs) -> u64 {
    let meshes = 2 * inputs.low.heap_bytes()
        + inputs.high.map_or(0, Mesh::heap_bytes)
        + inputs.occluders.iter().map(Mesh::heap_bytes).sum::<u64>();
    let kept = |texels: u64| 2 * texels * (2 + 4);
    let mut stages = Vec::new();
    let mut outputs = encoded(0, 0) + inputs.low.heap_bytes();
    if !config.atlas.use_existing_uvs {
        let r = config.atlas.resolution as u64;
        stages.push(inputs.low.indices.len() as u64 * 1024 + r * r * 8);
    }
    if let Some(ao) = &config.maps.ao {
        let (r, texels) = (ao.resolution, ao.resolution as u64 * ao.resolution as u64);
        stages.push(match (ao.from, inputs.high) {
            (kiln_bake::ao::AoSource::High, Some(high)) => {
                kiln_bake::ao::peak_bytes_from_high(inputs.low, high, inputs.occluders, r, r)
            }
            _ => kiln_bake::ao::peak_bytes(inputs.low, inputs.occluders, r, r),
        });
        stages.push(kiln_bake::mip::peak_bytes(r, r));
        outputs += kept(texels);
    }
    if let (Some(n), Some(high)) = (&config.maps.normal, inputs.high) {
        let (r, texels) = (n.resolution, n.resolution as u64 * n.resolution as u64);
        let options = crate::pipeline::normal_options(config);
        stages.push(kiln_bake::normal::peak_bytes(inputs.low, high, &options));
        stages.push(kiln_bake::mip::peak_bytes(r, r));
        outputs += kept(texels) * if options.height_map { 2 } else { 1 };
    }
    for &(w, h) in &inputs.textures {
        stages.push(kiln_bake::mip::peak_bytes(w, h));
        outputs += kept(w as u64 * h as u64);
    }
    PROCESS_BASE + meshes + stages.into_iter().max().unwrap_or(0) + outputs
}

/// Width and height of an image file without decoding it when it is a PNG (the IHDR chunk);
/// other formats are decoded once. A device, FIFO or folder is refused without reading.
pub fn image_size(path: &Path) -> Result<(u32, u32), Error> {
    use std::io::Read;
    let mut head = [0u8; 24];
    // Only a regular file is opened here (opening a FIFO blocks); anything else goes to the
    // checked reader below, which refuses it naming the file.
    let is_regular = std::fs::metadata(path).is_ok_and(|m| m.is_file());
    let is_png = is_regular
        && std::fs::File::open(path)
            .and_then(|mut f| f.read_exact(&mut head))
            .is_ok_and(|_| head.starts_with(b"\x89PNG\r\n\x1a\n") && &head[12..16] == b"IHDR");
    if is_png {
        let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
        return Ok((be(&head[16..20]), be(&head[20..24])));
    }
    let info = kiln_bake::io::image::read_image_info(path)?;
    Ok((info.width, info.height))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_binary_suffixes() {
        assert_eq!(parse_size("4096"), Some(4096));
        assert_eq!(parse_size("512K"), Some(512 << 10));
        assert_eq!(parse_size("64m"), Some(64 << 20));
        assert_eq!(parse_size("1.5G"), Some(3 << 29));
        assert_eq!(parse_size("-1G"), None);
        assert_eq!(parse_size("lots"), None);
    }

    #[test]
    fn the_default_limit_is_a_fraction_of_the_machine() {
        let l = default_limit();
        assert!(l > 64 << 20, "{l}");
        if let Ok(m) = std::fs::read_to_string("/proc/meminfo") {
            let total: u64 = m
                .lines()
                .find_map(|l| l.strip_prefix("MemTotal:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
                .unwrap();
            assert!(l <= (total << 10) / 4 * 3, "{l} over 3/4 of MemTotal");
        }
    }

    #[test]
    fn over_the_limit_is_refused_with_both_figures() {
        let e = check(Path::new("a.glb"), "a 8192x8192 normal bake", 3 << 30, 512 << 20).unwrap_err();
        let m = e.to_string();
        assert!(m.starts_with("a.glb: a 8192x8192 normal bake needs about 3072 MiB"), "{m}");
        assert!(m.contains("limit of 512 MiB"), "{m}");
        assert!(check(Path::new("a.glb"), "x", 10, 10).is_ok());
    }
}
