//! Texel rasterizer: which surface point each texel of a `width × height` texture samples, for a
//! mesh with UVs. Shared by the AO and normal-map bakers.
//!
//! What is computed, per texel (and per sub-sample with N×N supersampling):
//! - **Interior samples**: the sample point lies in a UV triangle. Texel (x, y) samples UV
//!   `((x + 0.5)/W, (y + 0.5)/H)` (glTF convention, v down, see DESIGN.md); sub-sample (i, j) of
//!   N×N samples `((x + (i + 0.5)/N)/W, (y + (j + 0.5)/N)/H)`. Ties on shared edges and
//!   vertices follow a top-left fill rule, evaluated exactly in fixed point (1/768 texel), so a
//!   point on an edge shared by two triangles belongs to exactly one of them (Pineda 1988,
//!   *A Parallel Algorithm for Polygon Rasterization*; the D3D10 top-left convention). Where UV
//!   triangles overlap, the lowest triangle id wins.
//! - **Conservative edge samples**: a texel whose square the triangle overlaps but whose sample
//!   point lies in no triangle is sampled at the point of the nearest overlapping triangle
//!   closest to the sample point ([`TexelSample::inside`] is `false`). Chart borders then carry
//!   values of their own surface instead of padding, so bilinear filtering shows no seam.
//! - For each sample: triangle id, barycentrics (weights of the triangle's corners in `indices`
//!   order), world position, interpolated shading normal (normalised; the geometric normal when
//!   the mesh has no normals) and unit geometric normal (counter-clockwise front faces).
//!
//! Triangles that are degenerate in 3D (twice the area below 1e-12·diagonal²) or in UV (zero
//! fixed-point area), and triangles with a UV coordinate outside [-16, 16], are not rasterized.
//! UVs are not wrapped: the parts of triangles outside [0, 1]² are not baked (as in Blender).
//!
//! Work is split into square tiles of [`TILE`] texels; triangles are binned to the tiles their
//! UV box overlaps, and each tile is rasterized independently (deterministic, in any order, on
//! any thread). Cost: O(texels · N² + Σ triangle texel-box areas); memory per tile
//! O(TILE² · N²).

use crate::mesh::Mesh;
use crate::{Error, Result};
use glam::{Vec2, Vec3};
use rayon::prelude::*;

/// Tile edge in texels.
pub const TILE: u32 = 32;

/// Fixed-point units per texel: divisible by 2N for N = 1, 2, 3, 4, so every sub-sample point
/// is exact.
const FIXED: i64 = 768;

/// Largest supported supersampling factor N (N×N samples per texel).
pub const MAX_SUPERSAMPLE: u32 = 4;

/// Largest supported texture edge in texels.
pub const MAX_RESOLUTION: u32 = 32768;

/// Bytes per sample held per tile and thread (a [`TexelSample`] with slack).
const SAMPLE_BYTES: u64 = 96;

/// Bytes a rasterizer of a `width × height` map over `triangles` triangles holds at its peak:
/// the prepared triangles (128 B each, with their bin entries), the tile bins, and the samples of
/// one tile (`TILE² × samples_per_texel`) per thread of the current pool.
pub fn peak_bytes(triangles: u64, width: u32, height: u32, samples_per_texel: u32) -> u64 {
    let tile = TILE as u64;
    let threads = rayon::current_num_threads() as u64;
    let per_tile = tile * tile * samples_per_texel.max(1) as u64 * SAMPLE_BYTES;
    let tiles = (width as u64).div_ceil(tile) * (height as u64).div_ceil(tile);
    triangles * 128 + tiles * 32 + threads * per_tile
}

/// UV coordinates beyond this magnitude are not rasterized (keeps fixed point exact in i64).
const UV_LIMIT: f32 = 16.0;

/// One surface sample of one texel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TexelSample {
    /// Texel column (0 = left).
    pub x: u32,
    /// Texel row (0 = top, glTF v down).
    pub y: u32,
    /// Sub-sample index `j * N + i` (0 without supersampling).
    pub sub: u32,
    /// Triangle id (index into `mesh.indices`).
    pub triangle: u32,
    /// Weights of the triangle's corners, in `indices` order; they sum to 1.
    pub barycentrics: [f32; 3],
    /// The UV point sampled (glTF convention): the sub-sample point for interior samples, the
    /// nearest point of the triangle for conservative ones.
    pub uv: Vec2,
    /// `true` when the sub-sample point lies in the triangle (fill rule), `false` for a
    /// conservative edge sample.
    pub inside: bool,
    /// World-space position.
    pub position: Vec3,
    /// Interpolated shading normal, unit length.
    pub normal: Vec3,
    /// Geometric normal of the triangle, unit length, on the counter-clockwise front side.
    pub geometric_normal: Vec3,
}

