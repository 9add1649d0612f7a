//! Normal-map verifier: decodes a baked map with the low mesh's per-pixel MikkTSpace frame and
//! measures, per texel, the angle between the decoded normal and the high-poly normal found
//! independently of the baker.
//!
//! Per texel whose sample point lies in a low triangle (texel centres, [`crate::raster`]):
//! 1. decode: `n = normalize(x*T + y*B + z*N)` with `(x, y, z) = 2*rgb - 1` (y negated for
//!    DirectX maps) and the unnormalised interpolated frame of [`TangentFrame`] — what a
//!    MikkTSpace renderer does; object-space maps decode as `2*rgb - 1` directly;
//! 2. reference: from `P + front*d` (P the low surface point, d its unit interpolated normal)
//!    walk along `-d` for at most `front + back` to the first high-poly surface point, found by
//!    sphere tracing on closest-point queries ([`closest`]), not by the baker's ray casting; the
//!    high normal there is the normalised interpolation of its vertex normals (face normal when
//!    the high mesh has none). That is the selection rule Blender uses (nearest to the cage);
//! 3. error: the angle between the two, in degrees.
//!
//! Texels whose march finds no surface (holes, windows too short) have no reference and are
//! counted apart; texels whose frame is degenerate are counted apart too. Statistics are over
//! the rest: mean, RMS, 95th percentile, maximum.
//!
//! Cost: one march (a few closest-point queries, O(log n) each) per verified texel; `stride`
//! verifies a regular subset of texels for quick checks. Deterministic on any thread count.

pub mod closest;

use crate::error::{Error, Result};
use crate::image::Image;
use crate::mesh::Mesh;
use crate::normal::RayNormals;
use crate::raster::Rasterizer;
use crate::tangent::TangentFrame;
use closest::ClosestPointTree;
use glam::Vec3;
use rayon::prelude::*;

/// How to read the map and where to look for the high surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerifyOptions {
    /// Distance in front of the low surface (along its normal) where the search starts.
    pub front: f32,
    /// Distance behind the low surface where the search ends.
    pub back: f32,
    /// The map stores +Y down (DirectX convention).
    pub y_down: bool,
    /// The map holds object-space normals (`rgb = 0.5*n + 0.5`) instead of tangent-space ones.
    pub object_space: bool,
    /// Verify only texels with `x % stride == 0 && y % stride == 0` (1 = every texel).
    pub stride: u32,
    /// Which low normal the search follows (the baker's option of the same name).
    pub ray_normals: RayNormals,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        VerifyOptions {
            front: 0.0,
            back: 0.0,
            y_down: false,
            object_space: false,
            stride: 1,
            ray_normals: RayNormals::Interpolated,
        }
    }
}

/// Summary statistics of a set of angles, in degrees.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct AngleStats {
    /// Number of angles.
    pub count: usize,
    /// Mean.
    pub mean_deg: f64,
    /// Root mean square.
    pub rms_deg: f64,
    /// 95th percentile (nearest rank).
    pub p95_deg: f64,
    /// 99th percentile (nearest rank).
    pub p99_deg: f64,
    /// Maximum.
    pub max_deg: f64,
}

impl AngleStats {
    /// Statistics of `angles` (degrees); sorts the slice.
    pub fn from_angles(angles: &mut [f32]) -> AngleStats {
        if angles.is_empty() {
            return AngleStats::default();
        }
        angles.sort_by(f32::total_cmp);
        let n = angles.len();
        let sum: f64 = angles.iter().map(|&a| a as f64).sum();
        let sq: f64 = angles.iter().map(|&a| (a as f64) * (a as f64)).sum();
        let rank = |q: f64| angles[((q * n as f64).ceil() as usize).clamp(1, n) - 1] as f64;
        AngleStats {
            count: n,
            mean_deg: sum / n as f64,
            rms_deg: (sq / n as f64).sqrt(),
            p95_deg: rank(0.95),
            p99_deg: rank(0.99),
            max_deg: angles[n - 1] as f64,
        }
    }
}

/// One decoded texel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecodedTexel {
    /// Column.
    pub x: u32,
    /// Row (0 = top).
    pub y: u32,
    /// Low-poly surface point sampled by the texel centre.
    pub position: Vec3,
    /// Unit interpolated low-poly normal there.
    pub low_normal: Vec3,
    /// Low-poly triangle of the texel centre.
    pub triangle: u32,
    /// Barycentrics of the texel centre in that triangle.
    pub barycentrics: Vec3,
    /// The world-space normal the map encodes (`None` for a degenerate tangent frame).
    pub normal: Option<Vec3>,
}

/// Result of [`verify_normal_map`].
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct VerifyReport {
    /// Texels considered (sample point inside a low triangle, in the mask, on the stride).
    pub texels: usize,
    /// Texels without a high-poly reference (no surface within the window).
    pub no_reference: usize,
    /// Texels whose tangent frame is degenerate (nothing to decode).
    pub degenerate_frames: usize,
    /// Angular error statistics over the remaining texels.
    pub error: AngleStats,
}

