//! Ambient occlusion baked by raycasting, with the definition of Cycles' AO bake so the two
//! compare texel for texel (`../shared/reference/blender/README.md`, "How Cycles defines the
//! baked AO"):
//!
//! `AO(p) = (1/π) ∫_Ω V(p, ω, D) max(0, N·ω) dω`, estimated as the mean of the binary
//! visibility `V` over `S` directions drawn with pdf `cos θ / π` about the shading normal `N`
//! (the interpolated vertex normal). `V = 1` when a ray from `p` along `ω` hits nothing within
//! the AO distance `D`; any surface hit occludes, front or back face, of the baked mesh or of the
//! extra occluders; there is no distance falloff. The result lies in [0, 1] (1 = unoccluded) and
//! is linear.
//!
//! Sampling: a shuffled, Owen-scrambled 2D Sobol sequence (Burley 2020, *Practical Hash-based
//! Owen Scrambling*, JCGT 9(4)), seeded from the texel (or vertex) index alone, mapped to the
//! disk with Shirley & Chiu's concentric map (1997) and lifted to the cosine hemisphere (Malley's
//! method). Low-discrepancy samples converge at about `S^-0.75` on AO instead of `S^-0.5`.
//! The hemisphere frame is Duff et al. 2017 (*Building an Orthonormal Basis, Revisited*).
//! Directions are made eight at a time in branch-free lane loops that the compiler vectorises
//! (the Sobol points in the bit-reversed domain without a loop, the concentric map's sine and
//! cosine as polynomials, not libm, so every CPU gives the same bits) and traced as one bundle
//! from the texel's origin ([`Scene::occluded_bundle`]).
//!
//! Origin: the texel's surface point (see [`crate::raster`]: texel centres, and conservative
//! edge texels at the nearest point of their triangle), offset along the geometric normal (turned
//! to the side of `N`) by [`Scene::offset_origin`]; the triangle the ray leaves is skipped, as in
//! Cycles. Directions below the geometric surface (possible because `N` is the smooth normal)
//! are traced too and usually hit the mesh itself, as in Cycles.
//!
//! Shadow-terminator offset (`terminator_offset` = the cutoff `c`, Cycles' *Geometry Offset*,
//! default 0.1; see [`crate::terminator`]): on a smooth-shaded triangle a ray leaving at a grazing
//! angle (`N·ω` or `Ng·ω` below about `c`) starts from the surface point lifted toward the
//! smooth surface the vertex normals describe (Hanika 2021), by a fraction that blends from 0 at
//! `Ng·ω = c` to all of the lift at `Ng·ω = 0`; a lifted ray that leaves below the triangle's plane
//! may hit its own triangle. On coarse meshes this keeps grazing rays from hitting the
//! neighbouring facets (without it Cycles' AO is 0.016 darker on a ~1k-triangle scan). Flat
//! triangles, meshes without normals and `terminator_offset = 0` trace from the surface point
//! alone. Per-vertex AO lifts each vertex as a corner of its incident triangle whose geometric
//! normal is nearest the vertex normal, and skips no triangle.
//!
//! Adaptive sampling (`noise_threshold > 0`): a texel's rays are traced in rounds that end at
//! powers of two (16, 32, 64, … up to `samples`, the maximum; every power-of-two prefix of the
//! sequence is a stratified (0, m, 2)-net). After each round the texel's error is estimated from
//! its own rays alone, `e(n) = sqrt(q (1 − q)) · n^(−3/4)` with `q = (v + ½) / (n + 1)` (`v` of
//! `n` rays unoccluded): the binomial spread at the `n^(−3/4)` rate these Sobol points converge
//! at on AO (measured: RMSE 0.038 → 0.0017 from 16 to 1024 spp on spot), and the texel stops once
//! `e(n) ≤ noise_threshold`. The `½` keeps texels whose every ray so far is unoccluded (or every
//! ray occluded) from stopping at once: they stop at 128 rays for the default threshold 0.002 (64 for
//! 0.004, 512 for 0.0005), because a thin occluder near the horizon can hide from the first 32 rays (on spot, 38%
//! of texels see no occluder in 32 rays, and their bias is up to 0.09). The estimator of Cycles'
//! adaptive sampling (the difference between two halves of the samples) was measured too and is
//! worse here: with binary visibility and stratified points the two halves often agree exactly
//! while the texel is still far from converged (see BENCHMARKS.md, "AO"). Each texel's rounds
//! depend only on its own rays, so the output is the same on any thread count.
//!
//! Texels outside every chart are dilated from the nearest chart texel ([`crate::dilate`]); the
//! rest of the map is 1.0.
//!
//! Cost: `S` any-hit rays per texel (or vertex), or fewer with adaptive sampling; tiles run in parallel with rayon and the output
//! is identical for any thread count.

use crate::dilate::dilate;
use crate::image::{ColorSpace, Image};
use crate::mesh::Mesh;
use crate::normal::{high_hits, HighHit, NormalBakeOptions};
use crate::raster::{Rasterizer, TexelSample};
use crate::ray::{Scene, BUNDLE};
use crate::terminator::{lift_fraction, smooth_surface_lift};
use crate::{Error, Result};
use glam::Vec3;
use rayon::prelude::*;
use std::time::Instant;

/// The default AO distance as a fraction of the baked mesh's bounding-box diagonal.
pub const DEFAULT_DISTANCE_FRACTION: f32 = 0.25;

/// What to bake.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AoSettings {
    /// Rays per texel (or vertex).
    pub samples: u32,
    /// AO distance `D` in world units: hits farther away do not occlude (`f32::INFINITY`: no
    /// limit). `None`: [`DEFAULT_DISTANCE_FRACTION`] of the mesh's bounding-box diagonal.
    pub max_distance: Option<f32>,
    /// Texels of dilation around the charts.
    pub dilate: u32,
    /// Adaptive sampling: a texel (or vertex) stops tracing once its estimated RMS error is at
    /// most this (AO units; see the module documentation); `samples` is then the maximum. `0`:
    /// every texel traces `samples` rays.
    pub noise_threshold: f32,
    /// The shadow-terminator cutoff (Cycles' *Geometry Offset*, in [0, 1]; see the module
    /// documentation): `0` traces every ray from the surface point.
    pub terminator_offset: f32,
}

/// Which surface an AO map is traced from (CLI: `--high` given or not; TOML `from`: `low` |
/// `high`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "snake_case")]
pub enum AoSource {
    /// The baked (low) mesh itself, with the occluders ([`bake_ao_map`]).
    #[default]
    Low,
    /// The high mesh at the points the normal-bake rays find ([`bake_ao_map_from_high`]).
    High,
}

