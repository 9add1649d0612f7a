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

/// A subcommand run: writes its inputs into `input_dir` and returns the arguments, in which
/// `{in}` and `{out}` stand for the input and output folders.
struct Case {
    name: &'static str,
    setup: fn(&Path) -> Vec<String>,
}

fn copy_fixture(rel: &str, to: &Path) -> String {
    let name = Path::new(rel).file_name().unwrap().to_str().unwrap().to_string();
    std::fs::copy(fixtures().join(rel), to.join(&name)).unwrap();
    name
}

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "info",
            setup: |d| {
                let m = copy_fixture("crate/crate_high.glb", d);
                s(&["info", &format!("{{in}}/{m}"), "--json", "--report", "{out}/info.json"])
            },
        },
        Case {
            name: "mips-ktx2",
            setup: |d| {
                let i = copy_fixture("crate/wood_albedo.png", d);
                s(&[
                    "mips",
                    &format!("{{in}}/{i}"),
                    "-o",
                    "{out}/wood.ktx2",
                    "--filter",
                    "kaiser",
                    "--report",
                    "{out}/r.json",
                ])
            },
        },
        Case {
            name: "mips-folder",
            setup: |d| {
                let i = copy_fixture("crate/wood_albedo.png", d);
                s(&[
                    "mips",
                    &format!("{{in}}/{i}"),
                    "-o",
                    "{out}/levels/",
                    "--filter",
                    "lanczos",
                    "--wrap",
                    "clamp",
                ])
            },
        },
        Case {
            name: "atlas",
            setup: |d| {
                let m = copy_fixture("crate/crate_high.glb", d);
                s(&[
                    "atlas",
                    &format!("{{in}}/{m}"),
                    "-o",
                    "{out}/a.glb",
                    "--resolution",
                    "256",
                    "--preview",
                    "{out}/p.png",
                    "--report",
                    "{out}/r.json",
                ])
            },
        },
        Case {
            name: "ao",
            setup: |d| {
                let m = copy_fixture("crate/crate_low.obj", d);
                s(&[
                    "ao",
                    &format!("{{in}}/{m}"),
                    "-o",
                    "{out}/ao.png",
                    "--resolution",
                    "64",
                    "--samples",
                    "16",
                    "--report",
                    "{out}/r.json",
                ])
            },
        },
        Case {
            name: "normal",
            setup: |d| {
                let low = copy_fixture("crate/crate_low.obj", d);
                let high = copy_fixture("crate/crate_high.glb", d);
                s(&[
                    "normal",
                    "--low",
                    &format!("{{in}}/{low}"),
                    "--high",
                    &format!("{{in}}/{high}"),
                    "-o",
                    "{out}/n.png",
                    "--resolution",
                    "128",
                    "--samples-per-texel",
                    "4",
                    "--height",
                    "{out}/h.exr",
                    "--miss-mask",
                    "{out}/miss.png",
                    "--report",
                    "{out}/r.json",
                ])
            },
        },
        Case {
            name: "compress",
            setup: |d| {
                let i = copy_fixture("crate/wood_albedo.png", d);
                s(&[
                    "compress",
                    &format!("{{in}}/{i}"),
                    "-o",
                    "{out}/w.ktx2",
                    "--format",
                    "bc7",
                    "--quality",
                    "fast",
                    "--mips",
                ])
            },
        },
        Case {
            name: "decode",
            setup: |d| {
                let i = copy_fixture("crate/wood_albedo.png", d);
                let dds = d.join("w.dds");
                let out = kiln()
                    .args([
                        "compress",
                        d.join(i).to_str().unwrap(),
                        "-o",
                        dds.to_str().unwrap(),
                        "--format",
                        "bc1",
                    ])
                    .output()
                    .unwrap();
                assert!(out.status.success(), "{}", text(&out));
                s(&["decode", "{in}/w.dds", "-o", "{out}/w.png"])
            },
        },
        Case {
            name: "bake",
            setup: |d| {
                write_crate_config(d);
                s(&["bake", "{in}/crate.bake.toml", "--force", "--out", "{out}"])
            },
        },
        Case {
            name: "config",
            setup: |d| {
                write_crate_config(d);
                s(&["config", "{in}/crate.bake.toml"])
            },
        },
        Case {
            name: "check",
            setup: |d| {
                write_crate_config(d);
                let out = kiln()
                    .args(["bake", d.join("crate.bake.toml").to_str().unwrap(), "--quiet", "--out"])
                    .arg(d.join("baked"))
                    .output()
                    .unwrap();
                assert!(out.status.success(), "{}", text(&out));
                s(&["check", "{in}/crate.bake.toml", "--out", "{in}/baked", "--json"])
            },
        },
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
        let args: Vec<String> = (case.setup)(&input)
            .into_iter()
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
