//! Normal-map baker: transfers the shading normals of a high-poly mesh onto the UV layout of a
//! low-poly mesh, as a tangent-space (MikkTSpace) or object-space normal map, with an optional
//! height map and a miss mask from the same rays.
//!
//! Per texel sample (texel centres, or N×N supersamples, from [`crate::raster`]):
//! 1. **Ray.** P = the low surface point, d = its unit interpolated normal (or, with
//!    [`RayNormals::Averaged`], the interpolated averaged vertex normal). Without a cage the
//!    ray starts at `O = P + front·d` and runs along `-d` for `front + back` (the ray window);
//!    with a cage (same triangles as the low mesh) it starts at the cage point C with the same
//!    triangle and barycentrics and runs toward P, for `|C - P| + back`.
//! 2. **Hit selection.** [`HitSelection::FirstFromCage`] (default) takes the hit nearest to the
//!    ray origin, two-sided: this is exactly Blender's selected-to-active rule
//!    (`cast_ray_highpoly`, with cage extrusion = front and max ray distance = front + back) and
//!    the rule of explicit-cage bakers; it picks the outermost high surface inside the window.
//!    [`HitSelection::NearestToSurface`] instead takes the hit nearest to P itself, looking
//!    both ways (front along `+d`, back along `-d`), which suits meshes where the high surface
//!    crosses the low one many times. With `ignore_backfaces`, high triangles whose front side
//!    faces away from the ray origin are passed through.
//! 3. **Normal.** The high mesh's interpolated vertex normal at the hit, normalised (its face
//!    normal when it has no normals), expressed in the low mesh's per-pixel MikkTSpace frame with
//!    [`TangentFrame::encode`]: a true inverse of the unnormalised `[T B N]`, so that the
//!    MikkTSpace reference decoder reproduces the high normal (as Blender's baker does).
//!    Object-space maps store the world normal itself.
//! 4. **Misses** keep the low normal (tangent-space (0, 0, 1); object-space d), are counted per
//!    sample and per texel, and are marked in the miss mask (fraction of the texel's samples that
//!    missed); a chosen miss colour can replace texels all of whose samples missed. A sample
//!    whose tangent frame is degenerate also writes the low normal and is counted.
//! 5. **Texel value**: the normalised mean of the samples' unit vectors, encoded
//!    `rgb = 0.5·n + 0.5` with R = +T, G = +B (OpenGL/glTF "+Y up"; `y_down` negates G for
//!    DirectX), B = +N. The height map stores the mean signed distance from P to the hit along
//!    the ray's outward direction (world units; 0 where every sample missed).
//! 6. **Dilation** into the padding as in the AO baker ([`crate::dilate`]).
//!
//! With `match_by_name`, each low object (a [`Mesh::ranges`] entry) only sees the high objects
//! with the same base name (`bolt_low` ↔ `bolt_high`, see [`base_name`]): one BVH per name.
//!
//! Cost: one BVH build over the high mesh (O(n log n)), then one or two ray casts per sample;
//! tiles are baked in parallel and written in a fixed order, so the output is identical on any
//! thread count.
//!
//! Based on: P. Cignoni et al., "A general method for preserving attribute values on simplified
//! meshes", IEEE Visualization 1998 (attribute transfer by ray projection); M. Mikkelsen,
//! "Simulation of Wrinkled Surfaces Revisited", 2008 (the tangent frame); Blender's
//! `bake.cc` for the reference ray and encoding rules (see `shared/reference/blender/README.md`).

use crate::dilate::dilate;
use crate::error::{Error, Result};
use crate::image::{ColorSpace, Image};
use crate::mesh::Mesh;
use crate::raster::{Rasterizer, TexelSample};
use crate::ray::{BuildQuality, Hit, Scene};
use crate::tangent::{generate_tangents, TangentFrame, TangentReport};
use glam::Vec3;
use rayon::prelude::*;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::time::Instant;

/// Default ray window (each of front and back) as a fraction of the low mesh's bounding-box
/// diagonal, when neither a distance nor a cage is given.
pub const DEFAULT_WINDOW_FRACTION: f32 = 0.025;

/// How far a conservative edge sample whose ray missed is moved into its triangle before it is
/// traced again, as a fraction of the barycentric range.
const EDGE_NUDGE: f32 = 1e-4;

/// With [`HitSelection::NearestToSurface`], how far behind the low surface point both rays
/// start, as a fraction of the whole window (front + back).
const NEAREST_LEAD: f32 = 0.005;

/// Which high-poly hit a ray keeps (CLI `--hit`, TOML `hit`: `first_from_cage` | `nearest`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum HitSelection {
    /// The hit nearest to the ray origin (the front end of the window, or the cage): Blender's
    /// rule.
    #[default]
    FirstFromCage,
    /// The hit nearest to the low surface point, looking both ways.
    #[serde(rename = "nearest")]
    #[cfg_attr(feature = "cli", value(name = "nearest"))]
    NearestToSurface,
}

/// Which low-poly normal the bake rays follow (the map is always expressed in the low mesh's own
/// shading frame). CLI `--ray-normals`, TOML `ray_normals`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum RayNormals {
    /// The interpolated shading normal: split normals at hard edges give each face its own ray
    /// directions, which leaves gaps (misses) outside convex hard edges.
    #[default]
    Interpolated,
    /// The angle-weighted normal averaged over every corner at the same position
    /// ([`crate::normals::smooth_normals`]), interpolated: rays stay continuous across hard
    /// edges, as with Blender's smooth faces with sharp edges, xNormal's and Substance's
    /// "average normals" option, or a cage made by pushing vertices along averaged normals.
    Averaged,
}

