//! Known-answer tests of the mip chain: constant images, linear-light sRGB
//! averaging, no shift on odd sizes, the size convention, determinism across thread counts.

use kiln_bake::image::{ColorSpace, Image};
use kiln_bake::mip::{generate_mips, level_count, level_size, MipFilter, MipOptions, WrapMode};

fn image(w: u32, h: u32, c: u32, space: ColorSpace, f: impl Fn(u32, u32, u32) -> f32) -> Image {
    let mut img = Image::new(w, h, c, space, 0.0);
    for y in 0..h {
        for x in 0..w {
            for k in 0..c {
                img.texel_mut(x, y)[k as usize] = f(x, y, k);
            }
        }
    }
    img
}

fn options(filter: MipFilter, wrap: WrapMode) -> MipOptions {
    MipOptions { filter, wrap, ..MipOptions::default() }
}

const SIZES: [(u32, u32); 6] = [(1, 1), (1, 9), (9, 1), (3, 3), (1023, 517), (64, 64)];
const WRAPS: [WrapMode; 3] = [WrapMode::Repeat, WrapMode::Clamp, WrapMode::Mirror];

#[test]
fn level_sizes_follow_floor_half_down_to_one() {
    assert_eq!(level_count(1, 1), 1);
    assert_eq!(level_count(1, 9), 4);
    assert_eq!(level_count(1023, 517), 10);
    assert_eq!(level_count(1024, 1), 11);
    assert_eq!(level_size(1023, 517, 1), (511, 258));
    assert_eq!(level_size(1023, 517, 9), (1, 1));
    assert_eq!(level_size(3, 3, 1), (1, 1));
    for (w, h) in SIZES {
        let img = image(w, h, 1, ColorSpace::Linear, |_, _, _| 0.25);
        let chain = generate_mips(&img, &MipOptions::default(), None).unwrap();
        assert_eq!(chain.levels.len() as u32, level_count(w, h));
        let last = chain.levels.last().unwrap();
        assert_eq!((last.width, last.height), (1, 1), "{w}x{h} does not end at 1x1");
        for (k, l) in chain.levels.iter().enumerate() {
            assert_eq!((l.width, l.height), level_size(w, h, k as u32));
        }
    }
}