/// The default [`AoSettings::noise_threshold`].
pub const DEFAULT_NOISE_THRESHOLD: f32 = 0.002;

/// The default [`AoSettings::terminator_offset`]: Cycles' default.
pub use crate::terminator::DEFAULT_TERMINATOR_OFFSET;

/// The first round of an adaptive bake: rays every texel traces at least.
pub const ADAPTIVE_MIN_SAMPLES: u32 = 16;

impl Default for AoSettings {
    fn default() -> Self {
        AoSettings {
            samples: 256,
            max_distance: None,
            dilate: 8,
            noise_threshold: DEFAULT_NOISE_THRESHOLD,
            terminator_offset: DEFAULT_TERMINATOR_OFFSET,
        }
    }
}

impl AoSettings {
    /// `samples` rays at every texel (no adaptive stop) within `max_distance`, no dilation, and
    /// Cycles' terminator offset: the settings of a comparison with a reference bake.
    pub fn fixed(samples: u32, max_distance: f32) -> Self {
        AoSettings {
            samples,
            max_distance: Some(max_distance),
            dilate: 0,
            noise_threshold: 0.0,
            ..Self::default()
        }
    }

    /// The AO distance used for `mesh`.
    pub fn distance_for(&self, mesh: &Mesh) -> f32 {
        self.max_distance.unwrap_or_else(|| DEFAULT_DISTANCE_FRACTION * mesh.bounds().diagonal())
    }

    /// The first setting out of its range, as its flag and what is wrong with it: `samples` at
    /// least 1, a given `max_distance` positive, `noise_threshold` in [0, 1), `terminator_offset`
    /// in [0, 1].
    pub fn problem(&self) -> Option<(&'static str, String)> {
        if self.samples == 0 {
            return Some(("--samples", "must be at least 1".into()));
        }
        if let Some(d) = self.max_distance {
            if d.is_nan() || d <= 0.0 {
                return Some(("--max-distance", format!("must be positive (got {d})")));
            }
        }
        let t = self.noise_threshold;
        if !(t.is_finite() && (0.0..1.0).contains(&t)) {
            return Some(("--noise-threshold", format!("must be in [0, 1) (got {t})")));
        }
        let c = self.terminator_offset;
        if !(0.0..=1.0).contains(&c) {
            return Some(("--terminator-offset", format!("must be in [0, 1] (got {c})")));
        }
        None
    }

    fn check(&self) -> Result<()> {
        match self.problem() {
            Some((flag, what)) => Err(Error::Invalid(format!("{flag} {what}"))),
            None => Ok(()),
        }
    }
}

/// Wall-clock seconds of each stage of a bake (file reading and writing excluded).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AoTimings {
    /// BVH build over the mesh and occluders.
    pub bvh_seconds: f64,
    /// Rasterization and ray tracing (done together, tile by tile).
    pub trace_seconds: f64,
    /// Dilation.
    pub dilate_seconds: f64,
}

impl AoTimings {
    /// Everything Blender's bake operator time covers: BVH, rasterization, rays, dilation.
    pub fn bake_seconds(&self) -> f64 {
        self.bvh_seconds + self.trace_seconds + self.dilate_seconds
    }
}

/// A baked AO map.
#[derive(Debug, Clone)]
pub struct AoMap {
    /// One linear channel, 1 = unoccluded.
    pub image: Image,
    /// Texels that carry a baked value (before dilation), row-major.
    pub baked: Vec<bool>,
    /// Texels baked (with a centre inside a chart or conservative edge texels).
    pub texels: u64,
    /// Texels of the charts left to dilation because their normal-bake ray found no high
    /// surface ([`bake_ao_map_from_high`]; 0 for a bake of the mesh itself).
    pub missed: u64,
    /// Rays traced (`texels × samples` without adaptive sampling, fewer with it).
    pub rays: u64,
    /// AO distance used, world units.
    pub max_distance: f32,
    /// Triangles the rasterizer left out (degenerate, or UVs beyond ±16).
    pub skipped_triangles: usize,
    /// Stage times.
    pub timings: AoTimings,
}

/// Per-vertex AO.
#[derive(Debug, Clone)]
pub struct AoVertices {
    /// AO per vertex of the mesh, 1 = unoccluded.
    pub values: Vec<f32>,
    /// Rays traced (`vertices × samples` without adaptive sampling, fewer with it).
    pub rays: u64,
    /// AO distance used, world units.
    pub max_distance: f32,
    /// Stage times (no dilation).
    pub timings: AoTimings,
}

/// Bytes an AO map bake of `mesh` at `width × height`, with `occluders`, holds at its peak
/// beyond the meshes themselves: the ray scene over every triangle, per texel the (index, value)
/// tile results (8 B), the f32 map (4), the baked and covered masks (2) and the dilation seeds
/// with their copy (8), and the rasterizer ([`crate::raster::peak_bytes`]).
pub fn peak_bytes(mesh: &Mesh, occluders: &[Mesh], width: u32, height: u32) -> u64 {
    let texels = width as u64 * height as u64;
    scene_triangles(mesh, occluders) * crate::ray::PEAK_BYTES_PER_TRIANGLE
        + texels * (8 + 4 + 2 + 8)
        + crate::raster::peak_bytes(mesh.indices.len() as u64, width, height, 1)
}

/// Bytes an AO map bake of `low` from `high` ([`bake_ao_map_from_high`]) at `width × height`
/// holds at its peak beyond the meshes: the normal baker's ray scene over the high mesh and the
/// AO scene over the high mesh and the occluders, per texel the high hit (24 B), the tile results
/// (12), the f32 map (4), the baked and covered masks (2) and the dilation seeds with their copy
/// (8), and the rasterizer of the low mesh.
pub fn peak_bytes_from_high(low: &Mesh, high: &Mesh, occluders: &[Mesh], width: u32, height: u32) -> u64 {
    let texels = width as u64 * height as u64;
    (high.indices.len() as u64 + scene_triangles(high, occluders)) * crate::ray::PEAK_BYTES_PER_TRIANGLE
        + texels * (24 + 12 + 4 + 2 + 8)
        + crate::raster::peak_bytes(low.indices.len() as u64, width, height, 1)
}

/// Bytes a per-vertex AO bake ([`bake_ao_vertices`]) holds at its peak beyond the meshes: the
/// ray scene, and per vertex the smooth normal (12 B), the AO value (4) and its colour (16).
pub fn peak_bytes_per_vertex(mesh: &Mesh, occluders: &[Mesh]) -> u64 {
    scene_triangles(mesh, occluders) * crate::ray::PEAK_BYTES_PER_TRIANGLE
        + mesh.positions.len() as u64 * (12 + 4 + 16)
}