/// Everything that shapes a normal bake.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalBakeOptions {
    /// Map width in texels.
    pub width: u32,
    /// Map height in texels.
    pub height: u32,
    /// Window in front of the low surface (world units); `None` for the default.
    pub max_front: Option<f32>,
    /// Window behind the low surface (world units); `None` for the default.
    pub max_back: Option<f32>,
    /// Store +Y down (DirectX/Unreal) instead of +Y up (OpenGL/glTF/Blender/Unity/Godot).
    pub y_down: bool,
    /// Samples per texel: 1, 4, 9 or 16 (N×N grid).
    pub samples_per_texel: u32,
    /// Bake an object-space map instead of a tangent-space one.
    pub object_space: bool,
    /// Also produce a height map.
    pub height_map: bool,
    /// Match low and high objects by base name.
    pub match_by_name: bool,
    /// Rays pass through high triangles seen from behind.
    pub ignore_backfaces: bool,
    /// Hit selection rule.
    pub hit_selection: HitSelection,
    /// Which low normal the rays follow (no effect with a cage).
    pub ray_normals: RayNormals,
    /// Colour (encoded RGB in [0, 1]) for texels all of whose samples missed; `None` keeps the
    /// low normal.
    pub miss_color: Option<[f32; 3]>,
    /// Dilation margin in texels.
    pub dilate: u32,
}

impl Default for NormalBakeOptions {
    fn default() -> Self {
        NormalBakeOptions {
            width: 1024,
            height: 1024,
            max_front: None,
            max_back: None,
            y_down: false,
            samples_per_texel: 1,
            object_space: false,
            height_map: false,
            match_by_name: false,
            ignore_backfaces: false,
            hit_selection: HitSelection::FirstFromCage,
            ray_normals: RayNormals::Interpolated,
            miss_color: None,
            dilate: 16,
        }
    }
}

/// Wall-clock seconds per stage (file reading and writing excluded).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct NormalBakeSeconds {
    /// MikkTSpace tangent generation (0 when the low mesh had tangents).
    pub tangents: f64,
    /// BVH build(s) over the high mesh.
    pub bvh: f64,
    /// Rasterization and ray casting.
    pub rays: f64,
    /// Dilation.
    pub dilate: f64,
}

/// Counts and settings of a finished bake, for the report.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct NormalBakeStats {
    /// Map width.
    pub width: u32,
    /// Map height.
    pub height: u32,
    /// Samples per texel.
    pub samples_per_texel: u32,
    /// Window in front of the low surface actually used (world units; unused with a cage).
    pub max_front: f32,
    /// Window behind the low surface actually used (world units).
    pub max_back: f32,
    /// Where the window came from: "options", "bounding_box" or "cage".
    pub window_source: &'static str,
    /// Hit selection rule used.
    pub hit_selection: HitSelection,
    /// "tangent" or "object".
    pub space: &'static str,
    /// "y_up" (OpenGL) or "y_down" (DirectX).
    pub y_convention: &'static str,
    /// Texels with at least one sample (before dilation).
    pub texels_baked: usize,
    /// Texels all of whose samples missed.
    pub texels_missed: usize,
    /// Texels some (not all) of whose samples missed.
    pub texels_partly_missed: usize,
    /// Samples traced.
    pub samples: usize,
    /// Samples that found no high surface.
    pub samples_missed: usize,
    /// `100 * texels_missed / texels_baked`.
    pub miss_percent: f64,
    /// Hitting samples whose tangent frame was degenerate (they store the low normal).
    pub degenerate_frames: usize,
    /// What tangent generation did, when the low mesh had no tangents.
    pub tangents_generated: Option<TangentReport>,
    /// Low triangles the rasterizer skipped (degenerate in 3D or UV).
    pub skipped_low_triangles: usize,
    /// Low object names with no high object of the same base name (`match_by_name`).
    pub unmatched_low_objects: Vec<String>,
    /// Seconds per stage.
    pub seconds: NormalBakeSeconds,
    /// Total bake time: tangents, BVH, rasterization, rays and dilation (no file IO).
    pub bake_seconds: f64,
}

/// The outputs of [`bake_normal_map`].
#[derive(Debug, Clone)]
pub struct NormalBake {
    /// RGB, linear, encoded `0.5·n + 0.5`.
    pub normal: Image,
    /// One channel: fraction of each texel's samples that missed (0 outside the charts).
    pub miss_mask: Image,
    /// One channel of signed distances (world units), when requested.
    pub height: Option<Image>,
    /// Texels baked (before dilation), row-major.
    pub coverage: Vec<bool>,
    /// Counts, settings and timings.
    pub stats: NormalBakeStats,
}

/// Bytes a bake of `high` onto `low` with `options` holds at its peak beyond the input meshes:
/// the copy of the low mesh with tangents, the high face normals (12 B per triangle) and ray
/// scene, per texel the tile results (40 B: index, rgb, miss fraction, height, counts), the RGB
/// map (12), the miss mask (4), the height map (4 + 1 for its coverage copy), coverage and its
/// copy (2) and the dilation seeds with their copy (8), and the rasterizer's samples.
pub fn peak_bytes(low: &Mesh, high: &Mesh, options: &NormalBakeOptions) -> u64 {
    let texels = options.width as u64 * options.height as u64;
    let low_copy = low.heap_bytes() + low.positions.len() as u64 * 16;
    let per_texel = 40 + 12 + 4 + if options.height_map { 4 + 1 } else { 0 } + 2 + 8;
    low_copy
        + high.indices.len() as u64 * (12 + crate::ray::PEAK_BYTES_PER_TRIANGLE)
        + texels * per_texel
        + crate::raster::peak_bytes(
            low.indices.len() as u64,
            options.width,
            options.height,
            options.samples_per_texel,
        )
}

/// A signed height `h` (world units, + outward) as a texture value in [0, 1]:
/// `0.5 + 0.5 · h / window`, clamped, so 0.5 is the low surface and 0 and 1 the ends of the ray
/// window (`window` the larger of its front and back distances, [`NormalBake::height_window`]).
#[inline]
pub fn encode_height(h: f32, window: f32) -> f32 {
    (0.5 + 0.5 * h / window).clamp(0.0, 1.0)
}

impl NormalBake {
    /// The half-range of the encoded height map: the larger of the front and back windows.
    pub fn height_window(&self) -> f32 {
        self.stats.max_front.max(self.stats.max_back)
    }

    /// The height map encoded for an integer or block-compressed texture ([`encode_height`]),
    /// when one was baked.
    pub fn encoded_height(&self) -> Option<Image> {
        let window = self.height_window();
        self.height.as_ref().map(|distances| {
            let mut image = distances.clone();
            for v in &mut image.data {
                *v = encode_height(*v, window);
            }
            image
        })
    }
}

