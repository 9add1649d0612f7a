//! The padding an atlas really has: the smallest gap, in texels, between two different charts
//! and between a chart and the atlas border, measured on the f32 UVs at the atlas resolution.
//!
//! Each UV triangle is rasterized *conservatively* into a chart-id bitmap of `resolution²`
//! texels: a texel belongs to a chart when one of the chart's triangles reaches into the texel's
//! square `(x, x+1) × (y, y+1)` (texel units, glTF orientation, y down) by more than
//! [`TOLERANCE`] (separating-axis test). A triangle that only touches a texel line does not
//! cover the texel beyond it, so a chart packed exactly `P` texels from another (or from the
//! border) measures `P`, not `P − 1`; the tolerance absorbs the f32 rounding of the UVs.
//! Zero-area UV triangles (`2|A| ≤ 1e-12 × longest edge²`, as in [`crate::stats`]) cover no
//! texel in any baker and are left out.
//!
//! The gap between two texels at offset `(dx, dy)` is the Euclidean distance between their
//! squares, `√(max(|dx| − 1, 0)² + max(|dy| − 1, 0)²)`: the number of free texels between them
//! along an axis, 0 when they touch (diagonally too) or are the same texel (two charts sharing a
//! texel give 0). The gap of a texel to the border is the number of texels between it and the edge
//! (`x`, `R − 1 − x`, `y`, `R − 1 − y`).
//!
//! Relations: every point of a triangle lies in the closure of a covered texel (up to the
//! tolerance), so the true Euclidean distance `d` between two charts satisfies
//! `gap − 2·TOLERANCE ≤ d < gap + 2√2`. The packer ([`crate::pack`]) covers at least the same
//! texels (it widens by 1e-3 texels) and forbids exactly the offsets whose gap is below the
//! padding, and keeps every chart's cells ≥ `padding` cells from the border, so an atlas packed
//! with padding P measures ≥ P (with block alignment the 4×4-cell footprints only grow, so also
//! ≥ P), and bottom-left first fit usually makes it exactly P.
//!
//! Cost: O(Σ bounding-box texels of the triangles) for the bitmap, then for each chart texel on
//! a chart's boundary a search of 16×16-texel buckets in rings, stopped as soon as a ring cannot
//! beat the best gap found (usually a few buckets, as packed charts lie about `padding` apart).

use crate::Atlas;

/// How far (texels) a triangle must reach into a texel to cover it.
pub const TOLERANCE: f64 = 1e-3;
/// Texels of one bucket side of the boundary-texel grid.
const BUCKET: usize = 16;
/// Chart id of an empty texel.
const EMPTY: u32 = u32::MAX;

/// What [`measure`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Padding {
    /// Smallest gap in texels between two different charts or a chart and the border
    /// (`min(between_charts, to_border)`).
    pub min_texels: f64,
    /// Smallest gap between two different charts (`None` with fewer than two non-empty charts).
    pub between_charts: Option<f64>,
    /// The two charts (lower index first) at that gap.
    pub closest_charts: Option<(u32, u32)>,
    /// Smallest gap between a chart and the atlas border (`None` for an empty atlas).
    pub to_border: Option<f64>,
}

/// Whether triangle `t` (texel units, positive area) reaches into texel `(x, y)` by more than
/// [`TOLERANCE`].
fn touches(t: &[[f64; 2]; 3], x: f64, y: f64) -> bool {
    let (lo, hi) = ([x + TOLERANCE, y + TOLERANCE], [x + 1.0 - TOLERANCE, y + 1.0 - TOLERANCE]);
    for axis in 0..2 {
        let min = t.iter().map(|p| p[axis]).fold(f64::INFINITY, f64::min);
        let max = t.iter().map(|p| p[axis]).fold(f64::NEG_INFINITY, f64::max);
        if max <= lo[axis] || min >= hi[axis] {
            return false;
        }
    }
    for k in 0..3 {
        let (a, b) = (t[k], t[(k + 1) % 3]);
        let n = [a[1] - b[1], b[0] - a[0]];
        let proj = |p: [f64; 2]| p[0] * n[0] + p[1] * n[1];
        let tri = t.iter().map(|&p| proj(p));
        let (tmin, tmax) = tri.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
        let corners = [[lo[0], lo[1]], [hi[0], lo[1]], [lo[0], hi[1]], [hi[0], hi[1]]].map(proj);
        let bmin = corners.iter().copied().fold(f64::INFINITY, f64::min);
        let bmax = corners.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if tmax <= bmin || tmin >= bmax {
            return false;
        }
    }
    true
}

