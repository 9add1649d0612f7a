//! BC6H: HDR RGB (no alpha) in 16-byte blocks, as half floats, unsigned (`BC6H_UF16`) or
//! signed (`BC6H_SF16`).
//!
//! Fourteen modes: ten with two regions (one of 32 partitions, 3-bit indices) and four with one
//! region (4-bit indices); endpoints of 6 to 16 bits, most modes storing the second to fourth
//! endpoint as a delta from the first ("transformed"). Decoding is integer-exact: endpoints are
//! unquantized to 16 bits, interpolated with BC7's weights and scaled by 31/64 (unsigned) or
//! 31/32 (signed, on the magnitude) to half-float bits. Reserved modes decode to 0.
//!
//! The encoder ([`encode_block`], in `bc6h/encode.rs`) works on the same integers: it
//! minimises the squared error of the decoded half bits read as integers (sign and magnitude),
//! which is close to a relative (logarithmic) error for normal numbers.
//!
//! Reference: Microsoft, "BC6H format" (Direct3D 11); Khronos Data Format Specification 1.3,
//! section 23 ("BC6H"). The two-region partitions and anchors are BC7's first 32
//! ([`super::bc7::PARTITIONS2`], [`super::bc7::ANCHOR2`]).

mod encode;

pub use encode::{encode_block, encode_level, sanitize_image, Sanitized};

use super::bc7::{ANCHOR2, PARTITIONS2, WEIGHTS3, WEIGHTS4};
use rayon::prelude::*;

/// Field ids of a mode's bit layout: endpoint `e` (0..4, the specification's w, x, y, z)
/// channel `c` (R, G, B) is `3 * e + c`; [`D`] is the partition number.
const RW: u8 = 0;
const GW: u8 = 1;
const BW: u8 = 2;
const RX: u8 = 3;
const GX: u8 = 4;
const BX: u8 = 5;
const RY: u8 = 6;
const GY: u8 = 7;
const BY: u8 = 8;
const RZ: u8 = 9;
const GZ: u8 = 10;
const BZ: u8 = 11;
const D: u8 = 12;

/// `len` bits of the stream go to bits `lo..lo + len` of `field`; `reversed` runs put the
/// first stream bit into the highest field bit (modes 13 and 14 store the base's top bits so).
#[derive(Debug, Clone, Copy)]
struct Run {
    field: u8,
    lo: u8,
    len: u8,
    reversed: bool,
}

const fn r(field: u8, lo: u8, len: u8) -> Run {
    Run { field, lo, len, reversed: false }
}

const fn rev(field: u8, lo: u8, len: u8) -> Run {
    Run { field, lo, len, reversed: true }
}

/// One bit: bit `lo` of `field`.
const fn b(field: u8, lo: u8) -> Run {
    r(field, lo, 1)
}

/// A mode: its code, regions, endpoint precision and the order of its header bits.
#[derive(Debug)]
pub(crate) struct Mode {
    /// The mode bits as read from bit 0 (2 bits for modes 1 and 2, otherwise 5).
    code: u8,
    code_bits: u8,
    /// 1 or 2.
    pub regions: usize,
    /// Whether endpoints after the first are stored as deltas from it.
    pub transformed: bool,
    /// Bits of the first endpoint (and of all endpoints once reconstructed).
    pub endpoint_bits: u32,
    /// Stored bits of the other endpoints per channel (deltas when transformed).
    pub delta_bits: [u32; 3],
    layout: &'static [Run],
}

