//! `kiln compress --format bc6h` end to end: an EXR (with NaN, infinities and negatives) through
//! the float mip chain into KTX2 and DDS, the replaced values counted, `kiln info` naming the
//! format, `kiln decode` writing the exact decoded values as EXR; an 8-bit PNG accepted as
//! linear light with a note; bad flag combinations refused.

mod support;

use kiln_bake::image::{ColorSpace, Image};
use kiln_bake::io::image::{read_image, write_image, BitDepth};
use support::{assert_refused_in, run_in, scratch, text};

/// A smooth 13×9 HDR gradient (0 to about 40) with one NaN, one +∞, one −∞ and one negative value.
fn hdr_image() -> Image {
    let (w, h) = (13u32, 9u32);
    let mut img = Image::new(w, h, 3, ColorSpace::Linear, 0.0);
    for y in 0..h {
        for x in 0..w {
            let t = ((y * w + x) * 3) as usize;
            let v = (0.4 * x as f32 + 0.2 * y as f32).exp2() * 0.05;
            img.data[t..t + 3].copy_from_slice(&[v, 0.5 * v, 0.25 * v + 0.01]);
        }
    }
    img.data[0] = f32::NAN;
    img.data[4] = f32::INFINITY;
    img.data[8] = f32::NEG_INFINITY;
    img.data[10] = -2.0;
    img
}

fn json(o: &std::process::Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", text(o));
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {}", text(o)))
}

#[test]
fn exr_to_bc6h_with_mips_counts_replaced_values_and_decodes_to_exr() {
    let dir = scratch("hdr-bc6h");
    write_image(&dir.join("in.exr"), &hdr_image(), BitDepth::Eight).unwrap();
    let r = json(&run_in(
        &dir,
        &[
            "compress",
            "in.exr",
            "-o",
            "out.ktx2",
            "--format",
            "bc6h",
            "--mips",
            "--quality",
            "best",
            "--json",
        ],
    ));
    assert_eq!(r["format"], "bc6h");
    assert_eq!(r["levels"], 4);
    assert_eq!(r["srgb"], false);
    // UF16: NaN → 0, +∞ → 65504, −∞ and −2 are negatives → 0.
    let rep = &r["replaced"];
    assert_eq!((rep["nan"].as_u64(), rep["infinite"].as_u64()), (Some(1), Some(1)));
    assert_eq!(rep["negative"].as_u64(), Some(2));
    let hdr = &r["hdr"];
    assert!(hdr["rmsle"].as_f64().unwrap() < 0.05, "{hdr}");
    assert!(hdr["tone_mapped_psnr_db"]["+0ev"].as_f64().is_some(), "{hdr}");

    let info = json(&run_in(&dir, &["info", "out.ktx2", "--json"]));
    assert_eq!(info["format"], "bc6h");
    assert_eq!(info["mip_levels"], 4);

    let o = run_in(&dir, &["decode", "out.ktx2", "-o", "dec.exr"]);
    assert!(o.status.success(), "{}", text(&o));
    let (dec, _) = read_image(&dir.join("dec.exr"), ColorSpace::Linear).unwrap();
    assert_eq!((dec.width, dec.height, dec.channels), (13, 9, 3));
    assert!(dec.data.iter().all(|v| v.is_finite() && *v >= 0.0));
    // The decoded EXR holds the texture's values exactly (kiln's own decode of the file).
    let tex = kiln_bake::texture::Texture::read(&dir.join("out.ktx2")).unwrap();
    assert_eq!(tex.level_image(0).unwrap().data, dec.data);

    // Signed: negatives kept, ±∞ → ±65504; DDS container.
    let r = json(&run_in(
        &dir,
        &["compress", "in.exr", "-o", "signed.dds", "--format", "bc6h", "--signed", "--json"],
    ));
    assert_eq!(r["format"], "bc6h_sf16");
    assert_eq!(r["replaced"]["infinite"].as_u64(), Some(2));
    assert_eq!(r["replaced"]["negative"].as_u64(), Some(0));
    let tex = kiln_bake::texture::Texture::read(&dir.join("signed.dds")).unwrap();
    let level = tex.level_image(0).unwrap();
    assert!(level.data.iter().all(|v| v.is_finite()));
    assert!(level.data.iter().any(|v| *v < -1000.0), "−∞ became −65504 (or near it after encoding)");
}

#[test]
fn an_8_bit_png_is_read_as_linear_light_with_a_note() {
    let dir = scratch("hdr-png");
    let mut img = Image::new(8, 8, 3, ColorSpace::Srgb, 0.5);
    img.data[0] = 1.0;
    write_image(&dir.join("in.png"), &img, BitDepth::Eight).unwrap();
    let o = run_in(&dir, &["compress", "in.png", "-o", "out.ktx2", "--format", "bc6h", "--json"]);
    let r = json(&o);
    assert!(r["notes"][0].as_str().unwrap().contains("linear light"), "{r}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("note:"), "{}", text(&o));
    let tex = kiln_bake::texture::Texture::read(&dir.join("out.ktx2")).unwrap();
    let level = tex.level_image(0).unwrap();
    // 128/255 as linear light, not decoded from sRGB (which would be about 0.216).
    assert!((level.data[3] - 128.0 / 255.0).abs() < 0.01, "{}", level.data[3]);
}

#[test]
fn bad_bc6h_flags_are_refused() {
    let dir = scratch("hdr-flags");
    write_image(&dir.join("in.exr"), &hdr_image(), BitDepth::Eight).unwrap();
    assert_refused_in(
        &dir,
        &["compress", "in.exr", "-o", "o.dds", "--format", "bc1", "--signed"],
        "--signed",
    );
    assert_refused_in(&dir, &["compress", "in.exr", "-o", "o.dds", "--format", "bc6h", "--srgb"], "--srgb");
    assert!(!dir.join("o.dds").exists());
}
