//! `kiln info` on real meshes and images, and the bad-input contract: exit 2 and one line
//! `kiln: <file>: <problem>`, never a panic.

mod support;

use std::path::{Path, PathBuf};
use support::kiln;

fn shared() -> Option<PathBuf> {
    support::shared_path("")
}

fn tmp_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kiln-info-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn info_json(path: &Path) -> serde_json::Value {
    let out = kiln().arg("info").arg(path).arg("--json").output().unwrap();
    assert!(out.status.success(), "{}: {}", path.display(), String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn info_reports_the_bunny() {
    let Some(shared) = shared() else { return };
    let v = info_json(&shared.join("fixtures/meshes/stanford-bunny.obj"));
    assert_eq!(v["triangles"], 69451);
    let min = v["bounding_box"]["min"].as_array().unwrap();
    let max = v["bounding_box"]["max"].as_array().unwrap();
    // The Stanford bunny spans about 0.156 x 0.154 x 0.121 units.
    let ext: Vec<f64> = (0..3).map(|k| max[k].as_f64().unwrap() - min[k].as_f64().unwrap()).collect();
    assert!(
        (ext[0] - 0.156).abs() < 0.01 && (ext[1] - 0.154).abs() < 0.01 && (ext[2] - 0.121).abs() < 0.01,
        "{ext:?}"
    );
    assert_eq!(v["non_manifold_edges"], 0);
    assert!(v["boundary_edges"].as_u64().unwrap() > 0, "the bunny has holes in its base");
}

#[test]
fn info_on_every_fixture_mesh_and_image() {
    let Some(shared) = shared() else { return };
    for dir in ["fixtures/meshes", "fixtures/images"] {
        for e in std::fs::read_dir(shared.join(dir)).unwrap() {
            let p = e.unwrap().path();
            let v = info_json(&p);
            if dir.ends_with("meshes") {
                assert_eq!(v["kind"], "mesh");
                assert!(v["triangles"].as_u64().unwrap() > 0);
                assert!(v["attributes"]["normals"] == true);
            } else {
                assert_eq!(v["kind"], "image");
                assert!(v["width"].as_u64().unwrap() > 0);
            }
        }
    }
    let spot = info_json(&shared.join("fixtures/meshes/spot.obj"));
    assert_eq!(spot["attributes"]["uvs"], true, "spot has its own UVs");
    let b = &spot["uv_bounds"];
    // spot's own UVs reach slightly past the unit square (u down to -0.052).
    assert!((b["min"][0].as_f64().unwrap() + 0.0522).abs() < 1e-3, "{b}");
    assert!((b["max"][1].as_f64().unwrap() - 0.8888).abs() < 1e-3, "{b}");
}

/// A valid one-triangle glb; `index_count` lets a test make its index accessor lie.
fn glb(index_count: u64) -> Vec<u8> {
    let mut bin: Vec<u8> =
        [0f32, 0., 0., 1., 0., 0., 0., 1., 0.].iter().flat_map(|x| x.to_le_bytes()).collect();
    bin.extend([0u32, 1, 2].iter().flat_map(|x| x.to_le_bytes()));
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": bin.len()}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 12}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
            {"bufferView": 1, "componentType": 5125, "count": index_count, "type": "SCALAR"}
        ],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0
    });
    let mut json = serde_json::to_vec(&doc).unwrap();
    while !json.len().is_multiple_of(4) {
        json.push(b' ');
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = b"glTF".to_vec();
    for v in [2u32, total as u32, json.len() as u32, 0x4E4F_534A] {
        out.extend(v.to_le_bytes());
    }
    out.extend(&json);
    out.extend((bin.len() as u32).to_le_bytes());
    out.extend(0x004E_4942u32.to_le_bytes());
    out.extend(&bin);
    out
}

#[test]
fn valid_generated_glb_loads() {
    let p = tmp_dir().join("ok.glb");
    std::fs::write(&p, glb(3)).unwrap();
    assert_eq!(info_json(&p)["triangles"], 1);
}

#[test]
fn bad_inputs_exit_2_with_one_line_naming_the_file() {
    let dir = tmp_dir();
    let good = glb(3);
    let mut corrupt_json = good.clone();
    corrupt_json[20..30].copy_from_slice(b"{{{{{{{{{{");
    let mut wrong_magic = good.clone();
    wrong_magic[0..4].copy_from_slice(b"glTX");
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated.glb", good[..good.len() - 10].to_vec(), "truncated"),
        ("corrupt.glb", corrupt_json, "invalid glTF JSON"),
        ("wrong_magic.glb", wrong_magic, "wrong magic"),
        ("huge_count.glb", glb(1_000_000_000), "do not fit"),
        ("not_a_mesh.obj", vec![0, 1, 2, 255, 254, 10, 7, 7], "not an OBJ"),
        ("notes.txt", b"hello\n".to_vec(), "not a mesh"),
        ("index_out_of_range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n".to_vec(), "is out of range"),
        ("nan.obj", b"v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec(), "non-finite"),
        ("inf.obj", b"v inf 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".to_vec(), "non-finite"),
        ("zero_triangles.obj", b"v 0 0 0\nv 1 0 0\n".to_vec(), "no triangles"),
        ("empty.glb", Vec::new(), ""),
    ];
    for (name, bytes, needle) in cases {
        let p = dir.join(name);
        std::fs::write(&p, &bytes).unwrap();
        let out = kiln().arg("info").arg(&p).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{name}: one line, got {stderr}");
        assert!(stderr.starts_with(&format!("kiln: {}: ", p.display())), "{name}: {stderr}");
        assert!(stderr.contains(needle), "{name}: expected '{needle}' in {stderr}");
    }
    let missing = dir.join("does_not_exist.obj");
    let out = kiln().arg("info").arg(&missing).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).starts_with(&format!("kiln: {}:", missing.display())));
}

#[test]
fn usage_errors_exit_2() {
    let out = kiln().arg("info").output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = kiln().arg("no-such-subcommand").output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}
