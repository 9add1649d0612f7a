//! AO against closed forms for cosine-weighted binary visibility (Cycles' definition), and the
//! stability cases: open meshes, closed boxes, thin walls, degenerate triangles, determinism.

use glam::Vec3;
use kiln_bake::ao::{bake_ao_map, bake_ao_vertices, AoSettings};
use kiln_bake::mesh::Mesh;

#[path = "support/quad.rs"]
mod quad;
use quad::quad;

fn settings(samples: u32, d: f32) -> AoSettings {
    AoSettings { samples, max_distance: Some(d), dilate: 0, noise_threshold: 0.0, terminator_offset: 0.0 }
}

fn baked_values(ao: &kiln_bake::ao::AoMap) -> Vec<f32> {
    ao.image.data.iter().zip(&ao.baked).filter(|(_, &b)| b).map(|(&v, _)| v).collect()
}

#[test]
fn plane_under_an_infinite_plane_gives_h_over_d_squared() {
    // Receiver z = 0 (2×2), occluder z = h (400×400, "infinite"): a direction is blocked iff
    // h / cos θ < D, so AO = P(cos θ < h/D) = (h/D)² for cosine-weighted directions.
    let receiver = quad(Vec3::ZERO, Vec3::X, Vec3::Y, 2);
    let h = 0.5;
    for (d, facing_down) in [(0.75, false), (1.0, true), (2.0, false), (0.4, true)] {
        let (u, v) =
            if facing_down { (Vec3::Y * 200.0, Vec3::X * 200.0) } else { (Vec3::X * 200.0, Vec3::Y * 200.0) };
        let occluder = quad(Vec3::new(0.0, 0.0, h), u, v, 1);
        let ao = bake_ao_map(&receiver, &[&occluder], 16, 16, &settings(256, d), &|_| {}).unwrap();
        let expect = if d <= h { 1.0 } else { (h / d).powi(2) };
        let vals = baked_values(&ao);
        assert_eq!(vals.len(), 256);
        let mean = vals.iter().sum::<f32>() / vals.len() as f32;
        assert!((mean - expect).abs() < 0.004, "D = {d}: mean {mean}, expected {expect}");
        assert!(vals.iter().all(|&x| (x - expect).abs() < 0.03), "D = {d}: a texel is off");
    }
}

#[test]
fn floor_beside_an_infinite_wall_matches_the_disk_formula() {
    // Receiver floor x in [0.05, 1.05], wall x = 0 facing +x. A cosine-weighted direction
    // projects to a uniform point on the unit disk; it reaches the wall (at distance a along -x)
    // within D iff -ω_x > a/D = c, with probability (acos c − c√(1−c²))/π.
    let receiver = quad(Vec3::new(0.55, 0.0, 0.0), Vec3::X * 0.5, Vec3::Y * 0.5, 4);
    let wall = quad(Vec3::ZERO, Vec3::Y * 200.0, Vec3::Z * 200.0, 1);
    let d = 1.5;
    let (w, h) = (32, 4);
    let ao = bake_ao_map(&receiver, &[&wall], w, h, &settings(1024, d), &|_| {}).unwrap();
    let mut worst = 0.0f32;
    for x in 0..w {
        let px = 0.05 + (x as f32 + 0.5) / w as f32; // texel centre's distance to the wall
        let c = (px / d).min(1.0);
        let expect = 1.0 - (c.acos() - c * (1.0 - c * c).sqrt()) / std::f32::consts::PI;
        for y in 0..h {
            let v = ao.image.data[(y * w + x) as usize];
            worst = worst.max((v - expect).abs());
        }
    }
    assert!(worst < 0.02, "largest error {worst}");
    // Unlimited distance: exactly half the cosine-weighted hemisphere faces the wall.
    let ao = bake_ao_map(&receiver, &[&wall], w, h, &settings(256, f32::INFINITY), &|_| {}).unwrap();
    let vals = baked_values(&ao);
    assert!(vals.iter().all(|&v| (v - 0.5).abs() < 0.01), "{vals:?}");
}