/// Zero UV area, by the criterion of [`crate::stats`].
fn zero_area(t: &[[f64; 2]; 3]) -> bool {
    let d = |a: [f64; 2], b: [f64; 2]| (b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2);
    let longest = d(t[0], t[1]).max(d(t[1], t[2])).max(d(t[2], t[0]));
    let a2 = (t[1][0] - t[0][0]) * (t[2][1] - t[0][1]) - (t[2][0] - t[0][0]) * (t[1][1] - t[0][1]);
    a2.abs() <= 1e-12 * longest
}

/// The gap in texels between texel squares at offset `(dx, dy)`.
fn gap(dx: usize, dy: usize) -> f64 {
    let a = dx.saturating_sub(1) as f64;
    let b = dy.saturating_sub(1) as f64;
    (a * a + b * b).sqrt()
}

/// Rasterizes `triangles` (UVs in the glTF convention, one chart id each) into a chart-id bitmap
/// of `resolution²` texels; returns it and the smallest gap already implied by a texel that two
/// charts share (0) if any, with the pair.
fn chart_bitmap(
    triangles: impl Iterator<Item = ([[f32; 2]; 3], u32)>,
    resolution: u32,
) -> (Vec<u32>, Option<(u32, u32)>) {
    let n = resolution as usize;
    let r = resolution as f64;
    let mut ids = vec![EMPTY; n * n];
    let mut shared: Option<(u32, u32)> = None;
    for (uv, chart) in triangles {
        let t = uv.map(|p| [p[0] as f64 * r, p[1] as f64 * r]);
        if t.iter().flatten().any(|v| !v.is_finite()) || zero_area(&t) {
            continue;
        }
        let range = |axis: usize| {
            let min = t.iter().map(|p| p[axis]).fold(f64::INFINITY, f64::min);
            let max = t.iter().map(|p| p[axis]).fold(f64::NEG_INFINITY, f64::max);
            (min.floor().clamp(0.0, r - 1.0) as usize, max.floor().clamp(0.0, r - 1.0) as usize)
        };
        let ((x0, x1), (y0, y1)) = (range(0), range(1));
        for y in y0..=y1 {
            for x in x0..=x1 {
                if !touches(&t, x as f64, y as f64) {
                    continue;
                }
                let cell = &mut ids[y * n + x];
                if *cell == EMPTY {
                    *cell = chart;
                } else if *cell != chart && shared.is_none() {
                    shared = Some((chart.min(*cell), chart.max(*cell)));
                }
            }
        }
    }
    (ids, shared)
}

