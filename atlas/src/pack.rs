//! Rasterized bitmap packing of charts into one square atlas, with true 90° rotations.
//!
//! The atlas is a grid of `G = resolution / cell` cells (cell = 1 texel, or a 4×4 block with
//! block alignment). Each chart is rasterized *conservatively* (every cell its triangles touch) in
//! each of its four orientations — 0°, 90°, 180°, 270° about its minimum-area bounding box, all
//! proper rotations, so no chart is ever mirrored. The footprint is dilated by the padding kernel
//! `K = {(dx, dy) : cell²·(max(|dx|−1, 0)² + max(|dy|−1, 0)²) < padding²}`: a cell of another chart
//! outside the dilation lies at Euclidean distance ≥ `padding` texels from every cell of this one,
//! hence so do the charts' triangles (and no 4×4 block holds two charts with block alignment). The
//! dilated footprint must lie inside the grid, which keeps every chart ≥ `padding` texels from the
//! atlas border.
//!
//! Placement is bottom-left first fit over the four orientations (lowest far edge, then leftmost),
//! charts in order of decreasing dilated footprint area. The atlas keeps the *blocked* cells (the
//! union of the placed charts' dilated footprints) and a new chart's solid footprint is tested
//! against them — the same test as its dilation against the placed solid cells, the kernel being
//! symmetric — so only the placed orientation is ever dilated (and orientation 0, for the order).
//! Rows are 64-bit bitsets with per-row "free run" masks `R_k` (bit x set iff cells x .. x+2^k−1
//! are free). The first-fit scan over rows y (see `Grid::search`) rejects most of them without
//! looking at positions: a per-row length filter whose failures let y jump several rows, and a
//! band filter (the footprint eroded over 8 rows: where it is blocked at y, no y .. y+7 fits).
//! Each surviving row is tested 64 positions per word, ANDing the free-run masks of the
//! footprint's rows in a spread-out order until the word empties, and only surviving positions get
//! the exact test. The result is exactly the brute-force first fit (a test packs random charts
//! both ways). The texel density is either given or found by a bracketing and trisection search
//! for the largest density at which every chart fits (per round the upper inner point if it fits,
//! else the lower one; both packed side by side when the pool has more than one thread), each
//! packing parallel inside (the charts' footprints are built on the pool's threads).
//! Based on: the rasterized packers of xatlas (Castaño, Young) and Lévy et al. 2002 (§6, "Tetris"
//! packing), with the free-run masks as a bit-parallel first-fit search. Cost per packing attempt:
//! O(charts × G × rows-tested / 64) word operations in the worst case, usually far less.

use glam::DVec2;
use rayon::prelude::*;

/// A chart ready to pack: its UV triangles (input length units, v up), rotated to its
/// minimum-area bounding box.
pub struct PackChart {
    /// Triangle corners.
    pub triangles: Vec<[DVec2; 3]>,
}

/// Where a chart went: its UV (texel units, v up) is `rotate(p) − min + offset`.
#[derive(Clone, Copy, Debug)]
pub struct Placement {
    /// Quarter turns counter-clockwise (0..4).
    pub quarter_turns: u8,
    /// Minimum corner of the rotated chart in its own texel units.
    pub min: DVec2,
    /// Texel offset of that corner in the atlas.
    pub offset: DVec2,
}

/// Rotate a point by `k` quarter turns counter-clockwise (exact).
pub fn rotate(p: DVec2, k: u8) -> DVec2 {
    match k & 3 {
        0 => p,
        1 => DVec2::new(-p.y, p.x),
        2 => DVec2::new(-p.x, -p.y),
        _ => DVec2::new(p.y, -p.x),
    }
}

/// A rasterized chart footprint in one orientation, in a frame padded by the kernel radii (the
/// frame of its dilation).
struct Footprint {
    /// Dilated (frame) size in cells.
    w: usize,
    h: usize,
    /// Words per row of the bitmaps.
    wpr: usize,
    /// Undilated bitmap (tested against the atlas's blocked cells).
    solid: Vec<u64>,
    /// Solid rows with cells: the frame row and the run test of its longest run.
    rows: Vec<RowTest>,
    /// Longest solid run length per frame row (0 for an empty row).
    run_len: Vec<usize>,
    /// Indices into `rows` of the per-row length filter's rows: the longest run, then the first
    /// of the spread-out order (`LENGTH_FILTER_ROWS` in all).
    filter_rows: Vec<usize>,
    /// Run tests of the footprint eroded vertically by `BAND` rows (row r = AND of solid rows
    /// r − BAND + 1 ..= r): where it does not fit at y, the footprint fits at none of y .. y + BAND.
    band: Vec<RowTest>,
    /// Rotated chart minimum (texels) and the cell offset of the undilated bitmap.
    min: DVec2,
    pad: (usize, usize),
}

/// "Cells `off .. off + len` of frame row `row` must be free", as a free-run-mask lookup: level
/// `k` (runs of 2^k) at offsets `off` and `off + rest`, `rest = len − 2^k`.
#[derive(Clone, Copy)]
struct RowTest {
    row: usize,
    off: usize,
    len: usize,
    k: usize,
    rest: usize,
}

impl RowTest {
    fn new(row: usize, (off, len): (usize, usize)) -> RowTest {
        let k = (usize::BITS - 1 - len.leading_zeros()) as usize;
        RowTest { row, off, len, k, rest: len - (1 << k) }
    }
}