/// A rectangle of texels `[x0, x1) × [y0, y1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tile {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

/// A triangle prepared for rasterization: fixed-point UV corners with positive area.
#[derive(Clone, Copy)]
struct RasterTri {
    /// Corners in fixed point, reordered so that the signed area is positive.
    p: [[i64; 2]; 3],
    /// Whether corners 1 and 2 were swapped to make the area positive (`p[k]` is original corner
    /// `k`, or with `swapped` corner `[0, 2, 1][k]`).
    swapped: bool,
    /// The same corners, unrounded, in texel units (barycentrics are computed from these).
    f: [[f64; 2]; 3],
    /// Whether the unrounded corners span an area (twice it above 1e-9 × the longest edge²).
    /// Collinear UV corners can round to a fixed-point sliver of positive area; a point on their
    /// line passes every edge test with (near) zero and its weights say nothing, so such a
    /// triangle is measured by its edges, which then lie within that width of every point of it.
    thick: bool,
}

/// A mesh binned into tiles, ready to rasterize at one resolution.
pub struct Rasterizer<'a> {
    mesh: &'a Mesh,
    width: u32,
    height: u32,
    n: u32,
    tiles_x: u32,
    tiles_y: u32,
    tris: Vec<Option<RasterTri>>,
    /// Unit geometric normal of each triangle (zero for degenerate ones), computed once rather
    /// than per sample.
    geometric_normals: Vec<Vec3>,
    bins: Vec<Vec<u32>>,
    skipped: usize,
}

