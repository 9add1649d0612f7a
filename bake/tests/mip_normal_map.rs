//! Normal maps: vectors are filtered, renormalised and re-encoded, so every
//! level decodes to unit vectors; the pre-normalisation length, stored in alpha on request,
//! drops where directions spread (Toksvig) and stays 1 where they agree.

use kiln_bake::image::{ColorSpace, Image};
use kiln_bake::mip::{generate_mips, MipFilter, MipOptions};

/// A bumpy tangent-space normal map (unit vectors, [0,1] encoded), `channels` 2, 3 or 4.
fn bumpy(w: u32, h: u32, channels: u32) -> Image {
    let mut img = Image::new(w, h, channels, ColorSpace::Linear, 1.0);
    for y in 0..h {
        for x in 0..w {
            let (u, v) = (x as f32 * 0.7, y as f32 * 0.45);
            let n = glam::Vec3::new(0.8 * u.sin(), 0.8 * (v + u * 0.3).cos(), 1.0).normalize();
            let t = img.texel_mut(x, y);
            t[0] = n.x * 0.5 + 0.5;
            t[1] = n.y * 0.5 + 0.5;
            if channels >= 3 {
                t[2] = n.z * 0.5 + 0.5;
            }
        }
    }
    img
}

fn decode(t: &[f32]) -> glam::Vec3 {
    let (x, y) = (2.0 * t[0] - 1.0, 2.0 * t[1] - 1.0);
    let z = if t.len() >= 3 { 2.0 * t[2] - 1.0 } else { (1.0 - x * x - y * y).max(0.0).sqrt() };
    glam::Vec3::new(x, y, z)
}

#[test]
fn every_level_decodes_to_unit_vectors() {
    for filter in MipFilter::ALL {
        for (w, h) in [(64, 64), (1023, 517), (3, 3), (1, 9)] {
            let img = bumpy(w, h, 3);
            let opts = MipOptions { filter, normal_map: true, ..MipOptions::default() };
            let chain = generate_mips(&img, &opts, None).unwrap();
            for (k, l) in chain.levels.iter().enumerate() {
                for t in l.data.chunks_exact(3) {
                    let len = decode(t).length();
                    assert!((len - 1.0).abs() < 1e-4, "{filter} {w}x{h} level {k}: |n| = {len}");
                }
            }
            // An unnormalised (plain colour) chain of the same data is visibly shorter.
            let plain = generate_mips(&img, &MipOptions { filter, ..MipOptions::default() }, None);
            let plain = plain.unwrap();
            if plain.levels.len() > 2 {
                let short =
                    plain.levels[2].data.chunks_exact(3).map(|t| decode(t).length()).fold(2.0, f32::min);
                assert!(short < 0.99, "{filter} {w}x{h}: plain chain stayed unit length ({short})");
            }
        }
    }
}

#[test]
fn two_channel_maps_rebuild_z_and_stay_unit() {
    let img = bumpy(32, 32, 2);
    let chain = generate_mips(&img, &MipOptions { normal_map: true, ..MipOptions::default() }, None).unwrap();
    for l in &chain.levels {
        assert_eq!(l.channels, 2);
        for t in l.data.chunks_exact(2) {
            let (x, y) = (2.0 * t[0] - 1.0, 2.0 * t[1] - 1.0);
            assert!(x * x + y * y <= 1.0 + 1e-5);
        }
    }
}

#[test]
fn stored_length_measures_the_spread_of_directions() {
    let img = bumpy(64, 64, 3);
    let opts =
        MipOptions { filter: MipFilter::Box, normal_map: true, normal_length: true, ..MipOptions::default() };
    let chain = generate_mips(&img, &opts, None).unwrap();
    assert!(chain.levels.iter().all(|l| l.channels == 4));
    // Level 0 vectors are unit: length 1. Coarser levels average diverging normals: < 1, and the
    // length equals |mean of the unit normals| of the footprint (box on 64×64: exact blocks).
    assert!(chain.levels[0].data.chunks_exact(4).all(|t| (t[3] - 1.0).abs() < 1e-4));
    let l2 = &chain.levels[2];
    for (bx, by) in [(0u32, 0u32), (5, 7), (15, 15)] {
        let mut sum = glam::Vec3::ZERO;
        for y in by * 4..by * 4 + 4 {
            for x in bx * 4..bx * 4 + 4 {
                sum += decode(img.texel(x, y)).normalize();
            }
        }
        let expected = (sum / 16.0).length();
        let got = l2.texel(bx, by)[3];
        assert!((got - expected).abs() < 1e-4, "block ({bx},{by}): length {got} != {expected}");
    }
    let mean = chain.stats[4].mean_normal_length.unwrap();
    assert!(mean < 0.95, "level 4 mean length {mean} should show the bumps' spread");
    // A flat map keeps length 1 everywhere.
    let flat = Image::new(16, 16, 3, ColorSpace::Linear, 0.5);
    let mut flat = flat;
    flat.data.chunks_exact_mut(3).for_each(|t| t[2] = 1.0);
    let chain = generate_mips(&flat, &opts, None).unwrap();
    assert!(chain.levels.iter().all(|l| l.data.chunks_exact(4).all(|t| (t[3] - 1.0).abs() < 1e-5)));
}

#[test]
fn normal_maps_must_be_linear() {
    let mut img = bumpy(8, 8, 3);
    img.color_space = ColorSpace::Srgb;
    assert!(generate_mips(&img, &MipOptions { normal_map: true, ..MipOptions::default() }, None).is_err());
}