/// Sets cells `x0..=x1` of one bitmap row.
fn set_span(row: &mut [u64], x0: usize, x1: usize) {
    let (w0, w1) = (x0 / 64, x1 / 64);
    for (w, word) in row.iter_mut().enumerate().take(w1 + 1).skip(w0) {
        let lo = if w == w0 { x0 % 64 } else { 0 };
        let hi = if w == w1 { x1 % 64 } else { 63 };
        let mask = if hi == 63 { u64::MAX << lo } else { ((1u64 << (hi + 1)) - 1) & (u64::MAX << lo) };
        *word |= mask;
    }
}

/// ⌊v⌋ for v ≥ 0, and 0 for negative v and NaN (`as` truncates toward zero and saturates): the
/// same as `v.floor().max(0.0) as usize` without the libm call `floor` is on baseline x86-64.
#[inline]
fn floor_usize(v: f64) -> usize {
    v as usize
}

/// Conservative rasterization of a chart's triangles, turned by `k` quarter turns, scaled to
/// texels and shifted by `−min` (so the chart starts at 0), into cells: per cell row, the
/// x-extent of the triangle clipped to the row's strip (widened by `EPS`).
#[allow(clippy::too_many_arguments)]
fn rasterize(
    tris: &[[DVec2; 3]],
    k: u8,
    scale: f64,
    min: DVec2,
    cell: f64,
    (w, h): (usize, usize),
    wpr: usize,
    pad: (usize, usize),
    out: &mut [u64],
) {
    const EPS: f64 = 1e-3; // texels: covers f32 rounding of the final UVs
                           // Plain comparisons (one instruction each; the inputs are finite).
    let lo = |a: f64, b: f64| if a < b { a } else { b };
    let hi = |a: f64, b: f64| if a > b { a } else { b };
    let inv = 1.0 / cell; // exact: cells are 1 or 4 texels
    for t in tris {
        let mut v = t.map(|p| rotate(p, k) * scale - min);
        if v[1].y < v[0].y {
            v.swap(0, 1);
        }
        if v[2].y < v[1].y {
            v.swap(1, 2);
            if v[1].y < v[0].y {
                v.swap(0, 1);
            }
        }
        let [v0, v1, v2] = v;
        let y0 = floor_usize((v0.y - EPS) * inv);
        let y1 = floor_usize((v2.y + EPS) * inv).min(h - 1);
        // The triangle's cross-section at height yl: the long edge v0-v2 and the short edge
        // (v0-v1 below v1, v1-v2 above); a flat triangle is its x-range.
        let flat = !(v2.y > v0.y);
        let slope = |a: DVec2, b: DVec2| (b.x - a.x) / (b.y - a.y);
        let (sl, sa, sb) = (slope(v0, v2), slope(v0, v1), slope(v1, v2));
        let upper_flat = !(v2.y > v1.y);
        let cross = |yl: f64| {
            let xl = v0.x + (yl - v0.y) * sl;
            let xs = if yl < v1.y {
                v0.x + (yl - v0.y) * sa
            } else if upper_flat {
                v1.x
            } else {
                v1.x + (yl - v1.y) * sb
            };
            (lo(xl, xs), hi(xl, xs))
        };
        let (fx0, fx1) = (lo(lo(v0.x, v1.x), v2.x), hi(hi(v0.x, v1.x), v2.x));
        for y in y0..=y1 {
            // The strip, clipped to the triangle's y-range: its part of the triangle is convex,
            // so its x-extent is that of the two cut lines and of v1 when inside.
            let s0 = hi(y as f64 * cell - EPS, v0.y);
            let s1 = lo((y + 1) as f64 * cell + EPS, v2.y);
            if s0 > s1 {
                continue;
            }
            let (xmin, xmax) = if flat {
                (fx0, fx1)
            } else {
                let (a0, a1) = cross(s0);
                let (b0, b1) = cross(s1);
                let (mut l, mut h) = (lo(a0, b0), hi(a1, b1));
                if v1.y >= s0 && v1.y <= s1 {
                    l = lo(l, v1.x);
                    h = hi(h, v1.x);
                }
                (l, h)
            };
            let x0 = floor_usize((xmin - EPS) * inv);
            let x1 = floor_usize((xmax + EPS) * inv).min(w - 1);
            let row = &mut out[(y + pad.1) * wpr..(y + pad.1 + 1) * wpr];
            set_span(row, x0 + pad.0, x1.max(x0) + pad.0);
        }
    }
}

/// Rows `0..n` in a spread-out order (bit-reversed index): consecutive tests probe rows far
/// apart, whose atlas rows are less alike than neighbours', so a failing position fails sooner.
fn spread_order(n: usize) -> impl Iterator<Item = usize> {
    let bits = usize::BITS - n.leading_zeros();
    (0..1usize << bits)
        .map(move |i| if bits == 0 { 0 } else { i.reverse_bits() >> (usize::BITS - bits) })
        .filter(move |&j| j < n)
}

