//! Encode → decode quality floors on the shared fixture images, and the edge cases of the
//! issue: 1×1, 3×5, 4097×1, constant images, alpha all 0 / all 255, NaN input, and
//! byte-identical output on 1 and 2 threads.

mod support;

use kiln_bake::bc::{self, EncodeOptions, Quality};
use kiln_bake::image::{ColorSpace, Image};
use kiln_bake::texture::TextureFormat;
use std::path::PathBuf;

fn fixtures() -> Option<PathBuf> {
    support::shared_path("fixtures/images")
}

/// PSNR (dB) over the channels `chans` of RGBA8 buffers; infinity when equal.
fn psnr(a: &[u8], b: &[u8], chans: &[usize]) -> f64 {
    let mut se = 0f64;
    for (p, q) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        for &c in chans {
            se += (p[c] as f64 - q[c] as f64).powi(2);
        }
    }
    let mse = se / (a.len() / 4 * chans.len()) as f64;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0 * 255.0 / mse).log10()
    }
}

fn load(name: &str) -> Option<(Vec<u8>, u32, u32)> {
    let dir = fixtures()?;
    let (img, _) = kiln_bake::io::image::read_image(&dir.join(name), ColorSpace::Srgb).ok()?;
    let rgba = bc::rgba8_from_image(&img).ok()?;
    Some((rgba, img.width, img.height))
}

fn roundtrip(format: TextureFormat, rgba: &[u8], w: u32, h: u32, q: Quality) -> Vec<u8> {
    let blocks = bc::encode(format, rgba, w, h, EncodeOptions { quality: q, alpha_cutoff: None }).unwrap();
    assert_eq!(blocks.len(), format.level_bytes(w, h));
    bc::decode(format, &blocks, w, h).unwrap()
}

/// Floors (dB, kiln's 8-bit decoder) a little under what `normal` measures, so a regression
/// of the encoders shows.
#[test]
fn normal_quality_meets_psnr_floors_on_fixtures() {
    let cases: &[(&str, TextureFormat, &[usize], f64)] = &[
        // BC1/BC3 `normal` (the range fit + refit of bc1::rows) measures 35.14 / 35.31 / 41.45 dB.
        ("astronaut.png", TextureFormat::Bc1, &[0, 1, 2], 35.05),
        ("coffee.png", TextureFormat::Bc1, &[0, 1, 2], 35.22),
        ("logo.png", TextureFormat::Bc3, &[0, 1, 2], 41.36),
        ("logo.png", TextureFormat::Bc3, &[3], 60.0),
        // BC4/BC5 `normal` (the inset min/max, bc4::rows::Fit::Inset) measures brick 45.56, gravel
        // 39.11, chelsea 45.90 dB.
        ("brick.png", TextureFormat::Bc4, &[0], 45.45),
        ("gravel.png", TextureFormat::Bc4, &[0], 39.0),
        ("chelsea.png", TextureFormat::Bc5, &[0, 1], 45.8),
        // BC7 `normal` measures horse 59.18 dB; its anti-aliased edge blocks rest on the partition
        // ranking's palette-snapping term (bc7/rank.rs), which this floor guards.
        ("ihc.png", TextureFormat::Bc7, &[0, 1, 2], 44.6),
        ("horse.png", TextureFormat::Bc7, &[0, 1, 2], 58.8),
    ];
    for &(name, format, chans, floor) in cases {
        let Some((rgba, w, h)) = load(name) else { return };
        let dec = roundtrip(format, &rgba, w, h, Quality::Normal);
        let p = psnr(&rgba, &dec, chans);
        eprintln!("{name} {format} channels {chans:?}: {p:.2} dB");
        assert!(p >= floor, "{name} {format} {chans:?}: {p:.2} dB < floor {floor}");
    }
}

#[test]
fn odd_sizes_decode_to_the_right_size_and_close_to_the_source() {
    for &(w, h) in &[(1u32, 1u32), (3, 5), (4097, 1), (5, 3)] {
        let rgba: Vec<u8> = (0..w * h)
            .flat_map(|i| {
                let v = (i * 37 % 256) as u8;
                [v, 255 - v, v / 2, 255]
            })
            .collect();
        for format in [
            TextureFormat::Bc1,
            TextureFormat::Bc3,
            TextureFormat::Bc4,
            TextureFormat::Bc5,
            TextureFormat::Bc7,
        ] {
            for q in [Quality::Fast, Quality::Best] {
                let dec = roundtrip(format, &rgba, w, h, q);
                assert_eq!(dec.len(), (w * h * 4) as usize, "{format} {w}x{h}");
                let chans: &[usize] = match format {
                    TextureFormat::Bc4 => &[0],
                    TextureFormat::Bc5 => &[0, 1],
                    _ => &[0, 1, 2],
                };
                let p = psnr(&rgba, &dec, chans);
                assert!(p > 20.0, "{format} {w}x{h} {q:?}: {p:.2} dB");
            }
        }
    }
}