/// The 14 modes in the specification's order (mode `k` here is its mode `k + 1`).
#[rustfmt::skip]
pub(crate) const MODES: [Mode; 14] = [
    Mode { code: 0b00, code_bits: 2, regions: 2, transformed: true, endpoint_bits: 10, delta_bits: [5, 5, 5],
        layout: &[
            b(GY, 4), b(BY, 4), b(BZ, 4), r(RW, 0, 10), r(GW, 0, 10), r(BW, 0, 10),
            r(RX, 0, 5), b(GZ, 4), r(GY, 0, 4), r(GX, 0, 5), b(BZ, 0), r(GZ, 0, 4),
            r(BX, 0, 5), b(BZ, 1), r(BY, 0, 4), r(RY, 0, 5), b(BZ, 2), r(RZ, 0, 5),
            b(BZ, 3), r(D, 0, 5),
        ],
    },
    Mode { code: 0b01, code_bits: 2, regions: 2, transformed: true, endpoint_bits: 7, delta_bits: [6, 6, 6],
        layout: &[
            b(GY, 5), b(GZ, 4), b(GZ, 5), r(RW, 0, 7), b(BZ, 0), b(BZ, 1),
            b(BY, 4), r(GW, 0, 7), b(BY, 5), b(BZ, 2), b(GY, 4), r(BW, 0, 7),
            b(BZ, 3), b(BZ, 5), b(BZ, 4), r(RX, 0, 6), r(GY, 0, 4), r(GX, 0, 6),
            r(GZ, 0, 4), r(BX, 0, 6), r(BY, 0, 4), r(RY, 0, 6), r(RZ, 0, 6), r(D, 0, 5),
        ],
    },
    Mode { code: 0b00010, code_bits: 5, regions: 2, transformed: true, endpoint_bits: 11, delta_bits: [5, 4, 4],
        layout: &[
            r(RW, 0, 10), r(GW, 0, 10), r(BW, 0, 10), r(RX, 0, 5), b(RW, 10), r(GY, 0, 4),
            r(GX, 0, 4), b(GW, 10), b(BZ, 0), r(GZ, 0, 4), r(BX, 0, 4), b(BW, 10),
            b(BZ, 1), r(BY, 0, 4), r(RY, 0, 5), b(BZ, 2), r(RZ, 0, 5), b(BZ, 3),
            r(D, 0, 5),
        ],
    },
    Mode { code: 0b00110, code_bits: 5, regions: 2, transformed: true, endpoint_bits: 11, delta_bits: [4, 5, 4],
        layout: &[
            r(RW, 0, 10), r(GW, 0, 10), r(BW, 0, 10), r(RX, 0, 4), b(RW, 10), b(GZ, 4),
            r(GY, 0, 4), r(GX, 0, 5), b(GW, 10), r(GZ, 0, 4), r(BX, 0, 4), b(BW, 10),
            b(BZ, 1), r(BY, 0, 4), r(RY, 0, 4), b(BZ, 0), b(BZ, 2), r(RZ, 0, 4),
            b(GY, 4), b(BZ, 3), r(D, 0, 5),
        ],
    },
    Mode { code: 0b01010, code_bits: 5, regions: 2, transformed: true, endpoint_bits: 11, delta_bits: [4, 4, 5],
        layout: &[
            r(RW, 0, 10), r(GW, 0, 10), r(BW, 0, 10), r(RX, 0, 4), b(RW, 10), b(BY, 4),
            r(GY, 0, 4), r(GX, 0, 4), b(GW, 10), b(BZ, 0), r(GZ, 0, 4), r(BX, 0, 5),
            b(BW, 10), r(BY, 0, 4), r(RY, 0, 4), b(BZ, 1), b(BZ, 2), r(RZ, 0, 4),
            b(BZ, 4), b(BZ, 3), r(D, 0, 5),
        ],
    },
    Mode { code: 0b01110, code_bits: 5, regions: 2, transformed: true, endpoint_bits: 9, delta_bits: [5, 5, 5],
        layout: &[
            r(RW, 0, 9), b(BY, 4), r(GW, 0, 9), b(GY, 4), r(BW, 0, 9), b(BZ, 4),
            r(RX, 0, 5), b(GZ, 4), r(GY, 0, 4), r(GX, 0, 5), b(BZ, 0), r(GZ, 0, 4),
            r(BX, 0, 5), b(BZ, 1), r(BY, 0, 4), r(RY, 0, 5), b(BZ, 2), r(RZ, 0, 5),
            b(BZ, 3), r(D, 0, 5),
        ],
    },
    Mode { code: 0b10010, code_bits: 5, regions: 2, transformed: true, endpoint_bits: 8, delta_bits: [6, 5, 5],
        layout: &[
            r(RW, 0, 8), b(GZ, 4), b(BY, 4), r(GW, 0, 8), b(BZ, 2), b(GY, 4),
            r(BW, 0, 8), b(BZ, 3), b(BZ, 4), r(RX, 0, 6), r(GY, 0, 4), r(GX, 0, 5),
            b(BZ, 0), r(GZ, 0, 4), r(BX, 0, 5), b(BZ, 1), r(BY, 0, 4), r(RY, 0, 6),
            r(RZ, 0, 6), r(D, 0, 5),
        ],
    },
    Mode { code: 0b10110, code_bits: 5, regions: 2, transformed: true, endpoint_bits: 8, delta_bits: [5, 6, 5],
        layout: &[
            r(RW, 0, 8), b(BZ, 0), b(BY, 4), r(GW, 0, 8), b(GY, 5), b(GY, 4),
            r(BW, 0, 8), b(GZ, 5), b(BZ, 4), r(RX, 0, 5), b(GZ, 4), r(GY, 0, 4),
            r(GX, 0, 6), r(GZ, 0, 4), r(BX, 0, 5), b(BZ, 1), r(BY, 0, 4), r(RY, 0, 5),
            b(BZ, 2), r(RZ, 0, 5), b(BZ, 3), r(D, 0, 5),
        ],
    },
    Mode { code: 0b11010, code_bits: 5, regions: 2, transformed: true, endpoint_bits: 8, delta_bits: [5, 5, 6],
        layout: &[
            r(RW, 0, 8), b(BZ, 1), b(BY, 4), r(GW, 0, 8), b(BY, 5), b(GY, 4),
            r(BW, 0, 8), b(BZ, 5), b(BZ, 4), r(RX, 0, 5), b(GZ, 4), r(GY, 0, 4),
            r(GX, 0, 5), b(BZ, 0), r(GZ, 0, 4), r(BX, 0, 6), r(BY, 0, 4), r(RY, 0, 5),
            b(BZ, 2), r(RZ, 0, 5), b(BZ, 3), r(D, 0, 5),
        ],
    },
    Mode { code: 0b11110, code_bits: 5, regions: 2, transformed: false, endpoint_bits: 6, delta_bits: [6, 6, 6],
        layout: &[
            r(RW, 0, 6), b(GZ, 4), b(BZ, 0), b(BZ, 1), b(BY, 4), r(GW, 0, 6),
            b(GY, 5), b(BY, 5), b(BZ, 2), b(GY, 4), r(BW, 0, 6), b(GZ, 5),
            b(BZ, 3), b(BZ, 5), b(BZ, 4), r(RX, 0, 6), r(GY, 0, 4), r(GX, 0, 6),
            r(GZ, 0, 4), r(BX, 0, 6), r(BY, 0, 4), r(RY, 0, 6), r(RZ, 0, 6), r(D, 0, 5),
        ],
    },
    Mode {
        code: 0b00011,
        code_bits: 5,
        regions: 1,
        transformed: false,
        endpoint_bits: 10,
        delta_bits: [10, 10, 10],
        layout: &[r(RW, 0, 10), r(GW, 0, 10), r(BW, 0, 10), r(RX, 0, 10), r(GX, 0, 10), r(BX, 0, 10)],
    },
    Mode { code: 0b00111, code_bits: 5, regions: 1, transformed: true, endpoint_bits: 11, delta_bits: [9, 9, 9],
        layout: &[
            r(RW, 0, 10), r(GW, 0, 10), r(BW, 0, 10), r(RX, 0, 9), b(RW, 10), r(GX, 0, 9),
            b(GW, 10), r(BX, 0, 9), b(BW, 10),
        ],
    },
    Mode { code: 0b01011, code_bits: 5, regions: 1, transformed: true, endpoint_bits: 12, delta_bits: [8, 8, 8],
        layout: &[
            r(RW, 0, 10), r(GW, 0, 10), r(BW, 0, 10), r(RX, 0, 8), rev(RW, 10, 2), r(GX, 0, 8),
            rev(GW, 10, 2), r(BX, 0, 8), rev(BW, 10, 2),
        ],
    },
    Mode { code: 0b01111, code_bits: 5, regions: 1, transformed: true, endpoint_bits: 16, delta_bits: [4, 4, 4],
        layout: &[
            r(RW, 0, 10), r(GW, 0, 10), r(BW, 0, 10), r(RX, 0, 4), rev(RW, 10, 6), r(GX, 0, 4),
            rev(GW, 10, 6), r(BX, 0, 4), rev(BW, 10, 6),
        ],
    },
];