impl Footprint {
    fn new(chart: &PackChart, scale: f64, k: u8, cell: usize, kernel: &[usize]) -> Footprint {
        let cellf = cell as f64;
        let mut min = DVec2::splat(f64::INFINITY);
        let mut max = DVec2::splat(f64::NEG_INFINITY);
        for t in &chart.triangles {
            for p in t {
                let p = rotate(*p, k) * scale;
                min = min.min(p);
                max = max.max(p);
            }
        }
        let size = max - min;
        let cw = floor_usize((size.x + 1e-3) / cellf) + 1;
        let ch = floor_usize((size.y + 1e-3) / cellf) + 1;
        let ry = kernel.len() - 1;
        let rx = kernel[0];
        let (w, h) = (cw + 2 * rx, ch + 2 * ry);
        let wpr = w.div_ceil(64) + 1;
        let mut solid = vec![0u64; wpr * h];
        rasterize(&chart.triangles, k, scale, min, cellf, (cw, ch), wpr, (rx, ry), &mut solid);
        // (The padding rows above and below are empty.)
        let runs: Vec<(usize, usize)> =
            (0..h)
                .map(|y| {
                    if y < ry || y >= ry + ch {
                        (0, 0)
                    } else {
                        longest_run(&solid[y * wpr..(y + 1) * wpr], w)
                    }
                })
                .collect();
        let run_len: Vec<usize> = runs.iter().map(|r| r.1).collect();
        let filled: Vec<usize> = (0..h).filter(|&y| run_len[y] > 0).collect();
        let rows: Vec<RowTest> =
            spread_order(filled.len()).map(|j| RowTest::new(filled[j], runs[filled[j]])).collect();
        let mut filter_rows: Vec<usize> = (0..rows.len()).collect();
        let key = |&i: &usize| (std::cmp::Reverse(rows[i].len), rows[i].row);
        if let Some(l) = (0..rows.len()).min_by_key(key) {
            filter_rows.swap(0, l);
        }
        filter_rows.truncate(LENGTH_FILTER_ROWS);
        let band_rows = BAND;
        let mut band = Vec::new();
        if band_rows > 1 && ch >= 2 * band_rows {
            // er[r] = AND of solid rows r − span + 1 ..= r, the span doubling up to band_rows.
            let mut er = solid.clone();
            let mut span = 1;
            while span < band_rows {
                let step = span.min(band_rows - span);
                for r in (step..h).rev() {
                    let (lo, hi) = er.split_at_mut(r * wpr);
                    for (e, &v) in hi[..wpr].iter_mut().zip(&lo[(r - step) * wpr..]) {
                        *e &= v;
                    }
                }
                span += step;
            }
            let eroded: Vec<(usize, (usize, usize))> = (ry + band_rows - 1..ry + ch)
                .map(|r| (r, longest_run(&er[r * wpr..(r + 1) * wpr], w)))
                .filter(|e| e.1 .1 > 0)
                .collect();
            band = spread_order(eroded.len()).map(|j| RowTest::new(eroded[j].0, eroded[j].1)).collect();
        }
        Footprint { w, h, wpr, solid, rows, run_len, filter_rows, band, min, pad: (rx, ry) }
    }

    /// The solid bitmap dilated by the padding kernel: row y gets every solid row y + dy shifted by
    /// up to `kernel[|dy|]` cells (the kernel radii do not grow with |dy|).
    fn dilated(&self, kernel: &[usize]) -> Vec<u64> {
        let wpr = self.wpr;
        let mut out = vec![0u64; wpr * self.h];
        let rmax = kernel[0];
        if self.w <= 128 {
            // Rows as u128 (the dilation stays inside the frame, so nothing is shifted out).
            let row = |b: &[u64], y: usize| {
                b[y * wpr] as u128 | (b.get(y * wpr + 1).copied().unwrap_or(0) as u128) << 64
            };
            let mut rows = vec![0u128; self.h];
            for sy in self.pad.1..self.h - self.pad.1 {
                let v = row(&self.solid, sy);
                if v == 0 {
                    continue;
                }
                // Radii grow towards dy = 0: widen one row's dilation step by step.
                let (mut g, mut r) = (v, 0);
                for (ady, &ra) in kernel.iter().enumerate().rev() {
                    while r < ra {
                        r += 1;
                        g |= v << r | v >> r;
                    }
                    rows[sy - ady] |= g;
                    rows[sy + ady] |= g;
                }
            }
            for (y, &v) in rows.iter().enumerate() {
                out[y * wpr] = v as u64;
                if wpr > 1 {
                    out[y * wpr + 1] = (v >> 64) as u64;
                }
            }
            return out;
        }
        // grown[r]: the source row dilated horizontally by r, for r = 0..=rmax.
        let mut grown = vec![0u64; wpr * (rmax + 1)];
        for sy in self.pad.1..self.h - self.pad.1 {
            let src = &self.solid[sy * wpr..(sy + 1) * wpr];
            if src.iter().all(|&v| v == 0) {
                continue;
            }
            grown[..wpr].copy_from_slice(src);
            for r in 1..=rmax {
                let (prev, cur) = grown[(r - 1) * wpr..(r + 1) * wpr].split_at_mut(wpr);
                for i in 0..wpr {
                    cur[i] = prev[i] | shr_at(src, i, r) | shl_at(src, i, r);
                }
            }
            for (ady, &r) in kernel.iter().enumerate() {
                let g = &grown[r * wpr..(r + 1) * wpr];
                for y in [sy - ady, sy + ady] {
                    for (d, &v) in out[y * wpr..(y + 1) * wpr].iter_mut().zip(g) {
                        *d |= v;
                    }
                    if ady == 0 {
                        break;
                    }
                }
            }
        }
        out
    }
}

/// Word `i` of the bitset shifted so that bit x holds bit x + s (s < 64·len).
fn shr_at(bits: &[u64], i: usize, s: usize) -> u64 {
    let (q, r) = (s / 64, s % 64);
    let get = |j: usize| bits.get(j).copied().unwrap_or(0);
    if r == 0 {
        get(i + q)
    } else {
        (get(i + q) >> r) | (get(i + q + 1) << (64 - r))
    }
}

/// Word `i` of the bitset shifted so that bit x holds bit x − s.
fn shl_at(bits: &[u64], i: usize, s: usize) -> u64 {
    let (q, r) = (s / 64, s % 64);
    let get = |j: isize| if j >= 0 { bits.get(j as usize).copied().unwrap_or(0) } else { 0 };
    let i = i as isize - q as isize;
    if r == 0 {
        get(i)
    } else {
        (get(i) << r) | (get(i - 1) >> (64 - r))
    }
}

