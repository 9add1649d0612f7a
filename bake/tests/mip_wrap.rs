//! Wrap modes: with `--wrap repeat` a tileable texture stays tileable at every
//! level. Filtering on the torus commutes with cyclic shifts, so rolling the input by a multiple
//! of 2^levels must roll every level by the matching amount; and the seam between opposite edges
//! must be no rougher than the texture's interior.

use kiln_bake::image::{ColorSpace, Image};
use kiln_bake::mip::{generate_mips, MipFilter, MipOptions, WrapMode};

/// A smooth tileable pattern with detail at several scales (periodic in x and y over 128×64).
fn tileable(w: u32, h: u32) -> Image {
    let mut img = Image::new(w, h, 3, ColorSpace::Srgb, 0.0);
    let tau = std::f32::consts::TAU;
    for y in 0..h {
        for x in 0..w {
            let (u, v) = ((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            let t = img.texel_mut(x, y);
            t[0] = 0.5 + 0.4 * (tau * u).sin() * (tau * 2.0 * v).cos();
            t[1] = 0.5 + 0.3 * (tau * 5.0 * u + tau * 3.0 * v).sin();
            t[2] = if ((x / 4) + (y / 4)) % 2 == 0 { 0.9 } else { 0.1 };
        }
    }
    img
}

fn roll(img: &Image, dx: u32, dy: u32) -> Image {
    let mut out = img.clone();
    for y in 0..img.height {
        for x in 0..img.width {
            let src =
                img.texel((x + img.width - dx) % img.width, (y + img.height - dy) % img.height).to_vec();
            out.texel_mut(x, y).copy_from_slice(&src);
        }
    }
    out
}

fn max_diff(a: &Image, b: &Image) -> f32 {
    a.data.iter().zip(&b.data).map(|(x, y)| (x - y).abs()).fold(0.0, f32::max)
}

#[test]
fn repeat_commutes_with_cyclic_shifts_at_every_level() {
    let img = tileable(128, 64);
    for filter in MipFilter::ALL {
        let opts = MipOptions { filter, wrap: WrapMode::Repeat, ..MipOptions::default() };
        let a = generate_mips(&img, &opts, None).unwrap();
        let b = generate_mips(&roll(&img, 64, 32), &opts, None).unwrap();
        for (k, (la, lb)) in a.levels.iter().zip(&b.levels).enumerate() {
            let (dx, dy) = (64 >> k, 32 >> k);
            let (dx, dy) = (dx % la.width, dy % la.height);
            let d = max_diff(&roll(la, dx, dy), lb);
            assert!(d < 1e-5, "{filter} level {k}: rolled input differs by {d}");
        }
        // Clamp treats the edges as edges, so the same check must fail for it (except for the box,
        // whose 2×2 footprint never reaches past an edge on power-of-two sizes).
        if filter == MipFilter::Box {
            continue;
        }
        let opts = MipOptions { filter, wrap: WrapMode::Clamp, ..MipOptions::default() };
        let a = generate_mips(&img, &opts, None).unwrap();
        let b = generate_mips(&roll(&img, 64, 32), &opts, None).unwrap();
        let d = max_diff(&roll(&a.levels[1], 32, 16), &b.levels[1]);
        assert!(d > 1e-3, "{filter}: clamp should break shift invariance, differs by only {d}");
    }
}

#[test]
fn repeat_keeps_opposite_edges_continuous() {
    let img = tileable(128, 64);
    let opts = MipOptions { filter: MipFilter::Lanczos, wrap: WrapMode::Repeat, ..MipOptions::default() };
    let chain = generate_mips(&img, &opts, None).unwrap();
    for (k, l) in chain.levels.iter().enumerate().take(5) {
        // Largest step between horizontally adjacent texels inside, and across the seam.
        let mut interior: f32 = 0.0;
        let mut seam: f32 = 0.0;
        for y in 0..l.height {
            for x in 0..l.width {
                let a = l.texel(x, y);
                let b = l.texel((x + 1) % l.width, y);
                let d = a.iter().zip(b).map(|(p, q)| (p - q).abs()).fold(0.0, f32::max);
                if x + 1 == l.width {
                    seam = seam.max(d);
                } else {
                    interior = interior.max(d);
                }
            }
        }
        assert!(seam <= interior + 1e-5, "level {k}: seam step {seam} > interior {interior}");
    }
}

#[test]
fn per_axis_wrap_overrides_apply_to_their_axis_only() {
    let img = tileable(64, 64);
    let both = MipOptions { filter: MipFilter::Kaiser, wrap: WrapMode::Repeat, ..MipOptions::default() };
    let u_only = MipOptions { wrap: WrapMode::Clamp, wrap_u: Some(WrapMode::Repeat), ..both.clone() };
    let a = generate_mips(&img, &both, None).unwrap();
    let b = generate_mips(&img, &u_only, None).unwrap();
    let l = (&a.levels[1], &b.levels[1]);
    // Rows away from the top/bottom edges agree; the edge rows differ (clamp vs repeat in v).
    let mid: Vec<f32> = (0..l.0.width).flat_map(|x| l.0.texel(x, 16).to_vec()).collect();
    let mid_b: Vec<f32> = (0..l.1.width).flat_map(|x| l.1.texel(x, 16).to_vec()).collect();
    assert!(mid.iter().zip(&mid_b).all(|(p, q)| (p - q).abs() < 1e-6));
    let top_a = l.0.texel(5, 0)[2];
    let top_b = l.1.texel(5, 0)[2];
    assert!((top_a - top_b).abs() > 1e-4, "v wrap override had no effect");
}
