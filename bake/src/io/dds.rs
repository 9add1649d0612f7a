//! DirectDraw Surface (`.dds`) files: 2D textures with mip levels.
//!
//! Writing: BC1/BC3/BC4/BC5 UNORM use the legacy FourCC header (`DXT1`, `DXT5`, `ATI1`,
//! `ATI2`), which every loader reads; BC6H (`BC6H_UF16`, `BC6H_SF16`), BC7, every sRGB format
//! and the uncompressed formats use the `DX10` extension header with a DXGI format
//! (`R8G8B8A8_UNORM[_SRGB]`, `R8_UNORM`, `R8G8_UNORM`, `R16G16B16A16_FLOAT`,
//! `R32G32B32A32_FLOAT`). DXGI has no sRGB `R8`/`R8G8`: those are refused (use
//! KTX2). `dwPitchOrLinearSize` is the level-0 byte size for block formats and the row pitch
//! otherwise; mip levels follow level 0 with no padding, as the format prescribes.
//!
//! Reading accepts the same, plus `BC4U`/`BC5U` FourCCs, `*_TYPELESS` DXGI formats (read as
//! UNORM), legacy uncompressed 32-bit RGBA/BGRA masks and 8-bit luminance. Cube maps, volumes
//! and arrays are rejected with a message naming the file.
//!
//! Reference: Microsoft, "DDS programming guide" (DDS_HEADER, DDS_HEADER_DXT10).

use super::u32_at;
use crate::error::{Error, Result};
use crate::texture::{level_dims, Texture, TextureFormat};
use std::path::Path;

const DDSD_CAPS: u32 = 0x1;
const DDSD_HEIGHT: u32 = 0x2;
const DDSD_WIDTH: u32 = 0x4;
const DDSD_PITCH: u32 = 0x8;
const DDSD_PIXELFORMAT: u32 = 0x1000;
const DDSD_MIPMAPCOUNT: u32 = 0x20000;
const DDSD_LINEARSIZE: u32 = 0x80000;
const DDSD_DEPTH: u32 = 0x80_0000;
const DDPF_ALPHAPIXELS: u32 = 0x1;
const DDPF_FOURCC: u32 = 0x4;
const DDPF_RGB: u32 = 0x40;
const DDPF_LUMINANCE: u32 = 0x20000;
const DDSCAPS_COMPLEX: u32 = 0x8;
const DDSCAPS_TEXTURE: u32 = 0x1000;
const DDSCAPS_MIPMAP: u32 = 0x40_0000;
const DDSCAPS2_CUBEMAP: u32 = 0x200;
const DDSCAPS2_VOLUME: u32 = 0x20_0000;
const DIMENSION_TEXTURE2D: u32 = 3;
const MISC_TEXTURECUBE: u32 = 0x4;

/// DXGI_FORMAT code of a format (`None`: no such DXGI format).
pub fn dxgi_format(format: TextureFormat, srgb: bool) -> Option<u32> {
    Some(match (format, srgb) {
        (TextureFormat::Bc1, false) => 71,
        (TextureFormat::Bc1, true) => 72,
        (TextureFormat::Bc3, false) => 77,
        (TextureFormat::Bc3, true) => 78,
        (TextureFormat::Bc4, false) => 80,
        (TextureFormat::Bc5, false) => 83,
        (TextureFormat::Bc6h, false) => 95,
        (TextureFormat::Bc6hSf16, false) => 96,
        (TextureFormat::Bc7, false) => 98,
        (TextureFormat::Bc7, true) => 99,
        (TextureFormat::Rgba8, false) => 28,
        (TextureFormat::Rgba8, true) => 29,
        (TextureFormat::R8, false) => 61,
        (TextureFormat::Rg8, false) => 49,
        (TextureFormat::Rgba16F, false) => 10,
        (TextureFormat::Rgba32F, false) => 2,
        _ => return None,
    })
}

