//! Cross-check of kiln-atlas against the PyPI `xatlas` (run live inside the test where it is quick,
//! else its recorded figures from `../shared/reference/xatlas`) and Blender's Smart UV Project and
//! Lightmap Pack exports (`../shared/reference/blender/uv`), all measured by the same independent
//! `../shared/tools/atlas_metrics.py`, and printed side by side. Both are measured at 1024² with 4
//! texels of padding (xatlas's W × H atlas squeezed into the square, as the targets are stated).
//!
//! Asserted: kiln's mean utilization is at least xatlas's; on every mesh its L2 stretch is at most
//! xatlas's and at most 1.01, and its seam ratio and output vertex count are at most those xatlas
//! recorded (`shared/reference/xatlas/*.res1024_pad4.json`). Needs `../shared` and the Python venv
//! (see `common::missing`).

#[path = "../atlas/tests/common/mod.rs"]
mod common;

use common::{fixtures, metrics_at, python, shared_path, write_obj, XATLAS_SCRIPT};
use kiln_atlas::{generate, AtlasInput, AtlasOptions};
use serde_json::Value;
use std::fmt::Write as _;
use std::process::Command;

/// Meshes whose xatlas run is quick enough to repeat in every test run (reference `generate` < 2 s).
const LIVE: &[&str] = &["cow", "fandisk", "spot", "suzanne", "teapot"];
/// Meshes kiln unwraps in the test; the bunny only in optimised builds.
const MESHES: &[&str] = &["cow", "fandisk", "rocker-arm", "spot", "suzanne", "teapot", "stanford-bunny"];

/// (utilization, L2, charts) from a metrics report.
fn figures(m: &Value) -> (f64, f64, f64) {
    (
        m["utilization"]["texel_coverage"].as_f64().expect("coverage"),
        m["stretch"]["l2"].as_f64().expect("l2"),
        m["charts"].as_f64().expect("charts"),
    )
}

#[test]
fn kiln_beats_xatlas_on_the_fixture_meshes() {
    let Some(shared) = shared_path("") else { return };
    if fixtures().is_none() {
        return;
    }
    let Some(python) = python() else { return };
    let tmp = std::env::temp_dir().join(format!("kiln-atlas-xatlas-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let mut table = String::from(
        "mesh | kiln util / L2 / charts / s / seam ratio / vertices | xatlas util / L2 / charts / s (source) / seam ratio / vertices | Blender smart util / L2 | lightmap util / L2\n",
    );
    let (mut sum_kiln, mut sum_x, mut n) = (0.0, 0.0, 0.0);
    for &name in MESHES {
        if name == "stanford-bunny"
            && cfg!(debug_assertions)
            && std::env::var_os("KILN_ATLAS_BUNNY").is_none()
        {
            println!("stanford-bunny skipped (runs in --release or with KILN_ATLAS_BUNNY=1)");
            continue;
        }
        let src = shared.join(format!("fixtures/meshes/{name}.obj"));
        let mesh = kiln_bake::io::mesh::read_mesh(&src).expect("fixture loads");
        let positions: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.to_array()).collect();
        let input = AtlasInput { positions: &positions, indices: &mesh.indices, normals: None, uvs: None };
        let atlas = generate(&input, &AtlasOptions::default()).expect("atlas");
        let kiln_obj = tmp.join(format!("{name}.kiln.obj"));
        write_obj(&kiln_obj, &positions, &atlas);
        let (ku, kl, kc) = figures(&metrics_at(&python, &kiln_obj, "1024", 4));
        let path = shared.join(format!("reference/xatlas/{name}.res1024_pad4.json"));
        let rec: Value =
            serde_json::from_slice(&std::fs::read(&path).expect("xatlas reference")).expect("JSON");
        let x_seams = rec["metrics_1024"]["seams"]["length_ratio"].as_f64().expect("seam ratio");
        let x_vertices = rec["xatlas"]["output_vertices"].as_u64().expect("output vertices") as usize;
        let (xu, xl, xc, xs, source) = if LIVE.contains(&name) {
            let x_obj = tmp.join(format!("{name}.xatlas.obj"));
            let out = Command::new(&python)
                .arg("-c")
                .arg(XATLAS_SCRIPT)
                .arg(&src)
                .arg(&x_obj)
                .output()
                .expect("xatlas");
            assert!(out.status.success(), "xatlas on {name}: {}", String::from_utf8_lossy(&out.stderr));
            let info: Value = serde_json::from_slice(&out.stdout).expect("xatlas JSON");
            let (u, l, c) = figures(&metrics_at(&python, &x_obj, "1024", 4));
            (u, l, c, info["seconds"].as_f64().unwrap_or(f64::NAN), "live")
        } else {
            let (u, l, c) = figures(&rec["metrics_1024"]);
            (u, l, c, rec["xatlas"]["generate_s"].as_f64().unwrap_or(f64::NAN), "recorded")
        };
        let blender = |method: &str| {
            let glb = shared.join(format!("reference/blender/uv/{name}_{method}.glb"));
            if glb.exists() {
                let (u, l, _) = figures(&metrics_at(&python, &glb, "1024", 4));
                format!("{u:.3} / {l:.4}")
            } else {
                "-".to_string()
            }
        };
        writeln!(
            table,
            "{name} | {ku:.3} / {kl:.4} / {kc} / {:.2} / {:.3} / {} | {xu:.3} / {xl:.4} / {xc} / {xs:.2} ({source}) / {x_seams:.3} / {x_vertices} | {} | {}",
            atlas.stats.timings.total_s,
            atlas.stats.seam_ratio,
            atlas.vertices.len(),
            blender("smart"),
            blender("lightmap")
        )
        .unwrap();
        assert!(kl <= xl + 1e-9 && kl <= 1.01, "{name}: kiln L2 stretch {kl} is above xatlas's {xl} or 1.01");
        let seams = atlas.stats.seam_ratio;
        assert!(seams <= x_seams, "{name}: kiln seam ratio {seams} is above xatlas's {x_seams}");
        let vertices = atlas.vertices.len();
        assert!(vertices <= x_vertices, "{name}: kiln has {vertices} vertices, xatlas {x_vertices}");
        sum_kiln += ku;
        sum_x += xu;
        n += 1.0;
    }
    let _ = std::fs::remove_dir_all(&tmp);
    println!("{table}mean utilization: kiln {:.3}, xatlas {:.3}", sum_kiln / n, sum_x / n);
    assert!(sum_kiln >= sum_x, "kiln's mean utilization is below xatlas's");
}
