//! One PSNR definition for every encoder, as `shared/reference/bc/anchors.md` states it:
//! PSNR = 10·log10(255² / MSE) over the original W×H texels (block padding excluded), MSE pooled
//! over the format's channels (BC1/BC3/BC7 R,G,B; BC4 R; BC5 R,G; alpha separately).
//!
//! Every encoder's blocks are decoded by kiln's own decoders:
//! - BC1–BC5: the *exact* decode (`psnr_exact` of the anchors and of `bc_psnr.py`): the block
//!   interpolation evaluated in float as the D3D10 functional specification states it (5:6:5
//!   endpoints expanded to `c·255/31`, `c·255/63`; no 8-bit rounding of the interpolants), built
//!   on `kiln_bake::bc::palette`.
//! - BC7: kiln's integer decoder (`bc7::decode_block`), exact by the specification.
//!
//! The 8-bit decode of `kiln_bake::bc::decode` (bit-exact with texture2ddecoder, the anchors'
//! headline `psnr`) is reported beside it in the JSON.

use kiln_bake::bc::{self, palette};
use kiln_bake::texture::TextureFormat;

/// Decodes one level to float RGBA in [0, 255] (`w·h·4`), exactly for BC1–BC5 (see the module
/// doc), by the integer decoder for BC7. BC4 fills R, BC5 R and G; missing channels are 0 (A 255).
pub fn decode_exact(format: TextureFormat, data: &[u8], w: usize, h: usize) -> Vec<f32> {
    let unit = format.unit_bytes();
    let bw = w.div_ceil(4);
    let mut out = vec![0f32; w * h * 4];
    for by in 0..h.div_ceil(4) {
        for bx in 0..bw {
            let b = &data[(by * bw + bx) * unit..(by * bw + bx + 1) * unit];
            let texels = decode_block_exact(format, b);
            for (t, texel) in texels.iter().enumerate() {
                let (x, y) = (bx * 4 + t % 4, by * 4 + t / 4);
                if x < w && y < h {
                    out[(y * w + x) * 4..(y * w + x) * 4 + 4].copy_from_slice(texel);
                }
            }
        }
    }
    out
}

fn decode_block_exact(format: TextureFormat, b: &[u8]) -> [[f32; 4]; 16] {
    match format {
        TextureFormat::Bc1 => colour_exact(&b[..8], false),
        TextureFormat::Bc3 => {
            let mut t = colour_exact(&b[8..16], true);
            let a = channel_exact(&b[..8]);
            for (texel, a) in t.iter_mut().zip(a) {
                texel[3] = a;
            }
            t
        }
        TextureFormat::Bc4 => {
            let r = channel_exact(b);
            std::array::from_fn(|i| [r[i], 0.0, 0.0, 255.0])
        }
        TextureFormat::Bc5 => {
            let (r, g) = (channel_exact(&b[..8]), channel_exact(&b[8..16]));
            std::array::from_fn(|i| [r[i], g[i], 0.0, 255.0])
        }
        _ => bc::bc7::decode_block(b).map(|p| p.map(f32::from)),
    }
}

/// A BC1-style colour block; BC3's colour block is always in 4-colour mode.
fn colour_exact(b: &[u8], always_four: bool) -> [[f32; 4]; 16] {
    let c0 = u16::from_le_bytes([b[0], b[1]]);
    let c1 = u16::from_le_bytes([b[2], b[3]]);
    let four = always_four || c0 > c1;
    let pal = palette::bc1_palette_f32(c0, c1, four);
    let idx = u32::from_le_bytes([b[4], b[5], b[6], b[7]]);
    std::array::from_fn(|t| {
        let i = ((idx >> (2 * t)) & 3) as usize;
        let a = if !four && i == 3 { 0.0 } else { 255.0 };
        [pal[i][0], pal[i][1], pal[i][2], a]
    })
}

/// A BC4-style single-channel block (BC3 alpha, BC4, each half of BC5).
fn channel_exact(b: &[u8]) -> [f32; 16] {
    let pal = palette::bc4_palette_f32(b[0], b[1]);
    let bits = b[2..8].iter().rev().fold(0u64, |acc, &v| (acc << 8) | v as u64);
    std::array::from_fn(|t| pal[((bits >> (3 * t)) & 7) as usize])
}

/// PSNR (dB) of `decoded` (float RGBA, w·h·4) against the 8-bit `source` over `chans`;
/// `None` when lossless.
pub fn psnr(source: &[u8], decoded: &[f32], chans: &[usize]) -> Option<f64> {
    let mut se = 0f64;
    for (s, d) in source.chunks_exact(4).zip(decoded.chunks_exact(4)) {
        for &c in chans {
            se += (s[c] as f64 - d[c] as f64).powi(2);
        }
    }
    let mse = se / (source.len() / 4 * chans.len()) as f64;
    (mse > 0.0).then(|| 10.0 * (255.0 * 255.0 / mse).log10())
}

/// Mean and maximum angle (degrees) between the tangent-space normals of `source` and `decoded`,
/// each read as X = 2R/255 − 1, Y = 2G/255 − 1, Z = √(1 − X² − Y²) (BC5 normal maps).
pub fn normal_angle_deg(source: &[u8], decoded: &[f32]) -> (f64, f64) {
    let n = |r: f64, g: f64| {
        let (x, y) = (2.0 * r / 255.0 - 1.0, 2.0 * g / 255.0 - 1.0);
        let z = (1.0 - x * x - y * y).max(0.0).sqrt();
        let l = (x * x + y * y + z * z).sqrt().max(1e-12);
        [x / l, y / l, z / l]
    };
    let (mut sum, mut max, mut count) = (0f64, 0f64, 0usize);
    for (s, d) in source.chunks_exact(4).zip(decoded.chunks_exact(4)) {
        let a = n(s[0] as f64, s[1] as f64);
        let b = n(d[0] as f64, d[1] as f64);
        let dot = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).clamp(-1.0, 1.0);
        let deg = dot.acos().to_degrees();
        sum += deg;
        max = max.max(deg);
        count += 1;
    }
    (sum / count.max(1) as f64, max)
}
