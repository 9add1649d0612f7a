//! Degenerate geometry through the pipeline: a zero-area triangle soup, a non-manifold fan,
//! duplicate faces and inconsistent winding. Each goes through `kiln info`, `kiln atlas`,
//! `kiln ao`, `kiln normal` (as the low mesh and as the high mesh) and `kiln bake` (as both low
//! and high of one asset, with AO, normal and height maps). Every command exits 0: none of these
//! meshes is invalid input (all indices and values are in range), so kiln bakes what it can and
//! says what it skipped: the zero-area soup gets no texels (every triangle skipped, the maps keep
//! their background value), the others bake with their problem edges counted. No output holds a
//! NaN: UVs are finite and inside [0, 1]², every EXR/PNG texel and every decoded KTX2 level-0
//! texel is finite, and no report field is `null` (serde's NaN) where the clean cube's is not.

mod support;
use std::path::Path;
use support::*;

/// An OBJ with the given vertices and 1-based faces.
fn obj(vertices: &[[f32; 3]], faces: &[[u32; 3]]) -> String {
    let mut s = String::new();
    for v in vertices {
        s += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    for f in faces {
        s += &format!("f {} {} {}\n", f[0], f[1], f[2]);
    }
    s
}

/// The unit cube's corners (x, y in the order 00, 10, 11, 01; z = 0 then 1).
#[rustfmt::skip]
const CUBE_V: [[f32; 3]; 8] =
    [[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.], [0., 0., 1.], [1., 0., 1.], [1., 1., 1.], [0., 1., 1.]];
/// Outward-facing (counter-clockwise) cube triangles, 1-based: bottom, top, then the four sides.
#[rustfmt::skip]
const CUBE_F: [[u32; 3]; 12] = [
    [1, 3, 2], [1, 4, 3], [5, 6, 7], [5, 7, 8],
    [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 4, 8], [3, 8, 7], [4, 1, 5], [4, 5, 8],
];

/// The four meshes, with the report key that must count what was repaired in each.
fn meshes() -> Vec<(&'static str, String, &'static str)> {
    // Zero area: collinear and repeated-vertex triangles only.
    let line: Vec<[f32; 3]> = (0..6).map(|i| [i as f32, 2.0 * i as f32, 0.5]).collect();
    let zero = obj(&line, &[[1, 2, 3], [2, 3, 4], [4, 5, 6], [1, 1, 2], [6, 6, 6]]);
    // Four triangles on one edge.
    let fan_v = [[0., 0., 0.], [1., 0., 0.], [0.5, 1., 0.], [0.5, -1., 0.], [0.5, 0., 1.], [0.5, 0., -1.]];
    let fan = obj(&fan_v, &[[1, 2, 3], [2, 1, 4], [1, 2, 5], [2, 1, 6]]);
    // Every face twice.
    let dup_f: Vec<[u32; 3]> = CUBE_F.iter().flat_map(|f| [*f, *f]).collect();
    let dup = obj(&CUBE_V, &dup_f);
    // Every other face flipped.
    let flip_f: Vec<[u32; 3]> =
        CUBE_F.iter().enumerate().map(|(i, f)| if i % 3 == 0 { [f[0], f[2], f[1]] } else { *f }).collect();
    let flip = obj(&CUBE_V, &flip_f);
    vec![
        ("zero_area_soup", zero, "degenerate_faces"),
        ("non_manifold_fan", fan, "non_manifold_edges"),
        ("duplicate_faces", dup, "non_manifold_edges"),
        ("inconsistent_winding", flip, "inconsistent_winding_edges"),
    ]
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn assert_uvs_sane(glb: &Path, triangles: usize) {
    let mesh = kiln_bake::io::mesh::read_mesh(glb).unwrap();
    assert_eq!(mesh.indices.len(), triangles, "{}: triangles lost", glb.display());
    let uvs = mesh.uvs.as_ref().expect("atlas output has UVs");
    for uv in uvs {
        assert!(uv.is_finite() && uv.x >= 0.0 && uv.x <= 1.0 && uv.y >= 0.0 && uv.y <= 1.0, "{uv:?}");
    }
    assert!(mesh.positions.iter().all(|p| p.is_finite()));
    assert!(mesh.normals.iter().flatten().all(|n| n.is_finite()), "{}: NaN normal", glb.display());
}

#[test]
fn degenerate_meshes_go_through_info_and_atlas_with_repairs_reported() {
    let dir = scratch("degenerate");
    for (name, text, repaired) in meshes() {
        let input = write(&dir, &format!("{name}.obj"), &text);
        let triangles = text.lines().filter(|l| l.starts_with("f ")).count();
        let info = run_in(&dir, &["info", input.to_str().unwrap(), "--json"]);
        assert!(info.status.success(), "{name}: {}", text_of(&info));
        let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
        assert_eq!(info["triangles"], triangles, "{name}");
        if name == "zero_area_soup" {
            assert_eq!(info["degenerate_triangles"], triangles, "{name}: info counts every degenerate face");
        }
        if repaired == "non_manifold_edges" {
            assert!(info["non_manifold_edges"].as_u64().unwrap() > 0, "{name}: {info}");
        }

        let glb = dir.join(format!("{name}.glb"));
        let report = dir.join(format!("{name}.atlas.json"));
        let (input, glb_arg, report_arg) =
            (input.to_str().unwrap(), glb.to_str().unwrap(), report.to_str().unwrap());
        let out =
            run_in(&dir, &["atlas", input, "-o", glb_arg, "--resolution", "256", "--report", report_arg]);
        assert!(out.status.success(), "{name}: {}", text_of(&out));
        assert_uvs_sane(&glb, triangles);
        let r = json(&report);
        let count =
            r["repairs"][repaired].as_u64().unwrap_or_else(|| panic!("{name}: no repairs.{repaired} in {r}"));
        assert!(count > 0, "{name}: the report must say what was repaired: {r}");
        assert_eq!(r["overlapping_triangle_pairs"], 0, "{name}: {r}");
    }
}

/// The clean cube: the reference for which report fields may be `null`.
fn cube() -> String {
    obj(&CUBE_V, &CUBE_F)
}

/// Dotted paths of every `null` in a JSON value (array indices left out).
fn null_paths(v: &serde_json::Value, at: &str, out: &mut std::collections::BTreeSet<String>) {
    match v {
        serde_json::Value::Null => {
            out.insert(at.to_string());
        }
        serde_json::Value::Object(m) => m.iter().for_each(|(k, v)| null_paths(v, &format!("{at}.{k}"), out)),
        serde_json::Value::Array(a) => a.iter().for_each(|v| null_paths(v, &format!("{at}[]"), out)),
        _ => {}
    }
}

/// Asserts that `report` has no `null` the clean run's `clean` report lacks.
fn assert_no_new_nulls(what: &str, report: &serde_json::Value, clean: &serde_json::Value) {
    let (mut a, mut b) = (Default::default(), Default::default());
    null_paths(report, "", &mut a);
    null_paths(clean, "", &mut b);
    // An exact encode (the zero-area soup's constant AO map) has an infinite PSNR, which serde
    // writes as null too: not a NaN.
    let new: Vec<&String> = a.difference(&b).filter(|p| !p.ends_with(".psnr_db")).collect();
    assert!(new.is_empty(), "{what}: null (NaN?) fields {new:?} in {report}");
}

/// [`assert_no_new_nulls`], and the report's `section` counts the defect `key` at least once.
fn assert_report_counts(
    what: &str,
    report: &serde_json::Value,
    clean: &serde_json::Value,
    section: &str,
    key: &str,
) {
    assert_no_new_nulls(what, report, clean);
    let count = report[section][key].as_u64().unwrap();
    assert!(count > 0, "{what} must count {key} in {section}: {report}");
}

/// Every texel of an image file is finite.
fn assert_finite_image(path: &Path) {
    let (img, _) = kiln_bake::io::image::read_image(path, kiln_bake::ColorSpace::Linear)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let bad = img.data.iter().filter(|v| !v.is_finite()).count();
    assert_eq!(bad, 0, "{}: {bad} non-finite values", path.display());
}

fn ok(dir: &Path, what: &str, args: &[&str]) {
    let out = run_in(dir, args);
    assert!(out.status.success(), "{what}: exit {:?}: {}", out.status.code(), text_of(&out));
}

/// The `repaired` key of [`meshes`] as named in the geometry reports of ao/normal/bake.
fn geometry_key(repaired: &str) -> &str {
    if repaired == "degenerate_faces" {
        "degenerate_triangles"
    } else {
        repaired
    }
}

#[test]
fn degenerate_meshes_bake_through_ao_normal_and_bake_without_nan() {
    let dir = scratch("degenerate-bake");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    // The clean cube, with an atlas: the good partner of each degenerate mesh, and the reference
    // reports.
    let cube_obj = write(&dir, "cube.obj", &cube());
    let cube_glb = dir.join("cube.glb");
    ok(&dir, "cube atlas", &["atlas", &s(&cube_obj), "-o", &s(&cube_glb), "--resolution", "128"]);
    let ao = |mesh: &Path, tag: &str| -> serde_json::Value {
        let (map, report) = (dir.join(format!("{tag}.ao.exr")), dir.join(format!("{tag}.ao.json")));
        let (mesh, map_s, report_s) = (s(mesh), s(&map), s(&report));
        let args = ["ao", &mesh, "-o", &map_s, "--resolution", "64", "--samples", "8", "--report", &report_s];
        ok(&dir, &format!("{tag}: ao"), &args);
        assert_finite_image(&map);
        json(&report)
    };
    let normal = |low: &Path, high: &Path, tag: &str| -> serde_json::Value {
        let p = |ext: &str| dir.join(format!("{tag}.{ext}"));
        let args = [
            "normal".to_string(),
            "--low".into(),
            s(low),
            "--high".into(),
            s(high),
            "-o".into(),
            s(&p("normal.exr")),
            "--height".into(),
            s(&p("height.exr")),
            "--miss-mask".into(),
            s(&p("miss.png")),
            "--resolution".into(),
            "64".into(),
            "--report".into(),
            s(&p("normal.json")),
        ];
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        ok(&dir, &format!("{tag}: normal"), &args);
        for out in ["normal.exr", "height.exr", "miss.png"] {
            assert_finite_image(&p(out));
        }
        json(&p("normal.json"))
    };
    let bake = |low: &str, tag: &str| -> (serde_json::Value, std::path::PathBuf) {
        write(
            &dir,
            &format!("{tag}.bake.toml"),
            &format!(
                "schema = 1\nname = \"{tag}\"\n[inputs]\nlow = \"{low}\"\nhigh = \"{low}\"\n[atlas]\nresolution = 64\n\
                 [maps.ao]\nsamples = 8\n[maps.normal]\n[maps.height]\n[output]\ncontainer = \"ktx2\"\n"
            ),
        );
        let out = dir.join("baked");
        ok(
            &dir,
            &format!("{tag}: bake"),
            &["bake", &format!("{tag}.bake.toml"), "--force", "--out", &s(&out)],
        );
        let folder = out.join(tag);
        for e in std::fs::read_dir(&folder).unwrap() {
            let p = e.unwrap().path();
            match p.extension().and_then(|e| e.to_str()) {
                Some("png") => assert_finite_image(&p),
                Some("ktx2") => {
                    let png = p.with_extension("decoded.png");
                    ok(&dir, &format!("{tag}: decode"), &["decode", &s(&p), "-o", &s(&png)]);
                    assert_finite_image(&png);
                    std::fs::remove_file(&png).unwrap();
                }
                _ => {}
            }
        }
        let glb = folder.join(format!("{tag}.glb"));
        let mesh = kiln_bake::io::mesh::read_mesh(&glb).unwrap();
        assert!(mesh.uvs.iter().flatten().all(|uv| uv.is_finite()), "{tag}: NaN UV");
        assert!(mesh.tangents.iter().flatten().all(|t| t.is_finite()), "{tag}: NaN tangent");
        (json(&folder.join("report.json")), folder)
    };
    let clean_ao = ao(&cube_glb, "cube");
    let clean_normal = normal(&cube_glb, &cube_obj, "cube");
    let (clean_bake, _) = bake("cube.obj", "cube");

    for (name, text, repaired) in meshes() {
        let key = geometry_key(repaired);
        let triangles = text.lines().filter(|l| l.starts_with("f ")).count();
        let input = write(&dir, &format!("{name}.obj"), &text);
        let glb = dir.join(format!("{name}.glb"));
        ok(&dir, name, &["atlas", &s(&input), "-o", &s(&glb), "--resolution", "128"]);

        let r = ao(&glb, name);
        assert_report_counts(&format!("{name}: ao report"), &r, &clean_ao, "geometry", key);
        if name == "zero_area_soup" {
            assert_eq!(r["skipped_triangles"], triangles, "{name}: every triangle skipped: {r}");
            assert_eq!(r["texels"], 0, "{r}");
        }

        // The broken mesh as the low mesh (onto the cube), then as the high one (from the cube).
        for (side, low, high) in [("low", &glb, &cube_obj), ("high", &cube_glb, &input)] {
            let r = normal(low, high, &format!("{name}-as-{side}"));
            let what = format!("{name} as {side}: normal report");
            assert_report_counts(&what, &r, &clean_normal, &format!("{side}_geometry"), key);
            match (name, side) {
                ("zero_area_soup", "low") => {
                    assert_eq!(r["skipped_low_triangles"], triangles, "{r}");
                    assert_eq!(r["texels_baked"], 0, "{r}");
                }
                ("zero_area_soup", _) => {
                    assert_eq!(
                        r["texels_missed"], r["texels_baked"],
                        "nothing to hit: every texel misses: {r}"
                    )
                }
                _ => {}
            }
        }

        let (r, _) = bake(&format!("{name}.obj"), name);
        assert_no_new_nulls(&format!("{name}: bake report"), &r, &clean_bake);
        for m in r["maps"].as_array().unwrap() {
            assert_eq!(m["nan_texels"], 0, "{name}: {m}");
        }
        for g in ["low", "high"] {
            let n = r["geometry"][g][key].as_u64();
            assert!(n.is_some_and(|n| n > 0), "{name}: bake report must count {g} {key}: {}", r["geometry"]);
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

fn text_of(o: &std::process::Output) -> String {
    text(o)
}
