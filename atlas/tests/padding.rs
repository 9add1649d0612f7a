//! `padding::measure` on real packings: an atlas packed with padding P measures at least P
//! (the packer forbids exactly the texel offsets whose gap is below P, on the same conservative
//! rasterization), and not much more (bottom-left first fit packs charts against that limit).

use kiln_atlas::{generate, padding, AtlasInput, AtlasOptions};

/// A lat-long sphere (seams and poles make several charts) and three boxes beside it.
fn mesh() -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let (mut p, mut t) = (Vec::new(), Vec::new());
    let (rings, segs) = (12u32, 24u32);
    for i in 0..=rings {
        let th = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..segs {
            let ph = std::f32::consts::TAU * j as f32 / segs as f32;
            p.push([th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()]);
        }
    }
    for i in 0..rings {
        for j in 0..segs {
            let (a, b) = (i * segs + j, i * segs + (j + 1) % segs);
            let (c, d) = (a + segs, b + segs);
            t.push([a, b, d]);
            t.push([a, d, c]);
        }
    }
    for (k, s) in [0.3f32, 0.5, 0.8].iter().enumerate() {
        let o = [2.0 + 1.5 * k as f32, 0.0, 0.0];
        let base = p.len() as u32;
        for c in 0..8u32 {
            let q = |bit: u32| if c & bit != 0 { *s } else { -*s };
            p.push([o[0] + q(1), o[1] + q(2), o[2] + q(4)]);
        }
        for f in [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]] {
            t.push([base + f[0], base + f[1], base + f[2]]);
            t.push([base + f[0], base + f[2], base + f[3]]);
        }
    }
    (p, t)
}

#[test]
fn packed_atlas_measures_at_least_its_padding() {
    let (positions, indices) = mesh();
    let input = AtlasInput { positions: &positions, indices: &indices, normals: None, uvs: None };
    // 300 texels: UVs are not exact binary fractions of texel lines there (f32 rounding).
    for (resolution, padding, block_align) in
        [(256, 0, false), (256, 1, false), (256, 3, false), (300, 4, false), (256, 6, false), (256, 4, true)]
    {
        let options = AtlasOptions { resolution, padding, block_align, ..AtlasOptions::default() };
        let atlas = generate(&input, &options).unwrap();
        let m = padding::measure(&atlas);
        eprintln!("padding {padding} block_align {block_align}: {} charts, {m:?}", atlas.charts.len());
        assert!(atlas.charts.len() >= 8, "{}", atlas.charts.len());
        let between = m.between_charts.expect("several charts");
        assert!(between >= padding as f64, "padding {padding}: {m:?}");
        assert!(m.to_border.unwrap() >= padding as f64, "padding {padding}: {m:?}");
        assert_eq!(m.min_texels, between.min(m.to_border.unwrap()));
        if !block_align {
            assert!(m.min_texels <= padding as f64 + 2.0, "first fit packs tight: {m:?}");
        }
    }
}
