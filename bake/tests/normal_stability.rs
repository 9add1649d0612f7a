//! The normal baker where baking methods usually fail and its options, on
//! procedural meshes whose correct answer is known: holes in the high mesh, overlapping shells,
//! hard edges, mirrored UVs, degenerate tangent frames; plus determinism across thread counts,
//! y-down, object space, height, cage, match-by-name and back-face handling.

use glam::{Vec2, Vec3, Vec4};
use kiln_bake::mesh::{Mesh, NamedRange};
use kiln_bake::normal::{bake_normal_map, HitSelection, NormalBake, NormalBakeOptions};
use kiln_bake::normal_verify::{verify_normal_map, HighReference, VerifyOptions};

/// An n×n grid over [x0, x1] × [y0, y1] at height z(x, y), normal +Z-ish (from the gradient),
/// UVs mapping the rectangle `uv` (glTF v down: larger y = smaller v).
fn grid(
    n: u32,
    (x0, x1): (f32, f32),
    (y0, y1): (f32, f32),
    z: impl Fn(f32, f32) -> f32,
    uv: [f32; 4],
) -> Mesh {
    let mut positions = Vec::new();
    let mut uvs = Vec::new();
    let mut normals = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (s, t) = (i as f32 / n as f32, j as f32 / n as f32);
            let (x, y) = (x0 + (x1 - x0) * s, y0 + (y1 - y0) * t);
            positions.push(Vec3::new(x, y, z(x, y)));
            uvs.push(Vec2::new(uv[0] + (uv[2] - uv[0]) * s, uv[3] - (uv[3] - uv[1]) * t));
            let e = 1e-3;
            let (dx, dy) = ((z(x + e, y) - z(x - e, y)) / (2.0 * e), (z(x, y + e) - z(x, y - e)) / (2.0 * e));
            normals.push(Vec3::new(-dx, -dy, 1.0).normalize());
        }
    }
    let mut indices = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let v = j * (n + 1) + i;
            indices.push([v, v + 1, v + n + 2]);
            indices.push([v, v + n + 2, v + n + 1]);
        }
    }
    Mesh { positions, normals: Some(normals), uvs: Some(uvs), indices, ..Default::default() }
}

/// The low plane z = 0 over [-1, 1]², UV (0..1, 0..1).
fn low_plane() -> Mesh {
    grid(1, (-1.0, 1.0), (-1.0, 1.0), |_, _| 0.0, [0.0, 0.0, 1.0, 1.0])
}

fn append(a: &Mesh, b: &Mesh) -> Mesh {
    let mut m = a.clone();
    let off = m.positions.len() as u32;
    m.positions.extend(&b.positions);
    m.normals.as_mut().unwrap().extend(b.normals.as_ref().unwrap());
    m.uvs.as_mut().unwrap().extend(b.uvs.as_ref().unwrap());
    m.indices.extend(b.indices.iter().map(|t| t.map(|i| i + off)));
    m
}

fn opts(res: u32) -> NormalBakeOptions {
    NormalBakeOptions {
        width: res,
        height: res,
        max_front: Some(0.2),
        max_back: Some(0.2),
        dilate: 2,
        ..Default::default()
    }
}

fn assert_finite(b: &NormalBake) {
    assert!(
        b.normal.data.iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v)),
        "non-finite or out-of-range normal"
    );
    assert!(b.miss_mask.data.iter().all(|v| v.is_finite()));
    if let Some(h) = &b.height {
        assert!(h.data.iter().all(|v| v.is_finite()));
    }
}

fn rgb(b: &NormalBake, x: u32, y: u32) -> Vec3 {
    let t = b.normal.texel(x, y);
    Vec3::new(t[0], t[1], t[2])
}

fn decode_plain(c: Vec3) -> Vec3 {
    (c * 2.0 - Vec3::ONE).normalize()
}

/// The high mesh of the plane cases: an `n × n` height field z = `z(x, y)` over [−1.2, 1.2]²,
/// a little larger than the low plane so that every ray finds it.
fn high_field(n: u32, z: impl Fn(f32, f32) -> f32) -> Mesh {
    grid(n, (-1.2, 1.2), (-1.2, 1.2), z, [0.0, 0.0, 1.0, 1.0])
}

