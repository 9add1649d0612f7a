//! kiln's normal baker against Blender's Cycles bakes of the reference pairs
//! (`shared/reference/blender/normal/`, 512², 1 spp, Blender's ray windows: front = cage
//! extrusion, back = max ray distance − extrusion).
//!
//! For each pair: (1) agreement with Blender's map (both decoded with the low mesh's MikkTSpace
//! frame) over Blender's hit mask; (2) the verifier's error of kiln's map and of Blender's map,
//! side by side; (3) on bumpyplane, the error against the analytic height-field normal.

mod support;

use glam::Vec3;
use kiln_bake::image::{ColorSpace, Image};
use kiln_bake::io::image::read_image;
use kiln_bake::io::mesh::read_mesh;
use kiln_bake::mesh::Mesh;
use kiln_bake::normal::{bake_normal_map, NormalBakeOptions, RayNormals};
use kiln_bake::normal_verify::{decode_map, verify_normal_map, AngleStats, HighReference, VerifyOptions};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

struct Case {
    name: &'static str,
    low: &'static str,
    high: &'static str,
    extrusion: f32,
    max_ray_distance: f32,
    /// Blender casts along averaged vertex normals on smooth faces with sharp edges.
    ray_normals: RayNormals,
}

const CASES: &[Case] = &[
    Case {
        name: "bumpyplane",
        low: "bumpyplane_low",
        high: "bumpyplane_high",
        extrusion: 0.1,
        max_ray_distance: 0.2,
        ray_normals: RayNormals::Interpolated,
    },
    Case {
        name: "monkey",
        low: "monkey_low",
        high: "monkey_high",
        extrusion: 0.05,
        max_ray_distance: 0.15,
        ray_normals: RayNormals::Interpolated,
    },
    Case {
        name: "roundbox_smooth",
        low: "roundbox_low_smooth",
        high: "roundbox_high",
        extrusion: 0.05,
        max_ray_distance: 0.5,
        ray_normals: RayNormals::Interpolated,
    },
    Case {
        name: "roundbox_hard",
        low: "roundbox_low_hard",
        high: "roundbox_high",
        extrusion: 0.05,
        max_ray_distance: 0.5,
        ray_normals: RayNormals::Interpolated,
    },
    // The same glb as roundbox_hard (split normals at every edge), but Blender's faces are
    // smooth with sharp edges, so its rays follow the averaged vertex normals.
    Case {
        name: "roundbox_hardedges",
        low: "roundbox_low_hardedges",
        high: "roundbox_high",
        extrusion: 0.05,
        max_ray_distance: 0.5,
        ray_normals: RayNormals::Averaged,
    },
];

fn reference_dir() -> Option<PathBuf> {
    support::shared_path("reference/blender/pairs")?;
    support::shared_path("reference/blender/normal")?;
    support::shared_path("reference/blender")
}

/// Rounds every value to 16 bits, as the PNG writer does.
fn quantize16(img: &Image) -> Image {
    let mut out = img.clone();
    for v in &mut out.data {
        *v = (v.clamp(0.0, 1.0) * 65535.0).round() / 65535.0;
    }
    out
}

struct Loaded {
    low: Mesh,
    high: Mesh,
    blender: Image,
    hit_mask: Image,
}

fn load(dir: &Path, case: &Case) -> Loaded {
    let low = read_mesh(&dir.join(format!("pairs/{}.glb", case.low))).unwrap();
    let high = read_mesh(&dir.join(format!("pairs/{}.glb", case.high))).unwrap();
    let (blender, info) =
        read_image(&dir.join(format!("normal/{}_normal_1spp.png", case.name)), ColorSpace::Linear).unwrap();
    assert_eq!(info.bit_depth, 16);
    let (hit_mask, _) =
        read_image(&dir.join(format!("normal/{}_mask_hit.png", case.name)), ColorSpace::Linear).unwrap();
    Loaded { low, high, blender, hit_mask }
}

fn bake(l: &Loaded, case: &Case) -> kiln_bake::normal::NormalBake {
    let opts = NormalBakeOptions {
        width: 512,
        height: 512,
        max_front: Some(case.extrusion),
        max_back: Some(case.max_ray_distance - case.extrusion),
        ray_normals: case.ray_normals,
        ..Default::default()
    };
    bake_normal_map(&l.low, &l.high, None, &opts).unwrap()
}

/// Mean angle between two maps decoded with the low frame, over the mask.
fn agreement(low: &Mesh, a: &Image, b: &Image, mask: &Image) -> AngleStats {
    let keep = |x: u32, y: u32| mask.texel(x, y)[0] > 0.5;
    let da = decode_map(low, a, false, false, keep).unwrap();
    let db: HashMap<(u32, u32), Vec3> = decode_map(low, b, false, false, keep)
        .unwrap()
        .into_iter()
        .filter_map(|t| Some(((t.x, t.y), t.normal?)))
        .collect();
    let mut angles: Vec<f32> = da
        .iter()
        .filter_map(|t| {
            let n = t.normal?;
            let m = db.get(&(t.x, t.y))?;
            Some(n.dot(*m).clamp(-1.0, 1.0).acos().to_degrees())
        })
        .collect();
    AngleStats::from_angles(&mut angles)
}