impl Mode {
    /// Bits before the indices: 82 for two regions, 65 for one.
    fn header_bits(&self) -> u32 {
        if self.regions == 2 {
            82
        } else {
            65
        }
    }

    /// Bits of an index (3 or 4); anchor texels store one bit less.
    pub(crate) fn index_bits(&self) -> u32 {
        if self.regions == 2 {
            3
        } else {
            4
        }
    }

    /// The interpolation weights (out of 64) of this mode's indices.
    pub(crate) fn weights(&self) -> &'static [u32] {
        if self.regions == 2 {
            &WEIGHTS3
        } else {
            &WEIGHTS4
        }
    }
}

/// The mode of a block (index into [`MODES`]), `None` for the reserved codes.
fn mode_of(bits: u128) -> Option<usize> {
    let low2 = (bits & 3) as u8;
    let code5 = (bits & 31) as u8;
    MODES.iter().position(|m| if m.code_bits == 2 { m.code == low2 } else { low2 >= 2 && m.code == code5 })
}

#[inline]
fn mask(bits: u32) -> i32 {
    ((1u32 << bits) - 1) as i32
}

/// `v`'s low `bits` bits as a two's-complement number.
#[inline]
pub(crate) fn sign_extend(v: i32, bits: u32) -> i32 {
    let s = 32 - bits;
    (v << s) >> s
}

