//! Atlas-aware mips: with a coverage mask, texels outside every chart are
//! re-dilated at each level, so the background never bleeds into the charts.

use kiln_bake::image::{ColorSpace, Image};
use kiln_bake::mip::{generate_mips, Coverage, MipFilter, MipOptions};

/// Two charts (a disc and a rectangle) of constant colours on a magenta background, with the mask.
fn atlas(w: u32, h: u32) -> (Image, Image, impl Fn(u32, u32) -> Option<[f32; 3]>) {
    let chart = move |x: u32, y: u32| -> Option<[f32; 3]> {
        let (fx, fy) = (x as f32 + 0.5, y as f32 + 0.5);
        let (cx, cy, r) = (w as f32 * 0.3, h as f32 * 0.35, w as f32 * 0.2);
        if (fx - cx).powi(2) + (fy - cy).powi(2) < r * r {
            Some([0.2, 0.6, 0.3])
        } else if fx > w as f32 * 0.6 && fx < w as f32 * 0.9 && fy > h as f32 * 0.5 && fy < h as f32 * 0.8 {
            Some([0.7, 0.5, 0.1])
        } else {
            None
        }
    };
    let mut img = Image::new(w, h, 3, ColorSpace::Srgb, 0.0);
    let mut mask = Image::new(w, h, 1, ColorSpace::Linear, 0.0);
    for y in 0..h {
        for x in 0..w {
            let c = chart(x, y);
            img.texel_mut(x, y).copy_from_slice(&c.unwrap_or([1.0, 0.0, 1.0]));
            mask.texel_mut(x, y)[0] = if c.is_some() { 1.0 } else { 0.0 };
        }
    }
    (img, mask, chart)
}

/// Largest "magenta-ness" (green deficit against red and blue) over the coarse texels whose
/// footprint touches a chart of level 0 (the texels a renderer samples for chart UVs).
fn worst_bleed(levels: &[Image], w0: u32, chart: &impl Fn(u32, u32) -> Option<[f32; 3]>) -> f32 {
    let mut worst: f32 = 0.0;
    for l in &levels[1..] {
        let f = w0 / l.width;
        for y in 0..l.height {
            for x in 0..l.width {
                // A coarse texel whose footprint touches any chart texel.
                let touches = (0..f).any(|dy| (0..f).any(|dx| chart(x * f + dx, y * f + dy).is_some()));
                if !touches {
                    continue;
                }
                let t = l.texel(x, y);
                let magenta = (t[0].min(t[2]) - t[1]).max(0.0);
                worst = worst.max(magenta);
            }
        }
    }
    worst
}

#[test]
fn background_never_bleeds_into_charts() {
    let (img, mask, chart) = atlas(256, 256);
    let inside = Coverage::threshold(&mask);
    let coverage = Coverage { width: 256, height: 256, inside: &inside };
    for filter in MipFilter::ALL {
        let opts = MipOptions { filter, ..MipOptions::default() };
        let masked = generate_mips(&img, &opts, Some(coverage)).unwrap();
        let plain = generate_mips(&img, &opts, None).unwrap();
        let levels = &masked.levels[..7]; // down to 4×4, where charts still own texels
        let with_mask = worst_bleed(levels, 256, &chart);
        let without = worst_bleed(&plain.levels[..7], 256, &chart);
        assert!(with_mask < 1e-3, "{filter}: magenta {with_mask} reached a chart texel with the mask");
        assert!(without > 0.1, "{filter}: expected bleeding without the mask, got {without}");
        // Chart interiors keep their colour exactly where the footprint is all one chart.
        let l3 = &masked.levels[3];
        let inside = l3.texel(256 * 3 / 10 / 8, 256 * 35 / 100 / 8);
        assert!((inside[1] - 0.6).abs() < 2e-3, "{filter}: disc centre {inside:?}");
        assert!(masked.stats[3].mask_coverage.unwrap() > 0.0);
    }
}

#[test]
fn mask_size_must_match() {
    let (img, _, _) = atlas(64, 64);
    let wrong = vec![true; 32 * 32];
    let coverage = Coverage { width: 32, height: 32, inside: &wrong };
    assert!(generate_mips(&img, &MipOptions::default(), Some(coverage)).is_err());
}