impl<'a> Rasterizer<'a> {
    /// Prepares `mesh` for rasterization at `width × height` with `supersample`² samples per
    /// texel (1 to [`MAX_SUPERSAMPLE`]). Fails when the mesh has no UVs or the sizes are out of
    /// range.
    pub fn new(mesh: &'a Mesh, width: u32, height: u32, supersample: u32) -> Result<Rasterizer<'a>> {
        let uvs = mesh.uvs.as_deref().ok_or_else(|| {
            Error::Invalid("mesh has no UVs (run `kiln atlas` first, or bake per vertex)".into())
        })?;
        if width == 0 || height == 0 || width > MAX_RESOLUTION || height > MAX_RESOLUTION {
            return Err(Error::Invalid(format!(
                "resolution {width}x{height} is out of range (1..={MAX_RESOLUTION})"
            )));
        }
        if !(1..=MAX_SUPERSAMPLE).contains(&supersample) {
            return Err(Error::Invalid(format!(
                "supersampling {supersample} is out of range (1..={MAX_SUPERSAMPLE})"
            )));
        }
        mesh.validate().map_err(Error::Invalid)?;
        let diag = mesh.bounds().diagonal();
        let eps3 = 1e-12 * diag * diag;
        let (w, h) = (width as f32, height as f32);
        let mut skipped = 0;
        let mut geometric_normals = Vec::with_capacity(mesh.indices.len());
        let tris: Vec<Option<RasterTri>> = (0..mesh.indices.len())
            .map(|t| {
                let scaled = mesh.face_normal_scaled(t);
                geometric_normals.push(scaled.normalize_or_zero());
                let prepared = if scaled.length() <= eps3 {
                    None
                } else {
                    prepare(mesh.indices[t].map(|i| uvs[i as usize]), w, h)
                };
                if prepared.is_none() {
                    skipped += 1;
                }
                prepared
            })
            .collect();
        let tiles_x = width.div_ceil(TILE);
        let tiles_y = height.div_ceil(TILE);
        let mut bins = vec![Vec::new(); (tiles_x * tiles_y) as usize];
        for (t, tri) in tris.iter().enumerate() {
            let Some(tri) = tri else { continue };
            let Some((x0, y0, x1, y1)) = texel_box(tri, width, height) else { continue };
            for ty in y0 / TILE..=(y1 - 1) / TILE {
                for tx in x0 / TILE..=(x1 - 1) / TILE {
                    bins[(ty * tiles_x + tx) as usize].push(t as u32);
                }
            }
        }
        Ok(Rasterizer {
            mesh,
            width,
            height,
            n: supersample,
            tiles_x,
            tiles_y,
            tris,
            geometric_normals,
            bins,
            skipped,
        })
    }

    /// Texture width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Texture height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Supersampling factor N (N×N samples per texel).
    pub fn supersample(&self) -> u32 {
        self.n
    }

    /// Triangles left out (degenerate in 3D or UV, or UVs beyond ±16).
    pub fn skipped_triangles(&self) -> usize {
        self.skipped
    }

    /// Number of tiles (row-major, [`TILE`]² texels each, clipped at the texture edge).
    pub fn tile_count(&self) -> usize {
        self.bins.len()
    }

    /// The texels of tile `index`.
    pub fn tile(&self, index: usize) -> Tile {
        let tx = index as u32 % self.tiles_x;
        let ty = index as u32 / self.tiles_x;
        debug_assert!(ty < self.tiles_y);
        Tile {
            x0: tx * TILE,
            y0: ty * TILE,
            x1: ((tx + 1) * TILE).min(self.width),
            y1: ((ty + 1) * TILE).min(self.height),
        }
    }

    /// All samples of tile `index`, texels in row-major order, the sub-samples of one texel
    /// consecutive in `sub` order.
    pub fn rasterize_tile(&self, index: usize) -> Vec<TexelSample> {
        self.rasterize_tile_inline(index)
    }

    /// [`Rasterizer::rasterize_tile`], inlined into the caller (so that a baker's per-texel loop
    /// compiled for x86-64-v3 rasterizes with those instructions too; the same floats either way).
    #[inline(always)]
    pub(crate) fn rasterize_tile_inline(&self, index: usize) -> Vec<TexelSample> {
        let tile = self.tile(index);
        let bin = &self.bins[index];
        if bin.is_empty() {
            return Vec::new();
        }
        let n = self.n as usize;
        let tw = (tile.x1 - tile.x0) as usize;
        let th = (tile.y1 - tile.y0) as usize;
        let nn = n * n;
        let subs: [[i64; 2]; (MAX_SUPERSAMPLE * MAX_SUPERSAMPLE) as usize] =
            std::array::from_fn(|s| if s < nn { sub_point(0, 0, s, n) } else { [0, 0] });
        let at = |x: u32, y: u32, s: usize| [x as i64 * FIXED + subs[s][0], y as i64 * FIXED + subs[s][1]];
        // Interior pass: the lowest triangle id whose fill rule contains each sub-sample point.
        let mut cover = vec![u32::MAX; tw * th * nn];
        for &t in bin {
            let tri = self.tris[t as usize].as_ref().expect("binned triangles are prepared");
            let Some((x0, y0, x1, y1)) = clip_box(tri, tile, self.width, self.height) else { continue };
            let edges = EdgeEquations::new(tri);
            // The edge values stepped along each row (exact integers: the same answers as
            // `edges.contains` at every point, with one add per edge instead of two multiplies).
            let step = edges.a.map(|a| a * FIXED);
            for y in y0..y1 {
                let base_row = ((y - tile.y0) as usize) * tw;
                for s in 0..nn {
                    let [mut e0, mut e1, mut e2] = edges.values(at(x0, y, s));
                    for x in x0..x1 {
                        let c = &mut cover[(base_row + (x - tile.x0) as usize) * nn + s];
                        if *c == u32::MAX && e0 > 0 && e1 > 0 && e2 > 0 {
                            *c = t;
                        }
                        (e0, e1, e2) = (e0 + step[0], e1 + step[1], e2 + step[2]);
                    }
                }
            }
        }
        // Anchor pass, only for texels with an uncovered sub-sample: the overlapping triangle
        // nearest to the texel's sample point (ties to the lowest id). Tiles inside a chart
        // (every sample covered) skip it and keep no anchors.
        let mut anchor: Vec<(f64, u32)> = Vec::new();
        if cover.contains(&u32::MAX) {
            anchor = vec![(f64::INFINITY, u32::MAX); tw * th];
            let needs_anchor: Vec<bool> =
                (0..tw * th).map(|i| cover[i * nn..(i + 1) * nn].contains(&u32::MAX)).collect();
            for &t in bin {
                let tri = self.tris[t as usize].as_ref().expect("binned triangles are prepared");
                let Some((x0, y0, x1, y1)) = clip_box(tri, tile, self.width, self.height) else { continue };
                for y in y0..y1 {
                    for x in x0..x1 {
                        let i = ((y - tile.y0) as usize) * tw + (x - tile.x0) as usize;
                        if !needs_anchor[i] || !overlaps_texel(tri, x, y) {
                            continue;
                        }
                        let c = [(x as i64) * FIXED + FIXED / 2, (y as i64) * FIXED + FIXED / 2];
                        let (_, d2) = nearest_point(tri, to_texels(c));
                        if d2 < anchor[i].0 {
                            anchor[i] = (d2, t);
                        }
                    }
                }
            }
        }
        // The sample points' coordinates in texel units and as UVs, per column (and x
        // sub-sample) and per row (and y sub-sample): the values `to_texels` and the UV division
        // give at every point, computed once per tile instead of once per sample.
        const LEN: usize = (TILE * MAX_SUPERSAMPLE) as usize;
        let (wf, hf) = (self.width as f64, self.height as f64);
        let mut col_texels = [0.0f64; LEN];
        let mut col_uv = [0.0f32; LEN];
        for k in 0..tw * n {
            let v = to_texels(at(tile.x0 + (k / n) as u32, 0, k % n))[0];
            (col_texels[k], col_uv[k]) = (v, (v / wf) as f32);
        }
        let mut row_texels = [0.0f64; LEN];
        let mut row_uv = [0.0f32; LEN];
        for k in 0..th * n {
            let v = to_texels(at(0, tile.y0 + (k / n) as u32, (k % n) * n))[1];
            (row_texels[k], row_uv[k]) = (v, (v / hf) as f32);
        }
        let mut out = Vec::with_capacity(cover.len());
        for y in tile.y0..tile.y1 {
            let ry = (y - tile.y0) as usize;
            for x in tile.x0..tile.x1 {
                let rx = (x - tile.x0) as usize;
                let i = ry * tw + rx;
                for s in 0..nn {
                    let t = cover[i * nn + s];
                    let (t, inside_tri) = if t != u32::MAX {
                        (t, true)
                    } else if anchor[i].1 != u32::MAX {
                        (anchor[i].1, false)
                    } else {
                        continue;
                    };
                    let tri = self.tris[t as usize].as_ref().expect("covering triangles are prepared");
                    let (cx, cy) = (rx * n + s % n, ry * n + s / n);
                    let pf = [col_texels[cx], row_texels[cy]];
                    let sample = if inside_tri {
                        // The point is inside the fixed-point triangle; it can still lie a
                        // rounding error outside the unrounded one, and on a sliver the weights
                        // of such a point are far from any point of the triangle. Weigh the
                        // nearest point of the unrounded triangle (the point itself when inside).
                        let w = match inside_weights(tri, pf) {
                            Some(w) => w,
                            None => nearest_point(tri, pf).0 .0,
                        };
                        self.sample(x, y, s as u32, t, tri, w, Vec2::new(col_uv[cx], row_uv[cy]), true)
                    } else {
                        let (w, q) = nearest_point(tri, pf).0;
                        let uv = Vec2::new((q[0] / wf) as f32, (q[1] / hf) as f32);
                        self.sample(x, y, s as u32, t, tri, w, uv, false)
                    };
                    out.push(sample);
                }
            }
        }
        out
    }

    /// Every sample of the texture: tiles rasterized in parallel, concatenated in tile order.
    pub fn rasterize_all(&self) -> Vec<TexelSample> {
        let per_tile: Vec<Vec<TexelSample>> =
            (0..self.tile_count()).into_par_iter().map(|i| self.rasterize_tile(i)).collect();
        per_tile.concat()
    }

    /// Builds the sample record from weights `w` over the reordered corners and the UV point
    /// `uv` sampled.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn sample(
        &self,
        x: u32,
        y: u32,
        sub: u32,
        t: u32,
        tri: &RasterTri,
        w: [f64; 3],
        uv: Vec2,
        inside: bool,
    ) -> TexelSample {
        let w = [w[0] as f32, w[1] as f32, w[2] as f32];
        let b = if tri.swapped { [w[0], w[2], w[1]] } else { w };
        let idx = self.mesh.indices[t as usize];
        let pos = |k: usize| self.mesh.positions[idx[k] as usize];
        let position = pos(0) * b[0] + pos(1) * b[1] + pos(2) * b[2];
        let geometric_normal = self.geometric_normals[t as usize];
        let normal = match &self.mesh.normals {
            Some(nrm) => {
                let v =
                    nrm[idx[0] as usize] * b[0] + nrm[idx[1] as usize] * b[1] + nrm[idx[2] as usize] * b[2];
                let v = v.normalize_or_zero();
                if v == Vec3::ZERO {
                    geometric_normal
                } else {
                    v
                }
            }
            None => geometric_normal,
        };
        TexelSample {
            x,
            y,
            sub,
            triangle: t,
            barycentrics: b,
            uv,
            inside,
            position,
            normal,
            geometric_normal,
        }
    }
}

