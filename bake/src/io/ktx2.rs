//! Khronos KTX 2.0 (`.ktx2`) files: 2D textures with mip levels, no supercompression.
//!
//! Layout written: the 80-byte header, the level index (one entry per level, level 0 first),
//! the Data Format Descriptor (one Khronos basic descriptor block, version 2), a key/value
//! block with `KTXwriter`, then the level data stored smallest level first as the
//! specification requires, each level aligned to `lcm(texel block size, 4)` bytes.
//!
//! `vkFormat`: BC1 is written as `BC1_RGBA_*` (kiln's BC1 decoders honour the transparent
//! index of 3-colour blocks, as D3D does), BC3 `BC3_*`, BC4 `BC4_UNORM`, BC5 `BC5_UNORM`,
//! BC6H `BC6H_UFLOAT_BLOCK` / `BC6H_SFLOAT_BLOCK`, BC7 `BC7_*`; uncompressed `R8_*`, `R8G8_*`,
//! `R8G8B8A8_*` (UNORM or SRGB), `R16G16B16A16_SFLOAT` and `R32G32B32A32_SFLOAT`. The DFD
//! states the colour model (BC1A…BC7 or RGBSDA), BT.709
//! primaries, the sRGB or linear transfer function and one sample per channel (alpha samples
//! of sRGB formats carry the LINEAR qualifier; float samples the FLOAT and, when signed, SIGNED
//! qualifiers with the bounds 0 or -1.0 and 1.0 as 32-bit floats, as libktx writes them).
//!
//! Reading accepts those formats (and `BC1_RGB_*`), checks the header, level index and sizes,
//! and rejects supercompression, arrays, cube maps and 3D textures with a message.
//!
//! Reference: Khronos, "KTX File Format Specification 2.0"; "Khronos Data Format
//! Specification 1.3" (basic descriptor block, sections 5 and 10).

use super::u32_at;
use crate::error::{Error, Result};
use crate::texture::{level_dims, Texture, TextureFormat};
use std::path::Path;

/// The 12-byte KTX2 file identifier.
pub const IDENTIFIER: &[u8; 12] = b"\xABKTX 20\xBB\r\n\x1A\n";

/// VkFormat code written for a format.
pub fn vk_format(format: TextureFormat, srgb: bool) -> u32 {
    match (format, srgb) {
        (TextureFormat::Bc1, false) => 133,
        (TextureFormat::Bc1, true) => 134,
        (TextureFormat::Bc3, false) => 137,
        (TextureFormat::Bc3, true) => 138,
        (TextureFormat::Bc4, _) => 139,
        (TextureFormat::Bc5, _) => 141,
        (TextureFormat::Bc6h, _) => 143,
        (TextureFormat::Bc6hSf16, _) => 144,
        (TextureFormat::Bc7, false) => 145,
        (TextureFormat::Bc7, true) => 146,
        (TextureFormat::R8, false) => 9,
        (TextureFormat::R8, true) => 15,
        (TextureFormat::Rg8, false) => 16,
        (TextureFormat::Rg8, true) => 22,
        (TextureFormat::Rgba8, false) => 37,
        (TextureFormat::Rgba8, true) => 43,
        (TextureFormat::Rgba16F, _) => 97,
        (TextureFormat::Rgba32F, _) => 109,
    }
}

fn from_vk(code: u32) -> Option<(TextureFormat, bool)> {
    Some(match code {
        131 | 133 => (TextureFormat::Bc1, false),
        132 | 134 => (TextureFormat::Bc1, true),
        137 => (TextureFormat::Bc3, false),
        138 => (TextureFormat::Bc3, true),
        139 => (TextureFormat::Bc4, false),
        141 => (TextureFormat::Bc5, false),
        143 => (TextureFormat::Bc6h, false),
        144 => (TextureFormat::Bc6hSf16, false),
        145 => (TextureFormat::Bc7, false),
        146 => (TextureFormat::Bc7, true),
        9 => (TextureFormat::R8, false),
        15 => (TextureFormat::R8, true),
        16 => (TextureFormat::Rg8, false),
        22 => (TextureFormat::Rg8, true),
        37 => (TextureFormat::Rgba8, false),
        43 => (TextureFormat::Rgba8, true),
        97 => (TextureFormat::Rgba16F, false),
        109 => (TextureFormat::Rgba32F, false),
        _ => return None,
    })
}

/// Alignment of level data: lcm(texel block size, 4).
fn alignment(format: TextureFormat) -> usize {
    let b = format.unit_bytes();
    let gcd = |mut a: usize, mut b: usize| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    b * 4 / gcd(b, 4)
}