#[test]
fn normal_bakes_agree_with_blender_and_are_at_least_as_accurate() {
    let Some(dir) = reference_dir() else { return };
    println!(
        "{:<16} {:>10} {:>9} | {:>12} {:>12} | {:>12} {:>12} | {:>8}",
        "pair", "agree mean", "agree p95", "kiln mean", "blender mean", "kiln p95", "blender p95", "misses"
    );
    for case in CASES {
        let l = load(&dir, case);
        let baked = bake(&l, case);
        let kiln = quantize16(&baked.normal);
        let agree = agreement(&l.low, &kiln, &l.blender, &l.hit_mask);
        let high = HighReference::new(&l.high);
        let vopts = VerifyOptions {
            front: case.extrusion,
            back: case.max_ray_distance - case.extrusion,
            stride: 2,
            ray_normals: case.ray_normals,
            ..Default::default()
        };
        let vk = verify_normal_map(&l.low, &high, &kiln, Some(&l.hit_mask), &vopts).unwrap();
        let vb = verify_normal_map(&l.low, &high, &l.blender, Some(&l.hit_mask), &vopts).unwrap();
        println!(
            "{:<16} {:>10.4} {:>9.4} | {:>12.4} {:>12.4} | {:>12.4} {:>12.4} | {:>8}",
            case.name,
            agree.mean_deg,
            agree.p95_deg,
            vk.error.mean_deg,
            vb.error.mean_deg,
            vk.error.p95_deg,
            vb.error.p95_deg,
            baked.stats.texels_missed
        );
        assert!(agree.count > 1000, "{}: too few texels compared", case.name);
        assert!(
            agree.mean_deg <= 1.0,
            "{}: mean disagreement with Blender {:.3} deg",
            case.name,
            agree.mean_deg
        );
        assert!(vk.error.count > 1000);
        assert!(
            vk.error.mean_deg <= vb.error.mean_deg,
            "{}: kiln's mean error {:.4} deg exceeds Blender's {:.4} deg",
            case.name,
            vk.error.mean_deg,
            vb.error.mean_deg
        );
    }
}

/// The bumpyplane's analytic normal at glb point `p` (Blender x = glb x, Blender y = -glb z).
fn bumpyplane_normal(p: Vec3) -> Vec3 {
    let (x, y) = (p.x, -p.z);
    let lattice = [-0.75f32, -0.25, 0.25, 0.75];
    let (mut hx, mut hy) = (0.0f32, 0.0f32);
    for (i, &cx) in lattice.iter().enumerate() {
        for (j, &cy) in lattice.iter().enumerate() {
            let r_max = 0.08 + 0.02 * i as f32;
            let h = 0.02 + 0.01 * j as f32;
            let (dx, dy) = (x - cx, y - cy);
            let s = 1.0 - (dx * dx + dy * dy) / (r_max * r_max);
            if s > 0.0 {
                hx += -4.0 * h * s * dx / (r_max * r_max);
                hy += -4.0 * h * s * dy / (r_max * r_max);
            }
        }
    }
    // Blender normal (-hx, -hy, 1) in glb axes (x, z, -y).
    Vec3::new(-hx, 1.0, hy).normalize()
}

fn analytic_error(low: &Mesh, map: &Image) -> AngleStats {
    let texels = decode_map(low, map, false, false, |_, _| true).unwrap();
    let mut angles: Vec<f32> = texels
        .iter()
        .filter_map(|t| {
            Some(t.normal?.dot(bumpyplane_normal(t.position)).clamp(-1.0, 1.0).acos().to_degrees())
        })
        .collect();
    AngleStats::from_angles(&mut angles)
}

#[test]
fn bumpyplane_matches_the_analytic_normal() {
    let Some(dir) = reference_dir() else { return };
    let case = &CASES[0];
    let l = load(&dir, case);
    let baked = bake(&l, case);
    assert_eq!(baked.stats.texels_missed, 0);
    let kiln = analytic_error(&l.low, &quantize16(&baked.normal));
    let blender = analytic_error(&l.low, &l.blender);
    println!("bumpyplane vs analytic normal, 16 bits: kiln {kiln:?}");
    println!("bumpyplane vs analytic normal, 16 bits: blender {blender:?}");
    assert!(kiln.count == 512 * 512);
    assert!(kiln.mean_deg <= 0.15, "kiln mean error {:.4} deg", kiln.mean_deg);
    assert!(kiln.mean_deg <= blender.mean_deg + 0.01);
}