#[test]
fn tilted_plane_gives_the_exact_tangent_space_normal() {
    let high = high_field(4, |x, y| 0.05 + 0.1 * x - 0.05 * y);
    let b = bake_normal_map(&low_plane(), &high, None, &opts(32)).unwrap();
    assert_finite(&b);
    assert_eq!(b.stats.texels_missed, 0);
    let expect = Vec3::new(-0.1, 0.05, 1.0).normalize();
    for (x, y) in [(3, 5), (16, 16), (30, 2)] {
        let n = decode_plain(rgb(&b, x, y));
        assert!(n.angle_between(expect).to_degrees() < 0.01, "{n} vs {expect}");
    }
}

#[test]
fn holes_in_the_high_mesh_are_misses_that_keep_the_low_normal() {
    // High = the plane with the square |x|, |y| < 0.5 cut out.
    let mut high = grid(8, (-1.0, 1.0), (-1.0, 1.0), |x, _| 0.02 + 0.2 * x, [0.0, 0.0, 1.0, 1.0]);
    let p = high.positions.clone();
    high.indices.retain(|t| {
        let c = (p[t[0] as usize] + p[t[1] as usize] + p[t[2] as usize]) / 3.0;
        !(c.x.abs() < 0.5 && c.y.abs() < 0.5)
    });
    let mut o = opts(64);
    o.height_map = true;
    let b = bake_normal_map(&low_plane(), &high, None, &o).unwrap();
    assert_finite(&b);
    assert!(
        b.stats.texels_missed > 0 && b.stats.miss_percent > 5.0 && b.stats.miss_percent < 40.0,
        "{:?}",
        b.stats
    );
    // The hole's centre: low normal, a marked miss, zero height.
    assert!((rgb(&b, 32, 32) - Vec3::new(0.5, 0.5, 1.0)).length() < 1e-6);
    assert_eq!(b.miss_mask.texel(32, 32)[0], 1.0);
    assert_eq!(b.height.as_ref().unwrap().texel(32, 32)[0], 0.0);
    // Outside the hole: a hit.
    assert_eq!(b.miss_mask.texel(2, 2)[0], 0.0);
    assert!(decode_plain(rgb(&b, 2, 2)).x < -0.1);
    // A chosen miss colour replaces the missed texels only.
    o.miss_color = Some([1.0, 0.0, 1.0]);
    let c = bake_normal_map(&low_plane(), &high, None, &o).unwrap();
    assert_eq!(rgb(&c, 32, 32), Vec3::new(1.0, 0.0, 1.0));
    assert_eq!(rgb(&c, 2, 2), rgb(&b, 2, 2));
}

#[test]
fn overlapping_shells_follow_the_hit_selection_rule() {
    // Two shells over the whole plane: one above (z = 0.1, tilted +x) and one just below
    // (z = -0.02, tilted -y).
    let above = grid(2, (-1.5, 1.5), (-1.5, 1.5), |x, _| 0.1 + 0.05 * x, [0.0, 0.0, 1.0, 1.0]);
    let below = grid(2, (-1.5, 1.5), (-1.5, 1.5), |_, y| -0.02 - 0.05 * y, [0.0, 0.0, 1.0, 1.0]);
    let high = append(&above, &below);
    let n_above = Vec3::new(-0.05, 0.0, 1.0).normalize();
    let n_below = Vec3::new(0.0, 0.05, 1.0).normalize();
    let first = bake_normal_map(&low_plane(), &high, None, &opts(16)).unwrap();
    assert_finite(&first);
    assert!(decode_plain(rgb(&first, 8, 8)).angle_between(n_above) < 1e-3);
    let mut o = opts(16);
    o.hit_selection = HitSelection::NearestToSurface;
    let nearest = bake_normal_map(&low_plane(), &high, None, &o).unwrap();
    assert!(decode_plain(rgb(&nearest, 8, 8)).angle_between(n_below) < 1e-3);
}