#[test]
fn constant_images_are_exact_where_the_format_allows() {
    for c in [[0u8, 0, 0, 255], [255, 255, 255, 255], [200, 100, 50, 0], [17, 130, 250, 128]] {
        let rgba: Vec<u8> = (0..9 * 7).flat_map(|_| c).collect();
        for q in [Quality::Fast, Quality::Normal, Quality::Best] {
            // BC7, BC4, BC5 and BC3 alpha store any constant exactly.
            assert_eq!(roundtrip(TextureFormat::Bc7, &rgba, 9, 7, q), rgba, "bc7 {c:?}");
            let d4 = roundtrip(TextureFormat::Bc4, &rgba, 9, 7, q);
            assert!(d4.chunks_exact(4).all(|p| p[0] == c[0]), "bc4 {c:?}");
            let d5 = roundtrip(TextureFormat::Bc5, &rgba, 9, 7, q);
            assert!(d5.chunks_exact(4).all(|p| p[0] == c[0] && p[1] == c[1]), "bc5 {c:?}");
            let d3 = roundtrip(TextureFormat::Bc3, &rgba, 9, 7, q);
            assert!(d3.chunks_exact(4).all(|p| p[3] == c[3]), "bc3 alpha {c:?}");
            // BC1/BC3 colour: 5:6:5 endpoints; the optimal pair is within 1 (R, B) of the value
            // in the 8-bit decode, and exact for black and white.
            for f in [TextureFormat::Bc1, TextureFormat::Bc3] {
                let d = roundtrip(f, &rgba, 9, 7, q);
                for p in d.chunks_exact(4) {
                    for k in 0..3 {
                        let err = (p[k] as i32 - c[k] as i32).abs();
                        assert!(err <= 2, "{f} {c:?} decoded {p:?}");
                        if c[k] == 0 || c[k] == 255 {
                            assert_eq!(err, 0, "{f} {c:?}");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn alpha_all_zero_and_all_opaque() {
    let (w, h) = (8u32, 8u32);
    for alpha in [0u8, 255] {
        let rgba: Vec<u8> = (0..w * h).flat_map(|i| [(i * 4) as u8, (i * 3) as u8, 90, alpha]).collect();
        for f in [TextureFormat::Bc3, TextureFormat::Bc7] {
            let d = roundtrip(f, &rgba, w, h, Quality::Normal);
            assert!(d.chunks_exact(4).all(|p| p[3] == alpha), "{f} alpha {alpha}");
        }
        // BC1 with a cutoff: alpha 0 → every texel transparent; 255 → all opaque.
        let opts = EncodeOptions { quality: Quality::Normal, alpha_cutoff: Some(128) };
        let b = bc::encode(TextureFormat::Bc1, &rgba, w, h, opts).unwrap();
        let d = bc::decode(TextureFormat::Bc1, &b, w, h).unwrap();
        assert!(d.chunks_exact(4).all(|p| p[3] == alpha), "bc1 cutoff alpha {alpha}");
    }
}

#[test]
fn bc1_cutout_keeps_the_alpha_test() {
    let (w, h) = (16u32, 16u32);
    let rgba: Vec<u8> = (0..w * h)
        .flat_map(|i| [(i % 16 * 15) as u8, (i / 16 * 15) as u8, 60, if (i % 16) < 7 { 0 } else { 255 }])
        .collect();
    let opts = EncodeOptions { quality: Quality::Best, alpha_cutoff: Some(128) };
    let b = bc::encode(TextureFormat::Bc1, &rgba, w, h, opts).unwrap();
    let d = bc::decode(TextureFormat::Bc1, &b, w, h).unwrap();
    for (s, o) in rgba.chunks_exact(4).zip(d.chunks_exact(4)) {
        assert_eq!(s[3] >= 128, o[3] == 255, "source {s:?} decoded {o:?}");
    }
}

#[test]
fn nan_input_is_a_clear_error() {
    let mut img = Image::new(4, 4, 3, ColorSpace::Linear, 0.5);
    img.data[3 * 5 + 1] = f32::NAN;
    let e = bc::compress(&[img], TextureFormat::Bc1, EncodeOptions::default()).unwrap_err().to_string();
    assert!(e.contains("(1, 1)") && e.contains("NaN"), "{e}");
}

#[test]
fn output_is_identical_on_one_and_two_threads() {
    let (w, h) = (37u32, 29u32);
    let rgba: Vec<u8> = (0..w * h)
        .flat_map(|i| {
            let (x, y) = (i % w, i / w);
            [(x * 7) as u8, (y * 9) as u8, ((x * y) % 256) as u8, (255 - x * 3) as u8]
        })
        .collect();
    for format in
        [TextureFormat::Bc1, TextureFormat::Bc3, TextureFormat::Bc4, TextureFormat::Bc5, TextureFormat::Bc7]
    {
        for quality in [Quality::Fast, Quality::Normal, Quality::Best] {
            let run = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                pool.install(|| {
                    bc::encode(format, &rgba, w, h, EncodeOptions { quality, alpha_cutoff: None }).unwrap()
                })
            };
            assert_eq!(run(1), run(2), "{format} {quality:?}");
        }
    }
}
