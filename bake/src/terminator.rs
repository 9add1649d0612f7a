//! The shadow-terminator geometry offset: where a ray leaves a smooth-shaded triangle at a
//! grazing angle, its origin is lifted from the flat triangle toward the smooth surface the
//! vertex normals describe, so that a coarse facet does not shadow (occlude) itself along the
//! terminator the smooth shading hides.
//!
//! Based on: Hanika, *Hacking the Shadow Terminator*, Ray Tracing Gems II (2021), ch. 4, in the
//! form Cycles uses for its shadow and AO rays (`shadow_ray_offset` and
//! `shadow_ray_smooth_surface_offset` in `kernel/light/sample.h`; the object setting *Shadow
//! Terminator → Geometry Offset*, default 0.1), so kiln's AO matches a Cycles bake on coarse
//! low-poly meshes.
//!
//! At a point `P = Σ wᵢ Vᵢ` of a triangle with unit vertex normals `Nᵢ`:
//! - The lift is `n · h`, `n = Σ wᵢ Nᵢ` (not normalised). `h` is the height of a parabolic
//!   patch through the corners whose tangent planes are the vertex normals' (`h = a u (u − 1) +
//!   (a + b + c) u v + b v (v − 1)` with `u, v` the weights of `V₀, V₁`, `a = (N₂ − N₀)·(V₀ − V₂)`,
//!   `b = (N₂ − N₁)·(V₁ − V₂)`, `c = (N₁ − N₀)·(V₁ − V₀)`), bounded by a local linear envelope:
//!   for a convex corner region (`n` on the side of the geometric normal `Ng`) `h = max(min over
//!   corners of the envelope heights, h_parabola / 2)`, the mirror image for a concave one.
//!   Flat triangles (all `Nᵢ` equal to the face normal) have `h = 0`.
//! - A ray leaving along unit `L` gets the fraction `clamp(2 − (N·L + Ng·L) / c, 0, 1)` of the
//!   lift when `N·L < c` (`N` the unit shading normal, `c` the cutoff), else
//!   `clamp(1 − Ng·L / c, 0, 1)`: rays well above both the smooth and the flat surface start
//!   from the triangle as before, the transition is smooth.
//! - A lifted ray that leaves below the triangle's plane (`Ng·L ≤ 0`) may hit its own triangle
//!   (it is meant to: it goes into the surface); every other ray skips the triangle it leaves.
//!
//! Cost: a few dot products per texel and per ray; no allocation.

use glam::Vec3;

/// Cycles' default cutoff (`shadow_terminator_geometry_offset`), kiln's default
/// `terminator_offset`.
pub const DEFAULT_TERMINATOR_OFFSET: f32 = 0.1;

/// The lift `n · h` of the point with barycentrics `w` (weights of `v[0], v[1], v[2]`) of a
/// triangle with unit vertex normals `n`, toward the smooth surface those normals describe; `ng`
/// is the unit geometric normal on the side the surface is shaded from. Zero for a flat triangle.
#[inline]
pub fn smooth_surface_lift(v: [Vec3; 3], n: [Vec3; 3], w: [f32; 3], ng: Vec3) -> Vec3 {
    let [u, vv, ww] = w;
    let p = v[0] * u + v[1] * vv + v[2] * ww;
    let ni = n[0] * u + n[1] * vv + n[2] * ww;
    let a = (n[2] - n[0]).dot(v[0] - v[2]);
    let b = (n[2] - n[1]).dot(v[1] - v[2]);
    let c = (n[1] - n[0]).dot(v[1] - v[0]);
    let parabola = a * u * (u - 1.0) + (a + b + c) * u * vv + b * vv * (vv - 1.0);
    // Corner i's envelope: how far the other corners rise above (convex) or sink below
    // (concave) its tangent plane, plus the point's height over that plane.
    let envelope = |i: usize, sign: f32| {
        let (j, k) = ((i + 1) % 3, (i + 2) % 3);
        let rise = (sign * (v[j] - v[i]).dot(n[i])).max(sign * (v[k] - v[i]).dot(n[i])).max(0.0);
        (sign * (v[i] - p).dot(n[i]) + rise).max(0.0)
    };
    let h = if ni.dot(ng) > 0.0 {
        let e = envelope(0, 1.0).min(envelope(1, 1.0)).min(envelope(2, 1.0));
        e.max(parabola * 0.5)
    } else {
        let e = envelope(0, -1.0).min(envelope(1, -1.0)).min(envelope(2, -1.0));
        (-e).min(parabola * 0.5)
    };
    ni * h
}

