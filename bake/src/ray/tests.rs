//! The kernels against a brute-force loop over every triangle (the same per-triangle test, so
//! any disagreement is the BVH's: a culled box, a lost stack entry, a wrong tie), and the AVX2
//! kernel against the portable one, bit for bit.

use super::kernel::triangle_test;
use super::*;

/// A small deterministic generator (xorshift64*).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40) as f32) / (1u64 << 24) as f32
    }
    fn range(&mut self, a: f32, b: f32) -> f32 {
        a + (b - a) * self.next()
    }
    fn point(&mut self, a: f32, b: f32) -> Vec3 {
        Vec3::new(self.range(a, b), self.range(a, b), self.range(a, b))
    }
    fn dir(&mut self) -> Vec3 {
        loop {
            let v = self.point(-1.0, 1.0);
            if v.length_squared() > 0.01 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

fn soup(rng: &mut Rng, n: usize) -> Mesh {
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    for i in 0..n {
        let c = rng.point(-1.0, 1.0);
        let s = rng.range(0.02, 0.4);
        for _ in 0..3 {
            positions.push(c + rng.point(-s, s));
        }
        indices.push([3 * i as u32, 3 * i as u32 + 1, 3 * i as u32 + 2]);
    }
    Mesh { positions, normals: None, uvs: None, tangents: None, indices, ranges: vec![] }
}

/// An `n × n` grid of squares in the plane z = `z`, two triangles each (shared edges).
fn grid(n: u32, z: f32) -> Mesh {
    let mut positions = Vec::new();
    for y in 0..=n {
        for x in 0..=n {
            positions.push(Vec3::new(x as f32 / n as f32 * 2.0 - 1.0, y as f32 / n as f32 * 2.0 - 1.0, z));
        }
    }
    let mut indices = Vec::new();
    let v = |x: u32, y: u32| y * (n + 1) + x;
    for y in 0..n {
        for x in 0..n {
            indices.push([v(x, y), v(x + 1, y), v(x + 1, y + 1)]);
            indices.push([v(x, y), v(x + 1, y + 1), v(x, y + 1)]);
        }
    }
    Mesh { positions, normals: None, uvs: None, tangents: None, indices, ranges: vec![] }
}

/// Every triangle of `meshes` by global id, in the kernels' form (`None` = never hit).
fn all_triangles(meshes: &[&Mesh]) -> Vec<Option<Prepared>> {
    meshes
        .iter()
        .flat_map(|m| {
            m.indices.iter().map(|t| {
                Prepared::new(
                    m.positions[t[0] as usize],
                    m.positions[t[1] as usize],
                    m.positions[t[2] as usize],
                )
            })
        })
        .collect()
}

/// Brute-force closest hit: the least `(t, id)` with `t < tmax`, id ≠ skip.
fn brute_closest(tris: &[Option<Prepared>], o: Vec3, d: Vec3, tmax: f32, skip: u32) -> Option<(f32, u32)> {
    let mut best: Option<(f32, u32)> = None;
    for (id, t) in tris.iter().enumerate() {
        let Some(t) = t else { continue };
        if id as u32 == skip {
            continue;
        }
        if let Some((tt, abs, _, _)) = triangle_test(t, o, d) {
            let t = tt / abs;
            if t < tmax && best.is_none_or(|b| t < b.0) {
                best = Some((t, id as u32));
            }
        }
    }
    best
}

/// Checks one ray on both kernels against brute force; returns whether it hit.
fn check(scenes: &[&Scene; 2], tris: &[Option<Prepared>], o: Vec3, d: Vec3, tmax: f32, skip: u32) -> bool {
    let want = brute_closest(tris, o, d, tmax, skip);
    let wide = scenes[0].closest_hit(o, d, tmax, skip);
    let portable = scenes[1].closest_hit(o, d, tmax, skip);
    assert_eq!(wide, portable, "kernels differ on o {o:?} d {d:?} tmax {tmax} skip {skip}");
    assert_eq!(
        wide.map(|h| (h.t, h.triangle)),
        want,
        "closest hit differs from brute force on o {o:?} d {d:?} tmax {tmax} skip {skip}"
    );
    if let Some(h) = wide {
        assert!(h.t < tmax && h.t > 0.0 && h.barycentrics.iter().all(|b| (0.0..=1.0).contains(b)));
        assert!((h.barycentrics.iter().sum::<f32>() - 1.0).abs() < 1e-5);
    }
    for s in scenes {
        assert_eq!(s.occluded(o, d, tmax, skip), want.is_some(), "any-hit on o {o:?} d {d:?} tmax {tmax}");
    }
    want.is_some()
}

/// A soup of `n` random triangles: its [`scene_pair`] and its triangles for the brute force.
fn soup_scenes(rng: &mut Rng, n: usize) -> (Scene, Scene, Vec<Option<Prepared>>) {
    let mesh = soup(rng, n);
    let (a, b) = scene_pair(&[&mesh]);
    (a, b, all_triangles(&[&mesh]))
}

fn scene_pair(meshes: &[&Mesh]) -> (Scene, Scene) {
    scene_pair_with(meshes, BuildQuality::Sah)
}

/// The two kernels on a BVH from the builder `quality`.
fn scene_pair_with(meshes: &[&Mesh], quality: BuildQuality) -> (Scene, Scene) {
    (Scene::with_quality(meshes, quality), Scene::with_quality(meshes, quality).with_portable_kernel())
}

const QUALITIES: [BuildQuality; 2] = [BuildQuality::Sah, BuildQuality::Fast];

#[test]
fn random_soups_agree_with_brute_force() {
    for quality in QUALITIES {
        random_soups_agree_with_brute_force_on(quality);
    }
}

fn random_soups_agree_with_brute_force_on(quality: BuildQuality) {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for (n, rays) in [(1usize, 200), (3, 200), (5, 300), (40, 500), (600, 1500), (5000, 1500)] {
        let mesh = soup(&mut rng, n);
        let (a, b) = scene_pair_with(&[&mesh], quality);
        let tris = all_triangles(&[&mesh]);
        let mut hits = 0;
        for k in 0..rays {
            let o = rng.point(-1.5, 1.5);
            // Half the rays aim at a random point of a random triangle.
            let d = if k % 2 == 0 {
                rng.dir()
            } else {
                let t =
                    mesh.indices[(rng.next() * n as f32) as usize % n].map(|i| mesh.positions[i as usize]);
                let (w1, w2) = (rng.next(), rng.next());
                let (w1, w2) = if w1 + w2 > 1.0 { (1.0 - w1, 1.0 - w2) } else { (w1, w2) };
                (t[0] + (t[1] - t[0]) * w1 + (t[2] - t[0]) * w2 - o).normalize()
            };
            let tmax = if k % 3 == 0 { f32::INFINITY } else { rng.range(0.0, 2.0) };
            let skip = if k % 4 == 0 { (rng.next() * n as f32) as u32 } else { u32::MAX };
            hits += check(&[&a, &b], &tris, o, d, tmax, skip) as u32;
        }
        assert!(
            hits > 0 && hits < rays,
            "{quality:?}, {n} triangles: {hits} of {rays} rays hit (test not discriminating)"
        );
    }
}

#[test]
fn rays_through_shared_edges_and_vertices_of_a_grid() {
    for quality in QUALITIES {
        rays_through_shared_edges_and_vertices_of_a_grid_on(quality);
    }
}

fn rays_through_shared_edges_and_vertices_of_a_grid_on(quality: BuildQuality) {
    let mesh = grid(8, 0.0);
    let (a, b) = scene_pair_with(&[&mesh], quality);
    let tris = all_triangles(&[&mesh]);
    let mut rng = Rng(7);
    let mut hits = 0;
    for y in 0..=16 {
        for x in 0..=16 {
            // Grid vertices, edge midpoints and diagonal midpoints: exactly on shared edges.
            let target = Vec3::new(x as f32 / 8.0 - 1.0, y as f32 / 8.0 - 1.0, 0.0);
            for _ in 0..4 {
                let o = target + Vec3::new(rng.range(-0.5, 0.5), rng.range(-0.5, 0.5), rng.range(0.2, 1.0));
                let d = (target - o).normalize();
                hits += check(&[&a, &b], &tris, o, d, f32::INFINITY, u32::MAX) as u32;
            }
            // Grazing: in the plane of the grid.
            let o = target + Vec3::new(-3.0, 0.001 * y as f32, 0.0);
            check(&[&a, &b], &tris, o, Vec3::X, f32::INFINITY, u32::MAX);
        }
    }
    // The interior targets are inside the grid: every one of those rays must find a triangle
    // (a leak through a shared edge or vertex would miss; brute force agrees above).
    assert!(hits >= 15 * 15 * 4, "{hits} rays hit");
}

#[test]
fn rays_leaving_a_surface_skip_their_triangle() {
    let mut rng = Rng(42);
    let low = grid(6, 0.0);
    let soup = soup(&mut rng, 200);
    let (a, b) = scene_pair(&[&low, &soup]);
    let tris = all_triangles(&[&low, &soup]);
    for id in 0..low.indices.len() as u32 {
        let t = low.indices[id as usize].map(|i| low.positions[i as usize]);
        let (w1, w2) = (rng.range(0.0, 0.5), rng.range(0.0, 0.5));
        let p = t[0] + (t[1] - t[0]) * w1 + (t[2] - t[0]) * w2;
        for _ in 0..8 {
            let d = rng.dir();
            check(&[&a, &b], &tris, p, d, f32::INFINITY, id);
            check(&[&a, &b], &tris, p, d, 0.3, id);
        }
        // Along the surface's own plane, skipping it: only other triangles count.
        assert!(!a.occluded(p, Vec3::Z, 1e-3, id) || brute_closest(&tris, p, Vec3::Z, 1e-3, id).is_some());
    }
}

#[test]
fn max_distance_is_exclusive() {
    let mut rng = Rng(3);
    let (a, b, tris) = soup_scenes(&mut rng, 300);
    let mut tested = 0;
    for _ in 0..400 {
        let o = rng.point(-1.5, 1.5);
        let d = rng.dir();
        let Some(h) = a.closest_hit(o, d, f32::INFINITY, u32::MAX) else { continue };
        tested += 1;
        // Exactly at the hit: not a hit (unless another triangle is nearer still).
        let nearer = brute_closest(&tris, o, d, h.t, u32::MAX);
        assert_eq!(a.closest_hit(o, d, h.t, u32::MAX).map(|x| (x.t, x.triangle)), nearer);
        assert_eq!(a.occluded(o, d, h.t, u32::MAX), nearer.is_some());
        check(&[&a, &b], &tris, o, d, h.t, u32::MAX);
        // Just beyond: the same hit.
        let beyond = h.t.next_up();
        assert_eq!(a.closest_hit(o, d, beyond, u32::MAX), Some(h));
        assert!(a.occluded(o, d, beyond, u32::MAX));
        check(&[&a, &b], &tris, o, d, beyond, u32::MAX);
    }
    assert!(tested > 50);
}

#[test]
fn axis_aligned_and_negative_zero_directions() {
    let planes = [grid(4, 0.5), grid(4, -0.5)];
    let (a, b) = scene_pair(&[&planes[0], &planes[1]]);
    let tris = all_triangles(&[&planes[0], &planes[1]]);
    let dirs = [
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(-0.0, -0.0, 1.0),
        Vec3::new(0.0, 0.0, -1.0),
        Vec3::new(-0.0, 0.0, -1.0),
        Vec3::new(-0.0, -0.0, -1.0),
        Vec3::new(1.0, -0.0, 0.0),
        Vec3::new(-1.0, -0.0, -0.0),
        Vec3::new(0.0, -1.0, -0.0),
    ];
    let mut rng = Rng(11);
    for d in dirs {
        for _ in 0..50 {
            let o = Vec3::new(rng.range(-0.9, 0.9), rng.range(-0.9, 0.9), rng.range(-0.4, 0.4));
            let hit = check(&[&a, &b], &tris, o, d, f32::INFINITY, u32::MAX);
            assert_eq!(hit, d.z != 0.0, "d {d:?} from {o:?}");
        }
        // Starting exactly on a box plane (0 · ∞ in the slab test).
        let o = Vec3::new(0.25, -1.0, 0.0);
        check(&[&a, &b], &tris, o, d, f32::INFINITY, u32::MAX);
    }
    let h =
        a.closest_hit(Vec3::new(0.1, 0.2, 0.0), Vec3::new(-0.0, -0.0, 1.0), f32::INFINITY, u32::MAX).unwrap();
    assert_eq!(h.t, 0.5);
}

#[test]
fn empty_and_degenerate_scenes_never_hit() {
    let empty =
        Mesh { positions: vec![], normals: None, uvs: None, tangents: None, indices: vec![], ranges: vec![] };
    let p = vec![Vec3::ZERO, Vec3::X, Vec3::new(2.0, 0.0, 0.0), Vec3::new(f32::NAN, 0.0, 0.0), Vec3::Y];
    // Collinear, a repeated corner, a NaN corner.
    let degenerate = Mesh {
        positions: p,
        normals: None,
        uvs: None,
        tangents: None,
        indices: vec![[0, 1, 2], [0, 0, 4], [0, 3, 4]],
        ranges: vec![],
    };
    for (meshes, quality) in [vec![], vec![&empty], vec![&degenerate], vec![&empty, &degenerate]]
        .into_iter()
        .flat_map(|m| QUALITIES.map(|q| (m.clone(), q)))
    {
        let s = Scene::with_quality(&meshes, quality);
        for d in [Vec3::Z, -Vec3::Z, Vec3::X, -Vec3::Y] {
            for o in [Vec3::new(0.1, 0.1, 1.0), Vec3::new(0.5, 0.0, -1.0), Vec3::new(-1.0, 0.0, 0.0)] {
                assert!(!s.occluded(o, d, f32::INFINITY, u32::MAX));
                assert!(s.closest_hit(o, d, f32::INFINITY, u32::MAX).is_none());
            }
        }
    }
    // Degenerate triangles keep their ids: a real triangle after them is still id 3.
    let mut m = degenerate.clone();
    m.positions.push(Vec3::new(0.0, 0.0, 1.0));
    m.positions.push(Vec3::new(1.0, 0.0, 1.0));
    m.positions.push(Vec3::new(0.0, 1.0, 1.0));
    m.indices.push([5, 6, 7]);
    let s = Scene::new(&[&m]);
    let h = s.closest_hit(Vec3::new(0.2, 0.2, 0.0), Vec3::Z, f32::INFINITY, u32::MAX).unwrap();
    assert_eq!((h.triangle, h.t), (3, 1.0));
    assert!(!s.occluded(Vec3::new(0.2, 0.2, 0.0), Vec3::Z, f32::INFINITY, 3));
}

#[test]
fn bad_rays_hit_nothing() {
    let mesh = grid(2, 0.0);
    let s = Scene::new(&[&mesh]);
    let o = Vec3::new(0.1, 0.1, 1.0);
    for (o, d, t) in [
        (o, Vec3::new(f32::NAN, 0.0, -1.0), f32::INFINITY),
        (Vec3::new(f32::INFINITY, 0.0, 1.0), -Vec3::Z, f32::INFINITY),
        (o, -Vec3::Z, f32::NAN),
        (o, -Vec3::Z, -1.0),
        (o, Vec3::ZERO, f32::INFINITY),
    ] {
        assert!(!s.occluded(o, d, t, u32::MAX));
        assert!(s.closest_hit(o, d, t, u32::MAX).is_none());
    }
    assert!(s.occluded(o, -Vec3::Z, 1.5, u32::MAX));
}

#[test]
fn coincident_triangles_tie_to_the_lowest_id_and_deep_trees_traverse() {
    // 3000 copies of one triangle, plus a grid: every copy is hit at the same t.
    let mut m = grid(3, 0.0);
    let base = m.positions.len() as u32;
    m.positions.extend([Vec3::new(-1.0, -1.0, 0.5), Vec3::new(1.0, -1.0, 0.5), Vec3::new(-1.0, 1.0, 0.5)]);
    let first = m.indices.len() as u32;
    for _ in 0..3000 {
        m.indices.push([base, base + 1, base + 2]);
    }
    let (a, b) = scene_pair(&[&m]);
    let tris = all_triangles(&[&m]);
    let o = Vec3::new(-0.5, -0.5, 2.0);
    assert_eq!(a.closest_hit(o, -Vec3::Z, f32::INFINITY, u32::MAX).unwrap().triangle, first);
    assert_eq!(a.closest_hit(o, -Vec3::Z, f32::INFINITY, first).unwrap().triangle, first + 1);
    let mut rng = Rng(5);
    for _ in 0..300 {
        check(&[&a, &b], &tris, rng.point(-1.5, 1.5), rng.dir(), f32::INFINITY, u32::MAX);
    }
}

#[test]
fn closest_hit_where_filters_and_matches_brute_force() {
    let mut rng = Rng(99);
    let (a, b, tris) = soup_scenes(&mut rng, 400);
    for _ in 0..500 {
        let (o, d) = (rng.point(-1.5, 1.5), rng.dir());
        // Odd ids only: brute force over odd ids.
        let odd: Vec<Option<Prepared>> =
            tris.iter().enumerate().map(|(i, t)| if i % 2 == 1 { *t } else { None }).collect();
        let want = brute_closest(&odd, o, d, f32::INFINITY, u32::MAX);
        for s in [&a, &b] {
            let got = s.closest_hit_where(o, d, f32::INFINITY, |id| id % 2 == 1);
            assert_eq!(got.map(|h| (h.t, h.triangle)), want);
        }
    }
}

#[test]
fn batch_queries_match_single_queries() {
    let mut rng = Rng(1234);
    let mesh = soup(&mut rng, 100);
    let s = Scene::new(&[&mesh]);
    let rays: Vec<(Vec3, Vec3, f32)> = (0..200).map(|_| (rng.point(-1.5, 1.5), rng.dir(), 1.0)).collect();
    let any = s.occluded_batch(&rays, 7);
    let closest = s.closest_hit_batch(&rays, 7);
    for (i, &(o, d, t)) in rays.iter().enumerate() {
        assert_eq!(any[i], s.occluded(o, d, t, 7));
        assert_eq!(closest[i], s.closest_hit(o, d, t, 7));
        assert_eq!(any[i], closest[i].is_some());
    }
}

#[test]
#[allow(clippy::needless_range_loop)]
fn bundles_match_single_queries_on_both_kernels() {
    let mut rng = Rng(0x5eed);
    let (a, b, tris) = soup_scenes(&mut rng, 300);
    let (mut hit, mut missed) = (0, 0);
    for k in 0..300 {
        let o = rng.point(-1.5, 1.5);
        let mut dirs = [[0.0f32; BUNDLE]; 3];
        for j in 0..BUNDLE {
            let d = rng.dir();
            // Some axis-aligned and -0.0 components, and one non-finite direction now and then.
            let d = match (k + j) % 11 {
                0 => Vec3::new(0.0, -0.0, d.z.signum()),
                1 => Vec3::new(f32::NAN, 0.0, 1.0),
                _ => d,
            };
            for (axis, v) in d.to_array().into_iter().enumerate() {
                dirs[axis][j] = v;
            }
        }
        let tmax = if k % 3 == 0 { f32::INFINITY } else { rng.range(0.0, 2.0) };
        let skip = if k % 4 == 0 { (rng.next() * 300.0) as u32 } else { u32::MAX };
        let count = if k % 5 == 0 { k % BUNDLE } else { BUNDLE };
        for s in [&a, &b] {
            let mask = s.occluded_bundle(o, &dirs, count, tmax, skip);
            assert_eq!(mask >> count, 0, "lanes beyond count stay clear");
            for j in 0..count {
                let d = Vec3::new(dirs[0][j], dirs[1][j], dirs[2][j]);
                let want = s.occluded(o, d, tmax, skip);
                assert_eq!(mask >> j & 1 != 0, want, "ray {k} lane {j}");
                if d.is_finite() {
                    assert_eq!(want, brute_closest(&tris, o, d, tmax, skip).is_some());
                }
                if want {
                    hit += 1
                } else {
                    missed += 1
                }
            }
        }
    }
    assert!(hit > 100 && missed > 100, "{hit} {missed}");
    // Non-finite origins and empty scenes hit nothing.
    let all = [[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0; BUNDLE], [1.0; BUNDLE]];
    assert_eq!(a.occluded_bundle(Vec3::new(f32::INFINITY, 0.0, 0.0), &all, BUNDLE, 9.0, u32::MAX), 0);
    assert_eq!(Scene::new(&[]).occluded_bundle(Vec3::ZERO, &all, BUNDLE, 9.0, u32::MAX), 0);
}

#[test]
#[allow(clippy::needless_range_loop)]
fn rays_with_their_own_origins_and_skips_match_single_queries() {
    // `occluded_rays` (per-lane origins and skipped triangles, as the terminator offset traces
    // them) on both kernels against one `occluded` call per ray.
    let mut rng = Rng(0x0004_1977);
    let (a, b, _) = soup_scenes(&mut rng, 300);
    let (mut hit, mut missed) = (0, 0);
    for k in 0..200 {
        let (mut origins, mut dirs, mut skips) =
            ([[0.0f32; BUNDLE]; 3], [[0.0f32; BUNDLE]; 3], [u32::MAX; BUNDLE]);
        for j in 0..BUNDLE {
            let (o, d) = (rng.point(-1.5, 1.5), rng.dir());
            let o = if (k + j) % 13 == 0 { Vec3::new(f32::NAN, 0.0, 0.0) } else { o };
            for axis in 0..3 {
                origins[axis][j] = o[axis];
                dirs[axis][j] = d[axis];
            }
            if (k + j) % 3 == 0 {
                skips[j] = (rng.next() * 300.0) as u32;
            }
        }
        let count = if k % 7 == 0 { k % BUNDLE } else { BUNDLE };
        for s in [&a, &b] {
            let mask = s.occluded_rays(&origins, &dirs, &skips, count, 1.5);
            assert_eq!(mask >> count, 0, "lanes beyond count stay clear");
            for j in 0..count {
                let o = Vec3::new(origins[0][j], origins[1][j], origins[2][j]);
                let d = Vec3::new(dirs[0][j], dirs[1][j], dirs[2][j]);
                let want = o.is_finite() && s.occluded(o, d, 1.5, skips[j]);
                assert_eq!(mask >> j & 1 != 0, want, "ray {k} lane {j}");
                if want {
                    hit += 1
                } else {
                    missed += 1
                }
            }
        }
    }
    assert!(hit > 100 && missed > 100, "{hit} {missed}");
}

#[test]
fn build_quality_follows_rays_per_triangle() {
    let k = BuildQuality::FAST_BELOW_RAYS_PER_TRIANGLE;
    // bumpyplane_high at 512², 1 spp: 2 rays per triangle.
    assert_eq!(BuildQuality::for_workload(512 * 512, 131_072), BuildQuality::Fast);
    assert_eq!(BuildQuality::for_workload(k * 1000 - 1, 1000), BuildQuality::Fast);
    assert_eq!(BuildQuality::for_workload(k * 1000, 1000), BuildQuality::Sah);
    assert_eq!(BuildQuality::for_workload(0, 0), BuildQuality::Sah);
    assert_eq!(BuildQuality::for_workload(u64::MAX, u64::MAX), BuildQuality::Sah);
}

/// Two interleaved traversals give each ray exactly its single-ray answer (wide and portable
/// kernels, with a filter that depends on the ray, and with non-finite rays).
#[test]
fn two_ray_closest_hits_match_single_rays() {
    let mut rng = Rng(4242);
    let mesh = soup(&mut rng, 600);
    let (a, b) = scene_pair(&[&mesh]);
    for i in 0..2000 {
        let mut o = [rng.point(-1.5, 1.5), rng.point(-1.5, 1.5)];
        let d = [rng.dir(), rng.dir()];
        let tmax = [if i % 3 == 0 { rng.range(0.1, 2.0) } else { f32::INFINITY }, rng.range(0.5, 3.0)];
        if i % 97 == 0 {
            o[i % 2] = Vec3::new(f32::NAN, 0.0, 0.0);
        }
        for s in [&a, &b] {
            let want = [0, 1]
                .map(|j| s.closest_hit_where(o[j], d[j], tmax[j], |id| !(id + j as u32).is_multiple_of(3)));
            let got = s.closest_hit2_inline(o, d, tmax, |j, id| !(id + j as u32).is_multiple_of(3));
            assert_eq!(got, want, "ray pair {i}");
        }
    }
}