/// The name shared by a low/high pair: `name` without a trailing Blender-style `.NNN` copy
/// number and then without a trailing `_low`/`_high`/`_lo`/`_hi`/`_lp`/`_hp` (also with `-`,
/// `.` or a space as separator; the suffix case-insensitive).
pub fn base_name(name: &str) -> &str {
    let mut s = name;
    if let Some((head, tail)) = s.rsplit_once('.') {
        if !tail.is_empty() && tail.bytes().all(|b| b.is_ascii_digit()) {
            s = head;
        }
    }
    if let Some(pos) = s.rfind(['_', '-', '.', ' ']) {
        let tail = s[pos + 1..].to_ascii_lowercase();
        if matches!(tail.as_str(), "low" | "high" | "lo" | "hi" | "lp" | "hp") {
            s = &s[..pos];
        }
    }
    s
}

/// One BVH over a subset of the high mesh, with the map back to high triangle ids.
struct HighGroup {
    scene: Scene,
    /// High triangle id of each local triangle (`None`: identity).
    ids: Option<Vec<u32>>,
}

impl HighGroup {
    fn high_triangle(&self, local: u32) -> u32 {
        match &self.ids {
            Some(ids) => ids[local as usize],
            None => local,
        }
    }
}

/// The high mesh restricted to `tris`, with compact vertices.
fn sub_mesh(high: &Mesh, tris: &[u32]) -> Mesh {
    let mut remap = vec![u32::MAX; high.positions.len()];
    let mut positions = Vec::new();
    let indices = tris
        .iter()
        .map(|&t| {
            high.indices[t as usize].map(|v| {
                if remap[v as usize] == u32::MAX {
                    remap[v as usize] = positions.len() as u32;
                    positions.push(high.positions[v as usize]);
                }
                remap[v as usize]
            })
        })
        .collect();
    Mesh { positions, indices, ..Default::default() }
}

/// Per-sample ray setup shared by all texels.
struct Tracer<'a> {
    low: &'a Mesh,
    cage: Option<&'a Mesh>,
    high: &'a Mesh,
    high_face_normals: Vec<Vec3>,
    groups: Vec<HighGroup>,
    /// Group of each low triangle (`u32::MAX`: none).
    low_group: Option<Vec<u32>>,
    /// Averaged vertex normals of the low mesh, when the rays follow them.
    ray_normals: Option<Vec<Vec3>>,
    front: f32,
    back: f32,
    opts: &'a NormalBakeOptions,
    /// Whether tiles run the x86-64-v3 copy ([`crate::simd::x86_64_v3`]).
    wide: bool,
    /// Whether the eight-lane shading applies (tangent space, with high normals).
    lanes8: bool,
}

/// What one sample found.
struct SampleResult {
    /// Unit vector to accumulate (tangent or object space).
    value: Vec3,
    hit: bool,
    degenerate: bool,
    height: f32,
}