/// Longest run of set bits among the first `w`: (start, length); the first of equal runs.
/// Jumps from run to run with `trailing_zeros`, so its cost is the number of runs and words.
fn longest_run(row: &[u64], w: usize) -> (usize, usize) {
    if w <= 128 {
        // Two words: walk the runs of one u128.
        let lo = row.first().copied().unwrap_or(0) as u128;
        let hi = if w > 64 { row.get(1).copied().unwrap_or(0) as u128 } else { 0 };
        let mut v = (lo | hi << 64) & (u128::MAX >> (128 - w.max(1)));
        let (mut best, mut base) = ((0, 0), 0usize);
        while v != 0 {
            let z = v.trailing_zeros() as usize;
            v >>= z;
            base += z;
            let n = v.trailing_ones() as usize;
            if n > best.1 {
                best = (base, n);
            }
            v = v.checked_shr(n as u32).unwrap_or(0);
            base += n;
        }
        return best;
    }
    let words = w.div_ceil(64).min(row.len());
    let word = |i: usize| {
        let v = row[i];
        if (i + 1) * 64 > w {
            v & ((1u64 << (w - i * 64)) - 1)
        } else {
            v
        }
    };
    // First position >= x whose bit is `set` (`words * 64` if none).
    let next = |x: usize, set: bool| {
        let mut i = x / 64;
        if i >= words {
            return words * 64;
        }
        let flip = if set { 0 } else { u64::MAX };
        let mut v = (word(i) ^ flip) & (u64::MAX << (x % 64));
        while v == 0 {
            i += 1;
            if i >= words {
                return words * 64;
            }
            v = word(i) ^ flip;
        }
        i * 64 + v.trailing_zeros() as usize
    };
    let mut best = (0, 0);
    let mut x = 0;
    while x < w {
        let start = next(x, true);
        if start >= w {
            break;
        }
        let end = next(start, false).min(w);
        if end - start > best.1 {
            best = (start, end - start);
        }
        x = end;
    }
    best
}

/// How many of a footprint's rows (its longest, then spread-out ones) the per-row length filter
/// checks before the positional test (the filter's value is in the jumps over y it allows; past a
/// few rows it mostly passes).
const LENGTH_FILTER_ROWS: usize = 16;

/// Rows of the vertical erosion behind the band filter (see `Footprint::band`); footprints lower
/// than twice this skip the filter.
const BAND: usize = 8;

/// The atlas: cells *blocked* for a new chart's solid cells (within the padding kernel of a placed
/// chart: the union of the placed charts' dilated footprints), with per-row free-run masks.
/// Testing a solid footprint against the blocked cells is the same as testing its dilation against
/// the placed solid cells, the kernel being symmetric.
struct Grid {
    g: usize,
    wpr: usize,
    blocked: Vec<u64>,
    /// `runs[(y * levels + k) * wpr ..]`: bit x set iff cells x .. x+2^k−1 are free and inside.
    runs: Vec<u64>,
    levels: usize,
    /// Longest free run per row.
    max_run: Vec<usize>,
    /// Where that run starts (cells outside it changing cannot shorten it).
    max_start: Vec<usize>,
}

impl Grid {
    /// An empty grid of `g` × `g` cells whose free-run masks go up to runs of `longest` cells
    /// (longer run tests are composed of several, see `run_word`).
    fn new(g: usize, longest: usize) -> Grid {
        let wpr = g.div_ceil(64) + 1;
        let levels = (usize::BITS - longest.clamp(1, g).leading_zeros()) as usize;
        let mut grid = Grid {
            g,
            wpr,
            blocked: vec![0; wpr * g],
            runs: vec![0; wpr * g * levels],
            levels,
            max_run: vec![g; g],
            max_start: vec![0; g],
        };
        grid.reset();
        grid
    }

    /// Empties the grid (keeping its allocation: a fresh one per packing cost page faults).
    fn reset(&mut self) {
        self.blocked.fill(0);
        self.max_run.fill(self.g);
        self.max_start.fill(0);
        self.refresh_row(0, 0, self.g - 1);
        let stride = self.levels * self.wpr;
        for y in 1..self.g {
            self.runs.copy_within(0..stride, y * stride);
        }
    }

    /// Recomputes row y's free-run masks after cells `x0..=x1` changed (runs starting left of x0
    /// can reach into them: level k is redone from x0 − 2^k + 1), and its longest free run.
    fn refresh_row(&mut self, y: usize, x0: usize, x1: usize) {
        let wpr = self.wpr;
        let base = y * self.levels * wpr;
        let last = (x1 / 64).min(wpr - 1);
        // Level 0: free cells inside the grid.
        for i in x0 / 64..=last {
            let inside = if (i + 1) * 64 <= self.g {
                u64::MAX
            } else if i * 64 >= self.g {
                0
            } else {
                (1u64 << (self.g - i * 64)) - 1
            };
            self.runs[base + i] = !self.blocked[y * wpr + i] & inside;
        }
        for k in 1..self.levels {
            let s = 1usize << (k - 1);
            let first = x0.saturating_sub((1 << k) - 1) / 64;
            let (prev, cur) = self.runs[base + (k - 1) * wpr..base + (k + 1) * wpr].split_at_mut(wpr);
            let mut any = 0;
            for i in first..=last {
                cur[i] = if prev[i] == 0 { 0 } else { prev[i] & shr_at(prev, i, s) };
                any |= cur[i];
            }
            if any == 0 && cur.iter().all(|&v| v == 0) {
                // Every higher level of this row is empty too.
                self.runs[base + (k + 1) * wpr..base + self.levels * wpr].fill(0);
                break;
            }
        }
        // Cells only ever get blocked, so runs only shrink: the longest one stays the longest
        // unless the change touched it.
        let (start, len) = (self.max_start[y], self.max_run[y]);
        if len > 0 && x0 < start + len && x1 >= start {
            let level0 = &self.runs[base..base + wpr];
            (self.max_start[y], self.max_run[y]) = longest_run(level0, self.g);
        }
    }

