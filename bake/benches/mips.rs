//! Mip-chain speed: kiln's chain beside `fast_image_resize` (fir) and `image`'s resize, each
//! building the same chain (every level from the previous one, down to 1×1) from the same 8-bit
//! sRGB RGBA image, on the same thread count, in the same run. Not a test.
//!
//! ```sh
//! cargo bench -p kiln-bake --bench mips                  # 2048² image, 2 threads, best of 5
//! cargo bench -p kiln-bake --bench mips -- 4096 2 5      # size, threads, repetitions
//! cargo bench -p kiln-bake --bench mips -- 2048 2 5 lanczos   # one filter only
//! ```
//!
//! Mpix/s counts level-0 megapixels per second of the whole chain, 8-bit in → 8-bit levels out.
//! Every pipeline is given the input bytes (a copy, as a decoded PNG would hand them over),
//! produces levels 1.. as bytes, and builds each level from the previous one in its own working
//! form. Rows differ in what they compute:
//! - kiln: what `kiln mips` / `kiln compress --mips` run on an 8-bit PNG: `generate_mips8`,
//!   bytes in, bytes out; linear light (sRGB decode/encode), colour weighted by alpha, float
//!   accumulation. Its bytes equal the float API's quantised (tested in `tests/mip_chain8.rs`).
//! - kiln f32 API: `generate_mips_owned` on a float image made from the bytes, every level
//!   quantised back (both conversions on the pool's threads and counted): kiln's float API,
//!   which 16-bit and EXR inputs, normal maps and coverage masks use.
//! - fir linear u16: fir's sRGB mapper to 16-bit linear, alpha multiplied/divided by fir at
//!   every level (`use_alpha`), back to 8-bit sRGB per level: the same work as kiln's row (full
//!   chain to 1×1, linear light, premultiplied alpha), the nearest fir pipeline in correctness.
//! - fir linear f32: the chain in linear f32 (the same conversions as kiln), fir filtering.
//! - fir gamma u8: fir on the 8-bit sRGB values directly (not linear light; its fastest path).
//! - image gamma u8: `image::imageops::resize`, sRGB values, no alpha weighting, one thread.
//!
//! Kaiser has no fir/image counterpart; its rows compare against their Lanczos3 (same support).
//!
//! The repetitions of kiln's two rows and fir linear u16 are interleaved (kiln, kiln f32, fir,
//! kiln, …) so load changes on a shared machine hit all three alike. Mpix/s and the first
//! ratios are wall time (best of the repetitions); the table also gives the best CPU time of
//! each chain (all threads, from `/proc/self/task/*/schedstat`, Linux only) and its ratio,
//! which other processes disturb less.

use fast_image_resize as fir;
use kiln_bake::image::{linear_to_srgb, srgb_to_linear, ColorSpace, Image, Image8};
use kiln_bake::mip::{generate_mips8, generate_mips_owned, level_count, level_size, MipFilter, MipOptions};
use rayon::prelude::*;
use std::time::Instant;

fn input(size: u32) -> Vec<u8> {
    let fixture = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/fixtures/images/grass_cutout.png");
    let tile = kiln_bake::io::image::read_image(&fixture, ColorSpace::Srgb).ok().map(|(i, _)| i);
    let mut out = vec![0u8; (size * size * 4) as usize];
    for y in 0..size {
        for x in 0..size {
            let i = ((y * size + x) * 4) as usize;
            match &tile {
                Some(t) if t.channels == 4 => {
                    let p = t.texel(x % t.width, y % t.height);
                    for c in 0..4 {
                        out[i + c] = (p[c] * 255.0).round() as u8;
                    }
                }
                _ => {
                    let v = ((x * 7 + y * 13) ^ (x * y)) as u8;
                    out[i..i + 4].copy_from_slice(&[
                        v,
                        v.wrapping_mul(3),
                        v.wrapping_add(90),
                        if v > 100 { 255 } else { 0 },
                    ]);
                }
            }
        }
    }
    out
}

/// Best wall-clock seconds and best CPU seconds (all threads of the process) over `reps` runs.
fn best_of(reps: usize, mut f: impl FnMut() -> usize) -> (f64, f64) {
    let (mut wall, mut cpu) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..reps {
        let (t, c) = (Instant::now(), cpu_seconds());
        std::hint::black_box(f());
        wall = wall.min(t.elapsed().as_secs_f64());
        cpu = cpu.min(cpu_seconds() - c);
    }
    (wall, cpu)
}

