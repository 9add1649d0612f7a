//! kiln's TANGENT on the glbs it bakes against Blender's `calc_tangents` on the same glbs
//! (`fixtures/tangents/blender.json`, made by `refgen/blender/tangents.sh`; no Blender needed
//! here): the example crate (kiln's atlas) and generated meshes with hard edges, UV seams and
//! mirrored UVs (`support/tangent_cases.rs`). An engine that recomputes MikkTSpace decodes the
//! normal map in the basis it was baked in only when these agree.

mod support;
use support::*;

/// Largest angle allowed between kiln's and Blender's tangent at any triangle corner.
const MAX_DEGREES: f32 = 0.05;

#[test]
fn baked_tangents_equal_blenders() {
    let reference: serde_json::Value =
        serde_json::from_slice(&std::fs::read(fixtures().join("tangents/blender.json")).unwrap()).unwrap();
    let dir = scratch("tangents-blender");
    let mut baked = vec![("crate".to_string(), fixtures().join("crate/crate.bake.toml"))];
    for config in tangent_cases::write_cases(&dir.join("cases")).unwrap() {
        let name = config.file_name().unwrap().to_str().unwrap().trim_end_matches(".bake.toml").to_string();
        baked.push((name, config));
    }
    let meshes = reference["meshes"].as_object().unwrap();
    assert_eq!(
        meshes.len(),
        baked.len(),
        "regenerate fixtures/tangents/blender.json (refgen/blender/tangents.sh)"
    );
    for (name, config) in baked {
        let o = run_in(&dir, &["bake", config.to_str().unwrap(), "--out", "out", "--quiet"]);
        assert_eq!(o.status.code(), Some(0), "{name}: {}", text(&o));
        let mesh = kiln_bake::io::mesh::read_mesh(&dir.join(format!("out/{name}/{name}.glb"))).unwrap();
        let r = &meshes[&name];
        let stale = format!(
            "{name}: the baked mesh is not the one the reference was made from; \
             regenerate it with refgen/blender/tangents.sh"
        );
        let values = |v: &serde_json::Value| -> Vec<f32> {
            v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as f32).collect()
        };
        assert_eq!(r["vertices"].as_u64().unwrap() as usize, mesh.positions.len(), "{stale}");
        let uvs = mesh.uvs.as_ref().unwrap();
        for (i, (p, uv)) in
            r["positions"].as_array().unwrap().iter().zip(r["uvs"].as_array().unwrap()).enumerate()
        {
            let (p, uv) = (values(p), values(uv));
            assert!((mesh.positions[i] - glam::Vec3::from_slice(&p)).abs().max_element() < 2e-6, "{stale}");
            assert!((uvs[i] - glam::Vec2::from_slice(&uv)).abs().max_element() < 2e-6, "{stale}");
        }
        // Blender keeps vertex indices: two vertices with equal attributes are two smooth fans
        // there, and its tangents differ from MikkTSpace's welded ones (by 8° on the crate).
        let tangents = mesh.tangents.as_ref().expect("the baked glb has TANGENT");
        let normals = mesh.normals.as_ref().unwrap();
        let mut seen = std::collections::HashSet::new();
        for i in 0..mesh.positions.len() {
            let key = [
                mesh.positions[i].extend(0.0).to_array(),
                normals[i].extend(0.0).to_array(),
                uvs[i].extend(0.0).extend(0.0).to_array(),
                tangents[i].to_array(),
            ]
            .map(|v| v.map(f32::to_bits));
            assert!(seen.insert(key), "{name}: vertex {i} duplicates another vertex's attributes");
        }
        let (mut worst, mut sum, mut corners) = (0f32, 0f64, 0usize);
        for (t, (tri, blender)) in mesh.indices.iter().zip(r["tangents"].as_array().unwrap()).enumerate() {
            let expected: Vec<u32> =
                r["triangles"][t].as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as u32).collect();
            assert_eq!(tri.as_slice(), expected.as_slice(), "{stale}");
            let Some(blender) = blender.as_array() else { continue };
            for (k, corner) in blender.iter().enumerate() {
                let b = values(corner);
                let ours = tangents[tri[k] as usize];
                let angle = angle_degrees(ours.truncate(), glam::Vec3::from_slice(&b[..3]));
                assert_eq!(
                    ours.w, b[3],
                    "{name}: triangle {t} corner {k}: bitangent sign differs from Blender's"
                );
                worst = worst.max(angle);
                sum += angle as f64;
                corners += 1;
            }
        }
        println!("{name}: {corners} corners, mean {:.4} deg, max {worst:.4} deg", sum / corners as f64);
        assert!(
            corners > 0 && worst <= MAX_DEGREES,
            "{name}: a tangent differs from Blender's by {worst} deg"
        );
    }
}

/// The angle between `a` and `b` in degrees, accurate for tiny angles (atan2 of the cross and dot
/// products in f64, where f32 `acos` resolves no better than 0.03°).
fn angle_degrees(a: glam::Vec3, b: glam::Vec3) -> f32 {
    let (a, b) = (a.as_dvec3(), b.as_dvec3());
    a.cross(b).length().atan2(a.dot(b)).to_degrees() as f32
}
