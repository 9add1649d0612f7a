//! Confined bakes (issue 17): `kiln bake --confine DIR`, and `confine = true` in a `kiln.toml`
//! with `root = true`, refuse every config input and output folder that resolves outside the
//! folder (exit 2, one line naming the config, the key and the path, nothing written), and let a
//! mesh's references resolve anywhere inside it.

#[allow(dead_code)]
#[path = "support/bad_fixtures.rs"]
mod bad_fixtures;
mod support;

use std::path::{Path, PathBuf};
use support::*;

/// `scratch/pack/` with an asset `pack/a/a.bake.toml` whose config body is `body`, the crate's
/// low mesh at `pack/a/low.obj` and a copy outside the pack at `scratch/outside.obj`.
fn pack(tag: &str, body: &str) -> (PathBuf, PathBuf, PathBuf) {
    let dir = scratch(&format!("confine-{tag}"));
    let low = std::fs::read(fixtures().join("crate/crate_low.obj")).unwrap();
    std::fs::create_dir_all(dir.join("pack/a")).unwrap();
    std::fs::write(dir.join("pack/a/low.obj"), &low).unwrap();
    std::fs::write(dir.join("outside.obj"), &low).unwrap();
    let config = write(&dir, "pack/a/a.bake.toml", &format!("schema = 1\n{body}"));
    (dir.clone(), dir.join("pack"), config)
}

const INSIDE: &str = "[inputs]\nlow = \"low.obj\"\n[atlas]\nuse_existing_uvs = true\n";

/// Asserts exit 2 with one stderr line naming `config` and `key`, and that none of `untouched`
/// (folders) exists afterwards.
fn assert_refused(o: &std::process::Output, config: &Path, key: &str, untouched: &[PathBuf]) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{}", text(o));
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    let prefix = format!("kiln: {}: `{key}` = ", config.display());
    assert!(stderr.starts_with(&prefix), "expected '{prefix}...', got: {stderr}");
    assert!(stderr.contains("resolves outside the confining folder"), "{stderr}");
    for d in untouched {
        assert!(!d.exists(), "{} was written", d.display());
    }
}

#[test]
fn inputs_and_outputs_outside_the_confining_folder_are_refused() {
    let confine = |pack: &Path| ["--confine".to_string(), pack.display().to_string()];
    // An input `../..` out of the pack.
    let (dir, pack_dir, config) =
        pack("parent", "[inputs]\nlow = \"../../outside.obj\"\n[atlas]\nuse_existing_uvs = true\n");
    let mut args = vec!["bake".to_string(), config.display().to_string()];
    args.extend(confine(&pack_dir));
    let o = kiln().args(&args).output().unwrap();
    assert_refused(&o, &config, "inputs.low", &[pack_dir.join("a/out"), dir.join("out")]);
    // Unconfined, the same config bakes: the refusal is the confinement's.
    run_expect(&dir, &["bake", config.to_str().unwrap()], 0);

    // A symlink inside the pack that leads out of it.
    let (dir, pack_dir, config) = pack("symlink", INSIDE);
    std::fs::remove_file(pack_dir.join("a/low.obj")).unwrap();
    std::os::unix::fs::symlink(dir.join("outside.obj"), pack_dir.join("a/low.obj")).unwrap();
    let mut args = vec!["bake".to_string(), config.display().to_string()];
    args.extend(confine(&pack_dir));
    let o = kiln().args(&args).output().unwrap();
    assert_refused(&o, &config, "inputs.low", &[pack_dir.join("a/out")]);

    // `--out` outside (a folder that does not exist yet: judged by its nearest ancestor).
    let (dir, pack_dir, config) = pack("out", INSIDE);
    let out = dir.join("elsewhere/deeper");
    let mut args =
        vec!["bake".into(), config.display().to_string(), "--out".into(), out.display().to_string()];
    args.extend(confine(&pack_dir));
    let o = kiln().args(&args).output().unwrap();
    assert_refused(&o, &config, "--out", &[dir.join("elsewhere")]);

    // `output.dir` outside, set by a kiln.toml that confines its own folder.
    let (dir, pack_dir, config) = pack("output-dir", &format!("{INSIDE}[output]\ndir = \"../../baked\"\n"));
    write(&pack_dir, "kiln.toml", "schema = 1\nroot = true\nconfine = true\n");
    let o = run_in(&dir, &["bake", config.to_str().unwrap()]);
    assert_refused(&o, &config, "output.dir", &[dir.join("baked")]);
    // A texture outside, through the same kiln.toml.
    std::fs::write(dir.join("albedo.png"), b"not read").unwrap();
    write(
        &pack_dir,
        "a/a.bake.toml",
        &format!("schema = 1\n{INSIDE}[[textures]]\nfile = \"../../albedo.png\"\nrole = \"albedo\"\n"),
    );
    let o = run_in(&dir, &["bake", config.to_str().unwrap()]);
    assert_refused(&o, &config, "textures[0].file", &[pack_dir.join("a/out")]);
}