/// The format of a DXGI_FORMAT code kiln reads (`*_TYPELESS` read as UNORM).
fn from_dxgi(code: u32) -> Option<(TextureFormat, bool)> {
    Some(match code {
        70 | 71 => (TextureFormat::Bc1, false),
        72 => (TextureFormat::Bc1, true),
        76 | 77 => (TextureFormat::Bc3, false),
        78 => (TextureFormat::Bc3, true),
        79 | 80 => (TextureFormat::Bc4, false),
        82 | 83 => (TextureFormat::Bc5, false),
        94 | 95 => (TextureFormat::Bc6h, false),
        96 => (TextureFormat::Bc6hSf16, false),
        97 | 98 => (TextureFormat::Bc7, false),
        99 => (TextureFormat::Bc7, true),
        27 | 28 => (TextureFormat::Rgba8, false),
        29 => (TextureFormat::Rgba8, true),
        60 | 61 => (TextureFormat::R8, false),
        48 | 49 => (TextureFormat::Rg8, false),
        10 => (TextureFormat::Rgba16F, false),
        1 | 2 => (TextureFormat::Rgba32F, false),
        _ => return None,
    })
}

fn legacy_fourcc(format: TextureFormat, srgb: bool) -> Option<&'static [u8; 4]> {
    match (format, srgb) {
        (TextureFormat::Bc1, false) => Some(b"DXT1"),
        (TextureFormat::Bc3, false) => Some(b"DXT5"),
        (TextureFormat::Bc4, false) => Some(b"ATI1"),
        (TextureFormat::Bc5, false) => Some(b"ATI2"),
        _ => None,
    }
}

/// Serialises a texture as DDS bytes.
pub fn encode_dds(tex: &Texture) -> Result<Vec<u8>> {
    tex.validate().map_err(|m| Error::Invalid(format!("cannot write DDS: {m}")))?;
    let dxgi = dxgi_format(tex.format, tex.srgb).ok_or_else(|| {
        Error::Invalid(format!(
            "DDS (DXGI) has no {}{} format; write .ktx2 instead",
            tex.format,
            if tex.srgb { " sRGB" } else { "" }
        ))
    })?;
    let fourcc = legacy_fourcc(tex.format, tex.srgb);
    let n = tex.levels.len() as u32;
    let mut flags = DDSD_CAPS | DDSD_HEIGHT | DDSD_WIDTH | DDSD_PIXELFORMAT;
    let pitch = if tex.format.is_block_compressed() {
        flags |= DDSD_LINEARSIZE;
        tex.levels[0].len() as u32
    } else {
        flags |= DDSD_PITCH;
        tex.width * tex.format.unit_bytes() as u32
    };
    let mut caps = DDSCAPS_TEXTURE;
    if n > 1 {
        flags |= DDSD_MIPMAPCOUNT;
        caps |= DDSCAPS_MIPMAP | DDSCAPS_COMPLEX;
    }
    let total: usize = tex.levels.iter().map(Vec::len).sum();
    let mut out = Vec::with_capacity(148 + total);
    let put = |v: u32, out: &mut Vec<u8>| out.extend_from_slice(&v.to_le_bytes());
    out.extend_from_slice(b"DDS ");
    for v in [124, flags, tex.height, tex.width, pitch, 0, n] {
        put(v, &mut out);
    }
    out.extend_from_slice(&[0u8; 44]); // dwReserved1[11]
    put(32, &mut out); // DDS_PIXELFORMAT.dwSize
    put(DDPF_FOURCC, &mut out);
    out.extend_from_slice(fourcc.unwrap_or(b"DX10"));
    out.extend_from_slice(&[0u8; 20]); // bit count and masks
    for v in [caps, 0, 0, 0, 0] {
        put(v, &mut out);
    }
    if fourcc.is_none() {
        for v in [dxgi, DIMENSION_TEXTURE2D, 0, 1, 0] {
            put(v, &mut out);
        }
    }
    for level in &tex.levels {
        out.extend_from_slice(level);
    }
    Ok(out)
}

/// Writes a texture to `path` as DDS, atomically.
pub fn write_dds(path: &Path, tex: &Texture) -> Result<()> {
    super::write_container(path, tex, encode_dds)
}

/// Reads a DDS file.
pub fn read_dds(path: &Path) -> Result<Texture> {
    parse_dds(path, &super::read_file(path)?)
}

/// How the texels of a legacy uncompressed DDS map to kiln's byte order.
enum Swizzle {
    None,
    BgraToRgba,
    BgrxToRgba,
}

