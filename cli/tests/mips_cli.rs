//! `kiln mips` end to end: folder and texture outputs, reports, byte-identical outputs on one
//! and two threads, and the bad-input contract (exit 2, `kiln: <file>: <problem>`, no output).

mod support;

use kiln_bake::image::ColorSpace;
use kiln_bake::io::image::read_image;
use kiln_bake::texture::{Texture, TextureFormat};
use std::path::PathBuf;
use support::{kiln, scratch};

fn fixture(name: &str) -> Option<PathBuf> {
    support::shared_path(&format!("fixtures/images/{name}"))
}

#[test]
fn folder_output_holds_one_png_per_level_with_the_report() {
    let Some(img) = fixture("grass_cutout.png") else { return };
    let dir = scratch("mips-folder");
    let out = dir.join("levels/");
    let report = dir.join("r.json");
    let st = kiln()
        .args(["mips"])
        .arg(&img)
        .arg("-o")
        .arg(&out)
        .args(["--filter", "box", "--alpha-coverage", "0.5", "--report"])
        .arg(&report)
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    for k in 0..10 {
        let (l, _) = read_image(&out.join(format!("level_{k:02}.png")), ColorSpace::Srgb).unwrap();
        assert_eq!((l.width, l.height), (512 >> k, 512 >> k));
        assert_eq!(l.channels, 4);
    }
    assert!(!out.join("level_10.png").exists());
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    let levels = r["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 10);
    let c0 = levels[0]["alpha_coverage"].as_f64().unwrap();
    let c5 = levels[5]["alpha_coverage"].as_f64().unwrap();
    assert!((c0 - c5).abs() < 0.01, "report coverage {c0} vs {c5}");
    assert_eq!(r["options"]["filter"], "box");
}

#[test]
fn texture_outputs_hold_the_full_chain() {
    let Some(img) = fixture("chelsea.png") else { return };
    let dir = scratch("mips-tex");
    for name in ["c.ktx2", "c.dds"] {
        let path = dir.join(name);
        let st =
            kiln().arg("mips").arg(&img).arg("-o").arg(&path).args(["--filter", "lanczos"]).output().unwrap();
        assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
        let tex = Texture::read(&path).unwrap();
        assert_eq!((tex.width, tex.height, tex.levels.len()), (451, 300, 9));
        assert_eq!(tex.format, TextureFormat::Rgba8);
        assert!(tex.srgb);
        // Level 0 is the input itself.
        let (src, _) = read_image(&img, ColorSpace::Srgb).unwrap();
        let l0 = tex.level_image(0).unwrap();
        for i in 0..(451 * 300) {
            for c in 0..3 {
                assert_eq!((l0.data[i * 4 + c] * 255.0).round(), (src.data[i * 3 + c] * 255.0).round());
            }
        }
    }
}

#[test]
fn outputs_are_byte_identical_on_one_and_two_threads() {
    let Some(img) = fixture("horse.png") else { return };
    let dir = scratch("mips-threads");
    let mut bytes = Vec::new();
    for threads in ["1", "2"] {
        let path = dir.join(format!("h{threads}.ktx2"));
        let st = kiln()
            .env("RAYON_NUM_THREADS", threads)
            .arg("mips")
            .arg(&img)
            .arg("-o")
            .arg(&path)
            .args(["--filter", "kaiser", "--alpha-coverage", "0.5", "--wrap", "repeat"])
            .output()
            .unwrap();
        assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
        bytes.push(std::fs::read(&path).unwrap());
    }
    assert!(bytes[0] == bytes[1], "outputs differ between 1 and 2 threads");
}

#[test]
fn normal_maps_are_written_linear() {
    let dir = scratch("mips-normal");
    // A flat-ish normal map made here: (0.5, 0.5, 1) with a bump.
    let mut n = kiln_bake::image::Image::new(32, 16, 3, ColorSpace::Linear, 0.5);
    for (i, t) in n.data.chunks_exact_mut(3).enumerate() {
        let x = (i % 32) as f32 / 32.0;
        t[0] = 0.5 + 0.3 * (x * std::f32::consts::TAU).sin();
        t[2] = 1.0;
    }
    let src = dir.join("n.png");
    kiln_bake::io::image::write_image(&src, &n, kiln_bake::io::image::BitDepth::Sixteen).unwrap();
    let out = dir.join("n.ktx2");
    let st = kiln().arg("mips").arg(&src).arg("-o").arg(&out).arg("--normal-map").output().unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let tex = Texture::read(&out).unwrap();
    assert!(!tex.srgb);
    assert_eq!(tex.levels.len(), 6);
    let st = kiln()
        .arg("mips")
        .arg(&src)
        .arg("-o")
        .arg(dir.join("bad.ktx2"))
        .args(["--normal-map", "--srgb"])
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(2));
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = scratch("mips-bad");
    let not_image = dir.join("not.png");
    std::fs::write(&not_image, b"hello").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![not_image.display().to_string(), "-o".into(), dir.join("a.ktx2").display().to_string()],
            "not.png",
        ),
        (
            vec![
                dir.join("missing.png").display().to_string(),
                "-o".into(),
                dir.join("b.ktx2").display().to_string(),
            ],
            "missing.png",
        ),
    ];
    for (args, name) in cases {
        let st = kiln().arg("mips").args(&args).output().unwrap();
        assert_eq!(st.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&st.stderr);
        assert!(err.starts_with("kiln: ") && err.contains(name), "{err}");
    }
    if let Some(img) = fixture("brick.png") {
        let cases: [(&[&str], &str); 3] = [
            (&["--alpha-coverage", "0.5"], "alpha channel"),
            (&["--coverage-mask", "/nonexistent/mask.png"], "mask.png"),
            (&["--levels", "0"], "levels"),
        ];
        for (flags, what) in cases {
            let out = dir.join("c.ktx2");
            let st = kiln().arg("mips").arg(&img).arg("-o").arg(&out).args(flags).output().unwrap();
            assert_eq!(st.status.code(), Some(2), "{flags:?}");
            let err = String::from_utf8_lossy(&st.stderr);
            assert!(err.starts_with("kiln: ") && err.contains(what), "{flags:?}: {err}");
            assert!(!out.exists(), "{flags:?} left an output");
        }
        // A mask of the wrong size names the mask.
        let mask = dir.join("small_mask.png");
        let m = kiln_bake::image::Image::new(8, 8, 1, ColorSpace::Linear, 1.0);
        kiln_bake::io::image::write_image(&mask, &m, kiln_bake::io::image::BitDepth::Eight).unwrap();
        let st = kiln()
            .arg("mips")
            .arg(&img)
            .arg("-o")
            .arg(dir.join("d.ktx2"))
            .arg("--coverage-mask")
            .arg(&mask)
            .output()
            .unwrap();
        assert_eq!(st.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&st.stderr).contains("small_mask.png"));
    }
    let leftovers: Vec<_> =
        std::fs::read_dir(&dir).unwrap().filter_map(|e| e.ok()).map(|e| e.file_name()).collect();
    // Only the inputs remain (and `scratch`'s `.git` marker).
    let inputs = ["not.png", "small_mask.png", ".git"];
    assert!(leftovers.iter().all(|n| inputs.iter().any(|i| n == *i)), "{leftovers:?}");
}

