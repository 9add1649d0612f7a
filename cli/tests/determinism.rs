//! Determinism: every subcommand's outputs are byte-identical with `RAYON_NUM_THREADS=1` and
//! `=2`, and across two runs with the same thread count. Each case runs three times in the same
//! folder (so paths inside reports agree), the output folder emptied in between; every output
//! file and stdout are compared byte for byte. Wall-clock fields (JSON keys ending in
//! `seconds` or `_s`, and throughput `*per_second*`) are the only thing removed before comparing reports, `report.html` (which
//! prints those times) is compared with its numbers masked, and the bake stamp is compared
//! without the hashes of those two reports.

mod support;
use std::path::Path;
use support::*;

/// A subcommand run: `inputs` (fixtures) are copied into the input folder, `prepare` makes any
/// further inputs there, and `args` (split at spaces) is the command line, in which `{in}` and
/// `{out}` stand for the input and output folders.
struct Case {
    name: &'static str,
    inputs: &'static [&'static str],
    prepare: fn(&Path),
    args: &'static str,
}

fn copy_fixture(rel: &str, to: &Path) {
    let name = Path::new(rel).file_name().unwrap();
    std::fs::copy(fixtures().join(rel), to.join(name)).unwrap();
}

/// Runs kiln with `args` in `dir`, which must succeed: it makes a case's inputs.
fn make_input(dir: &Path, args: &[&str]) {
    run_expect(dir, args, 0);
}

fn cases() -> Vec<Case> {
    const HIGH: &[&str] = &["crate/crate_high.glb"];
    const LOW: &[&str] = &["crate/crate_low.obj"];
    const PAIR: &[&str] = &["crate/crate_low.obj", "crate/crate_high.glb"];
    const ALBEDO: &[&str] = &["crate/wood_albedo.png"];
    let nothing: fn(&Path) = |_| {};
    let case = |name, inputs, prepare, args| Case { name, inputs, prepare, args };
    vec![
        case("info", HIGH, nothing, "info {in}/crate_high.glb --json --report {out}/info.json"),
        case("mips-ktx2", ALBEDO, nothing, "mips {in}/wood_albedo.png -o {out}/wood.ktx2 --filter kaiser --report {out}/r.json"),
        case("mips-folder", ALBEDO, nothing, "mips {in}/wood_albedo.png -o {out}/levels/ --filter lanczos --wrap clamp"),
        case(
            "atlas",
            HIGH,
            nothing,
            "atlas {in}/crate_high.glb -o {out}/a.glb --resolution 256 --preview {out}/p.png --report {out}/r.json",
        ),
        case("ao", LOW, nothing, "ao {in}/crate_low.obj -o {out}/ao.png --resolution 64 --samples 16 --report {out}/r.json"),
        case(
            "normal",
            PAIR,
            nothing,
            "normal --low {in}/crate_low.obj --high {in}/crate_high.glb -o {out}/n.png --resolution 128 \
             --samples-per-texel 4 --height {out}/h.exr --miss-mask {out}/miss.png --report {out}/r.json",
        ),
        case("compress", ALBEDO, nothing, "compress {in}/wood_albedo.png -o {out}/w.ktx2 --format bc7 --quality fast --mips"),
        case(
            "decode",
            ALBEDO,
            |d| make_input(d, &["compress", "wood_albedo.png", "-o", "w.dds", "--format", "bc1"]),
            "decode {in}/w.dds -o {out}/w.png",
        ),
        case("bake", &[], write_crate_config, "bake {in}/crate.bake.toml --force --out {out}"),
        case("config", &[], write_crate_config, "config {in}/crate.bake.toml"),
        case(
            "check",
            &[],
            |d| {
                write_crate_config(d);
                make_input(d, &["bake", "crate.bake.toml", "--quiet", "--out", "baked"]);
            },
            "check {in}/crate.bake.toml --out {in}/baked --json",
        ),
    ]
}

/// The crate asset with its own UVs, AO, normal and height maps at 64² and the albedo texture.
fn write_crate_config(d: &Path) {
    for f in ["crate/crate_low.obj", "crate/crate_high.glb", "crate/wood_albedo.png"] {
        copy_fixture(f, d);
    }
    std::fs::write(
        d.join("crate.bake.toml"),
        "schema = 1\n[inputs]\nlow = \"crate_low.obj\"\nhigh = \"crate_high.glb\"\n\
         [atlas]\nuse_existing_uvs = true\n[maps]\nresolution = 64\n[maps.ao]\nsamples = 8\n\
         [maps.normal]\nsamples_per_texel = 4\n[maps.height]\n\
         [[textures]]\nfile = \"wood_albedo.png\"\nrole = \"albedo\"\n",
    )
    .unwrap();
}

/// Cases that only print (their stdout is compared).
const PRINT_ONLY: [&str; 2] = ["config", "check"];

