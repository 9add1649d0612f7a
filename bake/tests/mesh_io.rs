//! Mesh IO: round trips, the glTF feature matrix (data URIs, external buffers, index types,
//! strips/fans, quantized attributes, sparse accessors, node transforms) and the shared references.

mod support;

use glam::{Vec2, Vec3, Vec4};
use kiln_bake::io::mesh::{load_mesh, load_mesh_bytes, write_mesh, MeshExtras};
use kiln_bake::mesh::Mesh;
use std::path::{Path, PathBuf};

fn shared() -> Option<PathBuf> {
    support::shared_path("")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kiln-mesh-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn assert_meshes_equal(a: &Mesh, b: &Mesh) {
    assert_eq!(a.indices, b.indices);
    assert_eq!(a.positions.len(), b.positions.len());
    for (p, q) in a.positions.iter().zip(&b.positions) {
        assert_eq!(p, q, "positions must survive bit-exactly (f32 in, f32 out)");
    }
    match (&a.uvs, &b.uvs) {
        (Some(x), Some(y)) => {
            for (p, q) in x.iter().zip(y) {
                assert!((*p - *q).abs().max_element() <= 1e-6, "uv {p} vs {q}");
            }
        }
        (None, None) => {}
        _ => panic!("uv presence differs"),
    }
    let (na, nb) = (a.normals.as_ref().unwrap(), b.normals.as_ref().unwrap());
    for (p, q) in na.iter().zip(nb) {
        assert!((*p - *q).length() <= 1e-6, "normal {p} vs {q}");
    }
}

#[test]
fn obj_to_glb_to_mesh_round_trip_is_exact() {
    let Some(shared) = shared() else { return };
    for name in ["spot", "suzanne", "teapot"] {
        let src = shared.join(format!("fixtures/meshes/{name}.obj"));
        let a = load_mesh(&src).unwrap().mesh;
        let glb = tmp(&format!("{name}.glb"));
        write_mesh(&glb, &a, &MeshExtras::default()).unwrap();
        let b = load_mesh(&glb).unwrap().mesh;
        assert_meshes_equal(&a, &b);
        assert_eq!(b.ranges.len(), a.ranges.len());
        // And back through OBJ.
        let obj = tmp(&format!("{name}.obj"));
        write_mesh(&obj, &b, &MeshExtras::default()).unwrap();
        let c = load_mesh(&obj).unwrap().mesh;
        // OBJ shares one index for v/vt/vn, and the reader merges identical corners, so compare
        // triangle corners rather than vertex arrays.
        assert_eq!(c.indices.len(), a.indices.len());
        for t in 0..a.triangle_count() {
            assert_eq!(a.triangle(t), c.triangle(t), "{name}: triangle {t}");
        }
    }
}

#[test]
fn glb_writer_keeps_extras_and_names() {
    let mut mesh = quad();
    mesh.tangents = Some(vec![Vec4::new(1.0, 0.0, 0.0, -1.0); 4]);
    mesh.ranges = vec![
        kiln_bake::mesh::NamedRange { name: "bolt_low".into(), start: 0, count: 1 },
        kiln_bake::mesh::NamedRange { name: "nut_low".into(), start: 1, count: 1 },
    ];
    let extras = MeshExtras {
        uv1: Some(vec![Vec2::new(0.25, 0.5); 4]),
        colors: Some(vec![Vec4::new(0.5, 0.5, 0.5, 1.0); 4]),
        material: None,
    };
    let path = tmp("extras.glb");
    write_mesh(&path, &mesh, &extras).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(bytes.len() % 4, 0);
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let doc: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let attrs = &doc["meshes"][0]["primitives"][0]["attributes"];
    for a in ["POSITION", "NORMAL", "TANGENT", "TEXCOORD_0", "TEXCOORD_1", "COLOR_0"] {
        assert!(attrs.get(a).is_some(), "missing {a}");
    }
    let pos = &doc["accessors"][attrs["POSITION"].as_u64().unwrap() as usize];
    assert!(pos["min"].is_array() && pos["max"].is_array());
    let back = load_mesh(&path).unwrap().mesh;
    assert_eq!(back.ranges.iter().map(|r| r.name.as_str()).collect::<Vec<_>>(), ["bolt_low", "nut_low"]);
    assert_eq!(back.tangents.as_ref().unwrap()[0].w, -1.0);
    assert_eq!(back.triangle_count(), 2);
}

fn quad() -> Mesh {
    Mesh {
        positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
        normals: Some(vec![Vec3::Z; 4]),
        uvs: Some(vec![Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0), Vec2::new(1.0, 0.0), Vec2::ZERO]),
        tangents: None,
        indices: vec![[0, 1, 2], [0, 2, 3]],
        ranges: Vec::new(),
    }
}