/// Convenience: every sample of `mesh` at `width × height` with `supersample`² samples per texel.
pub fn rasterize(mesh: &Mesh, width: u32, height: u32, supersample: u32) -> Result<Vec<TexelSample>> {
    Ok(Rasterizer::new(mesh, width, height, supersample)?.rasterize_all())
}

/// Fixed-point corners with positive area, or `None` for a degenerate or out-of-range triangle.
fn prepare(uv: [Vec2; 3], w: f32, h: f32) -> Option<RasterTri> {
    if uv.iter().any(|p| p.x.abs() > UV_LIMIT || p.y.abs() > UV_LIMIT) {
        return None;
    }
    let mut f = uv.map(|p| [p.x as f64 * w as f64, p.y as f64 * h as f64]);
    let mut p = f.map(|q| [(q[0] * FIXED as f64).round() as i64, (q[1] * FIXED as f64).round() as i64]);
    let mut swapped = false;
    let mut area2 = edge(p[0], p[1], p[2]);
    if area2 < 0 {
        p.swap(1, 2);
        f.swap(1, 2);
        swapped = true;
        area2 = -area2;
    }
    let [a, b, c] = f;
    let len2 = |u: [f64; 2], v: [f64; 2]| (v[0] - u[0]).powi(2) + (v[1] - u[1]).powi(2);
    let longest2 = len2(a, b).max(len2(b, c)).max(len2(c, a));
    let thick = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) > 1e-9 * longest2;
    (area2 > 0).then_some(RasterTri { p, swapped, f, thick })
}