impl Tracer<'_> {
    #[inline(always)]
    fn closest(&self, group: &HighGroup, origin: Vec3, dir: Vec3, max: f32) -> Option<Hit> {
        if self.opts.ignore_backfaces {
            let normals = &self.high_face_normals;
            group.scene.closest_hit_inline(origin, dir, max, |local| {
                normals[group.high_triangle(local) as usize].dot(dir) <= 0.0
            })
        } else {
            group.scene.closest_hit_inline(origin, dir, max, |_| true)
        }
    }

    #[inline(always)]
    fn high_normal(&self, tri: u32, bary: [f32; 3]) -> Vec3 {
        let face = self.high_face_normals[tri as usize];
        match &self.high.normals {
            Some(n) => crate::normals::interpolate(n, self.high, tri, Vec3::from_array(bary)).unwrap_or(face),
            None => face,
        }
    }

    /// Two closest-hit queries in `group` at once (see [`Tracer::closest`]).
    #[inline(always)]
    fn closest2(
        &self,
        group: &HighGroup,
        origins: [Vec3; 2],
        dirs: [Vec3; 2],
        max: [f32; 2],
    ) -> [Option<Hit>; 2] {
        if self.opts.ignore_backfaces {
            let normals = &self.high_face_normals;
            group.scene.closest_hit2_inline(origins, dirs, max, |j, local| {
                normals[group.high_triangle(local) as usize].dot(dirs[j]) <= 0.0
            })
        } else {
            group.scene.closest_hit2_inline(origins, dirs, max, |_, _| true)
        }
    }

    /// The first half of a sample: its rays (none, one or two) and how their hits are read.
    #[inline(always)]
    fn plan(&self, s: &TexelSample) -> Plan<'_> {
        let p = s.position;
        let bary = Vec3::from_array(s.barycentrics);
        let d = match &self.ray_normals {
            Some(n) => crate::normals::interpolate(n, self.low, s.triangle, bary).unwrap_or(s.normal),
            None => s.normal,
        };
        let group = match &self.low_group {
            Some(g) => match g[s.triangle as usize] {
                u32::MAX => None,
                k => Some(&self.groups[k as usize]),
            },
            None => self.groups.first(),
        };
        let mut plan =
            Plan { group, kind: RayKind::None, p, d, lead: 0.0, o: [p; 2], dir: [d; 2], max: [0.0; 2] };
        if group.is_none() {
            return plan;
        }
        if let Some(cage) = self.cage {
            let idx = cage.indices[s.triangle as usize];
            let c = cage.positions[idx[0] as usize] * bary.x
                + cage.positions[idx[1] as usize] * bary.y
                + cage.positions[idx[2] as usize] * bary.z;
            let to_low = p - c;
            let len = to_low.length();
            let (origin, dir, max) = if len > 1e-7 * (1.0 + p.abs().max_element()) {
                (c, to_low / len, len + self.back)
            } else {
                (p, -d, self.back)
            };
            (plan.kind, plan.o[0], plan.dir[0], plan.max[0]) = (RayKind::Cage, origin, dir, max);
            return plan;
        }
        match self.opts.hit_selection {
            HitSelection::FirstFromCage => {
                let origin = p + d * self.front;
                (plan.kind, plan.o[0], plan.dir[0], plan.max[0]) =
                    (RayKind::First, origin, -d, self.front + self.back);
            }
            HitSelection::NearestToSurface => {
                // Both rays start `lead` behind P, so a high surface through P itself (flat areas
                // of a sculpt coincide with the low mesh) is found by both instead of by
                // neither; distances are then measured from P.
                let lead = NEAREST_LEAD * (self.front + self.back);
                plan.kind = RayKind::Nearest;
                plan.lead = lead;
                plan.o = [p - d * lead, p + d * lead];
                plan.dir = [d, -d];
                plan.max = [self.front + lead, self.back + lead];
            }
        }
        plan
    }

    /// What a sample's plan found, from the hits of its rays.
    #[inline(always)]
    fn finish(&self, plan: &Plan, hits: [Option<Hit>; 2]) -> Traced {
        let (p, d) = (plan.p, plan.d);
        // (hit, hit point, outward direction of the ray for the height)
        let found: Option<(Hit, Vec3, Vec3)> = match plan.kind {
            RayKind::None => None,
            RayKind::Cage => {
                let (origin, dir) = (plan.o[0], plan.dir[0]);
                hits[0].map(|h| (h, origin + dir * h.t, -dir))
            }
            RayKind::First => {
                let origin = plan.o[0];
                hits[0].map(|h| (h, origin - d * h.t, d))
            }
            RayKind::Nearest => {
                let lead = plan.lead;
                let from_p = |h: &Hit| (h.t - lead).abs();
                match (hits[0], hits[1]) {
                    (Some(o), Some(i)) if from_p(&i) < from_p(&o) => Some((i, p - d * (i.t - lead), d)),
                    (Some(o), _) => Some((o, p + d * (o.t - lead), d)),
                    (None, Some(i)) => Some((i, p - d * (i.t - lead), d)),
                    (None, None) => None,
                }
            }
        };
        let Some((hit, point, outward)) = found else { return Traced::MISS };
        Traced {
            triangle: plan.group.expect("a hit has a group").high_triangle(hit.triangle),
            barycentrics: hit.barycentrics,
            height: (point - p).dot(outward),
        }
    }

    /// Traces the samples of a tile in order, two rays at a time (the two rays of a
    /// nearest-to-surface sample, or the rays of two consecutive one-ray samples in the same
    /// high group), one at a time otherwise. The same hits as tracing each ray alone.
    #[inline(always)]
    fn trace_all(&self, samples: &[TexelSample], traced: &mut Vec<Traced>) {
        let mut k = 0;
        while k < samples.len() {
            let a = self.plan(&samples[k]);
            let Some(group) = a.group else {
                traced.push(Traced::MISS);
                k += 1;
                continue;
            };
            if a.rays() == 2 {
                let hits = self.closest2(group, a.o, a.dir, a.max);
                traced.push(self.finish(&a, hits));
                k += 1;
                continue;
            }
            if k + 1 < samples.len() {
                let b = self.plan(&samples[k + 1]);
                if b.rays() == 1 && b.group.is_some_and(|g| std::ptr::eq(g, group)) {
                    let [ha, hb] =
                        self.closest2(group, [a.o[0], b.o[0]], [a.dir[0], b.dir[0]], [a.max[0], b.max[0]]);
                    traced.push(self.finish(&a, [ha, None]));
                    traced.push(self.finish(&b, [hb, None]));
                    k += 2;
                    continue;
                }
            }
            let h = self.closest(group, a.o[0], a.dir[0], a.max[0]);
            traced.push(self.finish(&a, [h, None]));
            k += 1;
        }
        self.retry_edge_misses(samples, traced);
    }

    /// A conservative edge sample lies exactly on its triangle's edge, where the ray can slip
    /// between the high triangles that meet there (a low mesh baked onto itself missed 0.1% of
    /// its texels, all on chart borders): such a sample that missed is traced once more from its
    /// point moved a hair ([`EDGE_NUDGE`] of the barycentric range) toward the triangle's centre.
    /// Samples that hit keep their hit, so only former misses change.
    #[inline(never)]
    fn retry_edge_misses(&self, samples: &[TexelSample], traced: &mut [Traced]) {
        for (s, t) in samples.iter().zip(traced.iter_mut()) {
            if s.inside || t.triangle != u32::MAX {
                continue;
            }
            let s = self.nudged(s);
            let plan = self.plan(&s);
            let Some(group) = plan.group else { continue };
            let hits = match plan.rays() {
                2 => self.closest2(group, plan.o, plan.dir, plan.max),
                1 => [
                    group.scene.closest_hit_where(plan.o[0], plan.dir[0], plan.max[0], |local| {
                        !self.opts.ignore_backfaces
                            || self.high_face_normals[group.high_triangle(local) as usize].dot(plan.dir[0])
                                <= 0.0
                    }),
                    None,
                ],
                _ => continue,
            };
            *t = self.finish(&plan, hits);
        }
    }

    /// `s` with its barycentrics pulled toward the triangle's centre by [`EDGE_NUDGE`], its
    /// position and shading normal recomputed there.
    fn nudged(&self, s: &TexelSample) -> TexelSample {
        let b = s.barycentrics.map(|w| w * (1.0 - EDGE_NUDGE) + EDGE_NUDGE / 3.0);
        let idx = self.low.indices[s.triangle as usize];
        let pos = |k: usize| self.low.positions[idx[k] as usize];
        let position = pos(0) * b[0] + pos(1) * b[1] + pos(2) * b[2];
        let normal = match &self.low.normals {
            Some(n) => {
                crate::normals::interpolate(n, self.low, s.triangle, Vec3::from_array(b)).unwrap_or(s.normal)
            }
            None => s.normal,
        };
        TexelSample { barycentrics: b, position, normal, ..*s }
    }

    /// The second half of a sample, from what its ray found: the high normal at the hit in the
    /// map's space.
    #[inline(always)]
    fn shade(&self, s: &TexelSample, r: &Traced) -> SampleResult {
        if r.triangle == u32::MAX {
            let low_value = if self.opts.object_space { s.normal } else { Vec3::Z };
            return SampleResult { value: low_value, hit: false, degenerate: false, height: 0.0 };
        }
        let n_high = self.high_normal(r.triangle, r.barycentrics);
        let height = r.height;
        if self.opts.object_space {
            return SampleResult { value: n_high, hit: true, degenerate: false, height };
        }
        let frame = TangentFrame::at(self.low, s.triangle as usize, Vec3::from_array(s.barycentrics));
        match frame.encode(n_high) {
            Some(ts) => SampleResult { value: ts, hit: true, degenerate: false, height },
            None => SampleResult { value: Vec3::Z, hit: true, degenerate: true, height },
        }
    }
}

