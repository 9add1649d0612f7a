//! Ray queries against triangle meshes: one BVH over any number of meshes, any-hit occlusion
//! with a maximum distance, and closest hit returning the triangle, its barycentrics and the
//! distance.
//!
//! kiln's own single-ray kernel, built the way Embree's is for incoherent rays (Wald et al. 2008,
//! *Getting Rid of Packets*; Wald et al. 2014, *Embree*): an 8-wide BVH whose child boxes are
//! stored structure-of-arrays so one 8-lane slab test checks all children of a node, leaves of
//! four-triangle packets with precomputed edges tested at once, an any-hit that returns on the
//! first hit, and a closest hit that shrinks the ray as it finds hits, visits nearer children
//! first and drops stack entries behind the best hit ([`bvh`] for the layout and the collapse,
//! [`sah`] and [`morton`] for the binary BVHs it is collapsed from, a binned-SAH one or a
//! cheaper Morton-code one ([`BuildQuality`]), [`kernel`] for the traversal). Triangles are intersected on both sides (Möller & Trumbore 1997), so back faces
//! occlude like front faces, as in Cycles.
//!
//! Conventions and units:
//! - Triangle ids are global: the triangles of the first mesh passed to [`Scene::new`] come
//!   first, then those of the second, and so on ([`Scene::locate`] maps back).
//! - Directions must be unit length; distances `t` are world units along the ray; a hit counts
//!   when `0 < t < max_distance` (a ray does not hit a surface exactly at its origin).
//! - Barycentrics are `[w0, w1, w2]`, the weights of the triangle's corners in `indices` order.
//! - Closest-hit ties (two triangles at exactly the same `t`, e.g. a ray through a shared edge)
//!   go to the lower triangle id, so results do not depend on the traversal order.
//!
//! Determinism: the kernel exists twice, a portable one and, on x86-64-v3 CPUs, one in
//! `std::arch` intrinsics (`kernel/avx2.rs`, chosen by [`crate::simd::level`]). Both perform the same IEEE operations in
//! the same order (no FMA), so results are bit-identical whichever runs, on any thread count.
//!
//! Traps the kernel avoids, and which matter to anyone changing it:
//! - a direction component of `-0.0` gives `1/d = -∞`: near and far planes are chosen by the
//!   sign bit of `1/d`, not by `d < 0`, so those rays traverse correctly (obvhs 0.4's CWBVH
//!   missed them);
//! - a ray parallel to a slab and starting exactly on its plane gives `0 · ∞ = NaN`: the slab
//!   test's `max`/`min` drop a NaN, which counts the plane as inside (never a lost hit);
//! - child boxes are padded by a few ULPs-worth of their size so rounding in the slab test never
//!   culls a triangle the triangle test would hit; there is no near cull (obvhs' CWBVH culled
//!   boxes nearer than 1e-4 units, which the previous wrapper dodged by rescaling the scene);
//! - rays with a non-finite origin or direction hit nothing (no NaN reaches the traversal).
//!
//! Self-intersection: [`Scene::offset_origin`] moves a surface point along its geometric normal
//! by a scale-aware distance (32 ULPs of the point's largest coordinate plus 1e-7 of the scene
//! diagonal, which keeps it tiny next to the geometry even when a huge occluder sets the
//! diagonal; after Wächter & Binder 2019, *A Fast and Robust Method for Avoiding
//! Self-Intersection*, Ray Tracing Gems ch. 6), and every query can skip one triangle (the one
//! the ray leaves), as Cycles does.
//!
//! Cost: building is O(n log n) (see BENCHMARKS.md); a query is O(log n) node visits. The scene
//! is `Sync`: trace from any number of threads.

mod bvh;
mod kernel;
mod morton;
mod sah;
#[cfg(test)]
mod tests;

use crate::mesh::Mesh;
use crate::simd::{self, X86_64V3};

/// Bytes per triangle a [`Scene`] holds at its peak, with the BVH builder's temporaries and the
/// loader's transient copies: an upper bound (the binned-SAH build and 8-wide BVH peak at about
/// 270 B per triangle beyond the mesh).
pub const PEAK_BYTES_PER_TRIANGLE: u64 = 480;
#[cfg(test)]
use bvh::Prepared;
use bvh::{Triangles, WideBvh};
use glam::Vec3;
use kernel::{Best, Portable, RayPre};