    /// Word `i` of the positions x (of the footprint frame at row y) where the run of `t` is free.
    #[inline]
    fn run_word(&self, y: usize, t: &RowTest, i: usize) -> u64 {
        if t.k >= self.levels {
            return self.long_run_word(y, t, i);
        }
        let base = ((y + t.row) * self.levels + t.k) * self.wpr;
        let lvl = &self.runs[base..base + self.wpr];
        let a = shr_at(lvl, i, t.off);
        if t.rest == 0 {
            a
        } else {
            a & shr_at(lvl, i, t.off + t.rest)
        }
    }

    /// `run_word` for a run longer than the top level: top-level masks every 2^top cells.
    #[cold]
    fn long_run_word(&self, y: usize, t: &RowTest, i: usize) -> u64 {
        let top = self.levels - 1;
        let base = ((y + t.row) * self.levels + top) * self.wpr;
        let lvl = &self.runs[base..base + self.wpr];
        let last = t.off + t.len - (1 << top);
        let mut m = u64::MAX;
        let mut o = t.off;
        loop {
            m &= shr_at(lvl, i, o.min(last));
            if o >= last {
                return m;
            }
            o += 1 << top;
        }
    }

    fn fits(&self, fp: &Footprint, x: usize, y: usize) -> bool {
        let (q, r) = (x / 64, x % 64);
        for t in &fp.rows {
            let a = &self.blocked[(y + t.row) * self.wpr..(y + t.row + 1) * self.wpr];
            let f = &fp.solid[t.row * fp.wpr..(t.row + 1) * fp.wpr];
            for (i, &fw) in f.iter().enumerate() {
                if fw == 0 {
                    continue;
                }
                let j = q + i;
                let lo = if j < self.wpr { a[j] & (fw << r) } else { fw << r };
                let hi = if r > 0 && j + 1 < self.wpr { a[j + 1] & (fw >> (64 - r)) } else { 0 };
                if lo != 0 || hi != 0 {
                    return false;
                }
            }
        }
        true
    }

    /// Blocks the cells of a dilated footprint placed with its frame at (x, y).
    fn place(&mut self, fp: &Footprint, dilated: &[u64], x: usize, y: usize) {
        let (q, r) = (x / 64, x % 64);
        for row in 0..fp.h {
            let f = &dilated[row * fp.wpr..(row + 1) * fp.wpr];
            if f.iter().all(|&v| v == 0) {
                continue;
            }
            let a = &mut self.blocked[(y + row) * self.wpr..(y + row + 1) * self.wpr];
            for (i, &fw) in f.iter().enumerate() {
                let j = q + i;
                if j < a.len() {
                    a[j] |= fw << r;
                }
                if r > 0 && j + 1 < a.len() {
                    a[j + 1] |= fw >> (64 - r);
                }
            }
            self.refresh_row(y + row, x, x + fp.w - 1);
        }
    }

    /// First fit (lowest y, then lowest x) of the footprint's frame with `y + fp.h <= y_limit`.
    ///
    /// Per row y: a length filter (each of a few solid rows needs a free run as long in its atlas
    /// row; a failure at atlas row Y rules out every y' that puts a longer row on Y, so y jumps),
    /// the band filter (the 8-row erosion blocked at y rules out y .. y + 8), then per word of 64
    /// positions the AND of the rows' free-run masks (stopping at the first row that empties it),
    /// then the exact test at the surviving positions, lowest first.
    fn search(&self, fp: &Footprint, y_limit: usize) -> Option<(usize, usize)> {
        if fp.w > self.g || fp.h > self.g || y_limit < fp.h {
            return None;
        }
        let max_x = self.g - fp.w;
        let last_word = max_x / 64;
        let last_mask = u64::MAX >> (63 - max_x % 64);
        let last_y = (self.g - fp.h).min(y_limit - fp.h);
        let mut y = 0;
        let mut band_end = 0;
        let mut band_mask = vec![u64::MAX; last_word + 1];
        let band_rows = BAND;
        'y: while y <= last_y {
            for &ti in fp.filter_rows.iter().take(LENGTH_FILTER_ROWS) {
                let t = &fp.rows[ti];
                let m = self.max_run[y + t.row];
                if m < t.len {
                    let mut r2 = t.row;
                    y = loop {
                        if r2 == 0 {
                            break y + t.row + 1;
                        }
                        r2 -= 1;
                        if fp.run_len[r2] <= m {
                            break y + t.row - r2;
                        }
                    };
                    continue 'y;
                }
            }
            if !fp.band.is_empty() && y >= band_end {
                let mut any = 0;
                for (i, bm) in band_mask.iter_mut().enumerate() {
                    let mut c = if i == last_word { last_mask } else { u64::MAX };
                    for t in &fp.band {
                        c &= self.run_word(y, t, i);
                        if c == 0 {
                            break;
                        }
                    }
                    *bm = c;
                    any |= c;
                }
                if any == 0 {
                    y += band_rows;
                    continue 'y;
                }
                band_end = y + band_rows;
            }
            for i in 0..=last_word {
                let mut c = band_mask[i] & if i == last_word { last_mask } else { u64::MAX };
                if c == 0 {
                    continue;
                }
                for t in &fp.rows {
                    c &= self.run_word(y, t, i);
                    if c == 0 {
                        break;
                    }
                }
                while c != 0 {
                    let x = i * 64 + c.trailing_zeros() as usize;
                    c &= c - 1;
                    if self.fits(fp, x, y) {
                        return Some((x, y));
                    }
                }
            }
            y += 1;
        }
        None
    }
}