const MODEL_RGBSDA: u8 = 1;
const QUALIFIER_LINEAR: u8 = 0x10;
const QUALIFIER_SIGNED: u8 = 0x40;
const QUALIFIER_FLOAT: u8 = 0x80;
const CHANNEL_ALPHA: u8 = 15;

/// One DFD sample: bit offset, bit length, channel type (id and qualifiers), lower, upper.
type Sample = (u16, u8, u8, u32, u32);

/// The Data Format Descriptor (with its leading totalSize word) for a format.
fn dfd(format: TextureFormat, srgb: bool) -> Vec<u8> {
    let alpha = if srgb { CHANNEL_ALPHA | QUALIFIER_LINEAR } else { CHANNEL_ALPHA };
    // (bit offset, bit length, channel type, lower, upper)
    let full = 0xFFFF_FFFFu32;
    let (model, samples): (u8, Vec<Sample>) = match format {
        TextureFormat::Bc1 => (128, vec![(0, 64, 1, 0, full)]), // BC1A, channel ALPHAPRESENT
        TextureFormat::Bc3 => (130, vec![(0, 64, alpha, 0, full), (64, 64, 0, 0, full)]),
        TextureFormat::Bc4 => (131, vec![(0, 64, 0, 0, full)]),
        TextureFormat::Bc5 => (132, vec![(0, 64, 0, 0, full), (64, 64, 1, 0, full)]),
        TextureFormat::Bc6h => (133, vec![(0, 128, QUALIFIER_FLOAT, 0, 1.0f32.to_bits())]),
        TextureFormat::Bc6hSf16 => {
            (133, vec![(0, 128, QUALIFIER_FLOAT | QUALIFIER_SIGNED, (-1.0f32).to_bits(), 1.0f32.to_bits())])
        }
        TextureFormat::Bc7 => (134, vec![(0, 128, 0, 0, full)]),
        TextureFormat::R8 => (MODEL_RGBSDA, vec![(0, 8, 0, 0, 255)]),
        TextureFormat::Rg8 => (MODEL_RGBSDA, vec![(0, 8, 0, 0, 255), (8, 8, 1, 0, 255)]),
        TextureFormat::Rgba8 => (
            MODEL_RGBSDA,
            vec![(0, 8, 0, 0, 255), (8, 8, 1, 0, 255), (16, 8, 2, 0, 255), (24, 8, alpha, 0, 255)],
        ),
        TextureFormat::Rgba16F | TextureFormat::Rgba32F => {
            let q = QUALIFIER_FLOAT | QUALIFIER_SIGNED;
            let (lo, hi) = ((-1.0f32).to_bits(), 1.0f32.to_bits());
            let bits = 8 * format.unit_bytes() as u16 / 4;
            let chan = [q, q | 1, q | 2, q | CHANNEL_ALPHA];
            (MODEL_RGBSDA, (0..4).map(|k| (k * bits, bits as u8, chan[k as usize], lo, hi)).collect())
        }
    };
    let block_size = 24 + 16 * samples.len();
    let mut out = Vec::with_capacity(4 + block_size);
    out.extend_from_slice(&((4 + block_size) as u32).to_le_bytes());
    out.extend_from_slice(&0u32.to_le_bytes()); // vendor 0 (Khronos), descriptor type 0 (basic)
    out.extend_from_slice(&(2u32 | (block_size as u32) << 16).to_le_bytes()); // version 2
    let transfer = if srgb { 2 } else { 1 };
    out.extend_from_slice(&[model, 1, transfer, 0]); // model, BT.709 primaries, transfer, straight alpha
    let dims = if format.is_block_compressed() { [3, 3, 0, 0] } else { [0, 0, 0, 0] };
    out.extend_from_slice(&dims);
    let mut planes = [0u8; 8];
    planes[0] = format.unit_bytes() as u8;
    out.extend_from_slice(&planes);
    for (bit, len, chan, lo, hi) in samples {
        out.extend_from_slice(&bit.to_le_bytes());
        out.push(len - 1);
        out.push(chan);
        out.extend_from_slice(&[0; 4]); // sample position
        out.extend_from_slice(&lo.to_le_bytes());
        out.extend_from_slice(&hi.to_le_bytes());
    }
    out
}

