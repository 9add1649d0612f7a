//! `kiln bake` / `kiln config` on bad and layered configs: a typo is exit 2 with line, column and
//! key; `kiln.toml` defaults apply and asset files override them; paths are relative to the file
//! naming them.

mod support;
use support::*;

#[test]
fn config_typo_exits_2_with_line_and_column() {
    let dir = scratch("typo");
    write(&dir, "a/crate.bake.toml", "schema = 1\n[inputs]\nlow = \"low.obj\"\n\n[maps.ao]\nsampels = 64\n");
    let o = run_expect(&dir, &["bake", "a"], 2);
    let t = text(&o);
    assert!(t.contains("kiln: a/crate.bake.toml:6:1: `maps.ao.sampels`: unknown field `sampels`"), "{t}");
    assert!(!dir.join("a/out").exists(), "a bad config must bake nothing");
}

#[test]
fn config_bad_value_in_one_asset_stops_the_whole_run() {
    let dir = scratch("badvalue");
    write(&dir, "a/a.bake.toml", "schema = 1\n[inputs]\nlow = \"low.obj\"\n");
    write(&dir, "b/b.bake.toml", "schema = 1\n[inputs]\nlow = \"low.obj\"\n[atlas]\nresolution = 0\n");
    assert_refused_in(&dir, &["bake", "."], "b/b.bake.toml:5:14: `atlas.resolution`: invalid value 0");
    assert!(!dir.join("a/out").exists());
}

#[test]
fn missing_required_field_names_it() {
    let dir = scratch("missing");
    write(&dir, "x.bake.toml", "schema = 1\n[[textures]]\nfile = \"a.png\"\n[inputs]\nlow = \"l.obj\"\n");
    assert_refused_in(&dir, &["config", "x.bake.toml"], "x.bake.toml: missing `textures[0].role`");
}

#[test]
fn normal_map_without_high_poly_exits_2_naming_the_file_and_field() {
    let dir = scratch("nohigh");
    write(&dir, "n.bake.toml", "schema = 1\n[inputs]\nlow = \"l.obj\"\n[maps.normal]\n");
    write(&dir, "h.bake.toml", "schema = 1\n[inputs]\nlow = \"l.obj\"\n[maps.height]\n");
    for (file, cmd) in [("n.bake.toml", "bake"), ("h.bake.toml", "bake"), ("n.bake.toml", "config")] {
        let o = run_expect(&dir, &[cmd, file], 2);
        let t = text(&o);
        assert!(t.contains(&format!("kiln: {file}: missing `inputs.high`")), "{t}");
    }
    assert!(!dir.join("out").exists(), "nothing baked");
}

