//! Every fixture mesh through kiln-atlas, measured by the independent `atlas_metrics.py`:
//! zero overlaps (across and within charts), no flipped or mirrored triangles, every UV in
//! [0, 1], padding respected, every face kept. Needs `../shared` and the Python venv (see `common::missing`).
//! The bunny (69k triangles) runs only in optimised builds (`cargo test --release`) or with
//! `KILN_ATLAS_BUNNY=1`, to keep the debug suite fast.

mod common;

use kiln_atlas::{generate, AtlasInput, AtlasOptions};

fn check_mesh(name: &str) {
    let Some(dir) = common::fixtures() else { return };
    let mesh = common::load_obj(&dir.join(format!("{name}.obj")));
    let input = AtlasInput { positions: &mesh.positions, indices: &mesh.indices, normals: None, uvs: None };
    let options = AtlasOptions::default();
    let atlas = generate(&input, &options).expect("atlas");
    // The library's own account first.
    assert_eq!(atlas.indices.len(), mesh.indices.len(), "{name}: faces kept");
    assert!(
        atlas.vertices.iter().all(|v| v.uv.iter().all(|c| c.is_finite() && (0.0..=1.0).contains(c))),
        "{name}: UV range"
    );
    assert_eq!(atlas.stats.overlapping_pairs, 0, "{name}: own overlap count");
    assert_eq!(atlas.stats.flipped_triangles, 0, "{name}: own flip count");
    assert_eq!(atlas.stats.mirrored_charts, 0, "{name}: own mirror count");
    let Some(python) = common::python() else { return };
    let tmp = std::env::temp_dir().join(format!("kiln-atlas-test-{}-{name}.obj", std::process::id()));
    common::write_obj(&tmp, &mesh.positions, &atlas);
    let m = common::metrics(&python, &tmp, options.padding);
    let _ = std::fs::remove_file(&tmp);
    let get = |path: &str| -> f64 {
        path.split('.')
            .fold(&m, |v, k| &v[k])
            .as_f64()
            .unwrap_or_else(|| panic!("{name}: metric {path} missing: {m}"))
    };
    println!(
        "{name}: charts {} util {:.3} l2 {:.4} linf {:.2} min gap {:.2} texels",
        get("charts"),
        get("utilization.texel_coverage"),
        get("stretch.l2"),
        get("stretch.linf"),
        get("padding.min_distance_texels")
    );
    assert_eq!(get("triangles") as usize, mesh.indices.len(), "{name}: triangles");
    assert_eq!(get("overlap.triangle_pairs_same_chart"), 0.0, "{name}: overlaps within charts");
    assert_eq!(get("overlap.triangle_pairs_cross_chart"), 0.0, "{name}: overlaps across charts");
    assert_eq!(get("overlap.texels_multiply_covered"), 0.0, "{name}: texels covered twice");
    assert_eq!(get("overlap.flipped_triangles"), 0.0, "{name}: flipped triangles");
    assert_eq!(get("charts_mirrored"), 0.0, "{name}: mirrored charts");
    assert_eq!(get("out_of_bounds.triangles"), 0.0, "{name}: out of bounds");
    assert_eq!(m["padding"]["pass"], serde_json::Value::Bool(true), "{name}: padding {}", m["padding"]);
    // The library's stretch is the metric's stretch.
    assert!((get("stretch.l2") - atlas.stats.stretch.l2).abs() < 1e-3, "{name}: l2 agrees");
    assert!(
        (get("utilization.uv_area_over_unit_square") - atlas.stats.utilization).abs() < 1e-3,
        "{name}: util agrees"
    );
    // The library's seam ratio is the metric's, exactly up to summation order.
    assert!((get("seams.length_ratio") - atlas.stats.seam_ratio).abs() < 1e-6, "{name}: seam ratio agrees");
    assert_eq!(atlas.stats.output_vertices, atlas.vertices.len(), "{name}: output vertices");
}

#[test]
fn cow_atlas_is_valid() {
    check_mesh("cow");
}

#[test]
fn fandisk_atlas_is_valid() {
    check_mesh("fandisk");
}

#[test]
fn rocker_arm_atlas_is_valid() {
    check_mesh("rocker-arm");
}

#[test]
fn spot_atlas_is_valid() {
    check_mesh("spot");
}

#[test]
fn suzanne_atlas_is_valid() {
    check_mesh("suzanne");
}

#[test]
fn teapot_atlas_is_valid() {
    check_mesh("teapot");
}

#[test]
fn bunny_atlas_is_valid() {
    if cfg!(debug_assertions) && std::env::var_os("KILN_ATLAS_BUNNY").is_none() {
        println!("skipped: the 69k-triangle bunny runs in --release or with KILN_ATLAS_BUNNY=1");
        return;
    }
    check_mesh("stanford-bunny");
}