fn scene_triangles(mesh: &Mesh, occluders: &[Mesh]) -> u64 {
    mesh.indices.len() as u64 + occluders.iter().map(|m| m.indices.len() as u64).sum::<u64>()
}

/// Bakes the AO map of `mesh` (which needs UVs) at `width × height`, with `occluders` casting
/// occlusion too. `progress` is called with the number of texels finished, tile by tile.
pub fn bake_ao_map(
    mesh: &Mesh,
    occluders: &[&Mesh],
    width: u32,
    height: u32,
    settings: &AoSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<AoMap> {
    settings.check()?;
    let raster = Rasterizer::new(mesh, width, height, 1)?;
    let distance = settings.distance_for(mesh);
    let t0 = Instant::now();
    let scene = build_scene(mesh, occluders);
    let bvh_seconds = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let sampling = Sampling::new(settings, distance, mesh);
    let tiles: Vec<Vec<(u32, f32, u32)>> = (0..raster.tile_count())
        .into_par_iter()
        .map(|i| {
            let texels = raster.rasterize_tile(i);
            let out = shade(&scene, &texels, width, &sampling);
            let t = raster.tile(i);
            progress(((t.x1 - t.x0) * (t.y1 - t.y0)) as u64);
            out
        })
        .collect();
    let trace_seconds = t1.elapsed().as_secs_f64();

    let mut map = assemble(width, height, tiles.into_iter().flatten(), settings.dilate, distance);
    map.skipped_triangles = raster.skipped_triangles();
    map.timings.bvh_seconds = bvh_seconds;
    map.timings.trace_seconds = trace_seconds;
    Ok(map)
}

/// The AO map of `width × height` texels holding the traced `(texel, AO, rays)` values, dilated
/// by `dilate` texels; its dilation time set, the other timings and counts left at zero.
fn assemble(
    width: u32,
    height: u32,
    traced: impl IntoIterator<Item = (u32, f32, u32)>,
    dilate_texels: u32,
    distance: f32,
) -> AoMap {
    let t = Instant::now();
    let mut image = Image::new(width, height, 1, ColorSpace::Linear, 1.0);
    let mut baked = vec![false; (width * height) as usize];
    let (mut texels, mut rays) = (0u64, 0u64);
    for (i, v, n) in traced {
        image.data[i as usize] = v;
        baked[i as usize] = true;
        texels += 1;
        rays += n as u64;
    }
    let mut covered = baked.clone();
    dilate(&mut image, &mut covered, dilate_texels);
    let dilate_seconds = t.elapsed().as_secs_f64();
    AoMap {
        image,
        baked,
        texels,
        missed: 0,
        rays,
        max_distance: distance,
        skipped_triangles: 0,
        timings: AoTimings { bvh_seconds: 0.0, trace_seconds: 0.0, dilate_seconds },
    }
}

/// Bakes the AO map of `low` from the high mesh: per low texel centre, the high surface point
/// the normal bake with `projection` and `cage` finds ([`crate::normal::high_hits`]: its ray
/// window, cage and hit rule; the map size is `projection.width × projection.height`), and AO there about the
/// high mesh's interpolated normal, against the high mesh and `occluders` (the low mesh casts
/// nothing), skipping the high triangle the point lies on; the terminator offset acts on the
/// high triangles. This is what Blender's selected-to-active AO bake computes. Texels whose ray
/// finds no high surface are not baked (they are filled by dilation, like the padding) and are
/// counted in [`AoMap::missed`]. `max_distance: None` takes the default fraction of `low`'s
/// diagonal.
pub fn bake_ao_map_from_high(
    low: &Mesh,
    high: &Mesh,
    cage: Option<&Mesh>,
    occluders: &[&Mesh],
    projection: &NormalBakeOptions,
    settings: &AoSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<AoMap> {
    settings.check()?;
    let (width, height) = (projection.width, projection.height);
    let distance = settings.distance_for(low);
    let t0 = Instant::now();
    let hits = high_hits(low, high, cage, projection)?;
    let scene = build_scene(high, occluders);
    let bvh_seconds = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let sampling = Sampling::new(settings, distance, high);
    // Without normals the high is shaded flat, as the rasterizer shades a low without them.
    let high_normals = high.normals.as_deref();
    let chunk = 4096;
    let results: Vec<(u32, f32, u32)> = hits
        .par_chunks(chunk)
        .flat_map_iter(|c| {
            let out: Vec<(u32, f32, u32)> = c
                .iter()
                .filter(|h| h.triangle != u32::MAX)
                .map(|h| {
                    let s = high_sample(high, high_normals, h);
                    let (ao, rays) = texel_ao_dispatch(&scene, &s, width, &sampling);
                    (h.y * width + h.x, ao, rays)
                })
                .collect();
            progress(c.len() as u64);
            out
        })
        .collect();
    let trace_seconds = t1.elapsed().as_secs_f64();

    let mut map = assemble(width, height, results, settings.dilate, distance);
    map.missed = hits.iter().filter(|h| h.triangle == u32::MAX).count() as u64;
    map.timings.bvh_seconds = bvh_seconds;
    map.timings.trace_seconds = trace_seconds;
    Ok(map)
}

/// The high surface point of `hit` as a texel sample of the high mesh (its position, unit
/// shading normal: the interpolated vertex normal, or the face normal without normals).
fn high_sample(high: &Mesh, normals: Option<&[Vec3]>, hit: &HighHit) -> TexelSample {
    let t = hit.triangle;
    let idx = high.indices[t as usize];
    let b = hit.barycentrics;
    let pos = |k: usize| high.positions[idx[k] as usize];
    let position = pos(0) * b[0] + pos(1) * b[1] + pos(2) * b[2];
    let geometric_normal = high.face_normal_scaled(t as usize).normalize_or_zero();
    let normal = normals
        .map(|n| {
            (n[idx[0] as usize] * b[0] + n[idx[1] as usize] * b[1] + n[idx[2] as usize] * b[2])
                .normalize_or_zero()
        })
        .filter(|n| *n != Vec3::ZERO)
        .unwrap_or(geometric_normal);
    TexelSample {
        x: hit.x,
        y: hit.y,
        sub: 0,
        triangle: t,
        barycentrics: b,
        uv: glam::Vec2::ZERO,
        inside: true,
        position,
        normal,
        geometric_normal,
    }
}

crate::simd::compile_twice! {
    /// [`texel_ao`] on the widest instruction set this CPU has (as [`shade`]).
    fn texel_ao_dispatch(scene: &Scene, s: &TexelSample, width: u32, sampling: &Sampling<'_>) -> (f32, u32) = texel_ao;
}

/// Bakes AO at every vertex of `mesh`, about its vertex normal (the mesh's normals, or
/// angle-weighted smooth normals when it has none). `progress` is called with vertices done.
pub fn bake_ao_vertices(
    mesh: &Mesh,
    occluders: &[&Mesh],
    settings: &AoSettings,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<AoVertices> {
    settings.check()?;
    mesh.validate().map_err(Error::Invalid)?;
    let distance = settings.distance_for(mesh);
    let t0 = Instant::now();
    let scene = build_scene(mesh, occluders);
    let bvh_seconds = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let computed;
    let normals = match &mesh.normals {
        Some(n) => n,
        None => {
            computed = crate::normals::smooth_normals(mesh);
            &computed
        }
    };
    let sampling = Sampling::new(settings, distance, mesh);
    let corners = sampling.terminator.as_ref().map(|_| lift_corners(mesh, normals));
    let (values, rays): (Vec<f32>, Vec<u32>) = (0..mesh.positions.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|v| {
            let n = normals[v].normalize_or_zero();
            let corner = corners.as_ref().map_or(NO_CORNER, |c| c[v]);
            let value = if n == Vec3::ZERO {
                (1.0, 0)
            } else {
                vertex_ao(&scene, mesh.positions[v], n, v as u32, corner, &sampling)
            };
            if v % 1024 == 1023 {
                progress(1024);
            }
            value
        })
        .unzip();
    Ok(AoVertices {
        values,
        rays: rays.iter().map(|&n| n as u64).sum(),
        max_distance: distance,
        timings: AoTimings { bvh_seconds, trace_seconds: t1.elapsed().as_secs_f64(), dilate_seconds: 0.0 },
    })
}

fn build_scene(mesh: &Mesh, occluders: &[&Mesh]) -> Scene {
    let mut all = Vec::with_capacity(1 + occluders.len());
    all.push(mesh);
    all.extend_from_slice(occluders);
    Scene::new(&all)
}

/// How many rays a texel traces, how far they reach, and where they start.
struct Sampling<'a> {
    /// Rays per texel (the maximum with adaptive sampling).
    samples: u32,
    /// [`AoSettings::noise_threshold`]; 0 = fixed sampling.
    threshold: f32,
    /// AO distance.
    distance: f32,
    /// The shadow-terminator offset, `None` when off (cutoff 0, or a mesh without normals).
    terminator: Option<Terminator<'a>>,
}

impl<'a> Sampling<'a> {
    /// The sampling `settings` ask for, at AO distance `distance`, from the surface of `mesh`.
    fn new(settings: &AoSettings, distance: f32, mesh: &'a Mesh) -> Self {
        Sampling {
            samples: settings.samples,
            threshold: settings.noise_threshold,
            distance,
            terminator: Terminator::new(mesh, settings.terminator_offset),
        }
    }
}

/// What the shadow-terminator offset needs of the baked mesh (the first mesh of the scene).
struct Terminator<'a> {
    /// [`AoSettings::terminator_offset`], > 0.
    cutoff: f32,
    mesh: &'a Mesh,
    normals: &'a [Vec3],
}

impl<'a> Terminator<'a> {
    fn new(mesh: &'a Mesh, cutoff: f32) -> Option<Terminator<'a>> {
        let normals = mesh.normals.as_deref()?;
        (cutoff > 0.0).then_some(Terminator { cutoff, mesh, normals })
    }

    /// The lift of the point with barycentrics `w` of triangle `t`, with `ng` its geometric
    /// normal on the side of the shading normal.
    #[inline(always)]
    fn lift(&self, t: u32, w: [f32; 3], ng: Vec3) -> Vec3 {
        let idx = self.mesh.indices[t as usize];
        let v = idx.map(|i| self.mesh.positions[i as usize]);
        let n = idx.map(|i| self.normals[i as usize].normalize_or_zero());
        if n[0] == n[1] && n[1] == n[2] {
            // A flat-shaded triangle (Cycles lifts only smooth-shaded ones).
            return Vec3::ZERO;
        }
        let lift = smooth_surface_lift(v, n, w, ng);
        if lift.is_finite() {
            lift
        } else {
            Vec3::ZERO
        }
    }
}

/// Where the rays of one texel (or vertex) start: the surface point nudged off its triangle, and
/// with the terminator offset the lift and what decides its fraction per ray.
#[derive(Clone, Copy)]
struct Origin {
    /// The surface point moved off the surface ([`Scene::offset_origin`]).
    base: Vec3,
    /// The triangle rays skip unless a lifted ray goes below it (`u32::MAX`: none).
    skip: u32,
    /// The full lift (zero: no terminator offset here).
    lift: Vec3,
    /// The unit geometric normal on the side of the shading normal (lift fractions, and the side
    /// below which a lifted ray may hit its own triangle).
    ng: Vec3,
    /// The cutoff.
    cutoff: f32,
}

/// No incident triangle to lift a vertex with.
const NO_CORNER: (u32, u8) = (u32::MAX, 0);

/// Per vertex, the incident triangle whose geometric normal is nearest the vertex normal, and
/// the vertex's corner in it ([`NO_CORNER`] for a vertex of no triangle).
fn lift_corners(mesh: &Mesh, normals: &[Vec3]) -> Vec<(u32, u8)> {
    let mut best = vec![(NO_CORNER, f32::NEG_INFINITY); mesh.positions.len()];
    for (t, idx) in mesh.indices.iter().enumerate() {
        let ng = mesh.face_normal_scaled(t).normalize_or_zero();
        for (k, &v) in idx.iter().enumerate() {
            let d = ng.dot(normals[v as usize].normalize_or_zero());
            if ng != Vec3::ZERO && d > best[v as usize].1 {
                best[v as usize] = ((t as u32, k as u8), d);
            }
        }
    }
    best.into_iter().map(|(c, _)| c).collect()
}

crate::simd::compile_twice! {
    /// `(texel index, AO, rays traced)` of each sample, on the widest instruction set this CPU
    /// has.
    ///
    /// The sampling and shading around the rays (the ray kernel has its own AVX2 dispatch) are
    /// compiled for x86-64-v3 as well as for the baseline (`simd::compile_twice!`),
    /// instead of building the whole crate with `-C target-cpu`, which would make binaries fail
    /// on older CPUs. Both copies compute the same floats, so the output does not depend on the
    /// CPU.
    fn shade(scene: &Scene, texels: &[TexelSample], width: u32, sampling: &Sampling<'_>) -> Vec<(u32, f32, u32)> =
        shade_portable;
}

#[inline(always)]
fn shade_portable(
    scene: &Scene,
    texels: &[TexelSample],
    width: u32,
    sampling: &Sampling<'_>,
) -> Vec<(u32, f32, u32)> {
    // A plain loop, not an iterator chain: the closure of `map` would be a function of its own,
    // compiled without the caller's target features.
    let mut out = Vec::with_capacity(texels.len());
    for s in texels {
        let (ao, rays) = texel_ao(scene, s, width, sampling);
        out.push((s.y * width + s.x, ao, rays));
    }
    out
}

crate::simd::compile_twice! {
    /// AO at vertex `v` (position `p`, unit normal `n`, lifted as corner `corner.1` of triangle
    /// `corner.0`) and the rays it took, on the widest instruction set this CPU has (as
    /// [`shade`]).
    fn vertex_ao(scene: &Scene, p: Vec3, n: Vec3, v: u32, corner: (u32, u8), sampling: &Sampling<'_>) -> (f32, u32) =
        vertex_ao_portable;
}

#[inline(always)]
fn vertex_ao_portable(
    scene: &Scene,
    p: Vec3,
    n: Vec3,
    v: u32,
    corner: (u32, u8),
    sampling: &Sampling<'_>,
) -> (f32, u32) {
    let mut origin =
        Origin { base: scene.offset_origin(p, n), skip: u32::MAX, lift: Vec3::ZERO, ng: n, cutoff: 0.0 };
    if let (Some(term), true) = (&sampling.terminator, corner != NO_CORNER) {
        let (t, k) = corner;
        let ng = term.mesh.face_normal_scaled(t as usize).normalize_or_zero();
        let ng = if ng.dot(n) < 0.0 { -ng } else { ng };
        let mut w = [0.0; 3];
        w[k as usize] = 1.0;
        origin.lift = term.lift(t, w, ng);
        origin.ng = ng;
        origin.cutoff = term.cutoff;
    }
    ao_at(scene, &origin, n, v, sampling)
}

/// AO of one texel sample and the rays it took.
#[inline(always)]
fn texel_ao(scene: &Scene, s: &TexelSample, width: u32, sampling: &Sampling<'_>) -> (f32, u32) {
    let origin = texel_origin(scene, s, sampling);
    ao_at(scene, &origin, s.normal, s.y * width + s.x, sampling)
}

/// Where the rays of texel sample `s` start.
#[inline(always)]
fn texel_origin(scene: &Scene, s: &TexelSample, sampling: &Sampling<'_>) -> Origin {
    let n = s.normal;
    let ng = if s.geometric_normal.dot(n) < 0.0 { -s.geometric_normal } else { s.geometric_normal };
    let base = scene.offset_origin(s.position, ng);
    let (lift, cutoff) = match &sampling.terminator {
        Some(term) => (term.lift(s.triangle, s.barycentrics, ng), term.cutoff),
        None => (Vec3::ZERO, 0.0),
    };
    Origin { base, skip: s.triangle, lift, ng, cutoff }
}

/// The cosine-weighted visible fraction at `origin` about unit `n`, from up to
/// `sampling.samples` rays scrambled by `seed`; and the rays traced.
#[inline(always)]
fn ao_at(scene: &Scene, origin: &Origin, n: Vec3, seed: u32, sampling: &Sampling<'_>) -> (f32, u32) {
    let frame = Frame::new(n);
    let seq = Sequence::new(seed);
    let samples = sampling.samples;
    let adaptive = sampling.threshold > 0.0;
    let mut visible = 0u32;
    let mut i = 0u32;
    let mut round_end = if adaptive { ADAPTIVE_MIN_SAMPLES.min(samples) } else { samples };
    loop {
        while i < round_end {
            let count = (round_end - i).min(LANES as u32);
            let dirs = directions(&seq, &frame, i);
            let occluded = if origin.lift == Vec3::ZERO {
                scene.occluded_bundle(origin.base, &dirs, count as usize, sampling.distance, origin.skip)
            } else {
                let (origins, skips) = lifted_origins(origin, n, &dirs);
                scene.occluded_rays(&origins, &dirs, &skips, count as usize, sampling.distance)
            };
            visible += count - occluded.count_ones();
            i += count;
        }
        if i >= samples || converged(visible, i, sampling.threshold) {
            break;
        }
        round_end = i.saturating_mul(2).min(samples);
    }
    (visible as f32 / i as f32, i)
}

/// Per ray of a bundle, its origin with the terminator offset's lift (the fraction of
/// [`lift_fraction`]) and the triangle it skips: the one it leaves, unless it is lifted and
/// leaves below that triangle's plane.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lane loops: one index across several arrays
fn lifted_origins(o: &Origin, n: Vec3, dirs: &[[f32; BUNDLE]; 3]) -> ([[f32; BUNDLE]; 3], [u32; BUNDLE]) {
    let mut origins = [[0.0; BUNDLE]; 3];
    let mut skips = [o.skip; BUNDLE];
    for j in 0..BUNDLE {
        let d = Vec3::new(dirs[0][j], dirs[1][j], dirs[2][j]);
        let ng_dot_l = o.ng.dot(d);
        let f = lift_fraction(o.cutoff, n.dot(d), ng_dot_l);
        let p = if f > 0.0 { o.base + o.lift * f } else { o.base };
        if f > 0.0 && ng_dot_l <= 0.0 {
            skips[j] = u32::MAX;
        }
        for (a, v) in p.to_array().into_iter().enumerate() {
            origins[a][j] = v;
        }
    }
    (origins, skips)
}

/// Whether a texel with `visible` of `n` rays unoccluded has an estimated RMS error
/// `sqrt(q (1 − q)) · n^(−3/4)`, `q = (visible + ½) / (n + 1)`, of at most `threshold`. Computed
/// with correctly rounded operations only (no `powf`), so every CPU decides alike.
#[inline]
pub fn converged(visible: u32, n: u32, threshold: f32) -> bool {
    let n = n as f64;
    let q = (visible as f64 + 0.5) / (n + 1.0);
    let t = threshold as f64;
    q * (1.0 - q) <= t * t * n * n.sqrt()
}

/// The rays the baker traces for texel sample `s` of a `width`-wide map: `(origin, unit
/// direction)` for each of `samples` samples, the triangle they skip being `s.triangle`. For
/// benchmarks and cross-checks against other ray engines.
/// (Traced without the terminator offset.)
pub fn texel_rays(scene: &Scene, s: &TexelSample, width: u32, samples: u32) -> Vec<(Vec3, Vec3)> {
    let n = s.normal;
    let ng = if s.geometric_normal.dot(n) < 0.0 { -s.geometric_normal } else { s.geometric_normal };
    let origin = scene.offset_origin(s.position, ng);
    let (frame, seq) = (Frame::new(n), Sequence::new(s.y * width + s.x));
    (0..samples)
        .step_by(LANES)
        .flat_map(|base| {
            let d = directions(&seq, &frame, base);
            (0..LANES.min((samples - base) as usize))
                .map(move |j| (origin, Vec3::new(d[0][j], d[1][j], d[2][j])))
        })
        .collect()
}

/// Directions are made [`LANES`] at a time (one ray bundle), in lane loops the compiler
/// vectorises.
const LANES: usize = crate::ray::BUNDLE;

/// The hemisphere frame about a unit normal `n`: tangent `t`, bitangent `b`, `n`.
struct Frame {
    t: Vec3,
    b: Vec3,
    n: Vec3,
}

impl Frame {
    #[inline(always)]
    fn new(n: Vec3) -> Frame {
        let (t, b) = orthonormal_basis(n);
        Frame { t, b, n }
    }
}

/// World-space unit directions (structure-of-arrays) of samples `base .. base + LANES` of `seq`
/// in `frame`, each as [`sobol_owen_2d`] and [`cosine_hemisphere`] make it.
#[inline(always)]
#[allow(clippy::needless_range_loop)] // lane loops: one index across several arrays
fn directions(seq: &Sequence, frame: &Frame, base: u32) -> [[f32; LANES]; 3] {
    let mut d = [[0.0; LANES]; 3];
    let (t, b, n) = (frame.t, frame.b, frame.n);
    for j in 0..LANES {
        let (u1, u2) = seq.point(base.wrapping_add(j as u32));
        let [x, y, z] = concentric_cosine(u1, u2);
        let w = [t.x * x + b.x * y + n.x * z, t.y * x + b.y * y + n.y * z, t.z * x + b.z * y + n.z * z];
        let inv = 1.0 / (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
        for a in 0..3 {
            d[a][j] = w[a] * inv;
        }
    }
    d
}

/// Orthonormal tangent and bitangent for unit `n` (Duff et al. 2017).
#[inline]
pub fn orthonormal_basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), Vec3::new(b, sign + n.y * n.y * a, -n.y))
}

/// A direction in the local frame (z = normal) with pdf `cos θ / π`, from a point of [0, 1)²:
/// concentric map to the disk (Shirley & Chiu 1997), then lifted to the hemisphere.
#[inline]
pub fn cosine_hemisphere(u1: f32, u2: f32) -> Vec3 {
    Vec3::from_array(concentric_cosine(u1, u2))
}

/// [`cosine_hemisphere`] without branches (so lane loops vectorise) and without libm (so every
/// CPU and build gives the same bits): the disk point is `r (cos φ, sin φ)` with `r` the
/// coordinate of larger magnitude and `φ = π/4 · (smaller / larger)`, the two swapped in the
/// quadrants where `|v| ≥ |u|` (there `φ = π/2 − π/4 · u/v`).
#[inline(always)]
fn concentric_cosine(u1: f32, u2: f32) -> [f32; 3] {
    let (a, b) = (2.0 * u1 - 1.0, 2.0 * u2 - 1.0);
    let wide = a * a > b * b;
    let (r, small) = if wide { (a, b) } else { (b, a) };
    // r = 0 only at the centre (a = b = 0), where the point is (0, 0).
    let q = if r == 0.0 { 0.0 } else { small / r };
    let (s, c) = sin_cos_quarter(std::f32::consts::FRAC_PI_4 * q);
    let (x, y) = if wide { (r * c, r * s) } else { (r * s, r * c) };
    [x, y, (1.0 - x * x - y * y).max(0.0).sqrt()]
}

/// `(sin p, cos p)` for `|p| ≤ π/4`, by their Taylor polynomials to degree 9 and 10 (truncation
/// error below 2·10⁻⁹ there, under the rounding of `f32`), in plain multiplies and adds.
#[inline(always)]
fn sin_cos_quarter(p: f32) -> (f32, f32) {
    let p2 = p * p;
    let s = p + p * p2 * (-1.0 / 6.0 + p2 * (1.0 / 120.0 + p2 * (-1.0 / 5040.0 + p2 * (1.0 / 362_880.0))));
    let c = 1.0
        + p2 * (-0.5
            + p2 * (1.0 / 24.0 + p2 * (-1.0 / 720.0 + p2 * (1.0 / 40_320.0 + p2 * (-1.0 / 3_628_800.0)))));
    (s, c)
}

/// Point `index` of a shuffled, Owen-scrambled 2D Sobol sequence in [0, 1)² (Burley 2020),
/// scrambled by `seed`.
#[inline]
pub fn sobol_owen_2d(index: u32, seed: u32) -> (f32, f32) {
    Sequence::new_raw(seed).point(index)
}

/// The three Owen scramblings of one texel's (or vertex's) sequence: the index shuffle and one
/// per dimension (Burley 2020).
#[derive(Clone, Copy)]
struct Sequence {
    shuffle: Scramble,
    x: Scramble,
    y: Scramble,
}

impl Sequence {
    /// The sequence of texel (or vertex) `index`.
    #[inline(always)]
    fn new(index: u32) -> Sequence {
        Sequence::new_raw(hash(index))
    }

    #[inline(always)]
    fn new_raw(seed: u32) -> Sequence {
        Sequence {
            shuffle: Scramble::new(seed),
            x: Scramble::new(hash_combine(seed, 0)),
            y: Scramble::new(hash_combine(seed, 1)),
        }
    }

    /// Point `index`: the index is Owen-scrambled (shuffled), then Sobol's two dimensions of the
    /// shuffled index are Owen-scrambled. Written in the bit-reversed domain the hash works in,
    /// so it needs four bit reversals and no loop: with `h` the scrambled reversed index and
    /// `i' = reverse(h)`, dimension 0 is `reverse(i')` (the van der Corput radical inverse) and
    /// dimension 1 is `reverse(P i')` for Sobol's second generator matrix `P` (Pascal's triangle
    /// mod 2, [`pascal`]).
    #[inline(always)]
    fn point(&self, index: u32) -> (f32, f32) {
        let h = self.shuffle.permute(index.reverse_bits());
        let shuffled = h.reverse_bits();
        let x = self.x.permute(shuffled).reverse_bits();
        let y = self.y.permute(pascal(shuffled)).reverse_bits();
        // The top 24 bits, exactly (values below 2²⁴ convert exactly through i32).
        let f = |v: u32| (v >> 8) as i32 as f32 * (1.0 / 16_777_216.0);
        (f(x), f(y))
    }
}

/// Sobol's second dimension of `index`, bit-reversed: bit `m` of the result is the parity of
/// the bits `k` of `index` with `m ⊆ k` (as bit sets), since the generator matrix's column `k`
/// holds the binomial coefficients `C(k, m)` mod 2 (direction numbers `v_{k+1} = v_k ^ (v_k >>
/// 1)`) and `C(k, m)` is odd exactly when `m ⊆ k` (Lucas). That superset parity is a 5-step
/// butterfly over the 5-bit positions.
#[inline(always)]
fn pascal(mut v: u32) -> u32 {
    v ^= (v >> 1) & 0x5555_5555;
    v ^= (v >> 2) & 0x3333_3333;
    v ^= (v >> 4) & 0x0f0f_0f0f;
    v ^= (v >> 8) & 0x00ff_00ff;
    v ^= v >> 16;
    v
}

/// One Owen scrambling: Burley's improved Laine–Karras permutation of a bit-reversed value.
#[derive(Clone, Copy)]
struct Scramble {
    add: u32,
    mul: u32,
}

impl Scramble {
    #[inline(always)]
    fn new(seed: u32) -> Scramble {
        Scramble { add: seed, mul: (seed >> 16) | 1 }
    }

    /// Each output bit depends only on the input bits below it (in the reversed domain: each
    /// digit of the original value depends only on the digits above it), which is what makes it an
    /// Owen scrambling.
    #[inline(always)]
    fn permute(self, mut v: u32) -> u32 {
        v ^= v.wrapping_mul(0x3d20_adea);
        v = v.wrapping_add(self.add);
        v = v.wrapping_mul(self.mul);
        v ^= v.wrapping_mul(0x0552_6c56);
        v ^= v.wrapping_mul(0x53a2_2864);
        v
    }
}

/// A 32-bit integer hash (the "lowbias32" finaliser of Chris Wellons' hash prospector).
#[inline]
fn hash(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x21f0_aaad);
    x ^= x >> 15;
    x = x.wrapping_mul(0x735a_2d97);
    x ^= x >> 15;
    x
}

#[inline]
fn hash_combine(seed: u32, v: u32) -> u32 {
    seed ^ (v.wrapping_add(0x9e37_79b9).wrapping_add(seed << 6).wrapping_add(seed >> 2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sobol_points_stratify_the_unit_square() {
        // Any power-of-two prefix of a scrambled (0, 2)-sequence puts one point in each of the
        // 2^k elementary intervals of every shape; check 16 points on a 4×4 grid.
        for seed in [0, 1, 12345, u32::MAX] {
            let mut cells = [0; 16];
            for i in 0..16 {
                let (x, y) = sobol_owen_2d(i, hash(seed));
                assert!((0.0..1.0).contains(&x) && (0.0..1.0).contains(&y));
                cells[(x * 4.0) as usize + 4 * (y * 4.0) as usize] += 1;
            }
            assert_eq!(cells, [1; 16], "seed {seed}");
        }
    }

    /// Burley's reference formulation, written the direct way: Owen scrambling as
    /// reverse–permute–reverse, and Sobol's second dimension by its direction numbers.
    fn sobol_owen_2d_reference(index: u32, seed: u32) -> (f32, f32) {
        let nus = |x: u32, seed: u32| Scramble::new(seed).permute(x.reverse_bits()).reverse_bits();
        let dim1 = |mut index: u32| {
            let (mut v, mut r) = (1u32 << 31, 0u32);
            while index != 0 {
                if index & 1 != 0 {
                    r ^= v;
                }
                index >>= 1;
                v ^= v >> 1;
            }
            r
        };
        let i = nus(index, seed);
        let x = nus(i.reverse_bits(), hash_combine(seed, 0));
        let y = nus(dim1(i), hash_combine(seed, 1));
        let f = |v: u32| (v >> 8) as f32 * (1.0 / 16_777_216.0);
        (f(x), f(y))
    }

    #[test]
    fn sobol_points_match_the_direct_formulation_bit_for_bit() {
        let mut seed = 1u32;
        for k in 0..200 {
            seed = hash(seed.wrapping_add(k));
            for i in (0..300).chain([4095, 65_535, 1 << 20, u32::MAX - 1, u32::MAX]) {
                let (a, b) = (sobol_owen_2d(i, seed), sobol_owen_2d_reference(i, seed));
                assert_eq!((a.0.to_bits(), a.1.to_bits()), (b.0.to_bits(), b.1.to_bits()), "{i} {seed}");
            }
        }
    }

    #[test]
    fn polynomial_sin_cos_is_accurate_on_the_quarter_circle() {
        for k in -1000..=1000 {
            let p = std::f32::consts::FRAC_PI_4 * (k as f32 / 1000.0);
            let (s, c) = sin_cos_quarter(p);
            assert!((s as f64 - (p as f64).sin()).abs() < 1.2e-7, "sin {p}");
            assert!((c as f64 - (p as f64).cos()).abs() < 1.2e-7, "cos {p}");
        }
    }

    #[test]
    fn concentric_map_matches_the_trigonometric_form() {
        // The branch-free map against Shirley & Chiu's map written with libm's sin/cos.
        let direct = |u1: f32, u2: f32| {
            let (a, b) = (2.0 * u1 as f64 - 1.0, 2.0 * u2 as f64 - 1.0);
            let (r, phi) = if a == 0.0 && b == 0.0 {
                (0.0, 0.0)
            } else if a * a > b * b {
                (a, std::f64::consts::FRAC_PI_4 * (b / a))
            } else {
                (b, std::f64::consts::FRAC_PI_2 - std::f64::consts::FRAC_PI_4 * (a / b))
            };
            let (x, y) = (r * phi.cos(), r * phi.sin());
            [x, y, (1.0 - x * x - y * y).max(0.0).sqrt()]
        };
        for i in 0..=64 {
            for j in 0..=64 {
                let (u1, u2) = (i as f32 / 64.0, j as f32 / 64.0 * 0.999_999);
                let (got, want) = (concentric_cosine(u1, u2), direct(u1, u2));
                for a in 0..3 {
                    // z near the rim is sqrt of a small difference: compare z² there.
                    let tol = if a == 2 { 2e-3 } else { 4e-7 };
                    assert!((got[a] as f64 - want[a]).abs() < tol, "{u1} {u2} axis {a}: {got:?} {want:?}");
                }
                let len = got.iter().map(|v| (*v as f64).powi(2)).sum::<f64>();
                assert!((len - 1.0).abs() < 1e-6, "{u1} {u2}: |d|² {len}");
            }
        }
    }

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn bundled_directions_are_the_scalar_directions() {
        // What the baker traces (lane loops) is what `sobol_owen_2d` and `cosine_hemisphere` give.
        let n = Vec3::new(0.3, -0.5, 0.8).normalize();
        let (frame, seq) = (Frame::new(n), Sequence::new(77));
        for base in [0u32, 8, 248, 1 << 16] {
            let d = directions(&seq, &frame, base);
            for j in 0..LANES {
                let (u1, u2) = sobol_owen_2d(base + j as u32, hash(77));
                let l = cosine_hemisphere(u1, u2);
                let w = frame.t * l.x + frame.b * l.y + frame.n * l.z;
                let got = Vec3::new(d[0][j], d[1][j], d[2][j]);
                assert!((got - w.normalize()).abs().max_element() < 1e-6, "{base}+{j}");
                assert!(got.dot(n) >= -1e-6 && (got.length() - 1.0).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn both_compiled_copies_of_the_shading_give_the_same_bits() {
        // A floor under a tilted plate: every texel partly occluded. `shade` runs the
        // x86-64-v3 copy where the CPU has it; `shade_portable` here is the baseline build.
        let mut positions = Vec::new();
        let mut uvs = Vec::new();
        let mut indices = Vec::new();
        let quads = [
            [
                Vec3::new(-1.0, 0.0, -1.0),
                Vec3::new(1.0, 0.0, -1.0),
                Vec3::new(1.0, 0.0, 1.0),
                Vec3::new(-1.0, 0.0, 1.0),
            ],
            [
                Vec3::new(-0.5, 0.3, -0.5),
                Vec3::new(0.5, 0.1, -0.5),
                Vec3::new(0.5, 0.6, 0.5),
                Vec3::new(-0.5, 0.6, 0.5),
            ],
        ];
        for (k, q) in quads.iter().enumerate() {
            let b = positions.len() as u32;
            positions.extend_from_slice(q);
            let (u0, u1) = (k as f32 * 0.5 + 0.02, k as f32 * 0.5 + 0.48);
            uvs.extend_from_slice(&[
                glam::Vec2::new(u0, 0.02),
                glam::Vec2::new(u1, 0.02),
                glam::Vec2::new(u1, 0.98),
                glam::Vec2::new(u0, 0.98),
            ]);
            indices.extend_from_slice(&[[b, b + 1, b + 2], [b, b + 2, b + 3]]);
        }
        let mesh = Mesh { positions, uvs: Some(uvs), indices, ..Default::default() };
        let mesh = Mesh { normals: Some(crate::normals::smooth_normals(&mesh)), ..mesh };
        let raster = Rasterizer::new(&mesh, 24, 24, 1).unwrap();
        let scene = build_scene(&mesh, &[]);
        let texels: Vec<TexelSample> =
            (0..raster.tile_count()).flat_map(|i| raster.rasterize_tile(i)).collect();
        assert!(texels.len() > 200);
        for (samples, threshold) in [(61, 0.0), (256, DEFAULT_NOISE_THRESHOLD)] {
            let sampling = Sampling { samples, threshold, distance: 2.0, terminator: None };
            let (a, b) =
                (shade(&scene, &texels, 24, &sampling), shade_portable(&scene, &texels, 24, &sampling));
            let bits =
                |v: &[(u32, f32, u32)]| v.iter().map(|&(i, ao, n)| (i, ao.to_bits(), n)).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b));
            assert!(a.iter().any(|t| t.1 < 0.9) && a.iter().all(|t| (0.0..=1.0).contains(&t.1)));
            for (v, (&p, &n)) in mesh.positions.iter().zip(mesh.normals.as_ref().unwrap()).enumerate() {
                let (a, b) = (
                    vertex_ao(&scene, p, n, v as u32, NO_CORNER, &sampling),
                    vertex_ao_portable(&scene, p, n, v as u32, NO_CORNER, &sampling),
                );
                assert_eq!((a.0.to_bits(), a.1), (b.0.to_bits(), b.1));
            }
        }
    }

    #[test]
    fn cosine_hemisphere_has_the_right_mean_cosine() {
        // E[cos θ] = 2/3 for pdf cos θ / π.
        let n = 4096;
        let mean: f32 = (0..n)
            .map(|i| {
                let (a, b) = sobol_owen_2d(i, 7);
                cosine_hemisphere(a, b).z
            })
            .sum::<f32>()
            / n as f32;
        assert!((mean - 2.0 / 3.0).abs() < 1e-3, "{mean}");
    }

    #[test]
    fn unanimous_texels_stop_only_after_many_rays() {
        // Every ray unoccluded (or every ray occluded) so far: the ½ prior keeps the texel going.
        let first_stop = |t: f32, all_visible: bool| {
            let mut n = ADAPTIVE_MIN_SAMPLES;
            while !converged(if all_visible { n } else { 0 }, n, t) {
                n *= 2;
            }
            n
        };
        for all_visible in [true, false] {
            assert_eq!(first_stop(DEFAULT_NOISE_THRESHOLD, all_visible), 128);
            assert_eq!(first_stop(0.004, all_visible), 64);
            assert_eq!(first_stop(0.0005, all_visible), 512);
        }
        // A half-occluded texel at the default threshold needs more than 1024 rays.
        assert!(!converged(512, 1024, DEFAULT_NOISE_THRESHOLD));
        assert!(converged(1024, 2048, DEFAULT_NOISE_THRESHOLD));
        // Fewer occluded rays, earlier stop: 1 of 256 occluded stops, 16 of 256 does not.
        assert!(converged(255, 256, DEFAULT_NOISE_THRESHOLD));
        assert!(!converged(240, 256, DEFAULT_NOISE_THRESHOLD));
    }

    #[test]
    fn basis_is_orthonormal() {
        for n in
            [Vec3::Z, -Vec3::Z, Vec3::X, Vec3::new(0.3, -0.5, 0.8).normalize(), Vec3::new(0.0, 0.0, -1.0)]
        {
            let (t, b) = orthonormal_basis(n);
            assert!(t.dot(n).abs() < 1e-6 && b.dot(n).abs() < 1e-6 && t.dot(b).abs() < 1e-6);
            assert!((t.length() - 1.0).abs() < 1e-6 && (b.length() - 1.0).abs() < 1e-6);
        }
    }
}
