//! Texture quality metrics: PSNR (over all channels, over chosen channels, per channel of RGBA8
//! codes) and the angular error of normal maps, with the BC5 z rebuild every two-channel normal
//! map needs.
//!
//! Conventions: PSNR in dB as `10·log10(peak² / MSE)`, infinite for identical inputs; float images
//! are compared in their own encoding (sRGB values for sRGB images) with peak 1, 8-bit codes with
//! peak 255. A normal map stores the unit vector `v` as `0.5 + 0.5·v`; a two-channel (BC5) map
//! stores x and y only and z is rebuilt as `√(1 − x² − y²)` (tangent-space normals point out of
//! the surface, z ≥ 0). Angles are in degrees. Cost: one pass over the texels. HDR
//! (float) figures: [`hdr`].

pub mod hdr;

use crate::image::{Image, Image8};
use crate::texture::TextureFormat;

/// The z of a unit tangent-space normal from its x and y (in [-1, 1]): `√(1 − x² − y²)`,
/// 0 where x² + y² > 1.
#[inline]
pub fn reconstruct_z(x: f32, y: f32) -> f32 {
    (1.0 - x * x - y * y).max(0.0).sqrt()
}

/// PSNR in dB of a mean squared error `mse` for values whose full range is `peak`; infinite
/// when `mse` is 0.
pub fn psnr_of_mse(mse: f64, peak: f64) -> f64 {
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (peak * peak / mse).log10()
    }
}

/// PSNR in dB over all channels of two same-sized images with values in [0, 1]; `None` when
/// their sizes or channel counts differ.
pub fn psnr(a: &Image, b: &Image) -> Option<f64> {
    if a.width != b.width || a.height != b.height || a.channels != b.channels {
        return None;
    }
    let mse = a.data.iter().zip(&b.data).map(|(x, y)| ((x - y) as f64).powi(2)).sum::<f64>()
        / a.data.len().max(1) as f64;
    Some(psnr_of_mse(mse, 1.0))
}

/// The RGBA channels a block format stores of a source (BC4: R; BC5: R, G; BC1, BC6H: RGB; BC3/BC7:
/// RGB, plus A when the source has alpha); every channel for the uncompressed formats.
pub fn stored_channels(format: TextureFormat, source_has_alpha: bool) -> &'static [usize] {
    match format {
        TextureFormat::Bc4 | TextureFormat::R8 => &[0],
        TextureFormat::Bc5 | TextureFormat::Rg8 => &[0, 1],
        TextureFormat::Bc1 | TextureFormat::Bc6h | TextureFormat::Bc6hSf16 => &[0, 1, 2],
        _ if source_has_alpha => &[0, 1, 2, 3],
        _ => &[0, 1, 2],
    }
}

/// One texel as RGBA the way the encoders see it (gray → RGB, missing alpha → 1).
fn rgba_of(p: &[f32]) -> [f32; 4] {
    match p.len() {
        1 => [p[0], p[0], p[0], 1.0],
        2 => [p[0], p[0], p[0], p[1]],
        3 => [p[0], p[1], p[2], 1.0],
        _ => [p[0], p[1], p[2], p[3]],
    }
}

/// PSNR in dB of a decoded level against its source over the RGBA `channels` (see
/// [`stored_channels`]), in the images' own encoding. The source is compared as the encoder sees
/// it (gray → RGB, no alpha → 1); a decoded image of one or two channels (BC4: R, BC5: R, G) is
/// indexed as it is, one of three or four as RGBA. `None` when the texel counts differ.
pub fn channel_psnr(decoded: &Image, source: &Image, channels: &[usize]) -> Option<f64> {
    let sc = (source.channels as usize).max(1);
    channel_psnr_of(decoded, source.data.len() / sc, source.data.chunks_exact(sc).map(rgba_of), channels)
}

/// [`channel_psnr`] of an 8-bit source (code `k` read as `k / 255`, as [`Image8::to_float`]),
/// without its float copy.
pub fn channel_psnr8(decoded: &Image, source: &Image8, channels: &[usize]) -> Option<f64> {
    let sc = (source.channels as usize).max(1);
    let mut texel = [0f32; 4];
    let texels = source.data.chunks_exact(sc).map(|p| {
        for (t, &k) in texel.iter_mut().zip(p) {
            *t = k as f32 / 255.0;
        }
        rgba_of(&texel[..sc.min(4)])
    });
    channel_psnr_of(decoded, source.data.len() / sc, texels, channels)
}

