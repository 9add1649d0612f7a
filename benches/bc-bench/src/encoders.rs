//! The encoders under test, each called the way its crate means it to be, on the same 8-bit
//! input, inside a rayon pool of the measured size:
//! - kiln (`kiln_bake::bc::encode`, fast/normal/best): parallel over block rows in the pool.
//! - intel_tex_2 (ISPC; BC1/3/4/5 have one setting, BC7 the five opaque or alpha profiles,
//!   alpha profiles for images with an alpha channel): single-threaded kernels, so the image is
//!   cut into 16-row strips encoded in parallel across the pool (as the anchors did).
//! - texpresso (libsquish port; range / cluster / iterative cluster fit for BC1/BC3, BC4/BC5 have
//!   no choice): its own rayon loop over block rows, in the pool; uniform colour weights (its
//!   default is perceptual, which PSNR would penalise).
//! - dds (image-rs; Fast / Normal / High): its own rayon fragment split, in the pool.
//!
//! Peers get the image padded to a multiple of 4 by edge replication (what kiln does inside
//! `encode`); ISPC takes 1- and 2-channel surfaces for BC4/BC5, built before timing.

use kiln_bake::bc::{self, EncodeOptions, Quality};
use kiln_bake::texture::TextureFormat;
use rayon::prelude::*;

/// An ISPC BC7 profile (the crate's `*_settings` functions).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bc7Profile {
    UltraFast,
    VeryFast,
    Fast,
    Basic,
    Slow,
}

impl Bc7Profile {
    pub const ALL: [Bc7Profile; 5] =
        [Bc7Profile::UltraFast, Bc7Profile::VeryFast, Bc7Profile::Fast, Bc7Profile::Basic, Bc7Profile::Slow];

    pub fn name(self) -> &'static str {
        match self {
            Bc7Profile::UltraFast => "ultrafast",
            Bc7Profile::VeryFast => "veryfast",
            Bc7Profile::Fast => "fast",
            Bc7Profile::Basic => "basic",
            Bc7Profile::Slow => "slow",
        }
    }

    fn settings(self, alpha: bool) -> intel_tex_2::bc7::EncodeSettings {
        use intel_tex_2::bc7::*;
        match (self, alpha) {
            (Bc7Profile::UltraFast, false) => opaque_ultra_fast_settings(),
            (Bc7Profile::VeryFast, false) => opaque_very_fast_settings(),
            (Bc7Profile::Fast, false) => opaque_fast_settings(),
            (Bc7Profile::Basic, false) => opaque_basic_settings(),
            (Bc7Profile::Slow, false) => opaque_slow_settings(),
            (Bc7Profile::UltraFast, true) => alpha_ultra_fast_settings(),
            (Bc7Profile::VeryFast, true) => alpha_very_fast_settings(),
            (Bc7Profile::Fast, true) => alpha_fast_settings(),
            (Bc7Profile::Basic, true) => alpha_basic_settings(),
            (Bc7Profile::Slow, true) => alpha_slow_settings(),
        }
    }
}

/// One encoder and profile.
#[derive(Clone, Copy)]
pub enum Encoder {
    Kiln(Quality),
    /// ISPC; `None` for BC1–BC5 (no profiles).
    Ispc(Option<Bc7Profile>),
    /// texpresso; `None` for BC4/BC5 (no algorithm choice).
    Texpresso(Option<texpresso::Algorithm>),
    Dds(dds::CompressionQuality),
}

impl Encoder {
    /// Every encoder that supports `format`, kiln first.
    pub fn all_for(format: TextureFormat) -> Vec<Encoder> {
        let mut v: Vec<Encoder> = [Quality::Fast, Quality::Normal, Quality::Best].map(Encoder::Kiln).to_vec();
        match format {
            TextureFormat::Bc7 => v.extend(Bc7Profile::ALL.map(|p| Encoder::Ispc(Some(p)))),
            _ => v.push(Encoder::Ispc(None)),
        }
        match format {
            TextureFormat::Bc1 | TextureFormat::Bc3 => {
                use texpresso::Algorithm::*;
                v.extend([RangeFit, ClusterFit, IterativeClusterFit].map(|a| Encoder::Texpresso(Some(a))));
            }
            TextureFormat::Bc4 | TextureFormat::Bc5 => v.push(Encoder::Texpresso(None)),
            _ => {}
        }
        use dds::CompressionQuality as Q;
        v.extend([Q::Fast, Q::Normal, Q::High].map(Encoder::Dds));
        v
    }

