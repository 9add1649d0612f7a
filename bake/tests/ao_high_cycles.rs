//! AO from the high mesh against Cycles' selected-to-active AO bake (`fixtures/coarse/`, made by
//! `refgen/blender/coarse_lows.py`): per low texel the high point the normal-bake ray finds, AO
//! there about the high normal against the high mesh. kiln at 256 samples against Cycles at
//! 1024, over Cycles' hit mask: RMSE ≤ 0.02. On the coarse lows the texels where Blender's own
//! normal bake stores a normal more than 5° from the high normal at its ray's hit (Cycles
//! evaluates the high elsewhere there; `normal_coarse.rs` shows it) are left out and counted.
//! The coarse lows' highs are the fixture meshes of
//! `../shared/fixtures/meshes`, the pairs those of `../shared/reference/blender/pairs`; without
//! `../shared` the test skips (fails under `KILN_REQUIRE_SHARED=1`).

#[path = "support/coarse.rs"]
mod coarse;
mod support;

use glam::Vec3;
use kiln_bake::ao::{bake_ao_map_from_high, AoSettings};
use kiln_bake::io::mesh::read_mesh;
use kiln_bake::normal::{bake_normal_map, NormalBakeOptions};
use kiln_bake::normal_verify::decode_map;
use kiln_bake::{Image, Mesh};
use std::collections::HashMap;
use std::path::Path;

/// RMSE and mean signed difference (kiln − reference) over `mask` without the texels of
/// `left_out`, and the mask texels kiln did not bake.
fn compare(
    ao: &Image,
    baked: &[bool],
    reference: &Image,
    mask: &Image,
    left_out: &[bool],
) -> (f64, f64, usize) {
    let (mut se, mut sd, mut n, mut unbaked) = (0.0f64, 0.0f64, 0usize, 0usize);
    for i in 0..(mask.width * mask.height) as usize {
        if mask.data[i * mask.channels as usize] < 0.5 || left_out[i] {
            continue;
        }
        unbaked += !baked[i] as usize;
        let d = ao.data[i] as f64 - reference.data[i * reference.channels as usize] as f64;
        se += d * d;
        sd += d;
        n += 1;
    }
    ((se / n as f64).sqrt(), sd / n as f64, unbaked)
}

/// kiln's 256-sample AO from `high` onto `low` with Blender's window (cage extrusion, max ray
/// distance from the extruded origin) against `reference` over `mask`.
#[allow(clippy::too_many_arguments)]
fn from_high(
    label: &str,
    low: &Path,
    high: &Path,
    extrusion: f32,
    max_ray: f32,
    distance: f32,
    reference: &str,
    mask: &str,
    normal_reference: Option<&str>,
) -> (f64, f64, usize) {
    let (low, high) = (read_mesh(low).unwrap(), read_mesh(high).unwrap());
    let projection = NormalBakeOptions {
        width: 256,
        height: 256,
        max_front: Some(extrusion),
        max_back: Some(max_ray - extrusion),
        dilate: 0,
        ..Default::default()
    };
    let settings = AoSettings::fixed(256, distance);
    let ao = bake_ao_map_from_high(&low, &high, None, &[], &projection, &settings, &|_| {}).unwrap();
    let mask = coarse::read(mask);
    let left_out = match normal_reference {
        Some(name) => blender_normal_outliers(&low, &high, &projection, &coarse::read(name), &mask),
        None => vec![false; ao.baked.len()],
    };
    let (rmse, bias, unbaked) = compare(&ao.image, &ao.baked, &coarse::read(reference), &mask, &left_out);
    let (all, _, _) =
        compare(&ao.image, &ao.baked, &coarse::read(reference), &mask, &vec![false; left_out.len()]);
    eprintln!(
        "{label}: RMSE {rmse:.4}, bias {bias:+.4} ({} texels left out; all: RMSE {all:.4}), {unbaked} mask texels not baked, {} missed",
        left_out.iter().filter(|&&b| b).count(),
        ao.missed
    );
    (rmse, bias, unbaked)
}

/// The texels of `mask` where Blender's normal map is more than 5° from kiln's (both decoded with
/// the low frame), kiln's following the high normal at the ray's hit.
fn blender_normal_outliers(
    low: &Mesh,
    high: &Mesh,
    projection: &NormalBakeOptions,
    blender: &Image,
    mask: &Image,
) -> Vec<bool> {
    let bake = bake_normal_map(low, high, None, projection).unwrap();
    let keep = |x: u32, y: u32| mask.texel(x, y)[0] > 0.5;
    let ours: HashMap<(u32, u32), Vec3> = decode_map(low, &bake.normal, false, false, keep)
        .unwrap()
        .into_iter()
        .filter_map(|t| Some(((t.x, t.y), t.normal?)))
        .collect();
    let mut out = vec![false; (mask.width * mask.height) as usize];
    for t in decode_map(low, blender, false, false, keep).unwrap() {
        if let (Some(b), Some(a)) = (t.normal, ours.get(&(t.x, t.y))) {
            out[(t.y * mask.width + t.x) as usize] = a.dot(b).clamp(-1.0, 1.0).acos().to_degrees() > 5.0;
        }
    }
    out
}

#[test]
fn ao_from_the_high_matches_cycles_selected_to_active_on_coarse_lows() {
    let Some(meshes) = support::shared_path("fixtures/meshes") else { return };
    let index = coarse::index();
    let mut failures = Vec::new();
    for (case, facts) in index["cases"].as_object().unwrap() {
        if facts["shading"] != "smooth" {
            continue;
        }
        let f = |k: &str| facts[k].as_f64().unwrap() as f32;
        let (rmse, _, unbaked) = from_high(
            case,
            &coarse::low_mesh_path(case),
            &meshes.join(format!("{}.obj", facts["mesh"].as_str().unwrap())),
            f("cage_extrusion"),
            f("max_ray_distance"),
            f("ao_distance"),
            &format!("{case}_ao_high_1024spp.png"),
            &format!("{case}_mask_hit.png"),
            Some(&format!("{case}_normal.png")),
        );
        if rmse > 0.02 || unbaked > 20 {
            failures.push(format!("{case}: RMSE {rmse:.4}, {unbaked} not baked"));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

#[test]
fn ao_from_the_high_matches_cycles_selected_to_active_on_the_blender_pairs() {
    let Some(pairs) = support::shared_path("reference/blender/pairs") else { return };
    let index = coarse::index();
    let mut failures = Vec::new();
    for (name, facts) in index["pairs"].as_object().unwrap() {
        let f = |k: &str| facts[k].as_f64().unwrap() as f32;
        let file = |k: &str| pairs.join(Path::new(facts[k].as_str().unwrap()).file_name().unwrap());
        let (rmse, _, unbaked) = from_high(
            name,
            &file("low"),
            &file("high"),
            f("cage_extrusion"),
            f("max_ray_distance"),
            f("ao_distance"),
            &format!("pair_{name}_ao_high_1024spp.png"),
            &format!("pair_{name}_mask_hit.png"),
            None,
        );
        if rmse > 0.02 || unbaked > 20 {
            failures.push(format!("{name}: RMSE {rmse:.4}, {unbaked} not baked"));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}