#[test]
fn mirrored_uvs_decode_to_the_high_normal_on_both_halves() {
    // Low plane in two halves; the right half's UVs mirror the left half's (u runs backwards).
    let left = grid(1, (-1.0, 0.0), (-1.0, 1.0), |_, _| 0.0, [0.0, 0.0, 0.5, 1.0]);
    let right = grid(1, (0.0, 1.0), (-1.0, 1.0), |_, _| 0.0, [0.5, 0.0, 0.0, 1.0]);
    let mut low = append(&left, &right);
    // Let the baker generate tangents; the mirrored half must get w = -1.
    low.tangents = None;
    // Mirror-symmetric about x = 0, as the content of mirrored UVs is.
    let high = high_field(64, |x, y| 0.03 * (5.0 * x).cos() * (3.0 * y).cos());
    let b = bake_normal_map(&low, &high, None, &opts(64)).unwrap();
    assert_finite(&b);
    let mut low_t = low.clone();
    kiln_bake::tangent::generate_tangents(&mut low_t).unwrap();
    let signs: Vec<f32> = low_t.tangents.as_ref().unwrap().iter().map(|t| t.w).collect();
    assert!(signs.contains(&-1.0) && signs.contains(&1.0));
    // Both halves share the UV space; the right half is baked over the left (lowest triangle id
    // wins overlaps), so verify the left half's map with the left half only.
    let left_t = {
        let mut m = left.clone();
        kiln_bake::tangent::generate_tangents(&mut m).unwrap();
        m
    };
    let bl = bake_normal_map(&left_t, &high, None, &opts(64)).unwrap();
    let mut right_t = right.clone();
    kiln_bake::tangent::generate_tangents(&mut right_t).unwrap();
    assert!(right_t.tangents.as_ref().unwrap().iter().all(|t| t.w == -1.0));
    let br = bake_normal_map(&right_t, &high, None, &opts(64)).unwrap();
    let reference = HighReference::new(&high);
    let v = VerifyOptions { front: 0.2, back: 0.2, ..Default::default() };
    for (mesh, map) in [(&left_t, &bl), (&right_t, &br)] {
        let r = verify_normal_map(mesh, &reference, &map.normal, None, &v).unwrap();
        assert!(r.error.count > 500 && r.error.mean_deg < 0.05, "{r:?}");
    }
    // The mirrored tangent makes the two halves' maps of the symmetric surface the same
    // texels, which is what mirroring UVs is for.
    let (l, r) = (rgb(&bl, 16, 20), rgb(&br, 16, 20));
    assert!((l - r).length() < 1e-3, "{l} {r}");
    assert!((l - Vec3::new(0.5, 0.5, 1.0)).length() > 0.01, "the sample should not be flat: {l}");
}

#[test]
fn degenerate_frames_and_zero_uv_triangles_never_make_nan() {
    let high = high_field(8, |x, _| 0.05 + 0.1 * x);
    // Tangents parallel to the normal: every frame degenerate.
    let mut low = low_plane();
    low.tangents = Some(vec![Vec4::new(0.0, 0.0, 1.0, 1.0); low.positions.len()]);
    let b = bake_normal_map(&low, &high, None, &opts(16)).unwrap();
    assert_finite(&b);
    assert_eq!(b.stats.degenerate_frames, b.stats.samples);
    assert!((rgb(&b, 8, 8) - Vec3::new(0.5, 0.5, 1.0)).length() < 1e-6);
    // A zero-UV-area triangle next to good ones: skipped by the rasterizer, reported, finite.
    let mut low = grid(2, (-1.0, 1.0), (-1.0, 1.0), |_, _| 0.0, [0.0, 0.0, 1.0, 1.0]);
    let uvs = low.uvs.as_mut().unwrap();
    let [a, b0, c] = low.indices[0];
    uvs[b0 as usize] = uvs[a as usize];
    uvs[c as usize] = uvs[a as usize];
    let baked = bake_normal_map(&low, &high, None, &opts(16)).unwrap();
    assert_finite(&baked);
    assert!(baked.stats.skipped_low_triangles >= 1);
    assert!(baked.stats.tangents_generated.unwrap().zero_uv_area_triangles >= 1);
}