/// Serialises a texture as KTX2 bytes.
pub fn encode_ktx2(tex: &Texture) -> Result<Vec<u8>> {
    tex.validate().map_err(|m| Error::Invalid(format!("cannot write KTX2: {m}")))?;
    let n = tex.levels.len();
    let dfd = dfd(tex.format, tex.srgb);
    let mut kvd = Vec::new();
    let entry = concat!("KTXwriter\0kiln ", env!("CARGO_PKG_VERSION"), "\0").as_bytes();
    kvd.extend_from_slice(&(entry.len() as u32).to_le_bytes());
    kvd.extend_from_slice(entry);
    while kvd.len() % 4 != 0 {
        kvd.push(0);
    }
    let dfd_off = 80 + 24 * n;
    let kvd_off = dfd_off + dfd.len();
    let mut pos = kvd_off + kvd.len();
    let align = alignment(tex.format);
    let mut offsets = vec![0usize; n];
    for i in (0..n).rev() {
        pos = pos.div_ceil(align) * align;
        offsets[i] = pos;
        pos += tex.levels[i].len();
    }
    let mut out = Vec::with_capacity(pos);
    out.extend_from_slice(IDENTIFIER);
    let type_size = match tex.format {
        TextureFormat::Rgba16F => 2,
        TextureFormat::Rgba32F => 4,
        _ => 1,
    };
    for v in [vk_format(tex.format, tex.srgb), type_size, tex.width, tex.height, 0, 0, 1, n as u32, 0] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for v in [dfd_off, dfd.len(), kvd_off, kvd.len()] {
        out.extend_from_slice(&(v as u32).to_le_bytes());
    }
    out.extend_from_slice(&[0u8; 16]); // no supercompression global data
    for (i, level) in tex.levels.iter().enumerate() {
        for v in [offsets[i], level.len(), level.len()] {
            out.extend_from_slice(&(v as u64).to_le_bytes());
        }
    }
    out.extend_from_slice(&dfd);
    out.extend_from_slice(&kvd);
    for i in (0..n).rev() {
        out.resize(offsets[i], 0);
        out.extend_from_slice(&tex.levels[i]);
    }
    Ok(out)
}

/// Writes a texture to `path` as KTX2, atomically.
pub fn write_ktx2(path: &Path, tex: &Texture) -> Result<()> {
    super::write_container(path, tex, encode_ktx2)
}

/// Reads a KTX2 file.
pub fn read_ktx2(path: &Path) -> Result<Texture> {
    parse_ktx2(path, &super::read_file(path)?)
}

fn u64_at(b: &[u8], off: usize) -> u64 {
    u32_at(b, off) as u64 | (u32_at(b, off + 4) as u64) << 32
}

