//! Image IO: PNG 8/16-bit in every channel layout, EXR float, JPEG read, declared colour spaces.

mod support;

use kiln_bake::image::{ColorSpace, Image};
use kiln_bake::io::image::{encode_exr, encode_png, read_image, read_image_bytes, write_image, BitDepth};
use std::path::Path;

fn ramp(channels: u32, space: ColorSpace) -> Image {
    let (w, h) = (7, 5);
    let data = (0..w * h * channels).map(|i| (i as f32 * 37.0 % 101.0) / 100.0).collect();
    Image { width: w, height: h, channels, color_space: space, data }
}

#[test]
fn png_round_trips_every_layout_at_8_and_16_bits() {
    for channels in 1..=4 {
        for (depth, max) in [(BitDepth::Eight, 255.0), (BitDepth::Sixteen, 65535.0)] {
            for space in [ColorSpace::Srgb, ColorSpace::Linear] {
                let img = ramp(channels, space);
                let bytes = encode_png(&img, depth).unwrap();
                let (back, info) = read_image_bytes(Path::new("t.png"), &bytes, space).unwrap();
                assert_eq!((back.width, back.height, back.channels), (7, 5, channels));
                assert_eq!(info.bit_depth, if max > 255.0 { 16 } else { 8 });
                assert_eq!(info.declared_space, Some(space), "the written colour space chunk is read back");
                for (a, b) in img.data.iter().zip(&back.data) {
                    assert!((a - b).abs() <= 0.5 / max + 1e-7, "{a} vs {b} at {channels} ch");
                }
            }
        }
    }
}

#[test]
fn exr_round_trip_is_exact() {
    for channels in 1..=4 {
        let mut img = ramp(channels, ColorSpace::Linear);
        img.data[3] = 17.25; // HDR values survive
        let bytes = encode_exr(&img).unwrap();
        let (back, info) = read_image_bytes(Path::new("t.exr"), &bytes, ColorSpace::Linear).unwrap();
        assert_eq!(info.bit_depth, 32);
        assert_eq!(back, img);
    }
}

#[test]
fn write_image_is_atomic_and_refuses_unknown_extensions() {
    let dir = std::env::temp_dir().join(format!("kiln-image-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let img = ramp(3, ColorSpace::Srgb);
    let p = dir.join("out.png");
    write_image(&p, &img, BitDepth::Eight).unwrap();
    assert!(read_image(&p, ColorSpace::Srgb).is_ok());
    let bad = dir.join("out.bmp");
    let err = write_image(&bad, &img, BitDepth::Eight).unwrap_err().to_string();
    assert!(err.contains("out.bmp"), "{err}");
    assert!(!bad.exists());
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "no temporary files left behind");
    let missing_dir = dir.join("no/such/dir/out.png");
    assert!(write_image(&missing_dir, &img, BitDepth::Eight).is_err());
}

#[test]
fn fixture_images_and_jpeg() {
    let Some(shared) = support::shared_path("fixtures/images") else { return };
    let (horse, info) = read_image(&shared.join("horse.png"), ColorSpace::Srgb).unwrap();
    assert_eq!((info.width, info.height, info.channels), (400, 328, 4));
    // Re-encode as JPEG with the image crate and read it back through kiln.
    let rgb: Vec<u8> =
        horse.data.chunks(4).flat_map(|p| [p[0], p[1], p[2]]).map(|v| (v * 255.0) as u8).collect();
    let mut jpeg = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut jpeg, 95)
        .encode(&rgb, 400, 328, image::ExtendedColorType::Rgb8)
        .unwrap();
    let (back, info) = read_image_bytes(Path::new("h.jpg"), &jpeg, ColorSpace::Srgb).unwrap();
    assert_eq!((info.format, back.channels, info.declared_space), ("jpeg", 3, Some(ColorSpace::Srgb)));
    let mean_err: f32 = rgb.iter().zip(&back.data).map(|(&a, &b)| (a as f32 / 255.0 - b).abs()).sum::<f32>()
        / rgb.len() as f32;
    assert!(mean_err < 0.02, "JPEG q95 decodes close to its source ({mean_err})");
}