/// The fraction of the lift applied to a ray leaving along unit `l`, for the unit shading normal
/// `n`, the unit geometric normal `ng` on its side and the cutoff `cutoff` (> 0).
#[inline(always)]
pub fn lift_fraction(cutoff: f32, n_dot_l: f32, ng_dot_l: f32) -> f32 {
    let f = if n_dot_l < cutoff { 2.0 - (ng_dot_l + n_dot_l) / cutoff } else { 1.0 - ng_dot_l / cutoff };
    f.clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A triangle of a regular octahedron inscribed in the unit sphere, with the sphere's normals.
    fn octant() -> ([Vec3; 3], [Vec3; 3], Vec3) {
        let v = [Vec3::X, Vec3::Y, Vec3::Z];
        (v, v, Vec3::ONE.normalize())
    }

    #[test]
    fn flat_triangles_are_not_lifted() {
        let v = [Vec3::ZERO, Vec3::X, Vec3::Y];
        let n = [Vec3::Z; 3];
        for w in [[1.0, 0.0, 0.0], [0.2, 0.3, 0.5], [1.0 / 3.0; 3]] {
            assert_eq!(smooth_surface_lift(v, n, w, Vec3::Z), Vec3::ZERO);
        }
    }

    #[test]
    fn corners_stay_and_the_centre_rises_toward_the_sphere() {
        let (v, n, ng) = octant();
        for i in 0..3 {
            let mut w = [0.0; 3];
            w[i] = 1.0;
            assert!(smooth_surface_lift(v, n, w, ng).length() < 1e-6, "corner {i}");
        }
        // At the centre the flat triangle lies at distance 1/sqrt(3) from the origin; the lift
        // points outward and brings the point toward the sphere without passing it.
        let w = [1.0 / 3.0; 3];
        let p = (v[0] + v[1] + v[2]) / 3.0;
        let lift = smooth_surface_lift(v, n, w, ng);
        assert!(lift.dot(ng) > 0.0);
        let r = (p + lift).length();
        assert!(r > p.length() + 0.3 && r <= 1.0 + 1e-6, "radius {r}");
        // Analytic value: a = (Z − X)·(X − Z) = −2, b = (Z − Y)·(Y − Z) = −2, c = (Y − X)·(Y − X)
        // = 2, so at u = v = 1/3 the parabola is 4/9 − 2/9 + 4/9 = 2/3. Each corner's envelope:
        // the other corners lie below its tangent plane (rise 0) and the centre lies 2/3 below
        // it, so the envelope is 2/3 and h = max(2/3, (2/3) / 2) = 2/3.
        let want = (n[0] + n[1] + n[2]) / 3.0 * (2.0 / 3.0);
        assert!((lift - want).length() < 1e-6, "{lift} vs {want}");
    }

    #[test]
    fn lift_fraction_blends_between_grazing_and_open_rays() {
        let c = 0.1;
        // Far above both surfaces: no lift; into or along the flat surface: the whole lift.
        assert_eq!(lift_fraction(c, 0.9, 0.8), 0.0);
        assert_eq!(lift_fraction(c, 0.5, 0.0), 1.0);
        assert_eq!(lift_fraction(c, 0.05, -0.2), 1.0);
        // Above the smooth cutoff, linear in Ng·L over [0, c].
        assert!((lift_fraction(c, 0.5, 0.05) - 0.5).abs() < 1e-6);
        // Below it, in N·L + Ng·L over [c, 2c].
        assert!((lift_fraction(c, 0.05, 0.1) - 0.5).abs() < 1e-6);
        assert_eq!(lift_fraction(c, 0.09, 0.2), 0.0);
    }
}
