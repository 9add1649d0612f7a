//! kiln's AO on coarse low-poly meshes against Cycles (`fixtures/coarse/`, made by
//! `refgen/blender/coarse_lows.py`): decimated fixture meshes (~300–1,400 triangles, smooth and
//! flat shaded, Smart UV Project), 256², AO distance 0.2 × the diagonal. kiln at 256 samples
//! against Cycles at 1024, over Cycles' raster mask: RMSE ≤ 0.02 and |mean bias| ≤ 0.005 with
//! the shadow-terminator offset at Cycles' default. These data are committed, so nothing skips.

#[path = "support/coarse.rs"]
mod coarse;

use kiln_bake::ao::{bake_ao_map, AoSettings, DEFAULT_TERMINATOR_OFFSET};
use kiln_bake::io::mesh::read_mesh;
use kiln_bake::Image;

/// RMSE and mean signed difference (kiln − reference) of `ao` over `mask`.
fn compare(ao: &Image, reference: &Image, mask: &Image) -> (f64, f64) {
    let (mut se, mut sd, mut n) = (0.0f64, 0.0f64, 0usize);
    for i in 0..(mask.width * mask.height) as usize {
        if mask.data[i * mask.channels as usize] < 0.5 {
            continue;
        }
        let d =
            ao.data[i * ao.channels as usize] as f64 - reference.data[i * reference.channels as usize] as f64;
        se += d * d;
        sd += d;
        n += 1;
    }
    ((se / n as f64).sqrt(), sd / n as f64)
}

/// kiln's 256-sample AO of `case`'s low mesh alone, with terminator offset `cutoff`, against
/// Cycles' `reference` bake: (RMSE, bias).
fn low_ao(case: &str, cutoff: f32, reference: &str) -> (f64, f64) {
    let facts = &coarse::index()["cases"][case];
    let distance = facts["ao_distance"].as_f64().unwrap() as f32;
    let mesh = read_mesh(&coarse::low_mesh_path(case)).unwrap();
    let settings = AoSettings { terminator_offset: cutoff, ..AoSettings::fixed(256, distance) };
    let ao = bake_ao_map(&mesh, &[], 256, 256, &settings, &|_| {}).unwrap();
    compare(
        &ao.image,
        &coarse::read(&format!("{case}_{reference}.png")),
        &coarse::read(&format!("{case}_mask_raster.png")),
    )
}

fn cases() -> Vec<String> {
    coarse::index()["cases"].as_object().unwrap().keys().cloned().collect()
}

#[test]
fn coarse_low_ao_matches_cycles_with_the_terminator_offset() {
    let mut failures = Vec::new();
    for case in cases() {
        let (rmse, bias) = low_ao(&case, DEFAULT_TERMINATOR_OFFSET, "ao_1024spp");
        let (cycles_rmse, cycles_bias) = compare(
            &coarse::read(&format!("{case}_ao_256spp.png")),
            &coarse::read(&format!("{case}_ao_1024spp.png")),
            &coarse::read(&format!("{case}_mask_raster.png")),
        );
        eprintln!(
            "{case}: kiln 256 vs Cycles 1024: RMSE {rmse:.4}, bias {bias:+.4}; Cycles 256 vs 1024: RMSE {cycles_rmse:.4}, bias {cycles_bias:+.4}"
        );
        if rmse > 0.02 || bias.abs() > 0.005 {
            failures.push(format!("{case}: RMSE {rmse:.4}, bias {bias:+.4}"));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

#[test]
fn without_the_terminator_offset_smooth_coarse_lows_bake_darker() {
    // What the offset is for: on a smooth-shaded coarse low, tracing every ray from the flat
    // facet darkens the map against Cycles; a flat-shaded low is not affected.
    for case in cases() {
        let (_, on) = low_ao(&case, DEFAULT_TERMINATOR_OFFSET, "ao_1024spp");
        let (_, off) = low_ao(&case, 0.0, "ao_1024spp");
        eprintln!("{case}: bias with offset {on:+.4}, without {off:+.4}");
        if case.ends_with("_flat") {
            assert_eq!(on, off, "{case}: flat triangles are never lifted");
        } else {
            assert!(off < on - 0.003, "{case}: {off} vs {on}");
        }
    }
}