/// A stored endpoint component of `bits` bits, scaled to the 16-bit interpolation range
/// (the specification's `unquantize`).
#[inline]
pub(crate) fn unquantize(c: i32, bits: u32, signed: bool) -> i32 {
    if !signed {
        if bits >= 15 || c == 0 {
            c
        } else if c == mask(bits) {
            0xFFFF
        } else {
            ((c << 16) + 0x8000) >> bits
        }
    } else if bits >= 16 {
        c
    } else {
        let m = c.abs();
        let u = if m == 0 {
            0
        } else if m >= mask(bits - 1) {
            0x7FFF
        } else {
            ((m << 15) + 0x4000) >> (bits - 1)
        };
        if c < 0 {
            -u
        } else {
            u
        }
    }
}

/// Interpolation of two unquantized endpoints with a weight out of 64.
#[inline]
pub(crate) fn interpolate(a: i32, b: i32, w: u32) -> i32 {
    let w = w as i32;
    (a * (64 - w) + b * w + 32) >> 6
}

/// The final scaling to half-float bits: ×31/64 (unsigned) or ×31/32 on the magnitude (signed;
/// a magnitude that rounds to 0 is +0, as the specification takes the sign of the result).
#[inline]
pub(crate) fn finish(v: i32, signed: bool) -> u16 {
    if !signed {
        ((v * 31) >> 6) as u16
    } else {
        let m = ((v.abs() * 31) >> 5) as u16;
        if v < 0 && m != 0 {
            0x8000 | m
        } else {
            m
        }
    }
}

/// Unquantized endpoints (`[endpoint][channel]`, endpoint 2s and 2s+1 belong to region s)
/// from a mode's stored fields, by the specification's sign extension and inverse transform.
fn unpack_endpoints(m: &Mode, fields: &[i32; 13], signed: bool) -> [[i32; 3]; 4] {
    let eb = m.endpoint_bits;
    let mut e = [[0i32; 3]; 4];
    for c in 0..3 {
        let w = if signed { sign_extend(fields[c], eb) } else { fields[c] };
        e[0][c] = w;
        for k in 1..2 * m.regions {
            let mut v = fields[3 * k + c];
            if m.transformed || signed {
                v = sign_extend(v, m.delta_bits[c]);
            }
            if m.transformed {
                v = (v + w) & mask(eb);
                if signed {
                    v = sign_extend(v, eb);
                }
            }
            e[k][c] = v;
        }
    }
    for k in 0..2 * m.regions {
        for c in 0..3 {
            e[k][c] = unquantize(e[k][c], eb, signed);
        }
    }
    e
}

/// Region of texel `t` in two-region partition `p`.
#[inline]
pub(crate) fn region_of(p: usize, t: usize) -> usize {
    (PARTITIONS2[p] >> t) as usize & 1
}

/// Whether texel `t` is an anchor of partition `p` (its index is stored with one bit less).
#[inline]
pub(crate) fn is_anchor(regions: usize, p: usize, t: usize) -> bool {
    t == 0 || (regions == 2 && t == ANCHOR2[p] as usize)
}