/// Parses DDS bytes (`path` only names the file in messages).
pub fn parse_dds(path: &Path, b: &[u8]) -> Result<Texture> {
    let err = |m: String| Error::format(path, m);
    if b.len() < 128 || &b[..4] != b"DDS " {
        return Err(err("not a DDS file (needs the 'DDS ' magic and a 124-byte header)".into()));
    }
    if u32_at(b, 4) != 124 || u32_at(b, 76) != 32 {
        return Err(err("corrupt DDS header (dwSize must be 124 and ddspf.dwSize 32)".into()));
    }
    let flags = u32_at(b, 8);
    let height = u32_at(b, 12);
    let width = u32_at(b, 16);
    let depth = u32_at(b, 24);
    let mips = u32_at(b, 28).max(1) as usize;
    let pf_flags = u32_at(b, 80);
    let fourcc: [u8; 4] = b[84..88].try_into().unwrap_or([0; 4]);
    let bit_count = u32_at(b, 88);
    let masks = [u32_at(b, 92), u32_at(b, 96), u32_at(b, 100), u32_at(b, 104)];
    let caps2 = u32_at(b, 112);
    if caps2 & (DDSCAPS2_CUBEMAP | DDSCAPS2_VOLUME) != 0 || (flags & DDSD_DEPTH != 0 && depth > 1) {
        return Err(err("cube maps and volume textures are not supported".into()));
    }
    let mut offset = 128;
    let mut swizzle = Swizzle::None;
    let (format, srgb) = if pf_flags & DDPF_FOURCC != 0 {
        match &fourcc {
            b"DXT1" => (TextureFormat::Bc1, false),
            b"DXT5" => (TextureFormat::Bc3, false),
            b"ATI1" | b"BC4U" => (TextureFormat::Bc4, false),
            b"ATI2" | b"BC5U" => (TextureFormat::Bc5, false),
            b"DX10" => {
                if b.len() < 148 {
                    return Err(err("DX10 header truncated".into()));
                }
                offset = 148;
                let dxgi = u32_at(b, 128);
                if u32_at(b, 132) != DIMENSION_TEXTURE2D {
                    return Err(err(format!("resource dimension {} is not a 2D texture", u32_at(b, 132))));
                }
                if u32_at(b, 136) & MISC_TEXTURECUBE != 0 {
                    return Err(err("cube maps are not supported".into()));
                }
                if u32_at(b, 140) > 1 {
                    return Err(err(format!("texture arrays ({} slices) are not supported", u32_at(b, 140))));
                }
                from_dxgi(dxgi).ok_or_else(|| {
                    err(format!("DXGI format {dxgi} is not supported (kiln reads BC1/3/4/5/6H/7, RGBA8, RG8, R8, RGBA16F, RGBA32F)"))
                })?
            }
            other => {
                return Err(err(format!(
                    "FourCC '{}' is not supported (kiln reads DXT1, DXT5, ATI1/BC4U, ATI2/BC5U, DX10)",
                    String::from_utf8_lossy(other)
                )))
            }
        }
    } else if pf_flags & DDPF_RGB != 0 && bit_count == 32 {
        match masks {
            [0xFF, 0xFF00, 0xFF_0000, a] if a == 0xFF00_0000 || pf_flags & DDPF_ALPHAPIXELS == 0 => {
                (TextureFormat::Rgba8, false)
            }
            [0xFF_0000, 0xFF00, 0xFF, a] => {
                swizzle = if pf_flags & DDPF_ALPHAPIXELS != 0 && a == 0xFF00_0000 {
                    Swizzle::BgraToRgba
                } else {
                    Swizzle::BgrxToRgba
                };
                (TextureFormat::Rgba8, false)
            }
            _ => {
                return Err(err(format!("uncompressed DDS with channel masks {masks:08x?} is not supported")))
            }
        }
    } else if pf_flags & DDPF_LUMINANCE != 0 && bit_count == 8 {
        (TextureFormat::R8, false)
    } else {
        return Err(err(format!(
            "DDS pixel format (flags {pf_flags:#x}, {bit_count} bits) is not supported"
        )));
    };
    if width == 0 || height == 0 {
        return Err(err(format!("zero dimension {width}x{height}")));
    }
    super::check_size(width, height, mips, "mip count").map_err(err)?;
    let mut levels = Vec::with_capacity(mips);
    for i in 0..mips {
        let (w, h) = level_dims(width, height, i);
        let size = format.level_bytes(w, h);
        let end = offset + size;
        if end > b.len() {
            return Err(err(format!(
                "truncated: level {i} ({w}x{h}) needs bytes {offset}..{end}, the file has {}",
                b.len()
            )));
        }
        let mut data = b[offset..end].to_vec();
        match swizzle {
            Swizzle::None => {}
            Swizzle::BgraToRgba => data.chunks_exact_mut(4).for_each(|p| p.swap(0, 2)),
            Swizzle::BgrxToRgba => data.chunks_exact_mut(4).for_each(|p| {
                p.swap(0, 2);
                p[3] = 255;
            }),
        }
        levels.push(data);
        offset = end;
    }
    super::validated(path, Texture { format, srgb, width, height, levels })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(format: TextureFormat, srgb: bool, w: u32, h: u32, n: usize) -> Texture {
        Texture::patterned(format, srgb, w, h, n, 7)
    }

    #[test]
    fn every_format_round_trips() {
        crate::io::for_each_format_and_srgb(|format, srgb| {
            let tex = sample(format, srgb, 13, 6, 4);
            match encode_dds(&tex) {
                Ok(bytes) => {
                    let back = parse_dds(Path::new("t.dds"), &bytes).unwrap();
                    assert_eq!(back, tex, "{format} srgb={srgb}");
                }
                Err(e) => assert!(
                    srgb && matches!(
                        format,
                        TextureFormat::R8
                            | TextureFormat::Rg8
                            | TextureFormat::Bc4
                            | TextureFormat::Bc5
                            | TextureFormat::Bc6h
                            | TextureFormat::Bc6hSf16
                            | TextureFormat::Rgba16F
                            | TextureFormat::Rgba32F
                    ),
                    "{format} srgb={srgb}: {e}"
                ),
            }
        });
    }

    #[test]
    fn legacy_header_for_bc1_and_dx10_for_bc7() {
        let bytes = encode_dds(&sample(TextureFormat::Bc1, false, 4097, 1, 13)).unwrap();
        assert_eq!(&bytes[84..88], b"DXT1");
        assert_eq!(u32_at(&bytes, 20), 1025 * 8);
        assert_eq!(bytes.len(), 128 + (1025 + 512 + 256 + 128 + 64 + 32 + 16 + 8 + 4 + 2 + 1 + 1 + 1) * 8);
        let bytes = encode_dds(&sample(TextureFormat::Bc7, true, 1, 1, 1)).unwrap();
        assert_eq!(&bytes[84..88], b"DX10");
        assert_eq!(u32_at(&bytes, 128), 99);
        assert_eq!(bytes.len(), 148 + 16);
    }

    #[test]
    fn corrupt_files_are_refused_with_a_reason() {
        let good = encode_dds(&sample(TextureFormat::Bc3, false, 8, 8, 4)).unwrap();
        let p = Path::new("bad.dds");
        let e = parse_dds(p, &good[..good.len() - 1]).unwrap_err().to_string();
        assert!(e.contains("bad.dds") && e.contains("truncated"), "{e}");
        let mut many = good.clone();
        many[28] = 5;
        assert!(parse_dds(p, &many).unwrap_err().to_string().contains("mip count"));
        let mut cube = good.clone();
        cube[113] = 0x02;
        assert!(parse_dds(p, &cube).is_err());
        assert!(parse_dds(p, b"DDS ").is_err());
        assert!(parse_dds(p, &[0u8; 200]).is_err());
    }

    #[test]
    fn legacy_bgra_is_swizzled() {
        let mut bytes = encode_dds(&sample(TextureFormat::Rgba8, false, 1, 1, 1)).unwrap();
        // Turn the DX10 file into a legacy A8R8G8B8 one.
        bytes.drain(128..148);
        bytes[80..84].copy_from_slice(&(DDPF_RGB | DDPF_ALPHAPIXELS).to_le_bytes());
        bytes[88..92].copy_from_slice(&32u32.to_le_bytes());
        for (k, m) in [0xFF_0000u32, 0xFF00, 0xFF, 0xFF00_0000].iter().enumerate() {
            bytes[92 + 4 * k..96 + 4 * k].copy_from_slice(&m.to_le_bytes());
        }
        bytes[128..132].copy_from_slice(&[1, 2, 3, 4]);
        let t = parse_dds(Path::new("x.dds"), &bytes).unwrap();
        assert_eq!(t.levels[0], vec![3, 2, 1, 4]);
    }
}
