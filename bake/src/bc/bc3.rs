//! BC3 (DXT5): a BC4-style alpha block (8 bytes) followed by a BC1 colour block (8 bytes) that
//! is always decoded in 4-colour mode.

use super::palette::bc1_palette_u8;

/// Decodes one BC3 block to 16 RGBA8 texels (row-major).
pub fn decode_block(b: &[u8]) -> [[u8; 4]; 16] {
    let alpha = super::bc4::decode_channel(&b[..8]);
    let c0 = u16::from_le_bytes([b[8], b[9]]);
    let c1 = u16::from_le_bytes([b[10], b[11]]);
    let pal = bc1_palette_u8(c0, c1, true);
    let bits = u32::from_le_bytes([b[12], b[13], b[14], b[15]]);
    std::array::from_fn(|i| {
        let mut t = pal[(bits >> (2 * i)) as usize & 3];
        t[3] = alpha[i];
        t
    })
}

use super::bc1::{encode_color, ColorMode};
use super::bc4::encode_alpha;
use super::{BlockSlots, LevelRow, Quality};

/// Encodes one BC3 block from 16 RGBA8 texels: alpha as a BC4 block, colour as a 4-colour
/// BC1 block (`c0 > c1` whenever the endpoints differ, so 8-bit decoders that wrongly apply
/// the 3-colour rule to BC3 still decode it right).
pub fn encode_block(px: &[[u8; 4]; 16], quality: Quality) -> [u8; 16] {
    let alpha = encode_alpha(&px.map(|p| p[3]), quality);
    let color = encode_color(px, ColorMode { four_only: true, alpha_cutoff: None }, quality);
    let mut out = [0u8; 16];
    out[..8].copy_from_slice(&alpha);
    out[8..].copy_from_slice(&color);
    out
}

/// Encodes block row `by` of an RGBA8 level (`width × height`) into `out` (16 bytes per
/// block), the same bytes as [`encode_block`] block by block: for `fast` and `normal`, alpha
/// by the BC4 row encoder ([`super::bc4::rows`], which [`encode_alpha`] matches) and colour
/// eight blocks at a time ([`super::bc1::rows`]); `best` per block.
pub fn encode_row(rgba: &[u8], width: usize, height: usize, by: usize, quality: Quality, out: &mut [u8]) {
    let Some(fit) = super::bc4::alpha_fit(quality) else {
        for (bx, dst) in out.chunks_exact_mut(16).enumerate() {
            dst.copy_from_slice(&encode_block(&super::gather(rgba, width, height, bx, by), quality));
        }
        return;
    };
    let row = LevelRow::new(rgba, width, height, by);
    super::bc4::rows::encode_row(row, 3, fit, BlockSlots::new(&mut *out, 16, 0, row.blocks()));
    let mode = ColorMode { four_only: true, alpha_cutoff: None };
    super::bc1::rows::encode_row(row, mode, quality, BlockSlots::new(out, 16, 8, row.blocks()));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn row_encoding_gives_the_bytes_of_block_encoding() {
        // 23 × 9 (partial blocks right and bottom), noisy colour, alpha ramps and flat areas.
        let (w, h) = (23usize, 9usize);
        let mut rng = crate::test_rng::Lcg32(5);
        let rgba: Vec<u8> = (0..w * h * 4)
            .map(|i| {
                let s = rng.next();
                let t = i / 4;
                match (i % 4, t % w < 6) {
                    (_, true) => 90,
                    (3, _) => (t * 11) as u8,
                    _ => (s >> 24) as u8,
                }
            })
            .collect();
        for q in [Quality::Fast, Quality::Normal, Quality::Best] {
            for by in 0..h.div_ceil(4) {
                let mut row = vec![0u8; w.div_ceil(4) * 16];
                encode_row(&rgba, w, h, by, q, &mut row);
                for (bx, got) in row.chunks_exact(16).enumerate() {
                    let want = encode_block(&super::super::gather(&rgba, w, h, bx, by), q);
                    assert_eq!(got, want, "{q:?} block {bx},{by}");
                }
            }
        }
    }
}