/// Removes every object key ending in `seconds` (wall-clock time) from a JSON value.
fn strip_times(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(map) => {
            map.retain(|k, _| !(k.ends_with("seconds") || k.ends_with("_s") || k.contains("per_second")));
            map.values_mut().for_each(strip_times);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_times),
        _ => {}
    }
}

/// stdout with its durations ("5.02 s", "0.3s", "12 ms") and throughputs ("3.1 Mrays/s")
/// replaced by `#`: summaries print them.
fn mask_durations(stdout: &[u8]) -> String {
    let text = String::from_utf8_lossy(stdout);
    let words: Vec<&str> = text.split(' ').collect();
    let number = |w: &str| {
        let w = w.trim_start_matches('(');
        !w.is_empty() && w.chars().all(|c| c.is_ascii_digit() || c == '.')
    };
    // A duration unit, or a throughput ("Mrays/s", "Mpix/s").
    let unit = |w: &str| {
        ["s", "ms", "s,", "ms,", "s)", "ms)", "s\n", "ms\n"]
            .iter()
            .any(|u| w.starts_with(u) && w.len() <= u.len() + 1)
            || w.contains("/s")
    };
    let mut out = Vec::with_capacity(words.len());
    for (i, w) in words.iter().enumerate() {
        let glued = w.strip_suffix("ms").or_else(|| w.strip_suffix('s')).is_some_and(number);
        if glued || (number(w) && words.get(i + 1).is_some_and(|n| unit(n))) {
            out.push("#");
        } else {
            out.push(w);
        }
    }
    out.join(" ")
}

/// The comparable form of one output file.
fn comparable(name: &str, bytes: Vec<u8>) -> Vec<u8> {
    if name.ends_with(".json") {
        let mut v: serde_json::Value = serde_json::from_slice(&bytes).expect("reports are JSON");
        strip_times(&mut v);
        if name.ends_with(".kiln-stamp.json") {
            // The stamp hashes every output, the reports (with their times) too: drop those two.
            if let Some(outputs) = v.get_mut("outputs").and_then(|o| o.as_array_mut()) {
                outputs.retain(|o| !o[0].as_str().is_some_and(|n| n.starts_with("report.")));
            }
        }
        return serde_json::to_vec(&v).unwrap();
    }
    if name.ends_with(".html") {
        // Times are printed as numbers with a decimal point; mask them all.
        let text = String::from_utf8(bytes).unwrap();
        let mut out = String::new();
        let mut chars = text.chars().peekable();
        while let Some(c) = chars.next() {
            if c.is_ascii_digit() {
                while chars.peek().is_some_and(|c| c.is_ascii_digit() || *c == '.') {
                    chars.next();
                }
                out.push('#');
            } else {
                out.push(c);
            }
        }
        return out.into_bytes();
    }
    bytes
}

#[test]
fn every_subcommand_is_byte_identical_across_thread_counts_and_runs() {
    for case in cases() {
        let dir = scratch(&format!("determinism-{}", case.name));
        let input = dir.join("in");
        let output = dir.join("out");
        std::fs::create_dir_all(&input).unwrap();
        for rel in case.inputs {
            copy_fixture(rel, &input);
        }
        (case.prepare)(&input);
        let args: Vec<String> = case
            .args
            .split_whitespace()
            .map(|a| a.replace("{in}", input.to_str().unwrap()).replace("{out}", output.to_str().unwrap()))
            .collect();
        let mut runs = Vec::new();
        for threads in ["1", "2", "2"] {
            let _ = std::fs::remove_dir_all(&output);
            std::fs::create_dir_all(&output).unwrap();
            let out = kiln().env("RAYON_NUM_THREADS", threads).args(&args).output().unwrap();
            assert!(out.status.success(), "{}: {}", case.name, text(&out));
            let files: Vec<(String, Vec<u8>)> = snapshot(&output)
                .into_iter()
                .map(|(n, b)| {
                    let c = comparable(&n, b);
                    (n, c)
                })
                .collect();
            assert!(!files.is_empty() || PRINT_ONLY.contains(&case.name), "{}: wrote nothing", case.name);
            runs.push((threads, out.stdout, files));
        }
        let (_, stdout0, files0) = &runs[0];
        for (threads, stdout, files) in &runs[1..] {
            let names: Vec<&String> = files.iter().map(|f| &f.0).collect();
            let names0: Vec<&String> = files0.iter().map(|f| &f.0).collect();
            assert_eq!(names, names0, "{}: different output files with {threads} threads", case.name);
            for ((name, a), (_, b)) in files0.iter().zip(files) {
                assert!(a == b, "{}: {name} differs between 1 thread and {threads} threads", case.name);
            }
            if case.name != "bake" {
                assert_eq!(
                    mask_durations(stdout),
                    mask_durations(stdout0),
                    "{}: stdout differs with {threads} threads",
                    case.name
                );
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
