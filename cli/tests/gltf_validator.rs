//! Every glb kiln writes passes the Khronos glTF Validator (npm `gltf-validator`) with 0 errors
//! and 0 warnings, and a baked asset's material uses every attribute written (no `UNUSED_*`);
//! every KTX2 `kiln bake` writes reads in `ktx-parse`. Needs node and `npm ci` (`.ci/run`).

mod support;
use serde_json::Value;
use std::path::{Path, PathBuf};
use support::*;

/// The validator's report of each file, one JSON object per file.
fn validate(files: &[PathBuf]) -> Option<Vec<Value>> {
    let (node, script) = node_checker("validate_gltf.mjs", "gltf-validator")?;
    let o = std::process::Command::new(node).arg(script).args(files).output().expect("node runs");
    assert!(o.status.success(), "{}", text(&o));
    Some(String::from_utf8_lossy(&o.stdout).lines().map(|l| serde_json::from_str(l).unwrap()).collect())
}

/// The glb's JSON chunk.
fn glb_json(path: &Path) -> Value {
    let bytes = std::fs::read(path).unwrap();
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&bytes[20..20 + len]).unwrap()
}

/// Asserts 0 errors and 0 warnings; `allowed` says which other messages may appear.
fn assert_clean(report: &Value, allowed: impl Fn(&Value) -> bool) {
    assert_eq!(report["errors"], 0, "{report:#}");
    for m in report["messages"].as_array().unwrap() {
        let severity = m["severity"].as_str().unwrap();
        let code = m["code"].as_str().unwrap();
        assert!(
            allowed(m) || (severity == "info" && !code.starts_with("UNUSED_")),
            "{}: {m}",
            report["file"]
        );
    }
}

