//! In-memory images: `width × height × channels` of `f32` ([`Image`]) or of 8-bit codes ([`Image8`],
//! the texels of 8-bit files as stored), row-major, top row first, with an explicit colour space.
//! File encodings (PNG, JPEG, EXR) exist only at the IO boundary (`io::image`).

/// How the stored values relate to light.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ColorSpace {
    /// Values are sRGB-encoded (the colour channels; alpha is always linear).
    Srgb,
    /// Values are linear (data maps: AO, normals, roughness, height, HDR).
    Linear,
}

/// A float image with 1–4 interleaved channels.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Channels per texel (1 gray, 2 gray+alpha, 3 RGB, 4 RGBA).
    pub channels: u32,
    /// Transfer function of the colour channels.
    pub color_space: ColorSpace,
    /// `width * height * channels` values, row-major, top row first.
    pub data: Vec<f32>,
}

impl Image {
    /// A new image filled with `value`.
    pub fn new(width: u32, height: u32, channels: u32, color_space: ColorSpace, value: f32) -> Image {
        let n = width as usize * height as usize * channels as usize;
        Image { width, height, channels, color_space, data: vec![value; n] }
    }

    /// Index into `data` of channel 0 of texel (x, y).
    #[inline]
    pub fn index(&self, x: u32, y: u32) -> usize {
        (y as usize * self.width as usize + x as usize) * self.channels as usize
    }

    /// The channels of texel (x, y).
    #[inline]
    pub fn texel(&self, x: u32, y: u32) -> &[f32] {
        let i = self.index(x, y);
        &self.data[i..i + self.channels as usize]
    }

    /// The channels of texel (x, y), mutable.
    #[inline]
    pub fn texel_mut(&mut self, x: u32, y: u32) -> &mut [f32] {
        let i = self.index(x, y);
        let c = self.channels as usize;
        &mut self.data[i..i + c]
    }

    /// Whether the last channel is alpha (2 or 4 channels).
    pub fn has_alpha(&self) -> bool {
        self.channels == 2 || self.channels == 4
    }
}

/// sRGB electro-optical transfer: encoded value in [0,1] → linear light.
#[inline]
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Inverse of [`srgb_to_linear`]: linear light in [0,1] → sRGB-encoded value.
#[inline]
pub fn linear_to_srgb(v: f32) -> f32 {
    if v <= 0.0031308 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// An 8-bit image with 1–4 interleaved channels: the texels of an 8-bit PNG or JPEG as stored,
/// code `k` meaning the value `k / 255` of the float [`Image`] the same file reads as.
#[derive(Debug, Clone, PartialEq)]
pub struct Image8 {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Channels per texel (1 gray, 2 gray+alpha, 3 RGB, 4 RGBA).
    pub channels: u32,
    /// Transfer function of the colour channels.
    pub color_space: ColorSpace,
    /// `width * height * channels` codes, row-major, top row first.
    pub data: Vec<u8>,
}

impl Image8 {
    /// Whether the last channel is alpha (2 or 4 channels).
    pub fn has_alpha(&self) -> bool {
        self.channels == 2 || self.channels == 4
    }

    /// The float image of the same texels (`k / 255`, as the image readers compute it).
    pub fn to_float(&self) -> Image {
        use rayon::prelude::*;
        let mut data = Vec::with_capacity(self.data.len());
        self.data.par_iter().map(|&v| v as f32 / 255.0).collect_into_vec(&mut data);
        Image {
            width: self.width,
            height: self.height,
            channels: self.channels,
            color_space: self.color_space,
            data,
        }
    }

    /// The 8-bit image of a float image: every value clamped to `[0, 1]` and rounded to the
    /// nearest code ([`crate::io::image::quantize`]), as the 8-bit writers store it.
    pub fn from_float(image: &Image) -> Image8 {
        use rayon::prelude::*;
        let mut data = Vec::with_capacity(image.data.len());
        image
            .data
            .par_iter()
            .map(|&v| crate::io::image::quantize(v, 255.0) as u8)
            .collect_into_vec(&mut data);
        Image8 {
            width: image.width,
            height: image.height,
            channels: image.channels,
            color_space: image.color_space,
            data,
        }
    }
}
