//! Ray queries: closest hit (id, barycentrics, t), any-hit with a maximum distance, back faces,
//! multi-mesh ids, and the traps of BVH kernels that kiln's avoids (-0.0 directions, which obvhs 0.4's
//! CWBVH missed, and a near cull, which it applied at 1e-4 units).

use glam::Vec3;
use kiln_bake::mesh::Mesh;
use kiln_bake::ray::Scene;

/// An axis-aligned square at height `z` spanning [-s, s]², two triangles, facing +z.
fn square(z: f32, s: f32) -> Mesh {
    Mesh {
        positions: vec![Vec3::new(-s, -s, z), Vec3::new(s, -s, z), Vec3::new(s, s, z), Vec3::new(-s, s, z)],
        indices: vec![[0, 1, 2], [0, 2, 3]],
        ..Default::default()
    }
}

#[test]
fn closest_hit_reports_triangle_barycentrics_and_distance() {
    let mesh = square(0.0, 1.0);
    let scene = Scene::new(&[&mesh]);
    let origin = Vec3::new(0.5, -0.25, 3.0);
    let hit = scene.closest_hit(origin, Vec3::new(0.0, 0.0, -1.0), f32::INFINITY, u32::MAX).expect("hit");
    assert_eq!(hit.triangle, 0);
    assert!((hit.t - 3.0).abs() < 1e-6, "t = {} (not t·|det|)", hit.t);
    let [a, b, c] = mesh.triangle(0);
    let p = a * hit.barycentrics[0] + b * hit.barycentrics[1] + c * hit.barycentrics[2];
    assert!((p - Vec3::new(0.5, -0.25, 0.0)).length() < 1e-5, "{p:?}");
    // Oblique ray: t is the distance along a unit direction.
    let d = Vec3::new(1.0, 1.0, -2.0).normalize();
    let hit = scene.closest_hit(Vec3::new(-0.5, -0.5, 1.0), d, f32::INFINITY, u32::MAX).unwrap();
    assert!((hit.t - 6f32.sqrt() / 2.0).abs() < 1e-5);
}

#[test]
fn nearest_of_several_meshes_with_global_ids() {
    let low = square(0.0, 1.0);
    let high = square(1.0, 1.0);
    let scene = Scene::new(&[&low, &high]);
    assert_eq!(scene.triangle_count(), 4);
    let down = Vec3::new(0.0, 0.0, -1.0);
    let hit = scene.closest_hit(Vec3::new(-0.5, 0.5, 2.0), down, f32::INFINITY, u32::MAX).unwrap();
    assert_eq!(scene.locate(hit.triangle), (1, 1));
    assert_eq!(scene.global_id(1, 1), hit.triangle);
    assert!((hit.t - 1.0).abs() < 1e-6);
    // Skipping that triangle exposes the one below.
    let hit2 = scene.closest_hit(Vec3::new(-0.5, 0.5, 2.0), down, f32::INFINITY, hit.triangle).unwrap();
    assert_eq!(scene.locate(hit2.triangle), (0, 1));
    assert!((hit2.t - 2.0).abs() < 1e-6);
}

#[test]
fn any_hit_respects_the_maximum_distance_and_back_faces() {
    let scene = Scene::new(&[&square(1.0, 1.0)]);
    let o = Vec3::new(0.1, 0.2, 0.0);
    assert!(scene.occluded(o, Vec3::Z, 1.01, u32::MAX), "back face at t = 1 occludes");
    assert!(!scene.occluded(o, Vec3::Z, 0.99, u32::MAX));
    assert!(!scene.occluded(o, -Vec3::Z, f32::INFINITY, u32::MAX));
    assert!(scene.occluded(Vec3::new(0.1, 0.2, 2.0), -Vec3::Z, 1.01, u32::MAX), "front face");
    assert!(scene.closest_hit(o, Vec3::Z, 0.99, u32::MAX).is_none());
    // (0.1, 0.2) lies in triangle 1 (y > x): skipping it lets the ray through, skipping 0 does not.
    assert!(!scene.occluded(o, Vec3::Z, 2.0, 1));
    assert!(scene.occluded(o, Vec3::Z, 2.0, 0));
}

#[test]
fn negative_zero_direction_components_still_hit() {
    // obvhs 0.4 CWBVH missed rays with a -0.0 component (slab planes chosen by `d < 0`); kiln's
    // kernel chooses them by the sign bit of 1/d.
    let scene = Scene::new(&[&square(0.0, 1.0)]);
    let d = Vec3::new(-0.0, -0.0, -1.0);
    assert!(scene.occluded(Vec3::new(0.3, 0.3, 1.0), d, f32::INFINITY, u32::MAX));
    assert!(scene.closest_hit(Vec3::new(0.3, 0.3, 1.0), d, f32::INFINITY, u32::MAX).is_some());
}

#[test]
fn tiny_scenes_keep_near_hits() {
    // A 2 mm object: hits at 5e-5 units (obvhs' CWBVH culled boxes nearer than 1e-4 units; kiln's
    // kernel has no near cull).
    let s = 1e-3;
    let scene = Scene::new(&[&square(0.0, s), &square(5e-5, s)]);
    let o = Vec3::new(1e-4, 2e-4, 0.0);
    let hit = scene.closest_hit(o, Vec3::Z, f32::INFINITY, 0).expect("near hit");
    assert!((hit.t - 5e-5).abs() < 1e-9, "t = {}", hit.t);
    assert!(scene.occluded(o, Vec3::Z, 1e-4, 0));
    assert!(!scene.occluded(o, Vec3::Z, 4e-5, 0));
}

#[test]
fn offset_is_relative_to_scene_scale() {
    for s in [1e-3f32, 1.0, 1e3] {
        let scene = Scene::new(&[&square(0.0, s)]);
        let d = scene.offset_distance(Vec3::ZERO);
        assert!(d > 0.0 && d < 1e-4 * scene.diagonal(), "offset {d} for size {s}");
        let p = scene.offset_origin(Vec3::new(0.5 * s, 0.0, 0.0), Vec3::Z);
        assert!(p.z > 0.0);
        // A ray leaving the surface at a grazing angle does not hit the plane it starts on.
        let dir = Vec3::new(1.0, 0.3, 1e-3).normalize();
        assert!(!scene.occluded(p, dir, f32::INFINITY, u32::MAX));
    }
}

#[test]
fn empty_scene_misses_everything() {
    let scene = Scene::new(&[]);
    assert_eq!(scene.triangle_count(), 0);
    assert!(!scene.occluded(Vec3::ZERO, Vec3::Z, f32::INFINITY, u32::MAX));
    assert!(scene.closest_hit(Vec3::ZERO, Vec3::Z, f32::INFINITY, u32::MAX).is_none());
}

#[test]
fn degenerate_triangles_never_hit() {
    let mesh = Mesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(2.0, 0.0, 0.0), Vec3::Y],
        indices: vec![[0, 1, 2], [0, 0, 3]],
        ..Default::default()
    };
    let scene = Scene::new(&[&mesh]);
    for d in [Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z, Vec3::X] {
        assert!(scene.closest_hit(Vec3::new(0.5, 0.0, 1.0), d, f32::INFINITY, u32::MAX).is_none());
    }
}