#[test]
fn open_mesh_lets_every_ray_escape() {
    let receiver = quad(Vec3::ZERO, Vec3::X, Vec3::Y, 3);
    let ao = bake_ao_map(&receiver, &[], 16, 16, &settings(64, f32::INFINITY), &|_| {}).unwrap();
    assert!(baked_values(&ao).iter().all(|&v| v == 1.0));
    assert_eq!(ao.rays, 64 * ao.texels);
}

#[test]
fn inside_a_closed_box_everything_is_occluded_front_or_back_faces() {
    // Floor inside a closed unit box whose faces point outward (the floor sees their back faces).
    let floor = quad(Vec3::new(0.0, 0.0, -0.9), Vec3::X * 0.5, Vec3::Y * 0.5, 2);
    let faces = [
        quad(Vec3::Z, Vec3::X, Vec3::Y, 1),
        quad(-Vec3::Z, Vec3::Y, Vec3::X, 1),
        quad(Vec3::X, Vec3::Y, Vec3::Z, 1),
        quad(-Vec3::X, Vec3::Z, Vec3::Y, 1),
        quad(Vec3::Y, Vec3::Z, Vec3::X, 1),
        quad(-Vec3::Y, Vec3::X, Vec3::Z, 1),
    ];
    let refs: Vec<&Mesh> = faces.iter().collect();
    let ao = bake_ao_map(&floor, &refs, 8, 8, &settings(64, f32::INFINITY), &|_| {}).unwrap();
    assert!(baked_values(&ao).iter().all(|&v| v == 0.0));
}

#[test]
fn thin_wall_does_not_leak() {
    // A slab of thickness 2e-5 × its size: its top sees the occluder plane, its bottom sees
    // nothing, and neither side's rays start on the wrong side of the wall.
    let t = 4e-5;
    let top = quad(Vec3::new(0.0, 0.0, t / 2.0), Vec3::X, Vec3::Y, 2);
    let bottom = quad(Vec3::new(0.0, 0.0, -t / 2.0), Vec3::Y, Vec3::X, 2);
    let occluder = quad(Vec3::new(0.0, 0.0, 0.5), Vec3::X * 200.0, Vec3::Y * 200.0, 1);
    let ao_top = bake_ao_map(&top, &[&bottom, &occluder], 8, 8, &settings(256, 1.0), &|_| {}).unwrap();
    let mean = baked_values(&ao_top).iter().sum::<f32>() / ao_top.texels as f32;
    assert!((mean - 0.25).abs() < 0.01, "top {mean}");
    let ao_bottom = bake_ao_map(&bottom, &[&top, &occluder], 8, 8, &settings(256, 1.0), &|_| {}).unwrap();
    assert!(baked_values(&ao_bottom).iter().all(|&v| v == 1.0), "bottom sees through the wall");
}

#[test]
fn degenerate_triangles_are_harmless() {
    let mut receiver = quad(Vec3::ZERO, Vec3::X, Vec3::Y, 2);
    receiver.indices.push([0, 0, 1]);
    receiver.indices.push([0, 1, 2]); // collinear
    let ao = bake_ao_map(&receiver, &[], 8, 8, &settings(16, 1.0), &|_| {}).unwrap();
    assert_eq!(ao.texels, 64);
    assert_eq!(ao.skipped_triangles, 2);
    assert!(baked_values(&ao).iter().all(|&v| v == 1.0));
}

#[test]
fn per_vertex_ao_under_a_plane() {
    let receiver = quad(Vec3::ZERO, Vec3::X, Vec3::Y, 4);
    let occluder = quad(Vec3::new(0.0, 0.0, 0.5), Vec3::X * 200.0, Vec3::Y * 200.0, 1);
    let ao = bake_ao_vertices(&receiver, &[&occluder], &settings(512, 1.0), &|_| {}).unwrap();
    assert_eq!(ao.values.len(), receiver.positions.len());
    assert!(ao.values.iter().all(|&v| (v - 0.25).abs() < 0.02), "{:?}", ao.values);
}

