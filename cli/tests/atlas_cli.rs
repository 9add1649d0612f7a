//! `kiln atlas` end to end: outputs, report, preview, TEXCOORD_1, repack, and the bad-input
//! contract (`kiln: <file>: <problem>`, exit 2, no partial output). Fixture-based cases and metric
//! checks need `../shared` and the Python venv (see `support::missing`).

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use support::kiln;

fn fixture(name: &str) -> Option<PathBuf> {
    support::shared_path(&format!("fixtures/meshes/{name}"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kiln-atlas-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn metrics(mesh: &Path) -> Option<serde_json::Value> {
    let (python, tool) = support::checker("atlas_metrics.py")?;
    let out = Command::new(python)
        .arg(tool)
        .arg(mesh)
        .args(["--padding", "4"])
        .output()
        .expect("run atlas_metrics.py");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    Some(serde_json::from_slice(&out.stdout).unwrap())
}

/// The glTF JSON chunk of a glb.
fn glb_json(path: &Path) -> serde_json::Value {
    let bytes = std::fs::read(path).unwrap();
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&bytes[20..20 + len]).unwrap()
}

#[test]
fn atlas_writes_glb_report_and_preview() {
    let Some(src) = fixture("suzanne.obj") else { return };
    let (out, report, preview) = (tmp("suzanne.glb"), tmp("suzanne.json"), tmp("suzanne.png"));
    let run = kiln()
        .arg("atlas")
        .arg(&src)
        .arg("-o")
        .arg(&out)
        .arg("--report")
        .arg(&report)
        .arg("--preview")
        .arg(&preview)
        .args(["--resolution", "512"])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(String::from_utf8_lossy(&run.stdout).contains("charts"), "one-line summary");
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert_eq!(r["overlapping_triangle_pairs"], 0);
    assert_eq!(r["mirrored_charts"], 0);
    assert_eq!(r["resolution"], 512);
    assert!(r["utilization"].as_f64().unwrap() > 0.5, "{r}");
    assert!(std::fs::read(&preview).unwrap().starts_with(b"\x89PNG"));
    let gltf = glb_json(&out);
    assert!(gltf["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_0"].is_number());
    if let Some(m) = metrics(&out) {
        assert_eq!(m["overlap"]["triangle_pairs_same_chart"], 0);
        assert_eq!(m["overlap"]["triangle_pairs_cross_chart"], 0);
        assert_eq!(m["triangles"], 968);
    }
}

#[test]
fn uv_set_1_keeps_texcoord_0() {
    let Some(src) = fixture("spot.obj") else { return };
    let out = tmp("spot-lightmap.glb");
    let run = kiln()
        .arg("atlas")
        .arg(&src)
        .arg("-o")
        .arg(&out)
        .args(["--uv-set", "1", "--block-align"])
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let gltf = glb_json(&out);
    let attrs = &gltf["meshes"][0]["primitives"][0]["attributes"];
    assert!(attrs["TEXCOORD_0"].is_number() && attrs["TEXCOORD_1"].is_number(), "{attrs}");
}

#[test]
fn repack_keeps_the_input_islands() {
    let Some(src) = fixture("spot.obj") else { return };
    let (out, report) = (tmp("spot-repack.obj"), tmp("spot-repack.json"));
    let run = kiln()
        .arg("atlas")
        .arg(&src)
        .arg("-o")
        .arg(&out)
        .arg("--repack")
        .arg("--report")
        .arg(&report)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    // spot's own layout has 13 islands, one of them mirrored and 5 overlapping pairs inside islands:
    // a repack keeps all of that and only moves the islands apart.
    assert_eq!(r["charts"], 13, "{r}");
    assert_eq!(r["chart_kinds"]["input"], 13);
    assert_eq!(r["mirrored_charts"], 1);
    if let Some(m) = metrics(&out) {
        assert_eq!(m["charts"], 13);
        assert_eq!(m["overlap"]["triangle_pairs_cross_chart"], 0);
        assert_eq!(m["out_of_bounds"]["triangles"], 0);
        assert_eq!(m["padding"]["pass"], true);
        assert_eq!(m["overlap"]["triangle_pairs_same_chart"], r["overlapping_triangle_pairs"]);
    }
}

#[test]
fn bad_inputs_exit_2_without_output() {
    let out = tmp("never.glb");
    let missing = kiln().arg("atlas").arg("/nonexistent/mesh.obj").arg("-o").arg(&out).output().unwrap();
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).starts_with("kiln: /nonexistent/mesh.obj"));
    let garbage = tmp("garbage.obj");
    std::fs::write(&garbage, "v 0 0 0\nf 1 2 3\n").unwrap();
    let bad = kiln().arg("atlas").arg(&garbage).arg("-o").arg(&out).output().unwrap();
    assert_eq!(bad.status.code(), Some(2), "{}", String::from_utf8_lossy(&bad.stderr));
    assert!(String::from_utf8_lossy(&bad.stderr).starts_with("kiln: "));
    let Some(src) = fixture("suzanne.obj") else { return };
    let wrong_ext = kiln().arg("atlas").arg(&src).arg("-o").arg(tmp("out.txt")).output().unwrap();
    assert_eq!(wrong_ext.status.code(), Some(2));
    let obj_uv1 =
        kiln().arg("atlas").arg(&src).arg("-o").arg(tmp("x.obj")).args(["--uv-set", "1"]).output().unwrap();
    assert_eq!(obj_uv1.status.code(), Some(2));
    let no_uvs = kiln().arg("atlas").arg(&src).arg("-o").arg(&out).arg("--repack").output().unwrap();
    assert_eq!(no_uvs.status.code(), Some(2));
    let too_small =
        kiln().arg("atlas").arg(&src).arg("-o").arg(&out).args(["--resolution", "8"]).output().unwrap();
    assert_eq!(too_small.status.code(), Some(2));
    assert!(!out.exists(), "no partial output");
    assert!(!tmp("x.obj").exists() && !tmp("out.txt").exists());
}