/// Measures the padding of a chart-id bitmap (`EMPTY` = no chart), `n × n` texels.
fn measure_bitmap(ids: &[u32], n: usize, shared: Option<(u32, u32)>) -> Padding {
    let at = |x: usize, y: usize| ids[y * n + x];
    // Boundary texels (a 4-neighbour that is not the same chart, or the atlas edge), in buckets.
    let nb = n.div_ceil(BUCKET);
    let mut buckets: Vec<Vec<(u32, u32, u32)>> = vec![Vec::new(); nb * nb];
    let mut to_border: Option<usize> = None;
    for y in 0..n {
        for x in 0..n {
            let c = at(x, y);
            if c == EMPTY {
                continue;
            }
            let border = x.min(n - 1 - x).min(y).min(n - 1 - y);
            to_border = Some(to_border.map_or(border, |b| b.min(border)));
            let inner = x > 0
                && y > 0
                && x + 1 < n
                && y + 1 < n
                && at(x - 1, y) == c
                && at(x + 1, y) == c
                && at(x, y - 1) == c
                && at(x, y + 1) == c;
            if !inner {
                buckets[(y / BUCKET) * nb + x / BUCKET].push((x as u32, y as u32, c));
            }
        }
    }
    let mut best: Option<(f64, (u32, u32))> = shared.map(|p| (0.0, p));
    for by in 0..nb {
        for bx in 0..nb {
            for &(x, y, c) in &buckets[by * nb + bx] {
                if best.is_some_and(|b| b.0 == 0.0) {
                    break;
                }
                // Rings of buckets around (bx, by): a texel of a bucket in ring k ≥ 1 is at
                // least (k − 1)·BUCKET + 1 texels away along one axis, a gap ≥ (k − 1)·BUCKET.
                for k in 0..nb {
                    if let Some((g, _)) = best {
                        if k >= 1 && ((k - 1) * BUCKET) as f64 >= g {
                            break;
                        }
                    }
                    let (lo_x, hi_x) = (bx.saturating_sub(k), (bx + k).min(nb - 1));
                    let (lo_y, hi_y) = (by.saturating_sub(k), (by + k).min(nb - 1));
                    for qy in lo_y..=hi_y {
                        for qx in lo_x..=hi_x {
                            if qx.abs_diff(bx) != k && qy.abs_diff(by) != k {
                                continue; // inside the ring: done in an earlier round
                            }
                            for &(ox, oy, oc) in &buckets[qy * nb + qx] {
                                if oc == c {
                                    continue;
                                }
                                let g = gap(x.abs_diff(ox) as usize, y.abs_diff(oy) as usize);
                                if best.is_none_or(|b| g < b.0) {
                                    best = Some((g, (c.min(oc), c.max(oc))));
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    let to_border = to_border.map(|b| b as f64);
    let between = best.map(|b| b.0);
    let min_texels = match (between, to_border) {
        (Some(a), Some(b)) => a.min(b),
        (a, b) => a.or(b).unwrap_or(0.0),
    };
    Padding { min_texels, between_charts: between, closest_charts: best.map(|b| b.1), to_border }
}

/// Measures the padding of `atlas` at its resolution (see the module documentation).
pub fn measure(atlas: &Atlas) -> Padding {
    let tris = atlas.indices.iter().map(|f| {
        let v = f.map(|i| atlas.vertices[i as usize]);
        (v.map(|x| x.uv), v[0].chart)
    });
    let (ids, shared) = chart_bitmap(tris, atlas.resolution);
    measure_bitmap(&ids, atlas.resolution as usize, shared)
}

/// Measures the padding of a UV layout given as triangles (glTF-convention UVs in [0, 1]) with
/// a chart id each, on a `resolution²` texel grid: [`measure`] without an [`Atlas`].
pub fn measure_layout(triangles: &[([[f32; 2]; 3], u32)], resolution: u32) -> Padding {
    let (ids, shared) = chart_bitmap(triangles.iter().copied(), resolution);
    measure_bitmap(&ids, resolution as usize, shared)
}

/// Measures the padding of an existing UV layout (glTF-convention UVs per vertex) on a
/// `resolution²` grid, its charts being the islands of triangles connected through shared
/// vertices (a mesh file splits vertices along UV seams, so these are its UV islands).
pub fn measure_uvs(uvs: &[[f32; 2]], indices: &[[u32; 3]], resolution: u32) -> Padding {
    // Union-find over vertices, with path halving.
    let mut parent: Vec<u32> = (0..uvs.len() as u32).collect();
    fn root(parent: &mut [u32], mut v: u32) -> u32 {
        while parent[v as usize] != v {
            parent[v as usize] = parent[parent[v as usize] as usize];
            v = parent[v as usize];
        }
        v
    }
    let valid = |t: &[u32; 3]| t.iter().all(|&v| (v as usize) < uvs.len());
    for t in indices.iter().filter(|t| valid(t)) {
        let a = root(&mut parent, t[0]);
        for &v in &t[1..] {
            let b = root(&mut parent, v);
            parent[b as usize] = a;
        }
    }
    let layout: Vec<([[f32; 2]; 3], u32)> = indices
        .iter()
        .filter(|t| valid(t))
        .map(|t| (t.map(|v| uvs[v as usize]), root(&mut parent, t[0])))
        .collect();
    measure_layout(&layout, resolution)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles forming the texel rectangle `[x0, x1] × [y0, y1]` (texel units) of `chart`.
    fn rect(x0: f32, y0: f32, x1: f32, y1: f32, r: f32, chart: u32) -> [([[f32; 2]; 3], u32); 2] {
        let p = |x: f32, y: f32| [x / r, y / r];
        [([p(x0, y0), p(x1, y0), p(x1, y1)], chart), ([p(x0, y0), p(x1, y1), p(x0, y1)], chart)]
    }

    #[test]
    fn touching_charts_measure_zero() {
        // Sharing the edge x = 20: chart 0 covers texel 19, chart 1 texel 20.
        let mut layout = rect(8.2, 8.2, 20.0, 30.5, 64.0, 0).to_vec();
        layout.extend(rect(20.0, 10.0, 40.0, 20.0, 64.0, 1));
        assert_eq!(measure_layout(&layout, 64).between_charts, Some(0.0));
        // Overlapping by half a texel: they share texels.
        let mut layout = rect(8.2, 8.2, 20.5, 30.5, 64.0, 0).to_vec();
        layout.extend(rect(20.0, 10.0, 40.0, 20.0, 64.0, 1));
        let p = measure_layout(&layout, 64);
        assert_eq!(p.between_charts, Some(0.0));
        assert_eq!(p.closest_charts, Some((0, 1)));
        assert_eq!(p.min_texels, 0.0);
    }

    #[test]
    fn known_gaps_between_charts_and_to_the_border() {
        // Chart 0 covers texels 4..=9 in x (its edges at 4.5 and 9.5), chart 1 starts at texel
        // 15 (edge at 15.5): texels 10..=14 are free, a gap of 5.
        let mut layout = rect(4.5, 6.5, 9.5, 20.5, 64.0, 0).to_vec();
        layout.extend(rect(15.5, 6.5, 30.5, 20.5, 64.0, 1));
        let p = measure_layout(&layout, 64);
        assert_eq!(p.between_charts, Some(5.0));
        assert_eq!(p.to_border, Some(4.0), "texel 4 has 4 texels to its left");
        assert_eq!(p.min_texels, 4.0);
        // Diagonal neighbours: 3 free texels along x and 4 along y → 5.
        let mut layout = rect(4.5, 4.5, 9.5, 9.5, 64.0, 0).to_vec();
        layout.extend(rect(13.5, 14.5, 30.5, 30.5, 64.0, 1));
        assert_eq!(measure_layout(&layout, 64).between_charts, Some(5.0));
    }

    #[test]
    fn charts_exactly_p_texels_apart_measure_p() {
        // Edges on texel lines: chart 0 spans x ∈ [3, 10], chart 1 x ∈ [13, 20]: texels 10..=12
        // lie between them (3 texels); 3 texels to the left border.
        let mut layout = rect(3.0, 3.0, 10.0, 10.0, 64.0, 0).to_vec();
        layout.extend(rect(13.0, 3.0, 20.0, 10.0, 64.0, 1));
        let p = measure_layout(&layout, 64);
        assert_eq!((p.between_charts, p.to_border), (Some(3.0), Some(3.0)));
        // A zero-area triangle covers nothing.
        let sliver = ([[30.0 / 64.0, 3.0 / 64.0], [30.0 / 64.0, 9.0 / 64.0], [30.0 / 64.0, 5.0 / 64.0]], 2);
        layout.push(sliver);
        assert_eq!(measure_layout(&layout, 64), p);
    }

    #[test]
    fn islands_of_existing_uvs_are_the_charts() {
        // Two quads sharing no vertex, 5 free texels apart, and a third quad sharing an edge
        // with the first (same island, so no gap of 0 between "charts").
        let r = 64.0;
        let q =
            |x0: f32, x1: f32| [[x0 / r, 4.5 / r], [x1 / r, 4.5 / r], [x1 / r, 9.5 / r], [x0 / r, 9.5 / r]];
        let mut uvs = Vec::new();
        uvs.extend(q(4.5, 9.5));
        uvs.extend(q(15.5, 20.5));
        uvs.extend([[9.5 / r, 4.5 / r], [12.0 / r, 4.5 / r], [12.0 / r, 9.5 / r], [9.5 / r, 9.5 / r]]);
        let quad = |b: u32| [[b, b + 1, b + 2], [b, b + 2, b + 3]];
        let mut indices: Vec<[u32; 3]> = [quad(0), quad(4)].concat();
        // The third quad uses vertices 1 and 2 of the first for its left edge.
        indices.extend([[1, 9, 10], [1, 10, 2]]);
        let p = measure_uvs(&uvs, &indices, 64);
        assert_eq!(p.between_charts, Some(3.0), "texels 12..=14 lie between x = 12 and x = 15.5");
        assert_eq!(p.to_border, Some(4.0));
    }

    #[test]
    fn one_chart_has_no_chart_gap_and_empty_has_nothing() {
        let p = measure_layout(&rect(10.5, 10.5, 20.5, 20.5, 64.0, 3), 64);
        assert_eq!((p.between_charts, p.to_border, p.min_texels), (None, Some(10.0), 10.0));
        let p = measure_layout(&[], 64);
        assert_eq!((p.between_charts, p.to_border), (None, None));
    }

    #[test]
    fn far_charts_are_found_across_many_buckets() {
        let mut layout = rect(2.5, 2.5, 3.5, 3.5, 512.0, 0).to_vec();
        layout.extend(rect(300.5, 400.5, 301.5, 401.5, 512.0, 1));
        let p = measure_layout(&layout, 512);
        // Texels 2..=3 and 300..=301 (x), 2..=3 and 400..=401 (y): 296 and 396 free texels.
        assert_eq!(p.between_charts, Some((296f64 * 296.0 + 396.0 * 396.0).sqrt()));
    }

    #[test]
    fn conservative_cover_of_a_thin_sliver() {
        // A sliver along a diagonal touches every texel its line crosses, never one it misses.
        let t = [[1.2, 1.1], [9.8, 9.7], [9.81, 9.72]];
        assert!(touches(&t, 5.0, 5.0));
        assert!(!touches(&t, 5.0, 2.0));
        // An edge on the line x = 10 does not cover texel 9 (left of it) but covers texel 10.
        let t = [[10.0, 2.0], [14.0, 2.5], [10.0, 6.0]];
        assert!(!touches(&t, 9.0, 3.0));
        assert!(touches(&t, 10.0, 3.0));
    }
}
