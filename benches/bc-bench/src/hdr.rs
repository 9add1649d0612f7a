//! `bc-bench hdr IMAGE.exr... [--threads 1,2]`: BC6H (UF16) of kiln's three qualities beside
//! intel_tex_2's five BC6H profiles (ISPC: veryfast, fast, basic, slow, veryslow) on HDR images,
//! in the same process. Every encoder's blocks are decoded by kiln's BC6H decoder (bit-exact with
//! bcdec_rs, a test in kiln-bake) and scored against the source: RMSLE on log2(1 + x),
//! tone-mapped PSNR at −4/0/+4 EV, max relative error ([`kiln_bake::metrics::hdr`]); Mpix/s of
//! one encode per thread count (inside a rayon pool of that size; ISPC's single-threaded kernel
//! gets 16-row strips in parallel, as for the other formats). Prints a Markdown table.
//!
//! The source is what both encoders see: RGB of the EXR with NaN → 0, ±∞ → ±65504, negatives →
//! 0 (kiln's replacement rules), then rounded to half (ISPC takes half input).

use kiln_bake::bc::bc6h;
use kiln_bake::bc::Quality;
use kiln_bake::image::ColorSpace;
use kiln_bake::io::image::Pixels;
use kiln_bake::metrics::hdr::{hdr_quality, HdrQuality};
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Instant;

/// One encoder of the HDR run.
#[derive(Clone, Copy)]
enum HdrEncoder {
    Kiln(Quality),
    Ispc(&'static str, fn() -> intel_tex_2::bc6h::EncodeSettings),
}

impl HdrEncoder {
    fn all() -> Vec<HdrEncoder> {
        use intel_tex_2::bc6h::*;
        let mut v: Vec<HdrEncoder> =
            [Quality::Fast, Quality::Normal, Quality::Best].map(HdrEncoder::Kiln).to_vec();
        v.push(HdrEncoder::Ispc("veryfast", very_fast_settings));
        v.push(HdrEncoder::Ispc("fast", fast_settings));
        v.push(HdrEncoder::Ispc("basic", basic_settings));
        v.push(HdrEncoder::Ispc("slow", slow_settings));
        v.push(HdrEncoder::Ispc("veryslow", very_slow_settings));
        v
    }

    fn name(&self) -> String {
        match self {
            HdrEncoder::Kiln(q) => format!("kiln {}", q.name()),
            HdrEncoder::Ispc(p, _) => format!("intel_tex_2 {p}"),
        }
    }

    fn encode(&self, src: &Source) -> Vec<u8> {
        match *self {
            HdrEncoder::Kiln(q) => bc6h::encode_level(&src.rgb, 3, src.width, src.height, false, q).0,
            HdrEncoder::Ispc(_, settings) => {
                let settings = settings();
                let (pw, ph) = (src.padded_width, src.padded_height);
                let mut out = vec![0u8; pw / 4 * ph / 4 * 16];
                let strip_bytes = pw / 4 * 16 * 4;
                out.par_chunks_mut(strip_bytes).enumerate().for_each(|(i, dst)| {
                    let y0 = i * 16;
                    let rows = (ph - y0).min(16);
                    let surface = intel_tex_2::RgbaSurface {
                        data: &src.padded_half[y0 * pw * 8..(y0 + rows) * pw * 8],
                        width: pw as u32,
                        height: rows as u32,
                        stride: (pw * 8) as u32,
                    };
                    intel_tex_2::bc6h::compress_blocks_into(&settings, &surface, dst);
                });
                out
            }
        }
    }
}

/// An HDR image as the encoders take it.
struct Source {
    width: u32,
    height: u32,
    /// RGB, replaced values applied and rounded to half (the reference).
    rgb: Vec<f32>,
    padded_width: usize,
    padded_height: usize,
    /// RGBA half bits, little-endian, padded to multiples of 4 by edge replication (ISPC).
    padded_half: Vec<u8>,
}

fn load(path: &std::path::Path) -> Source {
    let (pixels, _) = kiln_bake::io::image::read_pixels(path, ColorSpace::Linear)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let img = match pixels {
        Pixels::Float(img) => img,
        Pixels::Eight(img) => img.to_float(),
    };
    let c = img.channels as usize;
    let mut rgb = Vec::with_capacity(img.data.len() / c * 3);
    for p in img.data.chunks_exact(c) {
        for k in 0..3 {
            let v = p[k.min(c - 1)];
            let v = if v.is_nan() || v < 0.0 { 0.0 } else { v.min(65504.0) };
            rgb.push(half::f16::from_f32(v).to_f32());
        }
    }
    let (w, h) = (img.width as usize, img.height as usize);
    let (pw, ph) = (w.div_ceil(4) * 4, h.div_ceil(4) * 4);
    let mut padded_half = Vec::with_capacity(pw * ph * 8);
    for y in 0..ph {
        for x in 0..pw {
            let s = (y.min(h - 1) * w + x.min(w - 1)) * 3;
            for v in [rgb[s], rgb[s + 1], rgb[s + 2], 1.0] {
                padded_half.extend_from_slice(&half::f16::from_f32(v).to_le_bytes());
            }
        }
    }
    Source { width: img.width, height: img.height, rgb, padded_width: pw, padded_height: ph, padded_half }
}

/// Runs the HDR comparison and prints the table.
pub fn run(args: &[String]) {
    let mut images = Vec::new();
    let mut threads = vec![1usize, 2];
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--threads" => {
                threads = it
                    .next()
                    .map(|v| v.split(',').map(|t| t.parse().expect("--threads 1,2")).collect())
                    .unwrap_or_else(|| super::usage())
            }
            _ => images.push(PathBuf::from(a)),
        }
    }
    if images.is_empty() {
        super::usage();
    }
    let encoders = HdrEncoder::all();
    let mut header =
        "| image | encoder | RMSLE | PSNR −4 EV | PSNR 0 EV | PSNR +4 EV | max rel. error |".to_string();
    let mut rule = "|---|---|---|---|---|---|---|".to_string();
    for t in &threads {
        header += &format!(" Mpix/s ({t} thr.) |");
        rule += "---|";
    }
    println!("{header}\n{rule}");
    for path in &images {
        let src = load(path);
        let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("?").to_string();
        let mpix = src.width as f64 * src.height as f64 / 1e6;
        for enc in &encoders {
            let mut speeds = Vec::new();
            let mut blocks = Vec::new();
            for &t in &threads {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(t).build().expect("pool");
                let start = Instant::now();
                blocks = pool.install(|| enc.encode(&src));
                speeds.push(mpix / start.elapsed().as_secs_f64());
            }
            let decoded: Vec<f32> = bc6h::decode_level(&blocks, src.width, src.height, false)
                .into_iter()
                .map(|h| half::f16::from_bits(h).to_f32())
                .collect();
            let q: HdrQuality = hdr_quality(&src.rgb, &decoded);
            let p = q.tone_mapped_psnr.map(|p| format!("{p:.2}"));
            let mut row = format!(
                "| {name} | {} | {:.5} | {} | {} | {} | {:.4} |",
                enc.name(),
                q.rmsle,
                p[0],
                p[1],
                p[2],
                q.max_relative_error
            );
            for s in speeds {
                row += &format!(" {s:.2} |");
            }
            println!("{row}");
        }
    }
}