/// How a sample's rays are read ([`Tracer::plan`]).
#[derive(Clone, Copy, PartialEq, Eq)]
enum RayKind {
    /// No high group: no ray, a miss.
    None,
    /// One ray from the cage point toward the low surface.
    Cage,
    /// One ray from the front of the window along `-d` ([`HitSelection::FirstFromCage`]).
    First,
    /// Two rays from P, out along `d` and in along `-d` ([`HitSelection::NearestToSurface`]).
    Nearest,
}

/// The rays of one sample.
#[derive(Clone, Copy)]
struct Plan<'a> {
    group: Option<&'a HighGroup>,
    kind: RayKind,
    /// The low surface point and the ray normal there.
    p: Vec3,
    d: Vec3,
    /// How far behind P the nearest-to-surface rays start.
    lead: f32,
    /// The rays' origins, unit directions and lengths ([`Plan::rays`] of them are used).
    o: [Vec3; 2],
    dir: [Vec3; 2],
    max: [f32; 2],
}

impl Plan<'_> {
    /// The rays the sample uses: 0, 1 or 2 (what its kind traces).
    #[inline(always)]
    fn rays(&self) -> usize {
        match self.kind {
            RayKind::None => 0,
            RayKind::Cage | RayKind::First => 1,
            RayKind::Nearest => 2,
        }
    }
}

/// What one sample's ray found.
#[derive(Clone, Copy)]
struct Traced {
    /// High triangle id (`u32::MAX`: the ray missed).
    triangle: u32,
    /// Weights of that triangle's corners at the hit.
    barycentrics: [f32; 3],
    /// Signed distance from the low surface point to the hit along the outward direction.
    height: f32,
}

impl Traced {
    const MISS: Traced = Traced { triangle: u32::MAX, barycentrics: [0.0; 3], height: 0.0 };
}

/// One baked texel.
struct TexelOut {
    index: usize,
    rgb: [f32; 3],
    missed_fraction: f32,
    height: f32,
    samples: u32,
    missed: u32,
    degenerate: u32,
}

/// Rasterizes tile `i` and bakes its texels, on the widest instruction set this CPU has.
///
/// The per-sample work around the rays (normal interpolation, hit selection, tangent-frame
/// encoding) is compiled for x86-64-v3 as well as for the baseline and chosen at run time, like
/// the AO baker's texel loop: the ray kernel's AVX2 entry then inlines into the loop instead of
/// being a call per ray. Both copies compute the same floats (Rust never contracts `a * b + c`
/// into an FMA), so the map does not depend on the CPU; `KILN_PORTABLE_KERNEL=1` forces the
/// baseline copy.
fn bake_tile(tracer: &Tracer, raster: &Rasterizer, i: usize, width: usize) -> Vec<TexelOut> {
    if tracer.wide {
        return bake_tile_x86_64_v3(tracer, raster, i, width);
    }
    bake_tile_impl::<false>(tracer, raster, i, width)
}

crate::simd::compile_twice! {
    /// `bake_tile_impl::<true>` compiled for x86-64-v3 where the CPU has it.
    fn bake_tile_x86_64_v3(tracer: &Tracer, raster: &Rasterizer, i: usize, width: usize) -> Vec<TexelOut> =
        bake_tile_impl::<false>, bake_tile_impl::<true>;
}

/// The texel of samples `k..end` (all of one texel) from their rays' results.
#[inline(always)]
fn texel_out(
    tracer: &Tracer,
    samples: &[TexelSample],
    traced: &[Traced],
    k: usize,
    end: usize,
    width: usize,
) -> TexelOut {
    let (x, y) = (samples[k].x, samples[k].y);
    let mut sum = Vec3::ZERO;
    let (mut missed, mut degenerate, mut hits) = (0u32, 0u32, 0u32);
    let mut height = 0.0f32;
    for (s, t) in samples[k..end].iter().zip(&traced[k..end]) {
        let r = tracer.shade(s, t);
        sum += r.value;
        if r.hit {
            hits += 1;
            height += r.height;
        } else {
            missed += 1;
        }
        degenerate += r.degenerate as u32;
    }
    let count = (end - k) as u32;
    let rgb = if hits == 0 && tracer.opts.miss_color.is_some() {
        tracer.opts.miss_color.unwrap_or_default()
    } else {
        let fallback = if tracer.opts.object_space { samples[k].normal } else { Vec3::Z };
        let mut v = sum.try_normalize().unwrap_or(fallback);
        if tracer.opts.y_down && !tracer.opts.object_space {
            v.y = -v.y;
        }
        (v * 0.5 + Vec3::splat(0.5)).to_array()
    };
    TexelOut {
        index: y as usize * width + x as usize,
        rgb,
        missed_fraction: missed as f32 / count as f32,
        height: if hits > 0 { height / hits as f32 } else { 0.0 },
        samples: count,
        missed,
        degenerate,
    }
}

