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
//!
//! Origin: the texel's surface point (see [`crate::raster`]: texel centres, and conservative
//! edge texels at the nearest point of their triangle), offset along the geometric normal (turned
//! to the side of `N`) by [`Scene::offset_origin`]; the triangle the ray leaves is skipped, as in
//! Cycles. Directions below the geometric surface (possible because `N` is the smooth normal)
//! are traced too and usually hit the mesh itself, as in Cycles.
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
use crate::raster::{Rasterizer, TexelSample};
use crate::ray::Scene;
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
}

/// The default [`AoSettings::noise_threshold`].
pub const DEFAULT_NOISE_THRESHOLD: f32 = 0.002;

/// The first round of an adaptive bake: rays every texel traces at least.
pub const ADAPTIVE_MIN_SAMPLES: u32 = 16;

impl Default for AoSettings {
    fn default() -> Self {
        AoSettings { samples: 256, max_distance: None, dilate: 8, noise_threshold: DEFAULT_NOISE_THRESHOLD }
    }
}

impl AoSettings {
    /// The AO distance used for `mesh`.
    pub fn distance_for(&self, mesh: &Mesh) -> f32 {
        self.max_distance.unwrap_or_else(|| DEFAULT_DISTANCE_FRACTION * mesh.bounds().diagonal())
    }