#[test]
fn cage_and_ray_keys_reach_the_normal_baker() {
    let dir = scratch("cage");
    let crate_dir = fixtures().join("crate");
    let low = kiln_bake::io::mesh::read_mesh(&crate_dir.join("crate_low.obj")).unwrap();
    let extras = kiln_bake::io::mesh::MeshExtras::default();
    let save = |name: &str, m: &kiln_bake::mesh::Mesh| {
        kiln_bake::io::mesh::write_mesh(&dir.join(name), m, &extras).unwrap();
    };
    // The crate is convex and centred: scaled up 4 % it encloses the sculpt, a valid cage.
    let mut cage = low.clone();
    cage.positions.iter_mut().for_each(|p| *p *= 1.04);
    save("cage.obj", &cage);
    let mut wrong = low.clone();
    wrong.indices.pop();
    wrong.ranges.clear();
    save("wrong.obj", &wrong);
    // Flat shaded (hard edges everywhere): averaged ray normals then differ from the shading ones.
    let mut flat =
        kiln_bake::mesh::Mesh { uvs: Some(Vec::new()), normals: Some(Vec::new()), ..Default::default() };
    for t in &low.indices {
        let p = t.map(|v| low.positions[v as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        let base = flat.positions.len() as u32;
        for &v in t {
            flat.positions.push(low.positions[v as usize]);
            flat.uvs.as_mut().unwrap().push(low.uvs.as_ref().unwrap()[v as usize]);
            flat.normals.as_mut().unwrap().push(n);
        }
        flat.indices.push([base, base + 1, base + 2]);
    }
    save("flat.obj", &flat);
    let config = |low: &str, extra: &str, maps: &str| {
        format!(
            "schema = 1\n[inputs]\nlow = {low:?}\nhigh = {:?}\n{extra}\n[atlas]\nresolution = 128\n[maps.normal]\n{maps}\n",
            crate_dir.join("crate_high.glb")
        )
    };
    let crate_low = crate_dir.join("crate_low.obj").display().to_string();
    write(&dir, "plain.bake.toml", &config(&crate_low, "", ""));
    write(&dir, "caged.bake.toml", &config(&crate_low, "cage = \"cage.obj\"", ""));
    write(&dir, "flat.bake.toml", &config("flat.obj", "", ""));
    write(&dir, "averaged.bake.toml", &config("flat.obj", "", "ray_normals = \"averaged\""));
    write(&dir, "nearest.bake.toml", &config(&crate_low, "", "hit = \"nearest\""));
    write(&dir, "wrong.bake.toml", &config(&crate_low, "cage = \"wrong.obj\"", ""));
    let o = run_expect(&dir, &["bake", "wrong.bake.toml"], 2);
    assert!(
        text(&o).contains("wrong.bake.toml: `inputs.cage` has 43 triangles but `inputs.low` has 44"),
        "{}",
        text(&o)
    );
    let o = run_in(&dir, &["config", "nearest.bake.toml", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["maps"]["normal"]["hit"], "nearest");
    assert_eq!(v["maps"]["normal"]["ray_normals"], "interpolated");
    let mut maps = Vec::new();
    for name in ["plain", "caged", "flat", "averaged", "nearest"] {
        run_expect(&dir, &["bake", &format!("{name}.bake.toml")], 0);
        let out = dir.join("out").join(name);
        let report: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
        let miss = report["maps"][0]["miss_percent"].as_f64().unwrap();
        assert!(miss <= 1.0, "{name}: {miss}% missed");
        maps.push(std::fs::read(out.join(format!("{name}_normal.png"))).unwrap());
    }
    assert!(maps[0] != maps[1], "the cage changes where the rays start");
    assert!(maps[2] != maps[3], "ray_normals changes the ray directions on a flat-shaded mesh");
}

#[test]
fn folder_defaults_are_overridden_and_paths_rebased() {
    let dir = scratch("layers");
    write(
        &dir,
        "kiln.toml",
        "schema = 1\n[inputs]\noccluders = [\"shared/floor.obj\"]\n[maps.ao]\nsamples = 32\ndilate = 2\n[output]\ndir = \"build\"\n",
    );
    write(&dir, "props/kiln.toml", "schema = 1\n[maps.ao]\nsamples = 64\n");
    write(
        &dir,
        "props/rock/rock.bake.toml",
        "schema = 1\n[inputs]\nlow = \"rock.obj\"\n[maps.ao]\ndilate = 4\n",
    );
    let o = run_expect(&dir, &["config", "props/rock/rock.bake.toml", "--json"], 0);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["name"], "rock");
    assert_eq!(v["maps"]["ao"]["samples"], 64, "nearer kiln.toml wins");
    assert_eq!(v["maps"]["ao"]["dilate"], 4, "the asset file wins");
    assert_eq!(v["inputs"]["occluders"][0], "../../shared/floor.obj", "relative to the kiln.toml naming it");
    assert_eq!(v["inputs"]["low"], "rock.obj");
    assert_eq!(v["output"]["dir"], "../../build");
    assert_eq!(v["maps"]["ao"]["format"], "bc4");
    // A typo in a kiln.toml is reported against that file.
    write(&dir, "props/kiln.toml", "schema = 1\n[maps.ao]\nsamples = 64\nmax_distanse = 1\n");
    assert_refused_in(
        &dir,
        &["config", "props/rock/rock.bake.toml"],
        "props/kiln.toml:4:1: `maps.ao.max_distanse`",
    );
}

#[test]
fn roles_fix_colour_space_and_default_format() {
    let dir = scratch("roles");
    write(
        &dir,
        "t.bake.toml",
        "schema = 1\n[inputs]\nlow = \"l.obj\"\n\
         [[textures]]\nfile = \"c.png\"\nrole = \"albedo\"\n\
         [[textures]]\nfile = \"n.png\"\nrole = \"normal\"\n\
         [[textures]]\nfile = \"r.png\"\nrole = \"roughness\"\n\
         [[textures]]\nfile = \"m.png\"\nrole = \"orm\"\nformat = \"bc1\"\n",
    );
    let o = run_expect(&dir, &["config", "t.bake.toml", "--json"], 0);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let t = &v["textures"];
    let row = |i: usize| (t[i]["color_space"].as_str().unwrap(), t[i]["format"].as_str().unwrap());
    assert_eq!(row(0), ("srgb", "bc7"));
    assert_eq!(row(1), ("linear", "bc5"));
    assert_eq!(t[1]["mips"]["normal_map"], true);
    assert_eq!(row(2), ("linear", "bc4"));
    assert_eq!(row(3), ("linear", "bc1"), "an explicit format overrides the role's");
    // A one-channel format for a normal map is refused.
    write(&dir, "u.bake.toml", "schema = 1\n[inputs]\nlow = \"l.obj\"\n[[textures]]\nfile = \"n.png\"\nrole = \"normal\"\nformat = \"bc4\"\n");
    assert_refused_in(&dir, &["config", "u.bake.toml"], "textures[0].format");
}

#[test]
fn documented_schema_example_is_a_valid_config() {
    let page = std::fs::read_to_string(fixtures().join("../docs/config.md")).unwrap();
    let section = page.split("## The config schema").nth(1).expect("docs/config.md has the schema section");
    let example = section.split("```toml\n").nth(1).unwrap().split("```").next().unwrap();
    let dir = scratch("readme");
    write(&dir, "crate.bake.toml", example);
    let o = run_expect(&dir, &["config", "crate.bake.toml", "--json"], 0);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["maps"]["ao"]["samples"], 256);
    assert_eq!(v["textures"][0]["mips"]["wrap"], "repeat");
    assert_eq!(v["gates"]["golden"]["max_angular_error"], 2.0);
    assert_eq!(v["maps"]["normal"]["format"], "bc5");
    assert_eq!(v["maps"]["normal"]["mips"]["normal_map"], true);
    assert_eq!(v["maps"]["height"]["resolution"], v["maps"]["normal"]["resolution"]);
}