/// Edge function of a → b at p: twice the signed area of (a, b, p).
#[inline]
fn edge(a: [i64; 2], b: [i64; 2], p: [i64; 2]) -> i64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// Whether the edge a → b owns the points exactly on it (antisymmetric: of the two triangles
/// sharing an edge, which traverse it in opposite directions, exactly one owns it).
#[inline]
fn owns(a: [i64; 2], b: [i64; 2]) -> bool {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    dy > 0 || (dy == 0 && dx < 0)
}

/// Fill-rule containment of the fixed-point point `p`, written out edge by edge (the reference
/// [`EdgeEquations::contains`] is checked against).
#[cfg(test)]
fn inside(tri: &RasterTri, p: [i64; 2]) -> bool {
    let [a, b, c] = tri.p;
    let test = |u: [i64; 2], v: [i64; 2]| {
        let e = edge(u, v, p);
        e > 0 || (e == 0 && owns(u, v))
    };
    test(a, b) && test(b, c) && test(c, a)
}

/// The fill-rule test of [`inside`] as three edge equations `a·x + b·y + c` with the ownership
/// of points on an edge folded in as +1 (the values are integers, so `e > 0 || (e == 0 && owns)`
/// is `e + owns > 0`): the same answers for a third of the work per point.
struct EdgeEquations {
    a: [i64; 3],
    b: [i64; 3],
    c: [i64; 3],
}

impl EdgeEquations {
    fn new(tri: &RasterTri) -> EdgeEquations {
        let [p0, p1, p2] = tri.p;
        let mut e = EdgeEquations { a: [0; 3], b: [0; 3], c: [0; 3] };
        for (k, (u, v)) in [(p0, p1), (p1, p2), (p2, p0)].into_iter().enumerate() {
            // edge(u, v, p) = (v0 - u0)(p1 - u1) - (v1 - u1)(p0 - u0)
            e.a[k] = -(v[1] - u[1]);
            e.b[k] = v[0] - u[0];
            e.c[k] = (v[1] - u[1]) * u[0] - (v[0] - u[0]) * u[1] + owns(u, v) as i64;
        }
        e
    }

