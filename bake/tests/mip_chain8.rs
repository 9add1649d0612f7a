//! The 8-bit mip entry (`generate_mips8`) against the float chain: byte-identical levels and
//! identical stats for the same texels, on random images of every shape and option the 8-bit
//! path covers (and those it hands to the float chain), and byte-identical on any thread count.

use kiln_bake::image::{ColorSpace, Image8};
use kiln_bake::mip::{generate_mips, generate_mips8, AlphaMode, Coverage, MipFilter, MipOptions, WrapMode};

/// A deterministic random 8-bit image; alpha (2 and 4 channels) is 0 on ~40 % of the texels and
/// 255 on ~30 %, so the transparent-texel paths and the coverage tie groups are exercised.
fn random_image(w: u32, h: u32, c: u32, space: ColorSpace, seed: u64) -> Image8 {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    let mut next = || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (s >> 33) as u32
    };
    let mut data = Vec::with_capacity((w * h * c) as usize);
    for _ in 0..w * h {
        for k in 0..c {
            let alpha = (c == 2 || c == 4) && k == c - 1;
            let v = next();
            data.push(if alpha {
                match v % 10 {
                    0..=3 => 0,
                    4..=6 => 255,
                    _ => (v >> 8) as u8,
                }
            } else {
                (v >> 8) as u8
            });
        }
    }
    Image8 { width: w, height: h, channels: c, color_space: space, data }
}

/// Asserts that the 8-bit chain is the float chain quantised, level by level, and the same stats.
fn assert_same(img: &Image8, options: &MipOptions, mask: Option<Coverage>, what: &str) {
    let float = generate_mips(&img.to_float(), options, mask).unwrap();
    let eight = generate_mips8(img.clone(), options, mask).unwrap();
    assert_eq!(float.levels.len(), eight.levels.len(), "{what}: level count");
    for (k, (f, e)) in float.levels.iter().zip(&eight.levels).enumerate() {
        let q = Image8::from_float(f);
        assert_eq!(
            (q.width, q.height, q.channels, q.color_space),
            (e.width, e.height, e.channels, e.color_space)
        );
        if q.data != e.data {
            let i = q.data.iter().zip(&e.data).position(|(a, b)| a != b).unwrap();
            panic!("{what}: level {k} differs at byte {i}: float chain {} vs 8-bit {}", q.data[i], e.data[i]);
        }
    }
    assert_eq!(float.stats, eight.stats, "{what}: stats");
}

#[test]
fn eight_bit_chain_is_the_float_chain_quantised() {
    let sizes = [(1, 1), (3, 3), (1, 9), (9, 1), (2, 2), (37, 20), (64, 33)];
    let mut seed = 1;
    for filter in MipFilter::ALL {
        for wrap in [WrapMode::Repeat, WrapMode::Clamp, WrapMode::Mirror] {
            for (w, h) in sizes {
                for c in 1..=4u32 {
                    for space in [ColorSpace::Srgb, ColorSpace::Linear] {
                        for alpha in [AlphaMode::Transparency, AlphaMode::Data] {
                            seed += 1;
                            let img = random_image(w, h, c, space, seed);
                            let options = MipOptions { filter, wrap, alpha, ..MipOptions::default() };
                            let what = format!("{filter} {wrap} {w}x{h}x{c} {space:?} {alpha}");
                            assert_same(&img, &options, None, &what);
                            if c == 2 || c == 4 {
                                let cov = MipOptions { alpha_coverage: Some(0.5), ..options.clone() };
                                assert_same(&img, &cov, None, &format!("{what} coverage 0.5"));
                            }
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn large_odd_images_match_too() {
    for (c, space, filter) in [
        (4u32, ColorSpace::Srgb, MipFilter::Lanczos),
        (3, ColorSpace::Linear, MipFilter::Kaiser),
        (2, ColorSpace::Srgb, MipFilter::Mitchell),
        (1, ColorSpace::Srgb, MipFilter::Box),
    ] {
        let img = random_image(1023, 517, c, space, 99 + c as u64);
        let options = MipOptions {
            filter,
            wrap_u: Some(WrapMode::Repeat),
            alpha_coverage: (c == 4).then_some(0.5),
            ..MipOptions::default()
        };
        assert_same(&img, &options, None, &format!("1023x517x{c} {space:?} {filter}"));
        let options = MipOptions { levels: Some(3), ..options };
        assert_same(&img, &options, None, &format!("1023x517x{c} {space:?} {filter} 3 levels"));
    }
}

#[test]
fn options_handed_to_the_float_chain_give_its_bytes() {
    // Normal maps and coverage masks take the float chain inside `generate_mips8`.
    for c in [2u32, 3, 4] {
        let img = random_image(45, 31, c, ColorSpace::Linear, 7 + c as u64);
        let normal = MipOptions { normal_map: true, normal_length: c != 2, ..MipOptions::default() };
        assert_same(&img, &normal, None, &format!("normal map x{c}"));
    }
    let img = random_image(45, 31, 4, ColorSpace::Srgb, 3);
    let mut inside = vec![false; 45 * 31];
    for y in 5..20 {
        for x in 3..30 {
            inside[y * 45 + x] = true;
        }
    }
    assert_same(
        &img,
        &MipOptions { filter: MipFilter::Lanczos, ..MipOptions::default() },
        Some(Coverage { width: 45, height: 31, inside: &inside }),
        "mask",
    );
}

#[test]
fn eight_bit_chain_is_byte_identical_on_any_thread_count() {
    let img = random_image(301, 257, 4, ColorSpace::Srgb, 5);
    let options =
        MipOptions { filter: MipFilter::Lanczos, alpha_coverage: Some(0.4), ..MipOptions::default() };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| generate_mips8(img.clone(), &options, None).unwrap())
    };
    let one = run(1);
    for threads in [2, 3, 4] {
        let other = run(threads);
        for (k, (a, b)) in one.levels.iter().zip(&other.levels).enumerate() {
            assert!(a.data == b.data, "level {k} differs on {threads} threads");
        }
        assert_eq!(one.stats, other.stats);
    }
    assert_eq!(one.levels[0].data, img.data, "level 0 is the input");
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let mut img = random_image(4, 4, 4, ColorSpace::Srgb, 1);
    img.data.pop();
    assert!(generate_mips8(img, &MipOptions::default(), None).is_err());
    let img = Image8 { width: 0, height: 3, channels: 4, color_space: ColorSpace::Srgb, data: vec![] };
    assert!(generate_mips8(img, &MipOptions::default(), None).is_err());
    let img = Image8 { width: 1, height: 1, channels: 5, color_space: ColorSpace::Linear, data: vec![0; 5] };
    assert!(generate_mips8(img, &MipOptions::default(), None).is_err());
    let img = random_image(4, 4, 3, ColorSpace::Srgb, 1);
    let cov = MipOptions { alpha_coverage: Some(0.5), ..MipOptions::default() };
    assert!(generate_mips8(img, &cov, None).is_err(), "coverage needs alpha");
}
