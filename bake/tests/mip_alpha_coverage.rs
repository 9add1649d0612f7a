//! Alpha-coverage preservation: for the cut-out foliage fixture at T = 0.5,
//! every level keeps level 0's alpha-test coverage within 1% (or within the half-texel
//! resolution of levels too small to express 1%), while a plain chain visibly drifts.

use kiln_bake::image::ColorSpace;
use kiln_bake::io::image::{encode_png, read_image, read_image_bytes, BitDepth};
use kiln_bake::mip::{generate_mips, MipFilter, MipOptions};

use std::path::Path;

mod support;

fn coverage(data: &[f32], t: f32) -> f32 {
    let a: Vec<f32> = data.iter().skip(3).step_by(4).copied().collect();
    a.iter().filter(|&&v| v >= t).count() as f32 / a.len() as f32
}

#[test]
fn grass_cutout_keeps_coverage_at_every_level() {
    let Some(path) = support::shared_path("fixtures/images/grass_cutout.png") else { return };
    let (img, _) = read_image(&path, ColorSpace::Srgb).unwrap();
    assert_eq!(img.channels, 4);
    let c0 = coverage(&img.data, 0.5);
    for filter in MipFilter::ALL {
        let plain = generate_mips(&img, &MipOptions { filter, ..MipOptions::default() }, None).unwrap();
        let kept = generate_mips(
            &img,
            &MipOptions { filter, alpha_coverage: Some(0.5), ..MipOptions::default() },
            None,
        )
        .unwrap();
        // Without preservation the coverage drifts well away by level 5.
        let drift = coverage(&plain.levels[5].data, 0.5);
        assert!((drift - c0).abs() > 0.05, "{filter}: plain chain kept coverage {drift} vs {c0}?");
        for (k, l) in kept.levels.iter().enumerate() {
            let n = (l.width * l.height) as f32;
            let tolerance = 0.01f32.max(0.5 / n + 1e-6);
            // Measured on the 8-bit PNG the level is written as, not only on the floats.
            let png = encode_png(l, BitDepth::Eight).unwrap();
            let (back, _) = read_image_bytes(Path::new("level.png"), &png, ColorSpace::Srgb).unwrap();
            for (what, c) in [("float", coverage(&l.data, 0.5)), ("8-bit", coverage(&back.data, 0.5))] {
                assert!(
                    (c - c0).abs() <= tolerance,
                    "{filter} level {k} ({}x{}) {what}: coverage {c} vs level 0 {c0}",
                    l.width,
                    l.height
                );
            }
            assert_eq!(kept.stats[k].alpha_coverage, Some(coverage(&l.data, 0.5)));
        }
    }
}

#[test]
fn coverage_needs_an_alpha_channel() {
    let img = kiln_bake::image::Image::new(4, 4, 3, ColorSpace::Srgb, 0.5);
    let err = generate_mips(&img, &MipOptions { alpha_coverage: Some(0.5), ..MipOptions::default() }, None);
    assert!(err.is_err());
}
