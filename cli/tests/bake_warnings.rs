//! `kiln bake` warns, in the report and on stderr, about what silently spoils a bake: an
//! inside-out low mesh, overlapping UVs kept with `use_existing_uvs`, and alpha that BC1 drops.

mod support;
use kiln_bake::image::{ColorSpace, Image};
use kiln_bake::io::image::{encode_png, BitDepth};
use kiln_bake::io::mesh::{write_mesh, MeshExtras};
use support::*;

fn bake_warnings(dir: &std::path::Path, config: &str, name: &str) -> (Vec<String>, String) {
    let o = run_in(dir, &["bake", config, "--out", "out"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join(format!("out/{name}/report.json"))).unwrap()).unwrap();
    let warnings =
        report["warnings"].as_array().unwrap().iter().map(|w| w.as_str().unwrap().to_string()).collect();
    (warnings, String::from_utf8_lossy(&o.stderr).to_string())
}

#[test]
fn an_inside_out_low_mesh_is_reported() {
    let dir = scratch("warn-inside-out");
    let mut low = example_asset::low_mesh();
    for t in &mut low.indices {
        t.swap(1, 2);
    }
    write_mesh(&dir.join("flipped.obj"), &low, &MeshExtras::default()).unwrap();
    write(
        &dir,
        "flipped.bake.toml",
        "schema = 1\n[inputs]\nlow = \"flipped.obj\"\n[atlas]\nresolution = 64\n[maps.ao]\nsamples = 4\n",
    );
    let (warnings, stderr) = bake_warnings(&dir, "flipped.bake.toml", "flipped");
    let w = warnings.iter().find(|w| w.contains("inside out")).unwrap_or_else(|| panic!("{warnings:?}"));
    assert!(w.contains("`inputs.low`") && w.contains("-0.9"), "{w}");
    assert!(stderr.contains("kiln: warning: flipped: `inputs.low` is inside out"), "{stderr}");

    // The same mesh the right way round: no warning.
    write_mesh(&dir.join("flipped.obj"), &example_asset::low_mesh(), &MeshExtras::default()).unwrap();
    let (warnings, stderr) = bake_warnings(&dir, "flipped.bake.toml", "flipped");
    assert!(
        !warnings.iter().any(|w| w.contains("inside out")) && !stderr.contains("warning"),
        "{warnings:?}"
    );
}

#[test]
fn overlapping_kept_uvs_and_bc1_alpha_are_reported() {
    let dir = scratch("warn-uv-alpha");
    let configs = tangent_cases::write_cases(&dir).unwrap();
    // mirrored_bump's UVs are mirrored at both axes: four layers over one UV area.
    let mirrored = configs.iter().find(|c| c.to_str().unwrap().contains("mirrored_bump")).unwrap();
    let (warnings, _) = bake_warnings(&dir, mirrored.to_str().unwrap(), "mirrored_bump");
    assert!(
        warnings.iter().any(|w| w.contains("UVs overlap") && w.contains("use_existing_uvs")),
        "{warnings:?}"
    );
    let cube = configs.iter().find(|c| c.to_str().unwrap().contains("hard_cube")).unwrap();
    let (warnings, _) = bake_warnings(&dir, cube.to_str().unwrap(), "hard_cube");
    assert!(warnings.is_empty(), "{warnings:?}");

    // A cutout texture: a quarter of its texels transparent.
    let mut img = Image::new(8, 8, 4, ColorSpace::Srgb, 1.0);
    for y in 0..4 {
        for x in 0..4 {
            img.texel_mut(x, y)[3] = 0.0;
        }
    }
    std::fs::write(dir.join("leaf.png"), encode_png(&img, BitDepth::Eight).unwrap()).unwrap();
    write(
        &dir,
        "leaf.bake.toml",
        "schema = 1\n[inputs]\nlow = \"hard_cube_low.glb\"\n[atlas]\nuse_existing_uvs = true\n\
         [[textures]]\nfile = \"leaf.png\"\nrole = \"albedo\"\nformat = \"bc1\"\n",
    );
    let (warnings, stderr) = bake_warnings(&dir, "leaf.bake.toml", "leaf");
    let w = warnings.iter().find(|w| w.contains("BC1")).unwrap_or_else(|| panic!("{warnings:?}"));
    assert!(w.starts_with("leaf: ") && w.contains("25.0%"), "{w}");
    assert!(stderr.contains("kiln: warning: leaf: leaf: BC1"), "{stderr}");
}

#[test]
fn compress_warns_when_bc1_drops_alpha_and_scores_a_cutout_on_visible_texels() {
    let dir = scratch("warn-compress");
    // Left half opaque grey, right half transparent with colour noise no one sees.
    let mut img = Image::new(16, 16, 4, ColorSpace::Linear, 0.5);
    for y in 0..16 {
        for x in 0..16 {
            let t = img.texel_mut(x, y);
            if x < 8 {
                t[3] = 1.0;
            } else {
                t[0] = ((x * 7 + y * 13) % 16) as f32 / 15.0;
                t[3] = 0.0;
            }
        }
    }
    std::fs::write(dir.join("cut.png"), encode_png(&img, BitDepth::Eight).unwrap()).unwrap();
    let o = run_in(&dir, &["compress", "cut.png", "-o", "a.dds", "--format", "bc1", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("kiln: warning: cut.png: BC1 stores no alpha, and 50.0%"), "{stderr}");
    let o = run_in(
        &dir,
        &["compress", "cut.png", "-o", "b.dds", "--format", "bc1", "--alpha-cutoff", "0.5", "--json"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("warning"), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // The visible half is flat grey, which BC1 codes to within a 5:6:5 step (48 dB); the cut-out
    // half decodes to transparent black, far from its colour noise, and is not scored.
    assert!(v["psnr"].as_f64().unwrap() > 40.0, "{v}");
}