/// Rays per bundle of [`Scene::occluded_bundle`].
pub const BUNDLE: usize = kernel::BUNDLE;

/// A closest-hit result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Global triangle id (see [`Scene::locate`]).
    pub triangle: u32,
    /// Weights of the triangle's three corners at the hit point (they sum to 1).
    pub barycentrics: [f32; 3],
    /// Distance from the ray origin to the hit, in world units.
    pub t: f32,
}

/// One BVH over the triangles of one or more meshes.
pub struct Scene {
    /// `None` when no triangle can be hit (every ray misses).
    bvh: Option<WideBvh>,
    /// First global triangle id of each mesh, plus the total at the end.
    offsets: Vec<u32>,
    /// Bounding-box diagonal of all triangles, world units.
    diagonal: f32,
    /// The AVX2 kernel runs with this token ([`crate::simd::x86_64_v3`]).
    wide: Option<X86_64V3>,
}

/// Which binary BVH the wide BVH is collapsed from: build time against traversal speed.
///
/// The choice changes only speed: every query returns the same hit on either tree (closest-hit
/// ties go to the lower triangle id whatever the traversal order).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BuildQuality {
    /// Binned surface-area heuristic ([`sah`]): the faster traversal, for many rays per
    /// triangle (the default).
    #[default]
    Sah,
    /// Morton codes ([`morton`], a linear BVH): a several times cheaper build whose traversal
    /// is somewhat slower, for few rays per triangle (e.g. a 512² normal map of a dense mesh).
    Fast,
}

impl BuildQuality {
    /// Rays per triangle below which [`BuildQuality::Fast`] pays: its build saves more time
    /// than its slower traversal costs (see BENCHMARKS.md, "Normal maps").
    pub const FAST_BELOW_RAYS_PER_TRIANGLE: u64 = 8;

    /// The quality for a scene of `triangles` that will answer about `rays` queries.
    pub fn for_workload(rays: u64, triangles: u64) -> BuildQuality {
        if rays < triangles.saturating_mul(Self::FAST_BELOW_RAYS_PER_TRIANGLE) {
            BuildQuality::Fast
        } else {
            BuildQuality::Sah
        }
    }
}

impl Scene {
    /// Builds one BVH over the triangles of `meshes` (in world space). Degenerate triangles are
    /// kept in the numbering (they never report a hit), so triangle ids stay those of the meshes.
    pub fn new(meshes: &[&Mesh]) -> Scene {
        Scene::with_quality(meshes, BuildQuality::Sah)
    }

    /// [`Scene::new`] with the BVH builder `quality` (see [`BuildQuality::for_workload`]).
    pub fn with_quality(meshes: &[&Mesh], quality: BuildQuality) -> Scene {
        let mut offsets = Vec::with_capacity(meshes.len() + 1);
        let mut total = 0u32;
        for m in meshes {
            offsets.push(total);
            total += m.indices.len() as u32;
        }
        offsets.push(total);
        let tris = Triangles::new(meshes, &offsets);
        let diagonal = tris.corners.diagonal();
        Scene { bvh: WideBvh::build(tris, quality), offsets, diagonal, wide: simd::x86_64_v3() }
    }

    /// Total number of triangles over all meshes.
    pub fn triangle_count(&self) -> u32 {
        *self.offsets.last().unwrap_or(&0)
    }

    /// Bounding-box diagonal of all triangles, world units.
    pub fn diagonal(&self) -> f32 {
        self.diagonal
    }

    /// The global id of triangle `local` of mesh `mesh` (in the order given to [`Scene::new`]).
    pub fn global_id(&self, mesh: usize, local: u32) -> u32 {
        self.offsets[mesh] + local
    }

    /// Which mesh a global triangle id belongs to, and its index within that mesh.
    pub fn locate(&self, triangle: u32) -> (usize, u32) {
        let mesh = self.offsets.partition_point(|&o| o <= triangle).saturating_sub(1);
        (mesh, triangle - self.offsets[mesh])
    }