#[test]
fn hard_edged_cube_bakes_without_nan_and_reports_corner_misses() {
    // A unit cube with split (per-face) normals and a cross-shaped unwrap; high = a slightly
    // smaller sphere-ish rounded cube (the cube's corners pushed in).
    let mut low = Mesh { normals: Some(Vec::new()), uvs: Some(Vec::new()), ..Default::default() };
    let faces = [
        (Vec3::X, Vec3::Y, Vec3::Z),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::Z, Vec3::X),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::Y, Vec3::X),
    ];
    for (k, (n, u, v)) in faces.iter().enumerate() {
        let base = low.positions.len() as u32;
        let (cu, cv) = ((k % 3) as f32 / 3.0, (k / 3) as f32 / 2.0);
        for (s, t) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            let p = *n + *u * (2.0 * s - 1.0) + *v * (2.0 * t - 1.0);
            low.positions.push(p);
            low.normals.as_mut().unwrap().push(*n);
            low.uvs.as_mut().unwrap().push(Vec2::new(cu + (0.02 + 0.29 * s), cv + (0.48 - 0.46 * t)));
        }
        // Counter-clockwise seen from outside: u × v = n for these faces or its opposite.
        if u.cross(*v).dot(*n) > 0.0 {
            low.indices.push([base, base + 1, base + 2]);
            low.indices.push([base, base + 2, base + 3]);
        } else {
            low.indices.push([base, base + 2, base + 1]);
            low.indices.push([base, base + 3, base + 2]);
        }
    }
    // High: a sphere of radius 1.15 (inside the cube's corners at 1.73, outside its faces at 1).
    let mut high = Mesh::default();
    let (nu, nv) = (48u32, 24u32);
    for j in 0..=nv {
        for i in 0..=nu {
            let th = std::f32::consts::PI * j as f32 / nv as f32;
            let ph = 2.0 * std::f32::consts::PI * i as f32 / nu as f32;
            high.positions.push(Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()) * 1.15);
        }
    }
    for j in 0..nv {
        for i in 0..nu {
            let v = j * (nu + 1) + i;
            high.indices.push([v, v + 1, v + nu + 2]);
            high.indices.push([v, v + nu + 2, v + nu + 1]);
        }
    }
    high.normals = Some(high.positions.iter().map(|p| p.normalize()).collect());
    let mut o = opts(64);
    o.max_front = Some(0.2);
    o.max_back = Some(0.2);
    let b = bake_normal_map(&low, &high, None, &o).unwrap();
    assert_finite(&b);
    // Face centres hit (sphere at 1.15 is within +0.2), corners (|p| up to 1.73) miss.
    assert!(b.stats.texels_missed > 0 && b.stats.texels_missed < b.stats.texels_baked, "{:?}", b.stats);
    let reference = HighReference::new(&high);
    let mut low_t = low.clone();
    kiln_bake::tangent::generate_tangents(&mut low_t).unwrap();
    let v = VerifyOptions { front: 0.2, back: 0.2, ..Default::default() };
    let r = verify_normal_map(&low_t, &reference, &b.normal, None, &v).unwrap();
    assert!(r.no_reference > 0 && r.error.count > 1000, "{r:?}");
    // 8-bit-free float map: errors are the sphere's tessellation only.
    assert!(r.error.mean_deg < 0.5, "{r:?}");
}

#[test]
fn output_is_identical_on_one_and_two_threads() {
    let high = high_field(48, |x, y| 0.03 * (5.0 * x).sin() * (3.0 * y).cos());
    let mut o = opts(96);
    o.samples_per_texel = 4;
    o.height_map = true;
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| bake_normal_map(&low_plane(), &high, None, &o).unwrap())
    };
    let (a, b) = (run(1), run(2));
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.normal.data), bits(&b.normal.data));
    assert_eq!(bits(&a.height.unwrap().data), bits(&b.height.unwrap().data));
    assert_eq!(bits(&a.miss_mask.data), bits(&b.miss_mask.data));
}