/// Packing parameters in cells.
pub struct PackParams {
    /// Atlas side in texels.
    pub resolution: u32,
    /// Minimum distance between charts and to the border, in texels.
    pub padding: u32,
    /// Cell size in texels (1, or 4 for block alignment).
    pub cell: u32,
}

/// Horizontal kernel radius per |dy| (see module docs).
fn kernel(padding: u32, cell: u32) -> Vec<usize> {
    let (p, c) = (padding as f64, cell as f64);
    let blocked = |dx: usize, dy: usize| {
        let gx = (dx as f64 - 1.0).max(0.0);
        let gy = (dy as f64 - 1.0).max(0.0);
        c * c * (gx * gx + gy * gy) < p * p
    };
    let mut k = Vec::new();
    let mut dy = 0;
    while blocked(0, dy) {
        let mut r = 0;
        while blocked(r + 1, dy) {
            r += 1;
        }
        k.push(r);
        dy += 1;
    }
    if k.is_empty() {
        k.push(0);
    }
    k
}

/// The longer side of a chart's bounding box, in mesh units (0 for an empty chart).
fn chart_extent(chart: &PackChart) -> f64 {
    let mut min = DVec2::splat(f64::INFINITY);
    let mut max = DVec2::splat(f64::NEG_INFINITY);
    for p in chart.triangles.iter().flatten() {
        min = min.min(*p);
        max = max.max(*p);
    }
    if min.x > max.x {
        0.0
    } else {
        (max - min).max_element()
    }
}

/// Packs every chart at `scale` texels per unit; None if some chart does not fit.
pub fn pack_at(charts: &[PackChart], scale: f64, params: &PackParams) -> Option<Vec<Placement>> {
    pack_with(&mut None, charts, scale, params)
}

/// [`pack_at`] on a grid kept across calls (allocated by the first).
fn pack_with(
    grid: &mut Option<Grid>,
    charts: &[PackChart],
    scale: f64,
    params: &PackParams,
) -> Option<Vec<Placement>> {
    let cell = params.cell as usize;
    let g = (params.resolution / params.cell) as usize;
    let kern = kernel(params.padding, params.cell);
    // A chart longer than the atlas side cannot fit at any rotation. Refusing it here also keeps
    // footprint sizes (and their allocations) bounded when the scale is huge.
    let side = params.resolution as f64;
    if charts.iter().any(|c| {
        let e = chart_extent(c) * scale;
        !e.is_finite() || e > side
    }) {
        return None;
    }
    // Orientation 0 of every chart (in parallel: each is independent), with its dilation, whose
    // area orders the charts; the other orientations are rasterized when their chart's turn comes
    // (a failing packing never builds them for the charts after the one that does not fit).
    let first: Vec<(Footprint, Vec<u64>, usize)> = charts
        .par_iter()
        .map(|c| {
            let fp = Footprint::new(c, scale, 0, cell, &kern);
            let dilated = fp.dilated(&kern);
            let area = dilated.iter().map(|v| v.count_ones() as usize).sum();
            (fp, dilated, area)
        })
        .collect();
    let mut order: Vec<usize> = (0..charts.len()).collect();
    order.sort_by_key(|&i| (std::cmp::Reverse(first[i].2), i));
    // No solid row is longer than a chart's extent in cells (+2 for the conservative cover): the
    // grid's free-run masks need go no further.
    let longest =
        charts.iter().map(|c| (chart_extent(c) * scale / cell as f64 + 0.01) as usize + 2).max().unwrap_or(1);
    let levels = (usize::BITS - longest.clamp(1, g).leading_zeros()) as usize;
    let grid = match grid {
        Some(grid) if grid.g == g && grid.levels == levels => {
            grid.reset();
            grid
        }
        _ => grid.insert(Grid::new(g, longest)),
    };
    let mut placements =
        vec![Placement { quarter_turns: 0, min: DVec2::ZERO, offset: DVec2::ZERO }; charts.len()];
    for &i in &order {
        let turn = |k: u8| Footprint::new(&charts[i], scale, k, cell, &kern);
        let (t1, t2, t3) = (turn(1), turn(2), turn(3));
        let fps = [&first[i].0, &t1, &t2, &t3];
        let mut best: Option<(usize, usize, usize, u8)> = None; // (far edge, x, y, k)
        for (k, fp) in fps.iter().enumerate() {
            let limit = best.map_or(g, |b| b.0);
            if let Some((x, y)) = grid.search(fp, limit) {
                let far = y + fp.h;
                if best.is_none_or(|b| (far, x) < (b.0, b.1)) {
                    best = Some((far, x, y, k as u8));
                }
            }
        }
        let (_, x, y, k) = best?;
        let fp = fps[k as usize];
        if k == 0 {
            grid.place(fp, &first[i].1, x, y);
        } else {
            grid.place(fp, &fp.dilated(&kern), x, y);
        }
        placements[i] = Placement {
            quarter_turns: k,
            min: fp.min,
            offset: DVec2::new(((x + fp.pad.0) * cell) as f64, ((y + fp.pad.1) * cell) as f64),
        };
    }
    Some(placements)
}