    /// Fill-rule containment of `p` (the rasterizer steps [`EdgeEquations::values`] instead).
    #[cfg(test)]
    fn contains(&self, p: [i64; 2]) -> bool {
        self.values(p).iter().all(|&e| e > 0)
    }

    /// The three edge values at `p` (`p` is inside when all are positive).
    #[inline(always)]
    fn values(&self, p: [i64; 2]) -> [i64; 3] {
        let v = |k: usize| self.a[k] * p[0] + self.b[k] * p[1] + self.c[k];
        [v(0), v(1), v(2)]
    }
}

/// Barycentric weights from the three edge values `[e(b, c), e(c, a), e(a, b)]` of a point
/// inside the (reordered, unrounded) corners (clamped to be non-negative against floating-point
/// error, and renormalised).
#[inline(always)]
fn weights(e: [f64; 3]) -> [f64; 3] {
    // Written out, not with `map` (whose closures could be left out of line, see `sample`).
    let w = [e[0].max(0.0), e[1].max(0.0), e[2].max(0.0)];
    let sum = w[0] + w[1] + w[2];
    if sum > 0.0 {
        [w[0] / sum, w[1] / sum, w[2] / sum]
    } else {
        [1.0 / 3.0; 3]
    }
}

/// A fixed-point point in texel units.
#[inline]
fn to_texels(p: [i64; 2]) -> [f64; 2] {
    [p[0] as f64 / FIXED as f64, p[1] as f64 / FIXED as f64]
}

/// Whether the open texel square of (x, y) and the triangle's interior intersect (separating
/// axes: the square's axes are covered by the box iteration, the edges by their most-inside
/// corner).
#[inline]
fn overlaps_texel(tri: &RasterTri, x: u32, y: u32) -> bool {
    let (x0, y0) = (x as i64 * FIXED, y as i64 * FIXED);
    let [a, b, c] = tri.p;
    let test = |u: [i64; 2], v: [i64; 2]| {
        let (dx, dy) = (v[0] - u[0], v[1] - u[1]);
        let px = if dy < 0 { x0 + FIXED } else { x0 };
        let py = if dx > 0 { y0 + FIXED } else { y0 };
        edge(u, v, [px, py]) > 0
    };
    test(a, b) && test(b, c) && test(c, a)
}

/// The weights [`nearest_point`] gives a point `pf` inside a thick triangle (the point itself
/// is the nearest), or `None` when `pf` is outside or the triangle is a sliver: the same
/// operations as there, inlined for the common case of an interior sample.
#[inline(always)]
fn inside_weights(tri: &RasterTri, pf: [f64; 2]) -> Option<[f64; 3]> {
    let [a, b, c] = tri.f;
    let e = |u: [f64; 2], v: [f64; 2]| (v[0] - u[0]) * (pf[1] - u[1]) - (v[1] - u[1]) * (pf[0] - u[0]);
    let (e_ab, e_bc, e_ca) = (e(a, b), e(b, c), e(c, a));
    if tri.thick && e_ab >= 0.0 && e_bc >= 0.0 && e_ca >= 0.0 {
        Some(weights([e_bc, e_ca, e_ab]))
    } else {
        None
    }
}