/// Builds a .gltf JSON document over one buffer given as a data URI.
fn gltf_doc(buffer: &[u8], body: serde_json::Value) -> Vec<u8> {
    use base64::Engine;
    let mut doc = body;
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(buffer)
    );
    doc["asset"] = serde_json::json!({"version": "2.0"});
    doc["buffers"] = serde_json::json!([{"byteLength": buffer.len(), "uri": uri}]);
    serde_json::to_vec(&doc).unwrap()
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

#[test]
fn gltf_strip_fan_u8_u16_indices_and_mirrored_node() {
    // 4 positions, then u8 indices (strip 0 1 2 3), then u16 indices (fan 0 1 2 3).
    let mut buf = f32s(&[0., 0., 0., 1., 0., 0., 0., 1., 0., 1., 1., 0.]);
    buf.extend([0u8, 1, 2, 3]);
    buf.extend([0u16, 1, 3, 2].iter().flat_map(|i| i.to_le_bytes()));
    let doc = gltf_doc(
        &buf,
        serde_json::json!({
            "scene": 0,
            "scenes": [{"nodes": [0, 1]}],
            "nodes": [
                {"name": "strip", "mesh": 0},
                {"name": "fan_mirrored", "mesh": 1, "scale": [-1.0, 1.0, 1.0], "translation": [5.0, 0.0, 0.0]}
            ],
            "meshes": [
                {"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 5}]},
                {"primitives": [{"attributes": {"POSITION": 0}, "indices": 2, "mode": 6},
                                {"attributes": {"POSITION": 0}, "mode": 1}]}
            ],
            "bufferViews": [
                {"buffer": 0, "byteOffset": 0, "byteLength": 48},
                {"buffer": 0, "byteOffset": 48, "byteLength": 4},
                {"buffer": 0, "byteOffset": 52, "byteLength": 8}
            ],
            "accessors": [
                {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
                {"bufferView": 1, "componentType": 5121, "count": 4, "type": "SCALAR"},
                {"bufferView": 2, "componentType": 5123, "count": 4, "type": "SCALAR"}
            ]
        }),
    );
    let loaded = load_mesh_bytes(Path::new("strip.gltf"), &doc).unwrap();
    let m = &loaded.mesh;
    assert_eq!(m.triangle_count(), 4);
    assert_eq!(loaded.warnings.len(), 1, "the LINES primitive is skipped with a warning");
    assert_eq!(m.ranges.len(), 2);
    // Every triangle faces +Z: strips alternate winding, and the mirrored node's winding is
    // reversed so its faces still point the way its normals do.
    for t in 0..m.triangle_count() {
        let n = m.face_normal_scaled(t);
        assert!(n.z > 0.0, "triangle {t} faces {n}");
    }
    assert_eq!(m.positions[4], Vec3::new(5.0, 0.0, 0.0));
    assert_eq!(m.positions[5], Vec3::new(4.0, 0.0, 0.0));
}

#[test]
fn gltf_quantized_normalized_and_sparse_accessors() {
    // Positions as normalized i16 (KHR_mesh_quantization), UVs as normalized u8, a sparse
    // override moving vertex 2, and no indices (non-indexed triangle).
    let mut buf = Vec::new();
    for p in [[0i16, 0, 0, 0], [32767, 0, 0, 0], [0, 32767, 0, 0]] {
        buf.extend(p.iter().flat_map(|x| x.to_le_bytes())); // 8-byte stride (4-byte aligned)
    }
    buf.extend([0u8, 0, 0, 0, 255, 0, 0, 0, 0, 255, 0, 0]); // uv, stride 4: 2 bytes padding each
    buf.extend(2u16.to_le_bytes()); // sparse index
    buf.extend([0u8, 0]);
    buf.extend([0i16, 16384, 0].iter().flat_map(|x| x.to_le_bytes())); // sparse value
    let doc = gltf_doc(
        &buf,
        serde_json::json!({
            "extensionsUsed": ["KHR_mesh_quantization"],
            "extensionsRequired": ["KHR_mesh_quantization"],
            "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}}]}],
            "bufferViews": [
                {"buffer": 0, "byteOffset": 0, "byteLength": 24, "byteStride": 8},
                {"buffer": 0, "byteOffset": 24, "byteLength": 12, "byteStride": 4},
                {"buffer": 0, "byteOffset": 36, "byteLength": 2},
                {"buffer": 0, "byteOffset": 40, "byteLength": 6}
            ],
            "accessors": [
                {"bufferView": 0, "componentType": 5122, "normalized": true, "count": 3, "type": "VEC3",
                 "min": [0,0,0], "max": [1,1,0],
                 "sparse": {"count": 1, "indices": {"bufferView": 2, "componentType": 5123},
                            "values": {"bufferView": 3}}},
                {"bufferView": 1, "componentType": 5121, "normalized": true, "count": 3, "type": "VEC2"}
            ]
        }),
    );
    let m = load_mesh_bytes(Path::new("q.gltf"), &doc).unwrap().mesh;
    assert_eq!(m.triangle_count(), 1);
    assert_eq!(m.positions[1], Vec3::X);
    assert!(
        (m.positions[2] - Vec3::new(0.0, 16384.0 / 32767.0, 0.0)).length() < 1e-6,
        "sparse value applied"
    );
    assert_eq!(m.uvs.as_ref().unwrap()[1], Vec2::X);
    assert!(m.normals.is_some(), "smooth normals are computed when absent");
}

#[test]
fn gltf_external_buffer_is_resolved_next_to_the_file() {
    let dir = tmp("ext");
    std::fs::create_dir_all(&dir).unwrap();
    let buf = f32s(&[0., 0., 0., 1., 0., 0., 0., 1., 0.]);
    std::fs::write(dir.join("tri data.bin"), &buf).unwrap();
    let doc = serde_json::json!({
        "asset": {"version": "2.0"},
        "buffers": [{"byteLength": 36, "uri": "tri%20data.bin"}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}]
    });
    let path = dir.join("tri.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let m = load_mesh(&path).unwrap().mesh;
    assert_eq!(m.triangle_count(), 1);
    std::fs::remove_file(dir.join("tri data.bin")).unwrap();
    let err = load_mesh(&path).unwrap_err().to_string();
    assert!(err.contains("tri.gltf") && err.contains("external buffer"), "{err}");
}

#[test]
fn obj_concave_polygon_is_ear_clipped() {
    // An L-shaped hexagon: a fan from vertex 0 would fold over the notch.
    let obj = b"v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nf 1 2 3 4 5 6\n";
    let m = load_mesh_bytes(Path::new("l.obj"), obj).unwrap().mesh;
    assert_eq!(m.triangle_count(), 4);
    let area: f32 = (0..4).map(|t| m.face_normal_scaled(t).z * 0.5).sum();
    assert!((area - 3.0).abs() < 1e-5, "triangles tile the polygon exactly (area {area})");
    assert!((0..4).all(|t| m.face_normal_scaled(t).z > 0.0), "no folded triangle");
}

#[test]
fn obj_negative_indices_and_v_flip() {
    let obj = b"o tri\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf -3/-3 -2/-2 -1/-1\n";
    let m = load_mesh_bytes(Path::new("n.obj"), obj).unwrap().mesh;
    assert_eq!(m.triangle_count(), 1);
    let uvs = m.uvs.unwrap();
    assert_eq!(uvs[0], Vec2::new(0.0, 1.0), "OBJ v-up becomes glTF v-down");
    assert_eq!(uvs[2], Vec2::new(0.0, 0.0));
    assert_eq!(m.ranges[0].name, "tri");
}

/// Counts in a glb computed independently of kiln's loader: sum over scene nodes (with their
/// children) of POSITION counts and triangle-list index counts / 3.
fn independent_counts(bytes: &[u8]) -> (usize, usize) {
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let doc: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let scene = doc["scene"].as_u64().unwrap_or(0) as usize;
    let mut stack: Vec<usize> = doc["scenes"][scene]["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    let (mut verts, mut tris) = (0, 0);
    while let Some(n) = stack.pop() {
        let node = &doc["nodes"][n];
        if let Some(m) = node["mesh"].as_u64() {
            for prim in doc["meshes"][m as usize]["primitives"].as_array().unwrap() {
                let mode = prim["mode"].as_u64().unwrap_or(4);
                let count = |a: &serde_json::Value| {
                    doc["accessors"][a.as_u64().unwrap() as usize]["count"].as_u64().unwrap() as usize
                };
                let v = count(&prim["attributes"]["POSITION"]);
                let corners = if prim["indices"].is_null() { v } else { count(&prim["indices"]) };
                if mode == 4 {
                    verts += v;
                    tris += corners / 3;
                }
            }
        }
        for c in node["children"].as_array().into_iter().flatten() {
            stack.push(c.as_u64().unwrap() as usize);
        }
    }
    (verts, tris)
}

#[test]
fn every_reference_glb_loads_with_the_right_counts() {
    let Some(shared) = shared() else { return };
    let mut files = Vec::new();
    let mut stack = vec![shared.join("reference")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "glb") {
                files.push(p);
            }
        }
    }
    files.sort();
    assert!(files.len() >= 30, "expected the reference glbs, found {}", files.len());
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        let m = load_mesh_bytes(f, &bytes).unwrap_or_else(|e| panic!("{e}")).mesh;
        let (v, t) = independent_counts(&bytes);
        assert_eq!((m.vertex_count(), m.triangle_count()), (v, t), "{}", f.display());
    }
}