fn bake(dir: &Path, config: &Path) {
    let o = run_in(dir, &["bake", config.to_str().unwrap(), "--out", "out", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

#[test]
fn the_baked_crate_has_a_complete_material_and_validates_clean() {
    let dir = scratch("gltf-validator-crate");
    bake(&dir, &fixtures().join("crate/crate.bake.toml"));
    let glb = dir.join("out/crate/crate.glb");
    let Some(reports) = validate(std::slice::from_ref(&glb)) else { return };
    assert_clean(&reports[0], |_| false);
    let doc = glb_json(&glb);
    let m = &doc["materials"][0];
    let image = |slot: &Value| {
        doc["images"]
            [doc["textures"][slot["index"].as_u64().unwrap() as usize]["source"].as_u64().unwrap() as usize]
            ["uri"]
            .clone()
    };
    assert_eq!(image(&m["normalTexture"]), "crate_normal.png");
    assert_eq!(image(&m["occlusionTexture"]), "crate_ao.png");
    assert_eq!(image(&m["pbrMetallicRoughness"]["baseColorTexture"]), "crate_wood_albedo.png");
    assert_eq!(m["pbrMetallicRoughness"]["metallicFactor"], 0.0, "no metallic texture: a dielectric");
    for uri in doc["images"].as_array().unwrap() {
        assert!(dir.join("out/crate").join(uri["uri"].as_str().unwrap()).is_file(), "{uri}");
    }
    // Every KTX2 of the bake reads in ktx-parse with the report's level count.
    let Some((node, script)) = node_checker("parse_ktx2.mjs", "ktx-parse") else { return };
    let report: Value =
        serde_json::from_slice(&std::fs::read(dir.join("out/crate/report.json")).unwrap()).unwrap();
    let mut expected = std::collections::BTreeMap::new();
    for t in report["maps"].as_array().unwrap().iter().chain(report["textures"].as_array().unwrap()) {
        let out = &t["texture"];
        expected.insert(out["file"].as_str().unwrap().to_string(), out["levels"].as_u64().unwrap());
    }
    let files: Vec<PathBuf> = expected.keys().map(|f| dir.join("out/crate").join(f)).collect();
    assert_eq!(files.len(), 4);
    let o = std::process::Command::new(node).arg(script).args(&files).output().expect("node runs");
    assert!(o.status.success(), "{}", text(&o));
    for line in String::from_utf8_lossy(&o.stdout).lines() {
        let v: Value = serde_json::from_str(line).unwrap();
        let name = Path::new(v["file"].as_str().unwrap()).file_name().unwrap().to_str().unwrap().to_string();
        assert_eq!(v["levels"].as_u64(), Some(expected[&name]), "{v}");
    }
}

#[test]
fn a_dds_bake_packs_orm_and_references_the_dds_files() {
    let dir = scratch("gltf-validator-dds");
    for f in ["crate_low.obj", "crate_high.glb", "wood_albedo.png"] {
        std::fs::copy(fixtures().join("crate").join(f), dir.join(f)).unwrap();
    }
    let config = write(
        &dir,
        "box.bake.toml",
        "schema = 1\n[inputs]\nlow = \"crate_low.obj\"\nhigh = \"crate_high.glb\"\n[atlas]\nresolution = 64\n\
         [maps.ao]\nsamples = 4\n[maps.normal]\n\
         [[textures]]\nfile = \"wood_albedo.png\"\nrole = \"albedo\"\nquality = \"fast\"\n\
         [[textures]]\nname = \"rough\"\nfile = \"wood_albedo.png\"\nrole = \"roughness\"\nquality = \"fast\"\n\
         [[textures]]\nname = \"metal\"\nfile = \"wood_albedo.png\"\nrole = \"metallic\"\nquality = \"fast\"\n\
         [output]\ncontainer = \"dds\"\npng = false\n",
    );
    bake(&dir, &config);
    let glb = dir.join("out/box/box.glb");
    let doc = glb_json(&glb);
    let dds_images: Vec<String> = doc["textures"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|t| t["extensions"]["MSFT_texture_dds"]["source"].as_u64())
        .map(|i| format!("/images/{i}"))
        .collect();
    // albedo, normal and AO have DDS files; the packed ORM is a PNG only.
    assert_eq!(dds_images.len(), 3, "{doc:#}");
    let m = &doc["materials"][0];
    let mr = &doc["textures"]
        [m["pbrMetallicRoughness"]["metallicRoughnessTexture"]["index"].as_u64().unwrap() as usize];
    assert_eq!(doc["images"][mr["source"].as_u64().unwrap() as usize]["uri"], "box_orm.png");
    assert!(dir.join("out/box/box_orm.png").is_file() && dir.join("out/box/box_ao.png").is_file());
    let Some(reports) = validate(&[glb]) else { return };
    // The validator does not know MSFT_texture_dds: it cannot read the DDS images, and sees them
    // used by no core texture. Nothing else may appear.
    assert_clean(&reports[0], |m| {
        let on_dds = dds_images.iter().any(|p| m["pointer"] == p.as_str());
        match m["code"].as_str().unwrap() {
            "IMAGE_UNRECOGNIZED_FORMAT" | "UNUSED_OBJECT" => on_dds,
            "UNSUPPORTED_EXTENSION" => m["message"].as_str().unwrap().contains("MSFT_texture_dds"),
            _ => false,
        }
    });
}

#[test]
fn atlas_and_per_vertex_ao_glbs_validate_clean() {
    let dir = scratch("gltf-validator-tools");
    let low = fixtures().join("crate/crate_low.obj");
    let o =
        run_in(&dir, &["atlas", low.to_str().unwrap(), "-o", "atlas.glb", "--resolution", "128", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let o = run_in(&dir, &["ao", "atlas.glb", "-o", "ao.glb", "--per-vertex", "--samples", "8", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let Some(reports) = validate(&[dir.join("atlas.glb"), dir.join("ao.glb")]) else { return };
    for r in &reports {
        // No material: the UVs (and the AO colours) are data for the next tool, so the
        // validator's "may be unused" note on them is expected; errors and warnings are not.
        assert_clean(r, |m| m["severity"] == "info" && m["code"] == "UNUSED_OBJECT");
    }
}