    /// `p` moved off its surface along the unit geometric normal `ng` by a scale-aware distance
    /// (see the module doc), so rays leaving the surface do not hit it again by rounding.
    #[inline]
    pub fn offset_origin(&self, p: Vec3, ng: Vec3) -> Vec3 {
        p + ng * self.offset_distance(p)
    }

    /// The distance [`Scene::offset_origin`] moves `p`.
    #[inline]
    pub fn offset_distance(&self, p: Vec3) -> f32 {
        1e-7 * self.diagonal + p.abs().max_element() * (32.0 * f32::EPSILON)
    }

    /// Whether a ray from `origin` along unit `dir` hits any triangle at a distance below
    /// `max_distance` (use `f32::INFINITY` for unlimited), ignoring triangle `skip` (pass
    /// `u32::MAX` to skip none). Front and back faces both count.
    #[inline]
    pub fn occluded(&self, origin: Vec3, dir: Vec3, max_distance: f32, skip: u32) -> bool {
        let Some(bvh) = &self.bvh else { return false };
        let Some(ray) = RayPre::new(origin, dir) else { return false };
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = self.wide {
            return kernel::avx2::occluded(v3, bvh, ray, max_distance, skip);
        }
        kernel::with_stack(bvh.stack_capacity, |s| {
            kernel::occluded(bvh, &Portable(ray), max_distance, skip, s)
        })
    }

    /// [`Scene::occluded`] for the first `count` (at most [`BUNDLE`]) of up to eight rays that
    /// share `origin`, with unit directions `dirs` given structure-of-arrays (`dirs[axis][ray]`):
    /// bit `j` of the result is set when ray `j` is occluded. The same answers as one
    /// [`Scene::occluded`] call per ray, with the per-call setup paid once per bundle.
    #[inline]
    pub fn occluded_bundle(
        &self,
        origin: Vec3,
        dirs: &[[f32; BUNDLE]; 3],
        count: usize,
        max_distance: f32,
        skip: u32,
    ) -> u32 {
        let origins = [[origin.x; BUNDLE], [origin.y; BUNDLE], [origin.z; BUNDLE]];
        self.occluded_rays(&origins, dirs, &[skip; BUNDLE], count, max_distance)
    }

    /// [`Scene::occluded_bundle`] for rays with origins of their own: ray `j` leaves
    /// `origins[..][j]` along `dirs[..][j]` (both structure-of-arrays) and ignores triangle
    /// `skips[j]` (`u32::MAX`: none). The same answers as one [`Scene::occluded`] call per ray.
    #[inline]
    pub fn occluded_rays(
        &self,
        origins: &[[f32; BUNDLE]; 3],
        dirs: &[[f32; BUNDLE]; 3],
        skips: &[u32; BUNDLE],
        count: usize,
        max_distance: f32,
    ) -> u32 {
        let Some(bvh) = &self.bvh else { return 0 };
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = self.wide {
            return kernel::avx2::occluded_bundle(v3, bvh, origins, dirs, skips, count, max_distance);
        }
        kernel::with_stack(bvh.stack_capacity, |s| {
            kernel::occluded_bundle(bvh, origins, dirs, skips, count, max_distance, Portable, s)
        })
    }

    /// The nearest triangle hit by a ray from `origin` along unit `dir` within `max_distance`,
    /// ignoring triangle `skip` (`u32::MAX` for none). Front and back faces both count.
    #[inline]
    pub fn closest_hit(&self, origin: Vec3, dir: Vec3, max_distance: f32, skip: u32) -> Option<Hit> {
        self.closest_hit_where(origin, dir, max_distance, |id| id != skip)
    }
}

impl Scene {
    /// Any-hit for a batch of `(origin, unit direction, max distance)` rays, skipping triangle
    /// `skip`. For benchmarks and cross-checks; the same kernel as [`Scene::occluded`].
    pub fn occluded_batch(&self, rays: &[(Vec3, Vec3, f32)], skip: u32) -> Vec<bool> {
        rays.iter().map(|&(o, d, t)| self.occluded(o, d, t, skip)).collect()
    }

