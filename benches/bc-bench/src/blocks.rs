//! `bc-bench blocks`: per-block comparison of kiln's BC7 against one ISPC profile on one image,
//! to find where kiln loses: RGB and alpha squared error per block of both encoders (integer
//! decode, padding excluded), grouped by the modes each chose, and the blocks kiln loses most
//! on, with their texels.

use crate::encoders::{Bc7Profile, Encoder, Input};
use kiln_bake::bc::{bc7, Quality};
use kiln_bake::texture::TextureFormat;
use std::collections::BTreeMap;

/// Squared error (RGB, A) per block of `blocks` against the source, over the texels inside the
/// original `w × h`.
fn block_errors(input: &Input, blocks: &[u8]) -> Vec<(u64, u64)> {
    let (w, h) = (input.width as usize, input.height as usize);
    let bw = w.div_ceil(4);
    blocks
        .chunks_exact(16)
        .enumerate()
        .map(|(i, b)| {
            let d = bc7::decode_block(b);
            let (bx, by) = (i % bw, i / bw);
            let (mut rgb, mut a) = (0u64, 0u64);
            for (t, p) in d.iter().enumerate() {
                let (x, y) = (bx * 4 + t % 4, by * 4 + t / 4);
                if x >= w || y >= h {
                    continue;
                }
                let s = &input.rgba[(y * w + x) * 4..(y * w + x) * 4 + 4];
                for c in 0..3 {
                    rgb += (p[c] as i64 - s[c] as i64).pow(2) as u64;
                }
                a += (p[3] as i64 - s[3] as i64).pow(2) as u64;
            }
            (rgb, a)
        })
        .collect()
}

/// BC7 mode of a block (8 = reserved).
fn mode(b: &[u8]) -> usize {
    (b[0] as u32).trailing_zeros().min(8) as usize
}

/// Prints the comparison; `top` worst blocks get their texels listed; `dump` receives kiln's
/// blocks.
pub fn compare(
    input: &Input,
    quality: Quality,
    profile: Bc7Profile,
    top: usize,
    dump: Option<&std::path::Path>,
) {
    let kiln = Encoder::Kiln(quality).encode(TextureFormat::Bc7, input);
    if let Some(p) = dump {
        std::fs::write(p, &kiln).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    }
    let ispc = Encoder::Ispc(Some(profile)).encode(TextureFormat::Bc7, input);
    let ek = block_errors(input, &kiln);
    let ei = block_errors(input, &ispc);
    let n = (input.width * input.height) as f64;
    let db = |se: u64| 10.0 * (255.0f64 * 255.0 / (se as f64 / (3.0 * n))).log10();
    let (tk, ti): (u64, u64) = (ek.iter().map(|e| e.0).sum(), ei.iter().map(|e| e.0).sum());
    let (ak, ai): (u64, u64) = (ek.iter().map(|e| e.1).sum(), ei.iter().map(|e| e.1).sum());
    println!("blocks {}: RGB SE kiln {tk} ({:.2} dB), ISPC {ti} ({:.2} dB)", ek.len(), db(tk), db(ti));
    println!("alpha SE kiln {ak}, ISPC {ai}");
    // (kiln mode, ISPC mode) → (blocks, kiln RGB SE, ISPC RGB SE) over the blocks kiln loses.
    let mut groups: BTreeMap<(usize, usize), (usize, u64, u64)> = BTreeMap::new();
    let (mut lose, mut win) = (0usize, 0usize);
    for i in 0..ek.len() {
        let (bk, bi) = (&kiln[i * 16..i * 16 + 16], &ispc[i * 16..i * 16 + 16]);
        if ek[i].0 > ei[i].0 {
            lose += 1;
            let g = groups.entry((mode(bk), mode(bi))).or_default();
            g.0 += 1;
            g.1 += ek[i].0;
            g.2 += ei[i].0;
        } else if ek[i].0 < ei[i].0 {
            win += 1;
        }
    }
    println!("kiln loses on {lose} blocks, wins on {win}; losing blocks by (kiln mode, ISPC mode):");
    let mut g: Vec<_> = groups.into_iter().collect();
    g.sort_by_key(|(_, v)| std::cmp::Reverse(v.1 - v.2));
    for ((mk, mi), (count, sk, si)) in g {
        println!("  kiln {mk} / ISPC {mi}: {count} blocks, RGB SE {sk} vs {si} (+{})", sk - si);
    }
    let mut order: Vec<usize> = (0..ek.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(ek[i].0 as i64 - ei[i].0 as i64));
    let bw = (input.width as usize).div_ceil(4);
    for &i in order.iter().take(top) {
        let (bx, by) = (i % bw, i / bw);
        let px: Vec<[u8; 4]> = (0..16)
            .map(|t| {
                let (x, y) = (
                    (bx * 4 + t % 4).min(input.width as usize - 1),
                    (by * 4 + t / 4).min(input.height as usize - 1),
                );
                let o = (y * input.width as usize + x) * 4;
                [input.rgba[o], input.rgba[o + 1], input.rgba[o + 2], input.rgba[o + 3]]
            })
            .collect();
        let (bk, bi) = (&kiln[i * 16..i * 16 + 16], &ispc[i * 16..i * 16 + 16]);
        println!(
            "block ({bx},{by}): kiln mode {} RGB {} A {}; ISPC mode {} RGB {} A {}",
            mode(bk),
            ek[i].0,
            ek[i].1,
            mode(bi),
            ei[i].0,
            ei[i].1
        );
        println!("  source {px:?}");
        println!("  kiln   {:?}", bc7::decode_block(bk));
        println!("  ISPC   {:?}", bc7::decode_block(bi));
    }
}
