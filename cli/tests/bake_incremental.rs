//! Incremental bakes: a second run skips, touching one input rebakes only that asset, `--force`
//! rebakes, and `kiln check` fails a stale bake.

mod support;
use std::path::Path;
use support::*;

fn two_assets(dir: &Path) {
    let low = std::fs::read(fixtures().join("crate/crate_low.obj")).unwrap();
    for name in ["one", "two"] {
        std::fs::create_dir_all(dir.join(name)).unwrap();
        std::fs::write(dir.join(name).join("low.obj"), &low).unwrap();
        write(
            dir,
            &format!("{name}/{name}.bake.toml"),
            "schema = 1\n[inputs]\nlow = \"low.obj\"\n[atlas]\nuse_existing_uvs = true\n",
        );
    }
}

fn status_lines(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter(|l| !l.starts_with("kiln bake:"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn second_run_skips_and_touching_one_input_rebakes_only_that_asset() {
    let dir = scratch("incremental");
    two_assets(&dir);
    let o = run_expect(&dir, &["bake", ".", "--jobs", "2"], 0);
    let s = status_lines(&o);
    assert!(s.contains("one: baked") && s.contains("two: baked"), "{s}");
    for f in ["one.glb", "report.json", "report.html", ".kiln-stamp.json"] {
        assert!(dir.join("one/out/one").join(f).is_file(), "{f}");
    }
    // The padding of the kept UVs is measured on their islands (one face per grid cell of the
    // OBJ's hand-made layout, far apart).
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("one/out/one/report.json")).unwrap()).unwrap();
    let padding = report["atlas"]["min_padding"].as_f64().expect("measured on the existing UVs");
    assert!(padding >= 8.0, "{padding}");
    let before = snapshot(&dir.join("two/out"));

    let o = run_in(&dir, &["bake", "."]);
    assert_eq!(o.status.code(), Some(0));
    let s = status_lines(&o);
    assert!(s.contains("one: unchanged, skipped") && s.contains("two: unchanged, skipped"), "{s}");
    assert!(String::from_utf8_lossy(&o.stdout).contains("0 baked, 2 skipped"));

    // Change one input's content (append a comment to the OBJ): only that asset rebakes.
    let low = dir.join("one/low.obj");
    let mut bytes = std::fs::read(&low).unwrap();
    bytes.extend_from_slice(b"# edited\n");
    std::fs::write(&low, bytes).unwrap();
    let o = run_in(&dir, &["bake", "."]);
    let s = status_lines(&o);
    assert!(s.contains("one: baked") && s.contains("two: unchanged, skipped"), "{s}");
    assert_eq!(snapshot(&dir.join("two/out")), before, "the untouched asset's outputs are left alone");

    // A changed setting is a changed input too; --force rebakes everything.
    write(&dir, "two/two.bake.toml", "schema = 1\n[inputs]\nlow = \"low.obj\"\n[atlas]\nuse_existing_uvs = true\n[output]\nmesh = \"obj\"\n");
    let s = status_lines(&run_in(&dir, &["bake", "."]));
    assert!(s.contains("one: unchanged") && s.contains("two: baked"), "{s}");
    assert!(dir.join("two/out/two/two.obj").is_file());
    let s = status_lines(&run_in(&dir, &["bake", ".", "--force"]));
    assert!(s.contains("one: baked") && s.contains("two: baked"), "{s}");

    // A deleted or modified output is noticed.
    std::fs::remove_file(dir.join("one/out/one/one.glb")).unwrap();
    let s = status_lines(&run_in(&dir, &["bake", "one"]));
    assert!(s.contains("one: baked"), "{s}");
}

#[test]
fn out_overrides_every_output_folder_and_summary_report_is_written() {
    let dir = scratch("outdir");
    two_assets(&dir);
    run_expect(&dir, &["bake", "one", "two/two.bake.toml", "--out", "build", "--report", "summary.json"], 0);
    assert!(dir.join("build/one/one.glb").is_file() && dir.join("build/two/two.glb").is_file());
    assert!(!dir.join("one/out").exists());
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["baked"], 2);
    assert_eq!(v["assets"][0]["asset"], "one");
    assert_eq!(v["assets"][0]["status"], "baked");
}

#[test]
fn check_fails_a_stale_bake_and_passes_a_fresh_one() {
    let dir = scratch("stale");
    two_assets(&dir);
    let o = run_in(&dir, &["check", "one"]);
    assert_eq!(o.status.code(), Some(2), "not baked yet is bad input: {}", text(&o));
    assert!(text(&o).contains("not baked"), "{}", text(&o));
    assert_eq!(run_in(&dir, &["bake", "one"]).status.code(), Some(0));
    run_expect(&dir, &["check", "one"], 0);
    std::fs::write(dir.join("one/low.obj"), std::fs::read(fixtures().join("crate/ground.obj")).unwrap())
        .unwrap();
    let o = run_expect(&dir, &["check", "one"], 1);
    let t = text(&o);
    assert!(t.contains("outputs.up_to_date") && t.contains("FAIL"), "{t}");
    let o = run_in(&dir, &["check", "one", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["gates"][0]["gate"], "outputs.up_to_date");
    assert_eq!(v["gates"][0]["passed"], false);
    assert_eq!(v["gates"][0]["file"], "one/one.bake.toml");
    assert!(v["failed"].as_u64().unwrap() >= 1, "{v}");
}