/// Decodes one block to 16 texels of RGB half-float bits, row-major. Reserved modes give 0.
pub fn decode_block(block: &[u8], signed: bool) -> [[u16; 3]; 16] {
    let bits = u128::from_le_bytes(block[..16].try_into().expect("a BC6H block is 16 bytes"));
    let Some(mi) = mode_of(bits) else {
        return [[0; 3]; 16];
    };
    let m = &MODES[mi];
    let mut fields = [0i32; 13];
    let mut pos = m.code_bits as u32;
    for run in m.layout {
        let mut v = ((bits >> pos) as u32) & ((1u32 << run.len) - 1);
        pos += run.len as u32;
        if run.reversed {
            v = v.reverse_bits() >> (32 - run.len as u32);
        }
        fields[run.field as usize] |= (v as i32) << run.lo;
    }
    debug_assert_eq!(pos, m.header_bits());
    let partition = if m.regions == 2 { fields[D as usize] as usize } else { 0 };
    let e = unpack_endpoints(m, &fields, signed);
    let weights = m.weights();
    let mut out = [[0u16; 3]; 16];
    for (t, texel) in out.iter_mut().enumerate() {
        let n = m.index_bits() - is_anchor(m.regions, partition, t) as u32;
        let idx = ((bits >> pos) as u32) & ((1 << n) - 1);
        pos += n;
        let s = if m.regions == 2 { region_of(partition, t) } else { 0 };
        let w = weights[idx as usize];
        for c in 0..3 {
            texel[c] = finish(interpolate(e[2 * s][c], e[2 * s + 1][c], w), signed);
        }
    }
    out
}

/// A block in the encoder's terms: mode, partition, reconstructed endpoints (`[endpoint]
/// [channel]` in the mode's `endpoint_bits`, two's complement when signed) and indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Encoded {
    pub mode: usize,
    pub partition: usize,
    pub endpoints: [[i32; 3]; 4],
    pub indices: [u8; 16],
}

/// Packs an encoded block. The endpoints must be representable in the mode (deltas within
/// their bits) and anchor indices below half the index range; the encoder guarantees both.
pub(crate) fn pack(enc: &Encoded) -> [u8; 16] {
    let m = &MODES[enc.mode];
    let eb = m.endpoint_bits;
    let mut fields = [0i32; 13];
    for c in 0..3 {
        let w = enc.endpoints[0][c];
        fields[c] = w & mask(eb);
        for k in 1..2 * m.regions {
            let v = enc.endpoints[k][c];
            let stored = if m.transformed { sign_extend((v - w) & mask(eb), eb) } else { v };
            debug_assert!(
                !m.transformed || {
                    let lim = 1 << (m.delta_bits[c] - 1);
                    (-lim..lim).contains(&stored)
                },
                "delta {stored} out of range in mode {}",
                enc.mode
            );
            fields[3 * k + c] = stored & mask(m.delta_bits[c]);
        }
    }
    fields[D as usize] = enc.partition as i32;
    let mut bits: u128 = m.code as u128;
    let mut pos = m.code_bits as u32;
    for run in m.layout {
        let mut v = ((fields[run.field as usize] >> run.lo) as u32) & ((1u32 << run.len) - 1);
        if run.reversed {
            v = v.reverse_bits() >> (32 - run.len as u32);
        }
        bits |= (v as u128) << pos;
        pos += run.len as u32;
    }
    for t in 0..16 {
        let n = m.index_bits() - is_anchor(m.regions, enc.partition, t) as u32;
        debug_assert!((enc.indices[t] as u32) < (1 << n), "anchor index too large");
        bits |= ((enc.indices[t] as u128) & ((1 << n) - 1)) << pos;
        pos += n;
    }
    debug_assert_eq!(pos, 128);
    bits.to_le_bytes()
}

/// Decodes a level of BC6H blocks to RGB half-float bits (`w * h * 3` values, rows top first);
/// blocks past the level's edge are cropped. `data` must hold `ceil(w/4) * ceil(h/4)` blocks.
pub fn decode_level(data: &[u8], width: u32, height: u32, signed: bool) -> Vec<u16> {
    let (w, h) = (width as usize, height as usize);
    let bw = w.div_ceil(4);
    debug_assert_eq!(data.len(), bw * h.div_ceil(4) * 16);
    let mut out = vec![0u16; w * h * 3];
    out.par_chunks_mut(w * 3 * 4).enumerate().for_each(|(by, rows)| {
        let rows_here = rows.len() / (w * 3);
        for bx in 0..bw {
            let texels = decode_block(&data[(by * bw + bx) * 16..][..16], signed);
            for y in 0..rows_here {
                for x in 0..4.min(w - bx * 4) {
                    let o = (y * w + bx * 4 + x) * 3;
                    rows[o..o + 3].copy_from_slice(&texels[y * 4 + x]);
                }
            }
        }
    });
    out
}

#[cfg(test)]
mod tests;