    /// Closest hit for a batch of `(origin, unit direction, max distance)` rays, skipping
    /// triangle `skip`. For benchmarks and cross-checks; the same kernel as
    /// [`Scene::closest_hit`].
    pub fn closest_hit_batch(&self, rays: &[(Vec3, Vec3, f32)], skip: u32) -> Vec<Option<Hit>> {
        rays.iter().map(|&(o, d, t)| self.closest_hit(o, d, t, skip)).collect()
    }

    /// Like [`Scene::closest_hit`], but only triangles for which `accept(triangle id)` is true
    /// count: the ray passes through the others (the predicate is evaluated only for triangles
    /// the ray actually intersects). Used e.g. to ignore back faces.
    #[inline]
    pub fn closest_hit_where(
        &self,
        origin: Vec3,
        dir: Vec3,
        max_distance: f32,
        mut accept: impl FnMut(u32) -> bool,
    ) -> Option<Hit> {
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = self.wide {
            let bvh = self.bvh.as_ref()?;
            let ray = RayPre::new(origin, dir)?;
            return hit_record(kernel::avx2::closest(v3, bvh, ray, max_distance, &mut accept));
        }
        // No wide kernel: the portable one, which is what the inline form runs then.
        self.closest_hit_inline(origin, dir, max_distance, accept)
    }

    /// [`Scene::closest_hit_where`] written to be inlined into its caller whole (the kernel
    /// included, no call and no closure in between), so that a per-sample loop compiled for
    /// x86-64-v3 (like the normal baker's) runs the AVX2 kernel in line. The same answers as
    /// [`Scene::closest_hit_where`]; called from code compiled without those features it is
    /// correct but slow (the AVX2 lanes then become calls), so other callers should use that.
    #[inline(always)]
    pub(crate) fn closest_hit_inline(
        &self,
        origin: Vec3,
        dir: Vec3,
        max_distance: f32,
        mut accept: impl FnMut(u32) -> bool,
    ) -> Option<Hit> {
        let bvh = self.bvh.as_ref()?;
        let ray = RayPre::new(origin, dir)?;
        let best = kernel::closest_inline(bvh, ray, max_distance, &mut accept, self.wide);
        hit_record(best)
    }

    /// [`Scene::closest_hit_inline`] for two rays at once (ray `j` from `origins[j]` along unit
    /// `dirs[j]` within `max_distances[j]`; `accept(j, id)` filters its triangles), their
    /// traversals interleaved so that one ray's dependent loads overlap the other's. Each ray
    /// gets exactly the answer [`Scene::closest_hit_where`] gives it alone.
    #[inline(always)]
    pub(crate) fn closest_hit2_inline(
        &self,
        origins: [Vec3; 2],
        dirs: [Vec3; 2],
        max_distances: [f32; 2],
        mut accept: impl FnMut(usize, u32) -> bool,
    ) -> [Option<Hit>; 2] {
        let Some(bvh) = self.bvh.as_ref() else { return [None, None] };
        let rays = [RayPre::new(origins[0], dirs[0]), RayPre::new(origins[1], dirs[1])];
        let [b0, b1] = kernel::closest2_inline(bvh, rays, max_distances, &mut accept, self.wide);
        [hit_record(b0), hit_record(b1)]
    }

    /// The portable kernel whatever the CPU (for tests comparing the kernels).
    #[cfg(test)]
    fn with_portable_kernel(mut self) -> Scene {
        self.wide = None;
        self
    }
}

/// The [`Hit`] of a closest-hit query's result, its barycentrics from the `U`, `V` and `|den|`
/// the traversal kept with the hit.
#[inline(always)]
fn hit_record(best: Best) -> Option<Hit> {
    if !best.found {
        return None;
    }
    let [u, v, abs] = best.uva;
    let (u, v) = ((u / abs).clamp(0.0, 1.0), (v / abs).clamp(0.0, 1.0));
    Some(Hit { triangle: best.id, barycentrics: [(1.0 - u - v).max(0.0), u, v], t: best.t })
}