#[test]
fn confine_needs_root_and_belongs_in_a_kiln_toml() {
    let (dir, pack_dir, config) = pack("misplaced", &format!("confine = true\n{INSIDE}"));
    let o = run_expect(&dir, &["bake", config.to_str().unwrap()], 2);
    assert!(text(&o).contains("`confine` belongs in a kiln.toml"), "{}", text(&o));
    write(&pack_dir, "a/a.bake.toml", &format!("schema = 1\n{INSIDE}"));
    write(&pack_dir, "kiln.toml", "schema = 1\nconfine = true\n");
    let o = run_expect(&dir, &["bake", config.to_str().unwrap()], 2);
    assert!(text(&o).contains("`confine` needs `root = true`"), "{}", text(&o));
    assert!(!pack_dir.join("a/out").exists());
}

#[test]
fn a_confined_asset_inside_its_folder_bakes_and_its_mesh_may_refer_anywhere_inside() {
    // The low mesh is a .gltf whose buffer sits in a sibling folder of the pack: outside the
    // mesh's own folder (refused by default), inside the confining folder.
    let (dir, pack_dir, config) = pack("inside", "[inputs]\nlow = \"tri.gltf\"\n");
    std::fs::create_dir_all(pack_dir.join("buffers")).unwrap();
    std::fs::write(pack_dir.join("buffers/tri.bin"), bad_fixtures::triangle_bin([0.0; 3])).unwrap();
    let gltf = bad_fixtures::triangle_json(3, 0, Some("../buffers/tri.bin"));
    std::fs::write(pack_dir.join("a/tri.gltf"), serde_json::to_vec(&gltf).unwrap()).unwrap();

    let o = run_in(&dir, &["bake", config.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "unconfined, the buffer is outside the mesh's folder: {}", text(&o));
    assert!(text(&o).contains("resolves outside the folder"), "{}", text(&o));

    run_expect(&dir, &["bake", config.to_str().unwrap(), "--confine", pack_dir.to_str().unwrap()], 0);
    assert!(pack_dir.join("a/out/a/a.glb").is_file());
    assert!(pack_dir.join("a/out/a/.kiln-stamp.json").is_file());

    // The same through `confine = true` in the pack's root kiln.toml.
    write(&pack_dir, "kiln.toml", "schema = 1\nroot = true\nconfine = true\n");
    run_expect(&dir, &["bake", config.to_str().unwrap(), "--force"], 0);
    // And a buffer outside the confining folder is still refused.
    std::fs::write(dir.join("tri.bin"), bad_fixtures::triangle_bin([0.0; 3])).unwrap();
    let gltf = bad_fixtures::triangle_json(3, 0, Some("../../tri.bin"));
    std::fs::write(pack_dir.join("a/tri.gltf"), serde_json::to_vec(&gltf).unwrap()).unwrap();
    let o = run_expect(&dir, &["bake", config.to_str().unwrap()], 2);
    assert!(text(&o).contains("resolves outside the asset root"), "{}", text(&o));
}