/// [`best_of`] for several chains, their repetitions interleaved.
fn best_of_each<const N: usize>(reps: usize, fs: [&dyn Fn() -> usize; N]) -> [(f64, f64); N] {
    let mut best = [(f64::INFINITY, f64::INFINITY); N];
    for _ in 0..reps {
        for (f, b) in fs.iter().zip(best.iter_mut()) {
            let (t, c) = (Instant::now(), cpu_seconds());
            std::hint::black_box(f());
            b.0 = b.0.min(t.elapsed().as_secs_f64());
            b.1 = b.1.min(cpu_seconds() - c);
        }
    }
    best
}

/// On-CPU seconds of all threads of this process so far (Linux `/proc/self/task/*/schedstat`;
/// NaN elsewhere). On a loaded machine wall time also counts the time other processes hold the
/// cores; CPU time counts only the work.
fn cpu_seconds() -> f64 {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else { return f64::NAN };
    let ns: u64 = tasks
        .flatten()
        .filter_map(|t| std::fs::read_to_string(t.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next().and_then(|v| v.parse::<u64>().ok()))
        .sum();
    ns as f64 * 1e-9
}

fn kiln_chain8(src: &[u8], size: u32, filter: MipFilter) -> usize {
    let img =
        Image8 { width: size, height: size, channels: 4, color_space: ColorSpace::Srgb, data: src.to_vec() };
    let chain = generate_mips8(img, &MipOptions { filter, ..MipOptions::default() }, None).expect("chain");
    chain.levels[1..].iter().map(|l| l.data.len()).sum()
}

fn kiln_chain(src: &[u8], size: u32, filter: MipFilter) -> usize {
    let img = Image {
        width: size,
        height: size,
        channels: 4,
        color_space: ColorSpace::Srgb,
        data: src.par_iter().map(|&v| v as f32 / 255.0).collect(),
    };
    let chain =
        generate_mips_owned(img, &MipOptions { filter, ..MipOptions::default() }, None).expect("chain");
    let mut bytes = 0;
    for l in &chain.levels[1..] {
        let q: Vec<u8> = l.data.par_iter().map(|&v| kiln_bake::io::image::quantize(v, 255.0) as u8).collect();
        bytes += q.len();
    }
    bytes
}

fn fir_filter(filter: MipFilter) -> fir::FilterType {
    match filter {
        MipFilter::Box => fir::FilterType::Box,
        MipFilter::Mitchell => fir::FilterType::Mitchell,
        MipFilter::Kaiser | MipFilter::Lanczos => fir::FilterType::Lanczos3,
    }
}

fn fir_chain(src: &[u8], size: u32, filter: MipFilter, mode: &str) -> usize {
    let opts =
        fir::ResizeOptions::new().resize_alg(fir::ResizeAlg::Convolution(fir_filter(filter))).use_alpha(true);
    let mut resizer = fir::Resizer::new();
    let count = level_count(size, size);
    let mut bytes = 0;
    match mode {
        "u8" => {
            let mut cur =
                fir::images::Image::from_vec_u8(size, size, src.to_vec(), fir::PixelType::U8x4).unwrap();
            for k in 1..count {
                let (w, h) = level_size(size, size, k);
                let mut dst = fir::images::Image::new(w, h, fir::PixelType::U8x4);
                resizer.resize(&cur, &mut dst, &opts).unwrap();
                bytes += dst.buffer().len();
                cur = dst;
            }
        }
        "u16" => {
            let mapper = fir::create_srgb_mapper();
            let src8 =
                fir::images::Image::from_vec_u8(size, size, src.to_vec(), fir::PixelType::U8x4).unwrap();
            let mut cur = fir::images::Image::new(size, size, fir::PixelType::U16x4);
            mapper.forward_map(&src8, &mut cur).unwrap();
            for k in 1..count {
                let (w, h) = level_size(size, size, k);
                let mut dst = fir::images::Image::new(w, h, fir::PixelType::U16x4);
                resizer.resize(&cur, &mut dst, &opts).unwrap();
                let mut out8 = fir::images::Image::new(w, h, fir::PixelType::U8x4);
                mapper.backward_map(&dst, &mut out8).unwrap();
                bytes += out8.buffer().len();
                cur = dst;
            }
        }
        _ => {
            // f32 linear: the same u8 → linear decode and linear → sRGB encode kiln performs.
            let lin: Vec<f32> = src
                .par_chunks_exact(4)
                .flat_map_iter(|p| {
                    [
                        srgb_to_linear(p[0] as f32 / 255.0),
                        srgb_to_linear(p[1] as f32 / 255.0),
                        srgb_to_linear(p[2] as f32 / 255.0),
                        p[3] as f32 / 255.0,
                    ]
                })
                .collect();
            let raw: Vec<u8> = lin.iter().flat_map(|v| v.to_le_bytes()).collect();
            let mut cur = fir::images::Image::from_vec_u8(size, size, raw, fir::PixelType::F32x4).unwrap();
            for k in 1..count {
                let (w, h) = level_size(size, size, k);
                let mut dst = fir::images::Image::new(w, h, fir::PixelType::F32x4);
                resizer.resize(&cur, &mut dst, &opts).unwrap();
                let out: Vec<u8> = dst
                    .buffer()
                    .par_chunks_exact(16)
                    .flat_map_iter(|p| {
                        let f = |i: usize| f32::from_le_bytes([p[i], p[i + 1], p[i + 2], p[i + 3]]);
                        let e = |v: f32| {
                            kiln_bake::io::image::quantize(linear_to_srgb(v.clamp(0.0, 1.0)), 255.0) as u8
                        };
                        [e(f(0)), e(f(4)), e(f(8)), kiln_bake::io::image::quantize(f(12), 255.0) as u8]
                    })
                    .collect();
                bytes += out.len();
                cur = dst;
            }
        }
    }
    bytes
}

fn image_chain(src: &[u8], size: u32) -> usize {
    let mut cur = image::RgbaImage::from_raw(size, size, src.to_vec()).unwrap();
    let mut bytes = 0;
    for k in 1..level_count(size, size) {
        let (w, h) = level_size(size, size, k);
        cur = image::imageops::resize(&cur, w, h, image::imageops::FilterType::Lanczos3);
        bytes += cur.as_raw().len();
    }
    bytes
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let size: u32 = args.first().and_then(|s| s.parse().ok()).unwrap_or(2048);
    let threads: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(2);
    let reps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    let only: Option<MipFilter> = args.get(3).and_then(|s| s.parse().ok());
    let src = input(size);
    let mpix = (size as f64 * size as f64) / 1e6;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool");
    println!(
        "mip chain of a {size}x{size} RGBA8 sRGB image ({} levels), {threads} threads, best of {reps}",
        level_count(size, size)
    );
    println!();
    println!("| filter | kiln (8-bit in/out) | kiln f32 API | fir linear u16 | fir linear f32 | fir gamma u8 | image gamma u8 | kiln / fir linear u16 | kiln / fir linear u16, CPU time | kiln f32 API / fir linear u16 | kiln CPU ms | kiln f32 API CPU ms | fir linear u16 CPU ms |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    pool.install(|| {
        for filter in MipFilter::ALL.into_iter().filter(|f| only.is_none_or(|o| o == *f)) {
            let [(tk, ck), (tf, cf), (t16, c16)] = best_of_each(
                reps,
                [
                    &|| kiln_chain8(&src, size, filter),
                    &|| kiln_chain(&src, size, filter),
                    &|| fir_chain(&src, size, filter, "u16"),
                ],
            );
            let (t32, _) = best_of(reps, || fir_chain(&src, size, filter, "f32"));
            let (t8, _) = best_of(reps, || fir_chain(&src, size, filter, "u8"));
            let img = if filter == MipFilter::Lanczos || filter == MipFilter::Kaiser {
                let (ti, _) = best_of(reps.min(2), || image_chain(&src, size));
                format!("{:.0}", mpix / ti)
            } else {
                "–".to_string()
            };
            println!(
                "| {filter}{} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {img} | {:.2} | {:.2} | {:.2} | {:.0} | {:.0} | {:.0} |",
                if filter == MipFilter::Kaiser { " (peers: Lanczos3)" } else { "" },
                mpix / tk,
                mpix / tf,
                mpix / t16,
                mpix / t32,
                mpix / t8,
                t16 / tk,
                c16 / ck,
                t16 / tf,
                ck * 1e3,
                cf * 1e3,
                c16 * 1e3,
            );
        }
    });
}