/// The point of the (unrounded) triangle nearest the point `pf` (texel units): weights over the
/// reordered corners, the point in texel units, and its squared distance in texels².
fn nearest_point(tri: &RasterTri, pf: [f64; 2]) -> (([f64; 3], [f64; 2]), f64) {
    let [a, b, c] = tri.f;
    let e = |u: [f64; 2], v: [f64; 2]| (v[0] - u[0]) * (pf[1] - u[1]) - (v[1] - u[1]) * (pf[0] - u[0]);
    let (e_ab, e_bc, e_ca) = (e(a, b), e(b, c), e(c, a));
    if tri.thick && e_ab >= 0.0 && e_bc >= 0.0 && e_ca >= 0.0 {
        return ((weights([e_bc, e_ca, e_ab]), pf), 0.0);
    }
    let v = tri.f;
    let mut best = (([0.0; 3], [0.0; 2]), f64::INFINITY);
    for k in 0..3 {
        let (a, b) = (v[k], v[(k + 1) % 3]);
        let d = [b[0] - a[0], b[1] - a[1]];
        let len2 = d[0] * d[0] + d[1] * d[1];
        let s = if len2 > 0.0 {
            (((pf[0] - a[0]) * d[0] + (pf[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = [a[0] + s * d[0], a[1] + s * d[1]];
        let d2 = (q[0] - pf[0]).powi(2) + (q[1] - pf[1]).powi(2);
        if d2 < best.1 {
            let mut wk = [0.0; 3];
            wk[k] = 1.0 - s;
            wk[(k + 1) % 3] = s;
            best = ((wk, q), d2);
        }
    }
    best
}

/// Fixed-point position of sub-sample `s` of texel (x, y) with N×N sub-samples.
#[inline]
fn sub_point(x: u32, y: u32, s: usize, n: usize) -> [i64; 2] {
    let (i, j) = ((s % n) as i64, (s / n) as i64);
    let half = FIXED / (2 * n as i64);
    [x as i64 * FIXED + (2 * i + 1) * half, y as i64 * FIXED + (2 * j + 1) * half]
}

/// Texels `[x0, x1) × [y0, y1)` whose open square the triangle's box overlaps, clipped to the
/// texture; `None` when empty.
fn texel_box(tri: &RasterTri, width: u32, height: u32) -> Option<(u32, u32, u32, u32)> {
    let lo = |k: usize| tri.p.iter().map(|q| q[k]).min().unwrap_or(0);
    let hi = |k: usize| tri.p.iter().map(|q| q[k]).max().unwrap_or(0);
    let x0 = lo(0).div_euclid(FIXED).max(0);
    let y0 = lo(1).div_euclid(FIXED).max(0);
    let x1 = (hi(0) + FIXED - 1).div_euclid(FIXED).min(width as i64);
    let y1 = (hi(1) + FIXED - 1).div_euclid(FIXED).min(height as i64);
    (x0 < x1 && y0 < y1).then_some((x0 as u32, y0 as u32, x1 as u32, y1 as u32))
}

/// [`texel_box`] clipped to `tile`.
fn clip_box(tri: &RasterTri, tile: Tile, width: u32, height: u32) -> Option<(u32, u32, u32, u32)> {
    let (x0, y0, x1, y1) = texel_box(tri, width, height)?;
    let (x0, y0) = (x0.max(tile.x0), y0.max(tile.y0));
    let (x1, y1) = (x1.min(tile.x1), y1.min(tile.y1));
    (x0 < x1 && y0 < y1).then_some((x0, y0, x1, y1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sub_points_are_centred() {
        assert_eq!(sub_point(0, 0, 0, 1), [384, 384]);
        assert_eq!(sub_point(1, 2, 3, 2), [768 + 576, 1536 + 576]);
        assert_eq!(sub_point(0, 0, 4, 3), [384, 384]);
    }

    #[test]
    fn ownership_is_antisymmetric() {
        let pts = [[0, 0], [5, 0], [0, 5], [-3, 7], [4, -2]];
        for &a in &pts {
            for &b in &pts {
                if a != b {
                    assert_ne!(owns(a, b), owns(b, a), "{a:?} {b:?}");
                }
            }
        }
    }

    /// The edge equations give the fill rule's answer on every point, including points exactly
    /// on edges and vertices (a lattice of coarse corners makes those common).
    #[test]
    fn edge_equations_agree_with_the_fill_rule() {
        let mut rng = crate::test_rng::XorShift64(0x2545_f491_4f6c_dd1d);
        let mut next = |m: i64| (rng.next() % m as u64) as i64;
        let mut checked = 0;
        while checked < 2000 {
            // Corners on a coarse lattice so that sample points fall on edges and corners.
            let q = |v: i64| v * (FIXED / 4);
            let f = [0, 0, 0].map(|_| [q(next(24)) as f64 / FIXED as f64, q(next(24)) as f64 / FIXED as f64]);
            let uv = f.map(|c| Vec2::new(c[0] as f32 / 8.0, c[1] as f32 / 8.0));
            let Some(tri) = prepare(uv, 8.0, 8.0) else { continue };
            let edges = EdgeEquations::new(&tri);
            for y in 0..8 * 8 {
                for x in 0..8 * 8 {
                    let p = [x * FIXED / 8, y * FIXED / 8];
                    assert_eq!(edges.contains(p), inside(&tri, p), "{:?} at {p:?}", tri.p);
                }
            }
            checked += 1;
        }
    }
}
