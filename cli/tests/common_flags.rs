//! Every subcommand takes the same output flags (`cli/src/cmd/common.rs`): `--json` prints its
//! summary as one JSON object on stdout, `--quiet` prints nothing on stdout, `--report FILE`
//! writes the summary as a JSON object.
//!
//! Inputs are the example asset's files in `fixtures/crate/`, at small sizes.

mod support;

use std::path::Path;
use support::{fixtures, run_expect, run_in, scratch, subcommands, text, write};

/// One subcommand's arguments (without the output flags), run in the scratch folder.
struct Case {
    name: &'static str,
    args: Vec<&'static str>,
}

/// The cases in an order where each one's inputs exist (atlas writes the mesh ao and normal read,
/// compress the texture decode reads, bake the outputs check reads).
fn cases() -> Vec<Case> {
    let c = |name, args: &[&'static str]| Case { name, args: args.to_vec() };
    vec![
        c("atlas", &["atlas", "crate_low.obj", "-o", "low.glb", "--resolution", "64"]),
        c("info", &["info", "low.glb"]),
        c("ao", &["ao", "low.glb", "-o", "ao.png", "--resolution", "32", "--samples", "4"]),
        c(
            "normal",
            &["normal", "--low", "low.glb", "--high", "crate_high.glb", "-o", "n.png", "--resolution", "32"],
        ),
        c("mips", &["mips", "wood_albedo.png", "-o", "mips.ktx2", "--levels", "3"]),
        c(
            "compress",
            &["compress", "wood_albedo.png", "-o", "w.dds", "--format", "bc1", "--quality", "fast"],
        ),
        c("decode", &["decode", "w.dds", "-o", "d.png"]),
        c("config", &["config", "a.bake.toml"]),
        c("bake", &["bake", "a.bake.toml", "--out", "build", "--force"]),
        c("check", &["check", "a.bake.toml", "--out", "build"]),
    ]
}

fn setup(dir: &Path) {
    for f in ["crate_low.obj", "crate_high.glb", "ground.obj", "wood_albedo.png"] {
        std::fs::copy(fixtures().join("crate").join(f), dir.join(f)).unwrap();
    }
    write(
        dir,
        "a.bake.toml",
        "schema = 1\n[inputs]\nlow = \"crate_low.obj\"\n[atlas]\nresolution = 128\n[maps]\nresolution = 32\n[maps.ao]\nsamples = 4\n",
    );
}

fn json_object(bytes: &[u8], what: &str) -> serde_json::Map<String, serde_json::Value> {
    match serde_json::from_slice::<serde_json::Value>(bytes) {
        Ok(serde_json::Value::Object(m)) => m,
        other => panic!("{what}: not one JSON object: {other:?}\n{}", String::from_utf8_lossy(bytes)),
    }
}

#[test]
fn every_subcommand_takes_json_quiet_and_report() {
    let dir = scratch("common-flags");
    setup(&dir);
    // Subcommands the test covers must be every subcommand `kiln --help` lists.
    let listed = subcommands();
    let mut covered: Vec<String> = cases().iter().map(|c| c.name.to_string()).collect();
    covered.sort();
    let mut listed_sorted = listed.clone();
    listed_sorted.sort();
    assert_eq!(covered, listed_sorted, "a subcommand without a common-flags case");

    for case in cases() {
        let report = format!("{}.report.json", case.name);
        let mut args = case.args.clone();
        args.extend(["--report", report.as_str()]);
        let o = run_in(&dir, &args);
        assert_eq!(o.status.code(), Some(0), "{} --report: {}", case.name, text(&o));
        assert!(!o.stdout.is_empty(), "{}: without --quiet a summary is printed", case.name);
        json_object(&std::fs::read(dir.join(&report)).unwrap(), &format!("{} --report file", case.name));

        let mut args = case.args.clone();
        args.push("--json");
        let o = run_in(&dir, &args);
        assert_eq!(o.status.code(), Some(0), "{} --json: {}", case.name, text(&o));
        json_object(&o.stdout, &format!("{} --json stdout", case.name));

        let mut args = case.args.clone();
        args.push("--quiet");
        let o = run_in(&dir, &args);
        assert_eq!(o.status.code(), Some(0), "{} --quiet: {}", case.name, text(&o));
        assert!(o.stdout.is_empty(), "{} --quiet printed: {}", case.name, String::from_utf8_lossy(&o.stdout));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The memory limit is a flag of the subcommands that bake, and it refuses a bake over it.
#[test]
fn baking_subcommands_take_max_memory() {
    let dir = scratch("common-max-memory");
    setup(&dir);
    run_expect(&dir, &["atlas", "crate_low.obj", "-o", "low.glb", "--resolution", "64", "--quiet"], 0);
    for args in [
        &["ao", "low.glb", "-o", "ao.png", "--resolution", "32", "--samples", "4"][..],
        &["normal", "--low", "low.glb", "--high", "crate_high.glb", "-o", "n.png", "--resolution", "32"],
        &["bake", "a.bake.toml", "--out", "build"],
    ] {
        let mut a = args.to_vec();
        a.extend(["--max-memory", "1K"]);
        let o = run_in(&dir, &a);
        assert_eq!(o.status.code(), Some(2), "{}: {}", args[0], text(&o));
        assert!(text(&o).contains("over the limit"), "{}: {}", args[0], text(&o));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