#[test]
fn mesh_without_uvs_is_refused() {
    let mut receiver = quad(Vec3::ZERO, Vec3::X, Vec3::Y, 1);
    receiver.uvs = None;
    let e = bake_ao_map(&receiver, &[], 8, 8, &settings(4, 1.0), &|_| {}).unwrap_err().to_string();
    assert!(e.contains("no UVs"), "{e}");
    assert!(bake_ao_vertices(&receiver, &[], &settings(4, 1.0), &|_| {}).is_ok(), "per vertex needs no UVs");
}

#[test]
fn identical_on_one_and_two_threads() {
    let receiver = quad(Vec3::ZERO, Vec3::X, Vec3::Y, 5);
    let wall = quad(Vec3::new(-1.0, 0.0, 0.0), Vec3::Y, Vec3::Z * 0.7, 3);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| {
            bake_ao_map(
                &receiver,
                &[&wall],
                64,
                64,
                &AoSettings {
                    samples: 32,
                    max_distance: Some(1.0),
                    dilate: 4,
                    noise_threshold: 0.0,
                    terminator_offset: 0.0,
                },
                &|_| {},
            )
            .unwrap()
            .image
        })
    };
    let (a, b) = (run(1), run(2));
    assert!(a.data.iter().zip(&b.data).all(|(x, y)| x.to_bits() == y.to_bits()));
}

/// An icosahedron subdivided once (80 triangles) inscribed in the unit sphere, with the sphere's
/// normals at its vertices, each triangle on a UV cell of its own.
fn coarse_smooth_sphere() -> Mesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let v: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let faces = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut tris = Vec::new();
    for f in faces {
        let [a, b, c] = f.map(|i| v[i]);
        let (ab, bc, ca) = ((a + b).normalize(), (b + c).normalize(), (c + a).normalize());
        tris.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    let cells = 9;
    let mut mesh = Mesh::default();
    let (mut positions, mut normals, mut uvs, mut indices) = (vec![], vec![], vec![], vec![]);
    for (k, tri) in tris.iter().enumerate() {
        let (cx, cy) = ((k % cells) as f32, (k / cells) as f32);
        let cell = |u: f32, v: f32| glam::Vec2::new((cx + u) / cells as f32, (cy + v) / cells as f32);
        let base = positions.len() as u32;
        positions.extend_from_slice(tri);
        normals.extend(tri.iter().map(|p| p.normalize()));
        uvs.extend([cell(0.1, 0.1), cell(0.9, 0.1), cell(0.1, 0.9)]);
        indices.push([base, base + 1, base + 2]);
    }
    (mesh.positions, mesh.normals, mesh.uvs, mesh.indices) = (positions, Some(normals), Some(uvs), indices);
    mesh
}

#[test]
fn terminator_offset_lets_a_coarse_smooth_sphere_see_its_open_hemisphere() {
    // A smooth sphere is convex: its AO is 1 everywhere. Its 80-triangle approximation, shaded
    // with the sphere's normals, sends part of each hemisphere about the smooth normal below the
    // facet's plane, into the solid: without the offset those rays are occluded (AO well below
    // 1 away from the triangle centres); lifted toward the smooth surface they escape over the
    // facet's edge, as they would from the sphere.
    let sphere = coarse_smooth_sphere();
    let mean = |cutoff: f32| {
        let s = AoSettings { terminator_offset: cutoff, ..settings(256, 10.0) };
        let ao = bake_ao_map(&sphere, &[], 128, 128, &s, &|_| {}).unwrap();
        let v = baked_values(&ao);
        v.iter().sum::<f32>() as f64 / v.len() as f64
    };
    let (off, on) = (mean(0.0), mean(kiln_bake::ao::DEFAULT_TERMINATOR_OFFSET));
    eprintln!("coarse sphere: mean AO {off:.4} without the offset, {on:.4} with it");
    assert!(off < 0.997, "the facets darken the smooth shading without the offset: {off}");
    assert!(1.0 - on < 0.1 * (1.0 - off), "the offset recovers nearly all of it: {on} vs {off}");
}