fn channel_psnr_of(
    decoded: &Image,
    texels: usize,
    source: impl Iterator<Item = [f32; 4]>,
    channels: &[usize],
) -> Option<f64> {
    let dc = decoded.channels as usize;
    if dc == 0 || decoded.data.len() != texels * dc {
        return None;
    }
    let mut sum = 0.0f64;
    for (src, d) in source.zip(decoded.data.chunks_exact(dc)) {
        for &c in channels {
            let x = if dc >= 3 { rgba_of(d)[c] } else { d[c] };
            sum += ((x - src[c]) as f64).powi(2);
        }
    }
    let mse = sum / (texels * channels.len()).max(1) as f64;
    Some(psnr_of_mse(mse, 1.0))
}

/// Mean squared error per channel of two RGBA8 buffers of the same length, in codes².
pub fn mse_rgba8(a: &[u8], b: &[u8]) -> [f64; 4] {
    let mut mse = [0f64; 4];
    let mut n = 0usize;
    for (s, d) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        for c in 0..4 {
            let e = s[c] as f64 - d[c] as f64;
            mse[c] += e * e;
        }
        n += 1;
    }
    for m in &mut mse {
        *m /= n as f64;
    }
    mse
}

/// [`mse_rgba8`] over the texels a BC1 alpha cutoff keeps visible (source alpha ≥ `cutoff`):
/// the colour of a cut-out texel is never seen, so it must not count. The alpha channel's
/// error is still over every texel (it says whether the cut is right). `None` when no texel is
/// visible.
pub fn mse_rgba8_visible(a: &[u8], b: &[u8], cutoff: u8) -> Option<[f64; 4]> {
    let mut mse = mse_rgba8(a, b);
    let mut colour = [0f64; 3];
    let mut n = 0usize;
    for (s, d) in a.chunks_exact(4).zip(b.chunks_exact(4)).filter(|(s, _)| s[3] >= cutoff) {
        for c in 0..3 {
            let e = s[c] as f64 - d[c] as f64;
            colour[c] += e * e;
        }
        n += 1;
    }
    if n == 0 {
        return None;
    }
    for c in 0..3 {
        mse[c] = colour[c] / n as f64;
    }
    Some(mse)
}

/// A normal map as a three-channel image: RGB as stored, or for a one- or two-channel (BC5) map
/// x, y and the rebuilt z ([`reconstruct_z`]); a missing y reads as 0.5 (the vector's y = 0).
pub fn normal_map_rgb(img: &Image) -> Image {
    let c = img.channels as usize;
    let mut data = Vec::with_capacity(img.data.len() / c.max(1) * 3);
    for p in img.data.chunks_exact(c.max(1)) {
        if c >= 3 {
            data.extend_from_slice(&p[..3]);
        } else {
            let gy = p.get(1).copied().unwrap_or(0.5);
            let z = reconstruct_z(p[0] * 2.0 - 1.0, gy * 2.0 - 1.0);
            data.extend_from_slice(&[p[0], gy, z * 0.5 + 0.5]);
        }
    }
    Image { width: img.width, height: img.height, channels: 3, color_space: img.color_space, data }
}

/// Mean angle in degrees between the unit vectors encoded (`v * 2 - 1`, xyz) in two normal maps
/// of at least three channels; `None` when their sizes differ or one has fewer channels.
pub fn mean_angular_error(a: &Image, b: &Image) -> Option<f64> {
    if a.width != b.width || a.height != b.height || a.channels < 3 || b.channels < 3 {
        return None;
    }
    let (ca, cb) = (a.channels as usize, b.channels as usize);
    let n = a.width as usize * a.height as usize;
    let mut sum = 0.0f64;
    for i in 0..n {
        let va = glam::Vec3::from_slice(&a.data[i * ca..i * ca + 3]) * 2.0 - 1.0;
        let vb = glam::Vec3::from_slice(&b.data[i * cb..i * cb + 3]) * 2.0 - 1.0;
        let cos = va.normalize_or_zero().dot(vb.normalize_or_zero()).clamp(-1.0, 1.0);
        sum += (cos as f64).acos().to_degrees();
    }
    Some(sum / n.max(1) as f64)
}