/// Largest density (texels per unit, within 0.5 %) at which every chart fits, and its packing;
/// None when not even a density 10⁻⁶ of the area bound fits (more charts than the grid can hold).
pub fn pack_search(
    charts: &[PackChart],
    total_area: f64,
    params: &PackParams,
) -> Option<(f64, Vec<Placement>)> {
    let r = params.resolution as f64;
    let mut upper = r / total_area.max(1e-300).sqrt();
    // Zero-area charts (degenerate faces mapped to segments) make the area bound useless (1e150
    // for a zero-area soup, overflowing the footprint size); no chart can be longer than the atlas
    // side, which bounds the density too.
    let longest = charts.iter().map(chart_extent).fold(0.0, f64::max);
    if longest > 0.0 && total_area <= 1e-12 * longest * longest {
        upper = upper.min(r / longest);
    }
    let mut grid = None;
    let mut guess = upper * 0.8;
    let mut lo: Option<(f64, Vec<Placement>)> = None;
    let mut hi: Option<f64> = None;
    // Bracket.
    for _ in 0..60 {
        match pack_with(&mut grid, charts, guess, params) {
            Some(p) => {
                lo = Some((guess, p));
                if hi.is_some() {
                    break;
                }
                guess *= 1.1;
                if guess >= upper {
                    hi = Some(upper);
                    break;
                }
            }
            None => {
                hi = Some(guess);
                if lo.is_some() {
                    break;
                }
                guess *= 0.8;
            }
        }
    }
    let (mut lo_s, mut lo_p) = lo?;
    let mut hi_s = hi.unwrap_or(upper);
    // Trisection: keep the upper inner point if it fits, else the lower one. With more than one
    // thread both are packed side by side (the lower one is wasted when the upper fits, but a round
    // then costs one packing of wall time instead of two); on one thread the lower point is packed
    // only when the upper does not fit.
    // Either way the same probes decide, so the result does not depend on the thread count.
    let mut grid_b = None;
    while hi_s / lo_s > 1.005 {
        let step = (hi_s / lo_s).powf(1.0 / 3.0);
        let (m1, m2) = (lo_s * step, lo_s * step * step);
        let (r2, r1) = if rayon::current_num_threads() > 1 {
            let (a, b) = rayon::join(
                || pack_with(&mut grid, charts, m2, params),
                || pack_with(&mut grid_b, charts, m1, params),
            );
            (a, Some(b))
        } else {
            (pack_with(&mut grid, charts, m2, params), None)
        };
        if let Some(p) = r2 {
            lo_s = m2;
            lo_p = p;
        } else if let Some(p) = r1.unwrap_or_else(|| pack_with(&mut grid, charts, m1, params)) {
            lo_s = m1;
            lo_p = p;
            hi_s = m2;
        } else {
            hi_s = m1;
        }
    }
    Some((lo_s, lo_p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernel_matches_padding() {
        assert_eq!(kernel(0, 1), vec![0]);
        assert_eq!(kernel(1, 1), vec![1, 1]);
        assert_eq!(kernel(4, 1), vec![4, 4, 4, 4, 3]);
        assert_eq!(kernel(4, 4), vec![1, 1]);
    }

    #[test]
    fn longest_run_spans_words() {
        let row = [0xFFFF_0000_0000_0000u64, 0x0000_0000_0000_00FFu64, 0];
        assert_eq!(longest_run(&row, 192), (48, 24));
        assert_eq!(longest_run(&[u64::MAX, u64::MAX], 100), (0, 100));
        assert_eq!(longest_run(&[0b1011], 64), (0, 2));
    }

    #[test]
    fn rotation_is_proper() {
        for k in 0..4 {
            let (a, b, c) = (rotate(DVec2::ZERO, k), rotate(DVec2::X, k), rotate(DVec2::Y, k));
            assert!((b - a).perp_dot(c - a) > 0.0, "quarter turn {k} mirrors");
        }
    }

    #[test]
    fn squares_pack_without_touching() {
        let sq = PackChart {
            triangles: vec![[DVec2::ZERO, DVec2::X, DVec2::ONE], [DVec2::ZERO, DVec2::ONE, DVec2::Y]],
        };
        let charts: Vec<PackChart> = (0..4).map(|_| PackChart { triangles: sq.triangles.clone() }).collect();
        let params = PackParams { resolution: 64, padding: 2, cell: 1 };
        let p = pack_at(&charts, 10.0, &params).expect("four 10-texel squares fit in 64²");
        for i in 0..4 {
            let o = p[i].offset;
            assert!(o.x >= 2.0 && o.y >= 2.0 && o.x + 10.0 <= 62.0 && o.y + 10.0 <= 62.0, "{o:?}");
            for j in 0..i {
                let q = p[j].offset;
                let gap = ((o.x - q.x).abs() - 10.0).max((o.y - q.y).abs() - 10.0);
                assert!(gap >= 2.0, "charts {i} and {j} are {gap} texels apart");
            }
        }
    }

    /// xorshift64*: a deterministic stream for the random-chart tests.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Random charts: fans of 3–9 triangles around a centre (star-shaped, often concave), thin
    /// slivers and the odd degenerate segment, 0.5–6 units across.
    fn random_charts(rng: &mut Rng, n: usize) -> Vec<PackChart> {
        (0..n)
            .map(|_| {
                let size = 0.5 + 5.5 * rng.next() * rng.next();
                let kind = rng.next();
                let triangles = if kind < 0.1 {
                    let a = DVec2::new(rng.next(), rng.next()) * size;
                    vec![[a, a + DVec2::new(size, 0.3 * size), a + DVec2::new(size, 0.3 * size)]]
                } else if kind < 0.25 {
                    let t = 0.02 + 0.1 * rng.next();
                    vec![[DVec2::ZERO, DVec2::new(size, t * size), DVec2::new(0.3 * size, 0.05)]]
                } else {
                    let m = 3 + (rng.next() * 7.0) as usize;
                    let pts: Vec<DVec2> = (0..m)
                        .map(|j| {
                            let a = std::f64::consts::TAU * (j as f64 + 0.8 * rng.next()) / m as f64;
                            DVec2::new(a.cos(), a.sin()) * size * (0.2 + 0.8 * rng.next())
                        })
                        .collect();
                    (0..m).map(|j| [DVec2::ZERO, pts[j], pts[(j + 1) % m]]).collect()
                };
                PackChart { triangles }
            })
            .collect()
    }

    /// The packer's rule, by brute force on plain boolean grids: charts by decreasing dilated
    /// area, each at the lowest far edge then leftmost x over its four turns, where "fits" is
    /// checked cell by cell (dilated footprint inside the grid and off every placed solid cell).
    fn pack_reference(
        charts: &[PackChart],
        scale: f64,
        params: &PackParams,
    ) -> Option<Vec<(u8, usize, usize)>> {
        let cell = params.cell as usize;
        let g = (params.resolution / params.cell) as usize;
        let kern = kernel(params.padding, params.cell);
        let bits = |fp: &Footprint, map: &[u64]| -> Vec<(usize, usize)> {
            let mut v = Vec::new();
            for y in 0..fp.h {
                for x in 0..fp.w {
                    if map[y * fp.wpr + x / 64] >> (x % 64) & 1 == 1 {
                        v.push((x, y));
                    }
                }
            }
            v
        };
        type Cells = Vec<(usize, usize)>;
        let fps: Vec<Vec<(Footprint, Cells, Cells)>> = charts
            .iter()
            .map(|c| {
                (0..4u8)
                    .map(|k| {
                        let fp = Footprint::new(c, scale, k, cell, &kern);
                        let (s, d) = (bits(&fp, &fp.solid), bits(&fp, &fp.dilated(&kern)));
                        (fp, s, d)
                    })
                    .collect()
            })
            .collect();
        let mut order: Vec<usize> = (0..charts.len()).collect();
        order.sort_by_key(|&i| (std::cmp::Reverse(fps[i][0].2.len()), i));
        let mut occ = vec![false; g * g];
        let mut out = vec![(0, 0, 0); charts.len()];
        for &i in &order {
            let mut best: Option<(usize, usize, usize, u8)> = None;
            for k in 0..4u8 {
                let (fp, _, dil) = &fps[i][k as usize];
                if fp.w > g || fp.h > g {
                    continue;
                }
                'pos: for y in 0..=g - fp.h {
                    for x in 0..=g - fp.w {
                        if dil.iter().all(|&(dx, dy)| !occ[(y + dy) * g + x + dx]) {
                            let far = y + fp.h;
                            if best.is_none_or(|b| (far, x) < (b.0, b.1)) {
                                best = Some((far, x, y, k));
                            }
                            break 'pos;
                        }
                    }
                }
            }
            let (_, x, y, k) = best?;
            for &(sx, sy) in &fps[i][k as usize].1 {
                occ[(y + sy) * g + x + sx] = true;
            }
            out[i] = (k, x, y);
        }
        Some(out)
    }

    #[test]
    fn run_masks_longer_than_the_top_level_are_composed() {
        // A grid with masks up to runs of 8 answers tests of longer runs like a full one.
        let g = 200;
        let (mut short, mut full) = (Grid::new(g, 8), Grid::new(g, g));
        let mut rng = Rng(7);
        for grid in [&mut short, &mut full] {
            let mut r = Rng(11);
            for y in 0..4 {
                for _ in 0..6 {
                    let x = (r.next() * g as f64) as usize;
                    grid.blocked[y * grid.wpr + x / 64] |= 1 << (x % 64);
                }
                grid.refresh_row(y, 0, g - 1);
            }
        }
        let mut nonzero = 0;
        for _ in 0..200 {
            let len = 1 + (rng.next() * 60.0) as usize;
            let off = (rng.next() * 20.0) as usize;
            let t = RowTest::new((rng.next() * 4.0) as usize, (off, len));
            for i in 0..(g - off - len) / 64 + 1 {
                let (a, b) = (short.run_word(0, &t, i), full.run_word(0, &t, i));
                assert_eq!(a, b, "run {off}+{len} word {i}");
                nonzero += (a != 0) as usize;
            }
        }
        assert!(nonzero > 20, "the rows were too full to test anything ({nonzero})");
        assert!(short.levels < full.levels);
    }

    #[test]
    fn fast_search_places_where_brute_force_does() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let mut placed = 0;
        for round in 0..24 {
            let charts = random_charts(&mut rng, 6 + round % 5 * 6);
            let params = PackParams {
                resolution: [128, 192, 256][round % 3],
                padding: [0, 1, 2, 4][round % 4],
                cell: if round % 6 == 5 { 4 } else { 1 },
            };
            for scale in [4.0, 7.0, 11.0] {
                let fast = pack_at(&charts, scale, &params);
                let slow = pack_reference(&charts, scale, &params);
                assert_eq!(fast.is_some(), slow.is_some(), "round {round} scale {scale}: fit differs");
                let (Some(fast), Some(slow)) = (fast, slow) else { continue };
                for (i, (f, s)) in fast.iter().zip(&slow).enumerate() {
                    let fp = Footprint::new(
                        &charts[i],
                        scale,
                        f.quarter_turns,
                        params.cell as usize,
                        &kernel(params.padding, params.cell),
                    );
                    let (x, y) = (
                        f.offset.x as usize / params.cell as usize - fp.pad.0,
                        f.offset.y as usize / params.cell as usize - fp.pad.1,
                    );
                    assert_eq!((f.quarter_turns, x, y), *s, "round {round} scale {scale} chart {i}");
                }
                placed += fast.len();
            }
        }
        assert!(placed > 300, "too few packings succeeded to mean anything ({placed} charts)");
    }
}