    /// The crate's name.
    pub fn crate_name(&self) -> &'static str {
        match self {
            Encoder::Kiln(_) => "kiln",
            Encoder::Ispc(_) => "intel_tex_2",
            Encoder::Texpresso(_) => "texpresso",
            Encoder::Dds(_) => "dds",
        }
    }

    /// The profile's name within its crate.
    pub fn profile(&self) -> &'static str {
        match self {
            Encoder::Kiln(q) => q.name(),
            Encoder::Ispc(None) | Encoder::Texpresso(None) => "default",
            Encoder::Ispc(Some(p)) => p.name(),
            Encoder::Texpresso(Some(texpresso::Algorithm::RangeFit)) => "range",
            Encoder::Texpresso(Some(texpresso::Algorithm::ClusterFit)) => "cluster",
            Encoder::Texpresso(Some(texpresso::Algorithm::IterativeClusterFit)) => "iterative-cluster",
            Encoder::Dds(q) => match q {
                dds::CompressionQuality::Fast => "fast",
                dds::CompressionQuality::Normal => "normal",
                dds::CompressionQuality::High => "high",
                dds::CompressionQuality::Unreasonable => "unreasonable",
            },
        }
    }

    /// Encodes `input` as `format` in the current rayon pool: the timed call.
    pub fn encode(&self, format: TextureFormat, input: &Input) -> Vec<u8> {
        match *self {
            Encoder::Kiln(quality) => bc::encode(
                format,
                &input.rgba,
                input.width,
                input.height,
                EncodeOptions { quality, alpha_cutoff: None },
            )
            .expect("kiln encode"),
            Encoder::Ispc(profile) => ispc(format, input, profile),
            Encoder::Texpresso(algorithm) => {
                let f = match format {
                    TextureFormat::Bc1 => texpresso::Format::Bc1,
                    TextureFormat::Bc3 => texpresso::Format::Bc3,
                    TextureFormat::Bc4 => texpresso::Format::Bc4,
                    _ => texpresso::Format::Bc5,
                };
                let params = texpresso::Params {
                    algorithm: algorithm.unwrap_or_default(),
                    weights: texpresso::COLOUR_WEIGHTS_UNIFORM,
                    weigh_colour_by_alpha: false,
                };
                let (pw, ph) = (input.padded_width as usize, input.padded_height as usize);
                let mut out = vec![0u8; f.compressed_size(pw, ph)];
                f.compress(&input.padded, pw, ph, params, &mut out);
                out
            }
            Encoder::Dds(quality) => {
                let f = match format {
                    TextureFormat::Bc1 => dds::Format::BC1_UNORM,
                    TextureFormat::Bc3 => dds::Format::BC3_UNORM,
                    TextureFormat::Bc4 => dds::Format::BC4_UNORM,
                    TextureFormat::Bc5 => dds::Format::BC5_UNORM,
                    _ => dds::Format::BC7_UNORM,
                };
                let size = dds::Size::new(input.padded_width, input.padded_height);
                let view =
                    dds::ImageView::new(&input.padded, size, dds::ColorFormat::RGBA_U8).expect("dds view");
                let mut options = dds::EncodeOptions::default();
                options.quality = quality;
                let mut out = Vec::with_capacity(format.level_bytes(input.padded_width, input.padded_height));
                dds::encode(&mut out, view, f, None, &options).expect("dds encode");
                out
            }
        }
    }
}

/// The source image of one format's run, in every layout the encoders take.
pub struct Input {
    pub width: u32,
    pub height: u32,
    /// RGBA8, `width × height` (kiln's input, and the PSNR reference).
    pub rgba: Vec<u8>,
    pub padded_width: u32,
    pub padded_height: u32,
    /// RGBA8 padded to multiples of 4 by edge replication.
    pub padded: Vec<u8>,
    /// R, and R,G of `padded` (ISPC's BC4 / BC5 surfaces).
    pub padded_r: Vec<u8>,
    pub padded_rg: Vec<u8>,
    /// Whether the image file has an alpha channel (ISPC BC7 alpha profiles).
    pub has_alpha: bool,
}

impl Input {
    /// Builds every layout from an RGBA8 image.
    pub fn new(rgba: Vec<u8>, width: u32, height: u32, has_alpha: bool) -> Input {
        let (w, h) = (width as usize, height as usize);
        let (pw, ph) = (w.div_ceil(4) * 4, h.div_ceil(4) * 4);
        let mut padded = vec![0u8; pw * ph * 4];
        for y in 0..ph {
            for x in 0..pw {
                let s = (y.min(h - 1) * w + x.min(w - 1)) * 4;
                padded[(y * pw + x) * 4..(y * pw + x) * 4 + 4].copy_from_slice(&rgba[s..s + 4]);
            }
        }
        let padded_r = padded.chunks_exact(4).map(|p| p[0]).collect();
        let padded_rg = padded.chunks_exact(4).flat_map(|p| [p[0], p[1]]).collect();
        Input {
            width,
            height,
            rgba,
            padded_width: pw as u32,
            padded_height: ph as u32,
            padded,
            padded_r,
            padded_rg,
            has_alpha,
        }
    }
}

/// Rows per ISPC call: 4 block rows.
const STRIP_ROWS: usize = 16;

fn ispc(format: TextureFormat, input: &Input, profile: Option<Bc7Profile>) -> Vec<u8> {
    let (pw, ph) = (input.padded_width as usize, input.padded_height as usize);
    let unit = format.unit_bytes();
    let mut out = vec![0u8; pw / 4 * ph / 4 * unit];
    let strip_bytes = pw / 4 * unit * (STRIP_ROWS / 4);
    out.par_chunks_mut(strip_bytes).enumerate().for_each(|(i, dst)| {
        let y0 = i * STRIP_ROWS;
        let rows = (ph - y0).min(STRIP_ROWS);
        macro_rules! surface {
            ($data:expr, $c:literal) => {
                intel_tex_2::Surface::<$c> {
                    data: &$data[y0 * pw * $c..(y0 + rows) * pw * $c],
                    width: pw as u32,
                    height: rows as u32,
                    stride: (pw * $c) as u32,
                }
            };
        }
        match format {
            TextureFormat::Bc1 => intel_tex_2::bc1::compress_blocks_into(&surface!(input.padded, 4), dst),
            TextureFormat::Bc3 => intel_tex_2::bc3::compress_blocks_into(&surface!(input.padded, 4), dst),
            TextureFormat::Bc4 => intel_tex_2::bc4::compress_blocks_into(&surface!(input.padded_r, 1), dst),
            TextureFormat::Bc5 => intel_tex_2::bc5::compress_blocks_into(&surface!(input.padded_rg, 2), dst),
            _ => {
                let settings = profile.unwrap_or(Bc7Profile::Basic).settings(input.has_alpha);
                intel_tex_2::bc7::compress_blocks_into(&settings, &surface!(input.padded, 4), dst)
            }
        }
    });
    out
}