    fn check(&self) -> Result<()> {
        if self.samples == 0 {
            return Err(Error::Invalid("--samples must be at least 1".into()));
        }
        if let Some(d) = self.max_distance {
            if d.is_nan() || d <= 0.0 {
                return Err(Error::Invalid(format!("--max-distance must be positive (got {d})")));
            }
        }
        let t = self.noise_threshold;
        if !(t.is_finite() && (0.0..1.0).contains(&t)) {
            return Err(Error::Invalid(format!("--noise-threshold must be in [0, 1) (got {t})")));
        }
        Ok(())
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

/// Bytes an AO map bake of `width × height` over `triangles` triangles (mesh and occluders)
/// needs at its peak: the BVH and its triangles, the float map, the masks, the dilation seeds
/// and the encoded output.
pub fn estimate_memory(triangles: u64, width: u32, height: u32) -> u64 {
    let texels = width as u64 * height as u64;
    // The ray scene peaks at about 270 B per triangle (leaf packets, 8-wide nodes, the binned-SAH
    // build's references and boxes; `ray_bench` on a 131k-triangle mesh).
    let bvh = triangles * 280;
    // f32 map, baked mask, dilation seeds ×2 and covered mask, encoded 16-bit output (×2 slack).
    bvh + texels * (4 + 1 + 8 + 1 + 4)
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
    let sampling = Sampling { samples: settings.samples, threshold: settings.noise_threshold, distance };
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

    let t2 = Instant::now();
    let mut image = Image::new(width, height, 1, ColorSpace::Linear, 1.0);
    let mut baked = vec![false; (width * height) as usize];
    let (mut texels, mut rays) = (0u64, 0u64);
    for (i, v, n) in tiles.into_iter().flatten() {
        image.data[i as usize] = v;
        baked[i as usize] = true;
        texels += 1;
        rays += n as u64;
    }
    let mut covered = baked.clone();
    dilate(&mut image, &mut covered, settings.dilate);
    let dilate_seconds = t2.elapsed().as_secs_f64();
    Ok(AoMap {
        image,
        baked,
        texels,
        rays,
        max_distance: distance,
        skipped_triangles: raster.skipped_triangles(),
        timings: AoTimings { bvh_seconds, trace_seconds, dilate_seconds },
    })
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
    let sampling = Sampling { samples: settings.samples, threshold: settings.noise_threshold, distance };
    let (values, rays): (Vec<f32>, Vec<u32>) = (0..mesh.positions.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|v| {
            let n = normals[v].normalize_or_zero();
            let value = if n == Vec3::ZERO {
                (1.0, 0)
            } else {
                let origin = scene.offset_origin(mesh.positions[v], n);
                ao_at(&scene, origin, n, u32::MAX, v as u32, &sampling)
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

/// How many rays a texel traces, and how far they reach.
struct Sampling {
    /// Rays per texel (the maximum with adaptive sampling).
    samples: u32,
    /// [`AoSettings::noise_threshold`]; 0 = fixed sampling.
    threshold: f32,
    /// AO distance.
    distance: f32,
}

/// `(texel index, AO, rays traced)` of each sample, on the widest instruction set this CPU has.
///
/// The sampling and shading around the rays (the ray kernel has its own AVX2 dispatch) are
/// compiled for x86-64-v3 (AVX2, FMA, BMI) as well as for the baseline. Instead of building the
/// whole crate with `-C target-cpu`, which would make binaries fail on older CPUs, the kernel is
/// compiled twice and chosen at run time. Both copies compute the same floats: Rust never
/// contracts `a * b + c` into an FMA on its own, so the output does not depend on the CPU.
/// Set `KILN_PORTABLE_KERNEL=1` to force the baseline copy (for benchmarks).
fn shade(scene: &Scene, texels: &[TexelSample], width: u32, sampling: &Sampling) -> Vec<(u32, f32, u32)> {
    #[cfg(target_arch = "x86_64")]
    if crate::ray::wide_kernel_available() {
        // SAFETY: the CPU supports every feature the function is compiled with (checked above).
        return unsafe { shade_x86_64_v3(scene, texels, width, sampling) };
    }
    shade_portable(scene, texels, width, sampling)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn shade_x86_64_v3(
    scene: &Scene,
    texels: &[TexelSample],
    width: u32,
    sampling: &Sampling,
) -> Vec<(u32, f32, u32)> {
    shade_portable(scene, texels, width, sampling)
}

#[inline(always)]
fn shade_portable(
    scene: &Scene,
    texels: &[TexelSample],
    width: u32,
    sampling: &Sampling,
) -> Vec<(u32, f32, u32)> {
    texels
        .iter()
        .map(|s| {
            let (ao, rays) = texel_ao(scene, s, width, sampling);
            (s.y * width + s.x, ao, rays)
        })
        .collect()
}

/// AO of one texel sample and the rays it took.
#[inline(always)]
fn texel_ao(scene: &Scene, s: &TexelSample, width: u32, sampling: &Sampling) -> (f32, u32) {
    let n = s.normal;
    let ng = if s.geometric_normal.dot(n) < 0.0 { -s.geometric_normal } else { s.geometric_normal };
    let origin = scene.offset_origin(s.position, ng);
    ao_at(scene, origin, n, s.triangle, s.y * width + s.x, sampling)
}

/// The cosine-weighted visible fraction at `origin` about unit `n`, from up to
/// `sampling.samples` rays scrambled by `seed`, skipping triangle `skip`; and the rays traced.
#[inline(always)]
fn ao_at(scene: &Scene, origin: Vec3, n: Vec3, skip: u32, seed: u32, sampling: &Sampling) -> (f32, u32) {
    let (t, b) = orthonormal_basis(n);
    let seed = hash(seed);
    let samples = sampling.samples;
    let adaptive = sampling.threshold > 0.0;
    let mut visible = 0u32;
    let mut i = 0u32;
    let mut round_end = if adaptive { ADAPTIVE_MIN_SAMPLES.min(samples) } else { samples };
    loop {
        while i < round_end {
            let (u1, u2) = sobol_owen_2d(i, seed);
            let local = cosine_hemisphere(u1, u2);
            let dir = (t * local.x + b * local.y + n * local.z).normalize();
            if !scene.occluded(origin, dir, sampling.distance, skip) {
                visible += 1;
            }
            i += 1;
        }
        if i >= samples || converged(visible, i, sampling.threshold) {
            break;
        }
        round_end = i.saturating_mul(2).min(samples);
    }
    (visible as f32 / i as f32, i)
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
pub fn texel_rays(scene: &Scene, s: &TexelSample, width: u32, samples: u32) -> Vec<(Vec3, Vec3)> {
    let n = s.normal;
    let ng = if s.geometric_normal.dot(n) < 0.0 { -s.geometric_normal } else { s.geometric_normal };
    let origin = scene.offset_origin(s.position, ng);
    let (t, b) = orthonormal_basis(n);
    let seed = hash(s.y * width + s.x);
    (0..samples)
        .map(|i| {
            let (u1, u2) = sobol_owen_2d(i, seed);
            let l = cosine_hemisphere(u1, u2);
            (origin, (t * l.x + b * l.y + n * l.z).normalize())
        })
        .collect()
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
    let (a, b) = (2.0 * u1 - 1.0, 2.0 * u2 - 1.0);
    let (r, phi) = if a == 0.0 && b == 0.0 {
        (0.0, 0.0)
    } else if a * a > b * b {
        (a, std::f32::consts::FRAC_PI_4 * (b / a))
    } else {
        (b, std::f32::consts::FRAC_PI_2 - std::f32::consts::FRAC_PI_4 * (a / b))
    };
    let (s, c) = phi.sin_cos();
    let (x, y) = (r * c, r * s);
    Vec3::new(x, y, (1.0 - x * x - y * y).max(0.0).sqrt())
}

/// Point `index` of a shuffled, Owen-scrambled 2D Sobol sequence in [0, 1)² (Burley 2020).
#[inline]
pub fn sobol_owen_2d(index: u32, seed: u32) -> (f32, f32) {
    let i = nested_uniform_scramble(index, seed);
    let x = nested_uniform_scramble(i.reverse_bits(), hash_combine(seed, 0));
    let y = nested_uniform_scramble(sobol_dim1(i), hash_combine(seed, 1));
    let f = |v: u32| (v >> 8) as f32 * (1.0 / 16_777_216.0);
    (f(x), f(y))
}

/// The second Sobol dimension (direction numbers `v_{k+1} = v_k ^ (v_k >> 1)`), bit-reversed
/// into [0, 2³²) like the first (`index.reverse_bits()`).
#[inline]
fn sobol_dim1(mut index: u32) -> u32 {
    let mut v = 1u32 << 31;
    let mut r = 0;
    while index != 0 {
        if index & 1 != 0 {
            r ^= v;
        }
        index >>= 1;
        v ^= v >> 1;
    }
    r
}

/// Owen scrambling of `x` by hashing its reversed bits (Burley 2020, improved Laine–Karras
/// permutation).
#[inline]
fn nested_uniform_scramble(x: u32, seed: u32) -> u32 {
    let mut v = x.reverse_bits();
    v ^= v.wrapping_mul(0x3d20_adea);
    v = v.wrapping_add(seed);
    v = v.wrapping_mul((seed >> 16) | 1);
    v ^= v.wrapping_mul(0x0552_6c56);
    v ^= v.wrapping_mul(0x53a2_2864);
    v.reverse_bits()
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