// Plain loops, no closures: a closure would be a function of its own, compiled without the
// caller's target features. `WIDE`: inlined into `bake_tile_x86_64_v3` (AVX2 available).
#[inline(always)]
fn bake_tile_impl<const WIDE: bool>(
    tracer: &Tracer,
    raster: &Rasterizer,
    i: usize,
    width: usize,
) -> Vec<TexelOut> {
    let samples = raster.rasterize_tile_inline(i);
    // All rays first, then all shading: the shading of one sample (normalisations, the frame
    // inverse: chains of square roots and divisions) does not wait for its ray's traversal, so
    // the shading of consecutive samples overlaps in the CPU (same operations per sample, so
    // the same bits as tracing and shading each sample in turn).
    let mut traced = Vec::with_capacity(samples.len());
    tracer.trace_all(&samples, &mut traced);
    let mut out = Vec::with_capacity(samples.len());
    #[cfg(target_arch = "x86_64")]
    if let (true, Some(v3)) = (WIDE && tracer.lanes8 && raster.supersample() == 1, crate::simd::x86_64_v3()) {
        // One sample per texel: eight texels at a time on AVX2 lanes, the same bits as
        // `texel_out`; lanes that need a fallback (misses, degenerate frames, vanishing
        // normals) are computed by `texel_out` itself.
        let mut k = 0;
        while k < samples.len() {
            let end = (k + 8).min(samples.len());
            let (mask, rgb) = lanes8::shade8(v3, tracer, &samples[k..end], &traced[k..end]);
            for j in k..end {
                if mask >> (j - k) & 1 != 0 {
                    let s = &samples[j];
                    out.push(TexelOut {
                        index: s.y as usize * width + s.x as usize,
                        rgb: rgb[j - k],
                        // As `texel_out` computes them for one hitting sample: 0 / 1 and (0 + h) / 1.
                        missed_fraction: 0.0f32 / 1.0f32,
                        height: (0.0f32 + traced[j].height) / 1.0f32,
                        samples: 1,
                        missed: 0,
                        degenerate: 0,
                    });
                } else {
                    out.push(texel_out(tracer, &samples, &traced, j, j + 1, width));
                }
            }
            k = end;
        }
        return out;
    }
    let mut k = 0;
    while k < samples.len() {
        let (x, y) = (samples[k].x, samples[k].y);
        let mut end = k;
        while end < samples.len() && samples[end].x == x && samples[end].y == y {
            end += 1;
        }
        out.push(texel_out(tracer, &samples, &traced, k, end, width));
        k = end;
    }
    out
}

/// Eight 1-spp samples shaded at once on AVX2 lanes, with the scalar code's bits.
#[cfg(target_arch = "x86_64")]
mod lanes8;

fn validate_options(opts: &NormalBakeOptions) -> Result<u32> {
    let n = match opts.samples_per_texel {
        1 => 1,
        4 => 2,
        9 => 3,
        16 => 4,
        s => return Err(Error::Invalid(format!("samples per texel must be 1, 4, 9 or 16 (got {s})"))),
    };
    for (name, v) in [("max-front", opts.max_front), ("max-back", opts.max_back)] {
        if let Some(v) = v {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::Invalid(format!("--{name} must be a finite distance >= 0 (got {v})")));
            }
        }
    }
    if let Some(c) = opts.miss_color {
        if c.iter().any(|v| !(0.0..=1.0).contains(v)) {
            return Err(Error::Invalid("the miss colour must have components in [0, 1]".into()));
        }
    }
    Ok(n)
}

/// The ray setup of a bake of `high` onto `low` (which has its tangents when the bake needs
/// them), with `n`×`n` samples per texel: the window, the high BVHs, the rasterizer. Fills the
/// window, name-matching and rasterizer fields of `stats`.
fn prepare<'a>(
    low: &'a Mesh,
    high: &'a Mesh,
    cage: Option<&'a Mesh>,
    opts: &'a NormalBakeOptions,
    n: u32,
    wide: bool,
    stats: &mut NormalBakeStats,
) -> Result<(Tracer<'a>, Rasterizer<'a>)> {
    let default_window = DEFAULT_WINDOW_FRACTION * low.bounds().diagonal();
    let front = opts.max_front.unwrap_or(default_window);
    let back = opts.max_back.unwrap_or(default_window);
    stats.max_front = front;
    stats.max_back = back;
    stats.window_source = if cage.is_some() {
        "cage"
    } else if opts.max_front.is_some() && opts.max_back.is_some() {
        "options"
    } else {
        "bounding_box"
    };
    if cage.is_none() && front + back <= 0.0 {
        return Err(Error::Invalid("the ray window is empty (max-front + max-back = 0)".into()));
    }

    // BVHs: at most one ray per sample of each texel, so with few rays per high triangle the
    // cheaper Morton build pays (`BuildQuality::for_workload`; either tree gives the same hits).
    let rays = opts.width as u64 * opts.height as u64 * opts.samples_per_texel as u64;
    let scene =
        |m: &Mesh| Scene::with_quality(&[m], BuildQuality::for_workload(rays, m.indices.len() as u64));
    let high_face_normals: Vec<Vec3> = (0..high.indices.len())
        .into_par_iter()
        .with_min_len(4096)
        .map(|t| high.face_normal_scaled(t).normalize_or_zero())
        .collect();
    let (groups, low_group) = if opts.match_by_name {
        if low.ranges.is_empty() || high.ranges.is_empty() {
            return Err(Error::Invalid(
                "match by name needs named objects in both meshes (glTF nodes or OBJ objects)".into(),
            ));
        }
        let mut by_name: BTreeMap<&str, Vec<u32>> = BTreeMap::new();
        for r in &high.ranges {
            by_name.entry(base_name(&r.name)).or_default().extend(r.start..r.start + r.count);
        }
        let names: Vec<&str> = by_name.keys().copied().collect();
        let groups: Vec<HighGroup> = by_name
            .values()
            .map(|tris| HighGroup { scene: scene(&sub_mesh(high, tris)), ids: Some(tris.clone()) })
            .collect();
        let mut low_group = vec![u32::MAX; low.indices.len()];
        for r in &low.ranges {
            match names.binary_search(&base_name(&r.name)) {
                Ok(k) => low_group[r.start as usize..(r.start + r.count) as usize].fill(k as u32),
                Err(_) => {
                    if !stats.unmatched_low_objects.contains(&r.name) {
                        stats.unmatched_low_objects.push(r.name.clone());
                    }
                }
            }
        }
        (groups, Some(low_group))
    } else {
        (vec![HighGroup { scene: scene(high), ids: None }], None)
    };

    let raster = Rasterizer::new(low, opts.width, opts.height, n)?;
    stats.skipped_low_triangles = raster.skipped_triangles();
    let ray_normals = (opts.ray_normals == RayNormals::Averaged && cage.is_none())
        .then(|| crate::normals::smooth_normals(low));
    let lanes8 =
        !opts.object_space && high.normals.is_some() && low.normals.is_some() && low.tangents.is_some();
    let tracer = Tracer {
        low,
        cage,
        high,
        high_face_normals,
        groups,
        low_group,
        ray_normals,
        front,
        back,
        opts,
        wide: wide && crate::simd::x86_64_v3().is_some(),
        lanes8,
    };
    Ok((tracer, raster))
}