/// Parses KTX2 bytes (`path` only names the file in messages).
pub fn parse_ktx2(path: &Path, b: &[u8]) -> Result<Texture> {
    let err = |m: String| Error::format(path, m);
    if b.len() < 80 || &b[..12] != IDENTIFIER {
        return Err(err("not a KTX2 file (needs the KTX 20 identifier and an 80-byte header)".into()));
    }
    let vk = u32_at(b, 12);
    let (format, srgb) = from_vk(vk).ok_or_else(|| {
        err(format!(
            "vkFormat {vk} is not supported (kiln reads BC1/3/4/5/6H/7, R8, RG8, RGBA8, RGBA16F, RGBA32F)"
        ))
    })?;
    let width = u32_at(b, 20);
    let height = u32_at(b, 24);
    let depth = u32_at(b, 28);
    let layers = u32_at(b, 32);
    let faces = u32_at(b, 36);
    let n = u32_at(b, 40).max(1) as usize;
    let scheme = u32_at(b, 44);
    if scheme != 0 {
        return Err(err(format!("supercompression scheme {scheme} is not supported (only none)")));
    }
    if depth > 1 || layers > 1 || faces != 1 {
        return Err(err(format!(
            "only plain 2D textures are supported (depth {depth}, layers {layers}, faces {faces})"
        )));
    }
    if width == 0 || height == 0 {
        return Err(err(format!("zero dimension {width}x{height} (1D textures are not supported)")));
    }
    super::check_size(width, height, n, "levelCount").map_err(err)?;
    if b.len() < 80 + 24 * n {
        return Err(err("truncated level index".into()));
    }
    let mut levels = Vec::with_capacity(n);
    for i in 0..n {
        let e = 80 + 24 * i;
        let (off, len, ulen) = (u64_at(b, e), u64_at(b, e + 8), u64_at(b, e + 16));
        let (w, h) = level_dims(width, height, i);
        let need = format.level_bytes(w, h) as u64;
        if len != need || ulen != len {
            return Err(err(format!(
                "level {i} ({w}x{h}) has byteLength {len}, uncompressed {ulen}; needs {need}"
            )));
        }
        if off.checked_add(len).is_none_or(|end| end > b.len() as u64) {
            return Err(err(format!(
                "truncated: level {i} needs {len} bytes from offset {off}, file has {}",
                b.len()
            )));
        }
        levels.push(b[off as usize..(off + len) as usize].to_vec());
    }
    super::validated(path, Texture { format, srgb, width, height, levels })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(format: TextureFormat, srgb: bool, w: u32, h: u32, n: usize) -> Texture {
        Texture::patterned(format, srgb, w, h, n, 5)
    }

    #[test]
    fn every_format_round_trips_with_aligned_levels_smallest_first() {
        crate::io::for_each_format_and_srgb(|format, srgb| {
            if srgb && !format.has_srgb() {
                return;
            }
            let tex = sample(format, srgb, 7, 3, 3);
            let bytes = encode_ktx2(&tex).unwrap();
            let back = parse_ktx2(Path::new("t.ktx2"), &bytes).unwrap();
            assert_eq!(back, tex, "{format} srgb={srgb}");
            let offs: Vec<u64> = (0..3).map(|i| u64_at(&bytes, 80 + 24 * i)).collect();
            assert!(offs[0] > offs[1] && offs[1] > offs[2]);
            assert!(offs.iter().all(|o| o % alignment(format) as u64 == 0));
            // DFD: totalSize matches dfdByteLength, transfer function matches sRGB.
            let dfd_off = u32_at(&bytes, 48) as usize;
            assert_eq!(u32_at(&bytes, dfd_off), u32_at(&bytes, 52));
            assert_eq!(bytes[dfd_off + 14], if srgb { 2 } else { 1 });
        });
    }

    #[test]
    fn corrupt_files_are_refused_with_a_reason() {
        let good = encode_ktx2(&sample(TextureFormat::Bc7, false, 6, 6, 3)).unwrap();
        let p = Path::new("bad.ktx2");
        let e = parse_ktx2(p, &good[..good.len() - 20]).unwrap_err().to_string();
        assert!(e.contains("bad.ktx2"), "{e}");
        let mut sc = good.clone();
        sc[44] = 2;
        assert!(parse_ktx2(p, &sc).unwrap_err().to_string().contains("supercompression"));
        let mut len = good.clone();
        len[88] = 8;
        assert!(parse_ktx2(p, &len).is_err());
        let mut vk = good.clone();
        vk[12] = 200;
        assert!(parse_ktx2(p, &vk).is_err());
        let mut huge = good;
        huge[40] = 9;
        assert!(parse_ktx2(p, &huge).is_err());
    }

    /// The DFDs of the float formats as libktx writes them: BC6H model 133 with one 128-bit
    /// FLOAT (and SIGNED) sample, RGBA16F four 16-bit FLOAT|SIGNED samples; bounds are 32-bit
    /// floats.
    #[test]
    fn float_formats_have_the_libktx_dfd() {
        let sample_word = |d: &[u8], k: usize, w: usize| u32_at(d, 4 + 24 + 16 * k + 4 * w);
        let d = dfd(TextureFormat::Bc6h, false);
        assert_eq!(d.len(), 4 + 24 + 16);
        assert_eq!(d[12], 133);
        assert_eq!(sample_word(&d, 0, 0), 127 << 16 | (QUALIFIER_FLOAT as u32) << 24);
        assert_eq!((sample_word(&d, 0, 2), sample_word(&d, 0, 3)), (0, 1.0f32.to_bits()));
        let d = dfd(TextureFormat::Bc6hSf16, false);
        assert_eq!(sample_word(&d, 0, 0) >> 24, (QUALIFIER_FLOAT | QUALIFIER_SIGNED) as u32);
        assert_eq!(sample_word(&d, 0, 2), (-1.0f32).to_bits());
        let d = dfd(TextureFormat::Rgba16F, false);
        assert_eq!(d.len(), 4 + 24 + 4 * 16);
        assert_eq!(d[4 + 16], 8, "bytesPlane0");
        for k in 0..4 {
            let w = sample_word(&d, k, 0);
            assert_eq!((w & 0xFFFF, (w >> 16) & 0xFF), (16 * k as u32, 15));
        }
        assert_eq!(sample_word(&d, 3, 0) >> 24, (QUALIFIER_FLOAT | QUALIFIER_SIGNED | CHANNEL_ALPHA) as u32);
        assert_eq!(vk_format(TextureFormat::Bc6h, false), 143);
        assert_eq!(vk_format(TextureFormat::Bc6hSf16, false), 144);
        assert_eq!(vk_format(TextureFormat::Rgba16F, false), 97);
    }
}