#[test]
fn y_down_object_space_height_and_cage() {
    let high = high_field(4, |x, y| 0.05 + 0.1 * x + 0.1 * y);
    let up = bake_normal_map(&low_plane(), &high, None, &opts(16)).unwrap();
    let mut o = opts(16);
    o.y_down = true;
    let down = bake_normal_map(&low_plane(), &high, None, &o).unwrap();
    let (a, b) = (rgb(&up, 8, 8), rgb(&down, 8, 8));
    assert!((a.x - b.x).abs() < 1e-6 && (a.y - (1.0 - b.y)).abs() < 1e-6 && (a.z - b.z).abs() < 1e-6);
    // +Y up: the high normal leans toward -y (image down), so green is below 0.5.
    assert!(a.y < 0.5);
    let mut o = opts(16);
    o.object_space = true;
    o.height_map = true;
    let obj = bake_normal_map(&low_plane(), &high, None, &o).unwrap();
    let n = decode_plain(rgb(&obj, 8, 8));
    assert!(n.angle_between(Vec3::new(-0.1, -0.1, 1.0)) < 1e-3, "{n}");
    // Texel (8, 8) samples UV (17/32, 17/32): x = 1/16, y = -1/16; height = 0.05 + 0.1x + 0.1y.
    let h = obj.height.as_ref().unwrap().texel(8, 8)[0];
    assert!((h - 0.05).abs() < 1e-4, "{h}");
    // A cage (the low plane lifted by 0.15) gives the same map as the window.
    let mut cage = low_plane();
    for p in &mut cage.positions {
        p.z += 0.15;
    }
    let caged = bake_normal_map(&low_plane(), &high, Some(&cage), &opts(16)).unwrap();
    assert_eq!(caged.stats.window_source, "cage");
    assert!((rgb(&caged, 8, 8) - a).length() < 1e-5);
    // A cage with other triangles is refused.
    let bad = grid(2, (-1.0, 1.0), (-1.0, 1.0), |_, _| 0.1, [0.0, 0.0, 1.0, 1.0]);
    assert!(bake_normal_map(&low_plane(), &high, Some(&bad), &opts(16)).is_err());
}

#[test]
fn match_by_name_and_ignore_backfaces() {
    // Two low objects side by side in UV; their high parts: a's tilted +x, b's tilted -x. A
    // decoy copy of b's high floats over a, nearer to the cage.
    let a_low = grid(1, (-1.0, 0.0), (-1.0, 1.0), |_, _| 0.0, [0.0, 0.0, 0.5, 1.0]);
    let b_low = grid(1, (0.0, 1.0), (-1.0, 1.0), |_, _| 0.0, [0.5, 0.0, 1.0, 1.0]);
    let mut low = append(&a_low, &b_low);
    low.ranges = vec![
        NamedRange { name: "a_low".into(), start: 0, count: 2 },
        NamedRange { name: "b_low".into(), start: 2, count: 2 },
    ];
    let a_high = grid(2, (-1.1, 0.0), (-1.1, 1.1), |x, _| 0.02 + 0.1 * x, [0.0, 0.0, 1.0, 1.0]);
    let b_high = grid(2, (-1.1, 1.1), (-1.1, 1.1), |x, _| 0.1 - 0.1 * x, [0.0, 0.0, 1.0, 1.0]);
    let mut high = append(&a_high, &b_high);
    let na = a_high.indices.len() as u32;
    high.ranges = vec![
        NamedRange { name: "a_high".into(), start: 0, count: na },
        NamedRange { name: "b_high".into(), start: na, count: high.indices.len() as u32 - na },
    ];
    let mut o = opts(32);
    o.max_front = Some(0.3);
    o.max_back = Some(0.3);
    let mixed = bake_normal_map(&low, &high, None, &o).unwrap();
    o.match_by_name = true;
    let matched = bake_normal_map(&low, &high, None, &o).unwrap();
    assert!(matched.stats.unmatched_low_objects.is_empty());
    let (na_, nb_) = (Vec3::new(-0.1, 0.0, 1.0).normalize(), Vec3::new(0.1, 0.0, 1.0).normalize());
    // Texel (8, 16) lies on a: without matching the decoy b_high (higher) wins.
    assert!(decode_plain(rgb(&mixed, 8, 16)).angle_between(nb_) < 1e-3);
    assert!(decode_plain(rgb(&matched, 8, 16)).angle_between(na_) < 1e-3);
    assert!(decode_plain(rgb(&matched, 24, 16)).angle_between(nb_) < 1e-3);
    // Without names, matching is refused.
    let mut plain = low.clone();
    plain.ranges.clear();
    assert!(bake_normal_map(&plain, &high, None, &o).is_err());

    // Back faces: flip the winding of the decoy layer; ignoring back faces then sees a_high.
    let mut flipped = high.clone();
    for t in &mut flipped.indices[na as usize..] {
        t.swap(1, 2);
    }
    let mut o = opts(32);
    o.max_front = Some(0.3);
    o.max_back = Some(0.3);
    o.ignore_backfaces = true;
    let ignored = bake_normal_map(&low, &flipped, None, &o).unwrap();
    assert!(decode_plain(rgb(&ignored, 8, 16)).angle_between(na_) < 1e-3);
}