/// Where the normal baker's ray of one low texel met the high mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HighHit {
    /// Texel column.
    pub x: u32,
    /// Texel row (0 = top).
    pub y: u32,
    /// High triangle id (`u32::MAX`: the ray found no high surface in its window).
    pub triangle: u32,
    /// Weights of that triangle's corners at the hit.
    pub barycentrics: [f32; 3],
}

/// The high surface point the normal bake of `high` onto `low` with `opts` finds for each low
/// texel centre (its ray and hit rule, one sample per texel whatever `opts.samples_per_texel`
/// says): the texels of the map in a fixed order, each with its high triangle and
/// barycentrics, or a miss. `low` needs UVs and normals.
pub fn high_hits(
    low: &Mesh,
    high: &Mesh,
    cage: Option<&Mesh>,
    opts: &NormalBakeOptions,
) -> Result<Vec<HighHit>> {
    let opts = NormalBakeOptions { samples_per_texel: 1, object_space: true, ..opts.clone() };
    validate_options(&opts)?;
    validate_meshes(low, high, cage)?;
    let mut stats = NormalBakeStats::default();
    let (tracer, raster) = prepare(low, high, cage, &opts, 1, true, &mut stats)?;
    let per_tile: Vec<Vec<HighHit>> = (0..raster.tile_count())
        .into_par_iter()
        .map(|i| {
            let samples = raster.rasterize_tile(i);
            let mut traced = Vec::with_capacity(samples.len());
            tracer.trace_all(&samples, &mut traced);
            samples
                .iter()
                .zip(&traced)
                .map(|(s, t)| HighHit { x: s.x, y: s.y, triangle: t.triangle, barycentrics: t.barycentrics })
                .collect()
        })
        .collect();
    Ok(per_tile.into_iter().flatten().collect())
}

/// The meshes of a bake are valid: `low` has UVs and normals, a `cage` has `low`'s triangles.
fn validate_meshes(low: &Mesh, high: &Mesh, cage: Option<&Mesh>) -> Result<()> {
    low.validate().map_err(|e| Error::Invalid(format!("low mesh: {e}")))?;
    high.validate().map_err(|e| Error::Invalid(format!("high mesh: {e}")))?;
    if low.uvs.is_none() {
        return Err(Error::Invalid("the low mesh has no UVs (run `kiln atlas` first)".into()));
    }
    if low.normals.is_none() {
        return Err(Error::Invalid("the low mesh has no normals".into()));
    }
    if let Some(c) = cage {
        c.validate().map_err(|e| Error::Invalid(format!("cage: {e}")))?;
        if c.indices.len() != low.indices.len() {
            return Err(Error::Invalid(format!(
                "the cage has {} triangles but the low mesh has {}: a cage must be the low mesh moved outward",
                c.indices.len(),
                low.indices.len()
            )));
        }
    }
    Ok(())
}

/// Bakes a normal map of `high` onto the UVs of `low`. `low` needs UVs and normals; its
/// MikkTSpace tangents are generated when absent. `cage`, when given, must have the low mesh's
/// triangles (same count and corner order).
pub fn bake_normal_map(
    low: &Mesh,
    high: &Mesh,
    cage: Option<&Mesh>,
    opts: &NormalBakeOptions,
) -> Result<NormalBake> {
    bake_normal_map_with(low, high, cage, opts, true)
}