#[test]
fn eight_bit_png_chain_equals_the_float_chain_quantised() {
    // `kiln mips` runs 8-bit PNGs through the 8-bit chain; its levels must be the float chain's.
    use kiln_bake::image::{Image, Image8};
    use kiln_bake::mip::{generate_mips, MipFilter, MipOptions, WrapMode};
    let (w, h) = (77u32, 45u32);
    let mut s = 12345u64;
    let data: Vec<f32> = (0..w * h * 4)
        .map(|i| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let v = (s >> 56) as u8;
            // Alpha: many fully transparent texels.
            (if i % 4 == 3 && v < 100 { 0 } else { v }) as f32 / 255.0
        })
        .collect();
    let src = Image { width: w, height: h, channels: 4, color_space: ColorSpace::Srgb, data };
    let dir = scratch("mips-eight-bit");
    let png = dir.join("in.png");
    std::fs::write(
        &png,
        kiln_bake::io::image::encode_png(&src, kiln_bake::io::image::BitDepth::Eight).unwrap(),
    )
    .unwrap();
    let options = MipOptions {
        filter: MipFilter::Lanczos,
        wrap_u: Some(WrapMode::Repeat),
        alpha_coverage: Some(0.5),
        ..MipOptions::default()
    };
    let want: Vec<Image8> =
        generate_mips(&src, &options, None).unwrap().levels.iter().map(Image8::from_float).collect();
    let out = dir.join("levels/");
    let ktx = dir.join("out.ktx2");
    for target in [&out, &ktx] {
        let st = kiln()
            .arg("mips")
            .arg(&png)
            .arg("-o")
            .arg(target)
            .args(["--srgb", "--filter", "lanczos", "--wrap-u", "repeat", "--alpha-coverage", "0.5"])
            .output()
            .unwrap();
        assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    }
    let tex = Texture::read(&ktx).unwrap();
    assert_eq!(tex.levels.len(), want.len());
    for (k, level) in want.iter().enumerate() {
        let (l, _) = read_image(&out.join(format!("level_{k:02}.png")), ColorSpace::Srgb).unwrap();
        assert!(Image8::from_float(&l).data == level.data, "folder level {k} differs from the float chain");
        assert!(tex.levels[k] == level.data, "ktx2 level {k} differs from the float chain");
    }
}