/// Decodes every texel of `map` whose centre lies in a triangle of `low` (which must have
/// normals and UVs, and tangents unless `object_space`), keeping texels where `keep(x, y)`.
pub fn decode_map(
    low: &Mesh,
    map: &Image,
    y_down: bool,
    object_space: bool,
    keep: impl Fn(u32, u32) -> bool + Sync,
) -> Result<Vec<DecodedTexel>> {
    if map.channels < 3 {
        return Err(Error::Invalid(format!("a normal map needs 3 channels, this one has {}", map.channels)));
    }
    if low.normals.is_none() {
        return Err(Error::Invalid("the low mesh has no normals".into()));
    }
    if !object_space && low.tangents.is_none() {
        return Err(Error::Invalid("the low mesh has no tangents (generate them first)".into()));
    }
    let raster = Rasterizer::new(low, map.width, map.height, 1)?;
    let per_tile: Vec<Vec<DecodedTexel>> = (0..raster.tile_count())
        .into_par_iter()
        .map(|i| {
            raster
                .rasterize_tile(i)
                .into_iter()
                .filter(|s| s.inside && keep(s.x, s.y))
                .map(|s| {
                    let px = map.texel(s.x, s.y);
                    let mut v = Vec3::new(px[0], px[1], px[2]) * 2.0 - Vec3::ONE;
                    let normal = if object_space {
                        v.try_normalize()
                    } else {
                        if y_down {
                            v.y = -v.y;
                        }
                        let frame =
                            TangentFrame::at(low, s.triangle as usize, Vec3::from_array(s.barycentrics));
                        if frame.is_degenerate() {
                            None
                        } else {
                            frame.decode(v)
                        }
                    };
                    DecodedTexel {
                        x: s.x,
                        y: s.y,
                        position: s.position,
                        low_normal: s.normal,
                        triangle: s.triangle,
                        barycentrics: Vec3::from_array(s.barycentrics),
                        normal,
                    }
                })
                .collect()
        })
        .collect();
    Ok(per_tile.concat())
}

/// The high-poly mesh prepared for reference queries.
pub struct HighReference<'a> {
    mesh: &'a Mesh,
    tree: ClosestPointTree,
    tolerance: f32,
}

impl<'a> HighReference<'a> {
    /// Builds the closest-point tree over `high`.
    pub fn new(high: &'a Mesh) -> HighReference<'a> {
        let tolerance = 1e-6 * high.bounds().diagonal().max(f32::MIN_POSITIVE);
        HighReference { mesh: high, tree: ClosestPointTree::new(high), tolerance }
    }

    /// The high-poly normal at the first surface point met from `position + front*dir` along
    /// `-dir`, within `front + back`.
    pub fn normal_along(&self, position: Vec3, dir: Vec3, front: f32, back: f32) -> Option<Vec3> {
        let origin = position + dir * front;
        let (_, cp) = self.tree.first_surface_along(origin, -dir, front + back, self.tolerance)?;
        Some(self.normal_at(cp.triangle as usize, cp.bary))
    }

    /// Unit normal of the high mesh at barycentrics `bary` of triangle `tri`.
    pub fn normal_at(&self, tri: usize, bary: Vec3) -> Vec3 {
        let idx = self.mesh.indices[tri];
        let face = self.mesh.face_normal_scaled(tri).normalize_or_zero();
        match &self.mesh.normals {
            Some(n) => {
                let v =
                    n[idx[0] as usize] * bary.x + n[idx[1] as usize] * bary.y + n[idx[2] as usize] * bary.z;
                v.try_normalize().unwrap_or(face)
            }
            None => face,
        }
    }
}

/// Verifies `map` (baked for `low` from `high`): the angle between each decoded texel and the
/// independently found high-poly normal. With `mask`, only texels whose first channel is above
/// 0.5 count (e.g. a reference baker's hit mask).
pub fn verify_normal_map(
    low: &Mesh,
    high: &HighReference,
    map: &Image,
    mask: Option<&Image>,
    opts: &VerifyOptions,
) -> Result<VerifyReport> {
    if let Some(m) = mask {
        if (m.width, m.height) != (map.width, map.height) {
            return Err(Error::Invalid(format!(
                "mask is {}x{} but the map is {}x{}",
                m.width, m.height, map.width, map.height
            )));
        }
    }
    if !(opts.front >= 0.0 && opts.back >= 0.0 && opts.front + opts.back > 0.0) {
        return Err(Error::Invalid(
            "the verifier's front/back window must be non-negative and not empty".into(),
        ));
    }
    let stride = opts.stride.max(1);
    let keep = |x: u32, y: u32| {
        x.is_multiple_of(stride) && y.is_multiple_of(stride) && mask.is_none_or(|m| m.texel(x, y)[0] > 0.5)
    };
    let texels = decode_map(low, map, opts.y_down, opts.object_space, keep)?;
    let averaged = (opts.ray_normals == RayNormals::Averaged).then(|| crate::normals::smooth_normals(low));
    let results: Vec<Option<Option<f32>>> = texels
        .par_iter()
        .map(|t| {
            let n = t.normal?;
            let dir = match &averaged {
                Some(a) => {
                    crate::normals::interpolate(a, low, t.triangle, t.barycentrics).unwrap_or(t.low_normal)
                }
                None => t.low_normal,
            };
            let reference = high.normal_along(t.position, dir, opts.front, opts.back);
            Some(reference.map(|r| n.dot(r).clamp(-1.0, 1.0).acos().to_degrees()))
        })
        .collect();
    let mut report = VerifyReport { texels: texels.len(), ..Default::default() };
    let mut angles = Vec::with_capacity(texels.len());
    for r in results {
        match r {
            None => report.degenerate_frames += 1,
            Some(None) => report.no_reference += 1,
            Some(Some(a)) => angles.push(a),
        }
    }
    report.error = AngleStats::from_angles(&mut angles);
    Ok(report)
}