#[test]
fn constant_image_stays_constant_at_every_level() {
    for filter in MipFilter::ALL {
        for wrap in WRAPS {
            for (w, h) in SIZES {
                for (space, channels) in
                    [(ColorSpace::Srgb, 4), (ColorSpace::Linear, 3), (ColorSpace::Srgb, 1)]
                {
                    let value = [0.2, 0.6, 0.9, 0.7];
                    let img = image(w, h, channels, space, |_, _, k| value[k as usize]);
                    let chain = generate_mips(&img, &options(filter, wrap), None).unwrap();
                    for (k, l) in chain.levels.iter().enumerate() {
                        for t in l.data.chunks_exact(channels as usize) {
                            for (c, &v) in t.iter().enumerate() {
                                assert!(
                                    (v - value[c]).abs() < 2e-6,
                                    "{filter} {wrap} {w}x{h} level {k} channel {c}: {v} != {}",
                                    value[c]
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn srgb_checkerboard_averages_in_linear_light_to_188() {
    for filter in MipFilter::ALL {
        let img = image(64, 64, 3, ColorSpace::Srgb, |x, y, _| ((x + y) % 2) as f32);
        let chain = generate_mips(&img, &options(filter, WrapMode::Repeat), None).unwrap();
        for (k, l) in chain.levels.iter().enumerate().skip(1) {
            for &v in &l.data {
                let code = (v * 255.0).round();
                assert_eq!(code, 188.0, "{filter} level {k}: {v} encodes to {code}, not 188");
            }
        }
    }
    // The same pattern declared linear averages to the plain 0.5 (code 128).
    let img = image(8, 8, 1, ColorSpace::Linear, |x, y, _| ((x + y) % 2) as f32);
    let chain = generate_mips(&img, &options(MipFilter::Box, WrapMode::Repeat), None).unwrap();
    assert!(chain.levels[1].data.iter().all(|&v| (v - 0.5).abs() < 1e-7));
}

#[test]
fn odd_sizes_do_not_shift_the_image() {
    // A ramp of texel-centre coordinates: the area average of each output footprint is (up to
    // the partly covered end texels of an odd footprint) the output texel's own centre, so the
    // box chain reproduces the ramp to within 5% of a texel at every level (the error comes from
    // the partial texels and grows on small odd levels, 15 → 7); a half-texel shift is 10 times that.
    let (w, h) = (1023u32, 517u32);
    let img = image(w, h, 2, ColorSpace::Linear, |x, y, k| {
        if k == 0 {
            (x as f32 + 0.5) / w as f32
        } else {
            (y as f32 + 0.5) / h as f32
        }
    });
    let opts =
        MipOptions { alpha: kiln_bake::mip::AlphaMode::Data, ..options(MipFilter::Box, WrapMode::Clamp) };
    let chain = generate_mips(&img, &opts, None).unwrap();
    for (k, l) in chain.levels.iter().enumerate() {
        for y in 0..l.height {
            for x in 0..l.width {
                let t = l.texel(x, y);
                let (ex, ey) = ((x as f32 + 0.5) / l.width as f32, (y as f32 + 0.5) / l.height as f32);
                let (tx, ty) = (0.05 / l.width as f32, 0.05 / l.height as f32);
                assert!((t[0] - ex).abs() < tx, "level {k} ({x},{y}): u {} != {ex}", t[0]);
                assert!((t[1] - ey).abs() < ty, "level {k} ({x},{y}): v {} != {ey}", t[1]);
            }
        }
    }
    // Symmetric windowed filters reproduce a ramp away from the edges too.
    for filter in [MipFilter::Kaiser, MipFilter::Lanczos, MipFilter::Mitchell] {
        let opts = MipOptions { alpha: kiln_bake::mip::AlphaMode::Data, ..options(filter, WrapMode::Clamp) };
        let chain = generate_mips(&img, &opts, None).unwrap();
        let l = &chain.levels[1];
        for y in 8..l.height - 8 {
            for x in 8..l.width - 8 {
                let t = l.texel(x, y);
                let ex = (x as f32 + 0.5) / l.width as f32;
                assert!((t[0] - ex).abs() < 1e-3, "{filter} level 1 ({x},{y}): {} != {ex}", t[0]);
            }
        }
    }
}

#[test]
fn one_by_n_images_filter_only_along_their_long_axis() {
    let img = image(1, 8, 1, ColorSpace::Linear, |_, y, _| y as f32 / 7.0);
    let chain = generate_mips(&img, &options(MipFilter::Box, WrapMode::Repeat), None).unwrap();
    let l1 = &chain.levels[1];
    assert_eq!((l1.width, l1.height), (1, 4));
    for (y, &v) in l1.data.iter().enumerate() {
        let expected = (2 * y) as f32 / 7.0 * 0.5 + (2 * y + 1) as f32 / 7.0 * 0.5;
        assert!((v - expected).abs() < 1e-6);
    }
    let last = chain.levels.last().unwrap();
    assert!((last.data[0] - 0.5).abs() < 1e-6, "1x1 of a 0..1 ramp is its mean, got {}", last.data[0]);
}

#[test]
fn transparent_texels_do_not_darken_their_neighbours() {
    // Half opaque red, half fully transparent black: colour is weighted by alpha, so the
    // mixed texels stay pure red; an unweighted filter would give dark red.
    let img = image(8, 8, 4, ColorSpace::Srgb, |x, _, k| match (x < 4, k) {
        (true, 0) | (true, 3) => 1.0,
        _ => 0.0,
    });
    for filter in MipFilter::ALL {
        let chain = generate_mips(&img, &options(filter, WrapMode::Clamp), None).unwrap();
        for l in &chain.levels[1..] {
            for t in l.data.chunks_exact(4) {
                if t[3] > 0.01 {
                    assert!(t[0] > 0.99 && t[1] < 0.01, "{filter}: {t:?}");
                }
            }
        }
    }
}

#[test]
fn identical_results_on_one_and_two_threads() {
    let img = image(257, 130, 4, ColorSpace::Srgb, |x, y, k| ((x * 7 + y * 13 + k * 5) % 31) as f32 / 30.0);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let opts =
                MipOptions { alpha_coverage: Some(0.5), ..options(MipFilter::Lanczos, WrapMode::Mirror) };
            generate_mips(&img, &opts, None).unwrap().levels
        })
    };
    let (a, b) = (run(1), run(2));
    for (la, lb) in a.iter().zip(&b) {
        let same = la.data.iter().zip(&lb.data).all(|(x, y)| x.to_bits() == y.to_bits());
        assert!(same, "level {}x{} differs between 1 and 2 threads", la.width, la.height);
    }
}