/// [`bake_normal_map`]; `wide = false` runs the baseline copy of the per-texel loop even where
/// the CPU has x86-64-v3 (tests compare the two).
fn bake_normal_map_with(
    low: &Mesh,
    high: &Mesh,
    cage: Option<&Mesh>,
    opts: &NormalBakeOptions,
    wide: bool,
) -> Result<NormalBake> {
    let n = validate_options(opts)?;
    validate_meshes(low, high, cage)?;
    let mut stats = NormalBakeStats {
        width: opts.width,
        height: opts.height,
        samples_per_texel: opts.samples_per_texel,
        hit_selection: opts.hit_selection,
        space: if opts.object_space { "object" } else { "tangent" },
        y_convention: if opts.y_down { "y_down" } else { "y_up" },
        ..Default::default()
    };

    // Tangents (as part of the bake time, like Blender's operator).
    let t0 = Instant::now();
    let low: Cow<Mesh> = if !opts.object_space && low.tangents.is_none() {
        let mut m = low.clone();
        stats.tangents_generated = Some(generate_tangents(&mut m)?);
        Cow::Owned(m)
    } else {
        Cow::Borrowed(low)
    };
    let low = low.as_ref();
    stats.seconds.tangents = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let (tracer, raster) = prepare(low, high, cage, opts, n, wide, &mut stats)?;
    stats.seconds.bvh = t1.elapsed().as_secs_f64();
    let t2 = Instant::now();
    let width = opts.width as usize;
    let per_tile: Vec<Vec<TexelOut>> =
        (0..raster.tile_count()).into_par_iter().map(|i| bake_tile(&tracer, &raster, i, width)).collect();
    stats.seconds.rays = t2.elapsed().as_secs_f64();

    let t3 = Instant::now();
    let background = if opts.object_space { [0.5, 0.5, 0.5] } else { [0.5, 0.5, 1.0] };
    let mut normal = Image::new(opts.width, opts.height, 3, ColorSpace::Linear, 0.0);
    for px in normal.data.chunks_exact_mut(3) {
        px.copy_from_slice(&background);
    }
    let mut miss_mask = Image::new(opts.width, opts.height, 1, ColorSpace::Linear, 0.0);
    let mut height = opts.height_map.then(|| Image::new(opts.width, opts.height, 1, ColorSpace::Linear, 0.0));
    let mut coverage = vec![false; width * opts.height as usize];
    for t in per_tile.iter().flatten() {
        normal.data[t.index * 3..t.index * 3 + 3].copy_from_slice(&t.rgb);
        miss_mask.data[t.index] = t.missed_fraction;
        if let Some(h) = height.as_mut() {
            h.data[t.index] = t.height;
        }
        coverage[t.index] = true;
        stats.texels_baked += 1;
        stats.samples += t.samples as usize;
        stats.samples_missed += t.missed as usize;
        stats.degenerate_frames += t.degenerate as usize;
        if t.missed == t.samples {
            stats.texels_missed += 1;
        } else if t.missed > 0 {
            stats.texels_partly_missed += 1;
        }
    }
    stats.miss_percent = if stats.texels_baked > 0 {
        100.0 * stats.texels_missed as f64 / stats.texels_baked as f64
    } else {
        0.0
    };
    if opts.dilate > 0 {
        if let Some(h) = height.as_mut() {
            dilate(h, &mut coverage.clone(), opts.dilate);
        }
        dilate(&mut normal, &mut coverage.clone(), opts.dilate);
    }
    stats.seconds.dilate = t3.elapsed().as_secs_f64();
    stats.bake_seconds = t0.elapsed().as_secs_f64();
    Ok(NormalBake { normal, miss_mask, height, coverage, stats })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `--hit nearest` missed every texel where the high surface passes through the low one
    /// (25.7 % of the example crate, whose flat panels coincide with its low faces): both rays
    /// started exactly on the high surface and neither reported it.
    #[test]
    fn nearest_hit_finds_a_high_surface_through_the_low_one() {
        use glam::{Vec2, Vec3};
        let quad = |z: f32| Mesh {
            positions: vec![
                Vec3::new(0.0, 0.0, z),
                Vec3::new(1.0, 0.0, z),
                Vec3::new(1.0, 1.0, z),
                Vec3::new(0.0, 1.0, z),
            ],
            normals: Some(vec![Vec3::Z; 4]),
            uvs: Some(vec![
                Vec2::new(0.0, 1.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 0.0),
            ]),
            indices: vec![[0, 1, 2], [0, 2, 3]],
            ..Default::default()
        };
        let (low, high) = (quad(0.0), quad(0.0));
        for hit_selection in [HitSelection::FirstFromCage, HitSelection::NearestToSurface] {
            let opts = NormalBakeOptions { width: 16, height: 16, hit_selection, ..Default::default() };
            let baked = bake_normal_map(&low, &high, None, &opts).unwrap();
            assert_eq!(baked.stats.texels_missed, 0, "{hit_selection:?}: {:?}", baked.stats);
            assert!(baked.stats.texels_baked > 200);
        }
    }

    /// The x86-64-v3 copy of the per-texel loop (two-ray traversal, eight-lane shading) gives
    /// the baseline copy's bits, on a bumpy high grid whose vertex normals include zero and
    /// opposite ones (vanishing interpolations take the fallback), with misses at the border,
    /// for both Y conventions and with supersampling.
    #[test]
    fn wide_and_baseline_texel_loops_agree_bit_for_bit() {
        use glam::{Vec2, Vec3};
        let low = Mesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.1),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            normals: Some(vec![
                Vec3::new(0.1, 0.0, 1.0).normalize(),
                Vec3::Z,
                Vec3::new(0.0, -0.2, 1.0).normalize(),
                Vec3::new(-0.1, 0.1, 1.0).normalize(),
            ]),
            uvs: Some(vec![
                Vec2::new(0.0, 1.0),
                Vec2::new(1.0, 1.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 0.0),
            ]),
            indices: vec![[0, 1, 2], [0, 2, 3]],
            ..Default::default()
        };
        let n = 40u32;
        let (mut positions, mut normals) = (Vec::new(), Vec::new());
        for y in 0..=n {
            for x in 0..=n {
                let (u, v) = (x as f32 / n as f32 * 0.9 + 0.05, y as f32 / n as f32 * 0.9 + 0.05);
                positions.push(Vec3::new(u, v, 0.03 * (u * 17.0).sin() * (v * 13.0).cos() + 0.05 * u * v));
                normals.push(match (x * 7 + y * 3) % 11 {
                    0 => Vec3::ZERO,
                    1 => -Vec3::Z,
                    k => {
                        Vec3::new((k as f32 * 0.7).sin() * 0.3, (k as f32 * 1.3).cos() * 0.3, 1.0).normalize()
                    }
                });
            }
        }
        let mut indices = Vec::new();
        for y in 0..n {
            for x in 0..n {
                let v = |x: u32, y: u32| y * (n + 1) + x;
                indices.push([v(x, y), v(x + 1, y), v(x + 1, y + 1)]);
                indices.push([v(x, y), v(x + 1, y + 1), v(x, y + 1)]);
            }
        }
        let high = Mesh { positions, normals: Some(normals), indices, ..Default::default() };
        for (y_down, samples_per_texel) in [(false, 1), (true, 1), (false, 4)] {
            let opts = NormalBakeOptions {
                width: 64,
                height: 48,
                samples_per_texel,
                y_down,
                height_map: true,
                max_front: Some(0.2),
                max_back: Some(0.2),
                dilate: 2,
                ..Default::default()
            };
            let wide = bake_normal_map_with(&low, &high, None, &opts, true).unwrap();
            let base = bake_normal_map_with(&low, &high, None, &opts, false).unwrap();
            let bits = |img: &Image| img.data.iter().map(|v| v.to_bits()).collect::<Vec<u32>>();
            assert_eq!(bits(&wide.normal), bits(&base.normal), "y_down {y_down}, {samples_per_texel} spp");
            assert_eq!(bits(&wide.miss_mask), bits(&base.miss_mask));
            assert_eq!(bits(wide.height.as_ref().unwrap()), bits(base.height.as_ref().unwrap()));
            assert!(wide.stats.texels_missed > 0 && wide.stats.texels_baked > wide.stats.texels_missed * 2);
            assert_eq!(wide.stats.degenerate_frames, base.stats.degenerate_frames);
        }
    }

    #[test]
    fn base_names_pair_low_and_high() {
        assert_eq!(base_name("bolt_low"), "bolt");
        assert_eq!(base_name("bolt_high"), "bolt");
        assert_eq!(base_name("Bolt_HP.001"), "Bolt");
        assert_eq!(base_name("nut-lo"), "nut");
        assert_eq!(base_name("lowrider"), "lowrider");
        assert_eq!(base_name("panel_2"), "panel_2");
        assert_eq!(base_name(""), "");
    }
}