/// Mean and largest angle in degrees between the two-channel normals (R, G codes of RGBA8
/// buffers, z rebuilt) of a source and its decoded copy.
pub fn rg8_normal_error(source: &[u8], decoded: &[u8]) -> (f64, f64) {
    let normal = |p: &[u8]| {
        let x = 2.0 * p[0] as f32 / 255.0 - 1.0;
        let y = 2.0 * p[1] as f32 / 255.0 - 1.0;
        glam::DVec3::new(x as f64, y as f64, reconstruct_z(x, y) as f64).normalize_or_zero()
    };
    let (mut sum, mut max, mut n) = (0f64, 0f64, 0usize);
    for (s, d) in source.chunks_exact(4).zip(decoded.chunks_exact(4)) {
        let deg = normal(s).dot(normal(d)).clamp(-1.0, 1.0).acos().to_degrees();
        sum += deg;
        max = max.max(deg);
        n += 1;
    }
    (sum / n.max(1) as f64, max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn visible_mse_leaves_cut_out_texels_out_of_the_colour_error() {
        // Texel 0 visible and exact, texel 1 cut out (alpha 10 < 128) and black in the decode.
        let src = [100, 100, 100, 255, 200, 50, 25, 10];
        let dec = [100, 100, 100, 255, 0, 0, 0, 0];
        let all = mse_rgba8(&src, &dec);
        let visible = mse_rgba8_visible(&src, &dec, 128).unwrap();
        assert!(all[0] > 0.0 && visible[..3] == [0.0; 3], "{all:?} {visible:?}");
        assert_eq!(visible[3], all[3]);
        assert!(mse_rgba8_visible(&src, &dec, 255).is_some());
        assert!(mse_rgba8_visible(&src[4..], &dec[4..], 128).is_none());
    }
    use crate::image::ColorSpace;

    /// A linear 1×1 image whose channels are `values`.
    fn texel(values: Vec<f32>) -> Image {
        Image {
            width: 1,
            height: 1,
            channels: values.len() as u32,
            color_space: ColorSpace::Linear,
            data: values,
        }
    }

    #[test]
    fn psnr_of_known_error() {
        let a = Image::new(2, 2, 1, ColorSpace::Linear, 0.5);
        let mut b = a.clone();
        b.data = vec![0.6; 4];
        let p = psnr(&a, &b).unwrap();
        assert!((p - 20.0).abs() < 1e-4, "{p}");
        assert_eq!(psnr(&a, &a), Some(f64::INFINITY));
        assert!((psnr_of_mse(1.0, 255.0) - 48.1308).abs() < 1e-3);
    }

    #[test]
    fn channel_psnr_compares_only_the_stored_channels() {
        let src = texel(vec![0.5, 0.5, 0.0]);
        // BC5 decodes to R, G only: a wrong B in the source does not count.
        let dec = texel(vec![0.5, 0.4]);
        let p = channel_psnr(&dec, &src, stored_channels(TextureFormat::Bc5, false)).unwrap();
        assert!((p - 10.0 * (2.0 / 0.01f64).log10()).abs() < 1e-3, "{p}");
        assert_eq!(channel_psnr(&src, &src, &[0, 1, 2]), Some(f64::INFINITY));
    }

    #[test]
    fn angular_error_of_a_tilted_map() {
        let a = texel(vec![0.5, 0.5, 1.0]);
        let d = 30f32.to_radians();
        let b = texel(vec![0.5 + 0.5 * d.sin(), 0.5, 0.5 + 0.5 * d.cos()]);
        assert!((mean_angular_error(&a, &b).unwrap() - 30.0).abs() < 1e-3);
    }

    #[test]
    fn two_channel_maps_get_their_z_back() {
        assert_eq!(reconstruct_z(0.0, 0.0), 1.0);
        assert_eq!(reconstruct_z(1.0, 1.0), 0.0);
        let rg = texel(vec![0.5, 0.5]);
        assert_eq!(normal_map_rgb(&rg).data, vec![0.5, 0.5, 1.0]);
        let flat = [128u8, 128, 0, 255];
        let (mean, max) = rg8_normal_error(&flat, &flat);
        assert!(mean < 1e-5 && max < 1e-5, "{mean} {max}");
        // +X against +Z: a quarter turn.
        let (mean, max) = rg8_normal_error(&[255, 128, 0, 255], &flat);
        assert!((mean - 90.0).abs() < 1.0 && mean == max, "{mean} {max}");
    }
}
